"""The compiled solver's path for the commonest problem: one full-pose constraint on a serial
chain whose every variable is one revolute primitive (an arm: the Panda, a UR5, a limb).

The chain is flattened once per call into K steps, "fixed transform ``pre[k]``, then a
rotation about local axis ``axis[k]``", and a ``tail`` to the constrained frame (the
constraint's point folded in), so that an iteration walks K steps in registers: no table
lookups, no per-slot world transforms, Jacobian columns a_k x (x - o_k) and J_l(e)^-1 a_k as
the walk goes. The algorithm is :func:`animkit.ik._kernel._solve_one`'s, step for step (the
tests compare the two); problems outside this shape take the general kernel.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from animkit.ik._kernel_residuals import KernelChain, KernelProblem
from animkit.ik._kernel_step import CLAMP_PASSES, lock_crossings
from animkit.ik._random import problem_key_one, uniform_one
from animkit.ik.constraints import POSE
from animkit.skeleton.primitives import left_jacobian_inverse, rotation_log
from animkit.skeleton.tables import ROTX, ROTY, ROTZ, ChainTables

__all__ = ["RevoluteChain", "revolute_chain", "revolute_residuals", "solve_one_revolute"]

RevoluteChain = tuple[bool, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]

# the Levenberg-Marquardt and restart constants of animkit.ik._kernel (which imports this
# module, so they are defined here and re-exported there)
STALL_WINDOW = 4
STALL_RATIO = 5e-2
LAM_MIN = 1e-9
LAM_MAX = 1e9
LAM_DOWN = 0.7  # lam *= LAM_DOWN after an accepted step
LAM_UP = 4.0  # lam *= LAM_UP after a rejected one
ATTEMPT_ITERATIONS = 1000000  # iterations of an attempt that a restart follows


@numba.njit(cache=True, inline="always")
def _compose(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """out = a @ b for 3x4 rigid transforms (out may not alias a or b)."""
    for i in range(3):
        for c in range(4):
            v = a[i, 0] * b[0, c] + a[i, 1] * b[1, c] + a[i, 2] * b[2, c]
            out[i, c] = v + a[i, 3] if c == 3 else v


@numba.njit(cache=True)
def revolute_chain(chain: ChainTables | KernelChain, prob: KernelProblem) -> RevoluteChain:
    """(ok, pre (K, 3, 4), axis (K,) 0/1/2, param (K,), scale_bias (K, 2), tail (3, 4)).

    ok: the problem has this shape -- one pose constraint (6 rows), a diagonal metric, no
    objective pull, the constrained joint's ancestors a serial chain of slots whose
    primitives are ROTX/ROTY/ROTZ, each reading its own free variable, and no other free
    variable. ``tail``: the transform from the frame after the last rotation to the
    constrained frame, translated to the constraint's point."""
    slot_parent, slot_offset, prim_start = chain.slot_parent, chain.slot_offset, chain.prim_start
    prim_i, prim_f = chain.prim_i, chain.prim_f
    n_prims = prim_i.shape[0]
    pre = np.zeros((max(n_prims, 1), 3, 4))
    axis = np.zeros(max(n_prims, 1), dtype=np.int64)
    param = np.zeros(max(n_prims, 1), dtype=np.int64)
    scale_bias = np.zeros((max(n_prims, 1), 2))
    tail = np.zeros((3, 4))
    opt_f, opt_i = prob.opt_f, prob.opt_i
    ok = (
        prob.con_i.shape[0] == 1
        and prob.con_i[0, 0] == POSE
        and prob.rows == 6
        and opt_i[4] != 0
        and (opt_i[2] == 0 or opt_f[1] == 0.0)
    )
    if not ok:
        return False, pre, axis, param, scale_bias, tail
    end = prob.con_i[0, 1]
    cur = np.zeros((3, 4))
    tmp = np.zeros((3, 4))
    for i in range(3):
        cur[i, i] = 1.0
    k = 0
    last = -1
    used = np.zeros(prob.colmap.shape[0], dtype=np.bool_)
    for s in range(slot_parent.shape[0]):
        if prob.anc[0, s] == 0:
            for t in range(prim_start[s], prim_start[s + 1]):
                if prob.colmap[prim_i[t, 1]] >= 0:  # a free variable off the path
                    return False, pre, axis, param, scale_bias, tail
            continue
        if slot_parent[s] != last:
            return False, pre, axis, param, scale_bias, tail
        last = s
        _compose(cur, slot_offset[s], tmp)
        cur[:, :] = tmp
        for t in range(prim_start[s], prim_start[s + 1]):
            kind = prim_i[t, 0]
            first = prim_i[t, 1]
            if kind != ROTX and kind != ROTY and kind != ROTZ:
                return False, pre, axis, param, scale_bias, tail
            if prob.colmap[first] < 0 or used[first]:
                return False, pre, axis, param, scale_bias, tail
            used[first] = True
            pre[k] = cur
            axis[k] = 0 if kind == ROTX else (1 if kind == ROTY else 2)
            param[k] = first
            scale_bias[k, 0] = prim_f[t, 3]
            scale_bias[k, 1] = prim_f[t, 4]
            k += 1
            cur[:, :] = 0.0
            for i in range(3):
                cur[i, i] = 1.0
    if last != end or k != prob.free.shape[0] or k == 0:
        return False, pre, axis, param, scale_bias, tail
    pt = prob.con_f[0]
    for i in range(3):
        tail[i, 0], tail[i, 1], tail[i, 2] = cur[i, 0], cur[i, 1], cur[i, 2]
        tail[i, 3] = cur[i, 0] * pt[0] + cur[i, 1] * pt[1] + cur[i, 2] * pt[2] + cur[i, 3]
    return True, pre[:k], axis[:k], param[:k], scale_bias[:k], tail


