"""Scene files' parents and constraints: world transforms against SciPy rotations and numpy
geometry, joints as parents, cycles and unknown names as located errors."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from animkit.io import parse_scene
from animkit.io.scene import SceneError

SPIN = """
fps: 24
frame_range: [0, 48]
objects:
  - name: base
    shape: box
    channels:
      position:
        interpolation: linear
        keys: [{time: 0, value: [0, 1, 0]}, {time: 2, value: [4, 1, -2]}]
      rotation: {axis: [0, 1, 0], angle: {expression: "1.3*t"}}
  - name: arm
    shape: box
    parent: base
    transform: {position: [1, 0.5, 0], rotation: {axis: [1, 0, 0], angle: 0.4}}
  - name: tip
    shape: sphere
    parent: arm
    channels:
      position.z: {expression: "0.2*t"}
"""


def _world(scene, name: str) -> np.ndarray:
    return scene.object_to_world(name, scene.sample_frames())


def _rigid(r: Rotation, p: np.ndarray) -> np.ndarray:
    m = np.zeros((len(p), 4, 4))
    m[:, :3, :3] = r.as_matrix()
    m[:, :3, 3] = p
    m[:, 3, 3] = 1.0
    return m


def test_parent_chain_composes_world_transforms_as_scipy() -> None:
    scene = parse_scene(SPIN)
    t = scene.times
    base = _rigid(
        Rotation.from_rotvec(np.outer(1.3 * t, [0, 1, 0])),
        np.stack([2 * t, np.ones_like(t), -t], axis=1),
    )
    arm_local = _rigid(
        Rotation.from_rotvec(np.tile([0.4, 0, 0], (t.size, 1))), np.tile([1, 0.5, 0], (t.size, 1))
    )
    tip_local = _rigid(Rotation.identity(t.size), np.stack([0 * t, 0 * t, 0.2 * t], axis=1))
    np.testing.assert_allclose(_world(scene, "arm"), base @ arm_local, atol=1e-12)
    np.testing.assert_allclose(_world(scene, "tip"), base @ arm_local @ tip_local, atol=1e-12)


ARM = """
fps: 24
frame_range: [0, 24]
skeletons:
  - name: walker
    transform: {position: [0, 0, 1], scale: 0.5}
    joints:
      - {name: root, type: fixed}
      - {name: elbow, parent: root, type: revolute, axis: [0, 0, 1], offset: [1, 0, 0]}
      - {name: hand, parent: elbow, type: fixed, offset: [1, 0, 0]}
    channels:
      elbow.angle: {expression: "sin(2*t)"}
objects:
  - name: cup
    shape: sphere
    size: 0.1
    parent: walker/hand
    transform: {position: [0, 0.2, 0]}
"""


def test_object_parented_to_a_joint_follows_it_rigidly() -> None:
    scene = parse_scene(ARM)
    poses = scene.sample_frames()
    joints = scene.joint_to_world("walker", scene.skeleton_params("walker", poses))
    hand = joints[:, 2]
    rot = hand[:, :3, :3] / 0.5  # the placement's scale is not the cup's
    expected = hand[:, :3, 3] + rot @ np.array([0.0, 0.2, 0.0])
    world = scene.object_to_world("cup", poses)
    np.testing.assert_allclose(world[:, :3, 3], expected, atol=1e-12)
    np.testing.assert_allclose(world[:, :3, :3], rot, atol=1e-12)


def test_skeleton_root_parented_to_an_animated_object() -> None:
    text = ARM.replace("    transform: {position: [0, 0, 1], scale: 0.5}\n", "    parent: cart\n")
    text = text.replace("    parent: walker/hand\n", "")
    text += '  - name: cart\n    shape: box\n    channels:\n      position.x: {expression: "3*t"}\n'
    scene = parse_scene(text)
    poses = scene.sample_frames()
    params = scene.skeleton_params("walker", poses)
    placed = scene.joint_to_world("walker", params, scene.times)
    fixed = scene.joint_to_world("walker", params)
    dx = placed[:, :, 0, 3] - fixed[:, :, 0, 3]
    np.testing.assert_allclose(dx, np.broadcast_to(3 * scene.times[:, None], dx.shape))
    np.testing.assert_allclose(placed[..., 1:3, 3], fixed[..., 1:3, 3], atol=1e-12)


AIM = """
fps: 24
frame_range: [0, 48]
camera:
  position: [0, 2, 8]
  constraints:
    - look_at: {target: ball}
