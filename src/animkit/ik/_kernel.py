"""The compiled (numba) fast path of the differential solver.

It runs the algorithm of :func:`animkit.ik.differential.iterate` (and the restarts of
:func:`animkit.ik.solve.solve`) for one problem at a time with no Python in the loop:
forward kinematics of the joints the constraints need, their Jacobians, the damped
least-norm step with limit clamping, Levenberg-Marquardt control of the damping, restarts.
Batches run in parallel over problems. The numpy path stays the reference: the tests
compare the two.

Tables: the skeleton's read-only :class:`~animkit.skeleton.tables.ChainTables` of the
constrained joints (``sk.chains(joints)``, gathered once from ``sk.tables``):

- slots: the joints on the constraints' chains, in topological order. ``slot_parent`` (S,)
  (slot index, -1 for a root), ``slot_offset`` (S, 3, 4) child_to_parent rest transforms,
  ``prim_start`` (S + 1,): slot s owns primitives ``prim_start[s]:prim_start[s + 1]``.
- primitives: ``prim_i`` (K, 3) kind, parameter index, slot; ``prim_f`` (K, 5) axis (3),
  scale, bias: the primitive's value is ``scale * p[param] + bias`` (an exp-map primitive
  reads p[param:param + 3]).
- constraints: ``con_i`` (C, 4) kind (0 position, 1 orientation, 2 pose), slot, first row,
  first target number; ``con_f`` (C, 5) point (3), sqrt(weight) (the orientation rows) and
  sqrt(weight) / L (the position rows, L the characteristic length: the rows are
  dimensionless, see :mod:`animkit.ik.scaling`); ``anc`` (C, S) 1 where slot s is on
  constraint c's chain.

Errors that are NaN (a pose whose forward kinematics is not finite) stay NaN, so that such
a pose never counts as converged.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from animkit.ik._random import problem_key_one, uniform_one
from animkit.ik.constraints import ORIENTATION, POSE, POSITION
from animkit.skeleton.primitives import (
    axis_angle,
    exp_coefficients,
    left_jacobian_inverse,
    rotation_log,
    skew_series,
)
from animkit.skeleton.tables import ChainTables

__all__ = ["KernelProblem", "evaluate", "solve_batch"]

ROT = 0
TRANS = 1
EXP = 2
ROTX = 3
ROTY = 4
ROTZ = 5
TX = 6
TY = 7
TZ = 8


STALL_WINDOW = 4
STALL_RATIO = 5e-2
LAM_MIN = 1e-9
LAM_MAX = 1e9
LAM_DOWN = 0.7  # lam *= LAM_DOWN after an accepted step
LAM_UP = 4.0  # lam *= LAM_UP after a rejected one
ATTEMPT_ITERATIONS = 1000000  # iterations of an attempt that a restart follows
CLAMP_PASSES = 3


FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


class KernelProblem(NamedTuple):
    """The compiled solver's view of a problem on a chain (see the module docstring).

    Attributes:
        con_i: (C, 4) kind, slot, first row, first target number per constraint.
        con_f: (C, 5) point (3), sqrt(weight), sqrt(weight) / L.
        anc: (C, S) int8, 1 where slot s is on constraint c's chain.
        colmap: (P,) column of each parameter among the variables, -1 if not one.
        free: (n,) the variables' parameter indices.
        lower, upper, span: (n,) bounds and restart spreads (file units).
        m_inv: (n, n) inverse metric (file units).
        g_rows, h_free: the quadratic objective's rows (n, P) and (n,), or (0, P) and zeros.
        opt_f: alpha, null-space gain, lam0, min damping, position and orientation tolerances.
        opt_i: max iterations, restarts, has objective (0/1), seed, diagonal metric (0/1).
        rows: m, the number of residual rows.
    """

    con_i: IntArray
    con_f: FloatArray
    anc: NDArray[np.int8]
    colmap: IntArray
    free: IntArray
    lower: FloatArray
    upper: FloatArray
    span: FloatArray
    m_inv: FloatArray
    g_rows: FloatArray
    h_free: FloatArray
    opt_f: FloatArray
    opt_i: IntArray
    rows: int


# --------------------------------------------------------------------------- kinematics


@numba.njit(cache=True, fastmath={"contract"})
def _forward(
    p: np.ndarray,
    chain: ChainTables,
    world: np.ndarray,
    waxis: np.ndarray,
    worigin: np.ndarray,
    want: bool,
) -> None:
    """world[s] (3x4) joint_to_world of every slot; for each primitive k, its world axes
    waxis[k] (3 axes for exp-map, else 1) and world origin worigin[k] when ``want``.

    The running transform is kept in twelve scalars (much faster than a scratch array)."""
    slot_parent, slot_offset, prim_start = chain.slot_parent, chain.slot_offset, chain.prim_start
    prim_i, prim_f = chain.prim_i, chain.prim_f
    for s in range(slot_parent.shape[0]):
        par = slot_parent[s]
        o = slot_offset[s]
        if par < 0:
            m00, m01, m02, m03 = o[0, 0], o[0, 1], o[0, 2], o[0, 3]
            m10, m11, m12, m13 = o[1, 0], o[1, 1], o[1, 2], o[1, 3]
            m20, m21, m22, m23 = o[2, 0], o[2, 1], o[2, 2], o[2, 3]
        else:
            w = world[par]
            a0, a1, a2 = w[0, 0], w[0, 1], w[0, 2]
            m00 = a0 * o[0, 0] + a1 * o[1, 0] + a2 * o[2, 0]
            m01 = a0 * o[0, 1] + a1 * o[1, 1] + a2 * o[2, 1]
            m02 = a0 * o[0, 2] + a1 * o[1, 2] + a2 * o[2, 2]
            m03 = a0 * o[0, 3] + a1 * o[1, 3] + a2 * o[2, 3] + w[0, 3]
            a0, a1, a2 = w[1, 0], w[1, 1], w[1, 2]
            m10 = a0 * o[0, 0] + a1 * o[1, 0] + a2 * o[2, 0]
            m11 = a0 * o[0, 1] + a1 * o[1, 1] + a2 * o[2, 1]
            m12 = a0 * o[0, 2] + a1 * o[1, 2] + a2 * o[2, 2]
            m13 = a0 * o[0, 3] + a1 * o[1, 3] + a2 * o[2, 3] + w[1, 3]
            a0, a1, a2 = w[2, 0], w[2, 1], w[2, 2]
            m20 = a0 * o[0, 0] + a1 * o[1, 0] + a2 * o[2, 0]
            m21 = a0 * o[0, 1] + a1 * o[1, 1] + a2 * o[2, 1]
            m22 = a0 * o[0, 2] + a1 * o[1, 2] + a2 * o[2, 2]
            m23 = a0 * o[0, 3] + a1 * o[1, 3] + a2 * o[2, 3] + w[2, 3]
        for k in range(prim_start[s], prim_start[s + 1]):
            kind = prim_i[k, 0]
            first = prim_i[k, 1]
            q = prim_f[k, 3] * p[first] + prim_f[k, 4]
            if want:
                worigin[k, 0] = m03
                worigin[k, 1] = m13
                worigin[k, 2] = m23
            if kind in (ROTZ, TZ):
                if want:
                    waxis[k, 0, 0] = m02
                    waxis[k, 0, 1] = m12
                    waxis[k, 0, 2] = m22
                if kind == TZ:
                    m03 += q * m02
                    m13 += q * m12
                    m23 += q * m22
                else:
                    c = math.cos(q)
                    sn = math.sin(q)
                    m00, m01 = c * m00 + sn * m01, c * m01 - sn * m00
                    m10, m11 = c * m10 + sn * m11, c * m11 - sn * m10
                    m20, m21 = c * m20 + sn * m21, c * m21 - sn * m20
            elif kind in (ROTX, TX):
                if want:
                    waxis[k, 0, 0] = m00
                    waxis[k, 0, 1] = m10
                    waxis[k, 0, 2] = m20
                if kind == TX:
                    m03 += q * m00
                    m13 += q * m10
                    m23 += q * m20
                else:
                    c = math.cos(q)
                    sn = math.sin(q)
                    m01, m02 = c * m01 + sn * m02, c * m02 - sn * m01
                    m11, m12 = c * m11 + sn * m12, c * m12 - sn * m11
                    m21, m22 = c * m21 + sn * m22, c * m22 - sn * m21
            elif kind in (ROTY, TY):
                if want:
                    waxis[k, 0, 0] = m01
                    waxis[k, 0, 1] = m11
                    waxis[k, 0, 2] = m21
                if kind == TY:
                    m03 += q * m01
                    m13 += q * m11
                    m23 += q * m21
                else:
                    c = math.cos(q)
                    sn = math.sin(q)
                    m00, m02 = c * m00 - sn * m02, c * m02 + sn * m00
                    m10, m12 = c * m10 - sn * m12, c * m12 + sn * m10
                    m20, m22 = c * m20 - sn * m22, c * m22 + sn * m20
            elif kind == TRANS:
                x, y, z = prim_f[k, 0], prim_f[k, 1], prim_f[k, 2]
                a0 = m00 * x + m01 * y + m02 * z
                a1 = m10 * x + m11 * y + m12 * z
                a2 = m20 * x + m21 * y + m22 * z
                if want:
                    waxis[k, 0, 0] = a0
                    waxis[k, 0, 1] = a1
                    waxis[k, 0, 2] = a2
                m03 += q * a0
                m13 += q * a1
                m23 += q * a2
            else:
                if kind == ROT:
                    x, y, z = prim_f[k, 0], prim_f[k, 1], prim_f[k, 2]
                    if want:
                        waxis[k, 0, 0] = m00 * x + m01 * y + m02 * z
                        waxis[k, 0, 1] = m10 * x + m11 * y + m12 * z
                        waxis[k, 0, 2] = m20 * x + m21 * y + m22 * z
                    r00, r01, r02, r10, r11, r12, r20, r21, r22 = axis_angle(
                        x, y, z, math.cos(q), math.sin(q)
                    )
                else:  # EXP: rotation by the vector p[first:first + 3]
                    x, y, z = p[first], p[first + 1], p[first + 2]
                    a, b, cc = exp_coefficients(x * x + y * y + z * z)
                    if want:  # world axes: R_m @ J_l(r), J_l(r) = I + b [r]x + cc [r]x^2
                        jl = skew_series(x, y, z, b, cc)
                        for col in range(3):
                            j0, j1, j2 = jl[col], jl[3 + col], jl[6 + col]
                            waxis[k, col, 0] = m00 * j0 + m01 * j1 + m02 * j2
                            waxis[k, col, 1] = m10 * j0 + m11 * j1 + m12 * j2
                            waxis[k, col, 2] = m20 * j0 + m21 * j1 + m22 * j2
                    r00, r01, r02, r10, r11, r12, r20, r21, r22 = skew_series(x, y, z, a, b)
                m00, m01, m02 = (
                    m00 * r00 + m01 * r10 + m02 * r20,
                    m00 * r01 + m01 * r11 + m02 * r21,
                    m00 * r02 + m01 * r12 + m02 * r22,
                )
                m10, m11, m12 = (
                    m10 * r00 + m11 * r10 + m12 * r20,
                    m10 * r01 + m11 * r11 + m12 * r21,
                    m10 * r02 + m11 * r12 + m12 * r22,
                )
                m20, m21, m22 = (
                    m20 * r00 + m21 * r10 + m22 * r20,
                    m20 * r01 + m21 * r11 + m22 * r21,
                    m20 * r02 + m21 * r12 + m22 * r22,
                )
        w = world[s]
        w[0, 0], w[0, 1], w[0, 2], w[0, 3] = m00, m01, m02, m03
        w[1, 0], w[1, 1], w[1, 2], w[1, 3] = m10, m11, m12, m13
        w[2, 0], w[2, 1], w[2, 2], w[2, 3] = m20, m21, m22, m23


@numba.njit(cache=True, fastmath={"contract"})
def _evaluate(
    p: np.ndarray,
    chain: ChainTables,
    prob: KernelProblem,
    target: np.ndarray,
    r: np.ndarray,
    jac: np.ndarray,
    want: bool,
    world: np.ndarray,
    waxis: np.ndarray,
    worigin: np.ndarray,
    errs: np.ndarray,
    s33: np.ndarray,
    e: np.ndarray,
) -> float:
    """Weighted residual r (m,), weighted Jacobian jac (m, n) when ``want``; errs[0], errs[1]
    = position and orientation errors (max over constraints). Returns E = |r|^2 / 2.
    s33 (2, 3, 3) and e (3,) are scratch."""
    _forward(p, chain, world, waxis, worigin, want)
    prim_i, prim_f = chain.prim_i, chain.prim_f
    con_i, con_f, anc, colmap = prob.con_i, prob.con_f, prob.anc, prob.colmap
    rot = s33[0]
    jli = s33[1]
    n_cons = con_i.shape[0]
    n_prims = prim_i.shape[0]
    if want:
        jac[:, :] = 0.0
    errs[0] = 0.0
    errs[1] = 0.0
    energy = 0.0
    for ci in range(n_cons):
        kind = con_i[ci, 0]
        w = world[con_i[ci, 1]]
        row = con_i[ci, 2]
        toff = con_i[ci, 3]
        px = con_f[ci, 0]
        py = con_f[ci, 1]
        pz = con_f[ci, 2]
        sw = con_f[ci, 3]
        swp = con_f[ci, 4]
        x0 = w[0, 0] * px + w[0, 1] * py + w[0, 2] * pz + w[0, 3]
        x1 = w[1, 0] * px + w[1, 1] * py + w[1, 2] * pz + w[1, 3]
        x2 = w[2, 0] * px + w[2, 1] * py + w[2, 2] * pz + w[2, 3]
        orow = row
        if kind != ORIENTATION:
            d0 = x0 - target[toff]
            d1 = x1 - target[toff + 1]
            d2 = x2 - target[toff + 2]
            err = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            if not err <= errs[0]:  # NaN propagates
                errs[0] = err
            r[row] = swp * d0
            r[row + 1] = swp * d1
            r[row + 2] = swp * d2
            orow = row + 3
        if kind != POSITION:
            rt = target[toff + 3 : toff + 12] if kind == POSE else target[toff : toff + 9]
            for i in range(3):  # rot = R Rt^T
                for c in range(3):
                    rot[i, c] = (
                        w[i, 0] * rt[3 * c] + w[i, 1] * rt[3 * c + 1] + w[i, 2] * rt[3 * c + 2]
                    )
            angle = rotation_log(rot, e)
            if not angle <= errs[1]:
                errs[1] = angle
            for i in range(3):
                r[orow + i] = sw * e[i]
            if want:
                left_jacobian_inverse(e, jli)
        if want:
            for k in range(n_prims):
                if anc[ci, prim_i[k, 2]] == 0:
                    continue
                kk = prim_i[k, 0]
                first = prim_i[k, 1]
                if kk in (TRANS, TX, TY, TZ):
                    col = colmap[first]
                    if col < 0 or kind == ORIENTATION:
                        continue
                    s = swp * prim_f[k, 3]
                    for i in range(3):
                        jac[row + i, col] += s * waxis[k, 0, i]
                    continue
                n_cols = 3 if kk == EXP else 1
                sc = 1.0 if kk == EXP else prim_f[k, 3]
                d0 = x0 - worigin[k, 0]
                d1 = x1 - worigin[k, 1]
                d2 = x2 - worigin[k, 2]
                for c in range(n_cols):
                    col = colmap[first + c]
                    if col < 0:
                        continue
                    a0 = waxis[k, c, 0]
                    a1 = waxis[k, c, 1]
                    a2 = waxis[k, c, 2]
                    if kind != ORIENTATION:
                        s = swp * sc
                        jac[row, col] += s * (a1 * d2 - a2 * d1)
                        jac[row + 1, col] += s * (a2 * d0 - a0 * d2)
                        jac[row + 2, col] += s * (a0 * d1 - a1 * d0)
                    if kind != POSITION:  # J_l(e)^-1 times the angular column
                        s = sw * sc
                        for i in range(3):
                            jac[orow + i, col] += s * (
                                jli[i, 0] * a0 + jli[i, 1] * a1 + jli[i, 2] * a2
                            )
    for i in range(r.shape[0]):
        energy += r[i] * r[i]
    return 0.5 * energy


# --------------------------------------------------------------------------- linear algebra


@numba.njit(cache=True, fastmath={"contract"})
def _cholesky_solve(a: np.ndarray, b: np.ndarray, k: int) -> bool:
    """Solve a[:k, :k] y = b[:k] in place (b becomes y) by Cholesky; a is overwritten.
    Returns False (b untouched beyond use) when a is not numerically positive definite."""
    for j in range(k):
        d = a[j, j]
        for t in range(j):
            d -= a[j, t] * a[j, t]
        if not d > 0.0:
            return False
        d = math.sqrt(d)
        a[j, j] = d
        for i in range(j + 1, k):
            v = a[i, j]
            for t in range(j):
                v -= a[i, t] * a[j, t]
            a[i, j] = v / d
    for i in range(k):
        v = b[i]
        for t in range(i):
            v -= a[i, t] * b[t]
        b[i] = v / a[i, i]
    for i in range(k - 1, -1, -1):
        v = b[i]
        for t in range(i + 1, k):
            v -= a[t, i] * b[t]
        b[i] = v / a[i, i]
    return True


@numba.njit(cache=True, fastmath={"contract"})
def _step_diagonal(
    jac: np.ndarray,
    rhs: np.ndarray,
    m_inv: np.ndarray,
    mu: float,
    dz0: np.ndarray,
    z: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    dz: np.ndarray,
    amat: np.ndarray,
    y: np.ndarray,
    mb: np.ndarray,
    locked: np.ndarray,
    d_lock: np.ndarray,
) -> None:
    """:func:`_step` for a diagonal metric D: a locked variable drops out of the system (its
    column moves to the right-hand side), which stays m x m. The same step as the extra
    rows of the general case, since D is diagonal."""
    m = jac.shape[0]
    n = jac.shape[1]
    for it in range(CLAMP_PASSES + 1):
        for j in range(n):  # mb = D_free J^T
            d = 0.0 if locked[j] else m_inv[j, j]
            for i in range(m):
                mb[j, i] = d * jac[i, j]
        for i in range(m):
            for c in range(i + 1):
                v = 0.0
                for t in range(n):
                    v += jac[i, t] * mb[t, c]
                amat[i, c] = v
                amat[c, i] = v
            amat[i, i] += mu
            v = rhs[i]
            for j in range(n):
                if locked[j]:
                    v -= jac[i, j] * (d_lock[j] - dz0[j])
            y[i] = v
        if not _cholesky_solve(amat, y, m):
            for j in range(n):
                dz[j] = 0.0
            return
        for j in range(n):
            if locked[j]:
                dz[j] = d_lock[j]
                continue
            v = dz0[j]
            for i in range(m):
                v += mb[j, i] * y[i]
            dz[j] = v
        if it == CLAMP_PASSES:
            break
        new = 0
        for i in range(n):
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
        if new == 0:
            break


@numba.njit(cache=True, fastmath={"contract"})
def _step(
    jac: np.ndarray,
    rhs: np.ndarray,
    m_inv: np.ndarray,
    mu: float,
    dz0: np.ndarray,
    z: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    dz: np.ndarray,
    bmat: np.ndarray,
    amat: np.ndarray,
    y: np.ndarray,
    mb: np.ndarray,
    locked: np.ndarray,
    d_lock: np.ndarray,
    diag: bool,
) -> None:
    """The damped least-norm step with limit clamping (see differential.least_norm_step).

    rhs (m,) = dv - J dz0; ``diag``: m_inv is diagonal. Writes dz (n,)."""
    m = jac.shape[0]
    n = jac.shape[1]
    for i in range(n):
        locked[i] = False
    if diag:
        _step_diagonal(jac, rhs, m_inv, mu, dz0, z, lower, upper, dz, amat, y, mb, locked, d_lock)
        return
    n_locked = 0
    for it in range(CLAMP_PASSES + 1):
        k = m + n_locked
        # rows of B: J, then unit rows of the locked variables (in index order)
        b = jac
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
        # mb = M^-1 B^T (n, k); A = B M^-1 B^T
        if diag:
            for j in range(n):
                d = m_inv[j, j]
                for i in range(k):
                    mb[j, i] = d * b[i, j]
        else:
            for j in range(n):
                for i in range(k):
                    v = 0.0
                    for t in range(n):
                        v += m_inv[j, t] * b[i, t]
                    mb[j, i] = v
        for i in range(k):
            for c in range(i + 1):
                v = 0.0
                for t in range(n):
                    v += b[i, t] * mb[t, c]
                amat[i, c] = v
                amat[c, i] = v
        for i in range(m):
            amat[i, i] += mu
            y[i] = rhs[i]
        row = m
        for i in range(n):
            if locked[i]:
                y[row] = d_lock[i] - dz0[i]
                row += 1
        if not _cholesky_solve(amat, y, k):
            for j in range(n):
                dz[j] = 0.0
            return
        for j in range(n):
            v = dz0[j]
            for i in range(k):
                v += mb[j, i] * y[i]
            dz[j] = v
        if it == CLAMP_PASSES:
            break
        new = 0
        for i in range(n):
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
        if new == 0:
            break
        n_locked += new


# --------------------------------------------------------------------------- the solver


@numba.njit(cache=True, fastmath={"contract"})
def _solve_one(
    i: int,
    start: np.ndarray,
    targets: np.ndarray,
    bits: np.ndarray,
    chain: ChainTables,
    prob: KernelProblem,
    out_p: np.ndarray,
    out_f: np.ndarray,
    out_i: np.ndarray,
) -> None:
    """Solve problem i from the full pose ``start`` (P,), with restarts; write the results.

    opt_f: alpha, nullspace gain, lam0, min_damping, position tol, orientation tol.
    opt_i: max_iterations, restarts, has objective (0/1), seed, m_inv diagonal (0/1).
    out_f[i]: E, position error, orientation error; out_i[i]: iterations, attempts,
    converged (0/1). The algorithm is animkit.ik.differential.iterate's, attempt by attempt.
    """
    free, lower, upper, span = prob.free, prob.lower, prob.upper, prob.span
    m_inv, g_rows, h_free, opt_f, opt_i = (
        prob.m_inv,
        prob.g_rows,
        prob.h_free,
        prob.opt_f,
        prob.opt_i,
    )
    m = prob.rows
    alpha = opt_f[0]
    gain = opt_f[1]
    lam0 = opt_f[2]
    min_damping = opt_f[3]
    tol_p = opt_f[4]
    tol_o = opt_f[5]
    max_iter = opt_i[0]
    restarts = opt_i[1]
    has_obj = opt_i[2] != 0 and gain != 0.0
    diag = opt_i[4] != 0
    n = free.shape[0]
    dof = start.shape[0]
    n_prims = max(chain.prim_i.shape[0], 1)
    key = np.uint64(0)
    if restarts > 0:
        key = problem_key_one(np.uint64(opt_i[3]), bits[i])
    target = targets[i]
    # scratch
    world = np.empty((chain.slot_parent.shape[0], 3, 4))
    waxis = np.empty((n_prims, 3, 3))
    worigin = np.empty((n_prims, 3))
    s33 = np.empty((2, 3, 3))
    e3 = np.empty(3)
    p = start.copy()
    pt = start.copy()
    best_p = start.copy()
    z = np.empty(n)
    zt = np.empty(n)
    r = np.empty(m)
    rt = np.empty(m)
    jac = np.empty((m, n))
    jt = np.empty((m, n))
    errs = np.empty(2)
    errs_t = np.empty(2)
    dz = np.empty(n)
    dz0 = np.zeros(n)
    rhs = np.empty(m)
    bmat = np.empty((m + n, n))
    amat = np.empty((m + n, m + n))
    yv = np.empty(m + n)
    mb = np.empty((n, m + n))
    locked = np.zeros(n, dtype=np.bool_)
    d_lock = np.zeros(n)
    best_e = np.inf
    best_pos = 0.0
    best_ori = 0.0
    best_conv = False
    total = 0
    attempts = 0
    for attempt in range(restarts + 1):
        attempts += 1
        for j in range(n):
            if attempt == 0:
                v = start[free[j]]
            else:
                u = uniform_one(key, attempt, j)
                if span[j] < 0.0:
                    v = lower[j] + u * (upper[j] - lower[j])
                else:
                    v = start[free[j]] + (2.0 * u - 1.0) * span[j]
            z[j] = min(max(v, lower[j]), upper[j])
            p[free[j]] = z[j]
        energy = _evaluate(
            p, chain, prob, target, r, jac, True, world, waxis, worigin, errs, s33, e3
        )
        stall = attempt < restarts
        limit = min(max_iter, ATTEMPT_ITERATIONS) if stall else max_iter
        lam = lam0
        check = energy
        since = 0
        conv = errs[0] <= tol_p and errs[1] <= tol_o
        it = 0
        while not conv and it < limit:
            it += 1
            trace = 0.0
            for a in range(m):
                for j in range(n):
                    if diag:
                        v = m_inv[j, j] * jac[a, j]
                    else:
                        v = 0.0
                        for t in range(n):
                            v += m_inv[j, t] * jac[a, t]
                    trace += jac[a, j] * v
            mu = lam * energy + min_damping * (1.0 + trace / m)
            if has_obj:
                for j in range(n):  # grad g / 2 on the free variables: G p - h
                    v = -h_free[j]
                    for t in range(dof):
                        v += g_rows[j, t] * p[t]
                    dz[j] = v
                for j in range(n):
                    if diag:
                        v = m_inv[j, j] * dz[j]
                    else:
                        v = 0.0
                        for t in range(n):
                            v += m_inv[j, t] * dz[t]
                    dz0[j] = -gain * v
            for a in range(m):
                v = -alpha * r[a]
                for j in range(n):
                    v -= jac[a, j] * dz0[j]
                rhs[a] = v
            _step(
                jac, rhs, m_inv, mu, dz0, z, lower, upper, dz, bmat, amat, yv, mb, locked,
                d_lock, diag,
            )  # fmt: skip
            for j in range(n):
                zt[j] = min(max(z[j] + dz[j], lower[j]), upper[j])
                pt[free[j]] = zt[j]
            e_t = _evaluate(
                pt, chain, prob, target, rt, jt, True, world, waxis, worigin, errs_t, s33, e3
            )
            if e_t < energy:  # accept: the trial's buffers become the current ones
                energy = e_t
                z, zt = zt, z
                p, pt = pt, p
                r, rt = rt, r
                jac, jt = jt, jac
                errs, errs_t = errs_t, errs
                lam = max(lam * LAM_DOWN, LAM_MIN)
            else:
                lam = min(lam * LAM_UP, LAM_MAX)
            conv = errs[0] <= tol_p and errs[1] <= tol_o
            since += 1
            if since >= STALL_WINDOW:
                if stall and energy > (1.0 - STALL_RATIO) * check:
                    break
                check = energy
                since = 0
        total += it
        if attempt == 0 or (conv and not best_conv) or (conv == best_conv and energy < best_e):
            best_e = energy
            best_pos = errs[0]
            best_ori = errs[1]
            best_conv = conv
            for j in range(dof):
                best_p[j] = p[j]
        if conv:
            break
    for j in range(dof):
        out_p[i, j] = best_p[j]
    out_f[i, 0] = best_e
    out_f[i, 1] = best_pos
    out_f[i, 2] = best_ori
    out_i[i, 0] = total
    out_i[i, 1] = attempts
    out_i[i, 2] = 1 if best_conv else 0


@numba.njit(cache=True, fastmath={"contract"})
def _solve_serial(
    starts: np.ndarray,
    targets: np.ndarray,
    bits: np.ndarray,
    chain: ChainTables,
    prob: KernelProblem,
    sequential: bool,
    out_p: np.ndarray,
    out_f: np.ndarray,
    out_i: np.ndarray,
) -> None:
    """Every problem in turn; ``sequential``: problem i starts from problem i - 1's answer
    (its free variables), as IK over time does."""
    free = prob.free
    start = np.empty(starts.shape[1])
    for i in range(starts.shape[0]):
        for j in range(starts.shape[1]):
            start[j] = starts[i, j]
        if sequential and i > 0:
            for j in range(free.shape[0]):
                start[free[j]] = out_p[i - 1, free[j]]
        _solve_one(i, start, targets, bits, chain, prob, out_p, out_f, out_i)


@numba.njit(cache=True, fastmath={"contract"}, parallel=True)
def _solve_parallel(
    starts: np.ndarray,
    targets: np.ndarray,
    bits: np.ndarray,
    chain: ChainTables,
    prob: KernelProblem,
    out_p: np.ndarray,
    out_f: np.ndarray,
    out_i: np.ndarray,
) -> None:
    """Every problem, in parallel over problems."""
    for i in numba.prange(starts.shape[0]):
        _solve_one(i, starts[i].copy(), targets, bits, chain, prob, out_p, out_f, out_i)


_SERIAL: Any = _solve_serial
_PARALLEL: Any = _solve_parallel
PARALLEL_FROM = 64  # batches at least this large run in parallel


def solve_batch(
    chain: ChainTables,
    prob: KernelProblem,
    starts: FloatArray,
    targets: FloatArray,
    sequential: bool = False,
) -> tuple[FloatArray, FloatArray, IntArray]:
    """Run the compiled solver on N problems: starts (N, P), packed targets (N, T).

    Returns (params (N, P), floats (N, 3) = E, position error, orientation error,
    ints (N, 3) = iterations, attempts, converged)."""
    n_batch, dof = starts.shape
    out_p = np.empty((n_batch, dof))
    out_f = np.empty((n_batch, 3))
    out_i = np.empty((n_batch, 3), dtype=np.int64)
    bits = targets.view(np.uint64)
    if sequential or n_batch < PARALLEL_FROM:
        _SERIAL(starts, targets, bits, chain, prob, sequential, out_p, out_f, out_i)
    else:
        _PARALLEL(starts, targets, bits, chain, prob, out_p, out_f, out_i)
    return out_p, out_f, out_i


@numba.njit(cache=True)
def _evaluate_many(
    p: np.ndarray,
    targets: np.ndarray,
    chain: ChainTables,
    prob: KernelProblem,
    out_r: np.ndarray,
    out_j: np.ndarray,
    out_e: np.ndarray,
) -> None:
    n_prims = max(chain.prim_i.shape[0], 1)
    world = np.empty((chain.slot_parent.shape[0], 3, 4))
    waxis = np.empty((n_prims, 3, 3))
    worigin = np.empty((n_prims, 3))
    s33 = np.empty((2, 3, 3))
    e3 = np.empty(3)
    for i in range(p.shape[0]):
        _evaluate(
            p[i], chain, prob, targets[i], out_r[i], out_j[i], True, world, waxis, worigin,
            out_e[i], s33, e3,
        )  # fmt: skip


def evaluate(
    chain: ChainTables, prob: KernelProblem, p: FloatArray, targets: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The compiled residuals (N, m) and Jacobians (N, m, n) (rows scaled by sqrt(weight),
    position rows also by 1 / L) and errors (N, 2) (position, orientation) at poses p
    (N, P): what the solver sees, for the tests to compare with the numpy constraints."""
    n_batch = p.shape[0]
    out_r = np.empty((n_batch, prob.rows))
    out_j = np.empty((n_batch, prob.rows, prob.free.shape[0]))
    out_e = np.empty((n_batch, 2))
    _evaluate_many(
        np.ascontiguousarray(p), np.ascontiguousarray(targets), chain, prob, out_r, out_j, out_e
    )
    return out_r, out_j, out_e
