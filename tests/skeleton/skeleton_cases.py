"""Skeletons and joint types shared by the skeleton tests, and the derivative checks."""

from __future__ import annotations

import numpy as np
from fd import assert_derivative
from hypothesis import strategies as st
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from animkit.skeleton import (
    Ball,
    BallExp,
    BVHChannels,
    Fixed,
    Free,
    JointType,
    Mimic,
    Prismatic,
    Revolute,
    Skeleton,
    SkeletonBuilder,
    Universal,
)

#: One of every joint type (and the variants that take different code paths).
JOINT_CASES: dict[str, JointType] = {
    "revolute-oblique": Revolute((0.3, -0.5, 0.8)),
    "revolute-minus-y": Revolute((0, -1, 0)),
    "revolute-x": Revolute((2, 0, 0)),
    "prismatic-oblique": Prismatic((1, 2, -2)),
    "prismatic-z": Prismatic((0, 0, 1)),
    "prismatic-minus-x": Prismatic((-1, 0, 0)),
    "universal": Universal((1, 0, 0), (0.2, 1, 0.3)),
    "ball-zxy": Ball("ZXY"),
    "ball-xyz": Ball("XYZ"),
    "ball-yzx": Ball("YZX"),
    "ball-zyz": Ball("ZYZ"),
    "ball-exp": BallExp(),
    "fixed": Fixed(),
    "free-zyx": Free("ZYX"),
    "free-yxz": Free("YXZ"),
    "channels-6": BVHChannels(
        ["Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"]
    ),
    "channels-mixed": BVHChannels(["Yrotation", "Zposition", "Xrotation", "Xposition"]),
}


def random_rigid(rng: np.random.Generator, scale: float = 0.5) -> NDArray[np.float64]:
    """A random rigid 4x4 transform (rotation from a random rotation vector)."""
    out = np.eye(4)
    out[:3, :3] = Rotation.from_rotvec(rng.normal(size=3)).as_matrix()
    out[:3, 3] = rng.normal(scale=scale, size=3)
    return out


def single_joint_skeleton(joint: JointType, rng: np.random.Generator) -> Skeleton:
    """The joint under test ("joint") between a Ball root ("master", whose parameters a
    Mimic follows) and a Fixed "child", all under random rest offsets."""
    return (
        SkeletonBuilder()
        .add("master", Ball("XYZ"), offset=random_rigid(rng))
        .add("joint", joint, parent="master", offset=random_rigid(rng))
        .add("child", Fixed(), parent="joint", offset=random_rigid(rng))
        .build()
    )


def mixed_skeleton(rng: np.random.Generator) -> Skeleton:
    """A branched figure with every joint type, two roots and mimic joints."""
    b = SkeletonBuilder()
    b.add("Hips", Free("ZXY"), offset=(0.0, 0.9, 0.0))
    b.add("Spine", Ball("ZXY"), parent="Hips", offset=random_rigid(rng))
    b.add("Neck", BallExp(), parent="Spine", offset=random_rigid(rng))
    b.add("Head", Fixed(), parent="Neck", offset=(0.0, 0.2, 0.0))
    b.add(
        "LeftUpLeg",
        BVHChannels(["Zrotation", "Xrotation", "Yrotation"]),
        parent="Hips",
        offset=(0.1, -0.05, 0.0),
    )
    b.add(
        "LeftLeg",
        Revolute((1, 0, 0)),
        parent="LeftUpLeg",
        offset=(0, -0.45, 0),
        lower=0.0,
        upper=2.6,
    )
    b.add("LeftFoot", Universal((1, 0, 0), (0, 0, 1)), parent="LeftLeg", offset=random_rigid(rng))
    b.add("RightUpLeg", Ball("XZY"), parent="Hips", offset=(-0.1, -0.05, 0.0))
    b.add(
        "RightLeg",
        Mimic(Revolute((1, 0.1, 0)), "LeftLeg.angle", 0.5, 0.2),
        parent="RightUpLeg",
        offset=(0, -0.45, 0),
    )
    b.add("Slider", Prismatic((0.3, 0.4, 0.5)), parent="RightLeg", offset=random_rigid(rng))
    b.add(
        "Follower",
        Mimic(
            Universal((0, 1, 0), (1, 0, 1)), ("Spine.z", "Slider.offset"), (-1.0, 2.0), (0.1, -0.3)
        ),
        parent="Slider",
        offset=random_rigid(rng),
    )
    b.add(
        "Prop",
        BVHChannels(["Xposition", "Zposition", "Yrotation", "Yposition"]),
        offset=random_rigid(rng),
    )
    b.add("PropTip", Revolute((0, 0, -1)), parent="Prop", offset=random_rigid(rng))
    return b.build()


def skew(v: NDArray[np.float64]) -> NDArray[np.float64]:
    """(..., 3) -> (..., 3, 3) cross-product matrices."""
    z = np.zeros(v.shape[:-1])
    return np.stack(
        [
            np.stack([z, -v[..., 2], v[..., 1]], -1),
            np.stack([v[..., 2], z, -v[..., 0]], -1),
            np.stack([-v[..., 1], v[..., 0], z], -1),
        ],
        -2,
    )


def assert_jacobian_matches_fd(
    sk: Skeleton,
    p: NDArray[np.float64],
    joint: str | int,
    point: NDArray[np.float64],
    h: float = 1e-6,
    tol: float = 1e-7,
) -> None:
    """The analytic Jacobian vs central differences of the point and of the rotation.

    Linear rows: d(point in world)/dp. Angular rows: dR/dp_k must equal [w_k]x R.
    """
    jac = sk.jacobian(p, joint, point)
    assert_derivative(
        lambda q: sk.points(q, joint, point),
        lambda q: sk.jacobian(q, joint, point)[..., :3, :],
        p,
        h=h,
        rtol=tol,
        atol=tol,
    )

    def rotation(q: NDArray[np.float64]) -> NDArray[np.float64]:
        return sk.joint_to_world(q, joint)[..., :3, :3]

    def rotation_derivative(q: NDArray[np.float64]) -> NDArray[np.float64]:
        w = np.swapaxes(sk.jacobian(q, joint, point)[..., 3:, :], -1, -2)  # (..., P, 3)
        d = skew(w) @ rotation(q)[..., None, :, :]  # (..., P, 3, 3)
        return np.moveaxis(d, -3, -1)

    assert_derivative(rotation, rotation_derivative, p, h=h, rtol=tol, atol=tol)
    assert jac.shape == (*p.shape[:-1], 6, sk.dof)


JOINT_CHOICES: list[JointType] = [
    *JOINT_CASES.values(),
    Mimic(Revolute((0, 1, 1)), "m.x"),
    Mimic(Prismatic((1, 0, 0)), "m.z", -2.0),
]


@st.composite
def skeletons(draw: st.DrawFn) -> Skeleton:
    """Random trees of random joint types under random rigid offsets, with a Ball master."""
    n = draw(st.integers(1, 7))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    parents = [-1] + [draw(st.integers(-1, j)) for j in range(n)]
    joints = [Ball("XYZ")] + [draw(st.sampled_from(JOINT_CHOICES)) for _ in range(n)]
    offsets = np.stack([random_rigid(rng) for _ in range(n + 1)])
    names = ["m"] + [f"j{j}" for j in range(n)]
    return Skeleton(names, parents, offsets, joints)
