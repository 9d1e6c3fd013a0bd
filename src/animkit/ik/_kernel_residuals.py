"""The compiled residuals of the IK constraints: forward kinematics along the chains, the
weighted residual and its Jacobian (one problem at a time, no Python in the loop).

Tables: the skeleton's read-only :class:`~animkit.skeleton.tables.ChainTables` of the
constrained joints (``sk.chains(joints)``, gathered once from ``sk.tables``):

- slots: the joints on the constraints' chains, in topological order. ``slot_parent`` (S,)
  (slot index, -1 for a root), ``slot_offset`` (S, 3, 4) child_to_parent rest transforms,
  ``prim_start`` (S + 1,): slot s owns primitives ``prim_start[s]:prim_start[s + 1]``.
- primitives: ``prim_i`` (K, 3) kind, parameter index, slot; ``prim_f`` (K, 5) axis (3),
  scale, bias: the primitive's value is ``scale * p[param] + bias`` (an exp-map primitive
  reads p[param:param + 3]).

and a :class:`KernelProblem`: ``con_i`` (C, 4) kind (0 position, 1 orientation, 2 pose),
slot, first row, first target number; ``con_f`` (C, 5) point (3), sqrt(weight) (the
orientation rows) and sqrt(weight) / L (the position rows, L the characteristic length: the
rows are dimensionless, see :mod:`animkit.ik.scaling`); ``anc`` (C, S) 1 where slot s is on
constraint c's chain. The per-primitive maths comes from :mod:`animkit.skeleton.primitives`.

Errors that are NaN (a pose whose forward kinematics is not finite) stay NaN, so that such
a pose never counts as converged.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from animkit.ik.constraints import ORIENTATION, POSE, POSITION
from animkit.skeleton.primitives import (
    axis_angle,
    exp_coefficients,
    left_jacobian_inverse,
    rotation_log,
    skew_series,
)
from animkit.skeleton.tables import EXP, ROT, ROTX, ROTY, ROTZ, TRANS, TX, TY, TZ, ChainTables
from animkit.typing import FloatArray, IntArray

__all__ = [
    "KernelChain", "KernelProblem", "evaluate", "forward_chain", "residuals", "rotate_frame",
]  # fmt: skip


class KernelChain(NamedTuple):
    """The fields of :class:`~animkit.skeleton.tables.ChainTables` that the kernels walk
    (any object with these attributes serves)."""

    slot_parent: IntArray
    slot_offset: FloatArray
    prim_start: IntArray
    prim_i: IntArray
    prim_f: FloatArray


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
        opt_f: alpha, null-space gain, lam0, min damping, position and orientation tolerances,
            restart spread.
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


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def rotate_frame(
    axis: int,
    c: float,
    sn: float,
    m00: float,
    m01: float,
    m02: float,
    m10: float,
    m11: float,
    m12: float,
    m20: float,
    m21: float,
    m22: float,
) -> tuple[float, float, float, float, float, float, float, float, float]:
    """The rotation part of a running transform times a rotation by the angle (cos c,
    sin sn) about its local axis ``axis`` (0 x, 1 y, 2 z): the nine entries, row-major."""
    if axis == 2:
        m00, m01 = c * m00 + sn * m01, c * m01 - sn * m00
        m10, m11 = c * m10 + sn * m11, c * m11 - sn * m10
        m20, m21 = c * m20 + sn * m21, c * m21 - sn * m20
    elif axis == 0:
        m01, m02 = c * m01 + sn * m02, c * m02 - sn * m01
        m11, m12 = c * m11 + sn * m12, c * m12 - sn * m11
        m21, m22 = c * m21 + sn * m22, c * m22 - sn * m21
    else:
        m00, m02 = c * m00 - sn * m02, c * m02 + sn * m00
        m10, m12 = c * m10 - sn * m12, c * m12 + sn * m10
        m20, m22 = c * m20 - sn * m22, c * m22 + sn * m20
    return m00, m01, m02, m10, m11, m12, m20, m21, m22


@numba.njit(cache=True, fastmath={"contract"})
def forward_chain(
    p: np.ndarray,
    chain: ChainTables | KernelChain,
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
            if kind in (ROTX, ROTY, ROTZ, TX, TY, TZ):
                ax = 0 if kind in (ROTX, TX) else (1 if kind in (ROTY, TY) else 2)
                if kind in (ROTX, ROTY, ROTZ):  # (the axis column is left unchanged)
                    m00, m01, m02, m10, m11, m12, m20, m21, m22 = rotate_frame(
                        ax, math.cos(q), math.sin(q), m00, m01, m02, m10, m11, m12, m20, m21, m22
                    )
                a0 = m00 if ax == 0 else (m01 if ax == 1 else m02)
                a1 = m10 if ax == 0 else (m11 if ax == 1 else m12)
                a2 = m20 if ax == 0 else (m21 if ax == 1 else m22)
                if want:
                    waxis[k, 0, 0] = a0
                    waxis[k, 0, 1] = a1
                    waxis[k, 0, 2] = a2
                if kind in (TX, TY, TZ):
                    m03 += q * a0
                    m13 += q * a1
                    m23 += q * a2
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
def residuals(
    p: np.ndarray,
    chain: ChainTables | KernelChain,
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
    forward_chain(p, chain, world, waxis, worigin, want)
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
        residuals(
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
