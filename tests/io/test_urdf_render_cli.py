"""``animkit render x.urdf`` draws the URDF's visual meshes where their files are present
(placed by Pinocchio's forward kinematics here) and a stick figure otherwise."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from PIL import Image

from animkit.cli import main
from animkit.io import load_urdf
from animkit.io.urdf_visual import load_urdf_visuals
from animkit.render import render_motion
from animkit.render.camera import Camera
from animkit.render.renderer import render_frames
from animkit.render.scene import urdf_link_meshes
from animkit.skeleton import Motion
from animkit.skeleton.frames import stand_up
from tests.io.test_gltf import robots_dir

PANDA = robots_dir() / "panda_description/urdf/panda.urdf"
ARM = Path(__file__).parents[2] / "examples" / "robots" / "arm.urdf"
SIZE = (160, 120)
#: Z-up to Y-up: (x, y, z) -> (x, z, -y), a turn of -90 degrees about x
Z_TO_Y = np.array([[1.0, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]])


def at_rest(path: Path) -> Motion:
    sk = stand_up(load_urdf(path))
    return Motion(sk, sk.rest[None, :].copy(), 1.0 / 24.0)


def image(folder: Path) -> np.ndarray:
    (png,) = folder.iterdir()
    with Image.open(png) as img:
        return np.asarray(img.convert("RGB")).astype(int)


def test_the_panda_meshes_are_drawn_where_pinocchio_places_them(tmp_path: Path) -> None:
    motion = at_rest(PANDA)
    camera = Camera([1.6, 0.9, 1.6], target=[0.0, 0.45, 0.0], fov=np.radians(40.0))
    meshes = urdf_link_meshes(PANDA, motion.skeleton)
    assert len(meshes) == 11
    for name, chosen in (("meshes", meshes), ("sticks", [])):
        render_motion(motion, tmp_path / name, size=SIZE, camera=camera, ground=None, meshes=chosen)
    (empty,) = render_frames([[]], camera, SIZE, ground=None)
    drawn = np.abs(image(tmp_path / "meshes") - empty).sum(axis=2) > 6
    sticks = np.abs(image(tmp_path / "sticks") - empty).sum(axis=2) > 6
    # the pixels of the mesh vertices, placed by Pinocchio at the rest pose, turned Y-up
    model = pin.buildModelFromUrdf(str(PANDA))
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    points = []
    for v in load_urdf_visuals(PANDA):
        link = Z_TO_Y @ data.oMf[model.getFrameId(v.link)].homogeneous
        points.append(v.vertices @ link[:3, :3].T + link[:3, 3])
    px, _ = camera.project(np.concatenate(points), SIZE)
    hit = np.zeros_like(drawn)
    hit[np.clip(np.round(px[:, 1]).astype(int), 0, SIZE[1] - 1),
        np.clip(np.round(px[:, 0]).astype(int), 0, SIZE[0] - 1)] = True  # fmt: skip
    assert (drawn & hit).sum() > 0.9 * hit.sum()
    assert (drawn & ~hit).sum() < 0.5 * drawn.sum()
    assert drawn.sum() > 3 * sticks.sum() > 0


@pytest.mark.parametrize(
    ("urdf", "meshes"), [(PANDA, True), (ARM, False), ("copied", False)], ids=str
)
def test_the_command_line_draws_meshes_when_present_sticks_otherwise(
    tmp_path: Path, urdf: Path | str, meshes: bool
) -> None:
    if urdf == "copied":  # the Panda without its mesh files beside it
        urdf = Path(shutil.copy(PANDA, tmp_path / "panda.urdf"))
    assert isinstance(urdf, Path)
    args = ["--size", f"{SIZE[0]}x{SIZE[1]}", "--frames", "0:0"]
    assert main(["render", str(urdf), "-o", str(tmp_path / "cli"), *args]) == 0
    motion = at_rest(urdf)
    chosen = urdf_link_meshes(urdf, motion.skeleton)
    assert bool(chosen) == meshes
    render_motion(motion, tmp_path / "meshes", size=SIZE, meshes=chosen)
    render_motion(motion, tmp_path / "sticks", size=SIZE)
    cli = image(tmp_path / "cli")
    np.testing.assert_array_equal(cli, image(tmp_path / ("meshes" if meshes else "sticks")))
    if meshes:
        assert np.abs(cli - image(tmp_path / "sticks")).sum(axis=2).astype(bool).mean() > 0.05
