"""Arc-length parameterisation of a 3-D curve, for :class:`~animkit.scenegraph.FollowPath`.

The arc length ``s(u) = ∫ |c'(v)| dv`` of a curve ``c`` (an :class:`animkit.curves.Curve`
with 3 components, parameter ``u`` over its key domain) is tabulated by Gauss–Legendre
quadrature of the curve's own derivative on sub-intervals of every key interval, and
inverted by safeguarded Newton steps, so ``u(s)`` is accurate to about 1e-12 of the length.
"""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.curves import Curve
from animkit.errors import InputError

FloatArray: TypeAlias = NDArray[np.float64]

_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(10)


class ArcLength:
    """The arc-length table of a curve with values (K, 3).

    Args:
        curve: the path; its parameter runs over ``curve.domain`` (the key times).
        subdivisions: sub-intervals per key interval of the quadrature table.

    Attributes:
        curve: the path.
        length: the total arc length, in the curve's units.
    """

    def __init__(self, curve: Curve, subdivisions: int = 16) -> None:
        if not isinstance(curve, Curve) or curve.dim != 3 or curve.is_scalar:
            raise InputError(
                f"path: expected a curve with 3 components (animkit.curves), found {curve!r}"
            )
        if not isinstance(subdivisions, int) or subdivisions < 1:
            raise InputError(f"path.subdivisions: expected an int >= 1, found {subdivisions!r}")
        self.curve = curve
        knots = curve.times
        frac = np.linspace(0.0, 1.0, subdivisions + 1)[:-1]
        starts = (knots[:-1, None] + np.diff(knots)[:, None] * frac).ravel()
        self._u = np.append(starts, knots[-1])  # (N + 1,)
        pieces = self._integral(self._u[:-1], self._u[1:])
        self._s = np.concatenate([[0.0], np.cumsum(pieces)])
        self.length = float(self._s[-1])
        if not self.length > 0.0:
            raise InputError("path: expected a curve of non-zero length, found length 0")

    def speed(self, u: FloatArray) -> FloatArray:
        """|c'(u)| (...,), length units per unit of parameter."""
        return np.linalg.norm(self.curve.derivative(u), axis=-1)

    def _integral(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """∫_a^b |c'| (...,) by 10-point Gauss–Legendre."""
        half = 0.5 * (b - a)
        mid = 0.5 * (b + a)
        pts = mid[..., None] + half[..., None] * _NODES
        return half * np.sum(self.speed(pts) * _WEIGHTS, axis=-1)

    def arc_length(self, u: ArrayLike) -> FloatArray:
        """s(u) (...,) for parameters ``u`` (...,) inside the curve's domain."""
        uu = np.clip(np.asarray(u, dtype=np.float64), self._u[0], self._u[-1])
        i = np.clip(np.searchsorted(self._u, uu, side="right") - 1, 0, len(self._u) - 2)
        return self._s[i] + self._integral(self._u[i], uu)

    def parameter(self, s: ArrayLike) -> FloatArray:
        """u(s) (...,): the parameter at arc length ``s`` (clipped to [0, length])."""
        ss = np.clip(np.asarray(s, dtype=np.float64), 0.0, self.length)
        i = np.clip(np.searchsorted(self._s, ss, side="right") - 1, 0, len(self._s) - 2)
        lo, hi = self._u[i], self._u[i + 1]
        s_lo, s_hi = self._s[i], self._s[i + 1]
        span = np.where(s_hi > s_lo, s_hi - s_lo, 1.0)
        u = lo + (hi - lo) * (ss - s_lo) / span
        for _ in range(8):
            err = s_lo + self._integral(lo, u) - ss
            step = err / np.maximum(self.speed(u), 1e-300)
            u = np.clip(u - step, lo, hi)
        return u

    def point(self, s: ArrayLike) -> FloatArray:
        """Positions (..., 3) at arc lengths ``s`` (...,)."""
        return self.curve(self.parameter(s))
