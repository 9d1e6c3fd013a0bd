"""The shared tridiagonal solves, the structured curve errors, and curve types."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import animkit as ak
from animkit.curves._tridiag import solve_cyclic
from animkit.curves.fcurve._limits import solve_with_limits
from animkit.errors import CurveError


def cyclic_system(rng: np.random.Generator, n: int, d: int, corners: bool = True):
    lower = rng.uniform(0.2, 1.0, n)
    upper = rng.uniform(0.2, 1.0, n)
    if not corners:
        lower[0] = upper[-1] = 0.0
    diag = lower + upper + rng.uniform(0.5, 2.0, n)
    rhs = rng.normal(size=(n, d))
    return lower, diag, upper, rhs


def dense(lower, diag, upper):
    n = diag.size
    a = np.zeros((n, n))
    for i in range(n):
        a[i, i] += diag[i]
        a[i, (i - 1) % n] += lower[i]
        a[i, (i + 1) % n] += upper[i]
    return a


@pytest.mark.parametrize("n", [1, 2, 3, 4, 7, 30])
@pytest.mark.parametrize("corners", [True, False])
def test_cyclic_solve_matches_dense_solve(rng, n, corners):
    lower, diag, upper, rhs = cyclic_system(rng, n, 3, corners)
    x = solve_cyclic(lower, diag, upper, rhs)
    expected = np.linalg.solve(dense(lower, diag, upper), rhs)
    assert x.dtype == np.float64
    np.testing.assert_allclose(x, expected, rtol=1e-12, atol=1e-13)


def _blender_thomas(a, b, c, d):
    """BLI_tridiagonal_solve (blenlib math_solvers.cc) written out with Python floats
    (C doubles) and float32 results, as a scalar reference."""
    n = len(b)
    c1, d1 = [0.0] * n, [0.0] * n
    cp = float(c[0]) / float(b[0])
    dp = float(d[0]) / float(b[0])
    c1[0], d1[0] = cp, dp
    for i in range(1, n):
        den = float(b[i]) - float(a[i]) * cp
        cp = float(c[i]) / den
        dp = (float(d[i]) - float(a[i]) * dp) / den
        c1[i], d1[i] = cp, dp
    out = [np.float32(0.0)] * n
    x = dp
    out[n - 1] = np.float32(x)
    for i in range(n - 2, -1, -1):
        x = d1[i] - c1[i] * x
        out[i] = np.float32(x)
    return out


def _blender_cyclic(a, b, c, d):
    """BLI_tridiagonal_solve_cyclic with C floats as np.float32 scalars."""
    n = len(b)
    if n == 1:
        return [d[0] / (a[0] + b[0] + c[0])]
    if n == 2:
        f0 = np.float32(0.0)
        return _blender_thomas([f0, a[1] + c[1]], b, [a[0] + c[0], f0], d)
    a0, cn = a[0], c[n - 1]
    b2 = list(b)
    b2[0] = b2[0] - a0
    b2[n - 1] = b2[n - 1] - cn
    tmp = [np.float32(0.0)] * n
    tmp[0], tmp[n - 1] = a0, cn
    t = _blender_thomas(a, b2, c, tmp)
    x = _blender_thomas(a, b2, c, d)
    coeff = (x[0] + x[n - 1]) / (np.float32(1.0) + t[0] + t[n - 1])
    return [x[i] - coeff * t[i] for i in range(n)]


@pytest.mark.parametrize("n", [1, 2, 3, 5, 12])
def test_float32_cyclic_solve_is_blenders_to_the_bit(rng, n):
    for _ in range(20):
        lower, diag, upper, rhs = (
            v.astype(np.float32) for v in cyclic_system(rng, n, 1, corners=True)
        )
        x = solve_cyclic(lower, diag, upper, rhs)
        assert x.dtype == np.float32
        ref = _blender_cyclic(list(lower), list(diag), list(upper), list(rhs[:, 0]))
        assert np.array_equal(x[:, 0], np.array(ref, dtype=np.float32))
        exact = np.linalg.solve(dense(lower, diag, upper).astype(np.float64), rhs[:, 0])
        np.testing.assert_allclose(x[:, 0], exact, rtol=1e-5, atol=1e-6)


def test_singular_cyclic_system_gives_non_finite_not_an_exception():
    ones = np.ones(4)
    x = solve_cyclic(ones, 2.0 * ones, ones, np.ones((4, 1)))  # rows sum to zero modes
    a = dense(ones, 2.0 * ones, ones)
    assert abs(np.linalg.det(a)) < 1e-9
    assert not np.all(np.isfinite(x)) or np.abs(a @ x - 1.0).max() > 1e-6


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_limited_solve_keeps_limits_and_solves_the_free_rows(rng, dtype):
    for _ in range(30):
        n = int(rng.integers(3, 12))
        lower, diag, upper, rhs = cyclic_system(rng, n, 1)
        d = rhs[:, 0] * 3.0
        hmin = np.where(rng.random(n) < 0.5, -rng.uniform(0, 1, n), -3.4e38)
        hmax = np.where(rng.random(n) < 0.5, rng.uniform(0, 1, n), 3.4e38)
        args = [v.astype(dtype) for v in (lower, diag, upper, d, hmin, hmax)]
        h = solve_with_limits(*args)
        assert h is not None and h.dtype == dtype
        tol = 1e-5 if dtype == np.float32 else 1e-12
        assert np.all(h >= args[4] - tol) and np.all(h <= args[5] + tol)
        free = (h > args[4]) & (h < args[5])
        residual = dense(lower, diag, upper) @ h.astype(np.float64) - d
        assert np.abs(residual[free]).max(initial=0.0) < 1e3 * tol * (1 + np.abs(d).max())
        wide = solve_with_limits(*args[:4], np.full(n, -np.inf), np.full(n, np.inf))
        assert wide is not None
        lo, di, up, dd = (v.astype(np.float64) for v in args[:4])
        exact = np.linalg.solve(dense(lo, di, up), dd)
        np.testing.assert_allclose(wide, exact, rtol=tol, atol=tol * np.abs(exact).max())


# ------------------------------------------------------------------ structured errors
ERRORS = [
    (lambda: ak.curves.linear([0, 2, 1], [0, 1, 2]), "times", 2, None, 1.0),
    (lambda: ak.curves.linear([0, math.nan], [0, 1]), "times", 1, None, math.nan),
    (lambda: ak.curves.linear([0, 1], [[0, 1], [2, math.inf]]), "values", 1, 1, math.inf),
    (lambda: ak.curves.linear([0, 1, 2], [0, 1]), "values", None, None, (2,)),
    (lambda: ak.curves.hermite([0, 1], [0, 1], [0, math.nan]), "tangents", 1, None, math.nan),
    (
        lambda: ak.curves.linear([0, 1], [0, 1], extrapolation="sideways"),
        "extrapolation",
        None,
        None,
        "sideways",
    ),
    (
        lambda: ak.curves.fcurve([{"time": 0, "value": 0}, {"time": 0, "value": 1}]),
        "keys.time",
        1,
        None,
        0.0,
    ),
    (
        lambda: ak.curves.fcurve(
            [{"time": 0, "value": [0, 1]}, {"time": 1, "value": [0, math.nan]}]
        ),
        "keys.value",
        1,
        1,
        math.nan,
    ),
    (
        lambda: ak.curves.fcurve([{"time": 0, "value": 0, "interpolation": "cubicish"}]),
        "keys.interpolation",
        0,
        None,
        "cubicish",
    ),
    (lambda: ak.curves.fcurve([{"time": 0, "value": 0, "colour": 1}]), "keys", 0, None, "colour"),
    (
        lambda: ak.curves.fcurve([{"time": 0, "value": 0, "handle_left_type": "free"}]),
        "keys.handle_left",
        0,
        None,
        None,
    ),
    (
        lambda: ak.curves.fcurve([{"time": 0, "value": 0}], precision="half"),
        "precision",
        None,
        None,
        "half",
    ),
]


@pytest.mark.parametrize("make, field, index, component, found", ERRORS)
def test_curve_errors_carry_their_place_as_fields(make, field, index, component, found):
    with pytest.raises(CurveError) as info:
        make()
    e = info.value
    assert (e.field, e.index, e.component) == (field, index, component)
    assert e.expected and e.expected in str(e)
    if isinstance(found, float) and math.isnan(found):
        assert math.isnan(e.found)
    else:
        assert e.found == found
    # the message starts with the place the fields name
    head = field.split(".")[0] + ("" if index is None else f"[{index}]")
    assert str(e).startswith(head)
    again = pickle.loads(pickle.dumps(e))
    assert (str(again), again.field, again.index) == (str(e), e.field, e.index)


def test_fcurve_settings_are_fixed_at_construction():
    c = ak.curves.fcurve([{"time": 0, "value": 0}, {"time": 1, "value": 1}], key_snap=0.0)
    for name, value in (("precision", "float64"), ("key_snap", 1e-4), ("smoothing", "none")):
        with pytest.raises(AttributeError):
            setattr(c, name, value)
    assert (c.precision, c.key_snap, c.smoothing) == ("blender", 0.0, "cont_accel")


def test_step_curves_are_their_own_type():
    s = ak.curves.step([0.0, 1.0, 2.0], [0.0, 2.0, 1.0], extrapolation="linear")
    assert isinstance(s, ak.curves.StepCurve) and isinstance(s, ak.curves.PiecewiseCubic)
    assert not isinstance(ak.curves.linear([0, 1], [0, 1]), ak.curves.StepCurve)
    assert np.array_equal(s.in_tangents, np.zeros(3))
    assert np.array_equal(s.out_tangents, np.zeros(3))
    np.testing.assert_array_equal(s([-5.0, 0.5, 1.5, 9.0]), [0.0, 0.0, 2.0, 1.0])


@pytest.mark.parametrize(("time", "value"), [(1e300, 1.0), (1.0, -1e39)])
def test_blender_precision_refuses_keys_beyond_float32(time: float, value: float) -> None:
    keys = [ak.curves.Key(0.0, 0.0), ak.curves.Key(time, value)]
    with pytest.raises(ak.CurveError, match=r"keys\[1\].*single precision") as info:
        ak.curves.fcurve(keys)
    assert info.value.index == 1 and info.value.field in ("keys.time", "keys.value")
    if time < 1e38:  # float64 takes large values; key times stay within float32 in both
        assert np.isfinite(ak.curves.fcurve(keys, precision="float64")(0.5))
    else:
        with pytest.raises(ak.CurveError, match=r"keys\[1\]"):
            ak.curves.fcurve(keys, precision="float64")
