"""Curves that are piecewise cubics: every kind only says how to get its slopes.

Step, linear, cubic splines (natural, clamped, not-a-knot, periodic), Hermite with one
tangent per key or broken in/out tangents, Catmull-Rom, cardinal, Kochanek-Bartels and
monotone (Fritsch-Carlson / PCHIP) curves all become a :class:`PiecewiseCubic`: segment
coefficients built once, evaluated by one compiled search-the-interval + Horner path.

All tangents are slopes in value units per second.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from animkit.curves import _ppoly
from animkit.curves._overshoot import Extrema
from animkit.curves._tridiag import pchip_slopes, solve_cyclic, spline_slopes
from animkit.curves._validate import (
    check_choice,
    check_tangents,
    check_times,
    check_values,
    curve_error,
)
from animkit.curves.base import Curve, Extrapolation
from animkit.errors import CurveError
from animkit.typing import FloatArray

__all__ = [
    "SPLINE_BCS",
    "PiecewiseCubic",
    "StepCurve",
    "cardinal",
    "catmull_rom",
    "cubic_spline",
    "hermite",
    "kochanek_bartels",
    "linear",
    "monotone",
    "step",
]

SPLINE_BCS = ("natural", "clamped", "not-a-knot", "periodic")


class PiecewiseCubic(Curve):
    """A curve made of cubic polynomial segments between keys.

    Attributes:
        kind: which constructor made it ("linear", "hermite", "cubic_spline", ...).
        breakpoints: segment starts plus the last end, shape (S + 1,), seconds.
        coefficients: shape (S, 4, D); on segment i with s = t - breakpoints[i],
            v = c[i, 0] + c[i, 1] s + c[i, 2] s**2 + c[i, 3] s**3.
    """

    def __init__(
        self,
        times: FloatArray,
        values: FloatArray,
        breakpoints: FloatArray,
        coefficients: FloatArray,
        scalar: bool,
        kind: str,
        extrapolation: Extrapolation = "constant",
    ) -> None:
        super().__init__(times, values, scalar, extrapolation)
        self.kind = kind
        self._x = np.ascontiguousarray(breakpoints, dtype=np.float64)
        self._c = np.ascontiguousarray(coefficients, dtype=np.float64)
        self._x.setflags(write=False)
        self._c.setflags(write=False)
        # one component: a (S, 4) copy for the compiled scalar playback path
        self._c1 = np.ascontiguousarray(self._c[:, :, 0]) if self.dim == 1 else None
        self._fast = self.extrapolation == ("constant", "constant")

    @property
    def breakpoints(self) -> FloatArray:
        """Segment boundaries, shape (S + 1,), seconds."""
        return self._x

    @property
    def coefficients(self) -> FloatArray:
        """Power-basis coefficients, shape (S, 4, D), increasing powers of (t - x_i)."""
        return self._c

    @property
    def out_tangents(self) -> FloatArray:
        """Slope leaving each key, shape (K,) or (K, D), per second (0 after the last)."""
        k = self.times.shape[0]
        m = np.zeros((k, self.dim))
        m[: self._c.shape[0]] = self._c[:, 1]
        return m[:, 0] if self.is_scalar else m

    @property
    def in_tangents(self) -> FloatArray:
        """Slope arriving at each key, shape (K,) or (K, D), per second (0 at the first)."""
        k = self.times.shape[0]
        m = np.zeros((k, self.dim))
        h = np.diff(self.times)[:, None]
        c = self._c[: k - 1]
        m[1:] = c[:, 1] + h * (2.0 * c[:, 2] + 3.0 * h * c[:, 3])
        return m[:, 0] if self.is_scalar else m

    def to_ppoly(self) -> object:
        """The same curve as a :class:`scipy.interpolate.PPoly` (inside the key range)."""
        from scipy.interpolate import PPoly

        c = self._c[:, ::-1, :].transpose(1, 0, 2)
        if self.is_scalar:
            c = c[..., 0]
        return PPoly(np.ascontiguousarray(c), self._x, extrapolate=False)

    # -------------------------------------------------------------------- evaluation
    def _eval(self, u: FloatArray, order: int) -> FloatArray:
        if order == 0 and self._c1 is not None:
            return _ppoly.evaluate_scalar(self._x, self._c1, u)[:, None]
        return _ppoly.evaluate(self._x, self._c, u, order)

    def _sample(self, t: FloatArray, order: int) -> FloatArray:
        if self._fast and order == 0:
            return self._eval(t, 0)  # the kernels clamp: constant extrapolation
        return super()._sample(t, order)

    def _end_slopes(self) -> tuple[FloatArray, FloatArray]:
        c = self._c
        last = c.shape[0] - 1
        h = self._x[last + 1] - self._x[last]
        s1 = c[last, 1] + h * (2.0 * c[last, 2] + 3.0 * h * c[last, 3])
        return c[0, 1].copy(), s1

    def _extrema(self) -> Extrema:
        """Exact interior extremes: the roots of every segment's quadratic slope."""
        c = self._c[: self.times.shape[0] - 1]  # the segments between keys
        h = np.diff(self._x)[: c.shape[0], None]
        # v'(s) = qa s^2 + qb s + qc on each (segment, component)
        qa, qb, qc = 3.0 * c[:, 3], 2.0 * c[:, 2], c[:, 1]
        disc = qb * qb - 4.0 * qa * qc
        root = np.sqrt(np.maximum(disc, 0.0))
        q = -0.5 * (qb + np.where(qb >= 0.0, root, -root))
        ok_q = q != 0.0
        quad = (qa != 0.0) & (disc >= 0.0)
        r1 = np.where(quad, q / np.where(quad, qa, 1.0), np.nan)
        r2 = np.where(quad & ok_q, qc / np.where(ok_q, q, 1.0), np.nan)
        lin = (qa == 0.0) & (qb != 0.0)
        r1 = np.where(lin, -qc / np.where(lin, qb, 1.0), r1)
        roots = np.stack([r1, r2])  # (2, S, D)
        inside = (roots > 0.0) & (roots < h[None])
        _, seg, comp = np.nonzero(inside)
        s = roots[inside]
        a = c[seg, :, comp]  # (M, 4)
        value = a[:, 0] + s * (a[:, 1] + s * (a[:, 2] + s * a[:, 3]))
        return seg.astype(np.intp), comp.astype(np.intp), self._x[seg] + s, value


