"""Every face sees the evaluated scene: glTF export bakes parents, constraints and layers
(read back by the glTF reader), ``info`` lists them, ``plot`` draws the layer stack, image
objects load from the scene's folder only, and the example stage loads and renders."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from animkit.io import load_gltf, load_scene, parse_scene, save_gltf
from animkit.io.scene import SceneError
from animkit.render.layer_plot import layer_rows
from animkit.render.scene import render_scene

ROOT = Path(__file__).resolve().parents[2]
STAGE = ROOT / "examples" / "scenes" / "stage.yaml"

SCENE = """
fps: 24
frame_range: [0, 24]
camera: {position: [0, 2, 8], constraints: [{look_at: {target: ball}}]}
objects:
  - name: ball
    shape: sphere
    channels:
      position:
        interpolation: linear
        keys: [{time: 0, value: [0, 1, 0]}, {time: 1, value: [3, 1, 0]}]
  - {name: moon, shape: sphere, size: 0.2, parent: ball, transform: {position: [1, 0, 0]}}
  - name: lamp
    shape: box
    transform: {position: [0, 3, 0]}
    constraints: [{aim: {target: moon, axis: [0, 0, 1]}}]
layers:
  - name: wave
    mode: additive
    weight: 0.5
    channels: {objects/ball/position.y: {expression: "sin(6*t)"}}
  - name: shift
    mute: true
    channels: {objects/ball/position.x: {value: 9}}
