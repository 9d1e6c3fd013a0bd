"""Scene files' layers: additive and override blends against numpy and SciPy's Slerp,
weights (numbers and channels), mute and solo, skeleton layers, located errors."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from animkit.io import parse_scene
from animkit.io.scene import SceneError

BASE = """
fps: 24
frame_range: [0, 48]
objects:
  - name: ball
    shape: sphere
    channels:
      position:
        interpolation: linear
        keys: [{time: 0, value: [0, 1, 0]}, {time: 2, value: [4, 2, 0]}]
      rotation:
        keys:
          - {time: 0, value: [1, 0, 0, 0]}
          - {time: 2, value: [0.7071067811865476, 0, 0.7071067811865476, 0]}
"""


def _layers(*layers: str) -> str:
    return BASE + "layers:\n" + "".join(layers)


def _sine(name: str = "wave", extra: str = "", scale: str = "1") -> str:
    return (
        f"  - name: {name}\n    mode: additive\n{extra}"
        f'    channels:\n      objects/ball/position.y: {{expression: "{scale}*sin(6*t)"}}\n'
    )


def _y(text: str) -> tuple[np.ndarray, np.ndarray]:
    scene = parse_scene(text)
    poses = scene.sample_frames()
    return scene.times, np.asarray(poses["objects/ball/position"])


def _base_y(t: np.ndarray) -> np.ndarray:
    return 1.0 + t / 2.0  # the linear keys' y


def test_additive_sine_layer_adds_at_every_frame() -> None:
    t, p = _y(_layers(_sine()))
    np.testing.assert_allclose(p[:, 1], _base_y(t) + np.sin(6 * t), atol=1e-12)
    np.testing.assert_allclose(p[:, 0], 2.0 * t, atol=1e-12)  # x untouched


def test_weight_half_halves_the_layer() -> None:
    t, p = _y(_layers(_sine(extra="    weight: 0.5\n")))
    np.testing.assert_allclose(p[:, 1], _base_y(t) + 0.5 * np.sin(6 * t), atol=1e-12)


def test_animated_weight_scales_each_frame() -> None:
    extra = (
        "    weight: {interpolation: linear, keys: [{time: 0, value: 0}, {time: 2, value: 1}]}\n"
    )
    t, p = _y(_layers(_sine(extra=extra)))
    np.testing.assert_allclose(p[:, 1], _base_y(t) + (t / 2.0) * np.sin(6 * t), atol=1e-12)


def test_mute_removes_the_layer() -> None:
    t, p = _y(_layers(_sine(extra="    mute: true\n")))
    np.testing.assert_allclose(p[:, 1], _base_y(t), atol=1e-12)


def test_solo_keeps_only_the_solo_layer() -> None:
    text = _layers(_sine("big", scale="3"), _sine("wave", extra="    solo: true\n"))
    t, p = _y(text)
    np.testing.assert_allclose(p[:, 1], _base_y(t) + np.sin(6 * t), atol=1e-12)
    scene = parse_scene(text)
    assert [(layer.name, layer.playing) for layer in scene.layers] == [
        ("big", False),
        ("wave", True),
    ]
    # without solo both play, in order
    t, p = _y(_layers(_sine("big", scale="3"), _sine("wave")))
    np.testing.assert_allclose(p[:, 1], _base_y(t) + 4 * np.sin(6 * t), atol=1e-12)


def _base_rotations(t: np.ndarray) -> Rotation:
    keys = Rotation.from_quat([[0, 0, 0, 1], [0, 0.7071067811865476, 0, 0.7071067811865476]])
    return Slerp([0.0, 2.0], keys)(t)


def _wxyz(r: Rotation) -> np.ndarray:
    q = r.as_quat()
    return np.concatenate([q[:, 3:], q[:, :3]], axis=1)


def _same_rotation(q: np.ndarray, ref: np.ndarray) -> None:
    dots = np.abs(np.sum(q * ref, axis=-1))
    np.testing.assert_allclose(dots, 1.0, atol=1e-12)


def test_override_rotation_layer_slerps_as_scipy() -> None:
    layer = (
        "  - name: turn\n    weight: 0.3\n    channels:\n"
        "      objects/ball/rotation: {value: [0.5, 0.5, 0.5, 0.5]}\n"
    )
    scene = parse_scene(_layers(layer))
    t = scene.times
    q = np.asarray(scene.sample_frames()["objects/ball/rotation"])
    layer_rot = Rotation.from_quat([0.5, 0.5, 0.5, 0.5])
    ref = []
    for below in _base_rotations(t):
        ref.append(Slerp([0.0, 1.0], Rotation.concatenate([below, layer_rot]))(0.3).as_quat())
    ref_q = np.array(ref)
    _same_rotation(q, np.concatenate([ref_q[:, 3:], ref_q[:, :3]], axis=1))


def test_additive_rotation_layer_turns_in_the_local_frame() -> None:
    layer = (
        "  - name: wobble\n    mode: additive\n    weight: 0.5\n    channels:\n"
        "      objects/ball/rotation: {axis: [1, 0, 0], angle: 0.8}\n"
    )
    scene = parse_scene(_layers(layer))
    t = scene.times
    q = np.asarray(scene.sample_frames()["objects/ball/rotation"])
    ref = _base_rotations(t) * Rotation.from_rotvec([0.5 * 0.8, 0.0, 0.0])
    _same_rotation(q, _wxyz(ref))


SKELETON = """
fps: 24
frame_range: [0, 24]
skeletons:
  - name: arm
    joints:
      - {name: root, type: fixed}
      - {name: elbow, parent: root, type: revolute, axis: [0, 0, 1], offset: [1, 0, 0], rest: 0.25}
      - {name: hand, parent: elbow, type: fixed, offset: [1, 0, 0]}
    layers:
      - name: wave
        mode: additive
        channels:
          elbow.angle: {expression: "0.5*sin(3*t)"}
