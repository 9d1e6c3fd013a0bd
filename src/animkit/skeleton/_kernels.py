"""Compiled (numba) kernels for batched forward kinematics and Jacobians.

The skeleton is flattened at construction into primitive tables (see
:class:`animkit.skeleton.Skeleton`); these kernels walk them with no Python in the loop.
Poses are processed in blocks of ``BLOCK``, structure-of-arrays: a rigid transform is 12
rows (the upper 3x4, row-major) of ``BLOCK`` lanes, so that every step is a loop over the
lanes that the compiler turns into SIMD instructions. Sines and cosines come from
:func:`_sincos`, a branch-free (hence vectorizable) evaluation accurate to about an ulp.

Tables (K primitives over J joints, P parameters):
    parents (J,) int64, offsets (J, 4, 4) child_to_parent rest transforms,
    prim_start (J + 1,) int64: joint j owns primitives prim_start[j]:prim_start[j + 1],
    kinds (K,) int64 (the constants below), axes (K, 3) unit axes in the joint frame,
    params (K,) int64 parameter index (the first of three for EXP), scales (K,) and
    biases (K,): the primitive's value is scales[k] * p[params[k]] + biases[k].
"""

from __future__ import annotations

import math

import numba
import numpy as np

from animkit.skeleton.primitives import axis_angle, exp_coefficients, skew_series
from animkit.skeleton.tables import (
    EXP,
    ROT,
    ROTX,
    ROTY,
    ROTZ,
    TRANS,
    TX,
    TY,
    TZ,
)

__all__ = ["EXP", "ROT", "ROTX", "ROTY", "ROTZ", "TRANS", "TX", "TY", "TZ"]

BLOCK = 32  # poses per block

# pi/2 in three parts: the first two have 33 significant bits, so k * part is exact for
# |k| < 2**20 (Cody-Waite reduction); the split was computed from 110 digits of pi.
_PIO2_HI = float.fromhex("0x1.921fb54400000p+0")
_PIO2_MID = float.fromhex("0x1.0b4611a600000p-34")
_PIO2_LO = float.fromhex("0x1.3198a2e037073p-69")
_TWO_OVER_PI = float.fromhex("0x1.45f306dc9c883p-1")
_REDUCE_LIMIT = 5.0e5  # beyond |x| this, _sincos defers to math.sin / math.cos

# Taylor coefficients (-1)**n / (2n + 1)! and (-1)**n / (2n)!: on |r| <= pi/4 the first
# omitted terms are below 1e-19.
_S = tuple((-1.0) ** n / math.factorial(2 * n + 1) for n in range(1, 9))
_C = tuple((-1.0) ** n / math.factorial(2 * n) for n in range(1, 10))
_S1, _S2, _S3, _S4, _S5, _S6, _S7, _S8 = _S
_C1, _C2, _C3, _C4, _C5, _C6, _C7, _C8, _C9 = _C


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def _sincos(x: float) -> tuple[float, float]:
    """(sin x, cos x) without branches, accurate for |x| <= _REDUCE_LIMIT."""
    k = math.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - k * _PIO2_HI) - k * _PIO2_MID) - k * _PIO2_LO
    r2 = r * r
    s = r + r * r2 * (
        _S1 + r2 * (_S2 + r2 * (_S3 + r2 * (_S4 + r2 * (_S5 + r2 * (_S6 + r2 * (_S7 + r2 * _S8))))))
    )
    c = 1.0 + r2 * (
        _C1
        + r2
        * (
            _C2
            + r2 * (_C3 + r2 * (_C4 + r2 * (_C5 + r2 * (_C6 + r2 * (_C7 + r2 * (_C8 + r2 * _C9))))))
        )
    )
    n = np.int64(k) & 3
    s_out = c if (n & 1) == 1 else s
    c_out = s if (n & 1) == 1 else c
    s_out = -s_out if (n & 2) == 2 else s_out
    c_out = -c_out if ((n + 1) & 2) == 2 else c_out
    return s_out, c_out


