"""Image planes against Pillow's bilinear resize, the compiled loop against its numpy twin,
and the multiplane camera's parallax in the projection and in rendered frames."""

from __future__ import annotations

import math

import numpy as np
import pytest
from PIL import Image

import animkit as ak
from animkit.errors import FileFormatError, InputError
from animkit.render import image_plane
from animkit.render._texture import draw_image, draw_image_reference
from animkit.render.image import load_texture
from animkit.render.multiplane import Layer, layer_planes, pan_camera, parallax_shift

SIZE = (160, 120)


def flat_renderer() -> ak.render.Renderer:
    return ak.render.Renderer(size=SIZE, supersample=1, ground=None)


def test_fronto_parallel_plane_matches_pillows_bilinear_resize(rng, tmp_path):
    tex = rng.integers(0, 256, size=(16, 24, 3), dtype=np.uint8)
    path = tmp_path / "cel.png"
    Image.fromarray(tex).save(path)
    cam = ak.render.Camera((0.0, 0.0, 5.0), (0.0, 0.0, 0.0), fov=math.radians(40))
    f = cam.focal_pixels(SIZE)
    # 96 x 64 pixels, edges on pixel boundaries: columns 32..127, rows 28..91
    plane = image_plane(path, (96 * 5.0 / f, 64 * 5.0 / f))
    out = flat_renderer().render([plane], cam)
    ref = np.asarray(Image.fromarray(tex).resize((96, 64), Image.Resampling.BILINEAR))
    diff = np.abs(out[28:92, 32:128].astype(int) - ref.astype(int))
    assert diff.max() <= 1
    # outside the plane: the sky, untouched
    sky = flat_renderer().render([], cam)
    np.testing.assert_array_equal(out[:27], sky[:27])
    np.testing.assert_array_equal(out[:, :31], sky[:, :31])


def test_compiled_loop_equals_its_numpy_twin_on_a_tilted_plane(rng):
    tex = load_texture(rng.random((9, 13, 4)))
    proj = np.array([150.0, 80.0, 60.0, 0.0, 1e-3])
    o = np.array([-1.0, -0.8, -4.0])
    ex = np.array([2.2, 0.3, -1.5])
    ey = np.array([-0.2, 1.7, 0.4])
    box = np.array([0, 160, 0, 120], np.int64)
    bufs = []
    for fn in (draw_image, draw_image_reference):
        c = np.full((120, 160, 3), 0.25, np.float32)
        k = np.full((120, 160), -np.inf, np.float32)
        k[:40] = np.float32(1.0)  # something nearer covers the top third
        fn(o, ex, ey, tex, 0.8, proj, box, c, k)
        bufs.append((c, k))
    np.testing.assert_allclose(bufs[0][0], bufs[1][0], atol=2e-6)
    np.testing.assert_allclose(bufs[0][1], bufs[1][1], rtol=1e-6)
    assert np.all(bufs[0][0][:40] == np.float32(0.25))
    assert np.any(bufs[0][0][40:] != np.float32(0.25))


def test_bad_images_are_refused(tmp_path):
    bad = tmp_path / "bad.png"
    bad.write_text("not an image")
    with pytest.raises(FileFormatError, match=r"bad\.png:1"):
        image_plane(bad, 1.0)
    with pytest.raises(InputError, match=r"image\.size"):
        image_plane(np.zeros((2, 2, 3)), (1.0, -1.0))
    with pytest.raises(InputError, match=r"\(h, w, 3\)"):
        image_plane(np.zeros((2, 2)), 1.0)


DEPTHS = (30.0, 12.0, 5.0)


def stripe_layers() -> list[Layer]:
    """Three transparent layers, each with one opaque vertical stripe of its own colour."""
    layers = []
    for i, depth in enumerate(DEPTHS):
        img = np.zeros((60, 120, 4), np.uint8)
        col = 31 + 25 * i  # the stripes land apart on screen
        img[:, col : col + 8, i] = 255
        img[:, col : col + 8, 3] = 255
        layers.append(Layer(img, depth, offset=(0.0, 0.0)))
    return layers


def test_a_pan_moves_each_layer_by_f_dx_over_z_in_the_projection():
    planes = layer_planes(stripe_layers())
    dx = 0.37
    for x0 in (0.0, -1.3):
        a, b = pan_camera(x0), pan_camera(x0 + dx)
        f = a.focal_pixels(SIZE)
        for plane, depth in zip(planes, DEPTHS, strict=True):
            corners = plane.camera_corners(np.eye(4))  # the stage: world = camera at x = 0
            pa, _ = a.project(corners, SIZE)
            pb, _ = b.project(corners, SIZE)
            shift = pb - pa
            np.testing.assert_allclose(shift[:, 0], parallax_shift(f, dx, depth), atol=1e-9)
            np.testing.assert_allclose(shift[:, 0], -f * dx / depth, atol=1e-9)
            np.testing.assert_allclose(shift[:, 1], 0.0, atol=1e-9)


def stripe_centre(img: np.ndarray, channel: int) -> float:
    row = img[60, :, channel].astype(float)
    others = img[60, :, [c for c in range(3) if c != channel]].astype(float).max(axis=0)
    weight = np.where((row > 128) & (others < 64), row, 0.0)
    return float((weight * np.arange(len(row))).sum() / weight.sum())


def test_a_pan_moves_each_layer_by_f_dx_over_z_in_rendered_frames():
    planes = layer_planes(stripe_layers())
    r = ak.render.Renderer(size=SIZE, supersample=2, ground=None)
    dx = 0.4
    a, b = pan_camera(-0.3), pan_camera(-0.3 + dx)
    f = a.focal_pixels(SIZE)
    ia, ib = r.render(planes, a), r.render(planes, b)
    for i, depth in enumerate(DEPTHS):
        measured = stripe_centre(ib, i) - stripe_centre(ia, i)
        assert abs(measured - (-f * dx / depth)) <= 1.0, (depth, measured)
    assert abs(stripe_centre(ib, 2) - stripe_centre(ia, 2)) > 5  # the near layer moves


def test_images_mix_with_meshes_by_depth():
    cam = pan_camera(0.0)
    back = layer_planes([Layer(np.full((10, 10, 3), 255, np.uint8), 20.0)])
    ball = ak.render.sphere(0.5, color=(1, 0, 0)).placed(position=(0.0, 0.0, -6.0))
    img = flat_renderer().render([*back, ball], cam)
    assert img[60, 80, 0] > 100 and img[60, 80, 1] < 80  # the ball in front of the plane
    assert img[5, 80].min() == 255  # the white plane fills the view behind it
    assert img[5, 5].min() < 200  # and is as wide as it is high


def test_onion_skins_ghost_the_objects_not_the_image_planes():
    planes = layer_planes(stripe_layers()[:1])
    frames = [[*planes, ak.render.sphere(0.3).placed(position=(x, 0.0, -4.0))] for x in (0, 1)]
    onion = ak.render.OnionSkin(before=1, step=1)
    images = list(ak.render.render_frames(frames, pan_camera(0.0), SIZE, ground=None, onion=onion))
    plain = list(ak.render.render_frames(frames, pan_camera(0.0), SIZE, ground=None))
    assert len(images) == 2
    np.testing.assert_array_equal(images[0], plain[0])  # no ghost before the first frame
    assert not np.array_equal(images[1], plain[1])  # the ball's ghost shows on the second
