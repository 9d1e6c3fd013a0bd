"""Quaternion orientation curves (slerp, squad) against SciPy, numpy-quaternion and finite
differences (tests/fd.py)."""

from __future__ import annotations

import numpy as np
import pytest
from fd import central_difference
from hypothesis import given
from hypothesis import strategies as st
from scipy.interpolate import CubicHermiteSpline
from scipy.spatial.transform import Rotation, Slerp

import animkit.rotations as rot
from animkit.curves.quaternion import QuaternionCurve, slerp, squad
from animkit.errors import CurveError

MODES = ("constant", "linear", "cycle", "cycle_offset", "mirror")
FACTORIES = {"slerp": slerp, "squad": squad}


def same_rotation(a: np.ndarray, b: np.ndarray, atol: float) -> None:
    d = np.minimum(np.abs(a - b).max(axis=-1), np.abs(a + b).max(axis=-1))
    assert d.max() <= atol, d.max()


def random_keys(rng: np.random.Generator, k: int, spread: float = 1.0):
    times = np.cumsum(rng.uniform(0.2, 1.5, k)) - 1.0
    quats = rot.quat_from_rotvec(spread * rng.normal(size=(k, 3)))
    return times, quats * rng.choice([-1.0, 1.0], size=(k, 1)) * rng.uniform(0.5, 3, (k, 1))


def fd_angular_velocity(c: QuaternionCurve, t: np.ndarray) -> np.ndarray:
    """World angular velocity from values only: d/dx log(q(t + x) q(t)*) at x = 0."""

    def turn(x: np.ndarray) -> np.ndarray:
        return rot.rotvec_from_quat(rot.quat_multiply(c(t + x[:, 0]), rot.quat_conjugate(c(t))))

    return central_difference(turn, np.zeros((t.size, 1)))[..., 0]


def fd_angular_acceleration(c: QuaternionCurve, t: np.ndarray) -> np.ndarray:
    return central_difference(lambda x: c.derivative(x[:, 0], 1), t[:, None])[..., 0]


def away_from(t: np.ndarray, knots: np.ndarray, gap: float = 1e-4) -> np.ndarray:
    return t[np.abs(t[:, None] - knots[None, :]).min(axis=1) > gap]


# ------------------------------------------------------------------------- slerp
def test_slerp_matches_scipy(rng):
    for _ in range(5):
        times, quats = random_keys(rng, 9, spread=1.5)
        c = slerp(times, quats)
        t = np.concatenate([rng.uniform(times[0], times[-1], 500), times])
        ref = Slerp(times, Rotation.from_quat(quats, scalar_first=True))(t)
        same_rotation(c(t), ref.as_quat(scalar_first=True), atol=1e-12)


def test_slerp_constant_rate_and_fd(rng):
    times, quats = random_keys(rng, 6, spread=1.2)
    c = slerp(times, quats)
    keys = Rotation.from_quat(quats, scalar_first=True)
    # inside segment k the world angular velocity is the chord's rotation vector / dt
    chord = (keys[1:] * keys[:-1].inv()).as_rotvec() / np.diff(times)[:, None]
    for k in range(len(times) - 1):
        t = np.linspace(times[k], times[k + 1], 9)[:-1]
        np.testing.assert_allclose(c.derivative(t), np.broadcast_to(chord[k], (8, 3)), atol=1e-13)
        np.testing.assert_allclose(c.derivative(t, 2), 0.0, atol=0)
        # equal angles in equal times
        d = rot.angular_distance(c(t[:-1]), c(t[1:]))
        np.testing.assert_allclose(d, d[0], atol=1e-13)
    t = away_from(rng.uniform(times[0], times[-1], 200), times)
    np.testing.assert_allclose(c.derivative(t), fd_angular_velocity(c, t), atol=1e-8)


# ------------------------------------------------------------------------- squad
def test_squad_uniform_matches_numpy_quaternion(rng):
    import quaternion  # numpy-quaternion, the independent squad reference (test dependency)

    times = 0.25 + 0.5 * np.arange(7)
    quats = rot.quat_from_rotvec(0.35 * rng.normal(size=(7, 3)))
    c = squad(times, quats)
    # numpy-quaternion takes the shorter arc between the inner control points as well,
    # and jumps inside a segment where that arc passes a quarter turn: stay clear of it.
    after, before = rot.squad_controls(c.values, times)
    assert np.einsum("ki,ki->k", after[:-1], before[1:]).min() > 0.2
    t = np.linspace(times[0], times[-1] - 1e-12, 301)
    ref = quaternion.squad(quaternion.as_quat_array(c.values), times, t)
    np.testing.assert_allclose(c(t), quaternion.as_float_array(ref), atol=1e-12)


