"""Scene files: loading, sampling, the JSON Schema, saving, and every kind of error.

References: SciPy's interpolators (CubicHermiteSpline, CubicSpline, PchipInterpolator,
BarycentricInterpolator, Rotation / Slerp) and closed forms written here with numpy; the
library's own constructors where a scene channel must *be* that curve; ``jsonschema``
for the exported schema.
"""

from __future__ import annotations

import json
import math
import os
import textwrap
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st
from scipy.interpolate import (
    BarycentricInterpolator,
    CubicHermiteSpline,
    CubicSpline,
    PchipInterpolator,
)
from scipy.spatial.transform import Rotation, Slerp

import animkit as ak
from animkit import easing
from animkit.channels import squash_stretch
from animkit.curves import EXTRAPOLATIONS, SPLINE_BCS, Key, fcurve
from animkit.curves.fcurve import HANDLE_TYPES, INTERPOLATIONS
from animkit.errors import FileFormatError, InputError
from animkit.io import _scene_text
from animkit.io import scene as scene_module
from animkit.io.scene import (
    Scene,
    SceneError,
    load_scene,
    parse_scene,
    save_scene,
    scene_json_schema,
)
from animkit.io.scenefile import schema as schema_models
from animkit.skeleton.joints import EULER_ORDERS

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "scenes"
SCENES = Path(__file__).resolve().parent / "scenes"
EXAMPLE_FILES = sorted(p.name for p in EXAMPLES.iterdir() if p.suffix in (".yaml", ".json"))


def _read_document(path: Path) -> object:
    if path.suffix == ".json":
        return json.loads(path.read_text())
    return yaml.safe_load(path.read_text())


@pytest.fixture(scope="module")
def validator() -> jsonschema.protocols.Validator:
    schema = scene_json_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def _same_rotation(q1: np.ndarray, q2: np.ndarray, atol: float = 1e-12) -> None:
    dot = np.abs(np.sum(q1 * q2, axis=-1))
    np.testing.assert_allclose(dot, 1.0, atol=atol)


# ====================================================================== the examples
def test_examples_are_there() -> None:
    assert EXAMPLE_FILES == [
        "bounce.yaml",
        "clock.yaml",
        "mocap.yaml",
        "reach.json",
        "robot.yaml",
        "stage.yaml",
    ]


@pytest.mark.parametrize("name", EXAMPLE_FILES)
def test_example_loads_samples_and_matches_the_schema(
    name: str, validator: jsonschema.protocols.Validator
) -> None:
    path = EXAMPLES / name
    scene = load_scene(path)
    assert isinstance(scene, Scene)
    first, last = scene.frame_range
    poses = scene.sample_frames()
    assert poses.times.shape == (last - first + 1,)
    for prop in poses:
        assert np.isfinite(poses[prop]).all(), prop
        assert poses[prop].shape[0] == last - first + 1
    for obj in scene.objects.values():
        m = scene.object_to_world(obj.name, poses)
        assert m.shape == (last - first + 1, 4, 4)
        np.testing.assert_array_equal(m[:, 3], np.broadcast_to([0, 0, 0, 1.0], (len(m), 4)))
    for name_ in scene.skeletons:
        motion = scene.motion(name_)
        assert motion.params.shape == (last - first + 1, motion.skeleton.dof)
    assert scene.camera is not None
    frames = scene.camera_frames(poses)
    assert frames.position.shape == (last - first + 1, 3)
    assert scene.render.output is not None and scene.render.output.parent == EXAMPLES
    validator.validate(_read_document(path))


def test_schema_refuses_what_the_loader_refuses(validator: jsonschema.protocols.Validator) -> None:
    good = _read_document(EXAMPLES / "bounce.yaml")
    assert isinstance(good, dict)
    bad_cases = [
        {**good, "fps": "24"},
        {**good, "colour": 1},
        {**good, "objects": [{"name": "x", "shape": "sphre"}]},
        {**good, "objects": [{"name": "x", "shape": "box", "channels": {"position": {"k": 1}}}]},
        {**good, "frame_range": [0]},
        {**good, "skeletons": [{"name": "s"}]},  # none of bvh, urdf, joints
    ]
    for bad in bad_cases:
        with pytest.raises(jsonschema.ValidationError):
            validator.validate(bad)


def test_schema_names_match_the_library() -> None:
    assert set(INTERPOLATIONS) <= set(schema_models.INTERPOLATION_NAMES)
    assert set(easing.EASINGS) <= set(schema_models.INTERPOLATION_NAMES)
    assert tuple(schema_models.EXTRAPOLATION_NAMES) == tuple(EXTRAPOLATIONS)
    fields = schema_models.KeyedChannel.model_fields
    assert set(typing_args(fields["bc"].annotation)) == set(SPLINE_BCS)
    key_fields = schema_models.KeySpec.model_fields
    assert set(typing_args(key_fields["handle_left_type"].annotation)) == set(HANDLE_TYPES)
    joint_fields = schema_models.JointSpec.model_fields
    assert set(typing_args(joint_fields["order"].annotation)) == set(EULER_ORDERS)
    methods = schema_models.SkeletonSpec.model_fields["ik_method"].annotation
    assert set(typing_args(methods)) == set(ak.ik.METHODS)
    assert set(schema_models.SHAPE_NAMES) <= {"sphere", "box", "cylinder", "capsule", "plane"} | {
        "lamp",
        "image",
    }
    for shape in schema_models.SHAPE_NAMES:
        assert callable(getattr(ak.render, "image_plane" if shape == "image" else shape))


def typing_args(tp: object) -> list[object]:
    """The values of a Literal type, or of the Literals in a union."""
    import typing

    if typing.get_origin(tp) is typing.Literal:
        return list(typing.get_args(tp))
    return [v for arg in typing.get_args(tp) for v in typing_args(arg)]


