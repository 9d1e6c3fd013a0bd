"""Joint types: construction, validation, primitives and default parameter names."""

from __future__ import annotations

import math

import numpy as np
import pytest

from animkit.errors import InputError
from animkit.skeleton import (
    Ball,
    BallExp,
    BVHChannels,
    Fixed,
    Free,
    Mimic,
    Prismatic,
    Revolute,
    Skeleton,
    Universal,
)
from animkit.skeleton.joints import EULER_ORDERS


def test_axes_are_normalized() -> None:
    assert Revolute((0, 3, 4)).axis == pytest.approx((0, 0.6, 0.8))
    assert Prismatic([2, 0, 0]).axis == (1.0, 0.0, 0.0)
    u = Universal((0, 0, 5), (1, 1, 0))
    assert u.axis1 == (0.0, 0.0, 1.0)
    assert u.axis2 == pytest.approx((math.sqrt(0.5), math.sqrt(0.5), 0.0))


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: Revolute((0, 0, 0)), "Revolute axis: expected a non-zero axis, found (0, 0, 0)"),
        (lambda: Revolute((0, math.nan, 1)), "Revolute axis: expected finite numbers"),
        (lambda: Prismatic((0, math.inf, 1)), "Prismatic axis: expected finite numbers"),
        (lambda: Prismatic((1, 0)), "Prismatic axis: expected 3 numbers, found 2"),
        (lambda: Revolute("xyz"), "Revolute axis: expected 3 numbers, found 'xyz'"),
        (lambda: Universal((1, 0, 0), (0, 0, 0)), "Universal axis2: expected a non-zero axis"),
        (lambda: Universal((1, 0, 0), (-2, 0, 0)), "expected two non-parallel axes"),
    ],
)
def test_bad_axes_are_refused(make, message) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(InputError, match=message.replace("(", r"\(").replace(")", r"\)")):
        make()


@pytest.mark.parametrize("order", ["ZZX", "zxy", "XY", "XYZX", "ABC", 3])
def test_bad_euler_orders_are_refused(order: object) -> None:
    with pytest.raises(InputError, match=r"Ball order: expected an Euler order, one of XYZ, "):
        Ball(order)  # type: ignore[arg-type]
    with pytest.raises(InputError, match=r"Free order: expected an Euler order"):
        Free(order)  # type: ignore[arg-type]


@pytest.mark.parametrize("order", EULER_ORDERS)
def test_every_euler_order_is_three_rotations_in_order(order: str) -> None:
    prims = Ball(order).primitives
    assert [p.kind for p in prims] == ["rotate"] * 3
    assert [p.param for p in prims] == [0, 1, 2]
    for prim, letter in zip(prims, order, strict=True):
        assert prim.axis == tuple(float(c == letter) for c in "XYZ")


def test_channels_validation_and_spelling() -> None:
    ch = BVHChannels(["xposition", "YROTATION", "Xrotation"])
    assert ch.channels == ("Xposition", "Yrotation", "Xrotation")
    assert ch.dof == 3
    assert [p.kind for p in ch.primitives] == ["translate", "rotate", "rotate"]
    with pytest.raises(
        InputError,
        match=r"BVHChannels\[1\]: expected one of Xposition, Yposition, "
        r"Zposition, Xrotation, Yrotation, Zrotation, found 'Wrotation'",
    ):
        BVHChannels(["Xposition", "Wrotation"])
    with pytest.raises(InputError, match="expected a sequence of channel names, found the string"):
        BVHChannels("Xrotation")
    assert BVHChannels([]).dof == 0


def test_default_parameter_names() -> None:
    joints = [
        Free("ZXY"),
        Ball("YXZ"),
        Revolute((0, 0, 1)),
        Prismatic((1, 0, 0)),
        Universal((1, 0, 0), (0, 1, 0)),
        BallExp(),
        Fixed(),
        BVHChannels(["Zrotation", "Xposition", "Zrotation", "Zrotation"]),
        Ball("ZXZ"),
    ]
    names = ["Hips", "Chest", "Knee", "Slide", "Wrist", "Neck", "End", "Odd", "Euler"]
    sk = Skeleton(names, list(range(-1, len(names) - 1)), np.zeros((len(names), 3)), joints)
    assert sk.param_names == (
        "Hips.tx", "Hips.ty", "Hips.tz", "Hips.rz", "Hips.rx", "Hips.ry",
        "Chest.ry", "Chest.rx", "Chest.rz",
        "Knee.rz",
        "Slide.tx",
        "Wrist.r1", "Wrist.r2",
        "Neck.rx", "Neck.ry", "Neck.rz",
        "Odd.rz", "Odd.tx", "Odd.rz_2", "Odd.rz_3",
        "Euler.rz", "Euler.rx", "Euler.rz_2",
    )  # fmt: skip
    # the names of earlier releases still answer, as aliases
    former = ["Hips.z", "Chest.y", "Knee.angle", "Slide.offset", "Wrist.angle1", "Odd.z_2"]
    assert [sk.param_index(n) for n in former] == [3, 6, 9, 10, 11, 18]
    assert sk.dof == 23
    assert sk.param_slice("Wrist") == slice(11, 13)
    assert sk.param_slice("End") == slice(16, 16)


def test_mimic_validation() -> None:
    m = Mimic(Revolute((0, 0, 1)), "a.rz", 2, -1)
    assert (m.master, m.multiplier, m.offset, m.dof) == (("a.rz",), (2.0,), (-1.0,), 0)
    u = Mimic(Universal((1, 0, 0), (0, 1, 0)), ["a", "b"], [1, -1], 0.5)
    assert u.multiplier == (1.0, -1.0) and u.offset == (0.5, 0.5)
    with pytest.raises(InputError, match=r"Mimic master: expected 2 parameter name\(s\)"):
        Mimic(Universal((1, 0, 0), (0, 1, 0)), "a")
    with pytest.raises(InputError, match="Mimic: expected a joint type with parameters of one "):
        Mimic(BallExp(), ["a", "b", "c"])
    with pytest.raises(InputError, match="Mimic: expected a joint type"):
        Mimic(Fixed(), [])
    with pytest.raises(InputError, match="Mimic: expected a joint type"):
        Mimic(Mimic(Revolute((1, 0, 0)), "a"), "b")  # type: ignore[arg-type]
    with pytest.raises(InputError, match=r"Mimic multiplier: expected 1 finite number\(s\)"):
        Mimic(Revolute((1, 0, 0)), "a", math.nan)
    with pytest.raises(InputError, match=r"Mimic offset: expected numbers, found \['x'\]"):
        Mimic(Revolute((1, 0, 0)), "a", 1.0, ["x"])


def test_joint_types_are_immutable_values() -> None:
    r = Revolute((0, 0, 2))
    assert r == Revolute((0, 0, 1))
    assert hash(r) == hash(Revolute((0, 0, 1)))
    with pytest.raises(AttributeError):
        r.axis = (1, 0, 0)  # type: ignore[misc]
