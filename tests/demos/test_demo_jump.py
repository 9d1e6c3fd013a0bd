"""The optimized Luxo jump demo: the lamp crouches, leaves the ground and lands on its mark."""

from __future__ import annotations

import numpy as np

from animkit.demos.jump import jump_frames


def test_the_drawn_lamp_crouches_flies_and_lands():
    drawn, pitch = jump_frames(fps=24.0, samples=30)
    assert drawn.shape == (25, 6, 3)
    heel_toe = drawn[:, :2]
    np.testing.assert_allclose(heel_toe[0, :, :2], [[-0.1, 0.0], [0.1, 0.0]], atol=1e-9)
    np.testing.assert_allclose(heel_toe[-1, :, :2], [[0.5, 0.0], [0.7, 0.0]], atol=1e-6)
    assert heel_toe[:, :, 1].max() > 0.05  # the base leaves the ground
    head = drawn[:, 4, 1]
    assert head[:8].min() < head[0] - 0.05  # anticipation: the head sinks before take-off
    assert np.isfinite(pitch).all()