@numba.njit(cache=True, fastmath={"contract"})
def sincos_array(x: np.ndarray, s: np.ndarray, c: np.ndarray) -> None:
    """s, c = sin(x), cos(x) elementwise (1-D), as the kernels compute them (for tests)."""
    for i in range(x.shape[0]):
        s[i], c[i] = _sincos(x[i])
    for i in range(x.shape[0]):
        if abs(x[i]) > _REDUCE_LIMIT:
            s[i] = math.sin(x[i])
            c[i] = math.cos(x[i])


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def _skew_series(
    rx: float, ry: float, rz: float, b1: float, b2: float, out: np.ndarray, i: int
) -> None:
    """out[0:9, i] = I + b1 [r]x + b2 [r]x^2, row-major."""
    (
        out[0, i], out[1, i], out[2, i], out[3, i], out[4, i], out[5, i], out[6, i],
        out[7, i], out[8, i],
    ) = skew_series(rx, ry, rz, b1, b2)  # fmt: skip


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def _exp_lanes(pt: np.ndarray, first: int, nb: int, left_jacobian: bool, out: np.ndarray) -> None:
    """out[0:9, i] = R(r) (or its left Jacobian J_l(r)) row-major for the rotation vector
    r = pt[first:first + 3, i] of every lane."""
    for i in range(nb):
        rx = pt[first, i]
        ry = pt[first + 1, i]
        rz = pt[first + 2, i]
        a, b, c = exp_coefficients(rx * rx + ry * ry + rz * rz)
        if left_jacobian:
            _skew_series(rx, ry, rz, b, c, out, i)
        else:
            _skew_series(rx, ry, rz, a, b, out, i)


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def _rotate_by(w: np.ndarray, rot: np.ndarray, nb: int) -> None:
    """w[:, :3] = w[:, :3] @ rot for 12-row w and 9-row (row-major 3x3) rot, lane-wise."""
    for r in range(3):
        for i in range(nb):
            a0 = w[4 * r, i]
            a1 = w[4 * r + 1, i]
            a2 = w[4 * r + 2, i]
            w[4 * r, i] = a0 * rot[0, i] + a1 * rot[3, i] + a2 * rot[6, i]
            w[4 * r + 1, i] = a0 * rot[1, i] + a1 * rot[4, i] + a2 * rot[7, i]
            w[4 * r + 2, i] = a0 * rot[2, i] + a1 * rot[5, i] + a2 * rot[8, i]


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def _values(pt: np.ndarray, first: int, scale: float, bias: float, nb: int, q: np.ndarray) -> None:
    for i in range(nb):
        q[i] = scale * pt[first, i] + bias


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def _sincos_lanes(q: np.ndarray, nb: int, s: np.ndarray, c: np.ndarray) -> None:
    for i in range(nb):
        s[i], c[i] = _sincos(q[i])
    for i in range(nb):
        if abs(q[i]) > _REDUCE_LIMIT:
            s[i] = math.sin(q[i])
            c[i] = math.cos(q[i])