# ============================================================ sampling vs the channels
def test_bounce_follows_the_closed_form() -> None:
    scene = load_scene(EXAMPLES / "bounce.yaml")
    t = scene.times
    poses = scene.sample_frames()
    r, h, omega, theta0, k = 0.25, 1.8, 3.2, 1.5707963, 0.45
    y = r + h * np.abs(np.sin(omega * t + theta0)) * np.exp(-k * t)
    np.testing.assert_allclose(poses["objects/ball/position"][:, 1], y, rtol=0, atol=1e-14)
    # x: a Hermite segment, as SciPy's cubic Hermite spline
    x = CubicHermiteSpline([0.0, 4.0], [-3.0, 3.0], [2.0, 0.6])(t)
    np.testing.assert_allclose(poses["objects/ball/position"][:, 0], x, atol=1e-12)
    np.testing.assert_array_equal(poses["objects/ball/position"][:, 2], 0.0)
    # squash and stretch: volume kept at every frame, and the modifier built directly on
    # the same motion gives the same matrices
    stretch = poses["objects/ball/stretch"]
    np.testing.assert_allclose(np.linalg.det(stretch), 1.0, atol=1e-12)
    assert np.abs(stretch - np.eye(3)).max() > 0.1  # it does squash and stretch

    class Motion2D:
        shape = (3,)

        def sample(self, tt: np.ndarray) -> np.ndarray:
            tt = np.asarray(tt, dtype=np.float64)
            yy = r + h * np.abs(np.sin(omega * tt + theta0)) * np.exp(-k * tt)
            xx = CubicHermiteSpline([0.0, 4.0], [-3.0, 3.0], [2.0, 0.6])(tt)
            return np.stack([xx, yy, np.zeros_like(tt)], axis=-1)

    # the file sets only the strength: ground, contact and reference speed come from the
    # motion (its lowest height, the radius; its top speed)
    made = scene.channels["objects/ball/stretch"]
    assert made.ground == pytest.approx(r, abs=1e-4)
    fine = np.linspace(0.0, 4.0, 20001)
    top = np.linalg.norm(np.gradient(Motion2D().sample(fine), fine, axis=0), axis=1).max()
    assert made.reference_speed == pytest.approx(top, rel=0.02)
    assert 0.0 < made.contact < 0.5
    direct = squash_stretch(
        Motion2D(),
        strength=0.35,
        reference_speed=made.reference_speed,
        ground=made.ground,
        contact=made.contact,
    )
    np.testing.assert_allclose(stretch, direct.sample(t), atol=1e-6)
    # the matrix acts on the ball: object_to_world = T @ M @ R @ S
    m = scene.object_to_world("ball", poses)
    np.testing.assert_allclose(m[:, :3, :3], stretch, atol=1e-15)
    np.testing.assert_allclose(m[:, :3, 3], poses["objects/ball/position"], atol=1e-15)


def test_clock_hands_agree_and_point_where_the_angles_say() -> None:
    scene = load_scene(EXAMPLES / "clock.yaml")
    t = scene.times
    poses = scene.sample_frames()
    seconds = 36480 + 120 * t
    turns = {"hour": 43200.0, "minute": 3600.0, "second": 60.0}
    for hand, period in turns.items():
        angle = 2 * np.pi * seconds / period
        expected = Rotation.from_rotvec(angle[:, None] * [0, 0, -1.0]).as_quat(scalar_first=True)
        _same_rotation(poses[f"objects/{hand}/rotation"], expected, atol=1e-12)
        # the tip of the hand, on the face: (sin a, cos a) times the reach
        obj = scene.objects[hand]
        length = obj.dimensions["size"][1]
        tip = scene.object_to_world(hand, poses) @ [0, length / 2, 0, 1]
        reach = obj.offset[1] + length / 2
        np.testing.assert_allclose(tip[:, 0], reach * np.sin(angle), atol=1e-12)
        np.testing.assert_allclose(tip[:, 1], reach * np.cos(angle), atol=1e-12)
    hour, minute = (scene.clip[f"objects/{h}/rotation"] for h in ("hour", "minute"))
    assert hour is not minute
    # 10:08:00 at t = 0: hour hand just past ten
    a0 = 2 * np.pi * 36480 / 43200
    assert math.isclose(math.degrees(a0), 304.0)


def test_keyed_channels_are_the_curves_built_directly() -> None:
    scene = load_scene(SCENES / "kinds.yaml")
    t = np.linspace(-0.6, 3.2, 501)
    c = scene.curves

    def same(path: str, expected: np.ndarray, atol: float = 1e-12) -> None:
        np.testing.assert_allclose(c[path](t), expected, atol=atol, err_msg=path)
        np.testing.assert_allclose(scene.clip[path].sample(t), expected, atol=atol)

    a = "objects/a/"
    same(a + "position.x", np.interp(t, [0, 0.5, 2], [0, 2, -1]))
    same(a + "position.y", np.where(t < 1, 0.0, 3.0))
    z = CubicSpline([0, 0.4, 1.1, 2], [0, 1, -0.5, 0.25], bc_type="clamped")
    inside = np.clip(t, 0, 2)
    expected_z = z(inside) + (t < 0) * t * z(0, 1) + (t > 2) * (t - 2) * z(2, 1)
    same(a + "position.z", expected_z)
    k = [0, 1, 1.5, 2.5]
    v = [1, 2, 1.2, 1]
    same(a + "scale.x", ak.curves.catmull_rom(k, v)(t))
    same(a + "scale.y", ak.curves.cardinal(k, v, tension=0.3)(t))
    same(a + "scale.z", ak.curves.kochanek_bartels(k, v, 0.2, -0.4, 0.5)(t))
    pchip = PchipInterpolator([0, 1, 1.2, 2], [0, 0.8, 0.8, 0.1])
    same(a + "color.r", pchip(np.clip(t, 0, 2)), atol=1e-12)
    bary = BarycentricInterpolator([0, 1, 2], [0.2, 0.9, 0.4])
    same(a + "color.g", bary(np.clip(t, 0, 2)), atol=1e-12)
    keys = [Key(0.0, 0.1), Key(0.5, 0.9), Key(1.5, 0.5)]  # frames 0, 15, 45 at 30 fps
    same(a + "color.b", fcurve(keys, extrapolation="cycle")(t))
    quats = [[1, 0, 0, 0], [0.8, 0.6, 0, 0], [0.6, 0, 0.8, 0]]
    _same_rotation(c[a + "rotation"](t), ak.curves.squad([0, 1, 2], quats)(t))

    b = "objects/b/"
    # the design's example: broken tangents (a key with one of them uses it on both sides)
    m_in = [[1, 0, 0], [1, -4, 0], [1, 0, 0]]
    m_out = [[1, 0, 0], [1, 4, 0], [1, 0, 0]]
    values = [[0, 1, 0], [1, 0, 0], [2, 1, 0]]
    same(
        b + "position",
        ak.curves.hermite([0, 0.5, 1], values, in_tangents=m_in, out_tangents=m_out)(t),
    )
    for seg, (lo, hi) in enumerate([(0.0, 0.5), (0.5, 1.0)]):
        inside = t[(t >= lo) & (t <= hi)]
        ref = CubicHermiteSpline([lo, hi], values[seg : seg + 2], [m_out[seg], m_in[seg + 1]])
        np.testing.assert_allclose(c[b + "position"](inside), ref(inside), atol=1e-12)
    rot = Slerp([0, 2], Rotation.from_quat([[1, 0, 0, 0], [0, 0, 1, 0]], scalar_first=True))
    expected_rot = rot(np.clip(t, 0, 2)).as_quat(scalar_first=True)
    _same_rotation(c[b + "rotation"](t), expected_rot, atol=1e-12)
    same(b + "scale.y", ak.curves.catmull_rom([0, 1, 1.5, 2], [1, 1.5, 0.5, 1])(t))

    mixed = "objects/mixed/"
    # hermite segments become Bezier segments with handles at a third: still the cubic
    px = c[mixed + "position.x"]
    assert isinstance(px, ak.curves.FCurve)
    for (lo, hi), vals, slopes in [
        ((0.0, 1.0), [0, 1], [2, -1]),
        ((1.0, 1.5), [1, 3], [-1, 1.0]),  # key 2 has no tangent: Catmull-Rom (2 - 1) / 1
    ]:
        inside = np.linspace(lo, hi, 41)
        ref = CubicHermiteSpline([lo, hi], vals, slopes)(inside)
        np.testing.assert_allclose(px(inside), ref, atol=1e-9)
    lin = np.linspace(1.5, 2.0, 11)
    np.testing.assert_allclose(px(lin), np.interp(lin, [1.5, 2], [3, 2]), atol=1e-12)
    third = 1 / 3
    direct = fcurve(
        [
            Key(0, 0, "bezier", handle_right=(third, 2 * third), handle_right_type="free"),
            Key(
                1,
                1,
                "bezier",
                handle_left=(1 - third, 1 + third),
                handle_right=(1 + 0.5 * third, 1 - 0.5 * third),
                handle_left_type="free",
                handle_right_type="free",
            ),
            Key(
                1.5,
                3,
                "linear",
                handle_left=(1.5 - 0.5 * third, 3 - 0.5 * third),
                handle_left_type="free",
            ),
            Key(2, 2, "bezier", handle_right=(2.4, 4), handle_right_type="free"),
            Key(3, 0, "bezier"),
        ],
        precision="float64",  # hermite-like segments in a scene are exact cubics
    )
    np.testing.assert_allclose(px(t), direct(t), atol=1e-12)
    blender = fcurve(
        [
            Key(0, 0, "back", easing="out", back=2.5),
            Key(1, 2, "elastic", amplitude=0.5, period=0.2),
            Key(2, -1, "bounce"),
            Key(3, 1),
        ]
    )
    same(mixed + "position.y", blender(t))
    same(mixed + "position.z", np.interp(t, [0, 2], [0, np.pi / 2]))


