"""Compiled analytic derivatives of the RNEA: ∂τ/∂p and ∂τ/∂ṗ (∂τ/∂p̈ is the mass matrix).

Two independent forms, tested equal: :func:`rnea_derivatives_composite_kernel` (the one the
library calls, O(nodes x depth) from composite inertias) and
:func:`rnea_derivatives_kernel`, forward-mode differentiation of the world-frame recursion
of :mod:`._kernels`, one parameter direction at a time (exact, no finite differences).
Moving parameter i by δ turns every node k below a primitive of i by the twist
δV_k = Σ S_l over those primitives l on k's path, so that its motion subspace changes by
δV_k × S_k and its inertia I by δV_k ×* I - I δV_k ×; the recursion's velocities,
accelerations and forces follow by the product rule. Nodes that no primitive of i moves
are skipped in the forward sweep.
"""

from __future__ import annotations

import numba
import numpy as np

from animkit.dynamics._kernels import _crf_add, _crm, _dot6, _frames, _inertia_mul, _rnea_one


@numba.njit(cache=True, fastmath={"contract"}, error_model="numpy")
def rnea_derivatives_kernel(
    p, pd, pdd, gravity, parents, offsets, prim_start, kinds, axes, params, scales, biases,
    node_parent, attach, body_mass, body_com, body_inertia,
    pre_rot, pre_org, turned, node_mass, node_com, node_inertia, tau, dtau_dp, dtau_dpd,
):  # fmt: skip
    """τ (N, P), ∂τ/∂p (N, P, P) and ∂τ/∂ṗ (N, P, P), entry [i, j] = ∂τ_i/∂(p or ṗ)_j."""
    n_nodes = node_parent.shape[0]
    n_params = p.shape[1]
    rot = np.empty((n_nodes, 3, 3))
    org = np.empty((n_nodes, 3))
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
            node_parent, pre_rot, pre_org, turned, node_mass, node_com, node_inertia,
            rot, org, motion, mass, first, inertia,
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


@numba.njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _skew_into(out, r0, c0, sign, x0, x1, x2):
    """out[r0:r0+3, c0:c0+3] = sign * [x]x."""
    out[r0, c0] = 0.0
    out[r0, c0 + 1] = -sign * x2
    out[r0, c0 + 2] = sign * x1
    out[r0 + 1, c0] = sign * x2
    out[r0 + 1, c0 + 1] = 0.0
    out[r0 + 1, c0 + 2] = -sign * x0
    out[r0 + 2, c0] = -sign * x1
    out[r0 + 2, c0 + 1] = sign * x0
    out[r0 + 2, c0 + 2] = 0.0


