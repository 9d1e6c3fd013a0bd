"""The Bézier time solve: which curve parameter u gives the time t, then the value.

A Bézier segment of an F-curve is a parametric curve (x(u), y(u)), u in [0, 1]; its value
at time t is y(u) where x(u) = t. :class:`BezierSegments` holds every segment's
polynomials and evaluates values and time derivatives at once; x(u) is solved by Newton
steps from a per-segment table of u, inside a bisection bracket where Newton alone would
not settle (flat spots of x(u)).
"""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
from numpy.typing import NDArray

__all__ = ["BezierSegments", "solve_bezier_param"]

FloatArray: TypeAlias = NDArray[np.float64]

_TABLE = 16  # intervals of the per-segment table of u(s) that starts Newton


def solve_bezier_param(
    s: FloatArray,
    a1: FloatArray,
    a2: FloatArray,
    a3: FloatArray,
    table: FloatArray | None = None,
) -> FloatArray:
    """Roots u in [0, 1] of ``a3 u^3 + a2 u^2 + a1 u = s``, monotone in u; flat arrays.

    Starts from ``table`` ((n, _TABLE + 1): u at s = 0, 1/_TABLE, ..., 1, interpolated)
    or from u = s, takes three Newton steps, and what has not settled then (flat spots of
    x(u)) goes on with Newton steps kept inside a bisection bracket.
    """
    if table is None:
        u = s.copy()
    else:
        pos = s * _TABLE
        j = np.minimum(pos.astype(np.intp), _TABLE - 1)
        rows = np.arange(s.size) * (_TABLE + 1) + j
        flat = table.reshape(-1)
        lo, hi = flat[rows], flat[rows + 1]
        u = lo + (pos - j) * (hi - lo)
    step = np.zeros_like(s)
    fp = np.ones_like(s)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for _ in range(3):
            f = ((a3 * u + a2) * u + a1) * u - s
            fp = (3.0 * a3 * u + 2.0 * a2) * u + a1
            step = f / fp
            u = np.clip(u - step, 0.0, 1.0)
        # Newton's error after a step is about step^2 f'' / (2 f')
        settled = (fp > 1e-6) & (step * step * np.abs(6.0 * a3 * u + 2.0 * a2) <= 2e-14 * fp)
    rest = np.flatnonzero(~settled)
    if rest.size:
        u[rest] = _bracketed_newton(s[rest], a1[rest], a2[rest], a3[rest])
    return u


def _bracketed_newton(s: FloatArray, a1: FloatArray, a2: FloatArray, a3: FloatArray) -> FloatArray:
    u = np.clip(s, 0.0, 1.0)
    lo = np.zeros_like(s)
    hi = np.ones_like(s)
    active = np.arange(s.size)
    for _ in range(100):
        uu, ss = u[active], s[active]
        c1, c2, c3 = a1[active], a2[active], a3[active]
        f = ((c3 * uu + c2) * uu + c1) * uu - ss
        fp = (3.0 * c3 * uu + 2.0 * c2) * uu + c1
        below = f < 0.0
        lo_a = np.where(below, uu, lo[active])
        hi_a = np.where(below, hi[active], uu)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            step = f / fp
        un = uu - step
        bad = ~((un > lo_a) & (un < hi_a))
        un = np.where(bad, 0.5 * (lo_a + hi_a), un)
        done = (f == 0.0) | (hi_a - lo_a <= 4e-16) | (~bad & (np.abs(step) <= 4e-16))
        u[active] = np.where(done & (f == 0.0), uu, un)
        lo[active], hi[active] = lo_a, hi_a
        active = active[~done]
        if active.size == 0:
            break
    return u


