"""Figures stand in the viewer where the renderer puts them: a scene skeleton's ``transform``
and its up axis turned to +Y (a Z-up URDF stands upright in the Y-up scene). Checked on the
viewer's scene-building code (load_document, Editor), no browser needed."""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

import numpy as np
import pytest

from animkit.io import load_scene
from animkit.viewer import Editor, load_document


def _panda() -> Path:
    dist = importlib.metadata.distribution("example-robot-data")
    robots = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    return robots / "panda_description/urdf/panda.urdf"


def _write(tmp_path: Path, transform: str) -> Path:
    path = tmp_path / "robot.yaml"
    path.write_text(
        f"""fps: 24
frame_range: [0, 24]
skeletons:
  - name: robot
    urdf: {_panda()}
{transform}    channels:
      panda_joint2: {{keys: [{{frame: 0, value: 0.0}}, {{frame: 24, value: -0.2}}]}}
      panda_joint4: {{keys: [{{frame: 0, value: -1.5}}, {{frame: 24, value: -1.2}}]}}
      panda_joint6: {{keys: [{{frame: 0, value: 1.6}}]}}
"""
    )
    return path


TRANSFORMS = {
    "default": "",
    "moved and turned": (
        "    transform: {position: [1, 0.2, -2], rotation: {euler: [0, 90, 0], order: XYZ, "
        "degrees: true}}\n"
    ),
    "scaled": "    transform: {position: [0, 0, 0.5], scale: 2.5}\n",
}


@pytest.mark.parametrize("transform", list(TRANSFORMS))
def test_a_urdf_in_a_scene_stands_as_the_renderer_places_it(tmp_path: Path, transform: str) -> None:
    path = _write(tmp_path, TRANSFORMS[transform])
    doc = load_document(path)
    scene = load_scene(path)
    (figure,) = doc.figures
    assert figure.skeleton.up_axis == "z"  # the figure keeps its own frame and unit...
    entry = scene.skeletons["robot"]
    params = scene.motion("robot").params
    rendered = scene.joint_to_world("robot", params)[..., :3, 3]  # what the renderer draws
    assert figure.placement is not None  # ... and stands where the scene places it
    shown = (figure.placement[:, None] @ figure.skeleton.fk(figure.params))[..., :3, 3]
    np.testing.assert_allclose(shown, rendered, atol=1e-9)
    hand = entry.skeleton.joint_index("panda_hand")
    # upright: the hand is well above the ground (y = 0) at every frame, not lying on it
    to_world = np.asarray(entry.to_world)
    scale = float(np.cbrt(np.linalg.det(to_world[:3, :3])))
    assert (shown[:, hand, 1] - to_world[1, 3] > 0.5 * scale).all()
    editor = Editor(doc)
    placed = editor.figure_to_world() @ editor.joint_to_world()
    np.testing.assert_allclose(placed[:, :3, 3], rendered[0], atol=1e-9)


def test_a_key_set_in_the_scene_frame_plays_back_in_the_file(tmp_path: Path) -> None:
    path = _write(tmp_path, TRANSFORMS["scaled"])
    editor = Editor(load_document(path))
    editor.select("panda_hand")
    editor.set_frame(12)
    start = editor.effector_to_world()[:3, 3]
    goal = start + np.array([0.1, -0.15, 0.1])  # in the figure's frame (the scene scales it)
    for k in range(1, 11):
        editor.drag(start + (goal - start) * k / 10)
    editor.reach(goal)
    reached = editor.effector_to_world()[:3, 3]
    assert np.linalg.norm(reached - goal) < 1e-6 * editor.size()
    assert editor.set_key() == 12
    editor.save()
    scene = load_scene(path)
    params = scene.motion("robot").params
    hand = scene.skeletons["robot"].skeleton.joint_index("panda_hand")
    placed = editor.figure_to_world() @ np.append(reached, 1.0)  # the editor works in the
    # figure's own frame; the viewer draws it placed in the scene
    np.testing.assert_allclose(scene.joint_to_world("robot", params)[12, hand, :3, 3], placed[:3])