@given(
    st.lists(st.floats(0.01, 2.0), min_size=2, max_size=12),
    st.lists(st.floats(-50, 50), min_size=12, max_size=12),
)
def test_linear_keys_follow_numpy_interp(steps: list[float], values: list[float]) -> None:
    times = np.cumsum(steps)
    vals = values[: len(times)]
    keys = [{"time": float(t), "value": v} for t, v in zip(times, vals, strict=True)]
    channel = {"interpolation": "linear", "keys": keys}
    doc = {"frame_range": [0, 10], "objects": [{"name": "a", "shape": "box"}]}
    doc["objects"][0]["channels"] = {"position.x": channel}  # type: ignore[index]
    scene = parse_scene(json.dumps(doc), format="json")
    probe = np.linspace(times[0] - 1, times[-1] + 1, 97)
    got = scene.sample(probe)["objects/a/position.x"]
    np.testing.assert_allclose(got, np.interp(probe, times, vals), rtol=1e-12, atol=1e-9)


def test_mocap_plays_the_file_and_overrides_one_channel() -> None:
    scene = load_scene(EXAMPLES / "mocap.yaml")
    entry = scene.skeletons["dancer"]
    motion = entry.file_motion
    assert motion is not None and entry.source == "bvh"
    assert scene.frame_range == (0, 48)  # from the file's 49 frames at 24 fps
    direct = ak.io.load_bvh(EXAMPLES / "mocap.bvh")
    np.testing.assert_array_equal(direct.params, motion.params)
    params = scene.skeleton_params("dancer", scene.sample(motion.times))
    head = list(motion.skeleton.param_names).index("Head.ry")
    others = [i for i in range(motion.skeleton.dof) if i != head]
    np.testing.assert_allclose(params[:, others], motion.params[:, others], atol=1e-12)
    # Head.y: keyed in degrees, eased (sine in-out) from frame 18 to frame 30
    f = np.array([0, 18, 24, 30, 40])
    got = scene.skeleton_params("dancer", scene.sample_frames(f))[:, head]
    x = (24 - 18) / 12
    eased = 0.5 - 0.5 * np.cos(np.pi * x)
    expected = np.radians([0, 0, 35 * eased, 35, 35])
    np.testing.assert_allclose(got, expected, atol=1e-9)


def test_reach_solves_ik_onto_the_moving_target() -> None:
    scene = load_scene(EXAMPLES / "reach.json")
    constraints = scene.ik_constraints("arm")
    assert len(constraints) == 1 and isinstance(constraints[0], ak.ik.Position)
    assert constraints[0].time_varying
    motion = scene.solve_ik("arm")
    poses = scene.sample_frames()
    target = poses["skeletons/arm/ik/hand/position"]
    keys = [[0.8, 1.0, 0.0], [0.6, 1.3, 0.4], [-0.3, 1.2, 0.5], [0.8, 1.0, 0.0]]
    np.testing.assert_allclose(target, ak.curves.catmull_rom([0, 1, 2, 3], keys)(scene.times))
    np.testing.assert_allclose(target, poses["objects/target/position"])
    hand = motion.skeleton.points(motion.params, "hand")
    assert np.abs(hand - target).max() < 1e-6
    sk = motion.skeleton
    assert (motion.params >= sk.lower - 1e-12).all() and (motion.params <= sk.upper + 1e-12).all()
    sampled = scene.ik_constraints("arm", t=scene.times[:5])
    assert isinstance(sampled[0], ak.ik.Position)
    np.testing.assert_allclose(sampled[0].target, target[:5])


def test_urdf_skeleton_and_pose_target() -> None:
    scene = load_scene(SCENES / "arm_urdf.yaml")
    entry = scene.skeletons["robot"]
    assert entry.source == "urdf" and entry.file == (SCENES / "arm.urdf").resolve()
    # the file binds the URDF joints' names, aliases of the parameters named by the rule
    assert entry.skeleton.param_names == ("upper.ry", "fore.ry")
    aliases = entry.skeleton.param_aliases
    assert (aliases["shoulder"], aliases["elbow"]) == ("upper.ry", "fore.ry")
    poses = scene.sample_frames()
    t = scene.times
    params = scene.skeleton_params("robot", poses)
    np.testing.assert_allclose(params[:, 0], np.interp(t, [0, 2], [0, 1]), atol=1e-15)
    np.testing.assert_allclose(params[:, 1], 0.5 * np.sin(np.pi * t), atol=1e-15)
    (pose,) = scene.ik_constraints("robot", t=np.array([1.0]))
    assert isinstance(pose, ak.ik.Pose)
    # the targets are in the scene's Y-up frame; the constraint is in the robot's Z-up one
    world = np.eye(4)
    world[:3, :3] = Rotation.from_rotvec([0, 0, -0.6]).as_matrix()
    world[:3, 3] = [0.3, 0.7, 0]
    z_up_to_y_up = np.array([[1, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1.0]])
    np.testing.assert_allclose(scene.skeleton_to_world("robot"), z_up_to_y_up, atol=1e-15)
    np.testing.assert_allclose(pose.target[0], z_up_to_y_up.T @ world, atol=1e-12)
    np.testing.assert_allclose(pose.target[0][:3, 3], [0.3, 0, 0.7], atol=1e-12)


