"""Principles of animation as modifiers: squash and stretch, anticipation, follow-through."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import animkit as ak
from animkit.channels import (
    ChannelError,
    anticipation,
    bouncing_ball,
    expression,
    follow_through,
    squash_stretch,
)
from tests.fd import central_difference


def fd_derivative(channel, t, order, h=1e-5):
    """``derivative(t, order)`` by central differences of ``derivative(t, order - 1)``."""
    return central_difference(lambda x: channel.derivative(x[..., 0], order - 1), t[:, None], h=h)[
        ..., 0
    ]


UP = np.array([0.0, 1.0, 0.0])


def check_volume(stretch, t):
    m = stretch.sample(t)
    assert m.shape == (*np.shape(t), 3, 3)
    np.testing.assert_allclose(np.linalg.det(m), 1.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.prod(stretch.scales(t), axis=-1), 1.0, rtol=0, atol=1e-14)
    # symmetric, with the scales as eigenvalues (NumPy's eigh as the reference)
    np.testing.assert_allclose(m, np.swapaxes(m, -1, -2), atol=1e-15)
    eig = np.linalg.eigh(m)[0]
    np.testing.assert_allclose(eig, np.sort(stretch.scales(t), axis=-1), rtol=1e-12)
    return m


# ----------------------------------------------------------------- squash, stretch
@given(
    seed=st.integers(0, 2**32 - 1),
    strength=st.floats(0.0, 2.0),
    reference=st.floats(0.1, 10.0),
)
def test_squash_stretch_preserves_volume_at_every_frame(seed, strength, reference):
    rng = np.random.default_rng(seed)
    keys = rng.normal(size=(6, 3)) * 2.0
    keys[:, 1] = np.abs(keys[:, 1])  # above the ground, touching it now and then
    keys[::2, 1] = 0.0
    motion = ak.curves.catmull_rom(np.arange(6.0) * 0.4, keys)
    s = squash_stretch(motion, strength=strength, reference_speed=reference, contact=0.2)
    check_volume(s, ak.channels.frame_times(0, 60, 24))


def test_a_motion_whose_speed_overflows_is_refused_by_name():
    """A velocity of 1e200 per axis has a norm that overflows: one located ChannelError,
    not a numpy overflow warning and an infinite stretch."""
    motion = ak.curves.linear([0.0, 1.0], [[0.0, 0.0, 0.0], [1e200, 1e200, 0.0]])
    s = squash_stretch(motion, strength=0.6, reference_speed=4.0)
    with pytest.raises(ChannelError, match=r"speed overflows at t = 0\.5 s"):
        s.sample(np.array([0.5]))
    finite = squash_stretch(ak.curves.linear([0.0, 1.0], [[0, 0, 0], [1e150, 0, 0]]))
    assert np.isfinite(finite.sample(np.array([0.5]))).all()


def test_stretch_along_a_straight_line_matches_the_closed_form():
    v = np.array([3.0, 0.0, 4.0])  # speed 5, horizontal: no contact
    motion = ak.curves.linear([0.0, 10.0], [[0.0, 2.0, 0.0], (10.0 * v + [0.0, 2.0, 0.0]).tolist()])
    s = squash_stretch(motion, strength=0.6, reference_speed=4.0)
    t = np.linspace(0.5, 9.5, 7)
    along = math.exp(0.6 * math.tanh(5.0 / 4.0))
    np.testing.assert_allclose(
        s.scales(t), np.tile([along, along**-0.5, along**-0.5], (7, 1)), rtol=1e-13
    )
    np.testing.assert_allclose(s.axis(t), np.tile(v / 5.0, (7, 1)), atol=1e-15)
    # the matrix stretches the direction of motion and shrinks the others
    m = check_volume(s, t)
    np.testing.assert_allclose(m @ (v / 5.0), np.tile(along * v / 5.0, (7, 1)), rtol=1e-13)


def test_stretch_grows_with_speed():
    # a height channel accelerating upwards, far above the ground: z = t**3
    s = squash_stretch(
        expression("t**3"),
        up=(0.0, 0.0, 1.0),
        ground=-100.0,
        strength=0.5,
        reference_speed=3.0,
    )
    t = np.linspace(0.1, 1.5, 15)
    along = s.scales(t)[:, 0]
    assert np.all(np.diff(along) > 0)
    np.testing.assert_allclose(along, np.exp(0.5 * np.tanh(3 * t**2 / 3.0)), rtol=1e-13)


def test_squash_at_contact_and_stretch_in_flight():
    omega, theta0, k = 6.0, 0.3, 0.4
    height = bouncing_ball(omega, theta0, k)
    s = squash_stretch(height, strength=0.6, reference_speed=3.0, contact=0.05)
    n = np.arange(1, 5)
    contacts = (n * math.pi - theta0) / omega
    along = s.scales(contacts)[:, 0]
    assert np.all(along < 0.75)  # squashed...
    np.testing.assert_allclose(s.axis(contacts), np.tile(UP, (4, 1)), atol=1e-12)  # ...vertically
    # the squash is the stronger the harder the impact
    impact = omega * np.exp(-k * contacts)
    np.testing.assert_allclose(along, np.exp(-0.6 * np.tanh(impact / 3.0)), rtol=1e-3)
    assert np.all(np.diff(along) > 0)
    # halfway down each fall: stretched along the (vertical) motion
    falling = contacts - 0.25 * math.pi / omega
    assert np.all(s.scales(falling)[:, 0] > 1.1)
    # at the top of each arch only the decay moves the ball: v = -k y, a slight stretch
    tops = ((n - 0.5) * math.pi - theta0) / omega
    speed = k * np.exp(-k * tops)
    np.testing.assert_allclose(s.scales(tops)[:, 0], np.exp(0.6 * np.tanh(speed / 3.0)), rtol=1e-12)
    check_volume(s, ak.channels.frame_times(0, 72, 24))


def test_resting_on_the_ground_is_not_squashed():
    s = squash_stretch(expression("0 * t"), strength=1.0, contact=0.1)
    np.testing.assert_allclose(
        s.sample(np.linspace(0, 1, 5)), np.tile(np.eye(3), (5, 1, 1)), atol=1e-15
    )


def test_zero_strength_is_the_identity():
    motion = ak.curves.catmull_rom([0, 1, 2], [[0, 1, 0], [2, 0, 1], [3, 2, 2]])
    s = squash_stretch(motion, strength=0.0)
    np.testing.assert_array_equal(s.sample(np.linspace(0, 2, 9)), np.tile(np.eye(3), (9, 1, 1)))


def test_squash_stretch_without_a_derivative_uses_differences():
    class Plain:
        shape = (3,)

        def sample(self, t):
            t = np.asarray(t)
            return np.stack([2.0 * t, 1.0 + 0 * t, 0 * t], axis=-1)

    s = squash_stretch(Plain(), strength=0.5, reference_speed=2.0)
    np.testing.assert_allclose(
        s.scales(np.array([0.3, 0.7]))[:, 0], math.exp(0.5 * math.tanh(1.0)), rtol=1e-9
    )


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"strength": -1.0}, "strength: expected a number >= 0"),
        ({"reference_speed": 0.0}, "reference_speed: expected a positive number"),
        ({"up": (0, 0, 0)}, r"up: expected a non-zero finite vector \(3,\)"),
        ({"up": (0, 1)}, r"up: expected a non-zero finite vector \(3,\)"),
        ({"contact": float("nan")}, "contact: expected a finite number"),
    ],
)
def test_squash_stretch_refuses_bad_input(kwargs, message):
    with pytest.raises(ChannelError, match=message):
        squash_stretch(expression("t"), **kwargs)
    with pytest.raises(ChannelError, match=r"motion: expected a position channel \(3,\)"):
        squash_stretch(ak.curves.linear([0, 1], [[0, 0], [1, 1]]))


# -------------------------------------------------------------------- anticipation
def action_curve():
    """Rest at 0 until t = 1, then move to 1 by t = 2 (a smooth Hermite key pair)."""
    return ak.curves.hermite([0.0, 1.0, 2.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0])


def test_anticipation_moves_against_the_action_first():
    base = action_curve()
    a = anticipation(base, 1.0, 2.0, amount=0.2, duration=0.4)
    wind_up = np.linspace(0.6, 1.0, 21)[1:]
    v = a.sample(wind_up)
    assert np.all(v < 0)  # opposite to the action (which goes up)
    assert np.all(np.diff(v) < 0)
    np.testing.assert_allclose(a.sample(np.array([1.0])), [-0.2], rtol=1e-14)  # the wound-up pose
    # the action's end value is kept, and nothing changes outside the wind-up and action
    t_out = np.array([-1.0, 0.0, 0.6, 2.0, 2.5, 5.0])
    np.testing.assert_allclose(a.sample(t_out), base(t_out), atol=1e-15)
    # the wind-up reverses at `start` with zero velocity, then the action overtakes
    np.testing.assert_allclose(a.derivative(np.array([1.0])), [0.0], atol=1e-12)
    assert a.sample(np.array([1.8]))[0] > 0.5


def test_anticipation_of_a_vector_action_moves_along_minus_the_action():
    base = ak.curves.linear([0.0, 1.0, 3.0], [[1, 1, 1], [1, 1, 1], [3, 0, 1]])
    a = anticipation(base, 1.0, 3.0, amount=0.5, duration=0.5)
    d = np.array([2.0, -1.0, 0.0])
    offset = a.sample(np.array([0.75, 1.0])) - base(np.array([0.75, 1.0]))
    np.testing.assert_allclose(offset[1], -0.5 * d, rtol=1e-14)
    np.testing.assert_allclose(np.cross(offset[0], d), 0.0, atol=1e-15)
    assert offset[0] @ d < 0
    np.testing.assert_allclose(a.sample(np.array([3.0])), [[3.0, 0.0, 1.0]], atol=1e-15)


def test_anticipation_derivatives():
    base = ak.curves.cubic_spline([0.0, 1.0, 2.0, 3.0], [0.0, 0.3, 1.5, 1.0])
    a = anticipation(base, 1.0, 2.0, amount=0.3, duration=0.5)
    t = np.linspace(0.3, 2.7, 25) + 1e-3
    for order in (1, 2):
        fd = fd_derivative(a, t, order)
        np.testing.assert_allclose(a.derivative(t, order), fd, rtol=1e-6, atol=1e-5)


# ------------------------------------------------------------------ follow-through
def test_overshoot_goes_past_the_key_and_settles_back():
    base = ak.curves.linear([0.0, 1.0], [0.0, 2.0])
    f = follow_through(base, 0.0, 1.0, amount=0.1, duration=0.6, bounces=2, damping=0.4)
    swing_times = 1.0 + np.array([0.2, 0.4])
    np.testing.assert_allclose(f.sample(swing_times), [2.0 + 0.2, 2.0 - 0.08], rtol=1e-14)
    after = np.linspace(1.0, 1.1, 11)[1:]
    assert np.all(f.sample(after) > 2.0)  # carried past the key, in the action's direction
    # settled: exactly the key value from end + duration on, at rest
    late = np.array([1.6, 1.7, 3.0, 10.0])
    np.testing.assert_allclose(f.sample(late), 2.0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(f.derivative(late), 0.0, atol=1e-13)
    # the swings shrink: each extreme smaller than the one before
    t = np.linspace(1.0, 1.6, 601)
    dev = f.sample(t) - 2.0
    assert dev.max() == pytest.approx(0.2, rel=1e-6)
    assert -dev.min() == pytest.approx(0.08, rel=1e-6)
    # before the end of the action nothing changes
    t_before = np.linspace(0.0, 1.0, 11)
    np.testing.assert_allclose(f.sample(t_before), base(t_before), atol=1e-15)


def test_follow_through_carries_the_arrival_velocity():
    # arriving at 2 units/s, the offset leaves the key at the velocity the key takes away
    base = ak.curves.linear([0.0, 1.0], [0.0, 2.0])
    f = follow_through(base, 0.0, 1.0, amount=0.2, duration=1.0, bounces=1)
    v = f.derivative(np.array([1.0 + 1e-9]))
    np.testing.assert_allclose(v, [min(2.0, 3 * 0.4 / 0.5)], rtol=1e-5)


def test_follow_through_derivatives_and_vectors():
    base = ak.curves.cubic_spline([0.0, 1.0, 2.0], [[0, 0], [1, 2], [2, 1]])
    f = follow_through(base, 1.0, 2.0, amount=0.2, duration=0.8, bounces=3)
    t = np.linspace(1.01, 2.99, 23) + 1e-3  # not on the keys, where the slope jumps
    fd = central_difference(lambda x: f.sample(x[..., 0]), t[:, None], h=1e-6)[..., 0]
    np.testing.assert_allclose(f.derivative(t), fd, rtol=1e-6, atol=1e-5)
    # the first swing is along the action's change D = (1, -1)
    first = f.sample(np.array([2.2])) - base(np.array([2.2]))
    np.testing.assert_allclose(first, [[0.2, -0.2]], rtol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"amount": -0.1}, "amount: expected a number >= 0"),
        ({"duration": 0.0}, "duration: expected a positive number"),
        ({"bounces": 0}, "bounces: expected a whole number >= 1"),
        ({"damping": 1.0}, r"damping: expected a number in \[0, 1\)"),
    ],
)
def test_follow_through_refuses_bad_input(kwargs, message):
    with pytest.raises(ChannelError, match=message):
        follow_through(action_curve(), 1.0, 2.0, **kwargs)
    with pytest.raises(ChannelError, match="end: expected a time after start = 2"):
        anticipation(action_curve(), 2.0, 1.0)
