"""Scenes at the edges: up axes and units, static rotations, defaults taken from the
motion, every mistake in one pass, IK targets that name objects."""

from __future__ import annotations

import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import animkit as ak
from animkit.io import SceneError, SceneWarning, load_scene, parse_scene
from animkit.render.renderer import render_frames
from animkit.render.scene import scene_frames
from animkit.skeleton.frames import scaled, stand_up, translation_params, up_to_y
from tests.io.test_gltf import robots_dir

ROOT = Path(__file__).resolve().parents[2]
PANDA = robots_dir() / "panda_description/urdf/panda.urdf"
Z_UP_TO_Y_UP = np.array([[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1.0]])


def scene_of(text: str, base: Path | str = ".") -> ak.io.Scene:
    return parse_scene(textwrap.dedent(text), base_dir=base)


def problems_of(text: str) -> list[str]:
    with pytest.raises(SceneError) as info:
        scene_of(text)
    return [str(p) for p in info.value.problems]


# --------------------------------------------------------------------- up axes, units
def test_loaders_record_their_format_s_up_axis_and_unit(data_dir: Path) -> None:
    urdf = ak.io.load_urdf(PANDA)
    assert (urdf.up_axis, urdf.unit) == ("z", "m")
    bvh = ak.io.load_bvh(data_dir / "bvh" / "cmu_05_20_mb.bvh")
    assert (bvh.skeleton.up_axis, bvh.skeleton.unit) == ("y", None)
    assert ak.io.load_urdf(PANDA, up_axis="y").up_axis == "y"


def test_scale_multiplies_every_length_and_keeps_angles(data_dir: Path) -> None:
    path = data_dir / "bvh" / "cmu_05_20_mb.bvh"
    cm = ak.io.load_bvh(path)
    m = ak.io.load_bvh(path, scale=0.01, unit="m")
    assert m.skeleton.unit == "m"
    np.testing.assert_allclose(m.positions(), 0.01 * cm.positions(), atol=1e-12)
    np.testing.assert_allclose(m.joint_to_world()[..., :3, :3], cm.joint_to_world()[..., :3, :3])
    panda = ak.io.load_urdf(PANDA)
    p = panda.rest + 0.3
    big = scaled(panda, 100.0, unit="cm")
    p_cm = np.where(translation_params(panda), 100.0 * p, p)  # the fingers slide in cm
    np.testing.assert_allclose(big.fk(p_cm)[..., :3, 3], 100.0 * panda.fk(p)[..., :3, 3], atol=1e-9)
    # the prismatic fingers' limits are lengths too
    finger = panda.param_index("panda_finger_joint1")
    assert big.upper[finger] == pytest.approx(100.0 * panda.upper[finger])


def test_stand_up_turns_a_z_up_figure_into_y_up_exactly() -> None:
    panda = ak.io.load_urdf(PANDA)
    p = np.random.default_rng(3).uniform(panda.lower, panda.upper, (6, panda.dof))
    up = stand_up(panda)
    assert up.up_axis == "y"
    np.testing.assert_allclose(up.fk(p), up_to_y("z") @ panda.fk(p), atol=1e-14)
    # Z-up (x, y, z) is Y-up (x, z, -y), as Blender's glTF exporter writes it
    np.testing.assert_array_equal(up_to_y("z"), Z_UP_TO_Y_UP)


def _panda_scene(tmp_path: Path, up: str = "") -> ak.io.Scene:
    text = f"""\
        fps: 24
        frame_range: [0, 0]
        camera: {{position: [2.6, 0.5, 0.0], look_at: [0, 0.5, 0], fov: 50}}
        skeletons:
          - {{name: robot, urdf: {PANDA}{up}}}
        render: {{size: [160, 120], ground: false, background: "#000000", supersample: 1}}
    """
    return scene_of(text, tmp_path)