def test_modifiers_are_the_library_functions_applied_in_order(tmp_path: Path) -> None:
    text = """\
        frame_range: [0, 60]
        fps: 20
        objects:
          - name: box
            shape: box
            channels:
              position.x:
                interpolation: linear
                keys: [{time: 0, value: 0}, {time: 1, value: 1}, {time: 2, value: 1}]
              position.y:
                interpolation: linear
                keys: [{time: 0, value: 0}, {time: 3, value: 2}]
            modifiers:
              - anticipation:
                  {channel: position.x, start: 0.5, end: 1.0, amount: 0.3, duration: 0.4}
              - follow_through:
                  {channel: position.x, start: 0.5, end: 1.0, amount: 0.2, bounces: 3}
              - timing: {channel: position.y, hold: {time: 1.0, duration: 0.5}}
              - timing: {ease: {start: 2.0, end: 3.0, mode: out, kind: cubic}}
        skeletons:
          - name: arm
            joints: [{name: j, type: revolute, axis: [0, 0, 1]}]
            channels:
              j.angle: {keys: [{time: 0, value: 0}, {time: 1, value: 1}], interpolation: linear}
            modifiers:
              - timing:
                  channel: j.angle
                  retime_keys:
                    key_times: [0, 1]
                    new_times: [0, 2]
                    charts: [{inbetweens: 3, spacing: halves, mode: out}]
        """
    path = tmp_path / "mods.yaml"
    path.write_text(textwrap.dedent(text))
    scene = load_scene(path)
    t = np.linspace(-0.5, 3.5, 161)
    ch = ak.channels
    x = ak.curves.linear([0, 1, 2], [0, 1, 1])
    x = ch.anticipation(x, 0.5, 1.0, 0.3, 0.4)
    x = ch.follow_through(x, 0.5, 1.0, 0.2, 0.5, 3)
    y = ch.hold(ak.curves.linear([0, 3], [0, 2]), 1.0, 0.5)
    x, y = (ch.ease_between(c, 2.0, 3.0, mode="out", kind="cubic") for c in (x, y))
    poses = scene.sample(t)
    np.testing.assert_allclose(poses["objects/box/position.x"], x.sample(t), atol=1e-14)
    np.testing.assert_allclose(poses["objects/box/position.y"], y.sample(t), atol=1e-14)
    chart = ch.timing_chart(3, "halves", "out")
    angle = ch.retime_keys(ak.curves.linear([0, 1], [0, 1]), [0, 1], [0, 2], [chart])
    np.testing.assert_allclose(poses["skeletons/arm/j.rz"], angle.sample(t), atol=1e-14)
    # the retimed keys keep their values at their new times
    np.testing.assert_allclose(scene.sample([0.0, 2.0])["skeletons/arm/j.rz"], [0, 1])


def test_camera_channels_and_render_settings(tmp_path: Path) -> None:
    text = """\
        fps: 10
        frame_range: [0, 10]
        camera:
          position: [0, 1, 5]
          fov: 50
          projection: orthographic
          channels:
            fov: {interpolation: linear, keys: [{time: 0, value: 30}, {time: 1, value: 60}]}
            position.x: {expression: "2*t"}
        render:
          size: [320, 200]
          fps: 25
          background: {top: "#000000", horizon: white}
          ground: {kind: grid, tile: 0.25, colors: ["#101010", [1, 0, 0]]}
          onion_skin: true
          output: frames/
          supersample: 3
        """
    path = tmp_path / "cam.yaml"
    path.write_text(textwrap.dedent(text))
    scene = load_scene(path)
    poses = scene.sample_frames()
    t = scene.times
    np.testing.assert_allclose(poses["camera/fov"], np.radians(30 + 30 * t), atol=1e-15)
    np.testing.assert_allclose(poses["camera/position"], np.stack([2 * t, 1 + 0 * t, 5 + 0 * t], 1))
    assert scene.camera is not None and scene.camera.projection == "orthographic"
    assert math.isclose(scene.camera.fov, math.radians(50))
    assert set(scene.camera.animated) == {"fov", "position.x"}
    r = scene.render
    assert r.size == (320, 200) and r.fps == 25 and r.supersample == 3
    assert r.background == ((0.0, 0.0, 0.0), (1.0, 1.0, 1.0))
    assert r.ground is not None and r.ground.kind == "grid" and r.ground.tile == 0.25
    assert r.ground.colors == ((16 / 255,) * 3, (1.0, 0.0, 0.0))
    assert r.onion_skin == scene_module.OnionSkinSettings()
    assert r.output == tmp_path / "frames"
    times = scene.render_times()
    np.testing.assert_allclose(times, np.arange(26) / 25)


def test_inline_skeleton_is_the_builder_skeleton(rng: np.random.Generator) -> None:
    text = """\
        frame_range: [0, 4]
        skeletons:
          - name: fig
            joints:
              - {name: root, type: free, order: XYZ, offset: [0, 1, 0]}
              - {name: hip, parent: root, type: ball, offset: [0.1, 0, 0], lower: -1, upper: 1}
              - {name: knee, parent: hip, type: revolute, axis: [1, 0, 0], offset: [0, -0.4, 0]}
              - {name: slide, parent: knee, type: prismatic, axis: [0, 1, 0], rest: 0.1}
              - {name: wrist, parent: slide, type: universal, axis1: [1, 0, 0], axis2: [0, 0, 1]}
              - {name: head, parent: root, type: ball_exp, offset: [0, 0.6, 0]}
              - {name: tip, parent: wrist, offset: [0, -0.1, 0]}
        """
    scene = parse_scene(textwrap.dedent(text))
    sk = scene.skeletons["fig"].skeleton
    sb = ak.skeleton
    direct = (
        sb.SkeletonBuilder()
        .add("root", sb.Free("XYZ"), offset=(0, 1, 0))
        .add("hip", sb.Ball("ZXY"), parent="root", offset=(0.1, 0, 0), lower=-1, upper=1)
        .add("knee", sb.Revolute((1, 0, 0)), parent="hip", offset=(0, -0.4, 0))
        .add("slide", sb.Prismatic((0, 1, 0)), parent="knee", rest=0.1)
        .add("wrist", sb.Universal((1, 0, 0), (0, 0, 1)), parent="slide")
        .add("head", sb.BallExp(), parent="root", offset=(0, 0.6, 0))
        .add("tip", parent="wrist", offset=(0, -0.1, 0))
        .build()
    )
    assert sk.joint_names == direct.joint_names and sk.param_names == direct.param_names
    np.testing.assert_array_equal(sk.lower, direct.lower)
    np.testing.assert_array_equal(sk.rest, direct.rest)
    p = rng.uniform(-1, 1, (7, sk.dof))
    np.testing.assert_allclose(sk.fk(p), direct.fk(p), atol=1e-15)
    # no channel: every frame at the rest pose
    motion = scene.motion("fig")
    np.testing.assert_array_equal(motion.params, np.broadcast_to(sk.rest, (5, sk.dof)))