"""


def test_skeleton_layer_adds_to_a_parameter_from_its_rest() -> None:
    scene = parse_scene(SKELETON)
    t = scene.times
    params = scene.skeleton_params("arm", scene.sample_frames())
    np.testing.assert_allclose(params[:, 0], 0.25 + 0.5 * np.sin(3 * t), atol=1e-12)
    assert scene.skeletons["arm"].paths["elbow.rz"] == "skeletons/arm/elbow.rz"  # by the rule
    assert [layer.scope for layer in scene.layers] == ["skeletons/arm"]


def test_layer_errors_are_located_and_reported_together() -> None:
    text = _layers(
        "  - name: a\n    channels:\n      objects/bal/position.y: {value: 1}\n",
        "  - name: b\n    mode: additive\n    channels:\n"
        "      objects/ball/visibility: {value: 1}\n",
        "  - name: c\n    weight: 2\n    channels:\n      objects/ball/position.x: {value: 1}\n",
        "  - name: a\n    channels:\n      skeletons/nobody/x: {value: 1}\n",
    )
    with pytest.raises(SceneError) as info:
        parse_scene(text)
    msg = str(info.value)
    assert "layers[0].channels.objects/bal/position.y: unknown object 'bal'" in msg
    assert "(did you mean 'ball'?)" in msg
    assert "layers[1].channels.objects/ball/visibility: visibility cannot be blended" in msg
    assert "layers[2].weight: an override weight lies in [0, 1]; found 2" in msg
    assert "layers[3].name: duplicate layer name 'a' (also layers[0])" in msg
    assert "layers[3].channels.skeletons/nobody/x: unknown skeleton 'nobody'" in msg
    lines = [p.line for p in info.value.problems]
    assert all(line is not None and line > 0 for line in lines)


def test_schema_refuses_unknown_layer_fields_with_the_place() -> None:
    with pytest.raises(SceneError) as info:
        parse_scene(_layers("  - name: a\n    mode: multiply\n    channels: {}\n"))
    assert "layers[0].mode" in str(info.value)