@numba.njit(cache=True, fastmath={"contract"})
def _apply(
    w: np.ndarray,
    kind: int,
    axis: np.ndarray,
    pt: np.ndarray,
    first: int,
    scale: float,
    bias: float,
    nb: int,
    q: np.ndarray,
    s: np.ndarray,
    c: np.ndarray,
    work: np.ndarray,
) -> None:
    """w = w @ primitive in every lane; w is 12 rows (3x4 row-major) by lanes."""
    if kind == EXP:
        _exp_lanes(pt, first, nb, False, work)
        _rotate_by(w, work, nb)
        return
    _values(pt, first, scale, bias, nb, q)
    if kind in (TX, TY, TZ):
        col = kind - TX
        for r in range(3):
            for i in range(nb):
                w[4 * r + 3, i] += q[i] * w[4 * r + col, i]
        return
    if kind == TRANS:
        ax0 = axis[0]
        ax1 = axis[1]
        ax2 = axis[2]
        for r in range(3):
            for i in range(nb):
                w[4 * r + 3, i] += q[i] * (
                    w[4 * r, i] * ax0 + w[4 * r + 1, i] * ax1 + w[4 * r + 2, i] * ax2
                )
        return
    _sincos_lanes(q, nb, s, c)
    if kind == ROT:
        x = axis[0]
        y = axis[1]
        z = axis[2]
        for i in range(nb):
            (
                work[0, i], work[1, i], work[2, i], work[3, i], work[4, i], work[5, i],
                work[6, i], work[7, i], work[8, i],
            ) = axis_angle(x, y, z, c[i], s[i])  # fmt: skip
        _rotate_by(w, work, nb)
        return
    # Coordinate rotations: columns (u, v) become (c u + s v, c v - s u).
    if kind == ROTX:
        u, v = 1, 2
    elif kind == ROTY:
        u, v = 2, 0
    else:
        u, v = 0, 1
    for r in range(3):
        for i in range(nb):
            a = w[4 * r + u, i]
            b = w[4 * r + v, i]
            w[4 * r + u, i] = c[i] * a + s[i] * b
            w[4 * r + v, i] = c[i] * b - s[i] * a


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def _compose_offset(wp: np.ndarray, off: np.ndarray, w: np.ndarray, nb: int) -> None:
    """w = wp @ off lane-wise; wp, w 12 rows by lanes, off a constant 4x4."""
    for r in range(3):
        for col in range(4):
            o0 = off[0, col]
            o1 = off[1, col]
            o2 = off[2, col]
            if col == 3:
                for i in range(nb):
                    w[4 * r + 3, i] = (
                        wp[4 * r, i] * o0 + wp[4 * r + 1, i] * o1 + wp[4 * r + 2, i] * o2
                    ) + wp[4 * r + 3, i]
            else:
                for i in range(nb):
                    w[4 * r + col, i] = (
                        wp[4 * r, i] * o0 + wp[4 * r + 1, i] * o1 + wp[4 * r + 2, i] * o2
                    )


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def _set_offset(off: np.ndarray, w: np.ndarray, nb: int) -> None:
    for r in range(3):
        for col in range(4):
            v = off[r, col]
            for i in range(nb):
                w[4 * r + col, i] = v


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def _transpose_in(p: np.ndarray, b0: int, nb: int, pt: np.ndarray) -> None:
    for i in range(nb):
        for k in range(p.shape[1]):
            pt[k, i] = p[b0 + i, k]


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def _store_lane(w: np.ndarray, i: int, out: np.ndarray) -> None:
    """``out`` (4, 4) = lane ``i`` of the (12, BLOCK) rows ``w`` of a 3x4 transform, with
    the bottom row 0 0 0 1."""
    for r in range(3):
        for col in range(4):
            out[r, col] = w[4 * r + col, i]
    out[3, 0] = 0.0
    out[3, 1] = 0.0
    out[3, 2] = 0.0
    out[3, 3] = 1.0


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def _lane_scratch() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The per-block scratch of :func:`_apply`: joint values ``q``, their sines ``s`` and
    cosines ``c`` (BLOCK,), and the (9, BLOCK) work rows."""
    return np.empty(BLOCK), np.empty(BLOCK), np.empty(BLOCK), np.empty((9, BLOCK))


@numba.njit(cache=True, fastmath={"contract"})
def fk_kernel(p: np.ndarray, local: bool, out: np.ndarray, *tables: np.ndarray) -> None:
    """out[n, j] = joint_to_world of joint j at pose p[n]; p (N, P), out (N, J, 4, 4); the
    tables are the fields of :class:`KinematicTables` in order (``*sk.tables``: numba types
    lone arrays much faster than a tuple of them). ``local``: the local (child_to_parent)
    transforms instead.
    """
    parents, offsets, prim_start, kinds, axes, params, scales, biases = tables[:8]
    n_poses = p.shape[0]
    n_joints = parents.shape[0]
    pt = np.empty((max(p.shape[1], 1), BLOCK))
    world = np.empty((max(n_joints, 1), 12, BLOCK))
    q, s, c, work = _lane_scratch()
    for b0 in range(0, n_poses, BLOCK):
        nb = min(BLOCK, n_poses - b0)
        _transpose_in(p, b0, nb, pt)
        for j in range(n_joints):
            w = world[j]
            par = -1 if local else parents[j]
            if par < 0:
                _set_offset(offsets[j], w, nb)
            else:
                _compose_offset(world[par], offsets[j], w, nb)
            for k in range(prim_start[j], prim_start[j + 1]):
                _apply(w, kinds[k], axes[k], pt, params[k], scales[k], biases[k], nb, q, s, c, work)
        for i in range(nb):
            o = out[b0 + i]
            for j in range(n_joints):
                _store_lane(world[j], i, o[j])


@numba.njit(cache=True, fastmath={"contract"})
def chain_kernel(
    p: np.ndarray,
    chain: np.ndarray,
    point: np.ndarray,
    out_transform: np.ndarray,
    out_point: np.ndarray,
    out_jacobian: np.ndarray,
    want_jacobian: bool,
    *tables: np.ndarray,
) -> None:
    """Transform, point and Jacobian of one joint along its chain of ancestors.

    p (N, P); chain (C,) the joint indices from a root down to the joint; the tables as for
    :func:`fk_kernel`; point (N, 3) in
    the joint's frame. Writes out_transform (N, 4, 4) joint_to_world, out_point (N, 3) the
    world point x, and, when want_jacobian, out_jacobian (N, 6, P): the linear rows dx/dp
    then the angular rows (world angular velocity per unit dp).

    A rotation primitive about world axis a through world point o gives the column
    (a x (x - o), a); a translation along world axis a gives (a, 0); an exp-map primitive in
    a frame of world rotation R gives, for parameter i, the rotation axis R @ J_l(r)[:, i]
    (J_l the left Jacobian of SO(3)). Each column is scaled by the primitive's scale (a
    Mimic's multiplier) and added to its parameter's column.
    """
    _, offsets, prim_start, kinds, axes, params, scales, biases = tables[:8]
    n_poses = p.shape[0]
    n_params = p.shape[1]
    n_chain = chain.shape[0]
    # Jacobian slots: one per primitive, three per EXP primitive.
    n_slots = 0
    for ci in range(n_chain):
        j = chain[ci]
        for k in range(prim_start[j], prim_start[j + 1]):
            n_slots += 3 if kinds[k] == EXP else 1
    slot_prim = np.empty(max(n_slots, 1), dtype=np.int64)
    slot_sub = np.empty(max(n_slots, 1), dtype=np.int64)
    n_slots = 0
    for ci in range(n_chain):
        j = chain[ci]
        for k in range(prim_start[j], prim_start[j + 1]):
            for sub in range(3 if kinds[k] == EXP else 1):
                slot_prim[n_slots] = k
                slot_sub[n_slots] = sub
                n_slots += 1
    n_store = n_slots if want_jacobian else 0
    waxis = np.empty((max(n_store, 1), 3, BLOCK))
    worigin = np.empty((max(n_store, 1), 3, BLOCK))
    jac = np.empty((6, max(n_params, 1), BLOCK))
    pt = np.empty((max(n_params, 1), BLOCK))
    w = np.empty((12, BLOCK))
    w_next = np.empty((12, BLOCK))
    x = np.empty((3, BLOCK))
    q, s, c, work = _lane_scratch()
    for b0 in range(0, n_poses, BLOCK):
        nb = min(BLOCK, n_poses - b0)
        _transpose_in(p, b0, nb, pt)
        slot = 0
        for ci in range(n_chain):
            j = chain[ci]
            if ci == 0:
                _set_offset(offsets[j], w, nb)
            else:
                _compose_offset(w, offsets[j], w_next, nb)
                w, w_next = w_next, w
            for k in range(prim_start[j], prim_start[j + 1]):
                kind = kinds[k]
                first = params[k]
                if want_jacobian:
                    if kind == EXP:
                        _exp_lanes(pt, first, nb, True, work)
                        for sub in range(3):  # world axis = R_frame @ J_l[:, sub]
                            for d in range(3):
                                for i in range(nb):
                                    waxis[slot + sub, d, i] = (
                                        w[4 * d, i] * work[sub, i]
                                        + w[4 * d + 1, i] * work[3 + sub, i]
                                        + w[4 * d + 2, i] * work[6 + sub, i]
                                    )
                                    worigin[slot + sub, d, i] = w[4 * d + 3, i]
                        slot += 3
                    else:
                        a = axes[k]
                        a0 = a[0]
                        a1 = a[1]
                        a2 = a[2]
                        for d in range(3):
                            for i in range(nb):
                                waxis[slot, d, i] = (
                                    w[4 * d, i] * a0 + w[4 * d + 1, i] * a1 + w[4 * d + 2, i] * a2
                                )
                                worigin[slot, d, i] = w[4 * d + 3, i]
                        slot += 1
                _apply(w, kind, axes[k], pt, first, scales[k], biases[k], nb, q, s, c, work)
        for i in range(nb):
            _store_lane(w, i, out_transform[b0 + i])
        for d in range(3):
            for i in range(nb):
                px = point[b0 + i, 0]
                py = point[b0 + i, 1]
                pz = point[b0 + i, 2]
                x[d, i] = (
                    w[4 * d, i] * px
                    + w[4 * d + 1, i] * py
                    + w[4 * d + 2, i] * pz
                    + (w[4 * d + 3, i])
                )
        for i in range(nb):
            for d in range(3):
                out_point[b0 + i, d] = x[d, i]
        if not want_jacobian:
            continue
        jac[:, :, :nb] = 0.0
        for sl in range(n_slots):
            k = slot_prim[sl]
            kind = kinds[k]
            col = params[k] + slot_sub[sl]
            sc = 1.0 if kind == EXP else scales[k]
            if kind in (TRANS, TX, TY, TZ):
                for d in range(3):
                    for i in range(nb):
                        jac[d, col, i] += sc * waxis[sl, d, i]
                continue
            for i in range(nb):
                a0 = waxis[sl, 0, i]
                a1 = waxis[sl, 1, i]
                a2 = waxis[sl, 2, i]
                d0 = x[0, i] - worigin[sl, 0, i]
                d1 = x[1, i] - worigin[sl, 1, i]
                d2 = x[2, i] - worigin[sl, 2, i]
                jac[0, col, i] += sc * (a1 * d2 - a2 * d1)
                jac[1, col, i] += sc * (a2 * d0 - a0 * d2)
                jac[2, col, i] += sc * (a0 * d1 - a1 * d0)
                jac[3, col, i] += sc * a0
                jac[4, col, i] += sc * a1
                jac[5, col, i] += sc * a2
        for i in range(nb):
            oj = out_jacobian[b0 + i]
            for r in range(6):
                for col in range(n_params):
                    oj[r, col] = jac[r, col, i]
