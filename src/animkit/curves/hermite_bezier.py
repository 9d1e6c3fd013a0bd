"""Hermite segments as Bézier segments: the same cubic, written with handles.

A cubic Hermite segment from ``(t0, v0)`` with slope ``m0`` to ``(t1, v1)`` with slope
``m1`` is the cubic Bézier segment whose inner control points lie a third of the way
along the segment: ``(t0 + h/3, v0 + m0 h/3)`` and ``(t1 - h/3, v1 - m1 h/3)`` with
``h = t1 - t0`` (Farin, *Curves and Surfaces for CAGD*, 5th ed., section 7.1). Because
the handles' times are at thirds, the Bézier time map is the identity and the two forms
agree exactly; this is how a Hermite key becomes an F-curve key with free handles.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from animkit.curves.piecewise import PiecewiseCubic, catmull_rom
from animkit.typing import FloatArray

__all__ = ["bezier_handle", "fill_tangents"]


def bezier_handle(time: float, value: FloatArray, slope: FloatArray, dt: float) -> FloatArray:
    """The handle of a key at ``time`` with ``value`` (scalar or (D,)) towards a segment
    of signed length ``dt`` seconds (> 0: the right handle, < 0: the left one) for the
    Hermite ``slope`` (value units per second, the value's shape).

    Returns:
        ``value.shape + (2,)``: (time, value) per component, seconds and value units.
    """
    v = np.asarray(value, dtype=np.float64)
    out = np.empty((*v.shape, 2))
    out[..., 0] = time + dt / 3.0
    out[..., 1] = v + np.asarray(slope, dtype=np.float64) * dt / 3.0
    return out


def fill_tangents(
    t: FloatArray,
    v: FloatArray,
    m_in: FloatArray,
    m_out: FloatArray,
    given: NDArray[np.bool_],
) -> tuple[FloatArray, FloatArray]:
    """Hermite slopes for every key: those given, Catmull-Rom slopes for the others.

    Args:
        t: key times (K,), seconds, strictly increasing.
        v: key values (K,) or (K, D).
        m_in, m_out: slopes arriving and leaving, per second, ``v.shape`` (any values
            where not given).
        given: (K,) which keys give their slopes.

    Returns:
        (in, out) slopes, ``v.shape``; the last key's missing slope is the one arriving.
    """
    if given.all():
        return m_in, m_out
    spline = catmull_rom(t, v)
    assert isinstance(spline, PiecewiseCubic)
    auto = np.array(spline.out_tangents)
    auto[-1] = np.asarray(spline.in_tangents)[-1]  # the slope arriving at the last key
    missing = ~given
    m_in, m_out = m_in.copy(), m_out.copy()
    m_in[missing] = auto[missing]
    m_out[missing] = auto[missing]
    return m_in, m_out