@numba.njit(cache=True, fastmath={"contract"})
def revolute_residuals(
    p: np.ndarray,
    rc: RevoluteChain,
    cols: np.ndarray,
    sw: float,
    swp: float,
    target: np.ndarray,
    r: np.ndarray,
    jac: np.ndarray,
    errs: np.ndarray,
    rot: np.ndarray,
    jli: np.ndarray,
    e: np.ndarray,
    org: np.ndarray,
) -> float:
    """:func:`animkit.ik._kernel_residuals.residuals` of the pose constraint on the chain
    ``rc`` (:func:`revolute_chain`): r (6,), jac (6, n) with the step k in column cols[k];
    errs = position and orientation errors. Returns E = |r|^2 / 2. rot, jli (3, 3), e (3,)
    and org (K, 6) (origins and axes) are scratch."""
    pre, axis, param, sb, tail = rc[1], rc[2], rc[3], rc[4], rc[5]
    m00, m01, m02, m03 = 1.0, 0.0, 0.0, 0.0
    m10, m11, m12, m13 = 0.0, 1.0, 0.0, 0.0
    m20, m21, m22, m23 = 0.0, 0.0, 1.0, 0.0
    for k in range(pre.shape[0]):
        o = pre[k]
        a0, a1, a2 = m00, m01, m02
        m00 = a0 * o[0, 0] + a1 * o[1, 0] + a2 * o[2, 0]
        m01 = a0 * o[0, 1] + a1 * o[1, 1] + a2 * o[2, 1]
        m02 = a0 * o[0, 2] + a1 * o[1, 2] + a2 * o[2, 2]
        m03 = a0 * o[0, 3] + a1 * o[1, 3] + a2 * o[2, 3] + m03
        a0, a1, a2 = m10, m11, m12
        m10 = a0 * o[0, 0] + a1 * o[1, 0] + a2 * o[2, 0]
        m11 = a0 * o[0, 1] + a1 * o[1, 1] + a2 * o[2, 1]
        m12 = a0 * o[0, 2] + a1 * o[1, 2] + a2 * o[2, 2]
        m13 = a0 * o[0, 3] + a1 * o[1, 3] + a2 * o[2, 3] + m13
        a0, a1, a2 = m20, m21, m22
        m20 = a0 * o[0, 0] + a1 * o[1, 0] + a2 * o[2, 0]
        m21 = a0 * o[0, 1] + a1 * o[1, 1] + a2 * o[2, 1]
        m22 = a0 * o[0, 2] + a1 * o[1, 2] + a2 * o[2, 2]
        m23 = a0 * o[0, 3] + a1 * o[1, 3] + a2 * o[2, 3] + m23
        org[k, 0], org[k, 1], org[k, 2] = m03, m13, m23
        q = sb[k, 0] * p[param[k]] + sb[k, 1]
        c = math.cos(q)
        sn = math.sin(q)
        ax = axis[k]
        if ax == 2:
            org[k, 3], org[k, 4], org[k, 5] = m02, m12, m22
            m00, m01 = c * m00 + sn * m01, c * m01 - sn * m00
            m10, m11 = c * m10 + sn * m11, c * m11 - sn * m10
            m20, m21 = c * m20 + sn * m21, c * m21 - sn * m20
        elif ax == 0:
            org[k, 3], org[k, 4], org[k, 5] = m00, m10, m20
            m01, m02 = c * m01 + sn * m02, c * m02 - sn * m01
            m11, m12 = c * m11 + sn * m12, c * m12 - sn * m11
            m21, m22 = c * m21 + sn * m22, c * m22 - sn * m21
        else:
            org[k, 3], org[k, 4], org[k, 5] = m01, m11, m21
            m00, m02 = c * m00 - sn * m02, c * m02 + sn * m00
            m10, m12 = c * m10 - sn * m12, c * m12 + sn * m10
            m20, m22 = c * m20 - sn * m22, c * m22 + sn * m20
    o = tail
    x0 = m00 * o[0, 3] + m01 * o[1, 3] + m02 * o[2, 3] + m03
    x1 = m10 * o[0, 3] + m11 * o[1, 3] + m12 * o[2, 3] + m13
    x2 = m20 * o[0, 3] + m21 * o[1, 3] + m22 * o[2, 3] + m23
    for c3 in range(3):  # the constrained frame's rotation, times the target's transpose
        w0 = m00 * o[0, c3] + m01 * o[1, c3] + m02 * o[2, c3]
        w1 = m10 * o[0, c3] + m11 * o[1, c3] + m12 * o[2, c3]
        w2 = m20 * o[0, c3] + m21 * o[1, c3] + m22 * o[2, c3]
        jli[0, c3], jli[1, c3], jli[2, c3] = w0, w1, w2
    for i in range(3):
        for c3 in range(3):
            rot[i, c3] = (
                jli[i, 0] * target[3 + 3 * c3]
                + jli[i, 1] * target[4 + 3 * c3]
                + jli[i, 2] * target[5 + 3 * c3]
            )
    d0 = x0 - target[0]
    d1 = x1 - target[1]
    d2 = x2 - target[2]
    errs[0] = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    r[0] = swp * d0
    r[1] = swp * d1
    r[2] = swp * d2
    errs[1] = rotation_log(rot, e)
    for i in range(3):
        r[3 + i] = sw * e[i]
    left_jacobian_inverse(e, jli)
    for k in range(pre.shape[0]):
        col = cols[k]
        s = sb[k, 0]
        a0, a1, a2 = org[k, 3], org[k, 4], org[k, 5]
        d0 = x0 - org[k, 0]
        d1 = x1 - org[k, 1]
        d2 = x2 - org[k, 2]
        sp = swp * s
        jac[0, col] = sp * (a1 * d2 - a2 * d1)
        jac[1, col] = sp * (a2 * d0 - a0 * d2)
        jac[2, col] = sp * (a0 * d1 - a1 * d0)
        so = sw * s
        for i in range(3):
            jac[3 + i, col] = so * (jli[i, 0] * a0 + jli[i, 1] * a1 + jli[i, 2] * a2)
    energy = 0.0
    for i in range(6):
        energy += r[i] * r[i]
    return 0.5 * energy


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def _cholesky6(a: np.ndarray, b: np.ndarray) -> bool:
    """:func:`animkit.ik._kernel_step.cholesky_solve` for k = 6 (fixed trip counts)."""
    for j in range(6):
        d = a[j, j]
        for t in range(j):
            d -= a[j, t] * a[j, t]
        if not d > 0.0:
            return False
        d = math.sqrt(d)
        a[j, j] = d
        for i in range(j + 1, 6):
            v = a[i, j]
            for t in range(j):
                v -= a[i, t] * a[j, t]
            a[i, j] = v / d
    for i in range(6):
        v = b[i]
        for t in range(i):
            v -= a[i, t] * b[t]
        b[i] = v / a[i, i]
    for i in range(5, -1, -1):
        v = b[i]
        for t in range(i + 1, 6):
            v -= a[t, i] * b[t]
        b[i] = v / a[i, i]
    return True


