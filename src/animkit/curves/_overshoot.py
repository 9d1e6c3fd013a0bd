"""The overshoot report: where a curve leaves the value range of a segment's two keys."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import brentq

from animkit.curves.base import FloatArray, Overshoot

if TYPE_CHECKING:
    from animkit.curves.base import Curve

__all__ = ["find_overshoot", "sampled_extrema"]

_SAMPLES = 129


def sampled_extrema(curve: Curve, segment: int) -> tuple[FloatArray, FloatArray]:
    """Interior extremes of a segment, for curves without a closed form.

    The slope is sampled on a fine grid; every sign change of a component's slope is
    refined to its root with Brent's method. Returns candidate times (M,) and the
    curve's values there (M, D).
    """
    t0 = float(curve.times[segment])
    t1 = float(curve.times[segment + 1])
    grid = np.linspace(t0, t1, _SAMPLES)
    slope = curve._eval(grid, 1)
    found: list[float] = []
    for comp in range(curve.dim):
        s = slope[:, comp]
        change = np.flatnonzero(np.sign(s[:-1]) * np.sign(s[1:]) < 0)
        for i in change:
            a, b = float(grid[i]), float(grid[i + 1])

            def f(x: float, c: int = comp) -> float:
                return float(curve._eval(np.array([x]), 1)[0, c])

            found.append(float(brentq(f, a, b, xtol=1e-14, rtol=4 * np.finfo(float).eps)))
        # slope exactly zero at a grid point between non-zero slopes of opposite sign
        zero = np.flatnonzero(s[1:-1] == 0.0) + 1
        found.extend(float(grid[i]) for i in zero if s[i - 1] * s[i + 1] < 0)
    times = np.array(sorted(set(found)), dtype=np.float64)
    return times, curve._eval(times, 0) if times.size else np.zeros((0, curve.dim))


def find_overshoot(curve: Curve, tolerance: float) -> list[Overshoot]:
    """Every segment's extreme excursion outside the range of its two keys (see
    :meth:`Curve.overshoot`)."""
    keys = curve._keys
    report: list[Overshoot] = []
    for seg in range(curve.times.shape[0] - 1):
        times, vals = curve._segment_extrema(seg)
        if times.size == 0:
            continue
        lo = np.minimum(keys[seg], keys[seg + 1])
        hi = np.maximum(keys[seg], keys[seg + 1])
        for comp in range(curve.dim):
            v = vals[:, comp]
            above = v - hi[comp]
            i = int(np.argmax(above))
            if above[i] > tolerance:
                report.append(Overshoot(seg, float(times[i]), float(v[i]), float(above[i]), comp))
            below = lo[comp] - v
            i = int(np.argmax(below))
            if below[i] > tolerance:
                report.append(Overshoot(seg, float(times[i]), float(v[i]), float(below[i]), comp))
    report.sort(key=lambda r: (r.segment, r.time, r.component))
    return report
