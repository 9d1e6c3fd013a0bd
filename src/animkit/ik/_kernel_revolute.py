"""The compiled residuals for the commonest problem: one full-pose constraint on a serial
chain whose every variable is one revolute primitive (an arm: the Panda, a UR5, a limb).

The chain is flattened once per call into K steps, "fixed transform ``pre[k]``, then a
rotation about local axis ``axis[k]``", and a ``tail`` to the constrained frame (the
constraint's point folded in), so that an evaluation walks K steps in registers: no table
lookups, no per-slot world transforms, Jacobian columns a_k x (x - o_k) and J_l(e)^-1 a_k as
the walk goes. :func:`animkit.ik._kernel._solve_one` runs the same iterations on these
residuals or on the general ones of :mod:`animkit.ik._kernel_residuals` (the tests compare
the two); problems outside this shape take the general residuals.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from animkit.ik._kernel_residuals import KernelChain, KernelProblem, rotate_frame
from animkit.ik.constraints import POSE
from animkit.skeleton.primitives import left_jacobian_inverse, rotation_log
from animkit.skeleton.tables import ROTX, ROTY, ROTZ, ChainTables

__all__ = ["RevoluteChain", "revolute_chain", "revolute_residuals"]

RevoluteChain = tuple[bool, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]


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
        ax = axis[k]
        org[k, 3] = m00 if ax == 0 else (m01 if ax == 1 else m02)
        org[k, 4] = m10 if ax == 0 else (m11 if ax == 1 else m12)
        org[k, 5] = m20 if ax == 0 else (m21 if ax == 1 else m22)
        m00, m01, m02, m10, m11, m12, m20, m21, m22 = rotate_frame(
            ax, math.cos(q), math.sin(q), m00, m01, m02, m10, m11, m12, m20, m21, m22
        )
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
