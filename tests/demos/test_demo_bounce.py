"""The bouncing ball: the closed form, squash and stretch that keeps the volume, and the
three kinds of output."""

from __future__ import annotations

import math

import numpy as np
import pytest
from PIL import Image

from animkit.demos import bounce as B
from animkit.demos.bounce import DURATION, RADIUS, bounce, write_bounce

FPS = 24.0


@pytest.fixture(scope="module")
def ball() -> B.Bounce:
    return bounce(FPS)


def test_path_is_the_closed_form(ball):
    t = ball.times
    height = B.HEIGHT * np.abs(np.sin(B.OMEGA * t + B.THETA0)) * np.exp(-B.DECAY * t)
    np.testing.assert_allclose(ball.centre[:, 1], RADIUS + height, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ball.centre[:, 0], B.START_X + B.SPEED * t, atol=1e-12)
    np.testing.assert_allclose(ball.spin, -(ball.centre[:, 0] - B.START_X) / RADIUS)


def test_squash_and_stretch_keeps_the_volume(ball, volume):
    np.testing.assert_allclose(np.linalg.det(ball.stretch), 1.0, atol=1e-12)
    rest = volume(ball.meshes(0)) / RADIUS**3
    assert rest == pytest.approx(4.0 / 3.0 * math.pi, rel=0.02)  # a round ball at frame 0
    for i in range(ball.times.size):
        assert volume(ball.meshes(i)) / RADIUS**3 == pytest.approx(rest, rel=1e-9)


def test_flattened_on_each_impact_stretched_in_between(ball):
    contacts = (np.arange(8) + 0.5) * math.pi / B.OMEGA  # omega t + pi/2 = k pi
    frames = np.rint(contacts * FPS).astype(int)
    np.testing.assert_allclose(ball.times[frames], contacts, atol=1e-12)  # frames fall on them
    heights = []
    for f in frames:
        v = np.concatenate([m.world_vertices() for m in ball.meshes(f)])
        assert v[:, 1].min() == pytest.approx(0.0, abs=1e-9)  # on the ground, not in it
        half_height, half_width = 0.5 * np.ptp(v[:, 1]), 0.5 * np.ptp(v[:, 0])
        assert half_height < 0.95 * RADIUS < RADIUS < half_width  # flattened
        heights.append(half_height)
        # the frame before: falling fast, stretched along its motion, taller than wide
        w = np.concatenate([m.world_vertices() for m in ball.meshes(f - 1)])
        assert np.ptp(w[:, 1]) > 1.05 * np.ptp(w[:, 0])
    # the squash follows the impact speed, which decays bounce after bounce
    assert heights[0] < 0.8 * RADIUS
    assert (np.diff(heights) > 0).all()


def test_never_below_the_ground(ball):
    lowest = min(
        float(m.world_vertices()[:, 1].min())
        for i in range(ball.times.size)
        for m in ball.meshes(i)
    )
    assert lowest > -1e-9


def test_mp4(tmp_path, read_video):
    frames, count = read_video(write_bounce(tmp_path / "b.mp4", size=(64, 48), fps=8))
    assert count == len(frames) == int(DURATION * 8) + 1
    assert frames[0].shape == (48, 64, 3)
    assert frames[0].astype(float).std() > 10


def test_gif_and_png_folder(tmp_path):
    gif = write_bounce(tmp_path / "b.gif", size=(48, 32), fps=8, frames=4)
    with Image.open(gif) as im:
        assert im.n_frames == 4
        assert im.size == (48, 32)
    folder = write_bounce(tmp_path / "frames", size=(48, 32), fps=8, frames=3, onion=False)
    names = sorted(p.name for p in folder.iterdir())
    assert names == ["frame_000000.png", "frame_000001.png", "frame_000002.png"]
    with Image.open(folder / names[0]) as im:
        assert im.size == (48, 32)
