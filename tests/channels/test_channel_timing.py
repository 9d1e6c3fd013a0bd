"""Timing: charts, retiming keys, ease in/out and holds."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.interpolate import CubicSpline

import animkit as ak
from animkit.channels import (
    ChannelError,
    ease_between,
    hold,
    retime,
    retime_keys,
    timing_chart,
)
from tests.fd import central_difference


def fd_derivative(channel, t, order, h=1e-5):
    """``derivative(t, order)`` by central differences of ``derivative(t, order - 1)``."""
    return central_difference(lambda x: channel.derivative(x[..., 0], order - 1), t[:, None], h=h)[
        ..., 0
    ]


# --------------------------------------------------------------------- charts
@pytest.mark.parametrize(
    ("n", "spacing", "mode", "expected"),
    [
        (3, "even", "in_out", [1 / 4, 2 / 4, 3 / 4]),
        (0, "even", "in", []),
        (3, "halves", "out", [1 / 2, 3 / 4, 7 / 8]),
        (3, "halves", "in", [1 / 8, 1 / 4, 1 / 2]),
        (3, "halves", "in_out", [1 / 4, 1 / 2, 3 / 4]),
        (5, "halves", "in_out", [1 / 8, 1 / 4, 1 / 2, 3 / 4, 7 / 8]),
        (2, "halves", "in_out", [1 / 4, 3 / 4]),
        (2, "thirds", "out", [2 / 3, 8 / 9]),
        (2, "thirds", "in", [1 / 9, 1 / 3]),
        (3, "thirds", "in_out", [1 / 6, 1 / 2, 5 / 6]),
        (2, 0.25, "out", [3 / 4, 15 / 16]),
    ],
)
def test_timing_chart_values(n, spacing, mode, expected):
    np.testing.assert_allclose(timing_chart(n, spacing, mode), expected, rtol=1e-15)


@given(
    n=st.integers(0, 12),
    spacing=st.sampled_from(["even", "halves", "thirds"]),
    mode=st.sampled_from(["in", "out", "in_out"]),
)
def test_timing_chart_is_increasing_inside_the_interval(n, spacing, mode):
    f = timing_chart(n, spacing, mode)
    assert f.shape == (n,)
    assert np.all(f > 0) and np.all(f < 1) and np.all(np.diff(f) > 0)
    gaps = np.diff(np.concatenate([[0.0], f, [1.0]]))
    if spacing != "even" and mode == "out" and n:
        # drawings crowd near the second key: the gaps never grow towards it
        assert np.all(np.diff(gaps) <= 1e-15)
    if spacing != "even" and mode == "in_out":
        np.testing.assert_allclose(gaps, gaps[::-1], atol=1e-15)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((-1,), "inbetweens: expected a number >= 0"),
        ((2.5,), "inbetweens: expected a whole number"),
        ((3, "quarters"), "spacing: expected even, halves, thirds"),
        ((3, 1.5), r"spacing: expected a number in \(0, 1\)"),
        ((3, "halves", "both"), "mode: expected one of in, out, in_out"),
    ],
)
def test_timing_chart_refuses_bad_input(args, message):
    with pytest.raises(ChannelError, match=message):
        timing_chart(*args)


# ------------------------------------------------------------------- retiming
key_sets = st.lists(st.floats(0.05, 2.0), min_size=3, max_size=8)


@given(gaps=key_sets, new_gaps=key_sets, seed=st.integers(0, 2**32 - 1))
def test_retiming_keeps_the_keys_values_at_their_new_times(gaps, new_gaps, seed):
    k = min(len(gaps), len(new_gaps))
    times = np.cumsum(gaps[:k]) - 1.0
    new_times = np.cumsum(new_gaps[:k]) + 0.5
    values = np.random.default_rng(seed).normal(size=(k, 3))
    curve = ak.curves.cubic_spline(times, values)
    charts = [timing_chart(3, "halves", "in_out") if i % 2 else None for i in range(k - 1)]
    retimed = retime_keys(curve, times, new_times, charts)
    np.testing.assert_allclose(retimed.sample(new_times), values, rtol=0, atol=1e-12)
    assert retimed.sample(new_times).shape == (k, 3)


@pytest.mark.parametrize(
    ("spacing", "mode"), [("halves", "out"), ("thirds", "in"), ("halves", "in_out"), ("even", "in")]
)
def test_drawn_inbetweens_follow_the_chart(spacing, mode):
    # keys at 0 and 1 s with values 2 and 12; the interval redrawn over 1.5 s from t = 3
    curve = ak.curves.linear([0.0, 1.0], [2.0, 12.0])
    chart = timing_chart(5, spacing, mode)
    retimed = retime_keys(curve, [0.0, 1.0], [3.0, 4.5], [chart])
    drawings = 3.0 + 1.5 * np.arange(1, 6) / 6  # evenly spaced in time
    np.testing.assert_allclose(retimed.sample(drawings), 2.0 + 10.0 * chart, rtol=1e-14)
    # the spacing (distance between successive drawings) is the chart's
    positions = retimed.sample(np.concatenate([[3.0], drawings, [4.5]]))
    np.testing.assert_allclose(
        np.diff(positions) / 10.0, np.diff(np.concatenate([[0], chart, [1]])), atol=1e-14
    )


def test_retime_keys_with_a_curved_channel_matches_scipy():
    times = np.array([0.0, 0.4, 1.0, 1.8])
    values = np.array([0.0, 1.0, -0.5, 2.0])
    ours = ak.curves.cubic_spline(times, values)
    reference = CubicSpline(times, values, bc_type="natural")
    new_times = np.array([0.0, 1.0, 1.5, 3.0])
    retimed = retime_keys(ours, times, new_times)
    # evenly retimed: inside interval k the old time runs linearly
    t = np.linspace(0.0, 3.0, 61)
    old = np.interp(t, new_times, times)
    np.testing.assert_allclose(retimed.sample(t), reference(old), rtol=1e-12, atol=1e-12)
    # time runs at the normal rate before and after the keys
    np.testing.assert_allclose(retimed.time_map.sample(np.array([-2.0, 4.0])), [-2.0, 2.8])


def test_retime_keys_refuses_bad_input():
    c = ak.curves.linear([0, 1], [0, 1])
    with pytest.raises(ChannelError, match=r"new_times\[2\] = 1: expected strictly increasing"):
        retime_keys(c, [0, 1, 2], [0, 1, 1])
    with pytest.raises(ChannelError, match="new_times: expected 3 times like key_times"):
        retime_keys(c, [0, 1, 2], [0, 1])
    with pytest.raises(ChannelError, match="charts: expected 2 entries"):
        retime_keys(c, [0, 1, 2], [0, 1, 2], [None])
    with pytest.raises(
        ChannelError, match=r"charts\[1\]: expected fractions strictly between 0 and 1"
    ):
        retime_keys(c, [0, 1, 2], [0, 1, 2], [None, [0.5, 1.0]])
    with pytest.raises(ChannelError, match=r"charts\[0\]\[1\] = 0.2: expected strictly increasing"):
        retime_keys(c, [0, 1, 2], [0, 1, 2], [[0.5, 0.2], None])
    with pytest.raises(ChannelError, match=r"key_times\[1\]: expected a finite number"):
        retime_keys(c, [0, np.nan], [0, 1])


def test_retimed_derivatives_follow_the_chain_rule():
    curve = ak.curves.cubic_spline([0.0, 1.0, 2.0, 3.0], [[0, 1], [2, 0], [1, 1], [3, 2]])
    warp = ak.channels.expression("t + 0.3*sin(t)")  # smooth and increasing
    r = retime(curve, warp)
    t = np.linspace(0.1, 2.5, 31)
    np.testing.assert_allclose(r.sample(t), curve(t + 0.3 * np.sin(t)), rtol=1e-14)
    for order in (1, 2):
        fd = fd_derivative(r, t, order)
        np.testing.assert_allclose(r.derivative(t, order), fd, rtol=1e-6, atol=1e-6)
    with pytest.raises(ChannelError, match="derivatives up to order 2"):
        r.derivative(t, 3)


# ------------------------------------------------------------------------ holds
def test_hold_freezes_then_plays_on_delayed():
    curve = ak.curves.linear([0.0, 2.0], [0.0, 4.0])
    held = hold(curve, 1.0, 0.5)
    t = np.array([0.0, 0.5, 1.0, 1.2, 1.5, 2.0, 2.5, 3.0])
    expected = curve(np.array([0.0, 0.5, 1.0, 1.0, 1.0, 1.5, 2.0, 2.0]))
    np.testing.assert_allclose(held.sample(t), expected, rtol=1e-14, atol=1e-15)
    # during the hold nothing moves
    np.testing.assert_array_equal(held.derivative(np.array([1.1, 1.4])), [0.0, 0.0])
    with pytest.raises(ChannelError, match="duration: expected a positive number"):
        hold(curve, 1.0, 0.0)


# ------------------------------------------------------------------- ease in / out
def test_ease_between_keeps_the_keys_and_eases_the_ends():
    curve = ak.curves.linear([1.0, 3.0], [0.0, 10.0])
    t = np.linspace(1.0, 3.0, 41)
    x = (t - 1.0) / 2.0
    cases = {
        "in": x**2,
        "out": 1 - (1 - x) ** 2,
        "in_out": np.where(x < 0.5, 2 * x**2, 1 - 2 * (1 - x) ** 2),
    }
    for mode, e in cases.items():
        # the named quad ease (animkit.easing) and the power ease p = 2 agree
        assert np.allclose(ease_between(curve, 1, 3, mode, 2.0).sample(t), 10.0 * e, atol=1e-14)
        eased = ease_between(curve, 1.0, 3.0, mode)
        np.testing.assert_allclose(eased.sample(t), 10.0 * e, rtol=1e-14, atol=1e-14, err_msg=mode)
        np.testing.assert_allclose(
            eased.sample(np.array([0.0, 1.0, 3.0, 4.0])), [0, 0, 10, 10], atol=1e-14
        )
    v = ease_between(curve, 1.0, 3.0, "in_out").derivative(np.array([1.0 + 1e-9, 2.0, 3.0 - 1e-9]))
    np.testing.assert_allclose(v, [0.0, 10.0, 0.0], atol=1e-6)  # rest, twice the mean speed, rest


@pytest.mark.parametrize("mode", ["in", "out", "in_out"])
@pytest.mark.parametrize("kind", [2.0, 3.0, 1.5, "sine", "cubic", "back"])
def test_ease_between_derivatives(mode, kind):
    curve = ak.curves.cubic_spline([0.0, 1.0, 2.0], [0.0, 2.0, 1.0])
    eased = ease_between(curve, 0.2, 1.7, mode, kind)
    t = np.linspace(0.25, 1.65, 23)
    t = t[np.abs(t - 0.95) > 1e-3]  # the in_out join at the middle
    for order in (1, 2):
        fd = fd_derivative(eased, t, order)
        np.testing.assert_allclose(eased.derivative(t, order), fd, rtol=1e-5, atol=1e-5)


def test_ease_between_with_back_overshoots_in_time():
    curve = ak.curves.linear([0.0, 1.0], [0.0, 1.0], extrapolation="linear")
    eased = ease_between(curve, 0.0, 1.0, "in", "back", overshoot=1.70158)
    t = np.linspace(0.0, 1.0, 101)
    np.testing.assert_allclose(eased.sample(t), ak.easing.ease(t, "back", "in"), atol=1e-15)
    assert eased.sample(t).min() < -0.05  # the motion first goes back: anticipation


def test_ease_between_refuses_bad_input():
    c = ak.curves.linear([0, 1], [0, 1])
    with pytest.raises(ChannelError, match="end: expected a time after start = 1"):
        ease_between(c, 1.0, 1.0)
    with pytest.raises(ChannelError, match=r"kind \(power\): expected a number >= 1"):
        ease_between(c, 0.0, 1.0, kind=0.5)
    with pytest.raises(ak.errors.UnknownNameError, match="easing kind: expected one of"):
        ease_between(c, 0.0, 1.0, kind="wobble")
    with pytest.raises(ChannelError, match="mode: expected one of in, out, in_out; found 'slow'"):
        ease_between(c, 0.0, 1.0, "slow")


def test_retiming_an_fcurve_keeps_its_keys():
    keys = [
        ak.curves.Key(0.0, 0.0),
        ak.curves.Key(0.5, 2.0, interpolation="linear"),
        ak.curves.Key(1.0, 1.0, interpolation="constant"),
        ak.curves.Key(2.0, 3.0),
    ]
    fc = ak.curves.fcurve(keys)
    new_times = np.array([0.0, 1.0, 1.25, 3.0])
    halves = timing_chart(3, "halves", "out")
    retimed = retime_keys(fc, fc.times, new_times, [halves, None, None])
    np.testing.assert_allclose(retimed.sample(new_times), [0.0, 2.0, 1.0, 3.0], atol=1e-12)
    # the first interval is a Bezier: the drawings show it at the chart's fractions
    drawings = np.arange(1, 4) / 4
    np.testing.assert_allclose(retimed.sample(drawings), fc(0.5 * halves), rtol=1e-13)
