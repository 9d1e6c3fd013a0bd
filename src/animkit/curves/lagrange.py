"""The interpolating polynomial through all keys, in the stable barycentric form.

K keys give one polynomial of degree K - 1. It is smooth, and it wiggles: through
equispaced keys a high degree polynomial swings far outside the keys near the ends
(Runge's phenomenon; C. Runge, 1901), the reason animation prefers splines. The
barycentric form (second kind; Berrut and Trefethen, SIAM Review 46(3), 2004) evaluates
it stably and without warnings, even at the keys.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from animkit.curves._validate import check_times, check_values
from animkit.curves.base import Curve, Extrapolation
from animkit.typing import FloatArray

__all__ = ["Lagrange", "lagrange"]


class Lagrange(Curve):
    """Polynomial interpolation through every key (degree K - 1), barycentric form.

    Derivatives of any order come from the derivative of the barycentric form at
    general times and from the differentiation matrix at the keys themselves.
    """

    def __init__(
        self, times: FloatArray, values: FloatArray, scalar: bool, extrapolation: Extrapolation
    ) -> None:
        super().__init__(times, values, scalar, extrapolation)
        x = times
        # weights 1 / prod(x_j - x_m), from sums of logarithms and normalised by the
        # largest: no overflow or underflow for many keys (any common scale cancels)
        diff = x[:, None] - x[None, :]
        np.fill_diagonal(diff, 1.0)
        log_w = -np.log(np.abs(diff)).sum(axis=1)
        sign = np.where((diff < 0).sum(axis=1) % 2 == 1, -1.0, 1.0)
        self._w = sign * np.exp(log_w - log_w.max())
        # differentiation matrix at the keys: p'(x_i) = sum_j D_ij y_j
        dmat = (self._w[None, :] / self._w[:, None]) / diff
        np.fill_diagonal(dmat, 0.0)
        np.fill_diagonal(dmat, -dmat.sum(axis=1))
        self._dmat = dmat
        self._node_derivs = [values]

    def _at_keys(self, order: int) -> FloatArray:
        """The ``order``-th derivative at every key, (K, D), by the differentiation matrix."""
        while len(self._node_derivs) <= order:
            self._node_derivs.append(self._dmat @ self._node_derivs[-1])
        return self._node_derivs[order]

    def _eval(self, u: FloatArray, order: int) -> FloatArray:
        x, y, w = self._times, self._keys, self._w
        k = x.shape[0]
        n = u.shape[0]
        if order >= k:
            return np.zeros((n, self.dim))
        diff = u[:, None] - x[None, :]  # (N, K)
        exact = diff == 0.0
        hit = exact.any(axis=1)
        out = np.empty((n, self.dim))
        if hit.any():
            node = np.argmax(exact[hit], axis=1)
            out[hit] = self._at_keys(order)[node]
        off = ~hit
        if off.any():
            d = diff[off]
            a = w[None, :] / d  # (M, K)
            denom = a.sum(axis=1)[:, None]
            # P_j = p^(j) / j! = sum_m a_m Q_m^(j) / sum_m a_m, with Q^(0)_m = y_m and
            # Q^(j)_m = (P_(j-1) - Q^(j-1)_m) / (u - x_m): divided differences at u
            q = np.broadcast_to(y[None, :, :], (d.shape[0], k, self.dim))
            p = (a @ y) / denom
            for _ in range(order):
                q = (p[:, None, :] - q) / d[:, :, None]
                p = np.einsum("mk,mkd->md", a, q) / denom
            out[off] = p * math.factorial(order)
        return out


def lagrange(
    times: ArrayLike, values: ArrayLike, extrapolation: Extrapolation = "constant"
) -> Curve:
    """The polynomial of degree K - 1 through all K keys (as SciPy's
    :class:`~scipy.interpolate.BarycentricInterpolator`).

    Args:
        times: key times (K,), seconds, strictly increasing.
        values: key values (K,) or (K, D).
        extrapolation: mode, or (before, after) modes ("linear" continues the end slope;
            the polynomial itself is not extended).
    """
    t = check_times(times, minimum=1, kind="Lagrange polynomial")
    v = check_values(values, t.shape[0])
    return Lagrange(t, v, np.ndim(values) == 1, extrapolation)
