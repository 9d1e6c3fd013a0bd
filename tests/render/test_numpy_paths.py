"""The renderer's numpy paths (what a first run draws while the kernels are cold) give the
compiled kernels' images bit for bit: background, tile marks, contact shadows, downsampling."""

from __future__ import annotations

import math

import numpy as np
import pytest

from animkit.render import (
    Camera,
    Ground,
    Renderer,
    SkeletonPose,
    Sky,
    _paths,
    _raster_np,
    box,
    capsule,
    plane,
    raster,
    sphere,
)

SKY = Sky("#203050", "#c0d0e0")
CAMERAS = {
    "perspective": Camera((0.4, 2.5, 4.5), (0.0, 0.3, 0.0), fov=math.radians(50)),
    "orthographic": Camera((3.0, 4.0, 5.0), (0.0, 0.0, 0.0), projection="orthographic", height=5.0),
    "grazing": Camera((0.0, 0.2, 6.0), (0.0, 0.2, -1.0), near=0.05),
}
GROUNDS = {
    "checker": Ground(tile=0.5, shadow=0.6),
    "grid": Ground(kind="grid", tile=1.0, line_width=0.1, extent=3.0, shadow=0.4),
    "none": None,
}


def _scene():
    positions = np.array([[0, 0.5, 0], [0, 1.2, 0], [0.5, 1.7, 0], [-0.4, 1.8, 0.2]], float)
    return [
        sphere(0.5, "tab:orange").placed((-1.0, 0.5, 0.3)),
        box((0.8, 0.6, 0.8), "tab:blue").placed((1.0, 0.3, -0.5)),
        capsule(0.2, 0.8, "tab:green").placed((0.0, 1.4, 1.2)),
        SkeletonPose(positions, np.array([-1, 0, 1, 1])),
    ]


def _render(monkeypatch, compiled, ground, camera, drawables, supersample):
    monkeypatch.setattr(_paths, "use_compiled", lambda *args: compiled)
    r = Renderer((80, 60), supersample, ground, SKY)
    return [r.render(d, camera) for d in drawables]


@pytest.mark.parametrize("ground", GROUNDS)
@pytest.mark.parametrize("camera", CAMERAS)
@pytest.mark.parametrize("supersample", [1, 3])
def test_numpy_and_compiled_paths_draw_the_same_frames(monkeypatch, ground, camera, supersample):
    scene = _scene()
    near = plane(50.0, "white").placed((0.0, 0.01, 0.0))  # reaches behind the near plane
    drawables = [scene, scene[:1], [], [near, scene[1]]]
    args = GROUNDS[ground], CAMERAS[camera], drawables, supersample
    want = _render(monkeypatch, True, *args)
    got = _render(monkeypatch, False, *args)
    for i, (g, w) in enumerate(zip(got, want, strict=True)):
        np.testing.assert_array_equal(g, w, err_msg=f"frame {i}")
    assert len({w.tobytes() for w in want}) == len(want)  # the frames do differ


def test_the_numpy_marks_and_downsampling_equal_the_kernels_on_random_input():
    rng = np.random.default_rng(7)
    proj = np.array([90.0, 64.0, 48.0, 0.0, 0.1])
    tris = rng.normal(size=(30, 1, 3)) + 0.1 * rng.normal(size=(30, 3, 3))
    tris[..., 2] = -np.abs(tris[..., 2]) - 1.0
    tiles_a = np.zeros((6, 8), np.uint8)
    tiles_b = tiles_a.copy()
    raster.mark_triangles(tris, proj, tiles_a, 16)
    _raster_np.mark_triangles(tris, proj, tiles_b, 16)
    np.testing.assert_array_equal(tiles_a, tiles_b)
    assert 0 < tiles_a.sum() < tiles_a.size
    boxes = rng.integers(-20, 140, size=(40, 4))
    boxes[:, 1] += boxes[:, 0]
    boxes[:, 3] += boxes[:, 2]
    tiles_a[:] = 0
    tiles_b[:] = 0
    raster.mark_boxes(boxes, tiles_a, 16)
    _raster_np.mark_boxes(boxes, tiles_b, 16)
    np.testing.assert_array_equal(tiles_a, tiles_b)
    cbuf = (rng.random((96, 128, 3)) * 1.2 - 0.1).astype(np.float32)
    out_a = np.zeros((48, 64, 3), np.uint8)
    out_b = out_a.copy()
    raster.downsample(cbuf, 2, out_a)
    _raster_np.downsample(cbuf, 2, out_b)
    np.testing.assert_array_equal(out_a, out_b)
    raster.downsample_tiles(tiles_a, 32, cbuf[::-1].copy(), 2, out_a)
    _raster_np.downsample_tiles(tiles_b, 32, cbuf[::-1].copy(), 2, out_b)
    np.testing.assert_array_equal(out_a, out_b)
