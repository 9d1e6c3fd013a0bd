"""Compiled analytic derivatives of the RNEA: ∂τ/∂p and ∂τ/∂ṗ (∂τ/∂p̈ is the mass matrix).

Forward-mode differentiation of the world-frame recursion of :mod:`._kernels`, one
parameter direction at a time (exact, no finite differences). Moving parameter i by δ turns
every node k below a primitive of i by the twist δV_k = Σ S_l over those primitives l on
k's path, so that its motion subspace changes by δV_k × S_k and its inertia I by
δV_k ×* I - I δV_k ×; the recursion's velocities, accelerations and forces follow by the
product rule. Nodes that no primitive of i moves are skipped in the forward sweep.
"""

from __future__ import annotations

import numba
import numpy as np

from animkit.dynamics._kernels import _crf_add, _crm, _dot6, _frames, _inertia_mul, _rnea_one


@numba.njit(cache=True, fastmath={"contract"}, error_model="numpy")
def rnea_derivatives_kernel(
    p, pd, pdd, gravity, parents, offsets, prim_start, kinds, axes, params, scales, biases,
    node_parent, attach, body_mass, body_com, body_inertia, tau, dtau_dp, dtau_dpd,
):  # fmt: skip
    """τ (N, P), ∂τ/∂p (N, P, P) and ∂τ/∂ṗ (N, P, P), entry [i, j] = ∂τ_i/∂(p or ṗ)_j."""
    n_joints = parents.shape[0]
    n_nodes = node_parent.shape[0]
    n_params = p.shape[1]
    rot = np.empty((n_joints, 3, 3))
    org = np.empty((n_joints, 3))
    motion = np.empty((n_nodes, 6))
    mass = np.empty(n_nodes)
    first = np.empty((n_nodes, 3))
    inertia = np.empty((n_nodes, 3, 3))
    vel = np.empty((n_nodes, 6))
    acc = np.empty((n_nodes, 6))
    force = np.empty((n_nodes, 6))
    d_twist = np.empty((n_nodes, 6))
    d_motion = np.empty((n_nodes, 6))
    d_vel = np.empty((n_nodes, 6))
    d_acc = np.empty((n_nodes, 6))
    d_force = np.empty((n_nodes, 6))
    active = np.empty(n_nodes, dtype=np.bool_)
    touched = np.empty(n_nodes, dtype=np.bool_)
    mom_acc = np.empty((n_nodes, 6))  # I a
    mom_vel = np.empty((n_nodes, 6))  # I v
    sq = np.empty(6)
    tmp = np.empty(6)
    tmp2 = np.empty(6)
    tmp3 = np.empty(6)
    for n in range(p.shape[0]):
        _frames(
            p[n], parents, offsets, prim_start, kinds, axes, params, scales, biases,
            attach, body_mass, body_com, body_inertia, rot, org, motion, mass, first, inertia,
        )  # fmt: skip
        _rnea_one(
            pd[n], pdd[n], gravity[n], node_parent, params, motion, mass, first, inertia,
            vel, acc, force, tmp, tmp2, tau[n],
        )  # fmt: skip
        for k in range(n_nodes):
            if mass[k] != 0.0:
                _inertia_mul(mass[k], first[k], inertia[k], acc[k], mom_acc[k])
                _inertia_mul(mass[k], first[k], inertia[k], vel[k], mom_vel[k])
        for i in range(n_params):
            for j in range(n_params):
                dtau_dp[n, i, j] = 0.0
                dtau_dpd[n, i, j] = 0.0
        for direction in range(n_params):
            # --- with respect to p[direction] ---
            for k in range(n_nodes):
                par = node_parent[k]
                own = params[k] == direction
                active[k] = own or (par >= 0 and active[par])
                if not active[k]:
                    for a in range(6):
                        d_twist[k, a] = 0.0
                        d_motion[k, a] = 0.0
                        d_vel[k, a] = 0.0
                        d_acc[k, a] = 0.0
                        d_force[k, a] = 0.0
                    continue
                qd = pd[n, params[k]]
                qdd = pdd[n, params[k]]
                for a in range(6):
                    base = d_twist[par, a] if par >= 0 and active[par] else 0.0
                    d_twist[k, a] = base + (motion[k, a] if own else 0.0)
                _crm(d_twist[k], motion[k], d_motion[k])
                for a in range(6):
                    sq[a] = motion[k, a] * qd
                    tmp[a] = d_motion[k, a] * qd
                for a in range(6):
                    if par >= 0 and active[par]:
                        d_vel[k, a] = d_vel[par, a] + tmp[a]
                        d_acc[k, a] = d_acc[par, a] + d_motion[k, a] * qdd
                    else:
                        d_vel[k, a] = tmp[a]
                        d_acc[k, a] = d_motion[k, a] * qdd
                _crm(vel[k], tmp, tmp2)
                for a in range(6):
                    d_acc[k, a] += tmp2[a]
                _crm(d_vel[k], sq, tmp2)
                for a in range(6):
                    d_acc[k, a] += tmp2[a]
                for a in range(6):
                    d_force[k, a] = 0.0
                m = mass[k]
                if m == 0.0:
                    continue
                h = first[k]
                io = inertia[k]
                # δf = δV ×* (I a) + I (δa - δV × a) + δv ×* (I v)
                #      + v ×* (δV ×* (I v) + I (δv - δV × v))
                _crf_add(d_twist[k], mom_acc[k], d_force[k])
                _crf_add(d_vel[k], mom_vel[k], d_force[k])
                _crm(d_twist[k], acc[k], tmp)
                for a in range(6):
                    tmp[a] = d_acc[k, a] - tmp[a]
                _inertia_mul(m, h, io, tmp, tmp2)
                for a in range(6):
                    d_force[k, a] += tmp2[a]
                _crm(d_twist[k], vel[k], tmp)
                for a in range(6):
                    tmp[a] = d_vel[k, a] - tmp[a]
                _inertia_mul(m, h, io, tmp, tmp3)
                _crf_add(d_twist[k], mom_vel[k], tmp3)
                _crf_add(vel[k], tmp3, d_force[k])
            for k in range(n_nodes):
                touched[k] = active[k]
            for k in range(n_nodes - 1, -1, -1):
                if not touched[k]:
                    continue
                dtau_dp[n, params[k], direction] += _dot6(d_motion[k], force[k]) + _dot6(
                    motion[k], d_force[k]
                )
                par = node_parent[k]
                if par >= 0:
                    touched[par] = True
                    for a in range(6):
                        d_force[par, a] += d_force[k, a]
            # --- with respect to pd[direction] ---
            for k in range(n_nodes):
                par = node_parent[k]
                own = params[k] == direction
                active[k] = own or (par >= 0 and active[par])
                if not active[k]:
                    for a in range(6):
                        d_vel[k, a] = 0.0
                        d_acc[k, a] = 0.0
                        d_force[k, a] = 0.0
                    continue
                qd = pd[n, params[k]]
                for a in range(6):
                    sq[a] = motion[k, a] * qd
                    inherited = par >= 0 and active[par]
                    d_vel[k, a] = (d_vel[par, a] if inherited else 0.0) + (
                        motion[k, a] if own else 0.0
                    )
                    d_acc[k, a] = d_acc[par, a] if inherited else 0.0
                _crm(d_vel[k], sq, tmp2)
                for a in range(6):
                    d_acc[k, a] += tmp2[a]
                if own:
                    _crm(vel[k], motion[k], tmp2)
                    for a in range(6):
                        d_acc[k, a] += tmp2[a]
                for a in range(6):
                    d_force[k, a] = 0.0
                m = mass[k]
                if m == 0.0:
                    continue
                h = first[k]
                io = inertia[k]
                _inertia_mul(m, h, io, d_acc[k], d_force[k])
                _crf_add(d_vel[k], mom_vel[k], d_force[k])
                _inertia_mul(m, h, io, d_vel[k], tmp)
                _crf_add(vel[k], tmp, d_force[k])
            for k in range(n_nodes):
                touched[k] = active[k]
            for k in range(n_nodes - 1, -1, -1):
                if not touched[k]:
                    continue
                dtau_dpd[n, params[k], direction] += _dot6(motion[k], d_force[k])
                par = node_parent[k]
                if par >= 0:
                    touched[par] = True
                    for a in range(6):
                        d_force[par, a] += d_force[k, a]