"""


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {"PYTHONPATH": str(ROOT / "src"), "PATH": "/usr/bin:/bin"}
    return subprocess.run(
        [sys.executable, "-c", "import sys; from animkit.cli import main; sys.exit(main())", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )


def test_gltf_export_bakes_the_evaluated_world_transforms(tmp_path: Path) -> None:
    scene = parse_scene(SCENE)
    save_gltf(tmp_path / "s.glb", scene)
    back = load_gltf(tmp_path / "s.glb")
    t = scene.times
    world = back.node_to_world(t)
    poses = scene.sample(t)
    for name in scene.objects:
        node = back.node_names.index(f"{name}_shape")
        np.testing.assert_allclose(world[:, node], scene.object_to_world(name, poses), atol=2e-6)
    moon = world[:, back.node_names.index("moon_shape"), :3, 3]
    y = 1 + 0.5 * np.sin(6 * t)
    np.testing.assert_allclose(moon, np.stack([3 * t + 1, y, 0 * t], axis=1), atol=2e-6)


def test_info_lists_parents_constraints_and_layers(tmp_path: Path) -> None:
    (tmp_path / "s.yaml").write_text(SCENE)
    out = _cli("info", "s.yaml", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert "  graph objects/moon: parent objects/ball" in lines
    assert "  graph objects/lamp: aim -> objects/moon" in lines
    assert "  graph camera: look_at -> objects/ball" in lines
    assert "  layer wave (scene, additive, weight 0.5, playing): objects/ball/position.y" in lines
    assert "  layer shift (scene, override, weight 1, muted): objects/ball/position.x" in lines


def test_plot_rows_put_the_blended_result_over_the_stack(tmp_path: Path) -> None:
    scene = parse_scene(SCENE)
    rows = layer_rows(scene)
    titles = [r.title for r in rows]
    assert titles == [
        "objects/ball/position: blended result",
        "objects/ball/position: the scene's own channels",
        "objects/ball/position: layer wave (additive, weight 0.5)",
        "objects/ball/position: layer shift (override, weight 1, muted)",
    ]
    t = scene.times
    blended = rows[0]
    assert blended.labels == ("x", "y")
    np.testing.assert_allclose(blended.values[:, 1], 1 + 0.5 * np.sin(6 * t), atol=1e-12)
    np.testing.assert_allclose(rows[2].values[:, 0], np.sin(6 * t), atol=1e-12)
    assert rows[2].labels == ("y",) and rows[3].labels == ("x",) and rows[3].muted
    (tmp_path / "s.yaml").write_text(SCENE)
    out = _cli("plot", "s.yaml", "-o", "p.png", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    with Image.open(tmp_path / "p.png") as im:
        assert im.size[1] > 2000  # four stack rows above the graph editor's panels


def _cel(folder: Path, name: str = "cel.png") -> None:
    rgba = np.zeros((4, 8, 4), np.uint8)
    rgba[..., 0] = 255
    rgba[..., 3] = 128
    Image.fromarray(rgba, "RGBA").save(folder / name)


def test_image_object_reads_its_file_beside_the_scene(tmp_path: Path) -> None:
    _cel(tmp_path)
    text = "fps: 24\nframe_range: [0, 0]\nobjects:\n"
    text += "  - {name: cel, shape: image, image: cel.png, size: 2, alpha: 0.5}\n"
    (tmp_path / "s.yaml").write_text(text)
    obj = load_scene(tmp_path / "s.yaml").objects["cel"]
    assert obj.dimensions["size"] == (2.0, 1.0)  # the height from the image's aspect
    assert obj.dimensions["alpha"] == 0.5
    assert obj.dimensions["image"] == (tmp_path / "cel.png").resolve()


def test_image_outside_the_folder_and_bad_image_fields_are_located(tmp_path: Path) -> None:
    inner = tmp_path / "scenes"
    inner.mkdir()
    _cel(tmp_path, "outside.png")
    (inner / "text.png").write_text("not an image")
    text = (
        "fps: 24\nframe_range: [0, 0]\nobjects:\n"
        "  - {name: a, shape: image, image: ../outside.png}\n"
        "  - {name: b, shape: image}\n"
        "  - {name: c, shape: box, image: text.png}\n"
        "  - {name: d, shape: image, image: text.png, size: [1, -1]}\n"
    )
    (inner / "s.yaml").write_text(text)
    with pytest.raises(SceneError) as info:
        load_scene(inner / "s.yaml", allow_outside=False)
    msg = str(info.value)
    assert ":4: objects[0].image: '../outside.png' is outside the scene's folder" in msg
    assert ":5: objects[1]: shape: image needs image: a PNG or JPEG file" in msg
    assert ":6: objects[2].image: an image file needs shape: image; found box" in msg
    assert ":7: objects[3].size[1]: expected a positive length, found -1" in msg


def test_the_example_stage_loads_renders_and_exports(tmp_path: Path) -> None:
    scene = load_scene(STAGE)
    assert {e.owner for e in scene.graph} == {
        "objects/moon",
        "objects/lamp",
        "objects/cup",
        "objects/kite",
        "camera",
    }
    assert [(layer.name, layer.playing) for layer in scene.layers] == [
        ("wave", True),
        ("bounce", True),
        ("wobble", False),
    ]
    poses = scene.sample_frames()
    hand = scene.joint_to_world("arm", scene.skeleton_params("arm", poses))[:, 2]
    cup = scene.object_to_world("cup", poses)
    np.testing.assert_allclose(cup[:, :3, 3], hand[:, :3, 3] + hand[:, :3, 1] * 0.12, atol=1e-12)
    folder = tmp_path / "stage"
    shutil.copy(STAGE, tmp_path / "stage.yaml")
    shutil.copy(STAGE.parent / "backdrop.png", tmp_path / "backdrop.png")
    render_scene(load_scene(tmp_path / "stage.yaml"), folder, frames=slice(30, 31))
    with Image.open(folder / "frame_000000.png") as im:
        frame = np.asarray(im.convert("RGB"))
    assert frame.shape == (270, 480, 3)
    # the backdrop's sky colour is drawn somewhere in the frame
    sky = (frame[..., 2] > 150) & (frame[..., 0] < 160)
    assert sky.sum() > 1000
    save_gltf(tmp_path / "stage.glb", scene)


def test_convert_writes_one_clip_per_layer(tmp_path: Path) -> None:
    """One file: the blended scene, then each layer over the scene's own channels, all
    animations of the same nodes, each read back as that variant evaluates."""
    from animkit.io.scenefile.variants import with_layers
    from tests.web.harness import validate

    (tmp_path / "s.yaml").write_text(SCENE)
    out = _cli("convert", "s.yaml", "s.glb", "--clip-per-layer", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines() == ["animations: s, wave, shift", "wrote s.glb"]
    assert sorted(p.name for p in tmp_path.glob("*.glb")) == ["s.glb"]
    (report,) = validate([tmp_path / "s.glb"])
    assert report["issues"]["numErrors"] == 0, report["issues"]["messages"][:5]
    assert report["info"]["animationCount"] == 3
    scene = load_scene(tmp_path / "s.yaml")
    t = scene.times
    variants = {"s": scene, "wave": with_layers(scene, ["wave"])}
    variants["shift"] = with_layers(scene, ["shift"])
    moon = {}
    driven = set()
    for clip, variant in variants.items():
        back = load_gltf(tmp_path / "s.glb", animation=clip)
        assert back.name == clip
        # the camera stands still under "shift": a constant track, so that no clip
        # leaves a node where another one put it
        driven.add(tuple(sorted(back.animated_nodes)))
        world = back.node_to_world(t)
        poses = variant.sample_frames()
        for name in ("ball", "moon", "lamp"):
            node = back.node_names.index(f"{name}_shape")
            expected = variant.object_to_world(name, poses)
            np.testing.assert_allclose(world[:, node], expected, atol=2e-6, err_msg=clip)
        moon[clip] = world[:, back.node_names.index("moon_shape"), :3, 3]
    assert len(driven) == 1
    wave = 1 + 0.5 * np.sin(6 * t)
    np.testing.assert_allclose(moon["s"][:, 1], wave, atol=2e-6)
    np.testing.assert_allclose(moon["wave"][:, 1], wave, atol=2e-6)
    np.testing.assert_allclose(moon["wave"][:, 0], 3 * t + 1, atol=2e-6)
    np.testing.assert_allclose(moon["shift"][:, 0], 10.0, atol=2e-6)  # override x = 9
    np.testing.assert_allclose(moon["shift"][:, 1], 1.0, atol=2e-6)  # no wave
    (tmp_path / "plain.yaml").write_text(SCENE.split("layers:")[0])
    refused = _cli("convert", "plain.yaml", "p.glb", "--clip-per-layer", cwd=tmp_path)
    assert refused.returncode == 2
    assert refused.stderr.strip() == "animkit: error: --clip-per-layer: plain.yaml has no layers"
    assert not (tmp_path / "p.glb").exists()


def test_viewer_document_places_objects_at_their_evaluated_world_transforms() -> None:
    from animkit.viewer.document import load_document

    doc = load_document(STAGE)
    scene = load_scene(STAGE)
    poses = scene.sample_frames()
    items = {item.name: item for item in doc.objects}
    for name in ("moon", "cup", "kite", "backdrop"):
        world = scene.object_to_world(name, poses)
        placed = items[name].object_to_world
        np.testing.assert_allclose(placed[:, :3, 3], world[:, :3, 3], atol=1e-12)
    # the backdrop's rectangle stands in the x-y plane, as the renderer's image plane
    m = items["backdrop"].object_to_world[0]
    corners = items["backdrop"].vertices @ m[:3, :3].T + m[:3, 3]
    np.testing.assert_allclose(np.ptp(corners, axis=0), [16.0, 5.33, 0.0], atol=1e-12)


def test_multiplane_cels_in_a_scene_file_shift_by_their_depth(tmp_path: Path) -> None:
    """A camera panning by dx moves each cel at depth z by f dx / z pixels (f the focal
    length in pixels), as the multiplane camera does."""
    from animkit.render.scene import scene_frames

    _cel(tmp_path)
    depths = (4.0, 10.0, 30.0)
    cels = "".join(
        f"  - {{name: cel{k}, shape: image, image: cel.png, size: 2, "
        f"transform: {{position: [0, 0, {-z}]}}}}\n"
        for k, z in enumerate(depths)
    )
    text = (
        "fps: 24\nframe_range: [0, 24]\nrender: {size: [320, 180]}\n"
        "camera:\n  position: [0, 0, 0]\n  look_at: [0, 0, -1]\n  fov: 40\n"
        '  channels: {position.x: {expression: "0.5*t"}, look_at.x: {expression: "0.5*t"}}\n'
        "objects:\n" + cels
    )
    (tmp_path / "m.yaml").write_text(text)
    scene = load_scene(tmp_path / "m.yaml")
    t = scene.times
    _, camera, _ = scene_frames(scene, t)
    poses = scene.sample(t)
    focal = 90.0 / np.tan(np.radians(20.0))
    for k, z in enumerate(depths):
        centre = scene.object_to_world(f"cel{k}", poses)[:, :3, 3]
        u = np.array([camera.at(i).project(centre[i], (320, 180))[0][0] for i in range(t.size)])
        np.testing.assert_allclose(u[0] - u, focal * 0.5 * t / z, atol=1e-9)