class StepCurve(PiecewiseCubic):
    """A curve that holds each key's value until the next key (:func:`step`).

    A piecewise cubic of constant segments whose value jumps at every key: its slopes
    are zero everywhere, at the keys and for linear extrapolation too.
    """

    @property
    def out_tangents(self) -> FloatArray:
        """Zeros, shape (K,) or (K, D): a step curve is flat on every segment."""
        return np.zeros_like(self.values)

    @property
    def in_tangents(self) -> FloatArray:
        """Zeros, shape (K,) or (K, D): a step curve is flat on every segment."""
        return np.zeros_like(self.values)

    def _end_slopes(self) -> tuple[FloatArray, FloatArray]:
        z = np.zeros(self.dim)
        return z, z


# --------------------------------------------------------------------------- builders
def _prepare(
    times: ArrayLike, values: ArrayLike, minimum: int, kind: str
) -> tuple[FloatArray, FloatArray, bool]:
    t = check_times(times, minimum=minimum, kind=kind)
    v = check_values(values, t.shape[0])
    scalar = np.ndim(values) == 1
    return t, v, scalar


def _from_slopes(
    kind: str,
    t: FloatArray,
    v: FloatArray,
    scalar: bool,
    m_out: FloatArray,
    m_in: FloatArray | None,
    extrapolation: Extrapolation,
) -> PiecewiseCubic:
    if t.shape[0] == 1:
        c = np.zeros((1, 4, v.shape[1]))
        c[0, 0] = v[0]
        x = np.array([t[0], t[0]])
    else:
        c = _ppoly.hermite_coefficients(t, v, m_out, m_out if m_in is None else m_in)
        x = t
    return PiecewiseCubic(t, v, x, c, scalar, kind, extrapolation)


