"""Motion as a user expects it: sampled at any time, resampled, trimmed inclusively."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import interp1d

from animkit.errors import InputError
from animkit.skeleton import Motion, Revolute, SkeletonBuilder


def two_joint_motion(frames: int = 12, frame_time: float = 1 / 30.0003) -> Motion:
    sk = (
        SkeletonBuilder()
        .add("a", Revolute((0, 0, 1)))
        .add("b", Revolute((0, 1, 0)), parent="a", offset=(1, 0, 0))
        .build()
    )
    params = np.random.default_rng(5).normal(size=(frames, 2))
    return Motion(sk, params, frame_time, start_time=0.25)


def test_sample_is_the_frames_at_frame_times_and_linear_between_at_any_shape() -> None:
    m = two_joint_motion()
    np.testing.assert_allclose(m.sample(m.times), m.params, atol=1e-12)
    t = np.random.default_rng(1).uniform(m.start_time - 0.1, m.end_time + 0.1, (3, 4))
    ref = interp1d(
        m.times, m.params, axis=0, bounds_error=False, fill_value=(m.params[0], m.params[-1])
    )
    got = m.sample(t)
    assert got.shape == (3, 4, 2)
    np.testing.assert_allclose(got, ref(t), atol=1e-12)
    assert m.sample(0.3).shape == (2,)
    with pytest.raises(InputError, match="finite"):
        m.sample([np.nan])


def test_resample_keeps_the_span_and_matches_interpolation() -> None:
    m = two_joint_motion(frames=31, frame_time=1 / 30)
    r = m.resample(12)
    assert r.fps == pytest.approx(12) and r.start_time == m.start_time
    assert r.num_frames == 13  # 1 s at 12 fps, both ends
    np.testing.assert_allclose(r.params, m.sample(r.times), atol=1e-12)
    np.testing.assert_allclose(m.resample(30).params, m.params, atol=1e-12)
    with pytest.raises(InputError, match="fps: expected a positive number"):
        m.resample(0)


def test_trim_is_inclusive_even_for_a_rounded_frame_time() -> None:
    m = two_joint_motion(frames=40)  # 30.0003 fps, as LAFAN1 files say
    # frames 0..10 by their nominal times at 30 fps: 11 frames, though 10/30 s is past
    # frame 10's time by a hair
    part = m.trim(m.start_time, m.start_time + 10 / 30)
    assert part.num_frames == 11
    np.testing.assert_array_equal(part.params, m.params[:11])
    assert part.start_time == m.start_time and part.frame_time == m.frame_time
    assert m.frames(3, 5).num_frames == 3
    np.testing.assert_array_equal(m.frames(3, 5).params, m.params[3:6])
    with pytest.raises(InputError, match="no frame between"):
        m.trim(100.0, 101.0)
    with pytest.raises(InputError, match=r"expected 0 <= first <= last <= 39"):
        m.frames(5, 40)


def test_scaled_multiplies_lengths_only() -> None:
    m = two_joint_motion()
    big = m.scaled(100.0, unit="cm")
    assert big.skeleton.unit == "cm"
    np.testing.assert_allclose(big.positions(), 100.0 * m.positions(), atol=1e-12)
    np.testing.assert_array_equal(big.params, m.params)  # angles stay
    assert m.scaled(1.0) is m