objects:
  - name: ball
    shape: sphere
    channels:
      position:
        keys:
          - {time: 0, value: [-3, 1, 0]}
          - {time: 1, value: [0, 3, 1]}
          - {time: 2, value: [3, 0.5, -1]}
  - name: lamp
    shape: box
    transform: {position: [0, 4, 0]}
    constraints:
      - aim: {target: ball, axis: [1, 0, 0], up: [0, 0, 1]}
  - name: half
    shape: box
    transform: {position: [0, 4, 0]}
    constraints:
      - aim: {target: ball, axis: [1, 0, 0], up: [0, 0, 1], influence: {expression: "0*t"}}
"""


def test_aim_points_the_axis_at_the_target() -> None:
    scene = parse_scene(AIM)
    poses = scene.sample_frames()
    ball = np.asarray(poses["objects/ball/position"])
    lamp = scene.object_to_world("lamp", poses)
    d = ball - lamp[:, :3, 3]
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    np.testing.assert_allclose(lamp[:, :3, 0], d, atol=1e-9)
    # an influence channel at 0 leaves the rest rotation
    half = scene.object_to_world("half", poses)
    np.testing.assert_allclose(half[:, :3, :3], np.broadcast_to(np.eye(3), (ball.shape[0], 3, 3)))


def test_camera_look_at_constraint_aims_the_camera() -> None:
    scene = parse_scene(AIM)
    poses = scene.sample_frames()
    cf = scene.camera_frames(poses)
    ball = np.asarray(poses["objects/ball/position"])
    view = cf.look_at - cf.position
    view /= np.linalg.norm(view, axis=1, keepdims=True)
    d = ball - cf.position
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    np.testing.assert_allclose(view, d, atol=1e-9)
    np.testing.assert_allclose(cf.position, np.broadcast_to([0, 2, 8], d.shape), atol=1e-12)


PATH = """
fps: 24
frame_range: [0, 48]
objects:
  - name: car
    shape: box
    constraints:
      - follow_path:
          path:
            interpolation: catmull_rom
            keys:
              - {time: 0, value: [0, 0, 0]}
              - {time: 1, value: [4, 0, 1]}
              - {time: 2, value: [5, 0, 6]}
          banking: true