def _top_row_drawn(scene: ak.io.Scene) -> int:
    frames, camera, options = scene_frames(scene, scene.times)
    (image,) = list(render_frames(frames, camera, scene.render.size, **options))
    drawn = np.flatnonzero(np.asarray(image).max(axis=(1, 2)) > 40)
    return int(drawn.min())


def test_a_panda_in_a_scene_stands_with_its_hand_above_the_ground(tmp_path: Path) -> None:
    scene = _panda_scene(tmp_path)
    sk = scene.skeletons["robot"].skeleton
    hand = sk.joint_index("panda_hand")
    world = scene.joint_to_world("robot", sk.rest)
    assert world[hand, 1, 3] > 0.5  # metres above the Y-up ground
    np.testing.assert_allclose(world, Z_UP_TO_Y_UP @ sk.fk(sk.rest), atol=1e-15)
    # in the image: the camera looks level at 0.5 m; the arm reaches well above the centre
    assert _top_row_drawn(scene) < 60 - 15
    # the same robot declared Y-up (as it used to be drawn) lies on the floor, below it
    assert _top_row_drawn(_panda_scene(tmp_path, ", up_axis: y")) > 60


def test_scene_skeleton_transform_places_the_figure(tmp_path: Path) -> None:
    text = f"""\
        frame_range: [0, 0]
        skeletons:
          - name: robot
            urdf: {PANDA}
            transform:
              position: [1, 0, -2]
              rotation: {{euler: [0, 90, 0], order: XYZ, degrees: true}}
              scale: 2
    """
    scene = scene_of(text, tmp_path)
    sk = scene.skeletons["robot"].skeleton
    place = np.eye(4)
    place[:3, :3] = 2.0 * Rotation.from_euler("Y", 90, degrees=True).as_matrix()
    place[:3, 3] = [1, 0, -2]
    np.testing.assert_allclose(scene.skeleton_to_world("robot"), place @ Z_UP_TO_Y_UP, atol=1e-12)
    np.testing.assert_allclose(
        scene.joint_to_world("robot", sk.rest), place @ Z_UP_TO_Y_UP @ sk.fk(sk.rest), atol=1e-12
    )


def test_static_rotations_take_euler_axis_angle_and_quaternions() -> None:
    q = [
        float(c)
        for c in Rotation.from_euler("xyz", [90, 30, -20], degrees=True).as_quat(scalar_first=True)
    ]
    forms = [
        f"[{q[0]!r}, {q[1]!r}, {q[2]!r}, {q[3]!r}]",
        f"{{quaternion: [{q[0]!r}, {q[1]!r}, {q[2]!r}, {q[3]!r}]}}",
        "{euler: [90, 30, -20], order: XYZ, degrees: true, extrinsic: true}",
        "{euler: [-20, 30, 90], order: ZYX, degrees: true}",  # the same turn, intrinsic
        f"{{euler: [{np.pi / 2!r}, {np.pi / 6!r}, {-np.pi / 9!r}], extrinsic: true}}",
    ]
    for form in forms:
        text = "frame_range: [0, 0]\nobjects: [{name: b, shape: box, transform: {rotation: "
        got = scene_of(text + form + "}}]\n").objects["b"].rotation
        assert abs(abs(float(np.dot(got, q))) - 1.0) < 1e-12, form
    turn = (
        scene_of(
            "frame_range: [0, 0]\nobjects: [{name: b, shape: box, transform: "
            "{rotation: {axis: [0, 0, 2], angle: 90, degrees: true}}}]\n"
        )
        .objects["b"]
        .rotation
    )
    np.testing.assert_allclose(turn, [np.sqrt(0.5), 0, 0, np.sqrt(0.5)], atol=1e-15)
    (problem,) = problems_of(
        "frame_range: [0, 0]\nobjects: [{name: b, shape: box, transform: "
        "{rotation: {euler: [1, 2, 3], order: XYQ}}}]\n"
    )
    assert "objects[0].transform.rotation.order: unknown order 'XYQ'" in problem


