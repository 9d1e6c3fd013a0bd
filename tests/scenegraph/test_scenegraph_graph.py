"""Scene graph: parenting, dependency order, cycles, copy/child-of/limit constraints and
influence blending, against SciPy's rotations."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

import animkit as ak
from animkit.errors import CycleError, InputError, UnknownNameError
from animkit.scenegraph import (
    ChildOf,
    CopyLocation,
    CopyRotation,
    CopyTransforms,
    JointParent,
    LimitLocation,
    LimitRotation,
    Node,
    SceneGraph,
)


def rigid(rotvec: np.ndarray, position: np.ndarray) -> np.ndarray:
    m = np.zeros((*np.shape(position)[:-1], 4, 4))
    m[..., :3, :3] = (
        Rotation.from_rotvec(np.reshape(rotvec, (-1, 3)))
        .as_matrix()
        .reshape((*np.shape(position)[:-1], 3, 3))
    )
    m[..., :3, 3] = position
    m[..., 3, 3] = 1.0
    return m


def spinning(t: np.ndarray) -> np.ndarray:
    """A parent that turns about y and moves along x: (T..., 4, 4)."""
    rv = np.zeros((*t.shape, 3))
    rv[..., 1] = 1.3 * t
    pos = np.stack([2.0 * t, np.ones_like(t), np.zeros_like(t)], axis=-1)
    return rigid(rv, pos)


def test_world_is_parent_to_world_after_local_with_animated_parents(rng):
    t = np.linspace(0.0, 2.0, 9)
    arm = rigid(rng.normal(size=3), rng.normal(size=3))
    g = SceneGraph(
        [
            Node("hand", local=arm, parent="body"),  # given before its parent
            Node("body", local=spinning),
            Node("cup", local=lambda t: spinning(0.5 * t), parent="hand"),
        ]
    )
    world = g.evaluate(t)
    assert g.order.index("body") < g.order.index("hand") < g.order.index("cup")
    for k, tk in enumerate(t):
        body = spinning(np.array(tk))
        np.testing.assert_allclose(world["body"][k], body, atol=1e-14)
        np.testing.assert_allclose(world["hand"][k], body @ arm, atol=1e-13)
        np.testing.assert_allclose(
            world["cup"][k], body @ arm @ spinning(np.array(0.5 * tk)), atol=1e-12
        )


def test_joint_parent_from_skeleton_fk_per_frame(rng):
    t = np.linspace(0.0, 1.0, 5)
    joint_to_world = spinning(t) @ rigid(rng.normal(size=3), rng.normal(size=3))
    offset = rigid(rng.normal(size=3), rng.normal(size=3))
    for parent in (JointParent(joint_to_world, "walker/LeftHand"), JointParent(spinning)):
        world = SceneGraph([Node("prop", local=offset, parent=parent)]).evaluate(t)
        ref = (joint_to_world if parent.name != "joint" else spinning(t)) @ offset
        np.testing.assert_allclose(world["prop"], ref, atol=1e-13)


def test_cycles_are_refused_naming_the_cycle():
    with pytest.raises(CycleError, match="a -> b -> c -> a") as info:
        SceneGraph(
            [
                Node("a", parent="b"),
                Node("b", parent="c"),
                Node("c", constraints=[CopyLocation("a")]),
                Node("free"),
            ]
        )
    assert info.value.cycle == ["a", "b", "c", "a"]
    with pytest.raises(CycleError, match="self -> self"):
        SceneGraph([Node("self", constraints=[CopyRotation("self")])])
    with pytest.raises(UnknownNameError, match="'ghost'; known: a"):
        SceneGraph([Node("a", parent="ghost")])


def test_bad_inputs_name_the_place():
    with pytest.raises(InputError, match=r"copy_location\.influence"):
        CopyLocation("a", influence=1.5)
    with pytest.raises(InputError, match="twice"):
        SceneGraph([Node("a"), Node("a")])
    with pytest.raises(InputError, match=r"a\.local"):
        SceneGraph([Node("a", local=np.eye(3))]).evaluate([0.0])


def two_bodies(rng, constraint_of_target, times):
    own = rigid(rng.normal(size=(len(times), 3)), rng.normal(size=(len(times), 3)))
    tgt = rigid(rng.normal(size=(len(times), 3)), rng.normal(size=(len(times), 3)))
    g = SceneGraph([Node("own", local=own, constraints=[constraint_of_target]), Node("tgt", tgt)])
    return own, tgt, g.evaluate(times)["own"]


def test_copy_constraints_and_child_of(rng):
    t = np.arange(6) / 24.0
    own, tgt, out = two_bodies(rng, CopyLocation("tgt", axes=(True, False, True)), t)
    np.testing.assert_array_equal(out[:, :3, :3], own[:, :3, :3])
    np.testing.assert_array_equal(out[:, [0, 2], 3], tgt[:, [0, 2], 3])
    np.testing.assert_array_equal(out[:, 1, 3], own[:, 1, 3])
    own, tgt, out = two_bodies(rng, CopyRotation("tgt"), t)
    np.testing.assert_array_equal(out[:, :3, :3], tgt[:, :3, :3])
    np.testing.assert_array_equal(out[:, :3, 3], own[:, :3, 3])
    own, tgt, out = two_bodies(rng, CopyTransforms("tgt"), t)
    np.testing.assert_array_equal(out, tgt)
    inverse = rigid(rng.normal(size=3), rng.normal(size=3))
    own, tgt, out = two_bodies(rng, ChildOf("tgt", inverse=inverse), t)
    np.testing.assert_allclose(out, tgt @ inverse @ own, atol=1e-13)


def test_influence_zero_is_no_effect_and_half_blends_by_slerp(rng):
    t = np.linspace(0.0, 1.0, 7)
    own, tgt, out = two_bodies(rng, CopyTransforms("tgt", influence=0.0), t)
    np.testing.assert_array_equal(out, own)
    own, tgt, out = two_bodies(rng, CopyTransforms("tgt", influence=0.5), t)
    for k in range(len(t)):
        rots = Rotation.from_matrix(np.stack([own[k, :3, :3], tgt[k, :3, :3]]))
        half = Slerp([0.0, 1.0], rots)([0.5]).as_matrix()[0]
        np.testing.assert_allclose(out[k, :3, :3], half, atol=1e-12)
        np.testing.assert_allclose(out[k, :3, 3], 0.5 * (own[k, :3, 3] + tgt[k, :3, 3]))
    # animated: a channel with .sample(t), and a plain function of time
    ramp = ak.curves.linear([0.0, 1.0], [0.0, 1.0])
    for influence in (ramp, lambda t: t):
        own, tgt, out = two_bodies(rng, CopyLocation("tgt", influence=influence), t)
        w = t[:, None]
        np.testing.assert_allclose(out[:, :3, 3], (1 - w) * own[:, :3, 3] + w * tgt[:, :3, 3])
        np.testing.assert_array_equal(out[0], own[0])
        np.testing.assert_array_equal(out[-1, :3, 3], tgt[-1, :3, 3])


def test_limits_clip_location_and_euler_angles(rng):
    t = np.zeros(50)
    rv = rng.normal(size=(50, 3))
    own = rigid(rv, 3 * rng.normal(size=(50, 3)))
    lo, hi = np.array([-0.4, -0.2, -1.0]), np.array([0.5, 0.3, 0.1])
    g = SceneGraph(
        [
            Node(
                "o",
                own,
                constraints=[
                    LimitLocation(min=[-1, None, 0], max=[1, 2, None]),
                    LimitRotation(min=lo, max=hi, order="XYZ"),
                ],
            )
        ]
    )
    out = g.evaluate(t)["o"]
    ref_p = np.clip(own[:, :3, 3], [-1, -np.inf, 0], [1, 2, np.inf])
    np.testing.assert_array_equal(out[:, :3, 3], ref_p)
    angles = Rotation.from_matrix(own[:, :3, :3]).as_euler("XYZ")  # intrinsic, SciPy
    ref_r = Rotation.from_euler("XYZ", np.clip(angles, lo, hi)).as_matrix()
    np.testing.assert_allclose(out[:, :3, :3], ref_r, atol=1e-12)


def test_any_leading_shape_of_times_gives_the_same_transforms_as_one_frame_at_a_time():
    from animkit.scenegraph import Aim, FollowPath

    path = ak.curves.catmull_rom([0.0, 1.0, 2.0], [[0, 0, 0], [1, 2, 0], [3, 1, 1]])
    g = SceneGraph(
        [
            Node("rig", local=spinning),
            Node("car", constraints=[FollowPath(path, banking=0.5)]),
            Node("eye", local=spinning, parent="rig", constraints=[Aim("car", influence=0.3)]),
        ]
    )
    t = np.linspace(0.0, 2.0, 6).reshape(2, 3)
    batch = g.evaluate(t)
    for idx in np.ndindex(t.shape):
        one = g.evaluate(t[idx])
        for name in g.nodes:
            assert batch[name].shape == (2, 3, 4, 4)
            np.testing.assert_allclose(batch[name][idx], one[name], atol=1e-12)


def test_a_prop_held_by_a_captured_hand_follows_the_hand(data_dir):
    motion = ak.io.load_bvh(data_dir / "bvh" / "cmu_94_01.bvh")
    sk = motion.skeleton
    hand = next(i for i, n in enumerate(sk.joint_names) if "hand" in n.lower())
    frames = np.arange(0, 60, 6)
    hand_to_world = sk.fk(motion.params[frames])[:, hand]  # (F, 4, 4)
    grip = np.eye(4)
    grip[:3, 3] = (0.0, -3.0, 1.0)
    parent = JointParent(hand_to_world, f"walker/{sk.joint_names[hand]}")
    t = frames * motion.frame_time
    world = SceneGraph([Node("cup", grip, parent=parent)]).evaluate(t)["cup"]
    ref = hand_to_world[:, :3, :3] @ grip[:3, 3] + hand_to_world[:, :3, 3]
    np.testing.assert_allclose(world[:, :3, 3], ref, atol=1e-9)
    with pytest.raises(InputError, match="walker/"):
        SceneGraph([Node("cup", grip, parent=parent)]).evaluate(t[:3])
