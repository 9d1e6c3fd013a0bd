"""Compiled (numba) rigid-body dynamics on the skeleton's kinematic tables: RNEA, CRBA, ABA,
the momentum matrix and the Lagrangian's gradient, for batches of states.

The node model, the frames and the spatial algebra are in :mod:`._kernels_core`; each kernel
here takes a batch (N, P), gravity (N, 3) where it applies, the
:class:`~animkit.dynamics._model.Model` as one argument, and caller-owned outputs.
"""

from __future__ import annotations

import numpy as np

from animkit.dynamics import _kernels_ball as ball
from animkit.dynamics import _kernels_core as core
from animkit.dynamics._kernels_core import jit
from animkit.dynamics._model import BALL

_B0, _B2 = BALL, BALL + 2


@jit
def rnea_kernel(p, pd, pdd, gravity, model, tau):
    """τ (N, P) = RNEA(p, ṗ, p̈) for a batch of N states."""
    ws = core.workspace(model.node_parent.shape[0])
    for n in range(p.shape[0]):
        core.frames(p[n], model, ws)
        core.rnea_sweep(p[n], pd[n], pdd[n], gravity[n], model, ws, tau[n])


@jit
def crba_kernel(p, model, out):
    """M (N, P, P), the joint-space mass matrix, for a batch of N poses, by the
    composite-rigid-body algorithm: M[p_l, p_k] = S_l · (IC_k S_k) for l = k and every node
    above it (IC_k the composite inertia of k's subtree); the entries of the non-ancestor
    pairs (the zero blocks of a branching tree) are never computed. When node k is
    parameter k each entry is stored once; otherwise (mimic joints) the nodes' entries are
    summed into their parameters'."""
    node_parent, params, ancestors, start = (
        model.node_parent, model.params, model.ancestors, model.ancestor_start
    )  # fmt: skip
    once = model.params_are_nodes
    ws = core.workspace(node_parent.shape[0])
    col = np.empty(6)
    for n in range(p.shape[0]):
        core.frames(p[n], model, ws)
        m = out[n]
        m[:, :] = 0.0
        motion = ws.motion
        for k in range(node_parent.shape[0] - 1, -1, -1):  # k's subtree is complete
            core.inertia_mul(ws.mass[k], ws.first[k], ws.inertia[k], motion[k], col)
            if node_parent[k] >= 0:
                core.add_composite(k, node_parent[k], ws)
            c0, c1, c2, c3, c4, c5 = col[0], col[1], col[2], col[3], col[4], col[5]
            pk = params[k]
            m[pk, pk] += (motion[k, 0] * c0 + motion[k, 1] * c1 + motion[k, 2] * c2) + (
                motion[k, 3] * c3 + motion[k, 4] * c4 + motion[k, 5] * c5
            )
            for e in range(start[k], start[k + 1]):
                node = ancestors[e]
                value = (motion[node, 0] * c0 + motion[node, 1] * c1 + motion[node, 2] * c2) + (
                    motion[node, 3] * c3 + motion[node, 4] * c4 + motion[node, 5] * c5
                )
                pl = params[node]
                if once:
                    m[pk, pl] = value
                    m[pl, pk] = value
                else:
                    m[pk, pl] += value
                    m[pl, pk] += value


@jit
def aba_kernel(p, pd, tau, gravity, model, pdd):
    """p̈ (N, P) by the articulated-body algorithm (one node per parameter)."""
    node_parent, params = model.node_parent, model.params
    n_nodes = node_parent.shape[0]
    ws = core.workspace(n_nodes)
    motion, vel = ws.motion, ws.vel
    bias = ws.acc  # c_k = v_k x S_k qd
    art_force = ws.force
    art = np.empty((n_nodes, 6, 6))  # articulated inertia
    u_vec = np.empty((n_nodes, 6))
    d_inv = np.empty(n_nodes)
    u_scalar = np.empty(n_nodes)
    node_acc = np.empty((n_nodes, 6))
    tmp = np.empty(6)
    ia = np.empty((6, 6))
    for n in range(p.shape[0]):
        core.frames(p[n], model, ws)
        core.velocities(pd[n], model, ws)
        for k in range(n_nodes):
            qd = pd[n, params[k]]
            for a in range(6):
                tmp[a] = motion[k, a] * qd
            core.crm(vel[k], tmp, bias[k])
            if model.has_ball and model.kinds[k] == _B2:
                extra = core.ball_extra(p[n], pd[n], k, model, ws)
                for a in range(6):
                    bias[k, a] += extra[a]
            # the body's spatial inertia as a 6x6 matrix, and its bias force v x* I v
            m = ws.mass[k]
            h = ws.first[k]
            for a in range(3):
                for b in range(3):
                    art[k, a, b] = ws.inertia[k, a, b]
                    art[k, 3 + a, 3 + b] = m if a == b else 0.0
            art[k, 0, 3], art[k, 0, 4], art[k, 0, 5] = 0.0, -h[2], h[1]
            art[k, 1, 3], art[k, 1, 4], art[k, 1, 5] = h[2], 0.0, -h[0]
            art[k, 2, 3], art[k, 2, 4], art[k, 2, 5] = -h[1], h[0], 0.0
            for a in range(3):
                for b in range(3):
                    art[k, 3 + a, b] = art[k, b, 3 + a]
            core.inertia_mul(m, h, ws.inertia[k], vel[k], tmp)
            art_force[k, :] = 0.0
            core.crf_add(vel[k], tmp, art_force[k])
        for k in range(n_nodes - 1, -1, -1):
            s = motion[k]
            for a in range(6):
                acc_a = 0.0
                for b in range(6):
                    acc_a += art[k, a, b] * s[b]
                u_vec[k, a] = acc_a
            d_inv[k] = 1.0 / core.dot6(s, u_vec[k])
            u_scalar[k] = tau[n, params[k]] - core.dot6(s, art_force[k])
            par = node_parent[k]
            if par < 0:
                continue
            for a in range(6):
                for b in range(6):
                    ia[a, b] = art[k, a, b] - u_vec[k, a] * u_vec[k, b] * d_inv[k]
            for a in range(6):
                acc_a = art_force[k, a] + u_vec[k, a] * u_scalar[k] * d_inv[k]
                for b in range(6):
                    acc_a += ia[a, b] * bias[k, b]
                    art[par, a, b] += ia[a, b]
                art_force[par, a] += acc_a
        for k in range(n_nodes):
            par = node_parent[k]
            for a in range(6):
                node_acc[k, a] = bias[k, a] if par < 0 else node_acc[par, a] + bias[k, a]
            if par < 0:
                node_acc[k, 3] -= gravity[n, 0]
                node_acc[k, 4] -= gravity[n, 1]
                node_acc[k, 5] -= gravity[n, 2]
            qdd = (u_scalar[k] - core.dot6(u_vec[k], node_acc[k])) * d_inv[k]
            pdd[n, params[k]] = qdd
            for a in range(6):
                node_acc[k, a] += motion[k, a] * qdd


