"""Forward kinematics: every joint type vs SciPy's rotations, the compiled kernels vs the
numpy reference, rest poses, batches, points."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation
from skeleton_cases import JOINT_CASES, mixed_skeleton, single_joint_skeleton, skeletons

from animkit.errors import InputError
from animkit.skeleton import (
    Ball,
    BallExp,
    BVHChannels,
    Fixed,
    Free,
    JointType,
    Motion,
    Prismatic,
    Revolute,
    Skeleton,
    Universal,
)
from animkit.skeleton._kernels import sincos_array
from animkit.skeleton._reference import fk_reference
from animkit.skeleton.joints import EULER_ORDERS


def _rot(matrix: NDArray[np.float64]) -> NDArray[np.float64]:
    out = np.zeros((*matrix.shape[:-2], 4, 4))
    out[..., :3, :3] = matrix
    out[..., 3, 3] = 1.0
    return out


def _trans(v: NDArray[np.float64]) -> NDArray[np.float64]:
    out = np.zeros((*v.shape[:-1], 4, 4))
    out[..., :, :] = np.eye(4)
    out[..., :3, 3] = v
    return out


def expected_motion(joint: JointType, q: NDArray[np.float64]) -> NDArray[np.float64]:
    """The joint's motion (local transform without the offset), from SciPy: (N, 4, 4)."""
    n = q.shape[0]
    if isinstance(joint, Revolute):
        return _rot(Rotation.from_rotvec(q[:, :1] * np.asarray(joint.axis)).as_matrix())
    if isinstance(joint, Prismatic):
        return _trans(q[:, :1] * np.asarray(joint.axis))
    if isinstance(joint, Universal):
        r1 = Rotation.from_rotvec(q[:, :1] * np.asarray(joint.axis1))
        r2 = Rotation.from_rotvec(q[:, 1:2] * np.asarray(joint.axis2))
        return _rot((r1 * r2).as_matrix())
    if isinstance(joint, Ball):  # upper case: intrinsic rotations, as BVH applies them
        return _rot(Rotation.from_euler(joint.order, q).as_matrix())
    if isinstance(joint, BallExp):
        return _rot(Rotation.from_rotvec(q).as_matrix())
    if isinstance(joint, Fixed):
        return np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
    if isinstance(joint, Free):
        return _trans(q[:, :3]) @ _rot(Rotation.from_euler(joint.order, q[:, 3:]).as_matrix())
    if isinstance(joint, BVHChannels):
        out = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
        for i, ch in enumerate(joint.channels):
            axis = np.eye(3)["XYZ".index(ch[0])]
            if ch.endswith("position"):
                out = out @ _trans(q[:, i : i + 1] * axis)
            else:
                out = out @ _rot(Rotation.from_rotvec(q[:, i : i + 1] * axis).as_matrix())
        return out
    raise AssertionError(joint)


@pytest.mark.parametrize("case", sorted(JOINT_CASES))
def test_each_joint_type_vs_scipy(case: str, rng: np.random.Generator) -> None:
    joint = JOINT_CASES[case]
    sk = single_joint_skeleton(joint, rng)
    p = rng.uniform(-3, 3, size=(9, sk.dof))
    local = sk.offsets[1] @ expected_motion(joint, p[:, sk.param_slice("joint")])
    np.testing.assert_allclose(sk.local_transforms(p)[:, 1], local, rtol=0, atol=1e-13)
    master = sk.offsets[0] @ expected_motion(Ball("XYZ"), p[:, :3])
    fk = sk.fk(p)
    np.testing.assert_allclose(fk[:, 0], master, rtol=0, atol=1e-13)
    np.testing.assert_allclose(fk[:, 1], master @ local, rtol=0, atol=1e-13)
    np.testing.assert_allclose(fk[:, 2], master @ local @ sk.offsets[2], rtol=0, atol=1e-13)


@pytest.mark.parametrize("order", EULER_ORDERS)
def test_every_euler_order_vs_scipy(order: str, rng: np.random.Generator) -> None:
    sk = Skeleton(["j"], [-1], [(0, 0, 0)], [Ball(order)])
    p = rng.uniform(-np.pi, np.pi, size=(20, 3))
    np.testing.assert_allclose(
        sk.fk(p)[:, 0, :3, :3], Rotation.from_euler(order, p).as_matrix(), rtol=0, atol=1e-14
    )


