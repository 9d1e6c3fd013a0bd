"""Scenes and glTF files in the viewer: what is drawn, where keys go, what is saved. The
saved files are read back with animkit's own loaders (load_scene, load_gltf)."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from animkit.errors import InputError
from animkit.io import load_bvh, load_gltf, load_scene, save_gltf
from animkit.skeleton import Motion
from animkit.viewer import Editor, load_document, serve

ROOT = Path(__file__).resolve().parents[2]

ARM_SCENE = """# an arm and a ball
fps: 24
frame_range: [0, 24]
skeletons:
  - name: arm
    joints:
      - {name: base, type: revolute, axis: [0, 1, 0]}
      - {name: shoulder, parent: base, type: revolute, axis: [0, 0, 1], offset: [0, 0.2, 0]}
      - {name: elbow, parent: shoulder, type: revolute, axis: [0, 0, 1], offset: [0, 0.7, 0]}
      - {name: wrist, parent: elbow, type: revolute, axis: [0, 0, 1], offset: [0, 0.6, 0]}
      - {name: hand, parent: wrist, offset: [0, 0.25, 0]}
    channels:
      shoulder.angle: {keys: [{frame: 0, value: -0.4}, {frame: 24, value: 0.2}]}
      elbow.angle: {unit: degrees, keys: [{time: 0, value: -30}, {time: 1, value: -10}]}
WRIST
objects:
  - name: ball
    shape: sphere
    size: 0.1
    channels:
      position: {keys: [{time: 0, value: [0.5, 1, 0]}, {time: 1, value: [0.8, 1.2, 0]}]}