def test_builtins_and_object_settings() -> None:
    text = """\
        fps: 25
        frame_range: [0, 50]
        objects:
          - name: ball
            shape: sphere
            visible: false
            color: tab:blue
            transform: {scale: 2, rotation: [0, 0, 0, 3]}
            channels:
              position.y: {bouncing_ball: {omega: 5, theta0: 0.2, k: {value: 0.3}, height: 2}}
              position.x:
                expression: "a*t"
                params:
                  a: {interpolation: linear, keys: [{time: 0, value: 1}, {time: 2, value: 3}]}
          - name: tube
            shape: cylinder
            size: [0.2, 3]
          - {name: pill, shape: capsule, size: 0.1}
          - {name: floor, shape: plane, size: [4, 2]}
          - {name: luxo, shape: lamp, size: 0.5}
        """
    scene = parse_scene(textwrap.dedent(text))
    poses = scene.sample_frames()
    t = scene.times
    y = 2 * np.abs(np.sin(5 * t + 0.2)) * np.exp(-0.3 * t)
    np.testing.assert_allclose(poses["objects/ball/position.y"], y, atol=1e-14)
    np.testing.assert_allclose(poses["objects/ball/position"][:, 0], (1 + t) * t, atol=1e-14)
    np.testing.assert_array_equal(poses["objects/ball/visibility"], 0.0)
    np.testing.assert_array_equal(poses["objects/ball/scale"], 2.0)
    tab_blue = np.array([0x1F, 0x77, 0xB4]) / 255  # matplotlib's "tab:blue", #1f77b4
    np.testing.assert_allclose(poses["objects/ball/color"], np.tile(tab_blue, (51, 1)))
    ball = scene.objects["ball"]
    np.testing.assert_array_equal(ball.rotation, [0, 0, 0, 1])
    assert not ball.visible and ball.shape == "sphere" and ball.dimensions == {"radius": 0.5}
    dims = {name: o.dimensions for name, o in scene.objects.items()}
    assert dims["tube"] == {"radius": 0.2, "height": 3.0}
    assert dims["pill"] == {"radius": 0.1, "length": 1.0}
    assert dims["floor"] == {"size": (4.0, 2.0)}
    assert dims["luxo"] == {"scale": 0.5}
    for name, o in scene.objects.items():  # the renderer's shapes take these arguments
        getattr(ak.render, o.shape)(**o.dimensions)
        assert set(o.paths) >= {"position", "rotation", "scale", "color", "visibility"}, name


def test_frame_range_defaults_to_the_last_key() -> None:
    keys = "[{time: 0, value: 0}, {time: 1.02, value: 1}]"
    text = (
        f"fps: 24\nobjects: [{{name: a, shape: box, channels: {{position.x: {{keys: {keys}}}}}}}]\n"
    )
    assert parse_scene(text).frame_range == (0, 25)


def test_yaml_anchors_and_merges_are_plain_data() -> None:
    text = """\
        frame_range: [0, 10]
        objects:
          - &ball
            name: a
            shape: sphere
            size: 0.3
            channels: {position.y: &y {expression: "abs(sin(3*t))"}}
          - <<: *ball
            name: b
            channels: {position.x: *y}
        """
    scene = parse_scene(textwrap.dedent(text))
    poses = scene.sample_frames()
    t = scene.times
    np.testing.assert_allclose(poses["objects/a/position.y"], np.abs(np.sin(3 * t)))
    np.testing.assert_allclose(poses["objects/b/position.x"], np.abs(np.sin(3 * t)))
    assert scene.objects["b"].dimensions == {"radius": 0.3}


# =========================================================================== saving
@pytest.mark.parametrize("name", EXAMPLE_FILES)
@pytest.mark.parametrize("suffix", [".yaml", ".json"])
def test_save_and_load_again_gives_the_same_animation(
    name: str, suffix: str, tmp_path: Path
) -> None:
    scene = load_scene(EXAMPLES / name)
    out = tmp_path / "elsewhere" / f"copy{suffix}"
    out.parent.mkdir()
    assert save_scene(scene, out) == out
    assert sorted(p.name for p in out.parent.iterdir()) == [out.name]  # no temporary left
    again = load_scene(out)
    for sk in again.skeletons.values():  # file references follow the new folder
        if sk.file is not None:
            assert sk.file == scene.skeletons[sk.name].file
    # the output stays next to the scene file
    assert again.render.output == out.parent / scene.document["render"]["output"]
    a, b = scene.sample_frames(), again.sample_frames()
    assert list(a) == list(b)
    for prop in a:
        np.testing.assert_array_equal(a[prop], b[prop])


def test_save_refuses_a_bad_document_and_writes_nothing(tmp_path: Path) -> None:
    out = tmp_path / "scene.yaml"
    out.write_text("fps: 24\n")  # an existing file is left as it is
    bad = {"fps": 24, "frame_range": [0, 10], "objects": [{"name": "a", "shape": "sphre"}]}
    with pytest.raises(SceneError) as info:
        save_scene(bad, out)
    assert str(info.value) == (
        f"{out}: objects[0].shape: unknown shape 'sphre' (did you mean 'sphere'?); "
        "known: sphere, box, cylinder, capsule, plane, lamp, image"
    )
    assert out.read_text() == "fps: 24\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.yaml"]
    with pytest.raises(InputError, match="ending in"):
        save_scene({"frame_range": [0, 1]}, tmp_path / "scene.txt")


def test_save_writes_numpy_values_as_plain_numbers(tmp_path: Path) -> None:
    doc = {
        "fps": np.float64(30),
        "frame_range": [0, np.int64(30)],
        "objects": [
            {
                "name": "a",
                "shape": "box",
                "channels": {
                    "position": {
                        "interpolation": "linear",
                        "keys": [
                            {"time": 0.0, "value": np.zeros(3)},
                            {"time": 1.0, "value": np.array([1.0, 2.0, 3.0])},
                        ],
                    }
                },
            }
        ],
    }
    out = save_scene(doc, tmp_path / "numpy.json")
    data = json.loads(out.read_text())
    assert data["objects"][0]["channels"]["position"]["keys"][1]["value"] == [1.0, 2.0, 3.0]
    scene = load_scene(out)
    np.testing.assert_allclose(scene.sample([0.5])["objects/a/position"], [[0.5, 1.0, 1.5]])


