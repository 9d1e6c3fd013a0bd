"""Tridiagonal and cyclic tridiagonal solves for spline slopes (compiled, O(K))."""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from animkit.skeleton.compiling import first_call, use_compiled
from animkit.typing import FloatArray

__all__ = [
    "pchip_slopes",
    "solve_cyclic",
    "solve_tridiagonal",
    "spline_slopes",
    "spline_slopes_reference",
]


@numba.njit(cache=True, nogil=True, boundscheck=False, error_model="numpy")
def _thomas(lower: FloatArray, diag: FloatArray, upper: FloatArray, rhs: FloatArray) -> FloatArray:
    n = diag.shape[0]
    d = rhs.shape[1]
    cp = np.empty(n)
    x = np.empty((n, d))
    beta = diag[0]
    cp[0] = upper[0] / beta
    for k in range(d):
        x[0, k] = rhs[0, k] / beta
    for i in range(1, n):
        beta = diag[i] - lower[i] * cp[i - 1]
        cp[i] = upper[i] / beta
        for k in range(d):
            x[i, k] = (rhs[i, k] - lower[i] * x[i - 1, k]) / beta
    for i in range(n - 2, -1, -1):
        for k in range(d):
            x[i, k] -= cp[i] * x[i + 1, k]
    return x


def solve_tridiagonal(
    lower: FloatArray, diag: FloatArray, upper: FloatArray, rhs: FloatArray
) -> FloatArray:
    """Solve the tridiagonal system for ``rhs`` (n, D); returns (n, D).

    Row i reads ``lower[i] x[i-1] + diag[i] x[i] + upper[i] x[i+1] = rhs[i]``
    (``lower[0]`` and ``upper[-1]`` are ignored). No pivoting: the spline systems that
    call it are diagonally dominant, or (not-a-knot ends) become so after one step.
    """
    return _thomas(lower, diag, upper, np.ascontiguousarray(rhs))


def solve_cyclic(
    lower: NDArray[np.floating],
    diag: NDArray[np.floating],
    upper: NDArray[np.floating],
    rhs: NDArray[np.floating],
) -> NDArray[np.floating]:
    """Solve the cyclic tridiagonal system for ``rhs`` (n, D); returns (n, D).

    Row i reads ``lower[i] x[i-1] + diag[i] x[i] + upper[i] x[i+1] = rhs[i]`` with the
    indices taken modulo n: ``lower[0]`` couples row 0 to x[n-1] and ``upper[-1]`` row
    n-1 to x[0]. Sherman-Morrison with the corners as the rank-one update
    ``u v^T``, u = (lower[0], 0, ..., upper[-1]) and v = (1, 0, ..., 1).

    The arithmetic follows the dtype of the inputs, float64 or float32: both
    eliminations run in double precision and are rounded to the dtype, the correction
    is computed in the dtype. For float32 inputs this is Blender's
    ``BLI_tridiagonal_solve_cyclic`` (blenlib ``math_solvers.cc``) operation by operation,
    which the F-curve handles of ``precision="blender"`` rely on. A singular system
    gives non-finite entries (never an exception): the caller checks.
    """
    dtype = np.result_type(lower, diag, upper, rhs)
    n = diag.shape[0]
    with np.errstate(all="ignore"):
        if n == 1:
            one: NDArray[np.floating] = (rhs / (lower + diag + upper)[:, None]).astype(dtype)
            return one
        if n == 2:  # both neighbours are the other unknown
            lo = np.array([0.0, lower[1] + upper[1]], dtype=dtype)
            up = np.array([lower[0] + upper[0], 0.0], dtype=dtype)
            return _thomas_as(lo, diag, up, rhs, dtype)
        a0, cn = lower[0], upper[-1]
        if a0 == 0.0 and cn == 0.0:
            return _thomas_as(lower, diag, upper, rhs, dtype)
        d = np.array(diag, dtype=dtype)
        d[0] = d[0] - a0
        d[-1] = d[-1] - cn
        u = np.zeros((n, 1), dtype=dtype)
        u[0, 0], u[-1, 0] = a0, cn
        z = _thomas_as(lower, d, upper, u, dtype)
        x = _thomas_as(lower, d, upper, rhs, dtype)
        coeff = (x[0] + x[-1]) / (1 + z[0, 0] + z[-1, 0])
        out: NDArray[np.floating] = x - coeff[None, :] * z
    return out


