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

from animkit.mocap._compact import compact_kernel

__all__ = [
    "accumulate",
    "accumulate_reference",
    "held_kernel",
    "solve_block_tridiagonal",
    "solve_block_tridiagonal_reference",
    "solve_held",
    "solve_held_reference",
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


@numba.njit(cache=True, nogil=True, boundscheck=False, fastmath={"reassoc", "contract"})
def _spd_inverse(a: Any, u: Any, out: Any) -> None:  # pragma: no cover
    """out = a^-1 for a symmetric positive definite a (P, P): the Cholesky factor a = L L^T
    (in a's lower triangle), U = L^-T (upper, in u) by rows, and a^-1 = U U^T; every inner
    loop runs along a row. a and u are overwritten."""
    p = a.shape[0]
    for j in range(p):  # Cholesky, row by row: L[j, :j] then L[j, j]
        rj = a[j]
        for k in range(j):
            rk = a[k]
            s = rj[k]
            for m in range(k):
                s -= rj[m] * rk[m]
            rj[k] = s / rk[k]
        d = rj[j]
        for m in range(j):
            d -= rj[m] * rj[m]
        rj[j] = np.sqrt(d) if d > 0.0 else 1e-150
    for i in range(p - 1, -1, -1):  # L^T U = I, from the last row up: U[i, i:]
        ui = u[i]
        for j in range(p):
            ui[j] = 0.0
        ui[i] = 1.0
        for k in range(i + 1, p):
            lki = a[k, i]
            uk = u[k]
            for j in range(k, p):
                ui[j] -= lki * uk[j]
        inv_d = 1.0 / a[i, i]
        for j in range(i, p):
            ui[j] *= inv_d
    for i in range(p):  # a^-1 = U U^T: out[i, j] = U[i, j:] . U[j, j:] for j >= i
        ui = u[i]
        for j in range(i, p):
            uj = u[j]
            s = 0.0
            for k in range(j, p):
                s += ui[k] * uj[k]
            out[i, j] = s
            out[j, i] = s


@numba.njit(cache=True, nogil=True, boundscheck=False, fastmath={"reassoc", "contract"})
def _solve(a: Any, b: Any, rhs: Any, out: Any) -> None:  # pragma: no cover
    n_frames, p, _ = a.shape
    inv = np.empty((n_frames, p, p))
    y = np.empty((n_frames, p))
    blk = np.empty((p, p))
    u = np.empty((p, p))
    r = np.empty(p)
    bx = np.empty(p)
    for f in range(n_frames):
        blk[:] = a[f]
        r[:] = rhs[f]
        if f > 0:
            bb = b[f - 1]
            prev = inv[f - 1]
            for i in range(p):
                bi = bb[i]
                for j in range(p):
                    blk[i, j] -= bi * prev[i, j] * bb[j]
            yp = y[f - 1]
            for i in range(p):
                r[i] -= bb[i] * yp[i]
        inv_f = inv[f]
        _spd_inverse(blk, u, inv_f)
        for i in range(p):
            acc = 0.0
            for j in range(p):
                acc += inv_f[i, j] * r[j]
            y[f, i] = acc
    out[n_frames - 1] = y[n_frames - 1]
    for f in range(n_frames - 2, -1, -1):
        for i in range(p):
            bx[i] = b[f, i] * out[f + 1, i]
        inv_f = inv[f]
        for i in range(p):
            acc = 0.0
            for j in range(p):
                acc += inv_f[i, j] * bx[j]
            out[f, i] = y[f, i] - acc


@numba.njit(cache=True, nogil=True, boundscheck=False, fastmath={"reassoc", "contract"})
def held_kernel(
    a: Any, diag: Any, b: Any, g: Any, held: Any, d: Any, out: Any
) -> None:  # pragma: no cover
    """The compiled body of :func:`solve_held` (contiguous arrays, b of at least one row;
    the step into out), for compiled callers."""
    n_frames, p, _ = a.shape
    inv = np.empty((n_frames, p, p))
    y = np.empty((n_frames, p))
    blk = np.empty((p, p))
    u = np.empty((p, p))
    r = np.empty(p)
    bx = np.empty(p)
    bb = np.zeros(p)
    for f in range(n_frames):
        af = a[f]
        hf = held[f]
        for i in range(p):
            for j in range(p):
                blk[i, j] = af[i, j]
            blk[i, i] += diag[f, i]
        for i in range(p):  # rhs: -g minus what the held steps move
            acc = -g[f, i]
            for j in range(p):
                if held[f, j]:
                    acc -= blk[i, j] * d[f, j]
            if f > 0 and held[f - 1, i]:
                acc -= b[f - 1, i] * d[f - 1, i]
            if f < n_frames - 1 and held[f + 1, i]:
                acc -= b[f, i] * d[f + 1, i]
            r[i] = acc
        for i in range(p):
            if hf[i]:
                for j in range(p):
                    blk[i, j] = 0.0
                    blk[j, i] = 0.0
                blk[i, i] = 1.0
                r[i] = d[f, i]
        if f > 0:
            prev = inv[f - 1]
            for i in range(p):
                bb[i] = 0.0 if (hf[i] or held[f - 1, i]) else b[f - 1, i]
            for i in range(p):
                bi = bb[i]
                for j in range(p):
                    blk[i, j] -= bi * prev[i, j] * bb[j]
            yp = y[f - 1]
            for i in range(p):
                r[i] -= bb[i] * yp[i]
        inv_f = inv[f]
        _spd_inverse(blk, u, inv_f)
        for i in range(p):
            acc = 0.0
            for j in range(p):
                acc += inv_f[i, j] * r[j]
            y[f, i] = acc
    out[n_frames - 1] = y[n_frames - 1]
    for f in range(n_frames - 2, -1, -1):
        for i in range(p):
            bi = 0.0 if (held[f, i] or held[f + 1, i]) else b[f, i]
            bx[i] = bi * out[f + 1, i]
        inv_f = inv[f]
        for i in range(p):
            acc = 0.0
            for j in range(p):
                acc += inv_f[i, j] * bx[j]
            out[f, i] = y[f, i] - acc


def solve_held(
    a: FloatArray,
    diag: FloatArray,
    b: FloatArray,
    g: FloatArray,
    held: NDArray[np.bool_],
    d: FloatArray,
    *,
    dense: bool = False,
) -> FloatArray:
    """The step x (F, P) of the block-tridiagonal system with some unknowns held (compiled):
    ``(A_f + diag(diag_f)) x_f + b_{f-1} x_{f-1} + b_f x_{f+1} = -g_f`` (off-diagonal
    products elementwise) for the free unknowns, and ``x = d`` where ``held`` (F, P).

    Args:
        a: (F, P, P) diagonal blocks (not changed); diag: (F, P) added to their diagonals;
        b: (F - 1, P) the off-diagonal diagonals; g: (F, P) the gradient; held: (F, P);
        d: (F, P) the held unknowns' values (read where held).

    The blocks with their held rows and columns taken out must be positive definite. Each
    frame is factored on its free unknowns only, with LAPACK and BLAS
    (:func:`animkit.mocap._compact.compact_kernel`); ``dense``: every block whole, by rows
    (:func:`held_kernel`, the same numbers).
    """
    out = np.empty_like(g)
    bb = b if len(b) else np.zeros((1, a.shape[1]))
    kernel = held_kernel if dense else compact_kernel
    kernel(
        np.ascontiguousarray(a),
        np.ascontiguousarray(diag),
        np.ascontiguousarray(bb),
        np.ascontiguousarray(g),
        np.ascontiguousarray(held),
        np.ascontiguousarray(d),
        out,
    )
    return out


def solve_held_reference(
    a: FloatArray,
    diag: FloatArray,
    b: FloatArray,
    g: FloatArray,
    held: NDArray[np.bool_],
    d: FloatArray,
) -> FloatArray:
    """numpy reference of :func:`solve_held`: the held unknowns moved to the right-hand
    side, their rows and columns replaced by the identity, then the plain solve."""
    n = a.shape[1]
    h = a.copy()
    h[:, np.arange(n), np.arange(n)] += diag
    dd = np.where(held, d, 0.0)
    rhs = -g - np.einsum("fij,fj->fi", h, dd)
    if len(b):
        rhs[1:] -= b * dd[:-1]
        rhs[:-1] -= b * dd[1:]
    fr, pr = np.nonzero(held)
    h[fr, pr, :] = 0.0
    h[fr, :, pr] = 0.0
    h[fr, pr, pr] = 1.0
    rhs[fr, pr] = d[fr, pr]
    b = np.where(held[:-1] | held[1:], 0.0, b) if len(b) else b
    return solve_block_tridiagonal_reference(h, b, rhs)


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