# =========================================================================== errors
def _refused(tmp_path: Path, text: str, name: str = "scene.yaml", **kwargs: object) -> str:
    """Load a bad scene: the one error's text; nothing may be written next to it."""
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    before = sorted(p.name for p in tmp_path.iterdir())
    with pytest.raises(SceneError) as info:
        load_scene(path, **kwargs)  # type: ignore[arg-type]
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert not (tmp_path / "out.mp4").exists()
    err = info.value
    assert isinstance(err, FileFormatError) and isinstance(err, ValueError)
    assert str(err) == "\n".join(str(p) for p in err.problems)
    return str(err)


BALL = textwrap.dedent("""\
    fps: 24
    frame_range: [0, 48]
    render: {output: out.mp4}
    objects:
      - name: ball
        shape: sphere
    """)


def test_error_wrong_type(tmp_path: Path) -> None:
    msg = _refused(tmp_path, BALL.replace("fps: 24", 'fps: "24"'))
    assert msg == f"{tmp_path / 'scene.yaml'}:1: fps: expected a number, found the string '24'"


def test_error_missing_field(tmp_path: Path) -> None:
    msg = _refused(tmp_path, BALL.replace("    shape: sphere\n", ""))
    assert msg == f"{tmp_path / 'scene.yaml'}:5: objects[0].shape: required field missing"


def test_error_unknown_field_with_a_suggestion(tmp_path: Path) -> None:
    msg = _refused(tmp_path, BALL + "    colour: red\n")
    assert msg == (
        f"{tmp_path / 'scene.yaml'}:7: objects[0].colour: unknown field 'colour' "
        "(did you mean 'color'?); known fields: name, shape, size, color, transform, visible, "
        "shadow, channels, modifiers, image, alpha, parent, constraints"
    )


def test_error_unknown_shape_lists_the_known_ones(tmp_path: Path) -> None:
    msg = _refused(tmp_path, BALL.replace("shape: sphere", "shape: cube"))
    assert msg == (
        f"{tmp_path / 'scene.yaml'}:6: objects[0].shape: unknown shape 'cube' "
        "(did you mean 'box'?); known: sphere, box, cylinder, capsule, plane, lamp, image"
    )


def test_error_bad_key_order(tmp_path: Path) -> None:
    text = BALL + textwrap.indent(
        textwrap.dedent("""\
            channels:
              position:
                interpolation: linear
                keys:
                  - {time: 0.0, value: [0, 1, 0]}
                  - {time: 1.0, value: [1, 1, 0]}
                  - {time: 1.5, value: [2, 1, 0]}
                  - {time: 1.2, value: [3, 1, 0]}
            """),
        "    ",
    )
    msg = _refused(tmp_path, text)
    assert msg == (
        f"{tmp_path / 'scene.yaml'}:14: objects[0].channels.position.keys[3].time: must be "
        "greater than 1.5 (keys[2].time: key times increase strictly), found 1.2"
    )


def test_error_bad_interpolation_name(tmp_path: Path) -> None:
    text = (
        BALL
        + "    channels: {position.y: {interpolation: cubic-spline, keys: [{time: 0, value: 1}]}}\n"
    )
    msg = _refused(tmp_path, text)
    assert msg.startswith(
        f"{tmp_path / 'scene.yaml'}:7: objects[0].channels.position.y.interpolation: unknown "
        "interpolation 'cubic-spline' (did you mean 'cubic_spline'?); known: step, constant, "
        "linear,"
    )


def test_error_too_few_keys_and_wrong_value_sizes(tmp_path: Path) -> None:
    text = BALL + textwrap.indent(
        textwrap.dedent("""\
            channels:
              position.y: {interpolation: hermite, keys: [{time: 0, value: 1}]}
              position: {keys: [{time: 0, value: 1}]}
              rotation: {interpolation: linear, keys: [{time: 0, value: [1, 0, 0, 0]}]}
            """),
        "    ",
    )
    path = tmp_path / "scene.yaml"
    assert _refused(tmp_path, text).split("\n") == [
        f"{path}:8: objects[0].channels.position.y.keys: hermite interpolation needs at least "
        "2 keys, found 1",
        f"{path}:9: objects[0].channels.position.keys[0].value: expected 3 numbers, found the "
        "number 1; to animate one component, bind it alone (e.g. position.y)",
        f"{path}:10: objects[0].channels.rotation.interpolation: 'linear' does not interpolate "
        "rotations; expected one of slerp, squad, step, constant",
    ]


def test_error_unknown_joint_and_parameter(tmp_path: Path) -> None:
    text = """\
        frame_range: [0, 10]
        skeletons:
          - name: arm
            joints:
              - {name: base, type: revolute, axis: [0, 0, 1]}
              - {name: hand, parent: base, offset: [0, 1, 0]}
            channels: {base.angel: {value: 0.5}}
            ik:
              - position: {joint: hnad, target: [0, 1, 0]}
              - orientation: {joint: elbow, target: [1, 0, 0, 0]}
        """
    path = tmp_path / "scene.yaml"
    assert _refused(tmp_path, text).split("\n") == [
        f"{path}:7: skeletons[0].channels.base.angel: unknown parameter 'base.angel' of skeleton "
        "'arm' (did you mean 'base.angle'?); known: base.rz",
        f"{path}:9: skeletons[0].ik[0].position.joint: unknown joint 'hnad' of skeleton 'arm' "
        "(did you mean 'hand'?); known: base, hand",
        f"{path}:10: skeletons[0].ik[1].orientation.joint: unknown joint 'elbow' of skeleton "
        "'arm'; known: base, hand",
    ]


def test_error_unknown_joint_in_a_bvh_skeleton(tmp_path: Path) -> None:
    text = f"""\
        skeletons:
          - name: dancer
            bvh: {EXAMPLES / "mocap.bvh"}
            ik: [{{position: {{joint: LeftKne, target: [0, 1, 0]}}}}]
        """
    msg = _refused(tmp_path, text)
    assert msg.startswith(
        f"{tmp_path / 'scene.yaml'}:4: skeletons[0].ik[0].position.joint: unknown joint "
        "'LeftKne' of skeleton 'dancer' (did you mean 'LeftKnee'?); known: Hips, LHipJoint,"
    )


INJECTIONS = [
    ("__import__('os').system('touch pwned')", 1, "attribute access is not allowed"),
    ("__import__('os')", 1, "dunder names are not allowed"),
    ("t.__class__.__bases__", 1, "attribute access is not allowed"),
    ("open('/etc/passwd')", 1, "unknown function 'open'"),
    ("sin(t) + eval('1')", 10, "unknown function 'eval'"),
    ("(lambda: 1)()", 2, "only the listed functions can be called"),
    ("[c for c in 'ab']", 1, "comprehensions are not allowed"),
    ("2 ** 10 ** 10", 6, "exponent too large"),
    ("t if t else 1", 1, "conditional expressions"),
    ("sin(omega*t", 4, "not a valid expression"),
]


