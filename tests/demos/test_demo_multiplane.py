"""The multiplane demo: a few small frames render, and the layers move with parallax."""

from __future__ import annotations

import numpy as np
from PIL import Image

from animkit.demos import DEMOS, run_demo
from animkit.demos.multiplane import DEPTHS, landscape_layers


def test_layers_are_rgba_panoramas_far_to_near():
    layers = landscape_layers(40)
    assert [layer.depth for layer in layers] == list(DEPTHS)
    for layer in layers:
        img = np.asarray(layer.image)
        assert img.shape == (40, 120, 4) and img.dtype == np.uint8
    alpha = [np.asarray(layer.image)[..., 3] for layer in layers]
    assert alpha[0].min() == 255  # the sky is opaque, the nearer layers show it through
    assert 0 < (alpha[1] > 0).mean() < 1 and 0 < (alpha[2] > 0).mean() < 1


def test_the_demo_renders_a_few_small_frames(tmp_path):
    assert DEMOS["multiplane"][0] == "multiplane.mp4"
    out = run_demo("multiplane", tmp_path / "frames", size=(96, 54), frames=3, supersample=1)
    files = sorted(out.iterdir())
    assert len(files) == 3
    frames = [np.asarray(Image.open(f)) for f in files]
    assert frames[0].shape == (54, 96, 3)
    assert not np.array_equal(frames[0], frames[2])  # the camera pans
    sky = frames[0][2, :, 2].astype(int)
    assert sky.mean() > frames[0][2, :, 0].mean()  # a blue sky at the top