def test_squad_about_one_axis_is_a_catmull_rom_hermite_spline(rng):
    """About a fixed axis squad reduces to the cubic Hermite spline of the angle with
    tangents (a[k+1] - a[k-1]) / (t[k+1] - t[k-1]) and chord tangents at the ends;
    SciPy's CubicHermiteSpline checks values, angular velocity and acceleration with
    non-uniform times."""
    times = np.cumsum(rng.uniform(0.1, 2.0, 9))
    angles = np.cumsum(rng.uniform(-2.5, 2.5, 9))
    axis = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    chords = np.diff(angles) / np.diff(times)
    tangents = np.concatenate(
        [chords[:1], (angles[2:] - angles[:-2]) / (times[2:] - times[:-2]), chords[-1:]]
    )
    ref = CubicHermiteSpline(times, angles, tangents)
    c = squad(times, rot.quat_from_axis_angle(axis, angles))
    t = np.linspace(times[0], times[-1], 700)
    same_rotation(c(t), rot.quat_from_axis_angle(axis, ref(t)), atol=1e-14)
    np.testing.assert_allclose(c.derivative(t, 1), ref(t, 1)[:, None] * axis, atol=1e-13)
    np.testing.assert_allclose(c.derivative(t, 2), ref(t, 2)[:, None] * axis, atol=1e-11)


@pytest.mark.parametrize("spread", [1e-3, 0.3, 1.5])
def test_squad_derivatives_match_finite_differences(rng, spread):
    times, quats = random_keys(rng, 8, spread=spread)
    c = squad(times, quats)
    t = away_from(rng.uniform(times[0], times[-1], 300), times)
    scale = 1.0 + np.abs(c.derivative(t)).max()
    np.testing.assert_allclose(c.derivative(t, 1), fd_angular_velocity(c, t), atol=1e-8 * scale)
    np.testing.assert_allclose(
        c.derivative(t, 2), fd_angular_acceleration(c, t), atol=1e-7 * scale**2
    )


def test_squad_collinear_keys_near_identity_branch(rng):
    """Keys on one great circle with uneven timing: the inner slerp is nearly the
    identity, which takes the series branches of the closed forms."""
    axis = np.array([0.0, 0.6, 0.8])
    angles = np.array([0.0, 0.3, 0.3 + 1e-7, 1.0, 2.0])
    times = np.array([0.0, 0.1, 1.0, 1.3, 3.0])
    c = squad(times, rot.quat_from_axis_angle(axis, angles))
    t = away_from(np.linspace(0, 3, 400), times)
    np.testing.assert_allclose(c.derivative(t, 1), fd_angular_velocity(c, t), atol=1e-8)
    np.testing.assert_allclose(c.derivative(t, 2), fd_angular_acceleration(c, t), atol=1e-6)
    np.testing.assert_allclose(np.cross(c.derivative(t, 2), axis), 0.0, atol=1e-12)


def test_squad_is_c1_at_keys(rng):
    times, quats = random_keys(rng, 7, spread=1.0)
    c = squad(times, quats)
    inner = times[1:-1]
    # numerically, from values only: one-sided differences agree across each key
    h = 1e-6
    left = rot.rotvec_from_quat(rot.quat_multiply(c(inner), rot.quat_conjugate(c(inner - h)))) / h
    right = rot.rotvec_from_quat(rot.quat_multiply(c(inner + h), rot.quat_conjugate(c(inner)))) / h
    np.testing.assert_allclose(left, right, atol=1e-4)
    # and the analytic angular velocity has no jump
    eps = 1e-10
    np.testing.assert_allclose(c.derivative(inner - eps), c.derivative(inner + eps), atol=1e-7)
    np.testing.assert_allclose(c.derivative(inner), c.derivative(inner + eps), atol=1e-7)
    # while slerp through the same keys does jump
    s = slerp(times, quats)
    assert np.abs(s.derivative(inner - eps) - s.derivative(inner + eps)).max() > 1e-2