def step(times: ArrayLike, values: ArrayLike, extrapolation: Extrapolation = "constant") -> Curve:
    """Hold each key's value until the next key (constant interpolation): a
    :class:`StepCurve` through key ``times`` (K,) and ``values`` (K,) or (K, D), with the
    ``extrapolation`` mode or (before, after) modes, as :func:`linear` takes them."""
    t, v, scalar = _prepare(times, values, 1, "step curve")
    k = t.shape[0]
    c = np.zeros((k, 4, v.shape[1]))
    c[:, 0] = v
    x = np.append(t, t[-1])  # a last, empty segment holds the last key's value
    return StepCurve(t, v, x, c, scalar, "step", extrapolation)


def linear(times: ArrayLike, values: ArrayLike, extrapolation: Extrapolation = "constant") -> Curve:
    """Straight lines between keys (as :func:`numpy.interp`).

    Args:
        times: key times (K,), seconds, strictly increasing.
        values: key values (K,) or (K, D).
        extrapolation: mode, or (before, after) modes.
    """
    t, v, scalar = _prepare(times, values, 1, "linear curve")
    if t.shape[0] == 1:
        return _from_slopes("linear", t, v, scalar, np.zeros_like(v), None, extrapolation)
    c = np.zeros((t.shape[0] - 1, 4, v.shape[1]))
    c[:, 0] = v[:-1]
    c[:, 1] = np.diff(v, axis=0) / np.diff(t)[:, None]
    return PiecewiseCubic(t, v, t, c, scalar, "linear", extrapolation)


def hermite(
    times: ArrayLike,
    values: ArrayLike,
    tangents: ArrayLike | None = None,
    *,
    in_tangents: ArrayLike | None = None,
    out_tangents: ArrayLike | None = None,
    extrapolation: Extrapolation = "constant",
) -> Curve:
    """Cubic Hermite curve: a position and a velocity at every key.

    Give ``tangents`` (one slope per key: C1) or both ``in_tangents`` and
    ``out_tangents`` (broken tangents: the slope jumps at a key, as a bouncing ball's
    velocity does at contact). Slopes are value units per second, shape like ``values``.

    Args:
        times: key times (K,), seconds, strictly increasing, K >= 2.
        values: key values (K,) or (K, D).
        tangents: slope at each key, (K,) or (K, D).
        in_tangents: slope arriving at each key (the first key's is unused).
        out_tangents: slope leaving each key (the last key's is unused).
        extrapolation: mode, or (before, after) modes.
    """
    t, v, scalar = _prepare(times, values, 2, "Hermite curve")
    k, d = v.shape
    if tangents is not None:
        if in_tangents is not None or out_tangents is not None:
            raise CurveError(
                "hermite: give either tangents or in_tangents and out_tangents, not both",
                field="tangents",
                expected="tangents, or in_tangents and out_tangents",
                found="both",
            )
        m = check_tangents(tangents, k, d, scalar, "tangents")
        return _from_slopes("hermite", t, v, scalar, m, None, extrapolation)
    if in_tangents is None or out_tangents is None:
        missing = "in_tangents" if in_tangents is None else "out_tangents"
        raise CurveError(
            f"hermite: expected tangents, or both in_tangents and out_tangents; {missing} missing",
            field=missing,
            expected="tangents, or both in_tangents and out_tangents",
        )
    m_in = check_tangents(in_tangents, k, d, scalar, "in_tangents")
    m_out = check_tangents(out_tangents, k, d, scalar, "out_tangents")
    return _from_slopes("hermite", t, v, scalar, m_out, m_in, extrapolation)


