"""Units and up axes at the glTF edges: ``load_gltf(up_axis=, scale=, unit=)`` converts once
and records ``sk.up_axis`` / ``sk.unit``; ``save_gltf(scale=)`` scales figures, objects and the
camera, and what it writes reads back (a uniform scale above a skeleton is folded)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from animkit.errors import InputError
from animkit.io.bvh import load_bvh
from animkit.io.gltf import load_gltf, save_gltf
from animkit.skeleton import Motion
from animkit.skeleton.frames import up_to_y
from tests.io.test_gltf_scenegraph import camera_reference, scene

SCALES = [0.001, 0.01, 1.0, 100.0, 1000.0]


@pytest.fixture(scope="module")
def walk(data_dir: Path) -> Motion:
    m = load_bvh(data_dir / "bvh" / "cmu_05_20_mb.bvh")
    return Motion(m.skeleton, m.params[:40], m.frame_time)


def positions(back: object, walk: Motion) -> np.ndarray:
    """World positions (F, J, 3) of ``walk``'s joints in a read-back file (a frame node
    above the figure, when there is one, is a joint of its own)."""
    motion = back.motion()  # type: ignore[attr-defined]
    index = [motion.skeleton.joint_index(n) for n in walk.skeleton.names]
    out: np.ndarray = motion.positions()[:, index]
    return out


@pytest.mark.parametrize("scale", SCALES)
def test_a_scaled_export_reads_back_scaled(tmp_path: Path, walk: Motion, scale: float) -> None:
    path = tmp_path / "walk.glb"
    save_gltf(path, walk, scale=scale)
    back = load_gltf(path)
    got = positions(back, walk)
    extent = float(np.ptp(walk.positions().reshape(-1, 3), axis=0).max())
    np.testing.assert_allclose(got, scale * walk.positions(), atol=2e-6 * extent * scale)
    assert back.skeleton.up_axis == "y" and back.skeleton.unit == "m"
    # and converted back once on the way in, with the unit named
    again = load_gltf(path, scale=1.0 / scale, unit="in")
    assert again.skeleton.unit == "in"
    np.testing.assert_allclose(positions(again, walk), walk.positions(), atol=2e-6 * extent)


@pytest.mark.parametrize("up_axis", ["x", "y", "z"])
def test_up_axis_is_recorded_and_turned_on_export(
    tmp_path: Path, walk: Motion, up_axis: str
) -> None:
    path = tmp_path / "walk.glb"
    save_gltf(path, walk)
    back = load_gltf(path, up_axis=up_axis)
    assert back.skeleton.up_axis == up_axis
    motion = back.motion()
    np.testing.assert_allclose(positions(back, walk), walk.positions(), atol=1e-4)
    out = tmp_path / "turned.glb"
    save_gltf(out, motion)  # the recorded up axis is turned to +Y in the file
    turned = positions(load_gltf(out), walk)
    expected = np.einsum("ij,...j->...i", up_to_y(up_axis)[:3, :3], walk.positions())
    np.testing.assert_allclose(turned, expected, atol=1e-4)


@pytest.mark.parametrize("scale", [0.01, 100.0])
def test_the_camera_reads_back_at_any_scale(tmp_path: Path, scale: float) -> None:
    sc = scene()
    path = tmp_path / "graph.glb"
    save_gltf(path, sc, scale=scale)
    times = sc.times
    for factor in (1.0, 1.0 / scale):
        back = load_gltf(path, scale=factor)
        (cam,) = back.cameras
        total = scale * factor
        assert cam.znear == pytest.approx(1e-3 * total)
        expected = camera_reference(sc, times, total)
        np.testing.assert_allclose(
            back.camera_to_world(times), expected, atol=5e-6 * max(total, 1.0)
        )


def test_bad_units_are_refused(tmp_path: Path, walk: Motion) -> None:
    path = tmp_path / "walk.glb"
    save_gltf(path, walk)
    for bad in (0.0, -1.0, float("inf"), float("nan"), "2"):
        with pytest.raises(InputError, match="scale"):
            load_gltf(path, scale=bad)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="up_axis"):
        load_gltf(path, up_axis="w")
