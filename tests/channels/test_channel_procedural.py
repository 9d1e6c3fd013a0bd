"""The built-in procedural channels: the clock and the bouncing ball, vs closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import animkit as ak
from animkit.channels import bouncing_ball, clock, expression
from tests.fd import central_difference

TAU = 2.0 * math.pi


def wrapped(a):
    """Angle differences folded into (-pi, pi]."""
    return np.angle(np.exp(1j * np.asarray(a)))


def assert_consistent(hands, t):
    h, m, s = (hand.sample(t) for hand in hands)
    # minute = 12 x hour and second = 60 x minute, mod 2 pi, at every frame
    np.testing.assert_allclose(wrapped(m - 12.0 * h), 0.0, atol=1e-9)
    np.testing.assert_allclose(wrapped(s - 60.0 * m), 0.0, atol=1e-9)
    np.testing.assert_allclose(wrapped(s - 720.0 * h), 0.0, atol=1e-9)
    return h, m, s


def test_clock_follows_the_time_by_default():
    t = ak.channels.frame_times(0, 24 * 120, 24)  # two minutes of frames
    h, m, s = assert_consistent(clock(), t)
    np.testing.assert_allclose(s, TAU * t / 60.0, rtol=1e-15)
    np.testing.assert_allclose(m, TAU * t / 3600.0, rtol=1e-15)
    np.testing.assert_allclose(h, TAU * t / 43200.0, rtol=1e-15)


def test_clock_driven_by_an_animated_seconds_channel():
    # a clock that starts at 10:10:30, runs fast, then backwards (a keyed seconds curve)
    start = 10 * 3600 + 10 * 60 + 30
    seconds = ak.curves.cubic_spline([0.0, 2.0, 4.0], [start, start + 900.0, start - 400.0])
    hands = clock(seconds)
    t = np.linspace(0.0, 4.0, 97)
    h, _m, _s = assert_consistent(hands, t)
    sv = seconds(t)
    np.testing.assert_allclose(h, TAU * sv / 43200.0, rtol=1e-14)
    # the hands' speeds come from the one parameter's speed
    np.testing.assert_allclose(
        hands.second.derivative(t), TAU * seconds.derivative(t) / 60.0, rtol=1e-12
    )
    np.testing.assert_allclose(
        hands.minute.derivative(t, 2),
        TAU * seconds.derivative(t, 2) / 3600.0,
        rtol=1e-12,
        atol=1e-15,
    )


@given(st.floats(0.0, 86400.0 * 3))
def test_clock_hands_agree_for_any_time(sec):
    hands = clock(sec)
    t = np.linspace(0.0, 1.0, 5)
    h, _m, s = assert_consistent(hands, t)
    # a still clock: a number drives it
    assert np.ptp(h) == 0.0 and np.ptp(s) == 0.0


@pytest.mark.parametrize(
    ("hms", "hour", "minute", "second"),
    [
        ((3, 0, 0), math.pi / 2, 0.0, 0.0),
        ((6, 30, 0), math.pi + math.pi / 12, math.pi, 0.0),
        (
            (9, 45, 15),
            1.5 * math.pi + (45.25 / 60) * math.pi / 6,
            1.5 * math.pi + math.pi / 120,
            math.pi / 2,
        ),
    ],
)
def test_clock_reads_the_time(hms, hour, minute, second):
    h_, m_, s_ = hms
    hands = clock(h_ * 3600 + m_ * 60 + s_)
    t = np.zeros(1)
    for hand, expected in zip(hands, (hour, minute, second), strict=True):
        # angles clockwise from 12, wrapped to one turn
        np.testing.assert_allclose(wrapped(hand.sample(t) - expected), 0.0, atol=1e-9)


def test_clock_hands_point_clockwise():
    _h, _m, s = clock()
    t = np.array([0.0, 15.0])  # a quarter turn of the second hand
    a = s.sample(t)
    tip = np.stack([np.sin(a), np.cos(a)], axis=-1)  # (x right, y up)
    np.testing.assert_allclose(tip, [[0.0, 1.0], [1.0, 0.0]], atol=1e-15)


# ------------------------------------------------------------------------ the ball
def closed_form(t, omega, theta0, k, height=1.0):
    return height * np.abs(np.sin(omega * t + theta0)) * np.exp(-k * t)


@given(
    omega=st.floats(0.5, 15.0),
    theta0=st.floats(0.0, 3.0),
    k=st.floats(0.0, 2.0),
    height=st.floats(0.1, 5.0),
)
def test_bouncing_ball_matches_the_closed_form(omega, theta0, k, height):
    ball = bouncing_ball(omega, theta0, k, height)
    t = np.linspace(0.0, 4.0, 193)
    np.testing.assert_allclose(
        ball.sample(t), closed_form(t, omega, theta0, k, height), rtol=1e-13, atol=1e-300
    )


def test_bouncing_ball_contacts_and_decay():
    omega, theta0, k = 6.0, 0.3, 0.8
    ball = bouncing_ball(omega, theta0, k)
    n = np.arange(1, 6)
    contacts = (n * math.pi - theta0) / omega
    np.testing.assert_allclose(ball.sample(contacts), 0.0, atol=1e-15)
    # each arch's top (where omega t + theta0 = pi/2 + n pi) is exp(-k pi / omega) lower
    tops = ((n - 0.5) * math.pi - theta0) / omega
    y = ball.sample(tops)
    np.testing.assert_allclose(y[1:] / y[:-1], math.exp(-k * math.pi / omega), rtol=1e-13)
    # velocity: downward just before each contact, upward just after
    assert np.all(ball.derivative(contacts - 1e-3) < 0)
    assert np.all(ball.derivative(contacts + 1e-3) > 0)


def test_bouncing_ball_derivative_and_animated_parameters():
    k = expression("0.5 + 0.25*t")
    ball = bouncing_ball(6.0, 0.3, k)
    t = np.linspace(0.1, 3.0, 29)
    t = t[np.abs(np.sin(6.0 * t + 0.3)) > 0.05]  # away from the contacts' kinks
    np.testing.assert_allclose(ball.sample(t), closed_form(t, 6.0, 0.3, 0.5 + 0.25 * t), rtol=1e-14)
    fd = central_difference(lambda x: ball.sample(x[..., 0]), t[:, None])[..., 0]
    np.testing.assert_allclose(ball.derivative(t), fd, rtol=1e-6, atol=1e-6)
    assert set(ball.params) == {"omega", "theta0", "k", "height"}
