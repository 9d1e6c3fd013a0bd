"""The small dense solves of :func:`animkit.dynamics.simulate`'s steps, compiled: the
Cholesky factor of the mass matrix, solves with it, the Delassus matrix of the contact
rows, and a pivoted LU solve of one vector (the Newton steps).

The matrices are the size of the figure (a capture figure: 96 parameters), and a step does
a dozen solves: single-threaded loops here keep them from a threaded BLAS, whose threads
cost more than the arithmetic at this size. :func:`cholesky`, :func:`cho_solve`,
:func:`delassus` and :func:`lu_solve` wrap the kernels; NumPy's ``linalg`` is their
reference (tests hold them equal).
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

from animkit.typing import FloatArray

__all__ = ["cho_solve", "cholesky", "delassus", "lu_solve"]


@numba.njit(cache=True)
def _cholesky_kernel(a, out):
    """Lower factor L (n, n) of the symmetric positive definite a: False where a pivot is
    not positive."""
    n = a.shape[0]
    for j in range(n):
        s = a[j, j]
        for k in range(j):
            s -= out[j, k] * out[j, k]
        if not s > 0.0:
            return False
        d = np.sqrt(s)
        out[j, j] = d
        for i in range(j + 1, n):
            t = a[i, j]
            for k in range(j):
                t -= out[i, k] * out[j, k]
            out[i, j] = t / d
        for i in range(j):
            out[i, j] = 0.0
    return True


@numba.njit(cache=True)
def _forward_kernel(low, b):
    """b <- L⁻¹ b in place, b (n, k)."""
    n, k = b.shape
    for i in range(n):
        d = low[i, i]
        for c in range(k):
            s = b[i, c]
            for j in range(i):
                s -= low[i, j] * b[j, c]
            b[i, c] = s / d


@numba.njit(cache=True)
def _backward_kernel(low, b):
    """b <- L⁻ᵀ b in place, b (n, k)."""
    n, k = b.shape
    for i in range(n - 1, -1, -1):
        d = low[i, i]
        for c in range(k):
            s = b[i, c]
            for j in range(i + 1, n):
                s -= low[j, i] * b[j, c]
            b[i, c] = s / d


@numba.njit(cache=True)
def _gram_kernel(w, out):
    """out <- wᵀ w, w (n, k)."""
    n, k = w.shape
    for a in range(k):
        for b in range(a, k):
            s = 0.0
            for i in range(n):
                s += w[i, a] * w[i, b]
            out[a, b] = s
            out[b, a] = s


@numba.njit(cache=True)
def _lu_solve_kernel(a, b):
    """x (n,) with a x = b by Gaussian elimination with partial pivoting; a and b are
    overwritten. False where a is singular."""
    n = a.shape[0]
    for j in range(n):
        p = j
        big = abs(a[j, j])
        for i in range(j + 1, n):
            if abs(a[i, j]) > big:
                big, p = abs(a[i, j]), i
        if not big > 0.0:
            return False
        if p != j:
            for c in range(n):
                a[j, c], a[p, c] = a[p, c], a[j, c]
            b[j], b[p] = b[p], b[j]
        d = a[j, j]
        for i in range(j + 1, n):
            f = a[i, j] / d
            if f != 0.0:
                for c in range(j + 1, n):
                    a[i, c] -= f * a[j, c]
                b[i] -= f * b[j]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for c in range(i + 1, n):
            s -= a[i, c] * b[c]
        b[i] = s / a[i, i]
    return True


_CHOLESKY: Any = _cholesky_kernel
_FORWARD: Any = _forward_kernel
_BACKWARD: Any = _backward_kernel
_GRAM: Any = _gram_kernel
_LU: Any = _lu_solve_kernel


def cholesky(a: FloatArray) -> FloatArray:
    """The lower Cholesky factor (n, n) of a symmetric positive definite a (n, n); raises
    :class:`numpy.linalg.LinAlgError` where a is not (as :func:`numpy.linalg.cholesky`)."""
    out = np.empty_like(a, dtype=np.float64)
    if not _CHOLESKY(np.ascontiguousarray(a, dtype=np.float64), out):
        raise np.linalg.LinAlgError("the matrix is not positive definite")
    return out


def cho_solve(low: FloatArray, b: FloatArray) -> FloatArray:
    """(L Lᵀ)⁻¹ b for b (n,) or (n, k), from the lower factor ``low``."""
    x = np.array(b, dtype=np.float64, order="C").reshape(b.shape[0], -1)
    _FORWARD(low, x)
    _BACKWARD(low, x)
    return x.reshape(b.shape)


def delassus(low: FloatArray, g: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(G M⁻¹ Gᵀ (r, r), M⁻¹ Gᵀ (n, r)) for rows G (r, n) and M = L Lᵀ."""
    w = np.array(g.T, dtype=np.float64, order="C")
    _FORWARD(low, w)
    a = np.empty((g.shape[0], g.shape[0]))
    _GRAM(w, a)
    _BACKWARD(low, w)
    return a, w


def lu_solve(a: FloatArray, b: FloatArray) -> FloatArray:
    """x (n,) with a x = b (a (n, n)); raises :class:`numpy.linalg.LinAlgError` where a is
    singular (as :func:`numpy.linalg.solve`)."""
    work = np.array(a, dtype=np.float64, order="C")
    x = np.array(b, dtype=np.float64)
    if not _LU(work, x):
        raise np.linalg.LinAlgError("singular matrix")
    return x