def test_mimic_joints_follow_their_masters(rng: np.random.Generator) -> None:
    sk = mixed_skeleton(rng)
    p = rng.uniform(-2, 2, size=(6, sk.dof))
    right_leg = sk.joint_index("RightLeg")
    q = 0.5 * p[:, sk.param_index("LeftLeg.angle")] + 0.2
    axis = np.array([1, 0.1, 0]) / np.hypot(1, 0.1)
    expected = sk.offsets[right_leg] @ _rot(Rotation.from_rotvec(q[:, None] * axis).as_matrix())
    np.testing.assert_allclose(sk.local_transforms(p)[:, right_leg], expected, atol=1e-14)
    follower = sk.joint_index("Follower")
    q1 = -p[:, sk.param_index("Spine.z")] + 0.1
    q2 = 2.0 * p[:, sk.param_index("Slider.offset")] - 0.3
    r = Rotation.from_rotvec(q1[:, None] * [0, 1, 0]) * Rotation.from_rotvec(
        q2[:, None] * np.array([1, 0, 1]) / np.sqrt(2)
    )
    expected = sk.offsets[follower] @ _rot(r.as_matrix())
    np.testing.assert_allclose(sk.local_transforms(p)[:, follower], expected, atol=1e-14)


@pytest.mark.parametrize("batch", [(), (1,), (7,), (2, 3), (70,)])
def test_compiled_fk_matches_numpy_reference(
    batch: tuple[int, ...], rng: np.random.Generator
) -> None:
    sk = mixed_skeleton(rng)
    p = rng.uniform(-3, 3, size=(*batch, sk.dof))
    out = sk.fk(p)
    assert out.shape == (*batch, sk.num_joints, 4, 4)
    np.testing.assert_allclose(out, fk_reference(sk, p), rtol=0, atol=1e-13)


def test_large_angles_match_the_reference(rng: np.random.Generator) -> None:
    sk = mixed_skeleton(rng)
    for magnitude in (50.0, 4e5, 6e5, 1e9):
        p = rng.uniform(-magnitude, magnitude, size=(40, sk.dof))
        p[:, sk.param_slice("Neck")] = rng.normal(size=(40, 3))  # keep the exp map sane
        p[:, sk.param_slice("Hips")][:, :3] = 0.0
        tol = 1e-13 + 1e-14 * magnitude  # both sides round q to its ulp, ~1e-16 * magnitude
        np.testing.assert_allclose(
            sk.fk(p)[..., :3, :3], fk_reference(sk, p)[..., :3, :3], rtol=0, atol=tol
        )


def test_kernel_sine_and_cosine_match_numpy(rng: np.random.Generator) -> None:
    x = np.concatenate(
        [
            rng.uniform(-4, 4, 20000),
            rng.uniform(-1e3, 1e3, 20000),
            rng.uniform(-6e5, 6e5, 20000),
            rng.uniform(-1e15, 1e15, 1000),
            np.arange(-3000, 3000) * (np.pi / 4),
            [0.0, -0.0, 1e-300, 5e-324, np.pi, -np.pi / 2],
        ]
    )
    s, c = np.empty_like(x), np.empty_like(x)
    sincos_array(x, s, c)
    np.testing.assert_allclose(s, np.sin(x), rtol=0, atol=2.3e-16)
    np.testing.assert_allclose(c, np.cos(x), rtol=0, atol=2.3e-16)
    s, c = np.empty(3), np.empty(3)
    sincos_array(np.array([np.nan, np.inf, -np.inf]), s, c)
    assert np.isnan(s).all() and np.isnan(c).all()


@given(skeletons())
def test_rest_pose_gives_rest_transforms(sk: Skeleton) -> None:
    """With every parameter zero, joint_to_world is the product of the rest offsets."""
    expected = np.empty((sk.num_joints, 4, 4))
    for j in range(sk.num_joints):
        par = int(sk.parents[j])
        expected[j] = sk.offsets[j] if par < 0 else expected[par] @ sk.offsets[j]
    np.testing.assert_allclose(sk.fk(sk.rest), expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sk.fk(np.zeros((3, sk.dof))), np.stack([expected] * 3), atol=1e-12)
    np.testing.assert_allclose(sk.local_transforms(sk.rest), sk.offsets, rtol=0, atol=1e-15)


@given(skeletons(), st.integers(0, 2**32 - 1))
def test_random_skeletons_match_the_reference(sk: Skeleton, seed: int) -> None:
    p = np.random.default_rng(seed).uniform(-3, 3, size=(3, sk.dof))
    np.testing.assert_allclose(sk.fk(p), fk_reference(sk, p), rtol=0, atol=1e-12)


def test_batch_agrees_with_single_poses(rng: np.random.Generator) -> None:
    sk = mixed_skeleton(rng)
    p = rng.uniform(-2, 2, size=(2, 35, sk.dof))
    point = np.array([0.1, -0.2, 0.3])
    fk = sk.fk(p)
    pts = sk.points(p, "Follower", point)
    jac = sk.jacobian(p, "Follower", point)
    for idx in np.ndindex(2, 35):
        np.testing.assert_array_equal(sk.fk(p[idx]), fk[idx])
        np.testing.assert_array_equal(sk.points(p[idx], "Follower", point), pts[idx])
        np.testing.assert_array_equal(sk.jacobian(p[idx], "Follower", point), jac[idx])
    assert sk.fk(p[0, 0]).shape == (sk.num_joints, 4, 4)
    assert sk.points(p[0, 0], 3).shape == (3,)
    assert sk.jacobian(p[0, 0], 3).shape == (6, sk.dof)


