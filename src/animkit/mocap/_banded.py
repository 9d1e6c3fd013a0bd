"""The whole-clip normal equations and their block-tridiagonal solve, compiled and in numpy.

The clip's Gauss-Newton system couples frame f only with frames f - 1 and f + 1 (through the
first-difference smoothness term), so it is block tridiagonal: diagonal blocks A_f (P, P),
and off-diagonal blocks diag(b_f) (P,) between frames f and f + 1. The compiled kernels
(``@numba.njit``) and their numpy references beside them compute the same numbers; the tests
compare them, and compare the solve with SciPy's banded solver.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = [
    "accumulate",
    "accumulate_reference",
    "solve_block_tridiagonal",
    "solve_block_tridiagonal_reference",
]

FloatArray = NDArray[np.float64]


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _accumulate(h: Any, g: Any, jac: Any, r: Any, mask: Any, cols: Any) -> None:  # pragma: no cover
    n_frames, rows, p = jac.shape
    jt = np.empty((p, rows))
    for f in range(n_frames):
        if not mask[f]:
            continue
        for a in range(p):
            for k in range(rows):
                jt[a, k] = jac[f, k, a]
        for a in range(p):
            ca = cols[a]
            ga = 0.0
            for k in range(rows):
                ga += jt[a, k] * r[f, k]
            g[f, ca] += ga
            for b in range(a, p):
                s = 0.0
                for k in range(rows):
                    s += jt[a, k] * jt[b, k]
                cb = cols[b]
                h[f, ca, cb] += s
                if b != a:
                    h[f, cb, ca] += s


def accumulate(
    h: FloatArray,
    g: FloatArray,
    jac: FloatArray,
    r: FloatArray,
    mask: NDArray[np.bool_],
    cols: NDArray[np.int64],
) -> None:
    """Add one term's J^T J and J^T r to every frame's block, in place (compiled).

    Args:
        h: (F, P, P) normal-matrix blocks; g: (F, P) gradients.
        jac: (F, R, C) the term's Jacobian rows, for the C parameters ``cols`` only (the
            other columns are zero).
        r: (F, R) its residuals.
        mask: (F,) the frames the term is active in.
        cols: (C,) distinct parameter indices.
    """
    _accumulate(h, g, np.ascontiguousarray(jac), np.ascontiguousarray(r), mask, cols)


def accumulate_reference(
    h: FloatArray,
    g: FloatArray,
    jac: FloatArray,
    r: FloatArray,
    mask: NDArray[np.bool_],
    cols: NDArray[np.int64],
) -> None:
    """numpy reference of :func:`accumulate`."""
    m = mask[:, None, None]
    h[:, cols[:, None], cols[None, :]] += np.where(m, np.einsum("fka,fkb->fab", jac, jac), 0.0)
    g[:, cols] += np.where(mask[:, None], np.einsum("fka,fk->fa", jac, r), 0.0)


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _spd_inverse(a: Any, out: Any) -> None:  # pragma: no cover
    """out = a^-1 for a symmetric positive definite a (P, P): Cholesky a = L L^T, then
    L^-1 by substitution and a^-1 = L^-T L^-1; a is overwritten."""
    p = a.shape[0]
    for j in range(p):  # Cholesky, lower triangle in a
        d = a[j, j]
        for k in range(j):
            d -= a[j, k] * a[j, k]
        d = np.sqrt(d) if d > 0.0 else 1e-300
        a[j, j] = d
        for i in range(j + 1, p):
            s = a[i, j]
            for k in range(j):
                s -= a[i, k] * a[j, k]
            a[i, j] = s / d
    for j in range(p):  # L^-1 in the upper triangle of a (transposed) via out as scratch
        out[j, j] = 1.0 / a[j, j]
        for i in range(j + 1, p):
            s = 0.0
            for k in range(j, i):
                s -= a[i, k] * out[k, j]
            out[i, j] = s / a[i, i]
    for i in range(p):  # a^-1 = M^T M with M = L^-1 lower (rows k >= max(i, j))
        for j in range(i, p):
            s = 0.0
            for k in range(j, p):
                s += out[k, i] * out[k, j]
            a[i, j] = s
    for i in range(p):
        for j in range(i, p):
            out[i, j] = a[i, j]
            out[j, i] = a[i, j]


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _solve(a: Any, b: Any, rhs: Any, out: Any) -> None:  # pragma: no cover
    n_frames, p, _ = a.shape
    inv = np.empty((n_frames, p, p))
    y = np.empty((n_frames, p))
    for f in range(n_frames):
        blk = a[f].copy()
        r = rhs[f].copy()
        if f > 0:
            bb = b[f - 1]
            prev = inv[f - 1]
            for i in range(p):
                for j in range(p):
                    blk[i, j] -= bb[i] * prev[i, j] * bb[j]
            yp = y[f - 1]
            for i in range(p):
                r[i] -= bb[i] * yp[i]
        inv_f = inv[f]
        _spd_inverse(blk, inv_f)
        for i in range(p):
            acc = 0.0
            for j in range(p):
                acc += inv_f[i, j] * r[j]
            y[f, i] = acc
    out[n_frames - 1] = y[n_frames - 1]
    for f in range(n_frames - 2, -1, -1):
        bx = b[f] * out[f + 1]
        out[f] = y[f] - inv[f] @ bx


def solve_block_tridiagonal(a: FloatArray, b: FloatArray, rhs: FloatArray) -> FloatArray:
    """Solve the symmetric positive definite block-tridiagonal system (compiled).

    ``A_f x_f + diag(b_{f-1}) x_{f-1} + diag(b_f) x_{f+1} = rhs_f`` for every frame f.

    Args:
        a: (F, P, P) diagonal blocks; b: (F - 1, P) off-diagonal diagonals; rhs: (F, P).

    Returns:
        (F, P) the solution.
    """
    out = np.empty_like(rhs)
    bb = b if len(b) else np.zeros((1, a.shape[1]))
    _solve(np.ascontiguousarray(a), np.ascontiguousarray(bb), np.ascontiguousarray(rhs), out)
    return out


def solve_block_tridiagonal_reference(a: FloatArray, b: FloatArray, rhs: FloatArray) -> FloatArray:
    """numpy reference of :func:`solve_block_tridiagonal` (the same elimination)."""
    n = a.shape[0]
    inv = np.empty_like(a)
    y = np.empty_like(rhs)
    for f in range(n):
        blk = a[f].copy()
        r = rhs[f].copy()
        if f > 0:
            blk -= b[f - 1][:, None] * inv[f - 1] * b[f - 1][None, :]
            r -= b[f - 1] * y[f - 1]
        inv[f] = np.linalg.inv(blk)
        y[f] = inv[f] @ r
    x = np.empty_like(rhs)
    x[-1] = y[-1]
    for f in range(n - 2, -1, -1):
        x[f] = y[f] - inv[f] @ (b[f] * x[f + 1])
    return x
