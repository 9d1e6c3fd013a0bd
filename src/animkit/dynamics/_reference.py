"""Plain numpy references for the compiled dynamics (for tests), vectorized over the batch.

A different formulation from the kernels: joint frames from the public ``sk.fk``, node
frames rebuilt primitive by primitive with 4x4 matrices, spatial inertias as 6x6 matrices
and cross products as 6x6 operators. The mass matrix comes from RNEA columns and forward
dynamics from a dense solve, so each compiled algorithm has an independent check. An
exp-map ball is one three-column joint here (v = v_λ + S ṙ, a = a_λ + S r̈ + v_λ × S ṙ +
X J̇ ṙ), its Jacobian J = ∫₀¹ exp(t [r]x) dt and J̇ from matrix exponentials (SciPy's
``expm`` and ``expm_frechet``), not from the kernels' series.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm, expm_frechet

from animkit.dynamics._model import BALL, compiled, gravity_vectors
from animkit.rotations import matrix_from_quat, quat_from_rotvec, skew
from animkit.skeleton import Skeleton
from animkit.skeleton.tables import EXP, ROT, ROTX, ROTY, ROTZ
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


def _ball_block(r: FloatArray, rd: FloatArray | None = None) -> FloatArray:
    """[[r]x, 1; 0, 0] (6, 6), whose exponential holds J(r) in its upper right block; with
    ``rd``, the block's derivative along ṙ ([ṙ]x in the corner)."""
    out = np.zeros((6, 6))
    out[:3, :3] = skew(r)
    if rd is None:
        out[:3, 3:] = np.eye(3)
    else:
        out[:3, :3] = skew(rd)
    return out


def exp_jacobian(r: FloatArray) -> FloatArray:
    """J(r) (N, 3, 3): ω = J(r) ṙ for R = exp([r]x), ω in the frame before the rotation."""
    return np.stack([expm(_ball_block(x))[:3, 3:] for x in r.reshape(-1, 3)]).reshape(*r.shape, 3)


def exp_jacobian_rate(r: FloatArray, rd: FloatArray) -> FloatArray:
    """J̇ ṙ (N, 3) = d/dt J(r(t)) ṙ."""
    out = [
        np.real(expm_frechet(_ball_block(x), _ball_block(x, y), compute_expm=False))[:3, 3:] @ y
        for x, y in zip(r.reshape(-1, 3), rd.reshape(-1, 3), strict=True)
    ]
    return np.asarray(np.stack(out).reshape(r.shape), dtype=np.float64)


def node_quantities(
    sk: Skeleton, p: FloatArray
) -> tuple[FloatArray, FloatArray, dict[int, FloatArray]]:
    """Motion subspaces S (N, K, 6) and node spatial inertias (N, K, 6, 6), world frame,
    and the frame before each ball (N, 4, 4) by the ball's last node."""
    model = compiled(sk).model
    t = sk.tables
    n = p.shape[0]
    world = sk.fk(p)
    k_count = int(model.prim_start[-1])
    motion = np.zeros((n, k_count, 6))
    inertia = np.zeros((n, k_count, 6, 6))
    balls = {}
    for j in range(t.num_joints):
        par = int(t.parents[j])
        frame = (world[:, par] if par >= 0 else np.tile(np.eye(4), (n, 1, 1))) @ t.offsets[j]
        node = int(model.prim_start[j])
        for k in range(int(t.prim_start[j]), int(t.prim_start[j + 1])):
            first = int(t.params[k])
            step = np.tile(np.eye(4), (n, 1, 1))
            if t.kinds[k] == EXP:
                r = p[:, first : first + 3]
                axes = frame[:, :3, :3] @ exp_jacobian(r)
                for a in range(3):
                    motion[:, node + a, :3] = axes[:, :, a]
                    motion[:, node + a, 3:] = np.cross(frame[:, :3, 3], axes[:, :, a])
                step[:, :3, :3] = [expm(skew(x)) for x in r]
                balls[node + 2] = frame
                frame = frame @ step
                node += 3
                continue
            axis_world = frame[:, :3, :3] @ t.axes[k]
            value = t.scales[k] * p[:, first] + t.biases[k]
            k_node, node = node, node + 1
            if t.kinds[k] in (ROT, ROTX, ROTY, ROTZ):
                motion[:, k_node, :3] = t.scales[k] * axis_world
                motion[:, k_node, 3:] = t.scales[k] * np.cross(frame[:, :3, 3], axis_world)
                step[:, :3, :3] = matrix_from_quat(quat_from_rotvec(t.axes[k] * value[:, None]))
            else:
                motion[:, k_node, 3:] = t.scales[k] * axis_world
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
    return motion, inertia, balls


def rnea_reference(
    sk: Skeleton, p: FloatArray, pd: FloatArray, pdd: FloatArray, gravity: FloatArray | None
) -> FloatArray:
    """τ (N, P) for states (N, P) by a 6x6-matrix RNEA."""
    model = compiled(sk).model
    g = np.broadcast_to(gravity_vectors(sk, gravity), (p.shape[0], 3))
    motion, inertia, balls = node_quantities(sk, p)
    n, k_count = motion.shape[:2]
    vel = np.zeros((n, k_count, 6))
    acc = np.zeros((n, k_count, 6))
    force = np.zeros((n, k_count, 6))
    base_acc = np.zeros((n, 6))
    base_acc[:, 3:] = -g
    for k in range(k_count):
        par = int(model.node_parent[k])
        i = int(model.params[k])
        v_up = vel[:, par] if par >= 0 else np.zeros((n, 6))
        a_up = acc[:, par] if par >= 0 else base_acc
        if model.kinds[k] in (BALL, BALL + 1):  # the ball moves as one, at its last node
            vel[:, k], acc[:, k] = v_up, a_up
            continue
        if model.kinds[k] == BALL + 2:
            s = np.swapaxes(motion[:, k - 2 : k + 1], 1, 2)  # (N, 6, 3)
            sq = np.einsum("nab,nb->na", s, pd[:, i - 2 : i + 1])
            vel[:, k] = v_up + sq
            z = exp_jacobian_rate(p[:, i - 2 : i + 1], pd[:, i - 2 : i + 1])
            before = balls[k]  # the frame before the ball (N, 4, 4)
            zw = np.einsum("nab,nb->na", before[:, :3, :3], z)
            extra = np.concatenate([zw, np.cross(before[:, :3, 3], zw)], axis=-1)
            acc[:, k] = a_up + np.einsum("nab,nb->na", s, pdd[:, i - 2 : i + 1]) + extra
            acc[:, k] += np.einsum("nab,nb->na", _crm(v_up), sq)
        else:
            sq = motion[:, k] * pd[:, i, None]
            vel[:, k] = v_up + sq
            acc[:, k] = a_up + motion[:, k] * pdd[:, i, None]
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
