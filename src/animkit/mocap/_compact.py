"""The held block-tridiagonal solve on each frame's free unknowns only, with LAPACK and BLAS.

The same elimination as :func:`animkit.mocap._banded.held_kernel` (its dense form, kept as
the reference beside it), but each frame's Schur complement is factored on its free unknowns
only (k of the P: a frame whose unknowns are all held costs no factorization at all), by
LAPACK's Cholesky (``np.linalg.cholesky`` compiled), a blocked inverse of the triangular
factor (its off-diagonal blocks by BLAS products), and the inverse as the factor's Gram
matrix in two block columns (BLAS). The held rows and columns of the stored inverse are
those of the identity, as in the dense form, so the forward and backward sweeps are the
dense form's.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

__all__ = ["compact_kernel"]

#: Block size of the triangular inverse (smaller factors are inverted by rows).
SMALL = 24


@numba.njit(cache=True, nogil=True, boundscheck=False, fastmath={"reassoc", "contract"})
def _lower_inverse_rows(lo: Any, out: Any) -> None:  # pragma: no cover
    """out = lo^-1 for a lower-triangular lo (k, k), row by row (inner loops along rows)."""
    k = lo.shape[0]
    for i in range(k):
        xi = out[i]
        for j in range(k):
            xi[j] = 0.0
        li = lo[i]
        for m in range(i):
            lim = li[m]
            xm = out[m]
            for j in range(m + 1):
                xi[j] -= lim * xm[j]
        inv_d = 1.0 / li[i]
        for j in range(i):
            xi[j] *= inv_d
        xi[i] = inv_d


@numba.njit(cache=True, nogil=True, boundscheck=False, fastmath={"reassoc", "contract"})
def _lower_inverse(lo: Any) -> Any:  # pragma: no cover
    """lo^-1 (k, k) of a lower-triangular lo, in block rows of at most :data:`SMALL`: the
    diagonal blocks X_II by rows, the others X_IJ = -X_II sum_K L_IK X_KJ (J <= K < I) by
    BLAS products."""
    k = lo.shape[0]
    out = np.zeros((k, k))
    nb = (k + SMALL - 1) // SMALL
    edge = np.empty(nb + 1, dtype=np.int64)
    for i in range(nb + 1):
        edge[i] = (i * k) // nb
    for i in range(nb):
        a0, a1 = edge[i], edge[i + 1]
        xii = np.empty((a1 - a0, a1 - a0))
        _lower_inverse_rows(np.ascontiguousarray(lo[a0:a1, a0:a1]), xii)
        out[a0:a1, a0:a1] = xii
        for j in range(i):
            b0, b1 = edge[j], edge[j + 1]
            acc = np.dot(
                np.ascontiguousarray(lo[a0:a1, b0:a0]), np.ascontiguousarray(out[b0:a0, b0:b1])
            )
            out[a0:a1, b0:b1] = -np.dot(xii, acc)
    return out


@numba.njit(cache=True, nogil=True, boundscheck=False, fastmath={"reassoc", "contract"})
def _gram(x: Any) -> Any:  # pragma: no cover
    """x^T x (k, k) of a lower-triangular x, in two block columns: the products of the zero
    block left out (BLAS)."""
    k = x.shape[0]
    if k <= SMALL:
        return np.dot(np.ascontiguousarray(x.T), x)
    h = k // 2
    top = np.ascontiguousarray(x[:, :h])  # (k, h): all rows of the first block column
    low = np.ascontiguousarray(x[h:, h:])  # (k - h, k - h)
    s = np.empty((k, k))
    s[:h, :h] = np.dot(np.ascontiguousarray(top.T), top)
    corner = np.dot(np.ascontiguousarray(low.T), np.ascontiguousarray(x[h:, :h]))
    s[h:, :h] = corner
    s[:h, h:] = corner.T
    s[h:, h:] = np.dot(np.ascontiguousarray(low.T), low)
    return s


@numba.njit(cache=True, nogil=True, boundscheck=False, fastmath={"reassoc", "contract"})
def _spd_inverse_free(blk: Any, free: Any, inv: Any) -> None:  # pragma: no cover
    """inv (P, P) = the inverse of blk (P, P) on its free unknowns ``free`` (k,) and the
    identity on the others (blk's held rows and columns are ignored)."""
    p = blk.shape[0]
    k = free.shape[0]
    for i in range(p):
        for j in range(p):
            inv[i, j] = 0.0
        inv[i, i] = 1.0
    if k == 0:
        return
    sub = np.empty((k, k))
    for a in range(k):
        ra = blk[free[a]]
        for b in range(k):
            sub[a, b] = ra[free[b]]
    lo = np.linalg.cholesky(sub)
    x = _lower_inverse(lo)
    s = _gram(x)
    for a in range(k):
        row = inv[free[a]]
        sa = s[a]
        for b in range(k):
            row[free[b]] = sa[b]


@numba.njit(cache=True, nogil=True, boundscheck=False, fastmath={"reassoc", "contract"})
def compact_kernel(
    a: Any, diag: Any, b: Any, g: Any, held: Any, d: Any, out: Any
) -> None:  # pragma: no cover
    """:func:`animkit.mocap._banded.held_kernel` with each frame factored on its free
    unknowns (same arguments: contiguous, b of at least one row; the step into out)."""
    n_frames, p, _ = a.shape
    inv = np.empty((n_frames, p, p))
    y = np.empty((n_frames, p))
    blk = np.empty((p, p))
    r = np.empty(p)
    bx = np.empty(p)
    bb = np.zeros(p)
    idx = np.empty(p, dtype=np.int64)
    for f in range(n_frames):
        af = a[f]
        hf = held[f]
        k = 0
        for i in range(p):
            if not hf[i]:
                idx[k] = i
                k += 1
        free = idx[:k]
        for i in range(p):
            for j in range(p):
                blk[i, j] = af[i, j]
            blk[i, i] += diag[f, i]
        for i in range(p):  # rhs: -g minus what the held steps move
            acc = -g[f, i]
            for j in range(p):
                if hf[j]:
                    acc -= blk[i, j] * d[f, j]
            if f > 0 and held[f - 1, i]:
                acc -= b[f - 1, i] * d[f - 1, i]
            if f < n_frames - 1 and held[f + 1, i]:
                acc -= b[f, i] * d[f + 1, i]
            r[i] = acc if not hf[i] else d[f, i]
        if f > 0:
            prev = inv[f - 1]
            for i in range(p):
                bb[i] = 0.0 if (hf[i] or held[f - 1, i]) else b[f - 1, i]
            for i in range(p):
                bi = bb[i]
                if bi != 0.0:
                    for j in range(p):
                        blk[i, j] -= bi * prev[i, j] * bb[j]
            yp = y[f - 1]
            for i in range(p):
                r[i] -= bb[i] * yp[i]
        inv_f = inv[f]
        _spd_inverse_free(blk, free, inv_f)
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