"""


def _scene(tmp_path: Path, wrist: str = "") -> Path:
    path = tmp_path / "arm.yaml"
    path.write_text(ARM_SCENE.replace("WRIST", wrist))
    return path


def _move_hand(editor: Editor, delta: tuple[float, float, float]) -> None:
    x = editor.effector_to_world()[:3, 3]
    for k in range(1, 11):
        editor.drag(x + np.asarray(delta) * k / 10)
    report = editor.reach(x + np.asarray(delta))
    assert report.position_error < 1e-6 * editor.size()


def test_a_scene_is_drawn_as_its_channels_play_it(tmp_path: Path) -> None:
    path = _scene(tmp_path)
    doc = load_document(path)
    scene = load_scene(path)
    assert doc.kind == "scene" and doc.num_frames == 25 and doc.fps == 24.0
    assert [f.name for f in doc.figures] == ["arm"]
    np.testing.assert_array_equal(doc.figures[0].params, scene.motion("arm").params)
    (ball,) = doc.objects
    poses = scene.sample_frames()
    np.testing.assert_allclose(
        ball.object_to_world[:, :3, 3], poses["objects/ball/position"], atol=1e-12
    )
    assert ball.visible.all() and ball.vertices.shape[1] == 3
    # the viewer sends the ball placed at the shown frame
    editor = Editor(doc)
    server, app = serve(editor, "127.0.0.1", 0)
    try:
        app.on_frame(12)
        m = ball.object_to_world[12]
        sent = np.asarray(app.objects[0].vertices, dtype=np.float64)
        np.testing.assert_allclose(sent, ball.vertices @ m[:3, :3].T + m[:3, 3], atol=1e-6)
    finally:
        app.stop()
        server.stop()


def test_scene_keys_go_into_its_channels_and_save(tmp_path: Path) -> None:
    path = _scene(tmp_path)
    original = path.read_bytes()
    editor = Editor(load_document(path))
    assert editor.effector == "hand"
    editor.set_frame(12)
    _move_hand(editor, (0.2, -0.1, 0.15))
    pose = editor.pose
    assert editor.set_key() == 12
    np.testing.assert_allclose(editor.figure.params[12], pose, atol=1e-9)  # as it plays
    editor.save()
    assert path.with_name("arm.yaml.bak").read_bytes() == original
    saved = load_scene(path)
    params = saved.motion("arm").params
    np.testing.assert_allclose(params[12], pose, atol=1e-9)
    sk = saved.skeletons["arm"].skeleton
    first = load_scene(tmp_path / "arm.yaml.bak", format="yaml").motion("arm").params
    for name in ("shoulder.angle", "elbow.angle"):  # their keys at frames 0 and 24 stay
        k = sk.param_index(name)
        np.testing.assert_allclose(params[[0, 24], k], first[[0, 24], k], atol=1e-12)
    channels = saved.document["skeletons"][0]["channels"]
    shoulder = channels["shoulder.angle"]["keys"]
    assert [k["frame"] for k in shoulder] == [0, 12, 24]  # the channel's own key style
    assert shoulder[0]["value"] == -0.4 and shoulder[2]["value"] == 0.2
    elbow = channels["elbow.angle"]["keys"]
    assert [k["time"] for k in elbow] == [0, 0.5, 1]
    assert elbow[1]["value"] == pytest.approx(math.degrees(pose[sk.param_index("elbow.angle")]))
    # parameters without a channel got one; the hand is where it was put
    assert {"base.ry", "wrist.rz"} <= set(channels)  # named by the rule
    np.testing.assert_allclose(
        sk.points(params[12], "hand"), editor.effector_to_world()[:3, 3], atol=1e-9
    )


def test_scene_parameters_driven_otherwise_are_not_keyed(tmp_path: Path) -> None:
    path = _scene(tmp_path, '      wrist.angle: {expression: "0.3 * sin(t)"}')
    editor = Editor(load_document(path))
    before = editor.figure.params.copy()
    _move_hand(editor, (0.1, -0.1, 0.1))
    with pytest.raises(
        InputError, match=r"skeletons\[0\]\.channels\.wrist\.angle: the channel is not keyed"
    ):
        editor.set_key()
    np.testing.assert_array_equal(editor.figure.params, before)
    assert not editor.dirty


def test_a_bvh_driven_scene_refuses_keys_on_the_file_motion(tmp_path: Path) -> None:
    for name in ("mocap.yaml", "mocap.bvh"):
        shutil.copyfile(ROOT / "examples" / "scenes" / name, tmp_path / name)
    editor = Editor(load_document(tmp_path / "mocap.yaml"))
    assert editor.num_frames == load_bvh(tmp_path / "mocap.bvh").num_frames
    editor.set_frame(10)
    _move_hand(editor, (2.0, 1.0, 0.0))
    with pytest.raises(InputError, match=r"is driven by the motion of mocap\.bvh"):
        editor.set_key()


def test_gltf_edit_key_and_save(data_dir: Path, tmp_path: Path) -> None:
    walk = load_bvh(data_dir / "bvh" / "cmu_05_20_mb.bvh")
    clip = Motion(walk.skeleton, walk.params[:40], walk.frame_time)
    path = tmp_path / "walk.glb"
    save_gltf(path, clip)
    original = path.read_bytes()
    doc = load_document(path)
    assert doc.kind == "gltf" and doc.num_frames == 40
    assert doc.fps == pytest.approx(walk.fps, rel=1e-9)
    editor = Editor(doc)
    sk = editor.skeleton
    np.testing.assert_allclose(
        sk.fk(doc.figures[0].params)[..., :3, 3], clip.positions(), atol=1e-4
    )
    editor.set_frame(20)
    editor.pin("RightToeBase_end")
    _move_hand(editor, (1.0, 2.0, 0.5))
    moved = editor.joint_positions()
    editor.set_key()
    editor.save()
    assert path.with_name("walk.glb.bak").read_bytes() == original
    back = load_gltf(path).motion()
    assert back.num_frames == 40
    positions = back.skeleton.fk(back.params)[..., :3, 3]
    np.testing.assert_allclose(positions[20], moved, atol=1e-4)  # float32 in the file
    np.testing.assert_allclose(positions[19], clip.positions()[19], atol=1e-4)
