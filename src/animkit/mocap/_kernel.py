"""The whole clip's residuals and normal equations in one compiled kernel.

:func:`evaluate` walks every frame of a retargeting problem (:mod:`animkit.mocap._solve`) at
once: forward kinematics on the chains of the constrained joints (``sk.chains``), each
constrained joint's Jacobian (6 rows, its chain's columns), the residuals of the position,
orientation and contact terms and of the prior, each frame's cost, and, when asked, the
normal matrix J^T J and gradient J^T r of every frame, without Python between the frames or
the terms. The numpy evaluator of :mod:`animkit.mocap._solve` is its reference (the tests
compare them); the smoothness term, which couples the frames, is added outside.

The tables (:class:`Tables`, from :func:`tables`) list, for every constrained joint r, the
primitives on its chain and the column each one moves (columns are indices into the solved
parameters, which may be a subset of the skeleton's: parameters that move no term are left
out of the solve).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from animkit.mocap._kernel_maths import accumulate, left_jacobian, log_rotation, rodrigues
from animkit.skeleton import Skeleton
from animkit.skeleton.tables import EXP, PRIMITIVE_KINDS, TRANS, TX, TY, TZ, ChainTables
from animkit.typing import FloatArray, IntArray

__all__ = [
    "Compiled",
    "Tables",
    "evaluate",
    "log_rotation",
    "moving_params",
    "param_scale",
    "tables",
]

# the kernels read "kind >= TX" as "a translation along a coordinate axis"
assert (TX, TY, TZ) == (TX, TX + 1, TX + 2) and max(PRIMITIVE_KINDS) == TZ


class Tables(NamedTuple):
    """What :func:`evaluate` walks (S slots on the chains, K primitives, R joints).

    Attributes:
        slot_parent: (S,) parent slot, -1 for a root; slot_offset (S, 3, 4) rest transforms.
        prim_start: (S + 1,); prim_i (K, 3) kind, parameter, slot; prim_f (K, 5) axis,
            scale, bias (:class:`animkit.skeleton.tables.ChainTables`).
        joint_slot: (R,) the slot of each constrained joint.
        chain_start: (R + 1,); chain_prim, chain_col: the primitives on joint r's chain
            ``chain_start[r]:chain_start[r + 1]`` and the local column each one moves
            (an EXP primitive moves three consecutive columns).
        col_start: (R + 1,); col_index: joint r's local columns, as indices into the solved
            parameters, ``col_start[r]:col_start[r + 1]``.
    """

    slot_parent: IntArray
    slot_offset: FloatArray
    prim_start: IntArray
    prim_i: IntArray
    prim_f: FloatArray
    joint_slot: IntArray
    chain_start: IntArray
    chain_prim: IntArray
    chain_col: IntArray
    col_start: IntArray
    col_index: IntArray


def _chain_prims(ct: ChainTables, j: int) -> list[int]:
    """The primitives on joint j's chain (j among ``ct.joints``), root first."""
    r = int(np.searchsorted(ct.joints, j))
    return [
        k
        for s in np.flatnonzero(ct.on_chain[r])
        for k in range(int(ct.prim_start[s]), int(ct.prim_start[s + 1]))
    ]


def _prim_params(ct: ChainTables, k: int) -> range:
    first = int(ct.prim_i[k, 1])
    return range(first, first + 3) if ct.prim_i[k, 0] == EXP else range(first, first + 1)


def moving_params(sk: Skeleton, placed: list[int], turned: list[int]) -> IntArray:
    """The sorted parameters that move a term: the position of a joint in ``placed`` or the
    orientation of one in ``turned``. A joint's own rotations after its last translation
    turn it about its own origin: they move its orientation, not its position (a toe with a
    position target only, a finger tip), and are left out unless something else needs them."""
    joints = sorted(set(placed) | set(turned))
    if not joints:
        return np.zeros(0, dtype=np.int64)
    ct = sk.chains(joints)
    moving: set[int] = set()
    for j in joints:
        prims = _chain_prims(ct, j)
        if j not in turned:
            own = int(ct.slot_of[j])
            while (
                prims
                and ct.prim_i[prims[-1], 2] == own
                and ct.prim_i[prims[-1], 0] not in (TRANS, TX, TY, TZ)
            ):
                prims.pop()
        for k in prims:
            moving.update(_prim_params(ct, k))
    return np.array(sorted(moving), dtype=np.int64)


