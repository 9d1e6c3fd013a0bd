"""The small rotation maths that the retargeting kernel (:mod:`animkit.mocap._kernel`)
inlines: Rodrigues' formula, the left Jacobian of the rotation exponential and its inverse,
the rotation log, and the accumulation of a joint's rows into its normal equations.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

__all__ = ["accumulate", "left_jacobian", "log_rotation", "rodrigues"]


@numba.njit(cache=True, nogil=True)
def rodrigues(w0: float, w1: float, w2: float, out: Any) -> None:  # pragma: no cover
    """out (3, 3) = exp([w]) for the rotation vector w."""
    t2 = w0 * w0 + w1 * w1 + w2 * w2
    t = math.sqrt(t2)
    if t < 1e-5:
        a = 1.0 - t2 / 6.0
        b = 0.5 - t2 / 24.0
    else:
        a = math.sin(t) / t
        b = (1.0 - math.cos(t)) / t2
    out[0, 0] = 1.0 - b * (w1 * w1 + w2 * w2)
    out[1, 1] = 1.0 - b * (w0 * w0 + w2 * w2)
    out[2, 2] = 1.0 - b * (w0 * w0 + w1 * w1)
    out[0, 1] = b * w0 * w1 - a * w2
    out[1, 0] = b * w0 * w1 + a * w2
    out[0, 2] = b * w0 * w2 + a * w1
    out[2, 0] = b * w0 * w2 - a * w1
    out[1, 2] = b * w1 * w2 - a * w0
    out[2, 1] = b * w1 * w2 + a * w0


@numba.njit(cache=True, nogil=True)
def left_jacobian(w: Any, out: Any, inverse: bool) -> None:  # pragma: no cover
    """out (3, 3): the left Jacobian of SO(3) at the rotation vector w, or its inverse."""
    t2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    t = math.sqrt(t2)
    if inverse:
        a = -0.5
        b = 1.0 / 12.0 if t < 1e-4 else 1.0 / t2 - (1.0 + math.cos(t)) / (2.0 * t * math.sin(t))
    else:
        if t < 1e-4:
            a, b = 0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0
        else:
            a, b = (1.0 - math.cos(t)) / t2, (t - math.sin(t)) / (t2 * t)
    k = np.empty((3, 3))
    k[0, 0], k[0, 1], k[0, 2] = 0.0, -w[2], w[1]
    k[1, 0], k[1, 1], k[1, 2] = w[2], 0.0, -w[0]
    k[2, 0], k[2, 1], k[2, 2] = -w[1], w[0], 0.0
    for i in range(3):
        for j in range(3):
            kk = k[i, 0] * k[0, j] + k[i, 1] * k[1, j] + k[i, 2] * k[2, j]
            out[i, j] = (1.0 if i == j else 0.0) + a * k[i, j] + b * kk


@numba.njit(cache=True, nogil=True)
def log_rotation(e: Any, out: Any) -> None:  # pragma: no cover
    """out (3,) = log(e), the rotation vector of the rotation matrix e (3, 3), |out| <= pi."""
    c = 0.5 * (e[0, 0] + e[1, 1] + e[2, 2] - 1.0)
    c = min(1.0, max(-1.0, c))
    v0, v1, v2 = e[2, 1] - e[1, 2], e[0, 2] - e[2, 0], e[1, 0] - e[0, 1]
    s = 0.5 * math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    t = math.atan2(s, c)
    if c > -0.9:
        f = 0.5 + t * t / 12.0 if t < 1e-4 else 0.5 * t / s
        out[0], out[1], out[2] = f * v0, f * v1, f * v2
        return
    # near a half turn: the axis from the symmetric part, (e + e^T)/2 - c I = (1 - c) a a^T
    i = 0
    for d in range(1, 3):
        if e[d, d] > e[i, i]:
            i = d
    one = 1.0 - c
    a = np.empty(3)
    a[i] = math.sqrt(max((e[i, i] - c) / one, 0.0))
    for d in range(3):
        if d != i:
            a[d] = 0.5 * (e[i, d] + e[d, i]) / (one * a[i])
    if a[0] * v0 + a[1] * v1 + a[2] * v2 < 0.0:
        a = -a
    n = math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    for d in range(3):
        out[d] = t * a[d] / n


@numba.njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def accumulate(
    rows_t: Any, res: Any, m: int, cols: Any, n: int, h: Any, g: Any
) -> None:  # pragma: no cover
    """Add rows^T rows (upper triangle) and rows^T res into h, g at ``cols``, for the m
    rows stored transposed in rows_t (n, m)."""
    for a in range(n):
        ca = cols[a]
        ra = rows_t[a]
        ga = 0.0
        for k in range(m):
            ga += ra[k] * res[k]
        g[ca] += ga
        ha = h[ca]
        for b in range(a, n):
            rb = rows_t[b]
            s = 0.0
            for k in range(m):
                s += ra[k] * rb[k]
            ha[cols[b]] += s