def test_ik_targets_are_in_the_scene_s_frame_and_may_name_an_object() -> None:
    text = """\
        fps: 10
        frame_range: [0, 10]
        objects:
          - name: ball
            shape: sphere
            size: 0.05
            transform: {position: [0, 0, 0.2]}
            channels:
              position.x:
                interpolation: linear
                keys: [{time: 0, value: 1.2}, {time: 1, value: 0.8}]
              position.y: {expression: "0.6 + 0.6*t"}
        skeletons:
          - name: arm
            transform: {position: [0, 0.1, 0]}
            joints:
              - {name: base, type: ball}
              - {name: elbow, parent: base, type: revolute, axis: [0, 0, 1], offset: [0.8, 0, 0]}
              - {name: hand, parent: elbow, offset: [0.8, 0, 0]}
            ik: [{position: {joint: hand, target: objects/ball}}]
    """
    scene = scene_of(text)
    poses = scene.sample_frames()
    ball = poses["objects/ball/position"]
    (c,) = scene.ik_constraints("arm", scene.times)
    np.testing.assert_allclose(c.target, ball - [0, 0.1, 0], atol=1e-15)  # the arm's frame
    motion = scene.solve_ik("arm")
    sk = motion.skeleton
    hand = scene.joint_to_world("arm", motion.params)[:, sk.joint_index("hand"), :3, 3]
    np.testing.assert_allclose(hand, ball, atol=1e-6)
    problems = problems_of(text.replace("objects/ball}", "objects/bal}"))
    assert any("unknown object 'bal' (did you mean 'ball'?)" in p for p in problems)


# ------------------------------------------------------------------- errors in one pass
FOUR_MISTAKES = """\
    fps: 24
    camera: {position: [4, 2, 6], look_at: [0, 1, 0], fov: 0.5}
    objects:
      - name: ball
        shape: sphere
        channels:
          position:
            keys:
              - {time: 0, value: [0, 1]}
              - {time: 1, value: [1, 1, 0]}
    skeletons:
      - name: arm
        ik_method: lagrange
        joints:
          - {name: root, type: revolute, axis: [0, 0, 1], lower: -180, upper: 180}
          - {name: hand, parent: root, offset: [1, 0, 0]}
"""


def test_four_independent_mistakes_are_reported_in_one_run_and_nothing_else() -> None:
    assert problems_of(FOUR_MISTAKES) == [
        "<scene>:2: camera.fov: must be at least 1.0, found the number 0.5",
        "<scene>:9: objects[0].channels.position.keys[0].value: expected 3 numbers, found 2",
        "<scene>:13: skeletons[0].ik_method: unknown ik_method 'lagrange' (did you mean "
        "'sqp'?); known: differential, penalty, sqp",
        "<scene>:15: skeletons[0].joints[0].lower: -180 is beyond 2 pi radians: it looks "
        "like degrees; write 'degrees: true' on the joint, or give radians",
        "<scene>:15: skeletons[0].joints[0].upper: 180 is beyond 2 pi radians: it looks "
        "like degrees; write 'degrees: true' on the joint, or give radians",
    ]


def test_fixed_mistakes_load_and_degrees_are_converted() -> None:
    fixed = (
        FOUR_MISTAKES.replace("fov: 0.5", "fov: 179")
        .replace("value: [0, 1]}", "value: [0, 1, 0]}")
        .replace("lagrange", "sqp")
        .replace("upper: 180}", "upper: 180, degrees: true}")
    )
    sk = scene_of(fixed).skeletons["arm"].skeleton
    np.testing.assert_allclose([sk.lower[0], sk.upper[0]], [-np.pi, np.pi])
    assert problems_of(fixed.replace("fov: 179", "fov: 179.5")) == [
        "<scene>:2: camera.fov: must be at most 179.0, found the number 179.5"
    ]


