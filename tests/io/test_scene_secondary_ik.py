"""Scene files' secondary modifier on a skeleton with IK: the chain is driven by the
IK-solved motion, and what solves, renders, converts and carries parented objects sees it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import animkit as ak
from animkit.cli import main
from animkit.io import parse_scene
from tests.io.scene_text import problems_of

ARM = """\
fps: 30
frame_range: [0, 45]
skeletons:
  - name: arm
    joints:
      - {{name: shoulder, type: revolute, axis: [0, 0, 1]}}
      - {{name: elbow, type: revolute, axis: [0, 0, 1], parent: shoulder, offset: [1, 0, 0]}}
      - {{name: hand, parent: elbow, offset: [1, 0, 0]}}
      - {{name: a1, type: revolute, axis: [0, 0, 1], parent: elbow, offset: [0.5, 0, 0]}}
      - {{name: a2, type: revolute, axis: [0, 0, 1], parent: a1, offset: [0, -0.3, 0]}}
      - {{name: tip, parent: a2, offset: [0, -0.3, 0]}}
    channels:
      elbow.angle: {{value: 0.5}}
    ik:
      - position:
          joint: hand
          target: {{keys: [{{time: 0, value: [1.6, 0.6, 0]}}, {{time: 0.5, value: {end}}}]}}
    modifiers:
      - secondary: {{joints: [{joints}], stiffness: 20, damping: 0.5}}
objects:
  - {{name: bead, shape: sphere, size: 0.05, parent: arm/tip}}
"""
CHAIN = ["a1", "a2"]
MOVING = ARM.format(end="[0.8, 1.5, 0]", joints="a1, a2")


def by_hand(solved: ak.Motion) -> ak.Motion:
    """The modifier's spring chain computed directly (the scene's gravity, 9.81 along -y)."""
    return ak.dynamics.secondary(
        solved, CHAIN, stiffness=20, damping=0.5, gravity=[0, -9.81, 0], max_step=1 / 480
    )


@pytest.fixture(scope="module")
def moving() -> ak.io.Scene:
    return parse_scene(MOVING)


def test_the_chain_swings_with_the_ik_solved_arm_while_its_keys_stand_still(
    moving: ak.io.Scene,
) -> None:
    sk = moving.skeletons["arm"].skeleton
    chain = [sk.param_slice(j).start for j in CHAIN]
    keyed = moving.motion("arm").params
    solved = moving.solve_ik("arm", secondary=False)
    final = moving.solve_ik("arm")
    assert np.ptp(keyed[:, chain], axis=0).max() == 0.0  # no key moves the chain
    assert np.ptp(solved.params[:, chain], axis=0).max() == 0.0  # nor does the IK
    assert np.ptp(solved.params[:, 0]) > 0.5  # the arm reaches for the moving target
    deflection = final.params[:, chain] - solved.params[:, chain]
    assert np.abs(deflection).max() > 0.05
    expected = by_hand(solved).params[:, chain] - solved.params[:, chain]
    np.testing.assert_allclose(deflection, expected, rtol=0, atol=1e-9)
    # the solved joints are untouched: the hand still meets its target
    others = [i for i in range(sk.dof) if i not in chain]
    np.testing.assert_array_equal(final.params[:, others], solved.params[:, others])
    (c,) = moving.ik_constraints("arm", moving.times)
    hand = sk.fk(final.params)[:, sk.joint_index("hand"), :3, 3]
    np.testing.assert_allclose(hand, c.target, atol=1e-6)


def test_an_object_parented_to_the_chain_follows_the_spring(moving: ak.io.Scene) -> None:
    final = moving.solve_ik("arm")
    tip = moving.skeletons["arm"].skeleton.joint_index("tip")
    expected = moving.joint_to_world("arm", final.params, final.times)[:, tip, :3, 3]
    bead = moving.object_to_world("bead", moving.sample_frames())[:, :3, 3]
    np.testing.assert_allclose(bead, expected, atol=1e-9)
    still = moving.joint_to_world("arm", moving.solve_ik("arm", secondary=False).params)
    assert np.abs(bead - still[:, tip, :3, 3]).max() > 0.01  # not the chain at rest


def test_a_static_ik_target_gives_no_secondary_motion() -> None:
    scene = parse_scene(ARM.format(end="[1.6, 0.6, 0]", joints="a1, a2"))
    solved = scene.solve_ik("arm", secondary=False)
    final = scene.solve_ik("arm")
    np.testing.assert_allclose(final.params, solved.params, rtol=0, atol=1e-9)


def test_the_converted_scene_carries_the_spring(moving: ak.io.Scene, tmp_path: Path) -> None:
    src = tmp_path / "arm.yaml"
    src.write_text(MOVING)
    out = tmp_path / "arm.bvh"
    assert main(["convert", str(src), str(tmp_path / "arm.glb")]) == 0
    assert main(["convert", str(tmp_path / "arm.glb"), str(out)]) == 0
    back = ak.io.load_bvh(out)
    final = moving.solve_ik("arm")
    sk, bk = moving.skeletons["arm"].skeleton, back.skeleton
    tips = [sk.joint_index("tip"), bk.joint_index("tip")]
    drawn = sk.fk(final.params)[:, tips[0], :3, 3]
    still = sk.fk(moving.solve_ik("arm", secondary=False).params)[:, tips[0], :3, 3]
    assert back.params.shape[0] == final.params.shape[0]
    assert np.abs(drawn - still).max() > 0.01  # the spring is what was written
    np.testing.assert_allclose(bk.fk(back.params)[:, tips[1], :3, 3], drawn, atol=1e-4)


def test_a_chain_joint_that_the_ik_moves_is_refused_naming_both_places() -> None:
    problems = problems_of(ARM.format(end="[0.8, 1.5, 0]", joints="a1, elbow"))
    assert any(
        ":19: skeletons[0].modifiers[0].secondary.joints[1]: joint 'elbow' is moved by the IK "
        "constraint skeletons[0].ik[0].position (on 'hand')" in p
        for p in problems
    ), problems


def test_a_skeleton_without_ik_keeps_its_chain_on_the_clip() -> None:
    before, after = MOVING.split("    ik:")
    scene = parse_scene(before + "    modifiers:" + after.split("    modifiers:")[1])
    entry = scene.skeletons["arm"]
    assert entry.secondary == () and "a1.rz" in entry.paths  # bound to the keyed spring


def test_the_rendered_skeleton_carries_the_spring(moving: ak.io.Scene) -> None:
    from animkit.render.scene import scene_frames
    from animkit.render.shapes import SkeletonPose

    frames, _, _ = scene_frames(moving, moving.times)
    drawn = np.stack([next(x for x in items if isinstance(x, SkeletonPose)).positions
                      for items in frames])  # fmt: skip
    final = moving.solve_ik("arm")
    expected = moving.joint_to_world("arm", final.params, final.times)[..., :3, 3]
    np.testing.assert_allclose(drawn, expected, atol=1e-9)
    tip = moving.skeletons["arm"].skeleton.joint_index("tip")
    assert np.abs(drawn[:, tip] - moving.sample_frames()["objects/bead/position"]).max() < 1e-9