@numba.njit(cache=True, fastmath={"contract"}, error_model="numpy")
def rnea_derivatives_composite_kernel(
    p, pd, pdd, gravity, parents, offsets, prim_start, kinds, axes, params, scales, biases,
    node_parent, attach, body_mass, body_com, body_inertia,
    pre_rot, pre_org, turned, node_mass, node_com, node_inertia, tau, dtau_dp, dtau_dpd,
):  # fmt: skip
    """As :func:`rnea_derivatives_kernel`, in O(nodes x depth) from composite quantities.

    Moving primitive i carries its subtree rigidly along S_i; what the rigid motion does
    not explain is a change β_i = v_λ × S_i of every subtree velocity and c_i = a_λ × S_i -
    β_i × v_λ of every acceleration (λ: the node above i). With the per-node 6x6 operator
    B_k β = I_k (β × v_k) + β ×* (I_k v_k) + v_k ×* (I_k β) summed over subtrees (BC), and
    the composite inertias IC:

        ∂τ_j/∂q_i = S_jᵀ (IC_j c_i + BC_j β_i)                      j in subtree(i)
        ∂τ_j/∂q_i = S_jᵀ (S_i ×* F_i + IC_i c_i + BC_i β_i)         j above i
        ∂τ_j/∂q̇_i = S_jᵀ (BC_j S_i + 2 IC_j β_i)                    j in subtree(i)
        ∂τ_j/∂q̇_i = S_jᵀ (BC_i S_i + 2 IC_i β_i)                    j above i
    """
    n_nodes = node_parent.shape[0]
    n_params = p.shape[1]
    rot = np.empty((n_nodes, 3, 3))
    org = np.empty((n_nodes, 3))
    motion = np.empty((n_nodes, 6))
    mass = np.empty(n_nodes)
    first = np.empty((n_nodes, 3))
    inertia = np.empty((n_nodes, 3, 3))
    vel = np.empty((n_nodes, 6))
    acc = np.empty((n_nodes, 6))
    force = np.empty((n_nodes, 6))
    tmp = np.empty(6)
    tmp2 = np.empty(6)
    ic = np.empty((n_nodes, 6, 6))
    bc = np.empty((n_nodes, 6, 6))
    six = np.empty((6, 6))
    op = np.empty((6, 6))
    row_i = np.empty((n_nodes, 6))
    row_b = np.empty((n_nodes, 6))
    beta = np.empty((n_nodes, 6))
    cvec = np.empty((n_nodes, 6))
    g_pos = np.empty((n_nodes, 6))
    g_vel = np.empty((n_nodes, 6))
    base = np.zeros(6)
    zero = np.zeros(6)
    for n in range(p.shape[0]):
        _frames(
            p[n], parents, offsets, prim_start, kinds, axes, params, scales, biases,
            node_parent, pre_rot, pre_org, turned, node_mass, node_com, node_inertia,
            rot, org, motion, mass, first, inertia,
        )  # fmt: skip
        _rnea_one(
            pd[n], pdd[n], gravity[n], node_parent, params, motion, mass, first, inertia,
            vel, acc, force, tmp, tmp2, tau[n],
        )  # fmt: skip
        base[3], base[4], base[5] = -gravity[n, 0], -gravity[n, 1], -gravity[n, 2]
        for k in range(n_nodes):
            # the node's spatial inertia as 6x6
            m = mass[k]
            h = first[k]
            for a in range(3):
                for b in range(3):
                    six[a, b] = inertia[k, a, b]
                    six[3 + a, 3 + b] = m if a == b else 0.0
            _skew_into(six, 0, 3, 1.0, h[0], h[1], h[2])
            _skew_into(six, 3, 0, -1.0, h[0], h[1], h[2])
            for a in range(6):
                for b in range(6):
                    ic[k, a, b] = six[a, b]
            # B = -I crm(v) + Hbar(I v) + crf(v) I
            v = vel[k]
            _inertia_mul(m, h, inertia[k], v, tmp)  # I v = (n, f)
            for a in range(6):
                for b in range(6):
                    op[a, b] = 0.0
            _skew_into(op, 0, 0, -1.0, tmp[0], tmp[1], tmp[2])
            _skew_into(op, 0, 3, -1.0, tmp[3], tmp[4], tmp[5])
            _skew_into(op, 3, 0, -1.0, tmp[3], tmp[4], tmp[5])
            for b in range(6):
                for a in range(6):
                    tmp2[a] = six[a, b]
                # column b of crf(v) I
                c0 = v[1] * tmp2[2] - v[2] * tmp2[1] + v[4] * tmp2[5] - v[5] * tmp2[4]
                c1 = v[2] * tmp2[0] - v[0] * tmp2[2] + v[5] * tmp2[3] - v[3] * tmp2[5]
                c2 = v[0] * tmp2[1] - v[1] * tmp2[0] + v[3] * tmp2[4] - v[4] * tmp2[3]
                c3 = v[1] * tmp2[5] - v[2] * tmp2[4]
                c4 = v[2] * tmp2[3] - v[0] * tmp2[5]
                c5 = v[0] * tmp2[4] - v[1] * tmp2[3]
                op[0, b] += c0
                op[1, b] += c1
                op[2, b] += c2
                op[3, b] += c3
                op[4, b] += c4
                op[5, b] += c5
            # - I crm(v): column b of crm(v) is v x e_b
            for b in range(6):
                for a in range(6):
                    tmp2[a] = 0.0
                tmp2[b] = 1.0
                _crm(v, tmp2, tmp)
                for a in range(6):
                    acc_a = 0.0
                    for e in range(6):
                        acc_a += six[a, e] * tmp[e]
                    op[a, b] -= acc_a
            for a in range(6):
                for b in range(6):
                    bc[k, a, b] = op[a, b]
        for k in range(n_nodes - 1, -1, -1):
            par = node_parent[k]
            if par >= 0:
                for a in range(6):
                    for b in range(6):
                        ic[par, a, b] += ic[k, a, b]
                        bc[par, a, b] += bc[k, a, b]
        for k in range(n_nodes):
            par = node_parent[k]
            s = motion[k]
            for b in range(6):
                ri = 0.0
                rb = 0.0
                for a in range(6):
                    ri += s[a] * ic[k, a, b]
                    rb += s[a] * bc[k, a, b]
                row_i[k, b] = ri
                row_b[k, b] = rb
            v_up = vel[par] if par >= 0 else zero
            a_up = acc[par] if par >= 0 else base
            _crm(v_up, s, beta[k])
            _crm(a_up, s, cvec[k])
            _crm(beta[k], v_up, tmp)
            for a in range(6):
                cvec[k, a] -= tmp[a]
            # G (position) = S x* F + IC c + BC beta ; H (velocity) = BC S + 2 IC beta
            for a in range(6):
                g_pos[k, a] = 0.0
            _crf_add(s, force[k], g_pos[k])
            for a in range(6):
                gp = 0.0
                gv = 0.0
                for b in range(6):
                    gp += ic[k, a, b] * cvec[k, b] + bc[k, a, b] * beta[k, b]
                    gv += bc[k, a, b] * s[b] + 2.0 * ic[k, a, b] * beta[k, b]
                g_pos[k, a] += gp
                g_vel[k, a] = gv
        for i in range(n_params):
            for j in range(n_params):
                dtau_dp[n, i, j] = 0.0
                dtau_dpd[n, i, j] = 0.0
        for j in range(n_nodes):
            pj = params[j]
            i = j
            while i >= 0:  # i: j itself, then every node above it
                pi = params[i]
                dp = 0.0
                dv = 0.0
                for a in range(6):
                    dp += row_i[j, a] * cvec[i, a] + row_b[j, a] * beta[i, a]
                    dv += row_b[j, a] * motion[i, a] + 2.0 * row_i[j, a] * beta[i, a]
                dtau_dp[n, pj, pi] += dp
                dtau_dpd[n, pj, pi] += dv
                if i != j:  # the node above (i) against the one below (j)
                    dtau_dp[n, pi, pj] += _dot6(motion[i], g_pos[j])
                    dtau_dpd[n, pi, pj] += _dot6(motion[i], g_vel[j])
                i = node_parent[i]
