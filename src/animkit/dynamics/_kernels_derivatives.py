"""Compiled analytic derivatives of the RNEA: ∂τ/∂p and ∂τ/∂ṗ (∂τ/∂p̈ is the mass matrix).

Two independent forms, tested equal: :func:`rnea_derivatives_composite_kernel` (the one the
library calls: one forward and one backward sweep of composite quantities, then
O(nodes x depth) products, after Carpentier and Mansard 2018) and
:func:`rnea_derivatives_kernel`, forward-mode differentiation of the world-frame recursion
of :mod:`._kernels_core`, one parameter direction at a time (exact, no finite differences).
Moving parameter i by δ turns every node k below a primitive of i by the twist
δV_k = Σ S_l over those primitives l on k's path, so that its motion subspace changes by
δV_k × S_k and its inertia I by δV_k ×* I - I δV_k ×; the recursion's velocities,
accelerations and forces follow by the product rule. Nodes that no primitive of i moves
are skipped in the forward sweep.
"""

from __future__ import annotations

import numpy as np

from animkit.dynamics import _kernels_ball as ball
from animkit.dynamics import _kernels_core as core
from animkit.dynamics._kernels_core import inline, jit
from animkit.dynamics._model import BALL

_B0, _B2 = BALL, BALL + 2


@inline
def _ball_column(direction, k, params, kinds):
    """Which column of node k's ball ``direction`` is (-1: none, or no ball node)."""
    if kinds[k] < _B0:
        return -1
    c = direction - (params[k] - (kinds[k] - _B0))
    return c if 0 <= c < 3 else -1


@inline
def _add_world(out, k, ws, x):
    """out (6,) += the spatial motion of the rotation rate x in node k's frame."""
    e = core.to_world(k, ws, x)
    for a in range(6):
        out[a] += e[a]


@inline
def _forward_direction(n_nodes, direction, node_parent, params, kinds, active):
    """active[k]: some primitive of ``direction`` is on node k's path (k included; every
    node of a ball depends on all three of its parameters)."""
    for k in range(n_nodes):
        par = node_parent[k]
        hit = params[k] == direction or _ball_column(direction, k, params, kinds) >= 0
        active[k] = hit or (par >= 0 and active[par])


@inline
def _start_direction(direction, node_parent, params, kinds, active, d_force, d_vel, d_acc):
    """Marks the nodes that ``direction`` moves (``active``) and clears the force
    derivatives, and the velocity and acceleration derivatives of the nodes it does not
    move, for one forward pass."""
    n_nodes = node_parent.shape[0]
    _forward_direction(n_nodes, direction, node_parent, params, kinds, active)
    for k in range(n_nodes):
        for a in range(6):
            d_force[k, a] = 0.0
            if not active[k]:
                d_vel[k, a] = 0.0
                d_acc[k, a] = 0.0


@inline
def _backward_direction(model, motion, d_motion, force, d_force, active, out_col):
    """out_col[p] += δS_k · F_k + S_k · δF_k over the nodes, δF summed over subtrees."""
    node_parent, params = model.node_parent, model.params
    for k in range(node_parent.shape[0] - 1, -1, -1):
        if not active[k]:
            continue
        out_col[params[k]] += core.dot6(d_motion[k], force[k]) + core.dot6(motion[k], d_force[k])
        par = node_parent[k]
        if par >= 0:
            active[par] = True
            for a in range(6):
                d_force[par, a] += d_force[k, a]