def tables(sk: Skeleton, joints: list[int], solved: IntArray) -> Tables:
    """The :class:`Tables` of the constrained ``joints`` (R,) of ``sk``, whose columns index
    ``solved`` (the sorted skeleton parameters that are solved); the primitives of the other
    parameters are walked by the kinematics but have no column (they move no term)."""
    ct = sk.chains(joints)
    position = np.full(sk.dof, -1, dtype=np.int64)
    position[solved] = np.arange(len(solved))
    chain_start, chain_prim, chain_col = [0], [], []
    col_start, col_index = [0], []
    for j in joints:
        prims = [k for k in _chain_prims(ct, j) if position[int(ct.prim_i[k, 1])] >= 0]
        cols = sorted({p for k in prims for p in _prim_params(ct, k)})
        local = {p: i for i, p in enumerate(cols)}
        chain_prim += prims
        chain_col += [local[int(ct.prim_i[k, 1])] for k in prims]
        chain_start.append(len(chain_prim))
        if (position[cols] < 0).any():
            raise ValueError(f"joint {j}: a parameter on its chain is only partly solved")
        col_index += [int(position[p]) for p in cols]
        col_start.append(len(col_index))
    i64 = np.int64
    return Tables(
        np.asarray(ct.slot_parent, dtype=i64),
        np.ascontiguousarray(ct.slot_offset, dtype=np.float64),
        np.asarray(ct.prim_start, dtype=i64),
        np.ascontiguousarray(ct.prim_i, dtype=i64),
        np.ascontiguousarray(ct.prim_f, dtype=np.float64),
        np.array([int(ct.slot_of[j]) for j in joints], dtype=i64),
        np.array(chain_start, dtype=i64),
        np.array(chain_prim, dtype=i64),
        np.array(chain_col, dtype=i64),
        np.array(col_start, dtype=i64),
        np.array(col_index, dtype=i64),
    )