def test_squad_two_keys_is_slerp(rng):
    times, quats = random_keys(rng, 2)
    t = np.linspace(times[0] - 1, times[1] + 1, 50)
    np.testing.assert_allclose(squad(times, quats)(t), slerp(times, quats)(t), atol=1e-15)
    np.testing.assert_allclose(
        squad(times, quats).derivative(t), slerp(times, quats).derivative(t), atol=1e-13
    )


def test_squad_large_turns_stay_continuous(rng):
    """Keys up to ~170 degrees apart: the curve has no jump inside a segment."""
    times, quats = random_keys(rng, 10, spread=2.0)
    c = squad(times, quats)
    t = np.linspace(times[0], times[-1], 20001)
    step = rot.angular_distance(c(t[:-1]), c(t[1:]))
    speed = np.linalg.norm(c.derivative(t), axis=-1)
    assert step.max() <= 1.01 * speed.max() * (t[1] - t[0])


# ------------------------------------------------------------------- both kinds
@pytest.mark.parametrize("kind", ["slerp", "squad"])
def test_passes_through_keys(rng, kind):
    times, quats = random_keys(rng, 8, spread=1.5)
    c = FACTORIES[kind](times, quats)
    same_rotation(c(times), rot.quat_normalize(quats), atol=1e-15)
    np.testing.assert_allclose(np.abs(np.einsum("ki,ki->k", c(times), c.values)), 1.0, atol=1e-15)


@pytest.mark.parametrize("kind", ["slerp", "squad"])
@given(flips=st.lists(st.booleans(), min_size=6, max_size=6), seed=st.integers(0, 2**32 - 1))
def test_sign_flips_give_the_same_curve(kind, flips, seed):
    rng = np.random.default_rng(seed)
    times, quats = random_keys(rng, 6, spread=1.5)
    flipped = np.where(np.array(flips)[:, None], -quats, quats)
    t = np.linspace(times[0] - 2, times[-1] + 2, 64)
    a = FACTORIES[kind](times, quats, extrapolation="linear")
    b = FACTORIES[kind](times, flipped, extrapolation="linear")
    np.testing.assert_array_equal(a(t), b(t))
    np.testing.assert_array_equal(a.derivative(t, 2), b.derivative(t, 2))


@pytest.mark.parametrize("kind", ["slerp", "squad"])
@given(
    seed=st.integers(0, 2**32 - 1),
    mode=st.sampled_from(MODES),
    t=st.lists(st.floats(-50, 50, allow_nan=False), min_size=1, max_size=20),
)
def test_unit_length_everywhere(kind, seed, mode, t):
    rng = np.random.default_rng(seed)
    times, quats = random_keys(rng, 5, spread=2.0)
    q = FACTORIES[kind](times, quats, extrapolation=mode)(np.array(t))
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-14)


@pytest.mark.parametrize("kind", ["slerp", "squad"])
def test_shapes_follow_t(rng, kind):
    times, quats = random_keys(rng, 4)
    c = FACTORIES[kind](times, quats)
    assert c(0.3).shape == (4,)
    assert c(np.zeros((2, 3))).shape == (2, 3, 4)
    assert c.derivative(np.zeros((2, 3))).shape == (2, 3, 3)
    assert c.derivative(np.zeros(5), 2).shape == (5, 3)
    assert c.angular_velocity(np.zeros((0,)), frame="body").shape == (0, 3)
    t = rng.uniform(times[0], times[-1], (3, 4))
    flat = c(t.ravel()).reshape(3, 4, 4)
    np.testing.assert_array_equal(c(t), flat)
    np.testing.assert_array_equal(c(t[1, 2]), flat[1, 2])


@pytest.mark.parametrize("kind", ["slerp", "squad"])
def test_body_frame(rng, kind):
    times, quats = random_keys(rng, 5)
    c = FACTORIES[kind](times, quats)
    t = away_from(rng.uniform(times[0], times[-1], 100), times)
    q = c(t)
    body = c.angular_velocity(t, frame="body")
    # dq/dt = 0.5 q (0, omega_body): check with values only
    fd_body = rot.quat_rotate(rot.quat_conjugate(q), fd_angular_velocity(c, t))
    np.testing.assert_allclose(body, fd_body, atol=1e-8)
    np.testing.assert_allclose(c.angular_velocity(t, "world"), c.derivative(t), atol=0)
    acc_body = c.angular_acceleration(t, frame="body")
    fd_acc = central_difference(lambda x: c.angular_velocity(x[:, 0], frame="body"), t[:, None])[
        ..., 0
    ]
    np.testing.assert_allclose(acc_body, fd_acc, atol=1e-6)