@jit
def rnea_derivatives_kernel(p, pd, pdd, gravity, model, tau, dtau_dp, dtau_dpd):
    """τ (N, P), ∂τ/∂p (N, P, P) and ∂τ/∂ṗ (N, P, P), entry [i, j] = ∂τ_i/∂(p or ṗ)_j.

    A node of an exp-map ball moves with the frame before the ball and changes with the
    ball's parameters (∂e_a/∂r_c, :mod:`._kernels_ball`); only the ball's last node turns
    its frame (by S of the column moved), and its extra acceleration z(r, ṙ) is
    differentiated too."""
    node_parent, params, kinds = model.node_parent, model.params, model.kinds
    n_nodes = node_parent.shape[0]
    n_params = p.shape[1]
    ws = core.workspace(n_nodes)
    motion, mass, first, inertia = ws.motion, ws.mass, ws.first, ws.inertia
    vel, acc, force = ws.vel, ws.acc, ws.force
    d_twist = np.zeros((n_nodes, 6))
    d_motion = np.zeros((n_nodes, 6))
    d_vel = np.zeros((n_nodes, 6))
    d_acc = np.zeros((n_nodes, 6))
    d_force = np.zeros((n_nodes, 6))
    active = np.empty(n_nodes, dtype=np.bool_)
    mom_acc = np.zeros((n_nodes, 6))  # I a
    mom_vel = np.zeros((n_nodes, 6))  # I v
    sq = np.empty(6)
    tmp = np.empty(6)
    tmp2 = np.empty(6)
    tmp3 = np.empty(6)
    still = np.zeros((n_nodes, 6))  # δS for a rate direction
    col = np.empty(n_params)
    extra = np.empty(6)
    for n in range(p.shape[0]):
        core.frames(p[n], model, ws)
        core.rnea_sweep(p[n], pd[n], pdd[n], gravity[n], model, ws, tau[n])
        for k in range(n_nodes):
            core.inertia_mul(mass[k], first[k], inertia[k], acc[k], mom_acc[k])
            core.inertia_mul(mass[k], first[k], inertia[k], vel[k], mom_vel[k])
        for direction in range(n_params):
            # --- with respect to p[direction] ---
            _start_direction(direction, node_parent, params, kinds, active, d_force, d_vel, d_acc)
            for k in range(n_nodes):
                if not active[k]:
                    d_twist[k, :] = 0.0
                    d_motion[k, :] = 0.0
                    continue
                par = node_parent[k]
                inherited = par >= 0 and active[par]
                qd = pd[n, params[k]]
                qdd = pdd[n, params[k]]
                kind = kinds[k]
                c = _ball_column(direction, k, params, kinds)
                if kind >= _B0:
                    sub = kind - _B0
                    for a in range(6):
                        base = d_twist[par, a] if inherited else 0.0
                        d_twist[k, a] = base + (
                            motion[k - sub + c, a] if sub == 2 and c >= 0 else 0.0
                        )
                    if inherited:
                        core.crm(d_twist[par], motion[k], d_motion[k])
                    else:
                        d_motion[k, :] = 0.0
                    if c >= 0:
                        r, rd = core.ball_rates(p[n], pd[n], k, params, kinds)
                        _add_world(d_motion[k], k - sub, ws, ball.column_d(r, c, sub))
                else:
                    for a in range(6):
                        base = d_twist[par, a] if inherited else 0.0
                        d_twist[k, a] = base + (motion[k, a] if params[k] == direction else 0.0)
                    core.crm(d_twist[k], motion[k], d_motion[k])
                for a in range(6):
                    sq[a] = motion[k, a] * qd
                    tmp[a] = d_motion[k, a] * qd
                    d_vel[k, a] = (d_vel[par, a] if inherited else 0.0) + tmp[a]
                    d_acc[k, a] = (d_acc[par, a] if inherited else 0.0) + d_motion[k, a] * qdd
                core.crm(vel[k], tmp, tmp2)
                for a in range(6):
                    d_acc[k, a] += tmp2[a]
                core.crm(d_vel[k], sq, tmp2)
                for a in range(6):
                    d_acc[k, a] += tmp2[a]
                if kind == _B2:  # δ(X z) = δV × (X z) + X ∂z/∂r_c
                    extra[:] = core.ball_extra(p[n], pd[n], k, model, ws)
                    if inherited:
                        core.crm(d_twist[par], extra, tmp2)
                        for a in range(6):
                            d_acc[k, a] += tmp2[a]
                    if c >= 0:
                        r, rd = core.ball_rates(p[n], pd[n], k, params, kinds)
                        _add_world(d_acc[k], k - 2, ws, ball.bias_d_angle(r, rd, c))
                if mass[k] == 0.0:
                    continue
                # δf = δV ×* (I a) + I (δa - δV × a) + δv ×* (I v)
                #      + v ×* (δV ×* (I v) + I (δv - δV × v))
                core.crf_add(d_twist[k], mom_acc[k], d_force[k])
                core.crf_add(d_vel[k], mom_vel[k], d_force[k])
                core.crm(d_twist[k], acc[k], tmp)
                for a in range(6):
                    tmp[a] = d_acc[k, a] - tmp[a]
                core.inertia_mul(mass[k], first[k], inertia[k], tmp, tmp2)
                for a in range(6):
                    d_force[k, a] += tmp2[a]
                core.crm(d_twist[k], vel[k], tmp)
                for a in range(6):
                    tmp[a] = d_vel[k, a] - tmp[a]
                core.inertia_mul(mass[k], first[k], inertia[k], tmp, tmp3)
                core.crf_add(d_twist[k], mom_vel[k], tmp3)
                core.crf_add(vel[k], tmp3, d_force[k])
            col[:] = 0.0
            _backward_direction(model, motion, d_motion, force, d_force, active, col)
            dtau_dp[n, :, direction] = col
            # --- with respect to pd[direction] ---
            _start_direction(direction, node_parent, params, kinds, active, d_force, d_vel, d_acc)
            for k in range(n_nodes):
                if not active[k]:
                    continue
                par = node_parent[k]
                inherited = par >= 0 and active[par]
                own = params[k] == direction
                qd = pd[n, params[k]]
                for a in range(6):
                    sq[a] = motion[k, a] * qd
                    d_vel[k, a] = (d_vel[par, a] if inherited else 0.0) + (
                        motion[k, a] if own else 0.0
                    )
                    d_acc[k, a] = d_acc[par, a] if inherited else 0.0
                core.crm(d_vel[k], sq, tmp2)
                for a in range(6):
                    d_acc[k, a] += tmp2[a]
                if own:
                    core.crm(vel[k], motion[k], tmp2)
                    for a in range(6):
                        d_acc[k, a] += tmp2[a]
                c = _ball_column(direction, k, params, kinds)
                if kinds[k] == _B2 and c >= 0:
                    r, rd = core.ball_rates(p[n], pd[n], k, params, kinds)
                    _add_world(d_acc[k], k - 2, ws, ball.bias_d_rate(r, rd, c))
                if mass[k] == 0.0:
                    continue
                core.inertia_mul(mass[k], first[k], inertia[k], d_acc[k], d_force[k])
                core.crf_add(d_vel[k], mom_vel[k], d_force[k])
                core.inertia_mul(mass[k], first[k], inertia[k], d_vel[k], tmp)
                core.crf_add(vel[k], tmp, d_force[k])
            col[:] = 0.0
            _backward_direction(model, motion, still, force, d_force, active, col)
            dtau_dpd[n, :, direction] = col