"""


def test_follow_path_moves_at_constant_speed() -> None:
    scene = parse_scene(PATH)
    frames, sub = 48, 400
    t = np.linspace(0.0, 2.0, frames * sub + 1)  # 400 chords per frame
    p = scene.object_to_world("car", scene.sample(t))[:, :3, 3]
    chords = np.linalg.norm(np.diff(p, axis=0), axis=1).reshape(frames, sub)
    per_frame = chords.sum(axis=1)  # the arc length of each frame, to ~1e-9 of it
    np.testing.assert_allclose(per_frame, per_frame.mean(), rtol=1e-6)
    np.testing.assert_allclose(p[0], [0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(p[-1], [5, 0, 6], atol=1e-9)


def test_parent_cycle_is_refused_naming_it_at_its_line() -> None:
    text = (
        "fps: 24\nframe_range: [0, 1]\nobjects:\n"
        "  - {name: a, shape: box, parent: b}\n"
        "  - {name: b, shape: box, parent: c}\n"
        "  - {name: c, shape: box, constraints: [{copy_location: {target: a}}]}\n"
    )
    with pytest.raises(SceneError) as info:
        parse_scene(text)
    msg = str(info.value)
    assert "cycle objects/a -> objects/b -> objects/c -> objects/a" in msg
    assert msg.startswith("<scene>:4: objects[0].parent:")


def test_unknown_names_and_bad_settings_are_located_in_one_pass() -> None:
    text = (
        "fps: 24\nframe_range: [0, 1]\nobjects:\n"
        "  - {name: ball, shape: sphere, parent: bal}\n"
        "  - {name: cup, shape: box, parent: walker/hand}\n"
        "  - name: lamp\n    shape: box\n    constraints:\n"
        "      - aim: {target: ball, influence: 1.5}\n"
        "      - limit_location: {min: [0, 0, 0], max: [1, -1, 1]}\n"
        "  - {name: lamp2, shape: box, constraints: [{look_at: {target: ball, up: [0, 1, 0]}}]}\n"
        "layers:\n  - {name: x, channels: {objects/nothing/position: {value: [0, 0, 0]}}}\n"
    )
    with pytest.raises(SceneError) as info:
        parse_scene(text)
    msg = str(info.value)
    assert "objects[0].parent: unknown object 'bal' (did you mean 'ball'?)" in msg
    assert "objects[1].parent: unknown skeleton 'walker'" in msg
    assert "objects[2].constraints[0].aim.influence: expected an influence in [0, 1]" in msg
    assert "objects[2].constraints[1].limit_location: limit_location: expected min <= max" in msg
    assert "objects[3].constraints[0].look_at.up: unknown field 'up'" in msg
    assert "layers[0].channels.objects/nothing/position: unknown object 'nothing'" in msg
    assert all(p.line is not None for p in info.value.problems)


def test_joint_reference_names_the_known_joints() -> None:
    with pytest.raises(SceneError) as info:
        parse_scene(ARM.replace("walker/hand", "walker/hnd"))
    assert "objects[0].parent: unknown joint 'hnd' of skeleton 'walker' (did you mean 'hand'?)" in (
        str(info.value)
    )


POLE = """
fps: 24
frame_range: [0, 12]
objects:
  - name: knee_target
    shape: sphere
    size: 0.05
    channels:
      position.x: {expression: "0.2 + 0.3*sin(2*t)"}
    transform: {position: [0.2, 1.3, -0.6]}
skeletons:
  - name: arm
    joints:
      - {name: shoulder, type: ball, offset: [0, 1, 0]}
      - {name: elbow, parent: shoulder, type: revolute, axis: [0, 0, 1], offset: [0.3, 0, 0]}
      - {name: hand, parent: elbow, type: ball, offset: [0.25, 0, 0]}
    channels:
      shoulder.x: {value: 1.2}
      elbow.angle: {value: 0.6}
    ik:
      - position: {joint: hand, target: [0.35, 0.8, 0.2]}
      - pole: {joint: elbow, root: shoulder, effector: hand, target: objects/knee_target}
