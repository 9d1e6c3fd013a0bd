"""Piecewise-cubic curves against SciPy and NumPy, and their promised properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.interpolate import (
    CubicHermiteSpline,
    CubicSpline,
    PchipInterpolator,
)

import animkit as ak
from animkit.curves import _ppoly
from tests.fd import central_difference

C = ak.curves
RTOL = 1e-10


def keys(rng: np.random.Generator, k: int, d: int | None = None):
    times = np.cumsum(rng.uniform(0.05, 2.0, k)) - 3.0
    values = rng.normal(size=k if d is None else (k, d)) * 3.0
    return times, values


def samples(times: np.ndarray, n: int = 997) -> np.ndarray:
    """Times inside the key range, the keys themselves included."""
    inner = np.linspace(times[0], times[-1], n)
    return np.sort(np.concatenate([inner, times]))


def close(a, b, rtol=RTOL):
    """Relative agreement, relative to the size of the reference."""
    scale = max(1.0, float(np.max(np.abs(b))))
    np.testing.assert_allclose(a, b, rtol=0, atol=rtol * scale)


# ----------------------------------------------------------------- SciPy and NumPy
@pytest.mark.parametrize("bc", ["natural", "clamped", "not-a-knot", "periodic"])
@pytest.mark.parametrize("k", [2, 3, 4, 5, 12, 60])
@pytest.mark.parametrize("d", [None, 3])
def test_cubic_spline_matches_scipy(rng, bc, k, d):
    times, values = keys(rng, k, d)
    if bc == "periodic":
        values[-1] = values[0]
    ours = C.cubic_spline(times, values, bc=bc)
    theirs = CubicSpline(times, values, bc_type=bc, extrapolate=False)
    t = samples(times)
    for order in (0, 1, 2, 3):
        close(ours.derivative(t, order), theirs(t, order))


def test_hermite_matches_scipy(rng):
    for d in (None, 2):
        times, values = keys(rng, 40, d)
        tangents = rng.normal(size=values.shape) * 5.0
        ours = C.hermite(times, values, tangents)
        theirs = CubicHermiteSpline(times, values, tangents)
        t = samples(times)
        for order in (0, 1, 2):
            close(ours.derivative(t, order), theirs(t, order))


def test_monotone_matches_scipy_pchip(rng):
    for k in (2, 3, 4, 30):
        times, values = keys(rng, k, 2)
        values[k // 2 :, 1] = values[k // 2, 1]  # flat stretches and zero steps
        ours = C.monotone(times, values)
        theirs = PchipInterpolator(times, values)
        t = samples(times)
        for order in (0, 1, 2):
            close(ours.derivative(t, order), theirs(t, order))


def test_linear_matches_numpy_interp(rng):
    times, values = keys(rng, 25)
    t = np.concatenate([samples(times), [times[0] - 5.0, times[-1] + 5.0]])
    close(C.linear(times, values)(t), np.interp(t, times, values))


def test_to_ppoly_matches(rng):
    times, values = keys(rng, 15, 2)
    c = C.cubic_spline(times, values)
    t = samples(times)
    close(c.to_ppoly()(t), c(t))


def test_compiled_path_equals_numpy_reference(rng):
    times, values = keys(rng, 50, 2)
    c = C.cubic_spline(times, values, bc="not-a-knot")
    x, coef = c.breakpoints, c.coefficients
    t = rng.uniform(times[0] - 1, times[-1] + 1, 70_000)  # big enough for the parallel path
    t[::97] = times[rng.integers(0, 50, t[::97].shape)]  # exactly at keys
    for tt in (t, np.sort(t)):
        for order in range(5):
            np.testing.assert_allclose(
                _ppoly.evaluate(x, coef, tt, order),
                _ppoly.evaluate_reference(x, coef, tt, order),
                rtol=1e-13,
                atol=1e-12,
            )


def test_scalar_playback_path_equals_numpy_reference(rng):
    times, values = keys(rng, 40)
    c = C.monotone(times, values)
    x, coef = c.breakpoints, c.coefficients
    t = rng.uniform(times[0] - 1, times[-1] + 1, 70_000)
    t[::89] = times[rng.integers(0, 40, t[::89].shape)]
    for tt in (t, np.sort(t), t[:500]):
        np.testing.assert_allclose(
            _ppoly.evaluate_scalar(x, np.ascontiguousarray(coef[:, :, 0]), tt),
            _ppoly.evaluate_reference(x, coef, tt, 0)[:, 0],
            rtol=1e-13,
            atol=1e-12,
        )
        np.testing.assert_allclose(c(tt), _ppoly.evaluate_reference(x, coef, tt, 0)[:, 0])


def test_nan_time_gives_nan(rng):
    times, values = keys(rng, 5)
    c = C.cubic_spline(times, values)
    out = c(np.array([times[1], np.nan, times[2]]))
    assert np.isnan(out[1])
    np.testing.assert_allclose(out[[0, 2]], values[[1, 2]])


# ----------------------------------------------------------------- properties
KINDS = {
    "step": lambda t, v: C.step(t, v),
    "linear": lambda t, v: C.linear(t, v),
    "natural": lambda t, v: C.cubic_spline(t, v, bc="natural"),
    "clamped": lambda t, v: C.cubic_spline(t, v, bc="clamped"),
    "not-a-knot": lambda t, v: C.cubic_spline(t, v, bc="not-a-knot"),
    "catmull_rom": lambda t, v: C.catmull_rom(t, v),
    "cardinal": lambda t, v: C.cardinal(t, v, tension=0.3),
    "kochanek_bartels": lambda t, v: C.kochanek_bartels(t, v, 0.2, -0.4, 0.5),
    "monotone": lambda t, v: C.monotone(t, v),
    "lagrange": lambda t, v: C.lagrange(t, v),
}

key_sets = st.integers(min_value=3, max_value=12).flatmap(
    lambda k: st.tuples(
        st.lists(st.floats(0.05, 3.0), min_size=k, max_size=k),
        st.lists(st.floats(-50.0, 50.0), min_size=k, max_size=k),
    )
)


@pytest.mark.parametrize("kind", sorted(KINDS))
@given(data=key_sets)
def test_passes_through_keys(kind, data):
    steps, vals = data
    times = np.cumsum(steps)
    curve = KINDS[kind](times, vals)
    np.testing.assert_allclose(curve(times), vals, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("kind", sorted(set(KINDS) - {"step"}))
def test_derivatives_match_finite_differences(rng, kind):
    times, values = keys(rng, 8, 2)
    curve = KINDS[kind](times, values)
    # stay away from the keys, where the kinds that are only C0/C1 have kinks
    mids = (times[:-1] + times[1:]) / 2
    t = np.concatenate([mids, mids + 0.1 * np.diff(times)])[:, None]

    def f(x):
        return curve(x[:, 0])

    def df(x):
        return curve.derivative(x[:, 0], 1)

    np.testing.assert_allclose(
        curve.derivative(t[:, 0], 1), central_difference(f, t, 1e-5)[..., 0], rtol=1e-6, atol=1e-6
    )
    np.testing.assert_allclose(
        curve.derivative(t[:, 0], 2),
        central_difference(df, t, 1e-5)[..., 0],
        rtol=1e-6,
        atol=1e-5,
    )


def one_sided(curve, t, order):
    """Left and right limits of the value (0) or a derivative (1, 2) at the key time ``t``,
    read off the two segment polynomials that meet there."""
    x, c = curve.breakpoints, curve.coefficients
    i = int(np.flatnonzero(x == t)[0])
    left, right = c[i - 1], c[i]
    h = x[i] - x[i - 1]
    if order == 0:
        return left[0] + h * (left[1] + h * (left[2] + h * left[3])), right[0]
    if order == 1:
        return left[1] + h * (2 * left[2] + 3 * h * left[3]), right[1]
    return 2 * left[2] + 6 * h * left[3], 2 * right[2]


def test_natural_spline_is_c2_at_keys(rng):
    times, values = keys(rng, 10, 2)
    c = C.cubic_spline(times, values, bc="natural")
    for t in times[1:-1]:
        for order in (0, 1, 2):
            lv, rv = one_sided(c, t, order)
            np.testing.assert_allclose(lv, rv, rtol=1e-9, atol=1e-9)
    # natural: zero curvature at both ends
    np.testing.assert_allclose(c.derivative(times[[0, -1]], 2), 0.0, atol=1e-9)


def test_periodic_spline_is_c2_across_the_wrap(rng):
    times, values = keys(rng, 9, 2)
    values[-1] = values[0]
    c = C.cubic_spline(times, values, bc="periodic")
    for order in (1, 2):
        np.testing.assert_allclose(
            c.derivative(times[0], order), c.derivative(times[-1], order), rtol=1e-9, atol=1e-9
        )


def test_catmull_rom_and_cardinal_are_c1_and_have_their_slopes(rng):
    times, values = keys(rng, 7)
    cr = C.catmull_rom(times, values)
    for i in range(1, 6):
        lv, rv = one_sided(cr, times[i], 1)
        expected = (values[i + 1] - values[i - 1]) / (times[i + 1] - times[i - 1])
        np.testing.assert_allclose([lv[0], rv[0]], [expected, expected], rtol=1e-12)
    card = C.cardinal(times, values, tension=0.25)
    np.testing.assert_allclose(card.out_tangents, 0.75 * cr.out_tangents, rtol=1e-12)
    np.testing.assert_allclose(C.cardinal(times, values, tension=1.0).out_tangents, 0.0)
    np.testing.assert_allclose(C.cardinal(times, values, tension=0.0)(times), values)
    t = samples(times)
    np.testing.assert_allclose(C.cardinal(times, values, tension=0.0)(t), cr(t), rtol=1e-12)


def test_kochanek_bartels_parameters(rng):
    times, values = keys(rng, 7)
    t = samples(times)
    np.testing.assert_allclose(
        C.kochanek_bartels(times, values)(t), C.catmull_rom(times, values)(t)
    )
    np.testing.assert_allclose(
        C.kochanek_bartels(times, values, tension=0.4)(t),
        C.cardinal(times, values, tension=0.4)(t),
        rtol=1e-12,
    )
    # continuity != 0 breaks the slope at the keys: in and out tangents differ
    kb = C.kochanek_bartels(times, values, continuity=-0.8)
    assert np.all(np.abs(kb.in_tangents[1:-1] - kb.out_tangents[1:-1]) > 1e-6)
    # bias +1 takes the whole slope from the segment before the key
    kb = C.kochanek_bartels(times, values, bias=1.0)
    h = np.diff(times)
    back = (values[1:-1] - values[:-2]) / h[:-1]
    span = times[2:] - times[:-2]
    np.testing.assert_allclose(kb.out_tangents[1:-1], 2 * back * h[:-1] / span, rtol=1e-12)


def test_broken_tangents_jump_exactly_at_the_contact_key():
    # a ball: falls to the ground at t = 0.5 and leaves it going up
    times = [0.0, 0.5, 1.0]
    height = [1.0, 0.0, 1.0]
    c = C.hermite(times, height, in_tangents=[0.0, -4.0, 0.0], out_tangents=[0.0, 4.0, 0.0])
    lv, rv = one_sided(c, 0.5, 1)
    assert lv[0] == pytest.approx(-4.0, abs=1e-12)
    assert rv[0] == pytest.approx(4.0, abs=1e-12)
    assert c(0.5) == pytest.approx(0.0)
    np.testing.assert_allclose(c.in_tangents, [0.0, -4.0, 0.0])
    np.testing.assert_allclose(c.out_tangents, [0.0, 4.0, 0.0])
    np.testing.assert_allclose(c.derivative([0.5 - 1e-9, 0.5 + 1e-9]), [-4.0, 4.0], atol=1e-6)


@given(data=key_sets)
def test_monotone_never_overshoots(data):
    steps, vals = data
    times = np.cumsum(steps)
    c = C.monotone(times, vals)
    assert c.overshoot() == []
    t = np.linspace(times[:-1], times[1:], 50)  # (50, S)
    v = c(t)
    lo = np.minimum(vals[:-1], vals[1:])
    hi = np.maximum(vals[:-1], vals[1:])
    scale = 1e-9 * (1 + np.abs(vals).max())
    assert np.all(v >= lo - scale)
    assert np.all(v <= hi + scale)


# ----------------------------------------------------------------- overshoot
def test_overshoot_figures_of_the_field():
    y = [0, 0, 1, 1, 0, 0]
    natural = C.cubic_spline(range(6), y, bc="natural").overshoot()
    assert max(r.value for r in natural) == pytest.approx(1.197, abs=1e-3)
    nak = C.cubic_spline(range(6), y, bc="not-a-knot").overshoot()
    assert max(r.value for r in nak) == pytest.approx(1.175, abs=1e-3)
    assert C.monotone(range(6), y).overshoot() == []
    assert C.linear(range(6), y).overshoot() == []
    assert C.step(range(6), y).overshoot() == []


@pytest.mark.parametrize("kind", ["natural", "catmull_rom", "lagrange", "kochanek_bartels"])
def test_overshoot_report_agrees_with_dense_sampling(rng, kind):
    times, values = keys(rng, 9, 2)
    curve = KINDS[kind](times, values)
    report = curve.overshoot()
    assert report, "random keys through these kinds overshoot somewhere"
    for r in report:
        a, b = times[r.segment], times[r.segment + 1]
        assert a < r.time < b
        assert curve(r.time)[r.component] == pytest.approx(r.value, abs=1e-9)
        lo, hi = sorted(values[[r.segment, r.segment + 1], r.component])
        assert r.amount == pytest.approx(max(r.value - hi, lo - r.value), abs=1e-9)
    for seg in range(len(times) - 1):
        t = np.linspace(times[seg], times[seg + 1], 4001)
        v = curve(t)
        for comp in range(2):
            lo, hi = sorted(values[[seg, seg + 1], comp])
            worst_hi = v[:, comp].max() - hi
            worst_lo = lo - v[:, comp].min()
            found = {
                (r.value > hi): r.amount for r in report if r.segment == seg and r.component == comp
            }
            if worst_hi > 1e-6:
                assert found.get(True, 0.0) >= worst_hi - 1e-9
            if worst_lo > 1e-6:
                assert found.get(False, 0.0) >= worst_lo - 1e-9


def test_lagrange_wiggles_on_runge_points():
    x = np.linspace(-1, 1, 40)
    y = 1 / (1 + 25 * x**2)
    c = C.lagrange(x, y)
    t = np.linspace(-1, 1, 20001)
    err = np.abs(c(t) - 1 / (1 + 25 * t**2)).max()
    assert 1e3 < err < 1e5  # about 1.4e4: Runge's phenomenon at high degree
    spline = C.cubic_spline(x, y)
    assert np.abs(spline(t) - 1 / (1 + 25 * t**2)).max() < 1e-2


# ----------------------------------------------------------------- extrapolation
def test_extrapolation_modes(rng):
    times, values = keys(rng, 6, 2)
    t0, t1 = times[0], times[-1]
    period = t1 - t0
    s = np.linspace(0.01, 0.99, 7) * period
    base = C.cubic_spline(times, values)
    cyc = C.cubic_spline(times, values, extrapolation="cycle")
    np.testing.assert_allclose(cyc(t1 + s), base(t0 + s), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(cyc(t0 - period + s), base(t0 + s), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(cyc.derivative(t1 + s), base.derivative(t0 + s), atol=1e-9)
    off = C.cubic_spline(times, values, extrapolation="cycle_offset")
    jump = values[-1] - values[0]
    np.testing.assert_allclose(off(t1 + s), base(t0 + s) + jump, atol=1e-12)
    np.testing.assert_allclose(off(t1 + period + s), base(t0 + s) + 2 * jump, atol=1e-12)
    np.testing.assert_allclose(off(t0 - s), base(t1 - s) - jump, atol=1e-12)
    mir = C.cubic_spline(times, values, extrapolation="mirror")
    np.testing.assert_allclose(mir(t1 + s), base(t1 - s), atol=1e-12)
    np.testing.assert_allclose(mir(t0 - s), base(t0 + s), atol=1e-12)
    np.testing.assert_allclose(mir.derivative(t1 + s), -base.derivative(t1 - s), atol=1e-9)
    np.testing.assert_allclose(mir.derivative(t1 + s, 2), base.derivative(t1 - s, 2), atol=1e-9)
    lin = C.cubic_spline(times, values, extrapolation="linear")
    slope1 = base.derivative(t1)
    np.testing.assert_allclose(lin(t1 + s), values[-1] + s[:, None] * slope1, atol=1e-12)
    np.testing.assert_allclose(lin.derivative(t1 + s), np.broadcast_to(slope1, (7, 2)))
    np.testing.assert_allclose(lin.derivative(t1 + s, 2), 0.0)
    const = C.cubic_spline(times, values, extrapolation="constant")
    np.testing.assert_allclose(const(t0 - s), np.broadcast_to(values[0], (7, 2)))
    np.testing.assert_allclose(const.derivative(t1 + s), 0.0)
    both = C.cubic_spline(times, values, extrapolation=("mirror", "linear"))
    np.testing.assert_allclose(both(t0 - s), mir(t0 - s))
    np.testing.assert_allclose(both(t1 + s), lin(t1 + s))
    assert both.extrapolation == ("mirror", "linear")


def test_step_holds_values():
    c = C.step([0.0, 1.0, 2.0], [5.0, 7.0, 9.0])
    np.testing.assert_allclose(c([-1, 0, 0.5, 0.999, 1.0, 1.5, 2.0, 3.0]), [5, 5, 5, 5, 7, 7, 9, 9])
    np.testing.assert_allclose(c.derivative([0.5, 1.5]), 0.0)
    lin = C.step([0.0, 1.0], [1.0, 2.0], extrapolation="linear")
    assert lin(5.0) == 2.0


def test_shapes():
    c = C.linear([0, 1, 2], [[0, 0], [1, 2], [2, 4]])
    assert c(0.5).shape == (2,)
    assert c(np.zeros((3, 4))).shape == (3, 4, 2)
    s = C.linear([0, 1, 2], [0, 1, 2])
    assert s(0.5).shape == ()
    assert s(np.zeros((3, 4))).shape == (3, 4)
    assert s.derivative(np.zeros((5,)), 2).shape == (5,)
    assert np.ndim(s(1.5)) == 0 and float(s(1.5)) == 1.5


# ----------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: C.linear([0, 2, 1], [0, 1, 2]), r"times\[2\] = 1 is out of order"),
        (lambda: C.linear([0, 1, 1], [0, 1, 2]), r"times\[2\] = 1 is repeated"),
        (lambda: C.linear([0, np.nan, 1], [0, 1, 2]), r"times\[1\]: expected a finite number"),
        (lambda: C.linear([0, 1, 2], [0, np.inf, 2]), r"values\[1\]: expected a finite number"),
        (lambda: C.linear([0, 1], [[0, 1], [np.nan, 1]]), r"values\[1\]\[0\]: expected a finite"),
        (
            lambda: C.linear([0, 1, 2], [0, 1]),
            r"expected shape \(3,\) or \(3, D\).*found shape \(2,\)",
        ),
        (lambda: C.linear([[0, 1]], [0, 1]), r"times: expected shape \(K,\), found shape \(1, 2\)"),
        (lambda: C.cubic_spline([0], [1]), r"needs at least 2 keys, found 1"),
        (lambda: C.cubic_spline([0, 1], [0, 1], bc="free"), r"bc: expected one of natural"),
        (lambda: C.cubic_spline([0, 1, 2], [0, 1, 2], bc="periodic"), r"values\[-1\]: a periodic"),
        (lambda: C.linear([0, 1], [0, 1], extrapolation="bounce"), r"extrapolation: expected one"),
        (lambda: C.hermite([0, 1], [0, 1], [0]), r"tangents: expected shape \(2,\)"),
        (lambda: C.hermite([0, 1], [0, 1], [0, np.nan]), r"tangents\[1\]: expected a finite"),
        (lambda: C.hermite([0, 1], [0, 1], in_tangents=[0, 1]), r"out_tangents missing"),
        (lambda: C.hermite([0, 1], [0, 1], [0, 1], in_tangents=[0, 1]), r"not both"),
        (lambda: C.cardinal([0, 1], [0, 1], tension=np.nan), r"tension: expected a finite"),
        (lambda: C.linear(["a", "b"], [0, 1]), r"times: expected numbers"),
    ],
)
def test_bad_input_is_refused_with_a_clear_message(call, message):
    with pytest.raises(ak.CurveError, match=message) as info:
        call()
    assert isinstance(info.value, ValueError)
    assert isinstance(info.value, ak.AnimkitError)


def test_bad_derivative_order():
    c = C.linear([0, 1], [0, 1])
    with pytest.raises(ak.CurveError, match="order: expected a non-negative integer"):
        c.derivative(0.5, order=-1)