@inline
def _six(a):
    return a[0], a[1], a[2], a[3], a[4], a[5]


@inline
def _dot(r, x):
    """r · x for six scalars r and a (6,) array x."""
    return r[0] * x[0] + r[1] * x[1] + r[2] * x[2] + r[3] * x[3] + r[4] * x[4] + r[5] * x[5]


@inline
def _pair(r, q, c, b, s):
    """∂τ_j/∂q_i and ∂τ_j/∂q̇_i for node j's rows r = IC_j S_j and q = (BC_jᵀ S_j)[:3]
    against node i's c_i, β_i and S_i."""
    dp = _dot(r, c) + q[0] * b[0] + q[1] * b[1] + q[2] * b[2]
    return dp, 2.0 * _dot(r, b) + q[0] * s[0] + q[1] * s[1] + q[2] * s[2]


@inline
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@inline
def _coriolis_own(k, ws, sym, mom):
    """Body k's share of the composite operator B (see the kernel below): mom[k] = I v and
    sym[k] = [w] I - I [w] - [h][u] - [u][h] (symmetric: 00 11 22 01 02 12)."""
    io, h, v = ws.inertia[k], ws.first[k], ws.vel[k]
    core.inertia_mul(ws.mass[k], h, io, v, mom[k])
    w0, w1, w2, u0, u1, u2 = v[0], v[1], v[2], v[3], v[4], v[5]
    a00 = -w2 * io[1, 0] + w1 * io[2, 0]  # A = [w] I
    a01 = -w2 * io[1, 1] + w1 * io[2, 1]
    a02 = -w2 * io[1, 2] + w1 * io[2, 2]
    a10 = w2 * io[0, 0] - w0 * io[2, 0]
    a11 = w2 * io[0, 1] - w0 * io[2, 1]
    a12 = w2 * io[0, 2] - w0 * io[2, 2]
    a20 = -w1 * io[0, 0] + w0 * io[1, 0]
    a21 = -w1 * io[0, 1] + w0 * io[1, 1]
    a22 = -w1 * io[0, 2] + w0 * io[1, 2]
    hu = h[0] * u0 + h[1] * u1 + h[2] * u2  # [h][u] + [u][h] = u hᵀ + h uᵀ - 2 (h·u) 1
    sym[k, 0] = 2.0 * (a00 - u0 * h[0] + hu)
    sym[k, 1] = 2.0 * (a11 - u1 * h[1] + hu)
    sym[k, 2] = 2.0 * (a22 - u2 * h[2] + hu)
    sym[k, 3] = a01 + a10 - u0 * h[1] - h[0] * u1
    sym[k, 4] = a02 + a20 - u0 * h[2] - h[0] * u2
    sym[k, 5] = a12 + a21 - u1 * h[2] - h[1] * u2


