"""Analytic Jacobians vs finite differences (tests/fd.py) and vs the numpy reference."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from skeleton_cases import (
    JOINT_CASES,
    assert_jacobian_matches_fd,
    mixed_skeleton,
    single_joint_skeleton,
    skeletons,
)

from animkit.skeleton import (
    BallExp,
    JointType,
    Mimic,
    Prismatic,
    Revolute,
    Skeleton,
    SkeletonBuilder,
    Universal,
)
from animkit.skeleton._reference import jacobian_reference

CASES: dict[str, JointType] = {
    **JOINT_CASES,
    "mimic-revolute": Mimic(Revolute((0.2, 0.3, -1.0)), "master.y", -1.5, 0.4),
    "mimic-prismatic": Mimic(Prismatic((0, 1, 0)), "master.x", 0.25),
    "mimic-universal": Mimic(Universal((0, 0, 1), (1, 1, 0)), ("master.z", "master.x"), (2, -1)),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_joint_type_jacobian_vs_finite_differences(case: str, rng: np.random.Generator) -> None:
    sk = single_joint_skeleton(CASES[case], rng)
    p = rng.uniform(-2.5, 2.5, size=(6, sk.dof))
    for joint in ("joint", "child"):
        assert_jacobian_matches_fd(sk, p, joint, rng.normal(size=3))
        assert_jacobian_matches_fd(sk, p, joint, np.zeros(3))
        np.testing.assert_allclose(
            sk.jacobian(p, joint, (0.3, 0.1, -0.2)),
            jacobian_reference(sk, p, joint, (0.3, 0.1, -0.2)),
            rtol=0,
            atol=1e-13,
        )


@pytest.mark.parametrize(
    "angle", [0.0, 1e-12, 1e-7, 1e-4, 0.00999, 0.01, 0.01001, 0.5, 3.0, np.pi, 6.0, 10.0]
)
def test_exp_map_jacobian_at_every_angle(angle: float, rng: np.random.Generator) -> None:
    """BallExp uses the exact derivative of the exp map, including near zero and pi."""
    sk = single_joint_skeleton(BallExp(), rng)
    axes = rng.normal(size=(5, 3))
    p = np.concatenate(
        [rng.normal(size=(5, 3)), angle * axes / np.linalg.norm(axes, axis=-1, keepdims=True)],
        axis=-1,
    )
    assert_jacobian_matches_fd(sk, p, "child", rng.normal(size=3), h=1e-5, tol=1e-8)
    if angle >= 0.01:  # the reference's formula divides by the squared angle
        np.testing.assert_allclose(
            sk.jacobian(p, "child", (0.1, 0.2, 0.3)),
            jacobian_reference(sk, p, "child", (0.1, 0.2, 0.3)),
            rtol=0,
            atol=1e-12,
        )


def test_exp_map_jacobian_at_zero_is_the_identity_of_angular_rates() -> None:
    sk = SkeletonBuilder().add("b", BallExp()).build()
    np.testing.assert_allclose(sk.jacobian(np.zeros(3), "b")[3:], np.eye(3), atol=0)
    np.testing.assert_allclose(sk.jacobian(np.zeros(3), "b", (1, 0, 0))[:3, 1], (0, 0, -1))


def test_whole_skeleton_jacobians_vs_finite_differences(rng: np.random.Generator) -> None:
    sk = mixed_skeleton(rng)
    p = rng.uniform(-2, 2, size=(4, sk.dof))
    for joint in sk.names:
        assert_jacobian_matches_fd(sk, p, joint, rng.normal(size=3))


def test_columns_of_parameters_that_do_not_move_the_joint_are_zero(
    rng: np.random.Generator,
) -> None:
    sk = mixed_skeleton(rng)
    p = rng.uniform(-2, 2, size=(3, sk.dof))
    jac = sk.jacobian(p, "Head", (0.1, 0.1, 0.1))
    moving = set()
    for j in sk.ancestors("Head"):
        moving.update(range(sk.param_slice(j).start, sk.param_slice(j).stop))
    for k in range(sk.dof):
        if k not in moving:
            assert np.all(jac[..., k] == 0.0), sk.param_names[k]
    # a mimic joint's motion lands in its master's column
    jac = sk.jacobian(p, "RightLeg", (0, -0.4, 0))
    assert np.abs(jac[..., sk.param_index("LeftLeg.angle")]).min() > 0
    assert np.all(jac[..., sk.param_slice("LeftLeg")] != 0)


def test_mimic_column_is_the_multiplier_times_the_independent_joint(
    rng: np.random.Generator,
) -> None:
    """Same chain with the mimic replaced by its own parameter: column scaled exactly."""
    axis = (0.3, -0.2, 0.9)
    mimic = (
        SkeletonBuilder()
        .add("a", Revolute((1, 0, 0)))
        .add("b", Mimic(Revolute(axis), "a.angle", -2.5, 0.3), parent="a", offset=(0, 0, 1))
        .add("c", parent="b", offset=(0.5, 0, 0))
        .build()
    )
    free = (
        SkeletonBuilder()
        .add("a", Revolute((1, 0, 0)))
        .add("b", Revolute(axis), parent="a", offset=(0, 0, 1))
        .add("c", parent="b", offset=(0.5, 0, 0))
        .build()
    )
    q = rng.uniform(-2, 2, size=(5, 1))
    expanded = np.concatenate([q, -2.5 * q + 0.3], axis=-1)
    np.testing.assert_allclose(mimic.fk(q), free.fk(expanded), atol=1e-15)
    jf = free.jacobian(expanded, "c")
    np.testing.assert_allclose(
        mimic.jacobian(q, "c")[..., 0], jf[..., 0] - 2.5 * jf[..., 1], rtol=0, atol=1e-14
    )


@given(skeletons(), st.integers(0, 2**32 - 1))
def test_random_skeleton_jacobians_match_the_reference(sk: Skeleton, seed: int) -> None:
    rng = np.random.default_rng(seed)
    p = rng.uniform(-3, 3, size=(2, sk.dof))
    point = rng.normal(size=3)
    for j in range(sk.num_joints):
        np.testing.assert_allclose(
            sk.jacobian(p, j, point), jacobian_reference(sk, p, j, point), rtol=0, atol=1e-12
        )


def test_jacobian_of_a_long_batch_spans_several_kernel_blocks(rng: np.random.Generator) -> None:
    sk = mixed_skeleton(rng)
    p = rng.uniform(-2, 2, size=(203, sk.dof))
    point = rng.normal(size=(203, 3))
    np.testing.assert_allclose(
        sk.jacobian(p, "Follower", point),
        np.stack([jacobian_reference(sk, p[i], "Follower", point[i]) for i in range(203)]),
        rtol=0,
        atol=1e-13,
    )