# ----------------------------------------------------------------- extrapolation
@pytest.mark.parametrize("kind", ["slerp", "squad"])
@pytest.mark.parametrize("mode", MODES)
def test_extrapolation_derivatives_match_fd(rng, kind, mode):
    times, quats = random_keys(rng, 5)
    c = FACTORIES[kind](times, quats, extrapolation=mode)
    period = times[-1] - times[0]
    knots = np.concatenate([times + n * period for n in range(-6, 7)])
    t = away_from(rng.uniform(times[0] - 3 * period, times[-1] + 3 * period, 300), knots)
    np.testing.assert_allclose(c.derivative(t), fd_angular_velocity(c, t), atol=1e-7)
    np.testing.assert_allclose(c.derivative(t, 2), fd_angular_acceleration(c, t), atol=1e-5)


@pytest.mark.parametrize("kind", ["slerp", "squad"])
def test_extrapolation_modes(rng, kind):
    times, quats = random_keys(rng, 5)
    make = FACTORIES[kind]
    period = times[-1] - times[0]
    x = rng.uniform(0, period, 40)
    q_first, q_last = rot.quat_normalize(quats[0]), rot.quat_normalize(quats[-1])
    const = make(times, quats)
    same_rotation(const(times[-1] + x), np.broadcast_to(q_last, (40, 4)), 1e-15)
    same_rotation(const(times[0] - x), np.broadcast_to(q_first, (40, 4)), 1e-15)
    np.testing.assert_array_equal(const.derivative(times[-1] + x), 0.0)

    lin = make(times, quats, extrapolation="linear")
    w_end = lin.derivative(times[-1])
    expected = Rotation.from_rotvec(x[:, None] * w_end) * Rotation.from_quat(
        q_last, scalar_first=True
    )
    same_rotation(lin(times[-1] + x), expected.as_quat(scalar_first=True), 1e-13)
    np.testing.assert_allclose(lin.derivative(times[-1] + x), np.broadcast_to(w_end, (40, 3)))
    np.testing.assert_array_equal(lin.derivative(times[0] - x, 2), 0.0)

    cyc = make(times, quats, extrapolation="cycle")
    u = times[0] + x
    np.testing.assert_allclose(cyc(u + 3 * period), cyc(u), atol=1e-13)
    np.testing.assert_allclose(cyc.derivative(u - 2 * period), cyc.derivative(u), atol=1e-10)

    mir = make(times, quats, extrapolation="mirror")
    np.testing.assert_allclose(mir(times[-1] + x), mir(times[-1] - x), atol=1e-13)
    np.testing.assert_allclose(mir(times[0] - x), mir(times[0] + x), atol=1e-13)
    np.testing.assert_allclose(mir(u + 2 * period), mir(u), atol=1e-13)
    np.testing.assert_allclose(
        mir.derivative(times[-1] + x), -mir.derivative(times[-1] - x), atol=1e-10
    )

    off = make(times, quats, extrapolation="cycle_offset")
    turn = (
        Rotation.from_quat(q_last, scalar_first=True)
        * Rotation.from_quat(q_first, scalar_first=True).inv()
    )
    for n in (-2, -1, 1, 3):
        d = Rotation.from_rotvec(n * turn.as_rotvec())
        ref = d * Rotation.from_quat(off(u), scalar_first=True)
        same_rotation(off(u + n * period), ref.as_quat(scalar_first=True), 1e-12)
        np.testing.assert_allclose(
            off.derivative(u + n * period), d.apply(off.derivative(u)), atol=1e-10
        )
    # continuous at the joins
    for join in (times[0], times[-1], times[-1] + period):
        same_rotation(off(join - 1e-12), off(join + 1e-12), 1e-10)


def test_mixed_extrapolation_pair(rng):
    times, quats = random_keys(rng, 4)
    c = squad(times, quats, extrapolation=("constant", "linear"))
    assert c.extrapolation == ("constant", "linear")
    np.testing.assert_array_equal(c.derivative(times[0] - 1.0), 0.0)
    np.testing.assert_allclose(c.derivative(times[-1] + 1.0), c.derivative(times[-1]), atol=1e-15)