@numba.njit(cache=True, fastmath={"contract"})
def step6(
    jac: np.ndarray,
    rhs: np.ndarray,
    d_inv: np.ndarray,
    mu: float,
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
    """:func:`animkit.ik._kernel_step.damped_step` for 6 rows, a diagonal metric d_inv (n,)
    and no null-space step: a locked variable's column moves to the right-hand side."""
    n = jac.shape[1]
    for j in range(n):
        locked[j] = False
    for it in range(CLAMP_PASSES + 1):
        for j in range(n):  # mb = D_free J^T
            d = 0.0 if locked[j] else d_inv[j]
            for i in range(6):
                mb[j, i] = d * jac[i, j]
        for i in range(6):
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
                    v -= jac[i, j] * d_lock[j]
            y[i] = v
        if not _cholesky6(amat, y):
            for j in range(n):
                dz[j] = 0.0
            return
        for j in range(n):
            if locked[j]:
                dz[j] = d_lock[j]
                continue
            v = 0.0
            for i in range(6):
                v += mb[j, i] * y[i]
            dz[j] = v
        if it == CLAMP_PASSES:
            break
        if lock_crossings(z, dz, lower, upper, locked, d_lock) == 0:
            break


@numba.njit(cache=True, fastmath={"contract"})
def solve_one_revolute(
    i: int,
    start: np.ndarray,
    targets: np.ndarray,
    bits: np.ndarray,
    rc: RevoluteChain,
    prob: KernelProblem,
    out_p: np.ndarray,
    out_f: np.ndarray,
    out_i: np.ndarray,
) -> None:
    """:func:`animkit.ik._kernel._solve_one` on a chain that :func:`revolute_chain` accepts
    (no objective pull, a diagonal metric): the same attempts, steps and outputs."""
    free, lower, upper, span = prob.free, prob.lower, prob.upper, prob.span
    m_inv, opt_f, opt_i = prob.m_inv, prob.opt_f, prob.opt_i
    m = 6
    alpha = opt_f[0]
    lam0 = opt_f[2]
    min_damping = opt_f[3]
    tol_p = opt_f[4]
    tol_o = opt_f[5]
    max_iter = opt_i[0]
    restarts = opt_i[1]
    sw = prob.con_f[0, 3]
    swp = prob.con_f[0, 4]
    n = free.shape[0]
    dof = start.shape[0]
    cols = np.empty(n, dtype=np.int64)
    param = rc[3]
    for k in range(n):
        cols[k] = prob.colmap[param[k]]
    key = np.uint64(0)
    if restarts > 0:
        key = problem_key_one(np.uint64(opt_i[3]), bits[i])
    target = targets[i]
    rot = np.empty((3, 3))
    jli = np.empty((3, 3))
    e3 = np.empty(3)
    org = np.empty((n, 6))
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
    rhs = np.empty(m)
    amat = np.empty((m, m))
    yv = np.empty(m)
    mb = np.empty((n, m))
    d_inv = np.empty(n)
    for j in range(n):
        d_inv[j] = m_inv[j, j]
    locked = np.zeros(n, dtype=np.bool_)
    d_lock = np.zeros(n)
    trace_d = 0.0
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
        energy = revolute_residuals(p, rc, cols, sw, swp, target, r, jac, errs, rot, jli, e3, org)
        stall = attempt < restarts
        limit = min(max_iter, ATTEMPT_ITERATIONS) if stall else max_iter
        lam = lam0
        check = energy
        since = 0
        conv = errs[0] <= tol_p and errs[1] <= tol_o
        it = 0
        while not conv and it < limit:
            it += 1
            trace_d = 0.0
            for a in range(m):
                for j in range(n):
                    v = d_inv[j] * jac[a, j]
                    trace_d += jac[a, j] * v
            mu = lam * energy + min_damping * (1.0 + trace_d / m)
            for a in range(m):
                rhs[a] = -alpha * r[a]
            step6(jac, rhs, d_inv, mu, z, lower, upper, dz, amat, yv, mb, locked, d_lock)
            for j in range(n):
                zt[j] = min(max(z[j] + dz[j], lower[j]), upper[j])
                pt[free[j]] = zt[j]
            e_t = revolute_residuals(
                pt, rc, cols, sw, swp, target, rt, jt, errs_t, rot, jli, e3, org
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