@pytest.mark.parametrize(("source", "column", "reason"), INJECTIONS)
def test_error_bad_expression(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, source: str, column: int, reason: str
) -> None:
    monkeypatch.chdir(tmp_path)
    quoted = json.dumps(source)  # a YAML double-quoted string
    text = BALL + f"    channels: {{position.y: {{expression: {quoted}}}}}\n"
    msg = _refused(tmp_path, text)
    assert msg.startswith(
        f"{tmp_path / 'scene.yaml'}:7: objects[0].channels.position.y.expression: "
        f"{source!r}, column {column}: {reason}"
    )
    assert not (tmp_path / "pwned").exists()


def test_error_expression_that_overflows_on_the_frame_range(tmp_path: Path) -> None:
    msg = _refused(tmp_path, BALL + '    channels: {position.y: {expression: "exp(1000*t)"}}\n')
    assert msg == (
        f"{tmp_path / 'scene.yaml'}:7: objects[0].channels.position.y: expression "
        "'exp(1000*t)': value is not finite (inf) at t = 0.75"
    )


def test_error_missing_bvh_file(tmp_path: Path) -> None:
    text = "frame_range: [0, 10]\nskeletons:\n  - name: walker\n    bvh: walk.bvh\n"
    msg = _refused(tmp_path, text)
    assert msg == (
        f"{tmp_path / 'scene.yaml'}:4: skeletons[0].bvh: BVH file not found: 'walk.bvh' "
        f"(looked for {tmp_path / 'walk.bvh'})"
    )


def test_error_bad_bvh_file_reports_its_own_line(tmp_path: Path) -> None:
    (tmp_path / "broken.bvh").write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n}\n")
    msg = _refused(tmp_path, "frame_range: [0, 1]\nskeletons: [{name: s, bvh: broken.bvh}]\n")
    assert msg.startswith(f"{tmp_path / 'scene.yaml'}:2: skeletons[0].bvh: ")
    assert f"{tmp_path / 'broken.bvh'}:5: joint 'Hips' (line 2): expected 3 numbers after" in msg


def test_files_outside_the_folder(tmp_path: Path) -> None:
    inner = tmp_path / "inner"
    inner.mkdir()
    (tmp_path / "arm.urdf").write_text((SCENES / "arm.urdf").read_text())
    (inner / "folder.bvh").mkdir()
    text = "frame_range: [0, 1]\nskeletons: [{name: s, urdf: ../arm.urdf}]\n"
    (inner / "ok.yaml").write_text(text)
    scene = load_scene(inner / "ok.yaml")
    assert scene.skeletons["s"].file == (tmp_path / "arm.urdf").resolve()
    msg = _refused(inner, text, allow_outside=False)
    assert msg.startswith(
        f"{inner / 'scene.yaml'}:2: skeletons[0].urdf: '../arm.urdf' is outside the scene's folder"
    )
    msg = _refused(inner, "frame_range: [0, 1]\nskeletons: [{name: s, bvh: folder.bvh}]\n")
    assert msg == f"{inner / 'scene.yaml'}:2: skeletons[0].bvh: 'folder.bvh' is not a regular file"


def test_error_bad_frame_range(tmp_path: Path) -> None:
    msg = _refused(tmp_path, BALL.replace("[0, 48]", "[48, 0]"))
    assert msg == (
        f"{tmp_path / 'scene.yaml'}:2: frame_range: the first frame 48 is after the last frame "
        "0: expected [first, last] with first <= last"
    )
    msg = _refused(tmp_path, BALL.replace("frame_range: [0, 48]\n", ""))
    assert msg.endswith("frame_range: missing: give [first, last] frames (nothing in the scene "
                        "has keys or a file's motion to take the range from)")  # fmt: skip
    msg = _refused(tmp_path, BALL.replace("fps: 24", "fps: 0"))
    assert msg == f"{tmp_path / 'scene.yaml'}:1: fps: must be at least 0.001, found the number 0"


def test_multiple_errors_in_one_file_are_reported_together(tmp_path: Path) -> None:
    source = SCENES / "many_errors.yaml"
    path = tmp_path / "many_errors.yaml"
    path.write_text(source.read_text())
    msg = _refused(tmp_path, source.read_text(), name="many_errors.yaml")
    marked = [
        i + 1 for i, line in enumerate(source.read_text().splitlines()) if "# problem" in line
    ]
    problems = msg.split("\n")
    assert [int(p.split(":")[1]) for p in problems] == marked
    assert problems == [
        f"{path}:2: fps: expected a number, found the string 'fast'",
        f"{path}:4: camera.zoom: unknown field 'zoom'; known fields: position, look_at, up, fov, "
        "projection, height, near, channels, parent, constraints",
        f"{path}:7: objects[0].shape: unknown shape 'sphre' (did you mean 'sphere'?); known: "
        "sphere, box, cylinder, capsule, plane, lamp, image",
        f"{path}:16: objects[1].channels.position.y.keys[2].time: must be greater than 1.5 "
        "(keys[1].time: key times increase strictly), found 1",
        f"{path}:18: objects[1].channels.scale.x.expression: 't.__class__', column 1: attribute "
        "access is not allowed (at 't.__class__')",
        f"{path}:21: objects[2].colour: unknown field 'colour' (did you mean 'color'?); known "
        "fields: name, shape, size, color, transform, visible, shadow, channels, modifiers, "
        "image, alpha, parent, constraints",
        f"{path}:24: skeletons[0].bvh: BVH file not found: 'no_such_file.bvh' (looked for "
        f"{tmp_path / 'no_such_file.bvh'})",
    ]


def test_json_errors_carry_json_lines(tmp_path: Path) -> None:
    doc = {
        "fps": 24,
        "frame_range": [0, 10],
        "objects": [
            {"name": "a", "shape": "box"},
            {
                "name": "b",
                "shape": "box",
                "channels": {
                    "position.x": {"keys": [{"time": 0, "value": 0}, {"time": 0, "value": 1}]}
                },
            },
        ],
    }
    text = json.dumps(doc, indent=2)
    line = next(
        i + 1 for i, s in enumerate(text.splitlines()) if s.strip() == '"time": 0,' and i > 20
    )
    msg = _refused(tmp_path, text, name="scene.json")
    assert msg == (
        f"{tmp_path / 'scene.json'}:{line}: objects[1].channels.position.x.keys[1].time: must be "
        "greater than 0 (keys[0].time: key times increase strictly), found 0"
    )
    msg = _refused(tmp_path, '{"fps": 24,\n "frame_range": [0, 1],,\n}', name="scene.json")
    assert msg.startswith(f"{tmp_path / 'scene.json'}:2: not valid JSON: Expecting ")