def test_single_key_is_constant():
    q = [0.0, 0.0, 0.0, -2.0]
    for make in (slerp, squad):
        c = make([1.0], [q], extrapolation="linear")
        t = np.array([-3.0, 1.0, 5.0])
        np.testing.assert_array_equal(c(t), np.tile([0.0, 0.0, 0.0, 1.0], (3, 1)))
        np.testing.assert_array_equal(c.derivative(t), 0.0)


# ------------------------------------------------------------------ other methods
def test_overshoot_is_refused(rng):
    times, quats = random_keys(rng, 4)
    with pytest.raises(CurveError, match=r"overshoot: not meaningful for a squad rotation curve"):
        squad(times, quats).overshoot()


def test_values_and_repr(rng):
    times, quats = random_keys(rng, 3)
    c = slerp(times, quats)
    assert c.kind == "slerp"
    assert c.values.shape == (3, 4)
    assert c.values[0, 0] >= 0
    np.testing.assert_allclose(np.linalg.norm(c.values, axis=1), 1.0, atol=1e-15)
    assert np.all(np.einsum("ki,ki->k", c.values[1:], c.values[:-1]) >= 0)
    assert repr(c).startswith("QuaternionCurve(keys=3, dim=4")


# --------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    ("times", "quats", "pattern"),
    [
        (
            [0, 1, 2],
            np.ones((3, 3)),
            r"quaternions: expected shape \(3, 4\), one \(w, x, y, z\) per key time, "
            r"found shape \(3, 3\)",
        ),
        ([0, 1, 2], np.ones((2, 4)), r"quaternions: expected shape \(3, 4\).*found shape \(2, 4\)"),
        ([0, 1, 2], np.ones(4), r"quaternions: expected shape \(3, 4\).*found shape \(4,\)"),
        (
            [0, 2, 1],
            np.ones((3, 4)),
            r"times\[2\] = 1 is out of order: times must be strictly increasing",
        ),
        ([0, 1, 1], np.ones((3, 4)), r"times\[2\] = 1 is repeated"),
        ([[0, 1, 2]], np.ones((3, 4)), r"times: expected shape \(K,\), found shape \(1, 3\)"),
        ([], np.ones((0, 4)), r"times: a slerp curve needs at least 1 key, found 0"),
        (
            [0, 1, 2],
            [[1, 0, 0, 0], [0, 0, 0, 0], [1, 0, 0, 0]],
            r"quaternions\[1\]: expected a non-zero quaternion \(w, x, y, z\), "
            r"found \[0.0, 0.0, 0.0, 0.0\]",
        ),
        (
            [0, 1, 2],
            [[1, 0, 0, 0], [1, 0, 0, 0], [1, 0, np.nan, 0]],
            r"quaternions\[2\]\[2\]: expected a finite number, found nan",
        ),
        ([0, np.nan, 2], np.ones((3, 4)), r"times\[1\]: expected a finite number, found nan"),
        (
            [0, 1, 2],
            [[1, 0, 0, 0], [1, 0], [1, 0, 0, 0]],
            r"quaternions: expected numbers, shape \(3, 4\), could not convert",
        ),
    ],
)
def test_bad_keys(times, quats, pattern):
    with pytest.raises(CurveError, match=pattern):
        slerp(times, quats)


def test_bad_options(rng):
    times, quats = random_keys(rng, 3)
    with pytest.raises(
        CurveError,
        match=r"extrapolation: expected one of constant, linear, cycle, cycle_offset, mirror; "
        r"found 'loop'",
    ):
        squad(times, quats, extrapolation="loop")
    with pytest.raises(CurveError, match=r"kind: expected one of slerp, squad; found 'bezier'"):
        QuaternionCurve(times, quats, kind="bezier")
    c = squad(times, quats)
    with pytest.raises(
        CurveError, match=r"order: a quaternion curve has the orientation \(0\), .*found order 3"
    ):
        c.derivative(0.0, 3)
    with pytest.raises(CurveError, match=r"order: expected a non-negative integer, found -1"):
        c.derivative(0.0, -1)
    with pytest.raises(CurveError, match=r"frame: expected one of world, body; found 'local'"):
        c.angular_velocity(0.0, frame="local")