@numba.njit(cache=True, nogil=True, boundscheck=False)
def evaluate(
    q: Any, first: int, problem: Any, normal: bool, out: Any, limit: Any
) -> None:  # pragma: no cover
    """Every frame's cost, contact residuals and (``normal``) normal equations, in place.

    Args:
        q: (F, n) the solved parameters of the problem's frames ``first:first + F``.
        problem: the tuple :attr:`Compiled.problem`: full (P,) the skeleton's parameters,
            whose ``solved`` (n,) entries are replaced by q's in each frame (the others move
            no term); the tables (see :class:`Tables`); the terms, weights already divided
            by the length L: pos_r (K,) joint (row of the tables), pos_w (K,), pos_t
            (F, K, 3) places / L; ori_r (M,), ori_w (M,), ori_t (F, M, 3, 3) rotations;
            con_r (C,), con_w (2,) 1 / L and the contact weight, con_mask (F, C), con_t
            (F, C, 3) places / L, shift (F, C, 3) the multipliers' shifts; prior (n,) and
            prior_s (n,) (no prior where prior_s is 0).
        out: (cost, con_raw, h, g, kept): cost (F,), half the sum of squares; con_raw
            (F, C, 3), (x - place) / L on planted frames, 0 elsewhere; h (F, n, n) and g
            (F, n) (written only when ``normal``); kept (F,) bool, the frames written.
        limit: (F,) or (0,): a frame is written only where its cost is finite and at most
            its limit (a step's test: a frame whose step fails keeps what the arrays held,
            and its Jacobian is not formed), and a frame whose limit is NaN is not even
            evaluated (a frame that does not move); (0,): every frame written.
    """
    full, solved, slot_parent, prim_i = problem[0], problem[1], problem[2], problem[5]
    joint_slot, col_start = problem[7], problem[11]
    pos_r, pos_w, pos_t, ori_r, ori_w, ori_t = problem[13:19]
    con_r, con_w, con_mask, con_t, shift, prior, prior_s = problem[19:]
    cost, con_raw, h, g, kept = out
    check = limit.shape[0] > 0
    n_frames, n = q.shape
    n_slots = slot_parent.shape[0]
    n_prims = prim_i.shape[0]
    n_joints = joint_slot.shape[0]
    n_con = con_r.shape[0]
    rot = np.empty((n_slots, 3, 3))
    pos = np.empty((n_slots, 3))
    axis = np.empty((n_prims, 3, 3))  # world axes (EXP: three columns)
    origin = np.empty((n_prims, 3))
    p = full.copy()
    r_cur = np.empty((3, 3))
    r_loc = np.empty((3, 3))
    jl = np.empty((3, 3))
    width = 0
    for r in range(n_joints):
        width = max(width, col_start[r + 1] - col_start[r])
    jac = np.zeros((n_joints, 6, width))
    depth = np.zeros(n_joints, dtype=np.int64)  # rows per joint: 3 per term on it
    for t in range(pos_r.shape[0]):
        depth[pos_r[t]] += 3
    for t in range(ori_r.shape[0]):
        depth[ori_r[t]] += 3
    for t in range(n_con):
        depth[con_r[t]] += 3
    most = max(depth.max(), 1) if n_joints else 1
    rows_t = np.zeros((n_joints, width, most))
    resid = np.zeros((n_joints, most))
    count = np.zeros(n_joints, dtype=np.int64)
    phi = np.empty((ori_r.shape[0], 3))
    raw = np.empty((n_con, 3))
    e = np.empty((3, 3))
    for f in range(n_frames):
        kept[f] = False
        if check and math.isnan(limit[f]):
            continue
        for i in range(n):
            p[solved[i]] = q[f, i]
        _forward(p, problem, rot, pos, axis, origin, r_cur, r_loc, jl)
        # the residuals and the cost
        total = 0.0
        count[:] = 0
        for t in range(pos_r.shape[0]):
            r = pos_r[t]
            x = pos[joint_slot[r]]
            w = pos_w[t]
            o = count[r]
            for i in range(3):
                resid[r, o + i] = (x[i] - pos_t[first + f, t, i]) * w
            count[r] = o + 3
        for t in range(ori_r.shape[0]):
            r = ori_r[t]
            rr = rot[joint_slot[r]]
            w = ori_w[t]
            for i in range(3):
                for j in range(3):
                    e[i, j] = (
                        rr[i, 0] * ori_t[first + f, t, j, 0]
                        + rr[i, 1] * ori_t[first + f, t, j, 1]
                        + rr[i, 2] * ori_t[first + f, t, j, 2]
                    )
            log_rotation(e, phi[t])
            o = count[r]
            for i in range(3):
                resid[r, o + i] = phi[t, i] * w
            count[r] = o + 3
        for t in range(n_con):
            if not con_mask[first + f, t]:
                for i in range(3):
                    raw[t, i] = 0.0
                continue
            r = con_r[t]
            x = pos[joint_slot[r]]
            o = count[r]
            for i in range(3):
                raw[t, i] = x[i] * con_w[0] - con_t[first + f, t, i]
                resid[r, o + i] = (raw[t, i] + shift[first + f, t, i]) * con_w[1]
            count[r] = o + 3
        for r in range(n_joints):
            for i in range(count[r]):
                total += resid[r, i] * resid[r, i]
        for i in range(n):
            s = prior_s[i]
            if s != 0.0:
                d = (q[f, i] - prior[i]) * s
                total += d * d
        if check and not (0.5 * total <= limit[f]):  # NaN fails too
            continue
        kept[f] = True
        cost[f] = 0.5 * total
        for t in range(n_con):
            for i in range(3):
                con_raw[f, t, i] = raw[t, i]
        if normal:
            planted = con_mask[first + f]
            kin = (pos, axis, origin, jac, rows_t, resid, phi, jl)
            _normal(q[f], planted, problem, kin, h[f], g[f])


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _forward(
    p: Any,
    problem: Any,
    rot: Any,
    pos: Any,
    axis: Any,
    origin: Any,
    r_cur: Any,
    r_loc: Any,
    jl: Any,
) -> None:  # pragma: no cover
    """Forward kinematics of the parameters p (P,) on the chains into rot (S, 3, 3) and pos
    (S, 3), each primitive's world axes and origin kept in axis (K, 3, 3), origin (K, 3)."""
    slot_parent, slot_offset, prim_start, prim_i, prim_f = problem[2:7]
    for s in range(slot_parent.shape[0]):
        par = slot_parent[s]
        off = slot_offset[s]
        for i in range(3):
            for j in range(3):
                if par < 0:
                    r_cur[i, j] = off[i, j]
                else:
                    r_cur[i, j] = (
                        rot[par, i, 0] * off[0, j]
                        + rot[par, i, 1] * off[1, j]
                        + rot[par, i, 2] * off[2, j]
                    )
            if par < 0:
                pos[s, i] = off[i, 3]
            else:
                pos[s, i] = pos[par, i] + (
                    rot[par, i, 0] * off[0, 3]
                    + rot[par, i, 1] * off[1, 3]
                    + rot[par, i, 2] * off[2, 3]
                )
        for k in range(prim_start[s], prim_start[s + 1]):
            kind = prim_i[k, 0]
            pk = prim_i[k, 1]
            for i in range(3):
                origin[k, i] = pos[s, i]
            if kind == EXP:
                left_jacobian(p[pk : pk + 3], jl, False)
                for i in range(3):
                    for j in range(3):
                        axis[k, i, j] = (
                            r_cur[i, 0] * jl[0, j] + r_cur[i, 1] * jl[1, j] + r_cur[i, 2] * jl[2, j]
                        )
                rodrigues(p[pk], p[pk + 1], p[pk + 2], r_loc)
            else:
                a0, a1, a2 = prim_f[k, 0], prim_f[k, 1], prim_f[k, 2]
                value = prim_f[k, 3] * p[pk] + prim_f[k, 4]
                for i in range(3):
                    axis[k, i, 0] = r_cur[i, 0] * a0 + r_cur[i, 1] * a1 + r_cur[i, 2] * a2
                if kind == TRANS or kind >= TX:  # TX, TY, TZ are the last kinds
                    for i in range(3):
                        pos[s, i] += axis[k, i, 0] * value
                    continue
                rodrigues(a0 * value, a1 * value, a2 * value, r_loc)
            for i in range(3):
                c0 = (
                    r_cur[i, 0] * r_loc[0, 0]
                    + r_cur[i, 1] * r_loc[1, 0]
                    + r_cur[i, 2] * r_loc[2, 0]
                )
                c1 = (
                    r_cur[i, 0] * r_loc[0, 1]
                    + r_cur[i, 1] * r_loc[1, 1]
                    + r_cur[i, 2] * r_loc[2, 1]
                )
                c2 = (
                    r_cur[i, 0] * r_loc[0, 2]
                    + r_cur[i, 1] * r_loc[1, 2]
                    + r_cur[i, 2] * r_loc[2, 2]
                )
                r_cur[i, 0], r_cur[i, 1], r_cur[i, 2] = c0, c1, c2
        rot[s] = r_cur


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _normal(
    qf: Any, planted: Any, problem: Any, kin: Any, hf: Any, gf: Any
) -> None:  # pragma: no cover
    """One frame's normal matrix hf (n, n) and gradient gf (n,), from its kinematics (see
    :func:`_forward`), residuals (resid, and phi (M, 3) the orientation errors) and planted
    contacts (C,); kin: (pos, axis, origin, jac, rows_t, resid, phi, jl), the kinematics
    and the rooms of :func:`evaluate`."""
    pos, axis, origin, jac, rows_t, resid, phi, jl = kin
    solved, prim_i, prim_f = problem[1], problem[5], problem[6]
    joint_slot, chain_start, chain_prim, chain_col, col_start, col_index = problem[7:13]
    pos_r, pos_w, _, ori_r, ori_w, _ = problem[13:19]
    con_r, con_w, _, _, _, prior, prior_s = problem[19:]
    n = solved.shape[0]
    hf[:] = 0.0
    gf[:] = 0.0
    # each constrained joint's Jacobian: rows 0-2 position, 3-5 rotation (world)
    for r in range(joint_slot.shape[0]):
        x = pos[joint_slot[r]]
        jr = jac[r]
        jr[:] = 0.0
        for c in range(chain_start[r], chain_start[r + 1]):
            k = chain_prim[c]
            col = chain_col[c]
            kind = prim_i[k, 0]
            if kind == EXP:
                for m in range(3):
                    for i in range(3):
                        jr[3 + i, col + m] += axis[k, i, m]
                    d0, d1, d2 = x[0] - origin[k, 0], x[1] - origin[k, 1], x[2] - origin[k, 2]
                    w0, w1, w2 = axis[k, 0, m], axis[k, 1, m], axis[k, 2, m]
                    jr[0, col + m] += w1 * d2 - w2 * d1
                    jr[1, col + m] += w2 * d0 - w0 * d2
                    jr[2, col + m] += w0 * d1 - w1 * d0
                continue
            sc = prim_f[k, 3]
            w0, w1, w2 = axis[k, 0, 0] * sc, axis[k, 1, 0] * sc, axis[k, 2, 0] * sc
            if kind == TRANS or kind >= TX:  # TX, TY, TZ are the last kinds
                jr[0, col] += w0
                jr[1, col] += w1
                jr[2, col] += w2
                continue
            d0, d1, d2 = x[0] - origin[k, 0], x[1] - origin[k, 1], x[2] - origin[k, 2]
            jr[0, col] += w1 * d2 - w2 * d1
            jr[1, col] += w2 * d0 - w0 * d2
            jr[2, col] += w0 * d1 - w1 * d0
            jr[3, col] += w0
            jr[4, col] += w1
            jr[5, col] += w2
    count = np.zeros(joint_slot.shape[0], dtype=np.int64)
    for t in range(pos_r.shape[0]):
        r = pos_r[t]
        w = pos_w[t]
        o = count[r]
        for a in range(col_start[r + 1] - col_start[r]):
            for i in range(3):
                rows_t[r, a, o + i] = jac[r, i, a] * w
        count[r] = o + 3
    for t in range(ori_r.shape[0]):
        r = ori_r[t]
        w = ori_w[t]
        o = count[r]
        left_jacobian(phi[t], jl, True)
        for a in range(col_start[r + 1] - col_start[r]):
            for i in range(3):
                rows_t[r, a, o + i] = w * (
                    jl[i, 0] * jac[r, 3, a] + jl[i, 1] * jac[r, 4, a] + jl[i, 2] * jac[r, 5, a]
                )
        count[r] = o + 3
    w = con_w[0] * con_w[1]
    for t in range(con_r.shape[0]):
        if not planted[t]:
            continue
        r = con_r[t]
        o = count[r]
        for a in range(col_start[r + 1] - col_start[r]):
            for i in range(3):
                rows_t[r, a, o + i] = jac[r, i, a] * w
        count[r] = o + 3
    for r in range(joint_slot.shape[0]):
        m = count[r]
        if m > 0:
            c0, c1 = col_start[r], col_start[r + 1]
            accumulate(rows_t[r], resid[r], m, col_index[c0:c1], c1 - c0, hf, gf)
    for i in range(n):
        s = prior_s[i]
        if s != 0.0:
            d = (qf[i] - prior[i]) * s
            gf[i] += d * s
            hf[i, i] += s * s
    for i in range(n):
        for j in range(i + 1, n):
            hf[j, i] = hf[i, j]


