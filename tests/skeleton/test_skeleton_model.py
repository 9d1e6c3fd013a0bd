"""The Skeleton's layout, validation, immutability, and the SkeletonBuilder."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from animkit.errors import InputError, UnknownNameError
from animkit.skeleton import (
    Ball,
    Fixed,
    Free,
    Mimic,
    Prismatic,
    Revolute,
    Skeleton,
    SkeletonBuilder,
)


def arm() -> Skeleton:
    return Skeleton(
        ["base", "shoulder", "elbow", "hand"],
        [-1, 0, 1, 2],
        [(0, 0, 0), (0, 0, 0.3), (0, 0, 0.4), (0, 0, 0.3)],
        [Fixed(), Ball("XYZ"), Revolute((0, 1, 0)), Fixed()],
        lower=[-1, -2, -3, 0],
        upper=[1, 2, 3, 2.5],
        rest=[0, 0, 0, 0.5],
    )


def test_layout_attributes() -> None:
    sk = arm()
    assert sk.names == sk.joint_names == ("base", "shoulder", "elbow", "hand")
    assert sk.num_joints == 4 and sk.dof == 4
    assert sk.param_names == ("shoulder.rx", "shoulder.ry", "shoulder.rz", "elbow.ry")
    assert sk.parents.tolist() == [-1, 0, 1, 2]
    assert sk.parents.dtype == np.int64
    assert sk.offsets.shape == (4, 4, 4)
    np.testing.assert_array_equal(sk.offsets[2, :3, 3], (0, 0, 0.4))
    np.testing.assert_array_equal(sk.lower, [-1, -2, -3, 0])
    np.testing.assert_array_equal(sk.rest, [0, 0, 0, 0.5])
    assert sk.param_slice("shoulder") == slice(0, 3)
    assert sk.param_slice(2) == slice(3, 4)
    assert sk.param_joint.tolist() == [1, 1, 1, 2]
    assert sk.joint_index("elbow") == 2 and sk.joint_index(-1) == 3
    assert sk.param_index("elbow.ry") == sk.param_index("elbow.angle") == 3
    assert sk.ancestors("hand") == (0, 1, 2, 3)
    assert sk.roots == (0,)
    assert isinstance(sk.joints[1], Ball)
    assert "4 joints, 4 parameters" in repr(sk)


def test_default_limits_and_rest() -> None:
    sk = Skeleton(["a"], [-1], [(0, 0, 0)], [Free()])
    assert np.all(sk.lower == -np.inf) and np.all(sk.upper == np.inf)
    np.testing.assert_array_equal(sk.rest, np.zeros(6))


def test_clamp_to_limits_moves_each_parameter_to_its_nearest_bound() -> None:
    sk = arm()
    p = np.array([[[-5.0, 0.5, 9.0, -0.1]], [[2.0, -2.5, -3.0, 3.0]]])  # (2, 1, 4)
    out = sk.clamp_to_limits(p)
    assert out.shape == p.shape
    np.testing.assert_array_equal(out, [[[-1, 0.5, 3, 0]], [[1, -2, -3, 2.5]]])
    np.testing.assert_array_equal(p[0, 0], [-5.0, 0.5, 9.0, -0.1])  # the input is kept
    with pytest.raises(InputError, match=re.escape("p: expected shape (..., 4)")):
        sk.clamp_to_limits(np.zeros(3))


def test_skeleton_is_immutable() -> None:
    sk = arm()
    for name in ("lower", "upper", "rest", "offsets", "parents", "param_joint"):
        array = getattr(sk, name)
        with pytest.raises(ValueError, match="read-only"):
            array[...] = 0
        with pytest.raises(ValueError):
            array.flags.writeable = True
    with pytest.raises(AttributeError, match="Skeleton is immutable: cannot set 'dof'"):
        sk.dof = 3  # type: ignore[misc]
    with pytest.raises(AttributeError, match="immutable"):
        del sk.names


def test_unknown_names_list_the_known_ones() -> None:
    sk = arm()
    msg = "unknown joint 'Elbow' (did you mean 'elbow'?); known: base, shoulder, elbow, hand"
    with pytest.raises(UnknownNameError, match=re.escape(msg)):
        sk.joint_index("Elbow")
    with pytest.raises(UnknownNameError, match=re.escape(msg)):
        sk.jacobian(np.zeros(4), "Elbow")
    with pytest.raises(UnknownNameError, match=re.escape("known: shoulder.rx, shoulder.ry")):
        sk.param_index("elbow")
    with pytest.raises(InputError, match=r"joint index: expected 0\.\.3 \(or a name\), found 4"):
        sk.points(np.zeros(4), 4)
    with pytest.raises(InputError, match=r"expected a joint name or index, found 1\.5"):
        sk.joint_index(1.5)  # type: ignore[arg-type]


J3 = (["a", "b", "c"], [(0, 0, 0)] * 3, [Fixed(), Revolute((1, 0, 0)), Fixed()])


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        (
            {"names": ["a", "b", "a"]},
            InputError,
            "names[2]: duplicate joint name 'a' (also names[0]); joint names must be unique",
        ),
        ({"names": ["a", "", "c"]}, InputError, "names[1]: expected a non-empty string"),
        ({"names": "abc"}, InputError, "names: expected a sequence of joint names"),
        (
            {"parents": [-1, 2, 0]},
            InputError,
            "parents[1]: joint 'b' has parent 2 ('c'), which comes after it; joints must be in "
            "topological order",
        ),
        ({"parents": [-1, 1, 0]}, InputError, "parents[1]: joint 'b' is its own parent (a cycle)"),
        (
            {"parents": [-1, 0, 7]},
            InputError,
            "parents[2] of joint 'c': expected -1 (a root) or the index of a joint in 0..2, "
            "found 7",
        ),
        ({"parents": [-1, 0, -2]}, InputError, "found -2"),
        ({"parents": [-1, 0]}, InputError, "parents: expected shape (3,) (one per joint)"),
        ({"parents": [-1, 0.5, 1]}, InputError, "parents: expected integers"),
        (
            {"offsets": np.zeros((3, 2))},
            InputError,
            "offsets: expected shape (3, 3) or (3, 4, 4), found (3, 2)",
        ),
        (
            {"offsets": [(0, 0, 0), (0, math.nan, 0), (0, 0, 0)]},
            InputError,
            "offsets[1]: expected finite numbers",
        ),
        (
            {"offsets": np.stack([np.eye(4), np.diag([2.0, 1, 1, 1]), np.eye(4)])},
            InputError,
            "offsets[1]: expected a rigid transform (orthonormal rotation with determinant +1",
        ),
        (
            {"offsets": np.stack([np.eye(4), np.diag([-1.0, 1, 1, 1]), np.eye(4)])},
            InputError,
            "offsets[1]: expected a rigid transform",
        ),
        (
            {"joints": [Fixed(), Fixed()]},
            InputError,
            "joints: expected 3 joint types (one per name), found 2",
        ),
        (
            {"joints": [Fixed(), "revolute", Fixed()]},
            InputError,
            "joints[1] ('b'): expected a joint type",
        ),
        (
            {"lower": [1.0], "upper": [0.5]},
            InputError,
            "limits of parameter 'b.rx': expected lower <= upper, found lower 1.0 > upper 0.5",
        ),
        ({"lower": [math.nan]}, InputError, "lower: expected numbers, found NaN at index 0"),
        ({"upper": [1.0, 2.0]}, InputError, "upper: expected shape (1,) (one per parameter)"),
        ({"rest": [math.inf]}, InputError, "rest[0] ('b.rx'): expected a finite number"),
        (
            {"param_names": ["x", "y"]},
            InputError,
            "param_names: expected 1 names (one per parameter), found 2",
        ),
        ({"param_names": [""]}, InputError, "param_names[0]: expected a non-empty string"),
    ],
)
def test_constructor_refuses_bad_input(kwargs, error, message) -> None:  # type: ignore[no-untyped-def]
    names, offsets, joints = J3
    args = {"names": names, "parents": [-1, 0, 1], "offsets": offsets, "joints": joints}
    args.update(kwargs)
    extra = {k: args.pop(k) for k in ("lower", "upper", "rest", "param_names") if k in args}
    with pytest.raises(error, match=re.escape(message)):
        Skeleton(args["names"], args["parents"], args["offsets"], args["joints"], **extra)


def test_duplicate_parameter_names_are_refused() -> None:
    with pytest.raises(
        InputError,
        match=re.escape("param_names[1]: duplicate parameter name 'q' (also param_names[0])"),
    ):
        Skeleton(
            ["a", "b"], [-1, 0], np.zeros((2, 3)), [Revolute((1, 0, 0))] * 2, param_names=["q", "q"]
        )


def test_mimic_master_must_be_a_parameter() -> None:
    with pytest.raises(
        UnknownNameError,
        match=re.escape("unknown Mimic master parameter of joint 'b': 'a'; known: a.rx"),
    ):
        Skeleton(
            ["a", "b"],
            [-1, 0],
            np.zeros((2, 3)),
            [Revolute((1, 0, 0)), Mimic(Revolute((0, 1, 0)), "a")],
        )


def test_rigid_offsets_are_kept_exactly() -> None:
    rot = np.eye(4)
    rot[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    rot[:3, 3] = (1, 2, 3)
    sk = Skeleton(["a"], [-1], rot[None], [Fixed()])
    np.testing.assert_array_equal(sk.offsets[0], rot)


def test_builder_sorts_parents_first_keeping_the_order_of_addition() -> None:
    sk = (
        SkeletonBuilder()
        .add("hand", parent="forearm", offset=(0, 0, 0.2))
        .add("root", Free())
        .add(
            "forearm",
            Revolute((0, 1, 0)),
            parent="upper",
            offset=(0, 0, 0.3),
            lower=-1,
            upper=[2.0],
        )
        .add("upper", Ball("ZXY"), parent="root", lower=[-1, -2, -3], rest=0.25)
        .add("other", parent="root")
        .build()
    )
    assert sk.names == ("root", "upper", "forearm", "hand", "other")
    assert sk.parents.tolist() == [-1, 0, 1, 2, 0]
    np.testing.assert_array_equal(sk.lower[6:], [-1, -2, -3, -1])
    np.testing.assert_array_equal(sk.upper[9:], [2.0])
    np.testing.assert_array_equal(sk.rest[6:9], [0.25] * 3)
    np.testing.assert_array_equal(sk.offsets[3, :3, 3], (0, 0, 0.2))


def test_builder_parameter_names() -> None:
    sk = (
        SkeletonBuilder()
        .add("a", Revolute((1, 0, 0)), param_names=["theta"])
        .add("b", Prismatic((0, 0, 1)), parent="a")
        .add("c", Mimic(Prismatic((0, 1, 0)), "theta", 0.01), parent="b")
        .build()
    )
    assert sk.param_names == ("theta", "b.tz")


def test_builder_refuses_unknown_parents_and_cycles() -> None:
    b = SkeletonBuilder().add("root").add("a", parent="root").add("b", parent="Root")
    with pytest.raises(
        UnknownNameError, match=re.escape("joint 'b': unknown parent 'Root'; known: root, a, b")
    ):
        b.build()
    b = SkeletonBuilder().add("root").add("a", parent="c").add("b", parent="a").add("c", parent="b")
    with pytest.raises(InputError, match=re.escape("cycle among joint parents: a -> c -> b -> a")):
        b.build()
    b = SkeletonBuilder().add("a", parent="a")
    with pytest.raises(InputError, match=re.escape("cycle among joint parents: a -> a")):
        b.build()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"name": ""}, "joint name: expected a non-empty string"),
        ({"name": "a"}, "joint 'a': duplicate joint name (added as joint 0)"),
        ({"joint": "ball"}, "joint 'x': expected a joint type, found 'ball'"),
        ({"offset": (1, 2)}, "joint 'x': offset: expected shape (3,) or (4, 4), found (2,)"),
        ({"offset": np.diag([1.0, 2, 1, 1])}, "joint 'x': offset: expected a rigid transform"),
        (
            {"lower": [0, 1]},
            "joint 'x': lower: expected a number or 3 numbers (one per "
            "parameter of the joint), found shape (2,)",
        ),
        ({"param_names": ["u"]}, "joint 'x': param_names: expected 3 names, found 1"),
        ({"parent": 0}, "joint 'x': parent: expected a joint name or None, found 0"),
    ],
)
def test_builder_refuses_bad_joints(kwargs, message) -> None:  # type: ignore[no-untyped-def]
    b = SkeletonBuilder().add("a")
    args = {"name": "x", "joint": Ball("XYZ")}
    args.update(kwargs)
    name = args.pop("name")
    with pytest.raises(InputError, match=re.escape(message)):
        b.add(name, **args)


def test_builder_limits_are_checked_by_the_skeleton() -> None:
    b = SkeletonBuilder().add("a", Revolute((1, 0, 0)), lower=1.0, upper=0.0)
    with pytest.raises(
        InputError,
        match=re.escape(
            "limits of parameter 'a.rx': expected lower <= upper, found lower 1.0 > upper 0.0"
        ),
    ):
        b.build()


def test_empty_and_fixed_only_skeletons() -> None:
    sk = SkeletonBuilder().add("a", offset=(1, 2, 3)).add("b", parent="a", offset=(0, 1, 0)).build()
    assert sk.dof == 0
    np.testing.assert_allclose(sk.fk(np.zeros(0))[1, :3, 3], (1, 3, 3))
    assert sk.fk(np.zeros((5, 0))).shape == (5, 2, 4, 4)
    empty = SkeletonBuilder().build()
    assert empty.num_joints == 0 and empty.fk(np.zeros((2, 0))).shape == (2, 0, 4, 4)