@jit
def momentum_kernel(p, model, out_matrix, out_first):
    """The momentum matrix about the world origin, (N, 6, P): rows 0-2 the linear momentum,
    rows 3-5 the angular momentum about the origin, per unit ṗ; and Σ m c over the moving
    bodies (N, 3)."""
    node_parent, params = model.node_parent, model.params
    ws = core.workspace(node_parent.shape[0])
    col = np.empty(6)
    for n in range(p.shape[0]):
        core.frames(p[n], model, ws)
        for a in range(3):
            out_first[n, a] = ws.first[:, a].sum()
        out_matrix[n] = 0.0
        for k in range(node_parent.shape[0] - 1, -1, -1):
            if node_parent[k] >= 0:
                core.add_composite(k, node_parent[k], ws)
            core.inertia_mul(ws.mass[k], ws.first[k], ws.inertia[k], ws.motion[k], col)
            i = params[k]
            for a in range(3):
                out_matrix[n, a, i] += col[3 + a]
                out_matrix[n, 3 + a, i] += col[a]


@jit
def lagrangian_gradient_kernel(p, pd, gravity, model, out):
    """∂L/∂p (N, P) at fixed ṗ, for L = T - V: the kinetic part ∂T/∂p_i is
    Σ_k (v_parent(k) × S_k) · H_k over the primitives k of p_i (H_k the spatial momentum of
    the subtree below node k: moving p_i carries that subtree rigidly along S_k); the
    potential part is the gravity torque, subtracted. For column c of an exp-map ball the
    subtree below the ball turns along S_k while the ball's columns change too:
    (∂(J ṙ)/∂r_c + v_ball × S_k) · H_k, v_ball the velocity of the ball's last node."""
    node_parent, params = model.node_parent, model.params
    n_nodes = node_parent.shape[0]
    ws = core.workspace(n_nodes)
    vel, momentum, weight, motion = ws.vel, ws.acc, ws.force, ws.motion
    base = np.zeros(6)
    tmp = np.empty(6)
    zero = np.zeros(6)
    for n in range(p.shape[0]):
        core.frames(p[n], model, ws)
        core.velocities(pd[n], model, ws)
        base[3], base[4], base[5] = -gravity[n, 0], -gravity[n, 1], -gravity[n, 2]
        for k in range(n_nodes):
            core.inertia_mul(ws.mass[k], ws.first[k], ws.inertia[k], vel[k], momentum[k])
            core.inertia_mul(ws.mass[k], ws.first[k], ws.inertia[k], base, weight[k])
        out[n] = 0.0
        for k in range(n_nodes - 1, -1, -1):
            par = node_parent[k]
            kind = model.kinds[k]
            if kind >= _B0:
                sub = kind - _B0
                core.crm(vel[k - sub + 2], motion[k], tmp)
                r, rd = core.ball_rates(p[n], pd[n], k, params, model.kinds)
                extra = core.to_world(k - sub, ws, ball.rate_d(r, rd, sub))
                for a in range(6):
                    tmp[a] += extra[a]
            else:
                core.crm(vel[par] if par >= 0 else zero, motion[k], tmp)
            out[n, params[k]] += core.dot6(tmp, momentum[k]) - core.dot6(motion[k], weight[k])
            if par >= 0:
                for a in range(6):
                    momentum[par, a] += momentum[k, a]
                    weight[par, a] += weight[k, a]