def param_scale(sk: Skeleton, length: float) -> FloatArray:
    """(P,) what makes each parameter dimensionless: 1 for angles, 1 / length for lengths."""
    scale = np.ones(sk.dof)
    for j, jt in enumerate(sk.joints):
        start = sk.param_slice(j).start
        for prim in jt.primitives:
            if prim.kind == "translate" and sk.param_slice(j).stop > start:
                scale[start + prim.param] = 1.0 / length
    return scale


class Compiled:
    """The compiled evaluator of a retargeting problem (:class:`animkit.mocap._solve.Problem`)
    on its solved parameters ``solved``: those on the chains of the constrained joints (and
    any the prior pulls); the others move no term and keep their values.

    Call it with q (F, n) (the frames ``first:first + F``) to get
    ``(cost (F,), con_raw (F, C, 3), h (F, n, n), g (F, n))``
    (h and g None unless ``normal``); ``shift`` (F, C, 3) holds the contact multipliers.
    """

    def __init__(self, prob: Any) -> None:
        sk: Skeleton = prob.skeleton
        joints = sorted(set(prob.pos_joint) | set(prob.ori_joint) | set(prob.con_joint))
        moving = np.zeros(sk.dof, dtype=bool)
        moving[moving_params(sk, prob.pos_joint + prob.con_joint, prob.ori_joint)] = True
        if prob.prior is not None:
            moving |= np.broadcast_to(np.asarray(prob.prior_weight) != 0, (sk.dof,))
        self.solved: IntArray = np.flatnonzero(moving).astype(np.int64)
        self.tables = tables(sk, joints, self.solved)
        row = {j: i for i, j in enumerate(joints)}
        f = prob.num_frames
        inv_l = 1.0 / prob.length
        i64 = np.int64
        self.pos = (
            np.array([row[j] for j in prob.pos_joint], dtype=i64),
            np.asarray(prob.pos_weight, dtype=np.float64) * inv_l,
            np.ascontiguousarray(prob.pos_target, dtype=np.float64),
        )
        m = len(prob.ori_joint)
        self.ori = (
            np.array([row[j] for j in prob.ori_joint], dtype=i64),
            np.asarray(prob.ori_weight, dtype=np.float64).reshape(m),
            np.ascontiguousarray(
                prob.ori_target if m else np.zeros((f, 0, 3, 3)), dtype=np.float64
            ),
        )
        c = len(prob.con_joint)
        mask = prob.con_mask if prob.con_mask is not None else np.zeros((f, c), dtype=bool)
        target = prob.con_target if prob.con_target is not None else np.zeros((f, c, 3))
        self.con = (
            np.array([row[j] for j in prob.con_joint], dtype=i64),
            np.array([inv_l, prob.con_weight]),
            np.ascontiguousarray(mask, dtype=np.bool_),
            np.ascontiguousarray(target, dtype=np.float64) * inv_l,
        )
        self.shift = np.zeros((f, c, 3))
        n = len(self.solved)
        if prob.prior is not None:
            s = param_scale(sk, prob.length) * prob.prior_weight
            self.prior = (
                np.asarray(prob.prior, dtype=np.float64)[self.solved].copy(),
                np.broadcast_to(s, (sk.dof,))[self.solved].astype(np.float64),
            )
        else:
            self.prior = (np.zeros(n), np.zeros(n))
        self.full = np.zeros(sk.dof)
        #: everything :func:`evaluate` reads of the problem, in its order
        self.problem = (self.full, self.solved, *self.tables, *self.pos, *self.ori, *self.con,
                        self.shift, *self.prior)  # fmt: skip

    def __call__(
        self, q: FloatArray, normal: bool = True, first: int = 0, into: FloatArray | None = None
    ) -> tuple[FloatArray, FloatArray, FloatArray | None, FloatArray | None]:
        """``into``: an (F, n, n) array to write h into (a buffer kept between calls: a
        fresh one of a whole clip's blocks costs more to map in than to fill)."""
        f, n = q.shape
        cost = np.empty(f)
        raw = np.empty((f, len(self.con[0]), 3))
        if not normal:
            h = np.empty((0, 0, 0))
        elif into is None:
            h = np.empty((f, n, n))
        else:
            h = into
        g = np.empty((f, n)) if normal else np.empty((0, 0))
        kept = np.empty(f, dtype=np.bool_)
        evaluate(np.ascontiguousarray(q, dtype=np.float64), first, self.problem, normal,
                 (cost, raw, h, g, kept), np.empty(0))  # fmt: skip
        return cost, raw, (h if normal else None), (g if normal else None)

    def step(
        self, q: FloatArray, limit: FloatArray, state: tuple[FloatArray, ...], first: int = 0
    ) -> NDArray[np.bool_]:
        """A step's test and update in one pass: each frame of q (F, n) whose cost is at
        most its ``limit`` (F,) (NaN: a frame not evaluated) overwrites its row of ``state``
        = (cost (F,), con_raw (F, C, 3), h (F, n, n), g (F, n)) with its values at q, the
        others keep theirs (and cost no Jacobian). Returns (F,) the frames written."""
        kept = np.empty(q.shape[0], dtype=np.bool_)
        evaluate(np.ascontiguousarray(q, dtype=np.float64), first, self.problem, True,
                 (*state, kept), np.ascontiguousarray(limit, dtype=np.float64))  # fmt: skip
        return kept
