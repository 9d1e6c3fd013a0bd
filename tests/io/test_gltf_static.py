"""glTF files without animation (a static skeleton, a static camera) read as one frame at
rest; ``animkit info`` and ``render`` take them; ``info`` lists cameras and node parents."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image
from scipy.spatial.transform import Rotation

from animkit.cli import main
from animkit.errors import UnknownNameError
from animkit.io.gltf import load_gltf, save_gltf
from tests.io.test_gltf import read_json, rig

CAMERA_FILE = {
    "asset": {"version": "2.0"},
    "scene": 0,
    "scenes": [{"nodes": [0]}],
    "nodes": [
        {"name": "rig", "translation": [0.5, 1.0, -2.0], "children": [1]},
        {
            "name": "cam",
            "camera": 0,
            "translation": [1.0, 2.0, 3.0],
            "rotation": [0.1, 0.3, -0.2, 0.9273618495495703],  # x, y, z, w (unit)
        },
    ],
    "cameras": [
        {"name": "lens", "type": "perspective", "perspective": {"yfov": 0.7, "znear": 0.1}},
    ],
}


def node_to_world(doc: dict[str, Any]) -> dict[str, np.ndarray]:
    """World (4, 4) of every named node of a glTF document, composed here from its JSON
    translation / rotation (SciPy) / scale."""
    nodes = doc["nodes"]
    parent = {c: n for n, node in enumerate(nodes) for c in node.get("children", [])}

    def local(node: dict[str, Any]) -> np.ndarray:
        m = np.eye(4)
        rot = Rotation.from_quat(node.get("rotation", [0, 0, 0, 1])).as_matrix()
        m[:3, :3] = rot * np.asarray(node.get("scale", [1, 1, 1]))
        m[:3, 3] = node.get("translation", [0, 0, 0])
        return m

    def world(n: int) -> np.ndarray:
        m = local(nodes[n])
        return world(parent[n]) @ m if n in parent else m

    return {node["name"]: world(n) for n, node in enumerate(nodes)}


@pytest.fixture
def static_rig(tmp_path: Path) -> Path:
    save_gltf(tmp_path / "walk.gltf", rig()[0], fps=24)
    doc = read_json(tmp_path / "walk.gltf")
    del doc["animations"]
    (tmp_path / "walk.gltf").write_text(json.dumps(doc))
    return tmp_path / "walk.gltf"


def test_a_static_skeleton_reads_as_one_frame_at_rest(static_rig: Path) -> None:
    anim = load_gltf(static_rig)
    assert anim.name == "static" and not anim.clip.bindings
    assert (anim.start_time, anim.end_time) == (0.0, 0.0)
    motion = anim.motion()
    assert motion.params.shape == (1, anim.skeleton.dof) and motion.start_time == 0.0
    joints = set(anim.skeleton.names)
    assert {"base", "slider", "arm", "wrist", "hand"} <= joints
    reference = node_to_world(read_json(static_rig))
    world = anim.skeleton.fk(motion.params[0])
    for j, n in enumerate(anim.joint_nodes):
        np.testing.assert_allclose(
            world[j], reference[anim.node_names[n]], atol=1e-6, err_msg=anim.skeleton.names[j]
        )
    np.testing.assert_allclose(anim.node_to_world([0.0, 5.0])[1], anim.node_to_world([0.0])[0])
    with pytest.raises(UnknownNameError, match="animation index 0 out of range"):
        load_gltf(static_rig, animation=0)


def test_a_static_camera_file_reads_renders_and_is_described(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "cam.gltf"
    path.write_text(json.dumps(CAMERA_FILE))
    anim = load_gltf(path)
    (cam,) = anim.cameras
    assert (cam.name, cam.projection, cam.yfov, cam.znear, cam.zfar) == (
        "lens", "perspective", 0.7, 0.1, None
    )  # fmt: skip
    reference = node_to_world(CAMERA_FILE)["cam"]
    np.testing.assert_allclose(anim.camera_to_world([0.0, 1.0]), [reference] * 2, atol=1e-6)
    assert anim.motion().params.shape[0] == 1
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "without animation (static: one frame" in out
    line = "camera 0 'lens' on node cam: perspective, yfov 40.107 deg, clipping 0.1..infinity"
    assert f"  {line}, still\n" in out
    assert "    cam: parent rig, still" not in out  # a joint: in the tree, not among the nodes
    assert "  rig (fixed)\n    cam  [" in out
    assert main(["render", str(path), "-o", str(tmp_path / "f"), "--size", "32x24"]) == 0
    (png,) = (tmp_path / "f").iterdir()
    with Image.open(png) as img:
        assert img.size == (32, 24)
    # only a scaled node (no rigid joint): described, and refused by render in one line
    path.write_text(json.dumps({"asset": {"version": "2.0"}, "nodes": [{"scale": [2, 1, 2]}]}))
    assert main(["info", str(path)]) == 0
    assert "  joints: 0, parameters: 0\n" in capsys.readouterr().out
    assert main(["render", str(path), "-o", str(tmp_path / "g")]) == 2
    assert capsys.readouterr().err == (
        "animkit: error: motion: nothing to render (the skeleton has no joints)\n"
    )


def test_info_lists_an_exported_scene_s_camera_and_parents(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from tests.io.test_gltf_scenegraph import SCENE, scene

    path = tmp_path / "graph.glb"
    save_gltf(path, scene())
    doc = read_json(path)
    names = [n["name"] for n in doc["nodes"]]
    parent = {
        names[c]: names[n] for n, node in enumerate(doc["nodes"]) for c in node.get("children", [])
    }
    yfov = doc["cameras"][0]["perspective"]["yfov"]
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert f"camera 0 'camera' on node camera: perspective, yfov {np.degrees(yfov):g} deg" in out
    assert "animated (its node, fov)" in out
    for child in ("moon", "pebble"):  # outside the skeleton: listed with their parents
        assert f"    {child}: parent {parent[child]}\n" in out
    assert parent["moon"] == "base" and parent["pebble"] == "moon"
    assert "    base: a root\n" in out
    examples = Path(__file__).parents[2] / "examples" / "scenes"
    assert main(["info", str(examples / "bounce.yaml")]) == 0
    out = capsys.readouterr().out
    assert "  camera: perspective, fov 40 deg, clipping 0.001..infinity, still\n" in out
    (tmp_path / "graph.yaml").write_text(SCENE)
    assert main(["info", str(tmp_path / "graph.yaml")]) == 0
    out = capsys.readouterr().out
    assert "  camera: perspective, fov 40 deg, clipping 0.001..infinity, animated " in out
    assert "animated (position, look_at, fov)\n" in out
    ortho = SCENE.replace("  fov: 40\n", "  fov: 40\n  projection: orthographic\n  height: 3\n")
    ortho = ortho.replace("    fov: {interpolation: linear", "    fov.x: {interpolation: linear")
    ortho = "\n".join(x for x in ortho.splitlines() if not x.startswith("    fov.x"))
    (tmp_path / "ortho.yaml").write_text(ortho)
    assert main(["info", str(tmp_path / "ortho.yaml")]) == 0
    out = capsys.readouterr().out
    assert "  camera: orthographic, view height 3, clipping 0.001..infinity, animated " in out