def test_yaml_syntax_error_and_duplicate_keys(tmp_path: Path) -> None:
    msg = _refused(tmp_path, "fps: 24\nframe_range: [0, 1\nobjects: []\n")
    assert msg.startswith(
        f"{tmp_path / 'scene.yaml'}:3: not valid YAML: while parsing a flow sequence"
    )
    msg = _refused(tmp_path, "fps: 24\nframe_range: [0, 1]\nfps: 25\n")
    assert msg == f"{tmp_path / 'scene.yaml'}:3: fps: duplicate key 'fps' (first at line 1)"


def test_python_tags_are_refused_and_never_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    text = "fps: !!python/object/apply:os.system ['touch pwned']\nframe_range: [0, 1]\n"
    msg = _refused(tmp_path, text)
    assert msg.startswith(
        f"{tmp_path / 'scene.yaml'}:1: fps: the tag 'tag:yaml.org,2002:python/object/apply:"
        "os.system' is not allowed"
    )
    assert not (tmp_path / "pwned").exists()
    msg = _refused(tmp_path, "fps: !custom 3\nframe_range: [0, 1]\n")
    assert "the tag '!custom' is not allowed" in msg


def test_size_and_nesting_limits(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    deep = "frame_range: [0, 1]\ndescription: " + "[" * 80 + "]" * 80 + "\n"
    msg = _refused(tmp_path, deep)
    assert msg == f"{tmp_path / 'scene.yaml'}:2: nested too deeply (more than 64 levels)"
    msg = _refused(tmp_path, '{"a": ' + "[" * 100_000 + "]" * 100_000 + "}", name="deep.json")
    assert msg == f"{tmp_path / 'deep.json'}:1: nested too deeply (more than 64 levels)"
    lol = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join([f'*{chr(97 + i)}'] * 10)}]\n" for i in range(7)
    )
    msg = _refused(tmp_path, lol, name="bomb.yaml")
    assert "the document is too large: more than 2000000 values (aliases expanded)" in msg
    monkeypatch.setattr(scene_module, "MAX_FILE_BYTES", 50)
    msg = _refused(tmp_path, BALL, name="big.yaml")
    assert msg.startswith(f"{tmp_path / 'big.yaml'}: too large: ")


def test_not_a_mapping_and_not_utf8(tmp_path: Path) -> None:
    msg = _refused(tmp_path, "- 1\n- 2\n")
    assert msg == (
        f"{tmp_path / 'scene.yaml'}:1: expected a mapping of scene fields (fps, frame_range, "
        "objects, ...), found a list of 2"
    )
    (tmp_path / "latin.yaml").write_bytes(b"fps: 24\ndescription: caf\xe9\n")
    with pytest.raises(SceneError, match=r"latin.yaml:2: not UTF-8 text"):
        load_scene(tmp_path / "latin.yaml")
    with pytest.raises(SceneError, match="cannot read the scene file"):
        load_scene(tmp_path / "nothing.yaml")


def test_semantic_checks_of_skeletons_and_modifiers(tmp_path: Path) -> None:
    text = """\
        frame_range: [0, 10]
        objects:
          - name: a
            shape: box
            size: [1, 2]
            modifiers:
              - squash_stretch: {}
              - anticipation: {channel: position.y, start: 0, end: 1}
              - {timing: {hold: {time: 1, duration: 1}}, squash_stretch: {}}
        skeletons:
          - name: s
            joints: [{name: j, type: revolute}, {name: k, parent: j, type: ball, axis: [1, 0, 0]}]
          - {name: u, bvh: x.bvh, joints: []}
        """
    path = tmp_path / "scene.yaml"
    assert _refused(tmp_path, text).split("\n") == [
        f"{path}:5: objects[0].size: a box's size is an edge length or [x, y, z]; found a list "
        "of 2",
        f"{path}:7: objects[0].modifiers[0].squash_stretch: the object's position is not "
        "animated: nothing to squash or stretch",
        f"{path}:8: objects[0].modifiers[1].anticipation.channel: unknown channel 'position.y'; "
        "the object's channels: none",
        f"{path}:9: objects[0].modifiers[2]: expected one modifier per entry, one of "
        "squash_stretch, anticipation, follow_through, timing; found squash_stretch, timing",
        f"{path}:12: skeletons[0].joints[0].axis: a revolute joint needs its axis",
        f"{path}:12: skeletons[0].joints[1].axis: a ball joint takes no axis",
        f"{path}:13: skeletons[1]: expected one of bvh (a file), urdf (a file) or joints "
        "(written inline); found bvh, joints",
    ]


# ======================================================================= positions
_keys = st.text("abcdefgh", min_size=1, max_size=6)
_leaves = st.one_of(st.integers(-5, 5), st.floats(-1, 1), st.text("xyz ", max_size=5), st.none())
_docs = st.recursive(
    _leaves,
    lambda inner: st.one_of(
        st.lists(inner, min_size=1, max_size=4),
        st.dictionaries(_keys, inner, min_size=1, max_size=4),
    ),
    max_leaves=25,
)


def _paths(value: object, prefix: tuple[str | int, ...] = ()) -> list[tuple[str | int, ...]]:
    out = [prefix] if prefix else []
    if isinstance(value, dict):
        for k, v in value.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            out += _paths(v, (*prefix, i))
    return out


def _get(value: object, path: tuple[str | int, ...]) -> object:
    for p in path:
        value = value[p]  # type: ignore[index]
    return value


@given(st.dictionaries(_keys, _docs, min_size=1, max_size=4))
def test_positions_point_at_the_line_of_each_field(doc: dict[str, object]) -> None:
    """Every field path maps back to the line where its key (or list item) is written."""
    for text, reader in (
        (json.dumps(doc, indent=1), _scene_text.read_json),
        (yaml.safe_dump(doc, default_flow_style=False, sort_keys=False), _scene_text.read_yaml),
    ):
        document = reader(text)
        assert document.data == doc
        lines = text.splitlines()
        for path in _paths(doc):
            line = document.line_of(path)
            assert line is not None
            here = lines[line - 1].strip()
            last = path[-1]
            if isinstance(last, str):
                assert here.startswith((json.dumps(last), f"{last}:", f"- {last}:", "- "))
            else:
                value = _get(doc, path)
                first = json.dumps(value)[:1] if not isinstance(value, dict | list) else ""
                assert here.startswith(("- ", "[", "{", first) if first else ("- ", "[", "{", '"'))


def test_environment_variable_and_home_are_not_expanded(tmp_path: Path) -> None:
    os.environ["ANIMKIT_TEST_DIR"] = str(tmp_path)
    try:
        msg = _refused(
            tmp_path, "frame_range: [0, 1]\nskeletons: [{name: s, bvh: $ANIMKIT_TEST_DIR/x.bvh}]\n"
        )
    finally:
        del os.environ["ANIMKIT_TEST_DIR"]
    assert "BVH file not found: '$ANIMKIT_TEST_DIR/x.bvh'" in msg
    msg = _refused(tmp_path, "frame_range: [0, 1]\nskeletons: [{name: s, bvh: ~/x.bvh}]\n")
    assert "BVH file not found: '~/x.bvh'" in msg
