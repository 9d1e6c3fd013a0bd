"""The block-tridiagonal solve with held unknowns, compiled: each frame factored on its free
unknowns only, with LAPACK and BLAS.

The clip's system couples frame f only with frames f - 1 and f + 1, by diagonal blocks
diag(b_f); some unknowns are held at given values (the box of the joint limits). The forward
sweep takes frame f's Schur complement on its k free unknowns (a frame whose unknowns are all
held costs no factorization at all), factors it by LAPACK's Cholesky (``np.linalg.cholesky``
compiled) and keeps its inverse for the next frame: a blocked inverse of the triangular factor
(its off-diagonal blocks by BLAS products) and its Gram matrix in two block columns (BLAS),
stored compactly (k x k). The last frame needs no inverse: its factor is solved by
substitution (the whole solve of a single frame). The numpy references are in
:mod:`animkit.mocap._banded`.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

__all__ = ["held_factor", "held_kernel", "held_solve"]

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
def _cholesky_solve(lo: Any, r: Any, out: Any) -> None:  # pragma: no cover
    """out = (lo lo^T)^-1 r for a lower-triangular lo (k, k): two substitutions."""
    k = lo.shape[0]
    for i in range(k):
        li = lo[i]
        s = r[i]
        for m in range(i):
            s -= li[m] * out[m]
        out[i] = s / li[i]
    for i in range(k - 1, -1, -1):
        s = out[i]
        for m in range(i + 1, k):
            s -= lo[m, i] * out[m]
        out[i] = s / lo[i, i]


@numba.njit(cache=True, nogil=True, boundscheck=False, fastmath={"reassoc", "contract"})
def held_factor(
    a: Any, diag: Any, b: Any, held: Any, inv: Any, free: Any, where: Any, count: Any
) -> None:  # pragma: no cover
    """The forward sweep's factorization of the system of :func:`held_kernel` (no
    right-hand side): each frame's Schur complement on its free unknowns, its inverse into
    inv[f] (k x k; the last frame: its Cholesky factor); free (F, P), where (F, P) and
    count (F,): each frame's free unknowns, an unknown's place among them (or -1), and how
    many. :func:`held_solve` then solves for any gradient and held values."""
    n_frames, p, _ = a.shape
    last = n_frames - 1
    bb = np.empty(p)
    at = np.empty(p, dtype=np.int64)
    buf = np.empty(p * p)
    for f in range(n_frames):
        af, hf = a[f], held[f]
        k = 0
        for i in range(p):
            if hf[i]:
                where[f, i] = -1
            else:
                where[f, i] = k
                free[f, k] = i
                k += 1
        count[f] = k
        if k == 0:
            continue
        idx = free[f, :k]
        sub = buf[: k * k].reshape((k, k))
        for u in range(k):
            row = af[idx[u]]
            su = sub[u]
            for v in range(k):
                su[v] = row[idx[v]]
            su[u] += diag[f, idx[u]]
        if f > 0 and count[f - 1] > 0:  # minus b_{f-1} S_{f-1}^-1 b_{f-1} on the shared unknowns
            kp = count[f - 1]
            prev = inv[f - 1, : kp * kp].reshape((kp, kp))
            for u in range(k):
                i = idx[u]
                w = where[f - 1, i]
                at[u] = max(w, 0)
                bb[u] = b[f - 1, i] if w >= 0 else 0.0
            for u in range(k):
                bu = bb[u]
                if bu != 0.0:
                    pu = prev[at[u]]
                    su = sub[u]
                    for v in range(k):
                        su[v] -= bu * pu[at[v]] * bb[v]
        lo = np.linalg.cholesky(sub)
        if f == last:
            inv[f, : k * k] = lo.reshape(k * k)
        else:
            inv[f, : k * k] = _gram(_lower_inverse(lo)).reshape(k * k)


@numba.njit(cache=True, nogil=True, boundscheck=False, fastmath={"reassoc", "contract"})
def held_solve(
    a: Any, b: Any, g: Any, held: Any, d: Any, inv: Any, free: Any, where: Any, count: Any, out: Any
) -> None:  # pragma: no cover
    """The step into out (F, P) from the factorization of :func:`held_factor` (whose held
    unknowns are ``held``), for the gradient g (F, P) and held values d (F, P)."""
    n_frames, p, _ = a.shape
    last = n_frames - 1
    y = np.empty((n_frames, p))
    r = np.empty(p)
    for f in range(n_frames):
        af, hf, df = a[f], held[f], d[f]
        k = count[f]
        for i in range(p):  # rhs: -g minus what the held steps move
            r[i] = -g[f, i]
        if k < p:
            for i in range(p):
                ai = af[i]
                acc = 0.0
                for j in range(p):
                    if hf[j]:
                        acc += ai[j] * df[j]
                r[i] -= acc
        if f > 0:
            for i in range(p):
                if held[f - 1, i]:
                    r[i] -= b[f - 1, i] * d[f - 1, i]
        if f < last:
            for i in range(p):
                if held[f + 1, i]:
                    r[i] -= b[f, i] * d[f + 1, i]
        for i in range(p):
            y[f, i] = df[i]
        if k == 0:
            continue
        idx = free[f, :k]
        rc = np.empty(k)
        for u in range(k):
            i = idx[u]
            rc[u] = r[i]
            if f > 0 and where[f - 1, i] >= 0:
                rc[u] -= b[f - 1, i] * y[f - 1, i]
        yf = np.empty(k)
        if f == last:
            _cholesky_solve(inv[f, : k * k].reshape((k, k)), rc, yf)
        else:
            yf[:] = np.dot(inv[f, : k * k].reshape((k, k)), rc)
        for u in range(k):
            y[f, idx[u]] = yf[u]
    out[last] = y[last]
    bx = np.empty(p)
    for f in range(last - 1, -1, -1):
        out[f] = y[f]
        k = count[f]
        if k == 0:
            continue
        idx = free[f, :k]
        s = inv[f, : k * k].reshape((k, k))
        for u in range(k):
            i = idx[u]
            bx[u] = 0.0 if held[f + 1, i] else b[f, i] * out[f + 1, i]
        corr = np.dot(s, bx[:k])
        for u in range(k):
            out[f, idx[u]] -= corr[u]


@numba.njit(cache=True, nogil=True, boundscheck=False)
def held_kernel(
    a: Any, diag: Any, b: Any, g: Any, held: Any, d: Any, out: Any, inv: Any
) -> None:  # pragma: no cover
    """The step into out (F, P) of ``(A_f + diag(diag_f)) x_f + b_{f-1} x_{f-1} + b_f x_{f+1}
    = -g_f`` for the free unknowns and ``x = d`` where held (F, P); contiguous arrays, b of
    at least one row (see :func:`animkit.mocap._banded.solve_held`). inv: at least
    (F, P * P), room for each frame's inverse on its free unknowns (k x k): the
    factorization (:func:`held_factor`), then the sweeps (:func:`held_solve`)."""
    n_frames, p, _ = a.shape
    free = np.empty((n_frames, p), dtype=np.int64)
    where = np.empty((n_frames, p), dtype=np.int64)
    count = np.zeros(n_frames, dtype=np.int64)
    held_factor(a, diag, b, held, inv, free, where, count)
    held_solve(a, b, g, held, d, inv, free, where, count, out)