def cubic_spline(
    times: ArrayLike,
    values: ArrayLike,
    bc: str = "natural",
    extrapolation: Extrapolation = "constant",
) -> Curve:
    """Interpolating cubic spline, C2 everywhere (as :class:`scipy.interpolate.CubicSpline`).

    Args:
        times: key times (K,), seconds, strictly increasing, K >= 2.
        values: key values (K,) or (K, D).
        bc: end conditions: "natural" (zero second derivative), "clamped" (zero slope),
            "not-a-knot" (third derivative continuous at the second and second-last keys),
            "periodic" (C2 across the wrap; needs values[-1] == values[0]).
        extrapolation: mode, or (before, after) modes; "periodic" pairs with "cycle".
    """
    check_choice("bc", bc, SPLINE_BCS)
    t, v, scalar = _prepare(times, values, 2, f"{bc} cubic spline")
    k = t.shape[0]
    if bc == "periodic":
        bad = np.flatnonzero(v[-1] != v[0])
        if bad.size:
            j = int(bad[0])
            where = "values[-1]" if scalar else f"values[-1][{j}]"
            raise CurveError(
                f"{where}: a periodic spline must end where it starts: expected "
                f"{v[0, j]:g} (the first key's value), found {v[-1, j]:g}",
                field="values",
                index=k - 1,
                component=None if scalar else j,
                expected=f"{v[0, j]:g} (the first key's value)",
                found=float(v[-1, j]),
            )
    h = np.diff(t)
    delta = np.diff(v, axis=0) / h[:, None]
    if k == 2:
        if bc in ("natural", "not-a-knot"):
            m = np.repeat(delta, 2, axis=0)
        elif bc == "clamped":
            m = np.zeros_like(v)
        else:  # periodic with equal ends: constant
            m = np.zeros_like(v)
        return _from_slopes("cubic_spline", t, v, scalar, m, None, extrapolation)
    if bc == "not-a-knot" and k == 3:
        # the not-a-knot spline through three keys is the parabola through them
        a = np.array([[1.0, 1.0, 0.0], [h[1], 2.0 * (h[0] + h[1]), h[0]], [0.0, 1.0, 1.0]])
        r = np.stack([2.0 * delta[0], 3.0 * (h[0] * delta[1] + h[1] * delta[0]), 2.0 * delta[1]])
        m = np.linalg.solve(a, r)
        return _from_slopes("cubic_spline", t, v, scalar, m, None, extrapolation)

    if bc != "periodic":
        m = spline_slopes(t, v, bc)
        return _from_slopes("cubic_spline", t, v, scalar, m, None, extrapolation)
    # periodic: unknowns m[0..k-2] on a cycle; m[k-1] = m[0]
    n = k - 1
    lower = np.empty(n)
    diag = np.empty(n)
    upper = np.empty(n)
    hp = np.concatenate([h[-1:], h[:-1]])  # interval before each key, wrapping
    dp = np.concatenate([delta[-1:], delta[:-1]])
    lower[:] = h[:n]
    diag[:] = 2.0 * (hp + h[:n])
    upper[:] = hp
    rhs = 3.0 * (h[:n, None] * dp + hp[:, None] * delta[:n])
    m = np.empty_like(v)
    m[:n] = solve_cyclic(lower, diag, upper, rhs)
    m[-1] = m[0]
    return _from_slopes("cubic_spline", t, v, scalar, m, None, extrapolation)


def _kb_tangents(
    t: FloatArray, v: FloatArray, tension: float, continuity: float, bias: float
) -> tuple[FloatArray, FloatArray]:
    """Kochanek-Bartels in/out slopes (K, D) per second for non-uniform key times.

    The end keys get a phantom neighbour mirrored through them (same spacing, same step),
    so the end slope is (1 - tension) times the first (last) segment's slope.
    """
    k = t.shape[0]
    if k == 1:
        z = np.zeros_like(v)
        return z, z
    tp = np.concatenate([[2 * t[0] - t[1]], t, [2 * t[-1] - t[-2]]])
    vp = np.concatenate([2 * v[:1] - v[1:2], v, 2 * v[-1:] - v[-2:-1]])
    back = vp[1:-1] - vp[:-2]  # p_k - p_{k-1}
    fwd = vp[2:] - vp[1:-1]  # p_{k+1} - p_k
    span = (tp[2:] - tp[:-2])[:, None]  # t_{k+1} - t_{k-1}
    tc, cc, bc = 1.0 - tension, continuity, bias
    out = (tc * (1 + bc) * (1 + cc) / 2) * back + (tc * (1 - bc) * (1 - cc) / 2) * fwd
    inn = (tc * (1 + bc) * (1 - cc) / 2) * back + (tc * (1 - bc) * (1 + cc) / 2) * fwd
    # per-segment (uniform-parameter) tangents -> slopes per second, with the
    # Kochanek-Bartels adjustment for unequal neighbouring intervals
    return 2.0 * inn / span, 2.0 * out / span


