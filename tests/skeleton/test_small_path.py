"""The numpy path of small calls (animkit.skeleton._small) against the compiled kernels,
and the rule that picks between them (animkit.skeleton.compiling.use_compiled)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from skeleton_cases import JOINT_CASES, mixed_skeleton, single_joint_skeleton, skeletons

from animkit.skeleton import Skeleton, _small, compiling
from animkit.skeleton._reference import fk_reference, jacobian_reference


def _poses(sk: Skeleton, rng: np.random.Generator, n: int) -> np.ndarray:
    lo = np.where(np.isfinite(sk.lower), sk.lower, -3.0)
    hi = np.where(np.isfinite(sk.upper), sk.upper, 3.0)
    return rng.uniform(lo, hi, size=(n, sk.dof))


def _both(sk: Skeleton, p: np.ndarray, joint: int, point: np.ndarray) -> None:
    fk = sk.fk(p)  # the conftest runs the compiled kernels
    np.testing.assert_allclose(_small.fk(sk.tables, p), fk, rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        _small.fk(sk.tables, p, local=True), sk.local_transforms(p), rtol=0, atol=1e-12
    )
    pts = np.broadcast_to(point, (p.shape[0], 3)).copy()
    t, x, jac = _small.chain_eval(sk.tables, p, np.array(sk.ancestors(joint)), pts, True)
    np.testing.assert_allclose(t, sk.joint_to_world(p, joint), rtol=0, atol=1e-12)
    x_c, jac_c = sk.points_and_jacobian(p, joint, point)
    np.testing.assert_allclose(x, x_c, rtol=0, atol=1e-12)
    np.testing.assert_allclose(jac, jac_c, rtol=0, atol=1e-11)


@pytest.mark.parametrize("name", sorted(JOINT_CASES))
def test_every_joint_type_matches_the_kernels(name: str, rng: np.random.Generator) -> None:
    sk = single_joint_skeleton(JOINT_CASES[name], rng)
    _both(sk, _poses(sk, rng, 7), sk.num_joints - 1, rng.normal(size=3))


def test_mixed_skeleton_matches_the_independent_reference(rng: np.random.Generator) -> None:
    sk = mixed_skeleton(rng)
    p = _poses(sk, rng, 5)
    p[0, :] = 0.0  # the exp map's series at the origin
    np.testing.assert_allclose(_small.fk(sk.tables, p), fk_reference(sk, p), atol=1e-12)
    for j in range(sk.num_joints):
        point = rng.normal(size=3)
        _, _, jac = _small.chain_eval(
            sk.tables, p, np.array(sk.ancestors(j)), np.broadcast_to(point, (5, 3)).copy(), True
        )
        np.testing.assert_allclose(jac, jacobian_reference(sk, p, j, point), atol=1e-10)
        _both(sk, p, j, point)


@given(sk=skeletons(), seed=st.integers(0, 2**32 - 1))
def test_random_skeletons_match_the_kernels(sk: Skeleton, seed: int) -> None:
    rng = np.random.default_rng(seed)
    _both(sk, _poses(sk, rng, 3), int(rng.integers(sk.num_joints)), rng.normal(size=3))


def test_small_calls_take_the_numpy_path_until_the_kernel_is_needed(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(compiling, "SMALL_WORK", 10)
    monkeypatch.setattr(compiling, "SMALL_BUDGET", 16)
    monkeypatch.setattr(compiling, "_warm", set())
    monkeypatch.setattr(compiling, "_small", {})
    kernel = object()
    assert not compiling.use_compiled(kernel, 10)
    assert compiling.use_compiled(kernel, 11)  # a large call compiles
    assert not compiling.use_compiled(kernel, 6)  # 16 units spent
    assert compiling.use_compiled(kernel, 1)  # past the budget: compile after all
    other = object()
    compiling._warm.add(other)  # called once already: always compiled
    assert compiling.use_compiled(other, 0)


def test_a_kernel_in_the_compiled_code_cache_is_used_at_once(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from animkit.skeleton import _kernels

    monkeypatch.setattr(compiling, "_warm", set())
    monkeypatch.setattr(compiling, "_small", {})
    monkeypatch.setattr(compiling, "_on_disk", set())
    monkeypatch.setattr(compiling, "SMALL_WORK", 100)
    sk = mixed_skeleton(np.random.default_rng(3))
    sk.fk(np.zeros((200, sk.dof)))  # a large call: compiled, so cached on disk
    monkeypatch.setattr(compiling, "_warm", set())  # a new process, as it were
    assert compiling._cached(_kernels.fk_kernel)
    assert compiling.use_compiled(_kernels.fk_kernel, 1)