def test_did_you_mean_knows_the_names_of_the_literature() -> None:
    for given, meant in (("newton", "penalty"), ("jacobian_transpose", "differential")):
        text = FOUR_MISTAKES.replace("lagrange", given)
        assert any(f"(did you mean {meant!r}?)" in p for p in problems_of(text))
    text = (
        "frame_range: [0, 1]\nobjects: [{name: b, shape: box, channels: {position.x: "
        "{interpolation: tcb, keys: [{time: 0, value: 0}, {time: 1, value: 1}]}}}]\n"
    )
    assert "(did you mean 'kochanek_bartels'?)" in problems_of(text)[0]


def test_a_vector_and_its_component_bound_together_warn_naming_the_place() -> None:
    text = """\
        frame_range: [0, 24]
        objects:
          - name: ball
            shape: sphere
            channels:
              position: {keys: [{time: 0, value: [0, 1, 0]}, {time: 1, value: [1, 2, 0]}]}
              position.y: {expression: "sin(t)"}
    """
    with pytest.warns(SceneWarning) as record:
        scene_of(text)
    (w,) = record
    assert str(w.message) == (
        "<scene>:7: objects[0].channels.position.y: overrides the y of position, which is "
        "bound too: the y values of position are not used (bind position alone, or its "
        "components one by one)"
    )
    components = text.replace(
        "position: {keys: [{time: 0, value: [0, 1, 0]}, {time: 1, value: [1, 2, 0]}]}",
        "position.x: {keys: [{time: 0, value: 0}, {time: 1, value: 1}]}",
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        scene_of(components)  # components bound one by one: nothing to warn about


# ------------------------------------------------------------- defaults from the motion
def test_squash_and_stretch_with_only_strength_squashes_at_every_contact() -> None:
    text = (ROOT / "examples" / "scenes" / "bounce.yaml").read_text()
    assert "squash_stretch: {strength: 0.35}" in text  # the example shows the default
    scene = load_scene(ROOT / "examples" / "scenes" / "bounce.yaml")
    stretch = scene.channels["objects/ball/stretch"]
    t = scene.times
    along = stretch.scales(t)[:, 0]
    y = scene.sample(t)["objects/ball/position"][:, 1]
    # the contacts of the expression: y is lowest there (radius 0.25 above the ground)
    fine = np.linspace(t[0], t[-1], 200001)
    y_fine = scene.sample(fine)["objects/ball/position"][:, 1]
    lows = fine[1:-1][(y_fine[1:-1] < y_fine[:-2]) & (y_fine[1:-1] < y_fine[2:])]
    assert lows.size == 4
    nearest = np.unique(np.round(lows * scene.fps).astype(int))
    assert (along[nearest] < 1.0).all()  # every contact frame shows a squash
    air = np.ones(t.shape, dtype=bool)
    for k in nearest:
        air[max(k - 2, 0) : k + 3] = False
    speed = np.linalg.norm(np.gradient(scene.sample(t)["objects/ball/position"], t, axis=0), axis=1)
    fastest = np.argsort(np.where(air, speed, -1.0))[-5:]
    assert (along[fastest] > 1.05).all()  # and the fastest frames in the air stretch
    assert np.ptp(y) > 1.0


def test_elastic_period_is_in_seconds_or_named_frames() -> None:
    def curve(period: str) -> ak.curves.Curve:
        text = (
            "fps: 24\nframe_range: [0, 24]\nobjects: [{name: b, shape: box, channels: "
            "{position.x: {keys: [{time: 0, value: 0, interpolation: elastic, easing: out"
            f"{period}}}, {{time: 1, value: 1}}]}}}}}}]\n"
        )
        return scene_of(text).curves["objects/b/position.x"]

    t = np.linspace(0, 1, 2001)

    def crossings(c: ak.curves.Curve) -> int:
        v = c(t) - 1.0
        return int(np.sum(np.signbit(v[1:]) != np.signbit(v[:-1])))

    default = curve("")  # Blender's 4.1 frames, at 24 fps: it wobbles within the second
    assert crossings(default) >= 4
    np.testing.assert_allclose(curve(", period_frames: 4.1")(t), default(t), atol=1e-6)
    np.testing.assert_allclose(curve(f", period: {4.1 / 24!r}")(t), default(t), atol=1e-6)
    assert crossings(curve(", period: 4.1")) <= 1  # 4.1 seconds: no wobble in 1 s


def test_blender_stands_the_panda_of_a_scene_up(tmp_path: Path) -> None:
    """Blender's own glTF importer puts the hand of the scene's Panda above its ground."""
    from tests.reference.blender import run_blender

    scene = _panda_scene(tmp_path)
    path = tmp_path / "panda.glb"
    ak.io.save_gltf(path, scene)
    answer = run_blender("blender_gltf.py", {"path": str(path), "names": ["panda_hand"]})
    hand = answer["positions"]["panda_hand"]
    assert hand is not None
    sk = scene.skeletons["robot"].skeleton
    want = scene.joint_to_world("robot", sk.rest)[sk.joint_index("panda_hand"), :3, 3]
    assert hand[2] > 0.5  # Blender is Z-up: its z is the file's y
    np.testing.assert_allclose(hand, [want[0], -want[2], want[1]], atol=1e-4)


def test_convert_stands_a_urdf_up_in_its_gltf(tmp_path: Path) -> None:
    ak.io.convert(PANDA, tmp_path / "panda.glb")
    back = ak.io.load_gltf(tmp_path / "panda.glb")
    motion = back.motion()
    hand = motion.positions()[0, motion.skeleton.joint_index("panda_hand")]
    assert hand[1] > 0.5  # glTF's +Y is up
    flat = tmp_path / "flat.glb"
    ak.io.convert(PANDA, flat, up_axis="y")  # told the file is Y-up: it lies down
    lying = ak.io.load_gltf(flat).motion()
    assert lying.positions()[0, lying.skeleton.joint_index("panda_hand"), 1] < 0.2


def test_a_bad_channel_yields_no_errors_about_what_uses_it() -> None:
    text = """\
        frame_range: [0, 24]
        objects:
          - name: box
            shape: box
            channels:
              position.x:
                interpolation: hermite
                keys: [{time: 0, value: 0}, {time: 0.5, value: [1, 2]}]
            modifiers:
              - anticipation: {channel: position.x, start: 0.2, end: 0.5}
              - squash_stretch: {motion: position.x}
              - timing: {channel: position.x, hold: {time: 0.1, duration: 0.2}}
        skeletons:
          - name: arm
            joints:
              - {name: root, type: revolute, axis: [0, 0, 1]}
              - {name: hand, parent: root, offset: [1, 0, 0]}
            channels:
              root.angle: {keys: [{time: 0, value: 0}, {time: 0.5, value: 1, tangent: [1, 2]}]}
            modifiers: [{follow_through: {channel: root.angle, start: 0, end: 0.5}}]
            ik: [{position: {joint: hnd, target: [1, 0, 0]}}]
    """
    assert problems_of(text) == [
        "<scene>:8: objects[0].channels.position.x.keys[1].value: expected a number (a "
        "scalar channel), found a list of 2",
        "<scene>:19: skeletons[0].channels.root.angle.keys[1].tangent: expected a number (a "
        "scalar channel), found a list of 2",
        "<scene>:21: skeletons[0].ik[0].position.joint: unknown joint 'hnd' of skeleton 'arm' "
        "(did you mean 'hand'?); known: root, hand",
    ]
    # a modifier of a channel the file does not give is still an error
    wrong = problems_of(
        text.replace("anticipation: {channel: position.x", "anticipation: {channel: position.z")
    )
    assert any(
        "modifiers[0].anticipation.channel: unknown channel 'position.z'" in p for p in wrong
    )