def _check_parameter(name: str, value: float) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise curve_error(name, f"expected a number, found {value!r}", "a number", value) from None
    if not np.isfinite(x):
        raise curve_error(name, f"expected a finite number, found {x}", "a finite number", x)
    return x


def kochanek_bartels(
    times: ArrayLike,
    values: ArrayLike,
    tension: float = 0.0,
    continuity: float = 0.0,
    bias: float = 0.0,
    extrapolation: Extrapolation = "constant",
) -> Curve:
    """Kochanek-Bartels (TCB) spline through the keys.

    ``tension`` (1 tightens to zero slopes, -1 loosens), ``continuity`` (non-zero breaks
    the slope at keys: corners), ``bias`` (positive overshoots towards the next key,
    negative towards the previous one). All zero gives the Catmull-Rom curve.

    Args:
        times: key times (K,), seconds, strictly increasing, K >= 2.
        values: key values (K,) or (K, D).
        tension, continuity, bias: the three TCB parameters, usually in [-1, 1].
        extrapolation: mode, or (before, after) modes.
    """
    tension = _check_parameter("tension", tension)
    continuity = _check_parameter("continuity", continuity)
    bias = _check_parameter("bias", bias)
    t, v, scalar = _prepare(times, values, 2, "Kochanek-Bartels curve")
    m_in, m_out = _kb_tangents(t, v, tension, continuity, bias)
    return _from_slopes("kochanek_bartels", t, v, scalar, m_out, m_in, extrapolation)


def cardinal(
    times: ArrayLike,
    values: ArrayLike,
    tension: float = 0.5,
    extrapolation: Extrapolation = "constant",
) -> Curve:
    """Cardinal spline: slope (1 - tension) (p[k+1] - p[k-1]) / (t[k+1] - t[k-1]).

    Args:
        times: key times (K,), seconds, strictly increasing, K >= 2.
        values: key values (K,) or (K, D).
        tension: 0 gives Catmull-Rom, 1 gives zero slopes at every key.
        extrapolation: mode, or (before, after) modes.
    """
    tension = _check_parameter("tension", tension)
    t, v, scalar = _prepare(times, values, 2, "cardinal spline")
    _, m = _kb_tangents(t, v, tension, 0.0, 0.0)
    return _from_slopes("cardinal", t, v, scalar, m, None, extrapolation)


def catmull_rom(
    times: ArrayLike, values: ArrayLike, extrapolation: Extrapolation = "constant"
) -> Curve:
    """Catmull-Rom spline: slope (p[k+1] - p[k-1]) / (t[k+1] - t[k-1]) at every key.

    Args:
        times: key times (K,), seconds, strictly increasing, K >= 2.
        values: key values (K,) or (K, D).
        extrapolation: mode, or (before, after) modes.
    """
    t, v, scalar = _prepare(times, values, 2, "Catmull-Rom spline")
    _, m = _kb_tangents(t, v, 0.0, 0.0, 0.0)
    return _from_slopes("catmull_rom", t, v, scalar, m, None, extrapolation)


def monotone(
    times: ArrayLike, values: ArrayLike, extrapolation: Extrapolation = "constant"
) -> Curve:
    """Monotone cubic (Fritsch-Carlson / PCHIP): never leaves the range of its two keys.

    Matches :class:`scipy.interpolate.PchipInterpolator`. Flat keys stay flat, extremes
    stay at keys: no overshoot, the curve for feet that must not go through the floor.

    Args:
        times: key times (K,), seconds, strictly increasing, K >= 2.
        values: key values (K,) or (K, D).
        extrapolation: mode, or (before, after) modes.
    """
    t, v, scalar = _prepare(times, values, 2, "monotone curve")
    if t.shape[0] == 2:
        m = np.repeat(np.diff(v, axis=0) / (t[1] - t[0]), 2, axis=0)
    else:
        m = pchip_slopes(t, v)
    return _from_slopes("monotone", t, v, scalar, m, None, extrapolation)