class BezierSegments:
    """The Bézier segments between K keys of D components, in double precision.

    Built from the key times (K,), values (K, D) and handle points (K, D, 2); handles
    longer than their segment are shortened keeping their direction (as Blender does), so
    that every segment is a function of time.
    """

    def __init__(self, t: FloatArray, v: FloatArray, hl: FloatArray, hr: FloatArray) -> None:
        self.dim = v.shape[1]
        self._dur = np.diff(t)
        x1, x4 = t[:-1, None], t[1:, None]
        y1, y4 = v[:-1], v[1:]
        x2, y2 = hr[:-1, :, 0].copy(), hr[:-1, :, 1].copy()
        x3, y3 = hl[1:, :, 0].copy(), hl[1:, :, 1].copy()
        length = x4 - x1
        len1 = np.abs(x1 - x2)
        len2 = np.abs(x4 - x3)
        with np.errstate(divide="ignore", invalid="ignore"):
            m = len1 > length
            fac = np.where(m, length / np.where(m, len1, 1.0), 1.0)
            x2, y2 = x1 - fac * (x1 - x2), y1 - fac * (y1 - y2)
            m = len2 > length
            fac = np.where(m, length / np.where(m, len2, 1.0), 1.0)
            x3, y3 = x4 - fac * (x4 - x3), y4 - fac * (y4 - y3)
        p1 = (x2 - x1) / length
        p2 = (x3 - x1) / length
        # per segment and component: x(u) = L (a1 u + a2 u^2 + a3 u^3), y(u) = sum c_i u^i
        a2 = 3.0 * (p2 - 2.0 * p1)
        a3 = 1.0 + 3.0 * (p1 - p2)
        self._coef = np.stack(
            [
                3.0 * p1,
                a2,
                a3,
                y1,
                3.0 * (y2 - y1),
                3.0 * (y1 - 2.0 * y2 + y3),
                y4 - y1 + 3.0 * (y2 - y3),
            ]
        )  # (7, K-1, D)
        # handles at a third of the segment (auto handles with continuous acceleration,
        # vector handles) make the time nearly linear in u: one Newton step from u = s
        x_linear = (np.abs(a2) <= 1e-9) & (np.abs(a3) <= 1e-9)
        # where it is not: a table of u at evenly spaced s, to start Newton close
        curved = np.flatnonzero(~x_linear.ravel())
        self._row_table = np.full(x_linear.size, -1, dtype=np.intp)
        self._row_table[curved] = np.arange(curved.size)
        grid = np.linspace(0.0, 1.0, _TABLE + 1)
        rows = curved.size
        c1, c2, c3 = (self._coef[i].ravel()[curved] for i in range(3))
        self._u_table = solve_bezier_param(
            np.tile(grid, rows),
            np.repeat(c1, _TABLE + 1),
            np.repeat(c2, _TABLE + 1),
            np.repeat(c3, _TABLE + 1),
        ).reshape(rows, _TABLE + 1)

    def evaluate(self, seg: NDArray[np.intp], x: FloatArray, order: int) -> FloatArray:
        """Values or time derivatives (n, D) of order 0 to 2 at normalized times ``x``
        (n,) in [0, 1] of segments ``seg`` (n,), per time unit**order."""
        a1, a2, a3, c0, c1, c2, c3 = np.take(self._coef, seg, axis=1)  # each (n, D)
        s = np.broadcast_to(np.clip(x, 0.0, 1.0)[:, None], a1.shape)
        with np.errstate(divide="ignore", invalid="ignore"):  # one Newton step from u = s
            u = s - (((a3 * s + a2) * s + a1) * s - s) / ((3.0 * a3 * s + 2.0 * a2) * s + a1)
        curved = np.zeros(0, dtype=np.intp)
        if self._u_table.size:
            rows = self._row_table[seg[:, None] * self.dim + np.arange(self.dim)].ravel()
            curved = np.flatnonzero(rows >= 0)
        if curved.size:
            u = u.copy()
            flat = u.reshape(-1)
            flat[curved] = solve_bezier_param(
                s.ravel()[curved],
                a1.ravel()[curved],
                a2.ravel()[curved],
                a3.ravel()[curved],
                self._u_table[rows[curved]],
            )
        if order == 0:
            return ((c3 * u + c2) * u + c1) * u + c0
        dur = self._dur[seg][:, None]
        xp = ((3.0 * a3 * u + 2.0 * a2) * u + a1) * dur
        yp = (3.0 * c3 * u + 2.0 * c2) * u + c1
        with np.errstate(divide="ignore", invalid="ignore"):
            if order == 1:
                return yp / xp
            xpp = (6.0 * a3 * u + 2.0 * a2) * dur
            ypp = 6.0 * c3 * u + 2.0 * c2
            return (ypp * xp - yp * xpp) / (xp * xp * xp)
