"""Plain numpy references for the compiled dynamics (for tests), vectorized over the batch.

A different formulation from the kernels: joint frames from the public ``sk.fk``, node
frames rebuilt primitive by primitive with 4x4 matrices, spatial inertias as 6x6 matrices
and cross products as 6x6 operators. The mass matrix comes from RNEA columns and forward
dynamics from a dense solve, so each compiled algorithm has an independent check.
"""

from __future__ import annotations

import numpy as np

from animkit.dynamics._model import compiled, gravity_vectors
from animkit.rotations import matrix_from_quat, quat_from_rotvec, skew
from animkit.skeleton import Skeleton
from animkit.skeleton.tables import ROT, ROTX, ROTY, ROTZ
from animkit.typing import FloatArray


def _crm(v: FloatArray) -> FloatArray:
    """(N, 6, 6) operator of v ×_motion."""
    out = np.zeros((*v.shape[:-1], 6, 6))
    w, u = skew(v[..., :3]), skew(v[..., 3:])
    out[..., :3, :3] = w
    out[..., 3:, 3:] = w
    out[..., 3:, :3] = u
    return out


def _crf(v: FloatArray) -> FloatArray:
    return -np.swapaxes(_crm(v), -1, -2)


def node_quantities(sk: Skeleton, p: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Motion subspaces S (N, K, 6) and node spatial inertias (N, K, 6, 6), world frame."""
    model = compiled(sk).model
    t = sk.tables
    n = p.shape[0]
    world = sk.fk(p)
    motion = np.zeros((n, t.num_primitives, 6))
    inertia = np.zeros((n, t.num_primitives, 6, 6))
    for j in range(t.num_joints):
        par = int(t.parents[j])
        frame = (world[:, par] if par >= 0 else np.tile(np.eye(4), (n, 1, 1))) @ t.offsets[j]
        for k in range(int(t.prim_start[j]), int(t.prim_start[j + 1])):
            axis_world = frame[:, :3, :3] @ t.axes[k]
            value = t.scales[k] * p[:, t.params[k]] + t.biases[k]
            step = np.tile(np.eye(4), (n, 1, 1))
            if t.kinds[k] in (ROT, ROTX, ROTY, ROTZ):
                motion[:, k, :3] = t.scales[k] * axis_world
                motion[:, k, 3:] = t.scales[k] * np.cross(frame[:, :3, 3], axis_world)
                step[:, :3, :3] = matrix_from_quat(quat_from_rotvec(t.axes[k] * value[:, None]))
            else:
                motion[:, k, 3:] = t.scales[k] * axis_world
                step[:, :3, 3] = t.axes[k] * value[:, None]
            frame = frame @ step
        node = int(model.attach[j])
        m = model.body_mass[j]
        if node < 0 or m == 0.0:
            continue
        r = world[:, j, :3, :3]
        c = world[:, j, :3, 3] + r @ model.body_com[j]
        i_c = r @ model.body_inertia[j] @ np.swapaxes(r, -1, -2)
        cx = skew(c)
        six = np.zeros((n, 6, 6))
        six[:, :3, :3] = i_c + m * cx @ np.swapaxes(cx, -1, -2)
        six[:, :3, 3:] = m * cx
        six[:, 3:, :3] = m * np.swapaxes(cx, -1, -2)
        six[:, 3:, 3:] = m * np.eye(3)
        inertia[:, node] += six
    return motion, inertia


def rnea_reference(
    sk: Skeleton, p: FloatArray, pd: FloatArray, pdd: FloatArray, gravity: FloatArray | None
) -> FloatArray:
    """τ (N, P) for states (N, P) by a 6x6-matrix RNEA."""
    model = compiled(sk).model
    g = np.broadcast_to(gravity_vectors(sk, gravity), (p.shape[0], 3))
    motion, inertia = node_quantities(sk, p)
    n, k_count = motion.shape[:2]
    vel = np.zeros((n, k_count, 6))
    acc = np.zeros((n, k_count, 6))
    force = np.zeros((n, k_count, 6))
    base_acc = np.zeros((n, 6))
    base_acc[:, 3:] = -g
    for k in range(k_count):
        par = int(model.node_parent[k])
        i = int(model.params[k])
        sq = motion[:, k] * pd[:, i, None]
        vel[:, k] = (vel[:, par] if par >= 0 else 0.0) + sq
        acc[:, k] = (acc[:, par] if par >= 0 else base_acc) + motion[:, k] * pdd[:, i, None]
        acc[:, k] += np.einsum("nab,nb->na", _crm(vel[:, k]), sq)
        momentum = np.einsum("nab,nb->na", inertia[:, k], vel[:, k])
        force[:, k] = np.einsum("nab,nb->na", inertia[:, k], acc[:, k]) + np.einsum(
            "nab,nb->na", _crf(vel[:, k]), momentum
        )
    tau = np.zeros_like(p)
    for k in range(k_count - 1, -1, -1):
        tau[:, model.params[k]] += np.einsum("na,na->n", motion[:, k], force[:, k])
        par = int(model.node_parent[k])
        if par >= 0:
            force[:, par] += force[:, k]
    return tau


def mass_matrix_reference(sk: Skeleton, p: FloatArray) -> FloatArray:
    """M (N, P, P), column i = RNEA(p, 0, e_i) without gravity."""
    zero = np.zeros_like(p)
    cols = []
    for i in range(sk.dof):
        e = np.zeros_like(p)
        e[:, i] = 1.0
        cols.append(rnea_reference(sk, p, zero, e, np.zeros(3)))
    return np.stack(cols, axis=-1)


def forward_dynamics_reference(
    sk: Skeleton, p: FloatArray, pd: FloatArray, tau: FloatArray, gravity: FloatArray | None
) -> FloatArray:
    """p̈ (N, P) = M⁻¹ (τ - RNEA(p, ṗ, 0))."""
    rhs = tau - rnea_reference(sk, p, pd, np.zeros_like(p), gravity)
    out = np.asarray(
        np.linalg.solve(mass_matrix_reference(sk, p), rhs[..., None])[..., 0], dtype=np.float64
    )
    return out
