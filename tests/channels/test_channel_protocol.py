"""The channel protocol: every kind of channel samples t of any shape the same way."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

import animkit as ak
from animkit.channels import (
    Channel,
    ChannelError,
    Component,
    Constant,
    CurveChannel,
    Differentiable,
    as_channel,
    channel_shape,
    frame_times,
)

ch = ak.channels


def every_channel():
    """(name, channel, value shape) for one channel of each kind."""
    spline = ak.curves.cubic_spline([0.0, 1.0, 2.0], [[0, 0, 0], [1, 2, 0], [0, 1, 1]])
    height = ch.bouncing_ball(6.0, 0.3, 0.8)
    quats = ak.curves.slerp([0.0, 2.0], [[1, 0, 0, 0], [0, 0, 1, 0]])
    return [
        ("curve", as_channel(spline), (3,)),
        ("quaternion curve", as_channel(quats), (4,)),
        ("constant", as_channel([1.0, 2.0]), (2,)),
        ("component", Component(spline, 1), ()),
        ("expression", height, ()),
        ("clock hand", ch.clock().minute, ()),
        ("retimed", ch.retime_keys(spline, [0, 1, 2], [0, 2, 3]), (3,)),
        ("eased", ch.ease_between(height, 0.2, 0.8), ()),
        ("held", ch.hold(spline, 0.5, 0.25), (3,)),
        ("anticipation", ch.anticipation(spline, 1.0, 2.0), (3,)),
        ("follow-through", ch.follow_through(height, 0.0, 0.5), ()),
        ("squash and stretch", ch.squash_stretch(height), (3, 3)),
    ]


@pytest.mark.parametrize(
    ("name", "channel", "shape"), every_channel(), ids=lambda x: x if isinstance(x, str) else ""
)
@pytest.mark.parametrize("tshape", [(), (1,), (7,), (2, 3), (2, 1, 4)])
def test_every_channel_samples_any_time_shape(name, channel, shape, tshape):
    assert isinstance(channel, Channel)
    assert channel_shape(channel) == shape
    t = np.linspace(0.05, 1.95, int(np.prod(tshape))).reshape(tshape)
    out = channel.sample(t)
    assert out.shape == tshape + shape
    assert out.dtype == np.float64
    # one evaluation for a batch equals the evaluations one by one
    flat = channel.sample(t.reshape(-1))
    singles = np.stack([channel.sample(x) for x in t.reshape(-1)]) if t.size else flat
    np.testing.assert_allclose(flat, singles, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(out.reshape(flat.shape), flat, rtol=0, atol=0)


def test_curves_become_channels_with_their_derivatives():
    times = np.array([0.0, 0.3, 1.0, 1.6])
    values = np.array([0.0, 1.0, -1.0, 0.5])
    curve = ak.curves.cubic_spline(times, values)
    assert as_channel(curve) is curve  # a Curve is a channel (Curve.sample)
    c = CurveChannel(curve)
    assert isinstance(c, Differentiable) and isinstance(curve, Differentiable)
    assert channel_shape(curve) == channel_shape(c) == ()
    ref = CubicSpline(times, values, bc_type="natural")
    t = np.linspace(0, 1.6, 33)
    for order in (0, 1, 2):
        np.testing.assert_allclose(c.derivative(t, order), ref(t, order), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(c(t), ref(t), rtol=1e-12)
    np.testing.assert_array_equal(curve.sample(t), c.sample(t))
    # a channel is passed through unchanged
    assert as_channel(c) is c


def test_plain_callables_are_channels():
    c = as_channel(lambda t: np.sin(np.asarray(t)))
    assert channel_shape(c) == ()
    np.testing.assert_allclose(c.sample(np.array([0.5])), np.sin([0.5]))
    with pytest.raises(ChannelError, match="offers no time derivative"):
        c.derivative(np.array([0.5]))


def test_constants_and_components():
    k = Constant([1.0, 2.0, 3.0])
    t = np.zeros((2, 2))
    assert k.sample(t).shape == (2, 2, 3)
    np.testing.assert_array_equal(k.derivative(t), np.zeros((2, 2, 3)))
    np.testing.assert_array_equal(Component(k, -1).sample(t), np.full((2, 2), 3.0))
    with pytest.raises(ChannelError, match="component index 3 out of range"):
        Component(k, 3)
    with pytest.raises(ChannelError, match=r"expected a vector channel \(shape \(D,\)\)"):
        Component(Constant(1.0), 0)


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("sin(t)", r"found the string 'sin\(t\)' \(use animkit\.channels\.expression\(\)"),
        (object(), "expected a channel .* found object"),
        ([1.0, float("nan")], r"weight\[1\]: expected a finite number"),
        (True, "expected a number, found True"),
    ],
)
def test_as_channel_refuses_what_is_not_a_channel(value, message):
    with pytest.raises(ChannelError, match=message):
        as_channel(value, "weight")


def test_frame_times():
    np.testing.assert_array_equal(frame_times(0, 48, 24), np.arange(49) / 24)
    np.testing.assert_array_equal(frame_times(-2, 2, 2.5), np.arange(-2, 3) / 2.5)
    with pytest.raises(ChannelError, match="first: expected an integer frame"):
        frame_times(0.5, 3, 24)  # type: ignore[arg-type]