def _thomas_as(
    lower: NDArray[np.floating],
    diag: NDArray[np.floating],
    upper: NDArray[np.floating],
    rhs: NDArray[np.floating],
    dtype: np.dtype[np.floating],
) -> NDArray[np.floating]:
    """The double-precision elimination of inputs of any float dtype, rounded to ``dtype``."""

    def f64(a: NDArray[np.floating]) -> FloatArray:
        return np.ascontiguousarray(a, dtype=np.float64)

    x: NDArray[np.floating] = _thomas(f64(lower), f64(diag), f64(upper), f64(rhs)).astype(dtype)
    return x


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _spline_slopes(x: FloatArray, y: FloatArray, bc: int) -> FloatArray:
    k = x.shape[0]
    d = y.shape[1]
    lower = np.empty(k)
    diag = np.empty(k)
    upper = np.empty(k)
    rhs = np.empty((k, d))
    for i in range(1, k - 1):
        h0 = x[i] - x[i - 1]
        h1 = x[i + 1] - x[i]
        lower[i] = h1
        diag[i] = 2.0 * (h0 + h1)
        upper[i] = h0
        for j in range(d):
            d0 = (y[i, j] - y[i - 1, j]) / h0
            d1 = (y[i + 1, j] - y[i, j]) / h1
            rhs[i, j] = 3.0 * (h1 * d0 + h0 * d1)
    h0 = x[1] - x[0]
    h1 = x[2] - x[1]
    hl = x[k - 1] - x[k - 2]  # last interval
    hp = x[k - 2] - x[k - 3]  # the one before it
    lower[0] = 0.0
    upper[k - 1] = 0.0
    if bc < 2:  # natural (zero second derivative) or clamped (zero slope) ends
        natural = 1.0 if bc == 0 else 0.0
        diag[0] = diag[k - 1] = 1.0 + natural
        upper[0] = lower[k - 1] = natural
        for j in range(d):
            rhs[0, j] = natural * 3.0 * (y[1, j] - y[0, j]) / h0
            rhs[k - 1, j] = natural * 3.0 * (y[k - 1, j] - y[k - 2, j]) / hl
    else:  # not-a-knot
        s0 = x[2] - x[0]
        diag[0] = h1
        upper[0] = s0
        s1 = x[k - 1] - x[k - 3]
        lower[k - 1] = s1
        diag[k - 1] = hp
        for j in range(d):
            d0 = (y[1, j] - y[0, j]) / h0
            d1 = (y[2, j] - y[1, j]) / h1
            rhs[0, j] = ((h0 + 2.0 * s0) * h1 * d0 + h0 * h0 * d1) / s0
            e0 = (y[k - 2, j] - y[k - 3, j]) / hp
            e1 = (y[k - 1, j] - y[k - 2, j]) / hl
            rhs[k - 1, j] = (hl * hl * e0 + (2.0 * s1 + hl) * hp * e1) / s1
    return _thomas(lower, diag, upper, rhs)


_BC_CODES = {"natural": 0, "clamped": 1, "not-a-knot": 2}


def spline_slopes(x: FloatArray, y: FloatArray, bc: str) -> FloatArray:
    """Key slopes (K, D) of the C2 cubic spline with ``bc`` "natural", "clamped" or
    "not-a-knot", for K >= 4 keys (K, D) at times ``x`` (K,)."""
    y = np.ascontiguousarray(y)
    if use_compiled(_spline_slopes, max(y.size, 256), 1 << 12, 1 << 16):
        return first_call(_spline_slopes, x, y, _BC_CODES[bc])
    return spline_slopes_reference(x, y, bc)