"""


def test_pole_target_sets_the_elbow_plane_at_every_frame() -> None:
    scene = parse_scene(POLE)
    motion = scene.solve_ik("arm", position_tolerance=1e-12)
    sk = scene.skeletons["arm"].skeleton
    pole = np.asarray(scene.sample_frames()["objects/knee_target/position"])
    r, m, e = (sk.points(motion.params, j) for j in ("shoulder", "elbow", "hand"))
    n = np.cross(e - r, pole - r)
    distance = np.sum(n * (m - r), axis=1) / np.linalg.norm(n, axis=1)
    assert np.abs(distance).max() < 1e-9
    k = (e - r) / np.linalg.norm(e - r, axis=1, keepdims=True)
    side = np.sum((m - r) * (pole - r), axis=1) - np.sum((m - r) * k, axis=1) * np.sum(
        (pole - r) * k, axis=1
    )
    assert np.all(side > 0)  # the elbow points at the pole
    np.testing.assert_allclose(e, np.broadcast_to([0.35, 0.8, 0.2], e.shape), atol=1e-9)


def test_pole_names_unknown_chain_joints() -> None:
    with pytest.raises(SceneError) as info:
        parse_scene(POLE.replace("root: shoulder", "root: sholder"))
    assert "skeletons[0].ik[1].pole.root: unknown joint 'sholder' of skeleton 'arm'" in str(
        info.value
    )


def test_ik_target_naming_a_parented_object_follows_its_world_position() -> None:
    text = POLE.replace(
        "      - position: {joint: hand, target: [0.35, 0.8, 0.2]}\n",
        "      - position: {joint: hand, target: objects/grip}\n",
    )
    text = text.replace(
        "skeletons:\n",
        "  - {name: tray, shape: box, size: 0.1, transform: {position: [0.3, 0.8, 0]}}\n"
        "  - {name: grip, shape: sphere, size: 0.02, parent: tray,\n"
        "     transform: {position: [0.05, 0, 0.2]}}\n"
        "skeletons:\n",
    )
    scene = parse_scene(text)
    target = scene.ik_constraints("arm", scene.times)[0].target
    np.testing.assert_allclose(target, np.broadcast_to([0.35, 0.8, 0.2], target.shape))


def test_skeleton_parented_to_its_own_joint_is_a_located_cycle() -> None:
    text = ARM.replace(
        "    transform: {position: [0, 0, 1], scale: 0.5}\n", "    parent: walker/hand\n"
    )
    with pytest.raises(SceneError) as info:
        parse_scene(text)
    assert str(info.value) == (
        "<scene>:6: skeletons[0].parent: scene graph: parent/constraint cycle "
        "skeletons/walker/hand -> skeletons/walker -> skeletons/walker/hand (a parent or "
        "constraint target depends on its owner)"
    )


def test_camera_parented_to_a_rolling_object_rolls_with_it() -> None:
    text = (
        "fps: 24\nframe_range: [0, 24]\n"
        "camera: {position: [0, 0, 5], look_at: [0, 0, 0], parent: rig}\n"
        "objects:\n  - name: rig\n    shape: box\n    channels:\n"
        '      rotation: {axis: [0, 0, 1], angle: {expression: "0.7*t"}}\n'
    )
    scene = parse_scene(text)
    poses = scene.sample_frames()
    cf = scene.camera_frames(poses)
    t = scene.times
    expected = np.stack([-np.sin(0.7 * t), np.cos(0.7 * t), 0 * t], axis=1)
    np.testing.assert_allclose(cf.up, expected, atol=1e-12)
    np.testing.assert_allclose(cf.position, np.broadcast_to([0, 0, 5], expected.shape), atol=1e-12)
    from animkit.render.scene import scene_frames

    _, camera, _ = scene_frames(scene, t)
    np.testing.assert_allclose(camera.up, expected, atol=1e-12)


def test_a_bad_constraint_does_not_hide_its_object_from_the_others() -> None:
    text = (
        "fps: 24\nframe_range: [0, 1]\nobjects:\n"
        "  - {name: a, shape: box, constraints: [{aim: {target: b, axis: 3}}]}\n"
        "  - {name: b, shape: box, parent: a}\n"
    )
    with pytest.raises(SceneError) as info:
        parse_scene(text)
    problems = [str(p) for p in info.value.problems]
    assert len(problems) == 1, problems
    assert problems[0].startswith("<scene>:4: objects[0].constraints[0].aim.axis:")


COPY = """
fps: 24
frame_range: [0, 24]
objects:
  - name: leader
    shape: box
    channels:
      position:
        interpolation: linear
        keys: [{time: 0, value: [0, 0, 0]}, {time: 1, value: [2, 4, -1]}]
      rotation: {axis: [0, 1, 0], angle: {expression: "2*t"}}
  - name: shadow
    shape: box
    transform: {position: [5, 5, 5]}
    constraints:
      - copy_location: {target: leader, axes: [true, false, true]}
      - copy_rotation: {target: leader, influence: 0.5}
  - name: boxed
    shape: box
    parent: leader
    transform: {position: [0, 1, 0]}
    constraints:
      - limit_location: {max: [null, 3, null]}
      - limit_rotation: {min: [null, -30, null], max: [null, 30, null], degrees: true, order: XYZ}
  - name: rider
    shape: sphere
    constraints: [{follow_path: {path: leader, follow: false}}]
