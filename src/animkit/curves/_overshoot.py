"""The overshoot report: where a curve leaves the value range of a segment's two keys."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from animkit.curves.base import Overshoot
from animkit.typing import FloatArray

if TYPE_CHECKING:
    from animkit.curves.base import Curve

__all__ = ["Extrema", "find_overshoot", "sampled_extrema"]

_SAMPLES = 129

#: candidate extremes: segment (M,), component (M,), time (M,), value (M,)
Extrema = tuple[NDArray[np.intp], NDArray[np.intp], FloatArray, FloatArray]


def sampled_extrema(curve: Curve) -> Extrema:
    """Interior extremes of every segment, for curves without a closed form.

    Each segment's slope is sampled on a fine grid; every sign change of a component's
    slope is refined to its root with Brent's method.
    """
    from scipy.optimize import brentq  # on first use: its import costs a second

    segs: list[int] = []
    comps: list[int] = []
    times: list[float] = []
    for seg in range(curve.times.shape[0] - 1):
        grid = np.linspace(float(curve.times[seg]), float(curve.times[seg + 1]), _SAMPLES)
        slope = curve._eval(grid, 1)
        for comp in range(curve.dim):
            s = slope[:, comp]

            def f(x: float, c: int = comp) -> float:
                return float(curve._eval(np.array([x]), 1)[0, c])

            for i in np.flatnonzero(np.sign(s[:-1]) * np.sign(s[1:]) < 0):
                a, b = float(grid[i]), float(grid[i + 1])
                times.append(float(brentq(f, a, b, xtol=1e-14, rtol=4 * np.finfo(float).eps)))
                segs.append(seg)
                comps.append(comp)
            # the slope exactly zero on a grid point, between slopes of opposite sign
            for i in np.flatnonzero(s[1:-1] == 0.0) + 1:
                if s[i - 1] * s[i + 1] < 0:
                    times.append(float(grid[i]))
                    segs.append(seg)
                    comps.append(comp)
    t = np.array(times, dtype=np.float64)
    comp_idx = np.array(comps, dtype=np.intp)
    values = curve._eval(t, 0)[np.arange(t.shape[0]), comp_idx] if t.size else np.zeros(0)
    return np.array(segs, dtype=np.intp), comp_idx, t, values


def _strongest(keys: NDArray[np.intp], amount: FloatArray, tolerance: float) -> NDArray[np.intp]:
    """Indices of the largest ``amount`` > ``tolerance`` within each group of ``keys``."""
    idx = np.flatnonzero(amount > tolerance)
    if idx.size == 0:
        return idx
    order = idx[np.lexsort((-amount[idx], keys[idx]))]
    first = np.ones(order.shape[0], dtype=bool)
    first[1:] = keys[order[1:]] != keys[order[:-1]]
    return order[first]


def find_overshoot(curve: Curve, tolerance: float) -> list[Overshoot]:
    """Every segment's extreme excursion outside the range of its two keys (see
    :meth:`Curve.overshoot`)."""
    seg, comp, t, v = curve._extrema()
    if t.size == 0:
        return []
    keys = curve._keys
    lo = np.minimum(keys[:-1], keys[1:])[seg, comp]
    hi = np.maximum(keys[:-1], keys[1:])[seg, comp]
    group = seg * curve.dim + comp
    picked = np.concatenate(
        [_strongest(group, v - hi, tolerance), _strongest(group, lo - v, tolerance)]
    )
    report = [
        Overshoot(
            int(seg[i]),
            float(t[i]),
            float(v[i]),
            float(max(v[i] - hi[i], lo[i] - v[i])),
            int(comp[i]),
        )
        for i in picked
    ]
    report.sort(key=lambda r: (r.segment, r.time, r.component))
    return report