@inline
def _coriolis_apply(sym, mom, x0, x1, x2, sign):
    """(Σ + sign [N]) x for the composite Σ = sym (6,) and angular momentum N = mom[:3]."""
    n0, n1, n2 = _cross(mom[0], mom[1], mom[2], x0, x1, x2)
    return (
        sym[0] * x0 + sym[3] * x1 + sym[4] * x2 + sign * n0,
        sym[3] * x0 + sym[1] * x1 + sym[5] * x2 + sign * n1,
        sym[4] * x0 + sym[5] * x1 + sym[2] * x2 + sign * n2,
    )


@jit
def rnea_derivatives_composite_kernel(p, pd, pdd, gravity, model, tau, dtau_dp, dtau_dpd):
    """As :func:`rnea_derivatives_kernel`, from composite quantities in O(nodes x depth).

    Moving primitive i carries its subtree rigidly along S_i; what the rigid motion does
    not explain is a change β_i = v_λ × S_i of every subtree velocity and c_i = a_λ × S_i -
    β_i × v_λ of every acceleration (λ: the node above i). With the composite inertias IC
    and the operator B_k β = I_k (β × v_k) + β ×* (I_k v_k) + v_k ×* (I_k β) summed over
    subtrees (BC):

        ∂τ_j/∂q_i = S_jᵀ (IC_j c_i + BC_j β_i)                      j in subtree(i)
        ∂τ_j/∂q_i = S_jᵀ (S_i ×* F_i + IC_i c_i + BC_i β_i)         j above i
        ∂τ_j/∂q̇_i = S_jᵀ (BC_j S_i + 2 IC_j β_i)                    j in subtree(i)
        ∂τ_j/∂q̇_i = S_jᵀ (BC_i S_i + 2 IC_i β_i)                    j above i

    In world coordinates B = [[Σ - [n], 0], [-2 [f], 0]] for the body's momentum I v = (n,
    f) and the symmetric Σ = [ω] I_O - I_O [ω] - [h][u] - [u][h], so BC is kept as Σ summed
    (6 numbers) and the subtree momentum (6).
    """
    if model.has_ball:  # the composite forms assume rigidly carried motion subspaces
        rnea_derivatives_kernel(p, pd, pdd, gravity, model, tau, dtau_dp, dtau_dpd)
        return
    node_parent, params, ancestors, start = (
        model.node_parent, model.params, model.ancestors, model.ancestor_start
    )  # fmt: skip
    n_nodes = node_parent.shape[0]
    ws = core.workspace(n_nodes)
    motion, vel, acc, force = ws.motion, ws.vel, ws.acc, ws.force
    sym = np.empty((n_nodes, 6))
    mom = np.empty((n_nodes, 6))
    beta = np.empty((n_nodes, 6))
    cvec = np.empty((n_nodes, 6))
    row_i = np.empty((n_nodes, 6))  # IC_j S_j
    row_b = np.empty((n_nodes, 3))  # BC_jᵀ S_j (its linear part is zero)
    g_pos = np.empty((n_nodes, 6))
    g_vel = np.empty((n_nodes, 6))
    tmp = np.empty(6)
    base = np.zeros(6)
    zero = np.zeros(6)
    for n in range(p.shape[0]):
        core.frames(p[n], model, ws)
        core.rnea_sweep(p[n], pd[n], pdd[n], gravity[n], model, ws, tau[n])
        base[3], base[4], base[5] = -gravity[n, 0], -gravity[n, 1], -gravity[n, 2]
        for k in range(n_nodes):
            _coriolis_own(k, ws, sym, mom)
        for k in range(n_nodes - 1, -1, -1):  # k's subtree is complete
            par = node_parent[k]
            s = motion[k]
            v_up = vel[par] if par >= 0 else zero
            a_up = acc[par] if par >= 0 else base
            core.crm(v_up, s, beta[k])
            core.crm(a_up, s, cvec[k])
            core.crm(beta[k], v_up, tmp)
            for a in range(6):
                cvec[k, a] -= tmp[a]
            m, h, io = ws.mass[k], ws.first[k], ws.inertia[k]
            core.inertia_mul(m, h, io, s, row_i[k])
            b0, b1, b2 = _coriolis_apply(sym[k], mom[k], s[0], s[1], s[2], 1.0)
            f0, f1, f2 = _cross(mom[k, 3], mom[k, 4], mom[k, 5], s[3], s[4], s[5])
            row_b[k, 0], row_b[k, 1], row_b[k, 2] = b0 + 2.0 * f0, b1 + 2.0 * f1, b2 + 2.0 * f2
            # G (position) = S x* F + IC c + BC beta ; H (velocity) = BC S + 2 IC beta
            core.inertia_mul(m, h, io, cvec[k], g_pos[k])
            core.crf_add(s, force[k], g_pos[k])
            bk = beta[k]
            b0, b1, b2 = _coriolis_apply(sym[k], mom[k], bk[0], bk[1], bk[2], -1.0)
            f0, f1, f2 = _cross(mom[k, 3], mom[k, 4], mom[k, 5], bk[0], bk[1], bk[2])
            g_pos[k, 0] += b0
            g_pos[k, 1] += b1
            g_pos[k, 2] += b2
            g_pos[k, 3] -= 2.0 * f0
            g_pos[k, 4] -= 2.0 * f1
            g_pos[k, 5] -= 2.0 * f2
            core.inertia_mul(m, h, io, bk, g_vel[k])
            b0, b1, b2 = _coriolis_apply(sym[k], mom[k], s[0], s[1], s[2], -1.0)
            f0, f1, f2 = _cross(mom[k, 3], mom[k, 4], mom[k, 5], s[0], s[1], s[2])
            g_vel[k, 0] = 2.0 * g_vel[k, 0] + b0
            g_vel[k, 1] = 2.0 * g_vel[k, 1] + b1
            g_vel[k, 2] = 2.0 * g_vel[k, 2] + b2
            g_vel[k, 3] = 2.0 * g_vel[k, 3] - 2.0 * f0
            g_vel[k, 4] = 2.0 * g_vel[k, 4] - 2.0 * f1
            g_vel[k, 5] = 2.0 * g_vel[k, 5] - 2.0 * f2
            if par >= 0:
                core.add_composite(k, par, ws)
                for a in range(6):
                    sym[par, a] += sym[k, a]
                    mom[par, a] += mom[k, a]
        dp_n = dtau_dp[n]
        dv_n = dtau_dpd[n]
        dp_n[:, :] = 0.0
        dv_n[:, :] = 0.0
        for j in range(n_nodes):
            pj = params[j]
            r, q = _six(row_i[j]), (row_b[j, 0], row_b[j, 1], row_b[j, 2])
            gp, gv = _six(g_pos[j]), _six(g_vel[j])
            dp, dv = _pair(r, q, cvec[j], beta[j], motion[j])
            dp_n[pj, pj] += dp
            dv_n[pj, pj] += dv
            for e in range(start[j], start[j + 1]):  # i: every node above j
                i = ancestors[e]
                pi = params[i]
                dp, dv = _pair(r, q, cvec[i], beta[i], motion[i])
                dp_n[pj, pi] += dp
                dv_n[pj, pi] += dv
                dp_n[pi, pj] += _dot(gp, motion[i])
                dv_n[pi, pj] += _dot(gv, motion[i])