def test_points_and_chain_transforms_agree_with_fk(rng: np.random.Generator) -> None:
    sk = mixed_skeleton(rng)
    p = rng.uniform(-2, 2, size=(5, sk.dof))
    fk = sk.fk(p)
    local = rng.normal(size=(5, 3))
    for j, name in enumerate(sk.names):
        np.testing.assert_allclose(sk.joint_to_world(p, name), fk[:, j], rtol=0, atol=1e-14)
        world = np.einsum("nab,nb->na", fk[:, j, :3, :3], local) + fk[:, j, :3, 3]
        np.testing.assert_allclose(sk.points(p, j, local), world, rtol=0, atol=1e-14)
        np.testing.assert_allclose(sk.points(p, j), fk[:, j, :3, 3], rtol=0, atol=1e-14)
        x, jac = sk.points_and_jacobian(p, j, local)
        np.testing.assert_array_equal(x, sk.points(p, j, local))
        np.testing.assert_array_equal(jac, sk.jacobian(p, j, local))
    # local transforms compose to the world transforms
    loc = sk.local_transforms(p)
    for j in range(sk.num_joints):
        par = int(sk.parents[j])
        expected = loc[:, j] if par < 0 else fk[:, par] @ loc[:, j]
        np.testing.assert_allclose(fk[:, j], expected, rtol=0, atol=1e-14)


def test_points_broadcast_against_poses(rng: np.random.Generator) -> None:
    sk = mixed_skeleton(rng)
    p = rng.uniform(-2, 2, size=sk.dof)
    many = rng.normal(size=(4, 3))
    x = sk.points(p, "Head", many)
    assert x.shape == (4, 3)
    for i in range(4):
        np.testing.assert_array_equal(x[i], sk.points(p, "Head", many[i]))
    assert sk.jacobian(p, "Head", many).shape == (4, 6, sk.dof)
    ps = rng.uniform(-2, 2, size=(3, 1, sk.dof))
    assert sk.points(ps, "Head", many).shape == (3, 4, 3)
    msg = "point: batch shape (5,) does not broadcast with the poses' batch shape (3,)"
    with pytest.raises(InputError, match=re.escape(msg)):
        sk.points(ps[:, 0], "Head", rng.normal(size=(5, 3)))


def test_bad_poses_and_points_are_refused(rng: np.random.Generator) -> None:
    sk = mixed_skeleton(rng)
    with pytest.raises(
        InputError,
        match=re.escape(f"p: expected shape (..., {sk.dof}) (one value per parameter), found (3,)"),
    ):
        sk.fk(np.zeros(3))
    with pytest.raises(InputError, match=re.escape(f"found ({sk.dof}, 2)")):
        sk.jacobian(np.zeros((sk.dof, 2)), 0)
    with pytest.raises(InputError, match=re.escape("p: expected shape")):
        sk.fk(1.0)
    with pytest.raises(InputError, match=re.escape("p: expected numbers of shape")):
        sk.fk(["a"] * sk.dof)
    with pytest.raises(
        InputError, match=re.escape("point: expected shape (3,) or (..., 3), found (2,)")
    ):
        sk.points(np.zeros(sk.dof), 0, (1.0, 2.0))


def test_any_array_layout_is_accepted(rng: np.random.Generator) -> None:
    sk = mixed_skeleton(rng)
    p = rng.uniform(-2, 2, size=(8, 2 * sk.dof))[:, ::2]  # not contiguous
    frozen = p.copy()
    frozen.flags.writeable = False
    expected = sk.fk(np.ascontiguousarray(p))
    np.testing.assert_array_equal(sk.fk(p), expected)
    np.testing.assert_array_equal(sk.fk(frozen), expected)
    np.testing.assert_array_equal(
        sk.fk(p.astype(np.float32)), sk.fk(p.astype(np.float32).astype(float))
    )
    np.testing.assert_array_equal(sk.fk(p.tolist()), expected)
    np.testing.assert_array_equal(sk.clamp_to_limits(p), np.clip(p, sk.lower, sk.upper))


def test_motion_positions_come_from_fk(rng: np.random.Generator) -> None:
    sk = mixed_skeleton(rng)
    params = rng.uniform(-1, 1, size=(12, sk.dof))
    motion = Motion(sk, params, 1 / 30)
    np.testing.assert_array_equal(motion.positions(), sk.fk(params)[..., :3, 3])
    assert motion.joint_to_world().shape == (12, sk.num_joints, 4, 4)