def spline_slopes_reference(x: FloatArray, y: FloatArray, bc: str) -> FloatArray:
    """Plain-numpy :func:`spline_slopes`, equal to the kernel bit for bit (the same
    operations in the same order); what a first run uses while the kernel is cold."""
    k = x.shape[0]
    d = y.shape[1]
    lower = np.empty(k)
    diag = np.empty(k)
    upper = np.empty(k)
    rhs = np.empty((k, d))
    h0 = x[1:-1] - x[:-2]
    h1 = x[2:] - x[1:-1]
    lower[1:-1] = h1
    diag[1:-1] = 2.0 * (h0 + h1)
    upper[1:-1] = h0
    d0 = (y[1:-1] - y[:-2]) / h0[:, None]
    d1 = (y[2:] - y[1:-1]) / h1[:, None]
    rhs[1:-1] = 3.0 * (h1[:, None] * d0 + h0[:, None] * d1)
    h0, h1 = x[1] - x[0], x[2] - x[1]
    hl = x[k - 1] - x[k - 2]
    hp = x[k - 2] - x[k - 3]
    lower[0] = 0.0
    upper[k - 1] = 0.0
    code = _BC_CODES[bc]
    if code < 2:
        natural = 1.0 if code == 0 else 0.0
        diag[0] = diag[k - 1] = 1.0 + natural
        upper[0] = lower[k - 1] = natural
        rhs[0] = natural * 3.0 * (y[1] - y[0]) / h0
        rhs[k - 1] = natural * 3.0 * (y[k - 1] - y[k - 2]) / hl
    else:
        s0 = x[2] - x[0]
        diag[0] = h1
        upper[0] = s0
        s1 = x[k - 1] - x[k - 3]
        lower[k - 1] = s1
        diag[k - 1] = hp
        d0, d1 = (y[1] - y[0]) / h0, (y[2] - y[1]) / h1
        rhs[0] = ((h0 + 2.0 * s0) * h1 * d0 + h0 * h0 * d1) / s0
        e0, e1 = (y[k - 2] - y[k - 3]) / hp, (y[k - 1] - y[k - 2]) / hl
        rhs[k - 1] = (hl * hl * e0 + (2.0 * s1 + hl) * hp * e1) / s1
    return _thomas_reference(lower, diag, upper, rhs)


def _thomas_reference(
    lower: FloatArray, diag: FloatArray, upper: FloatArray, rhs: FloatArray
) -> FloatArray:
    """Plain-numpy ``_thomas``: the kernel's loop, one row of ``rhs`` at a time."""
    n = diag.shape[0]
    cp = np.empty(n)
    x = np.empty_like(rhs)
    with np.errstate(divide="ignore", invalid="ignore"):
        beta = diag[0]
        cp[0] = upper[0] / beta
        x[0] = rhs[0] / beta
        for i in range(1, n):
            beta = diag[i] - lower[i] * cp[i - 1]
            cp[i] = upper[i] / beta
            x[i] = (rhs[i] - lower[i] * x[i - 1]) / beta
        for i in range(n - 2, -1, -1):
            x[i] -= cp[i] * x[i + 1]
    return x


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _sign(v: float) -> float:
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _pchip_edge(h0: float, h1: float, m0: float, m1: float) -> float:
    d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    if _sign(d) != _sign(m0):
        return 0.0
    if _sign(m0) != _sign(m1) and abs(d) > 3.0 * abs(m0):
        return 3.0 * m0
    return d


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _pchip(x: FloatArray, y: FloatArray) -> FloatArray:
    k = x.shape[0]
    d = y.shape[1]
    m = np.empty((k, d))
    for j in range(d):
        for i in range(1, k - 1):
            h0 = x[i] - x[i - 1]
            h1 = x[i + 1] - x[i]
            d0 = (y[i, j] - y[i - 1, j]) / h0
            d1 = (y[i + 1, j] - y[i, j]) / h1
            if d0 == 0.0 or d1 == 0.0 or _sign(d0) != _sign(d1):
                m[i, j] = 0.0
            else:
                w1 = 2.0 * h1 + h0
                w2 = h1 + 2.0 * h0
                m[i, j] = 1.0 / ((w1 / d0 + w2 / d1) / (w1 + w2))
        h0 = x[1] - x[0]
        h1 = x[2] - x[1]
        m[0, j] = _pchip_edge(h0, h1, (y[1, j] - y[0, j]) / h0, (y[2, j] - y[1, j]) / h1)
        hl = x[k - 1] - x[k - 2]
        hp = x[k - 2] - x[k - 3]
        m[k - 1, j] = _pchip_edge(
            hl, hp, (y[k - 1, j] - y[k - 2, j]) / hl, (y[k - 2, j] - y[k - 3, j]) / hp
        )
    return m


def pchip_slopes(x: FloatArray, y: FloatArray) -> FloatArray:
    """Fritsch-Carlson slopes (K, D) for K >= 3 keys, as SciPy's PchipInterpolator:
    the weighted harmonic mean of Fritsch-Butland inside, zero at local extremes and
    flat keys, and the shape-preserving three-point formula at the ends."""
    return _pchip(x, np.ascontiguousarray(y))
