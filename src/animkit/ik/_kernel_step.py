"""The compiled damped least-norm step with limit clamping (see
:func:`animkit.ik.differential.least_norm_step`, the numpy reference)."""

from __future__ import annotations

import math

import numba
import numpy as np

from animkit.ik.schedule import CLAMP_PASSES

__all__ = ["cholesky_solve", "damped_step", "diagonal_gram", "gram", "lock_crossings"]


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def cholesky_solve(a: np.ndarray, b: np.ndarray, k: int) -> bool:
    """Solve a[:k, :k] y = b[:k] in place (b becomes y) by Cholesky; a is overwritten.
    Returns False (b untouched beyond use) when a is not numerically positive definite
    (a NaN entry included).
    Inlined, so that a caller's constant k gives fixed trip counts."""
    for j in range(k):  # a[j, j] holds 1 / L[j, j]: products, not divisions, below
        d = a[j, j]
        for t in range(j):
            d -= a[j, t] * a[j, t]
        if not d > 0.0:
            return False
        d = 1.0 / math.sqrt(d)
        a[j, j] = d
        for i in range(j + 1, k):
            v = a[i, j]
            for t in range(j):
                v -= a[i, t] * a[j, t]
            a[i, j] = v * d
    for i in range(k):
        v = b[i]
        for t in range(i):
            v -= a[i, t] * b[t]
        b[i] = v * a[i, i]
    for i in range(k - 1, -1, -1):
        v = b[i]
        for t in range(i + 1, k):
            v -= a[t, i] * b[t]
        b[i] = v * a[i, i]
    return True


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def lock_crossings(
    z: np.ndarray,
    dz: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    locked: np.ndarray,
    d_lock: np.ndarray,
) -> int:
    """Lock the free variables whose step crosses a bound (d_lock: the step to the bound);
    returns how many were locked."""
    new = 0
    for i in range(z.shape[0]):
        if locked[i]:
            continue
        t = z[i] + dz[i]
        if t > upper[i]:
            locked[i] = True
            d_lock[i] = upper[i] - z[i]
            new += 1
        elif t < lower[i]:
            locked[i] = True
            d_lock[i] = lower[i] - z[i]
            new += 1
    return new


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def gram(b: np.ndarray, mb: np.ndarray, amat: np.ndarray, k: int) -> None:
    """amat[:k, :k] = b[:k] @ mb[:, :k], symmetric: each entry of the lower triangle is
    summed once and mirrored (b (>= k, n), mb (n, >= k)). Inlined: a caller's constant k
    fixes trip counts."""
    n = mb.shape[0]
    for i in range(k):
        for c in range(i + 1):
            v = 0.0
            for t in range(n):
                v += b[i, t] * mb[t, c]
            amat[i, c] = v
            amat[c, i] = v


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def diagonal_gram(
    jac: np.ndarray, d_inv: np.ndarray, mb: np.ndarray, a_keep: np.ndarray, m: int
) -> float:
    """mb[:, :m] = D J^T and a_keep = J D J^T (m, m) for a diagonal metric
    D = diag(d_inv) (:func:`gram`); returns tr(J D J^T). ``m``: the rows of jac (inlined: a
    caller's constant fixes trip counts)."""
    n = jac.shape[1]
    for j in range(n):
        for i in range(m):
            mb[j, i] = d_inv[j] * jac[i, j]
    gram(jac, mb, a_keep, m)
    trace = 0.0
    for i in range(m):
        trace += a_keep[i, i]
    return trace


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def damped_step(
    jac: np.ndarray,
    rhs: np.ndarray,
    m_inv: np.ndarray,
    d_inv: np.ndarray,
    mu: float,
    dz0: np.ndarray,
    z: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    dz: np.ndarray,
    bmat: np.ndarray,
    amat: np.ndarray,
    a_keep: np.ndarray,
    y: np.ndarray,
    mb: np.ndarray,
    locked: np.ndarray,
    d_lock: np.ndarray,
    diag: bool,
    m: int,
    built: bool = False,
) -> None:
    """The damped least-norm step with limit clamping (see differential.least_norm_step):
    dz (n,) from jac (m, n), rhs (m,) = dv - J dz0, the metric inverse m_inv (n, n).

    ``diag``: m_inv is diagonal, d_inv (n,) its diagonal. Then a locked variable drops out
    of the system (its column moves to the right-hand side), which stays m x m (the same
    step as the extra rows of the general case, since the metric is diagonal): J D J^T +
    mu I is built once (a_keep, (m, m)) and a lock subtracts the column's term. Otherwise
    locked variables become unit rows of B (bmat) and the system grows. ``locked`` (n,)
    int8: 1 locked by the last pass, 2 before. ``m``: the rows of jac (inlined, a caller's
    constant fixes trip counts). ``built`` (diag only): mb and a_keep already hold D J^T
    and J D J^T + mu I (:func:`diagonal_gram`, then the damping)."""
    n = jac.shape[1]
    for j in range(n):
        locked[j] = 0
    if diag and not built:
        diagonal_gram(jac, d_inv, mb, a_keep, m)
        for i in range(m):
            a_keep[i, i] += mu
    n_locked = 0
    for it in range(CLAMP_PASSES + 1):
        k = m if diag else m + n_locked
        if diag:
            for j in range(n):
                if locked[j] == 1:  # newly locked: its column leaves J D J^T
                    for i in range(m):
                        v = mb[j, i]
                        for c in range(i + 1):
                            a_keep[i, c] -= v * jac[c, j]
                        mb[j, i] = 0.0
            for i in range(m):
                for c in range(i + 1):
                    amat[i, c] = a_keep[i, c]  # (the lower triangle: all the factoring reads)
                v = rhs[i]
                for j in range(n):
                    if locked[j]:
                        v -= jac[i, j] * (d_lock[j] - dz0[j])
                y[i] = v
        else:
            b = jac  # rows of B: J, then unit rows of the locked variables (index order)
            if n_locked:
                b = bmat
                for i in range(m):
                    for j in range(n):
                        bmat[i, j] = jac[i, j]
                row = m
                for i in range(n):
                    if locked[i]:
                        for j in range(n):
                            bmat[row, j] = 0.0
                        bmat[row, i] = 1.0
                        row += 1
            for j in range(n):  # mb = M^-1 B^T (n, k)
                for i in range(k):
                    v = 0.0
                    for t in range(n):
                        v += m_inv[j, t] * b[i, t]
                    mb[j, i] = v
            gram(b, mb, amat, k)
            for i in range(m):
                amat[i, i] += mu
                y[i] = rhs[i]
            row = m
            for i in range(n):
                if locked[i]:
                    y[row] = d_lock[i] - dz0[i]
                    row += 1
        for j in range(n):
            if locked[j]:
                locked[j] = 2
        if not cholesky_solve(amat, y, k):
            for j in range(n):
                dz[j] = 0.0
            return
        for j in range(n):
            if diag and locked[j]:
                dz[j] = d_lock[j]
                continue
            v = dz0[j]
            for i in range(k):
                v += mb[j, i] * y[i]
            dz[j] = v
        if it == CLAMP_PASSES:
            break
        new = lock_crossings(z, dz, lower, upper, locked, d_lock)
        if new == 0:
            break
        n_locked += new