"""


def test_copy_limit_and_path_object_constraints_against_numpy_and_scipy() -> None:
    scene = parse_scene(COPY)
    poses = scene.sample_frames()
    t = scene.times
    lead = scene.object_to_world("leader", poses)
    shadow = scene.object_to_world("shadow", poses)
    np.testing.assert_allclose(shadow[:, 0, 3], lead[:, 0, 3], atol=1e-12)
    np.testing.assert_allclose(shadow[:, 1, 3], 5.0, atol=1e-12)
    np.testing.assert_allclose(shadow[:, 2, 3], lead[:, 2, 3], atol=1e-12)
    half = Rotation.from_rotvec(np.outer(t, [0, 1, 0]))  # halfway from identity to 2t
    np.testing.assert_allclose(shadow[:, :3, :3], half.as_matrix(), atol=1e-12)
    boxed = scene.object_to_world("boxed", poses)
    np.testing.assert_allclose(boxed[:, 1, 3], np.minimum(4 * t + 1, 3.0), atol=1e-12)
    euler = Rotation.from_matrix(boxed[:, :3, :3]).as_euler("XYZ")
    np.testing.assert_allclose(euler[:, 1], np.clip(2 * t, -np.pi / 6, np.pi / 6), atol=1e-9)
    rider = scene.object_to_world("rider", poses)  # a straight keyed path: t along it
    np.testing.assert_allclose(rider[:, :3, 3], lead[:, :3, 3], atol=1e-9)


def test_object_parented_to_an_ik_driven_joint_follows_the_solved_pose() -> None:
    text = POLE.replace(
        "      - position: {joint: hand, target: [0.35, 0.8, 0.2]}\n",
        "      - position: {joint: hand, target: objects/goal}\n",
    ).replace(
        "skeletons:\n",
        "  - name: goal\n    shape: sphere\n    size: 0.02\n"
        "    transform: {position: [0.35, 0.8, 0]}\n"
        '    channels: {position.z: {expression: "0.2 + 0.1*t"}}\n'
        "  - {name: cup, shape: sphere, size: 0.02, parent: arm/hand,\n"
        "     transform: {position: [0, 0, 0]}}\n"
        "skeletons:\n",
    )
    scene = parse_scene(text)
    solved = scene.solve_ik("arm")
    hand = scene.joint_to_world("arm", solved.params)[:, 2, :3, 3]
    cup = scene.object_to_world("cup", scene.sample_frames())[:, :3, 3]
    np.testing.assert_allclose(cup, hand, atol=1e-12)
    goal = np.asarray(scene.sample_frames()["objects/goal/position"])
    np.testing.assert_allclose(cup, goal, atol=1e-6)  # the hand reaches the moving goal


def test_ik_targets_of_a_skeleton_carried_by_a_moving_parent_stay_in_the_world() -> None:
    text = POLE.replace("  - name: arm\n", "  - name: arm\n    parent: cart\n").replace(
        "skeletons:\n",
        "  - name: cart\n    shape: box\n    size: 0.1\n    channels:\n"
        '      position.x: {expression: "0.1*t"}\n'
        '      rotation: {axis: [0, 1, 0], angle: {expression: "0.3*t"}}\n'
        "skeletons:\n",
    )
    scene = parse_scene(text)
    motion = scene.solve_ik("arm", position_tolerance=1e-12)
    hand = scene.joint_to_world("arm", motion.params, scene.times)[:, 2, :3, 3]
    np.testing.assert_allclose(hand, np.broadcast_to([0.35, 0.8, 0.2], hand.shape), atol=1e-9)
