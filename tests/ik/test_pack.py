"""The target checks and packing: the numpy path of small batches against the compiled
loop, and the rule that sends a small IK batch to the numpy reference while the compiled
solver is cold."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import animkit as ak
from animkit.ik import _pack
from animkit.skeleton import compiling


def _transforms(rng: np.random.Generator, n: int) -> np.ndarray:
    t = np.zeros((n, 4, 4))
    t[:, :3, :3] = Rotation.random(n, random_state=rng).as_matrix()
    t[:, :3, 3] = rng.normal(size=(n, 3))
    t[:, 3, 3] = 1.0
    t[1, :3, :3] *= 1.01  # not orthonormal
    t[2, :3, 0] *= -1.0  # a reflection
    t[3, 3, 0] = 0.2  # not rigid
    t[4, 0, 1] = np.nan
    return t


@pytest.mark.parametrize("small", [True, False])
def test_numpy_and_compiled_packing_agree(
    small: bool, rng: np.random.Generator, monkeypatch: pytest.MonkeyPatch
) -> None:
    t = _transforms(rng, 9)
    point = rng.normal(size=3)
    packed_c, report_c = np.empty((9, 12)), np.empty((9, 3))
    _pack.pack_poses(t, point, packed_c, report_c)
    rot_c, rep_rc = np.empty((9, 9)), np.empty((9, 2))
    rot = np.ascontiguousarray(t[:, :3, :3])
    _pack.pack_rotations(rot, rot_c, rep_rc)
    monkeypatch.setattr(compiling, "SMALL_WORK", 10**6 if small else -1)
    monkeypatch.setattr(compiling, "_warm", set())
    monkeypatch.setattr(compiling, "_on_disk", set())
    monkeypatch.setattr(compiling, "_cached", lambda d: False)
    packed, report = np.empty((9, 12)), np.empty((9, 3))
    _pack.pack_poses_into(t, point, packed, report)
    rotp, rep_r = np.empty((9, 9)), np.empty((9, 2))
    _pack.pack_rotations_into(rot, rotp, rep_r)
    ok = np.ones(9, dtype=bool)
    ok[4] = False
    np.testing.assert_allclose(packed[ok], packed_c[ok], rtol=0, atol=1e-15)
    np.testing.assert_allclose(report[ok], report_c[ok], rtol=0, atol=1e-14)
    np.testing.assert_allclose(rotp[ok], rot_c[ok], rtol=0, atol=0)
    np.testing.assert_allclose(rep_r[ok], rep_rc[ok], rtol=0, atol=1e-14)
    assert not (report[4, :2] <= 1.0).all()  # NaN shows in the report


def test_a_small_batch_runs_the_reference_while_the_solver_is_cold(
    panda: ak.Skeleton, monkeypatch: pytest.MonkeyPatch
) -> None:
    q = np.random.default_rng(5).uniform(panda.lower, panda.upper, (4, panda.dof))
    targets = panda.joint_to_world(q, "panda_hand_tcp")
    want = ak.ik.solve(panda, ak.ik.Pose("panda_hand_tcp", targets), backend="numpy")
    compiled = ak.ik.solve(panda, ak.ik.Pose("panda_hand_tcp", targets), backend="numba")
    monkeypatch.setattr(compiling, "SMALL_WORK", 10**6)
    monkeypatch.setattr(compiling, "_warm", set())
    monkeypatch.setattr(compiling, "_on_disk", set())
    monkeypatch.setattr(compiling, "_cached", lambda d: False)
    calls: list[int] = []
    from animkit.ik import _compiled

    real = _compiled.solve
    monkeypatch.setattr(_compiled, "solve", lambda *a: calls.append(1) or real(*a))
    got = ak.ik.solve(panda, ak.ik.Pose("panda_hand_tcp", targets))
    assert calls == []  # the reference ran
    np.testing.assert_allclose(got.params, want.params, rtol=0, atol=1e-9)  # packing rounds
    assert got.converged.all()
    np.testing.assert_allclose(got.params, compiled.params, atol=1e-6)
