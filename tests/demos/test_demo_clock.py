"""The clock: the drawn hands show the time that one 'seconds' parameter says, as a
wall clock reads it (hours, minutes, seconds from datetime), at every frame."""

from __future__ import annotations

import datetime as dt
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from animkit.demos import clock as C
from animkit.demos.clock import DURATION, RATE, START, clock_animation, write_clock

FPS = 24.0


@pytest.fixture(scope="module")
def clock() -> C.Clock:
    return clock_animation(FPS)


def reading(seconds: float) -> tuple[float, float, float]:
    """Angles of the hour, minute and second hands, clockwise from 12, from the time of day."""
    shown = dt.datetime(2000, 1, 1) + dt.timedelta(seconds=seconds)
    s = shown.second + shown.microsecond / 1e6
    m = shown.minute + s / 60.0
    h = shown.hour % 12 + m / 60.0
    return 2 * math.pi * h / 12, 2 * math.pi * m / 60, 2 * math.pi * s / 60


def wrapped(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def test_the_clock_runs_from_its_start_at_its_rate(clock):
    np.testing.assert_allclose(clock.seconds, START + RATE * clock.times)
    assert reading(START) == pytest.approx(
        (2 * math.pi * (10 + 8.5 / 60) / 12, 2 * math.pi * 8.5 / 60, math.pi)
    )


def test_drawn_hands_agree_with_the_time_at_every_frame(clock):
    for i in range(clock.times.size):
        up = clock.hand_to_world(i)[:, :3, 1]  # where each hand points (its +y)
        drawn = np.arctan2(up[:, 0], up[:, 1])  # clockwise from 12 on the dial
        np.testing.assert_allclose(wrapped(drawn - reading(clock.seconds[i])), 0.0, atol=1e-9)
        assert np.allclose(clock.hand_to_world(i)[:, 2, 2], 1.0)  # in the dial's plane


@given(
    start=st.floats(0.0, 3 * 86400.0, allow_nan=False),
    rate=st.floats(-3600.0, 3600.0, allow_nan=False),
)
def test_any_start_and_rate_read_right(start, rate):
    c = clock_animation(3.0, start=start, rate=rate)
    for i in (0, c.times.size - 1):
        up = c.hand_to_world(i)[:, :3, 1]
        drawn = np.arctan2(up[:, 0], up[:, 1])
        # a clock run backwards (rate < 0) shows the times before its start
        seconds = (start + rate * c.times[i]) % 43200.0
        np.testing.assert_allclose(wrapped(drawn - reading(seconds)), 0.0, atol=1e-6)


def test_hands_are_consistent(clock):
    hour, minute, second = clock.angles.T
    np.testing.assert_allclose(wrapped(minute - 12 * hour), 0.0, atol=1e-9)
    np.testing.assert_allclose(wrapped(second - 60 * minute), 0.0, atol=1e-7)
    # the second hand sweeps one turn per second of animation (RATE = 60)
    np.testing.assert_allclose(np.diff(second), 2 * math.pi * RATE / 60 / FPS)


def test_mp4(tmp_path, read_video):
    frames, count = read_video(write_clock(tmp_path / "c.mp4", size=(64, 48), fps=6))
    assert count == len(frames) == int(DURATION * 6) + 1
    assert frames[0].shape == (48, 64, 3)
    assert frames[0].astype(float).std() > 10
