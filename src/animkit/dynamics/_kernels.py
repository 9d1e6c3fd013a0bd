"""Compiled (numba) rigid-body dynamics on the skeleton's kinematic tables.

Every primitive of :class:`~animkit.skeleton.KinematicTables` is a one-degree-of-freedom
virtual joint ("node" k); the frames between a joint's primitives are massless, and joint
j's body hangs on the node of its last primitive (or, for a joint without primitives, on its
nearest ancestor's: ``attach[j]``, -1 for the world). Node k's parent node is
``node_parent[k]`` (-1 for the world), always ``< k``.

Everything is expressed in the world frame (Featherstone's world-coordinate forms): a
spatial motion vector is 6 numbers (angular ω, then the linear velocity of the body point at
the world origin), a spatial force is (moment about the origin, force). In these coordinates
velocities and composite inertias of a tree are plain sums, with no transforms between
bodies. A body's spatial inertia is kept as mass m, first moment h = m c (c the world
centre of mass) and the 3x3 rotational inertia about the origin I_O.

Node k's motion subspace S_k (6,) is per unit of its parameter ``p[params[k]]`` (the scale
of a mimic or negated axis folded in), so a node's velocity is v_parent + S_k ṗ[params[k]]
and τ_p = Σ_{k: params[k] = p} S_k · F_k.

Kernels take a batch (N, P) and write into caller-owned outputs; gravity is a (3,) world
vector (the figure's acceleration of free fall).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from animkit.skeleton.tables import ROT, ROTX, ROTY, ROTZ, TX, TY, TZ

_ROTATIONS = (ROT, ROTX, ROTY, ROTZ)
_R0, _R1, _R2, _R3 = _ROTATIONS
_T1, _T2, _T3 = TX, TY, TZ


@numba.njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _is_rotation(kind: int) -> bool:
    return kind in (_R0, _R1, _R2, _R3)


@numba.njit(cache=True, fastmath={"contract"}, error_model="numpy")
def _frames(
    p, parents, offsets, prim_start, kinds, axes, params, scales, biases,
    node_parent, pre_rot, pre_org, turned, node_mass, node_com, node_inertia,
    rot, org, motion, mass, first, inertia,
):  # fmt: skip
    """World frames and motion subspaces of the nodes, and their bodies in world coordinates.

    Walks the nodes (not the joints): node k's frame before its primitive is its parent
    node's frame (the world's for a root node) moved by the fixed ``pre_rot[k]``,
    ``pre_org[k]`` (``turned[k]`` false when that rotation is the identity), and the bodies
    of the joints that hang on it are merged into one, ``node_mass``, ``node_com`` and
    ``node_inertia`` (about its centre of mass) in the node's frame (see
    :func:`animkit.dynamics._model.node_tables`). Writes rot (K, 3, 3), org (K, 3): node_to_world
    after the primitive; motion (K, 6): S_k; mass (K,), first (K, 3), inertia (K, 3, 3).
    """
    for k in range(node_parent.shape[0]):
        par = node_parent[k]
        if par < 0:
            o0, o1, o2 = pre_org[k, 0], pre_org[k, 1], pre_org[k, 2]
            r00, r01, r02 = pre_rot[k, 0, 0], pre_rot[k, 0, 1], pre_rot[k, 0, 2]
            r10, r11, r12 = pre_rot[k, 1, 0], pre_rot[k, 1, 1], pre_rot[k, 1, 2]
            r20, r21, r22 = pre_rot[k, 2, 0], pre_rot[k, 2, 1], pre_rot[k, 2, 2]
        else:
            a00, a01, a02 = rot[par, 0, 0], rot[par, 0, 1], rot[par, 0, 2]
            a10, a11, a12 = rot[par, 1, 0], rot[par, 1, 1], rot[par, 1, 2]
            a20, a21, a22 = rot[par, 2, 0], rot[par, 2, 1], rot[par, 2, 2]
            t0, t1, t2 = pre_org[k, 0], pre_org[k, 1], pre_org[k, 2]
            o0 = org[par, 0] + a00 * t0 + a01 * t1 + a02 * t2
            o1 = org[par, 1] + a10 * t0 + a11 * t1 + a12 * t2
            o2 = org[par, 2] + a20 * t0 + a21 * t1 + a22 * t2
            if turned[k]:
                b = pre_rot[k]
                r00 = a00 * b[0, 0] + a01 * b[1, 0] + a02 * b[2, 0]
                r01 = a00 * b[0, 1] + a01 * b[1, 1] + a02 * b[2, 1]
                r02 = a00 * b[0, 2] + a01 * b[1, 2] + a02 * b[2, 2]
                r10 = a10 * b[0, 0] + a11 * b[1, 0] + a12 * b[2, 0]
                r11 = a10 * b[0, 1] + a11 * b[1, 1] + a12 * b[2, 1]
                r12 = a10 * b[0, 2] + a11 * b[1, 2] + a12 * b[2, 2]
                r20 = a20 * b[0, 0] + a21 * b[1, 0] + a22 * b[2, 0]
                r21 = a20 * b[0, 1] + a21 * b[1, 1] + a22 * b[2, 1]
                r22 = a20 * b[0, 2] + a21 * b[1, 2] + a22 * b[2, 2]
            else:
                r00, r01, r02, r10, r11, r12, r20, r21, r22 = (
                    a00, a01, a02, a10, a11, a12, a20, a21, a22
                )  # fmt: skip
        s = scales[k]
        value = s * p[params[k]] + biases[k]
        kind = kinds[k]
        ax, ay, az = axes[k, 0], axes[k, 1], axes[k, 2]
        if kind in (_R1, _T1):  # the axis is the frame's x column
            wx, wy, wz = r00, r10, r20
        elif kind in (_R2, _T2):
            wx, wy, wz = r01, r11, r21
        elif kind in (_R3, _T3):
            wx, wy, wz = r02, r12, r22
        else:
            wx = r00 * ax + r01 * ay + r02 * az
            wy = r10 * ax + r11 * ay + r12 * az
            wz = r20 * ax + r21 * ay + r22 * az
        if _is_rotation(kind):
            motion[k, 0] = s * wx
            motion[k, 1] = s * wy
            motion[k, 2] = s * wz
            motion[k, 3] = s * (o1 * wz - o2 * wy)
            motion[k, 4] = s * (o2 * wx - o0 * wz)
            motion[k, 5] = s * (o0 * wy - o1 * wx)
            c = math.cos(value)
            sn = math.sin(value)
            if kind == _R1:  # about x: columns 1 and 2 turn
                r01, r02 = c * r01 + sn * r02, c * r02 - sn * r01
                r11, r12 = c * r11 + sn * r12, c * r12 - sn * r11
                r21, r22 = c * r21 + sn * r22, c * r22 - sn * r21
            elif kind == _R2:  # about y
                r00, r02 = c * r00 - sn * r02, sn * r00 + c * r02
                r10, r12 = c * r10 - sn * r12, sn * r10 + c * r12
                r20, r22 = c * r20 - sn * r22, sn * r20 + c * r22
            elif kind == _R3:  # about z
                r00, r01 = c * r00 + sn * r01, c * r01 - sn * r00
                r10, r11 = c * r10 + sn * r11, c * r11 - sn * r10
                r20, r21 = c * r20 + sn * r21, c * r21 - sn * r20
            else:
                v = 1.0 - c
                # Rodrigues: rotation about the unit axis (ax, ay, az) in the current frame
                q00 = c + ax * ax * v
                q01 = ax * ay * v - az * sn
                q02 = ax * az * v + ay * sn
                q10 = ay * ax * v + az * sn
                q11 = c + ay * ay * v
                q12 = ay * az * v - ax * sn
                q20 = az * ax * v - ay * sn
                q21 = az * ay * v + ax * sn
                q22 = c + az * az * v
                r00, r01, r02 = (
                    r00 * q00 + r01 * q10 + r02 * q20,
                    r00 * q01 + r01 * q11 + r02 * q21,
                    r00 * q02 + r01 * q12 + r02 * q22,
                )
                r10, r11, r12 = (
                    r10 * q00 + r11 * q10 + r12 * q20,
                    r10 * q01 + r11 * q11 + r12 * q21,
                    r10 * q02 + r11 * q12 + r12 * q22,
                )
                r20, r21, r22 = (
                    r20 * q00 + r21 * q10 + r22 * q20,
                    r20 * q01 + r21 * q11 + r22 * q21,
                    r20 * q02 + r21 * q12 + r22 * q22,
                )
        else:
            motion[k, 0] = 0.0
            motion[k, 1] = 0.0
            motion[k, 2] = 0.0
            motion[k, 3] = s * wx
            motion[k, 4] = s * wy
            motion[k, 5] = s * wz
            o0 += wx * value
            o1 += wy * value
            o2 += wz * value
        org[k, 0], org[k, 1], org[k, 2] = o0, o1, o2
        rot[k, 0, 0], rot[k, 0, 1], rot[k, 0, 2] = r00, r01, r02
        rot[k, 1, 0], rot[k, 1, 1], rot[k, 1, 2] = r10, r11, r12
        rot[k, 2, 0], rot[k, 2, 1], rot[k, 2, 2] = r20, r21, r22
        m = node_mass[k]
        mass[k] = m
        if m == 0.0:
            for a in range(3):
                first[k, a] = 0.0
                for b in range(3):
                    inertia[k, a, b] = 0.0
            continue
        l0, l1, l2 = node_com[k, 0], node_com[k, 1], node_com[k, 2]
        c0 = o0 + r00 * l0 + r01 * l1 + r02 * l2
        c1 = o1 + r10 * l0 + r11 * l1 + r12 * l2
        c2 = o2 + r20 * l0 + r21 * l1 + r22 * l2
        first[k, 0] = m * c0
        first[k, 1] = m * c1
        first[k, 2] = m * c2
        # u = R I (I the inertia about the centre of mass, node axes), then R I R^T + m(c²1 - cc^T)
        j = node_inertia[k]
        u00 = r00 * j[0, 0] + r01 * j[1, 0] + r02 * j[2, 0]
        u01 = r00 * j[0, 1] + r01 * j[1, 1] + r02 * j[2, 1]
        u02 = r00 * j[0, 2] + r01 * j[1, 2] + r02 * j[2, 2]
        u10 = r10 * j[0, 0] + r11 * j[1, 0] + r12 * j[2, 0]
        u11 = r10 * j[0, 1] + r11 * j[1, 1] + r12 * j[2, 1]
        u12 = r10 * j[0, 2] + r11 * j[1, 2] + r12 * j[2, 2]
        u20 = r20 * j[0, 0] + r21 * j[1, 0] + r22 * j[2, 0]
        u21 = r20 * j[0, 1] + r21 * j[1, 1] + r22 * j[2, 1]
        u22 = r20 * j[0, 2] + r21 * j[1, 2] + r22 * j[2, 2]
        mc0, mc1, mc2 = m * c0, m * c1, m * c2
        i00 = u00 * r00 + u01 * r01 + u02 * r02 + (mc1 * c1 + mc2 * c2)
        i11 = u10 * r10 + u11 * r11 + u12 * r12 + (mc0 * c0 + mc2 * c2)
        i22 = u20 * r20 + u21 * r21 + u22 * r22 + (mc0 * c0 + mc1 * c1)
        i01 = u00 * r10 + u01 * r11 + u02 * r12 - mc0 * c1
        i02 = u00 * r20 + u01 * r21 + u02 * r22 - mc0 * c2
        i12 = u10 * r20 + u11 * r21 + u12 * r22 - mc1 * c2
        inertia[k, 0, 0], inertia[k, 0, 1], inertia[k, 0, 2] = i00, i01, i02
        inertia[k, 1, 0], inertia[k, 1, 1], inertia[k, 1, 2] = i01, i11, i12
        inertia[k, 2, 0], inertia[k, 2, 1], inertia[k, 2, 2] = i02, i12, i22


@numba.njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _crm(v, x, out):
    """out = v ×_motion x for spatial motion vectors (6,)."""
    out[0] = v[1] * x[2] - v[2] * x[1]
    out[1] = v[2] * x[0] - v[0] * x[2]
    out[2] = v[0] * x[1] - v[1] * x[0]
    out[3] = v[1] * x[5] - v[2] * x[4] + v[4] * x[2] - v[5] * x[1]
    out[4] = v[2] * x[3] - v[0] * x[5] + v[5] * x[0] - v[3] * x[2]
    out[5] = v[0] * x[4] - v[1] * x[3] + v[3] * x[1] - v[4] * x[0]


@numba.njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _crf_add(v, f, out):
    """out += v ×_force f for a spatial motion v and force f (6,)."""
    out[0] += v[1] * f[2] - v[2] * f[1] + v[4] * f[5] - v[5] * f[4]
    out[1] += v[2] * f[0] - v[0] * f[2] + v[5] * f[3] - v[3] * f[5]
    out[2] += v[0] * f[1] - v[1] * f[0] + v[3] * f[4] - v[4] * f[3]
    out[3] += v[1] * f[5] - v[2] * f[4]
    out[4] += v[2] * f[3] - v[0] * f[5]
    out[5] += v[0] * f[4] - v[1] * f[3]


@numba.njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _inertia_mul(m, h, io, x, out):
    """out = I x: the momentum of a body (m, h, I_O) moving with spatial velocity x."""
    w0, w1, w2, u0, u1, u2 = x[0], x[1], x[2], x[3], x[4], x[5]
    out[0] = io[0, 0] * w0 + io[0, 1] * w1 + io[0, 2] * w2 + h[1] * u2 - h[2] * u1
    out[1] = io[1, 0] * w0 + io[1, 1] * w1 + io[1, 2] * w2 + h[2] * u0 - h[0] * u2
    out[2] = io[2, 0] * w0 + io[2, 1] * w1 + io[2, 2] * w2 + h[0] * u1 - h[1] * u0
    out[3] = m * u0 + w1 * h[2] - w2 * h[1]
    out[4] = m * u1 + w2 * h[0] - w0 * h[2]
    out[5] = m * u2 + w0 * h[1] - w1 * h[0]


@numba.njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
def _dot6(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5]


@numba.njit(cache=True, fastmath={"contract"}, error_model="numpy")
def _rnea_one(
    pd, pdd, gravity, node_parent, params, motion, mass, first, inertia, vel, acc, force, tmp,
    tmp2, tau,
):  # fmt: skip
    """One RNEA pass over the nodes (frames already computed); writes vel, acc, force, tau."""
    n_nodes = node_parent.shape[0]
    for k in range(n_nodes):
        par = node_parent[k]
        qd = pd[params[k]]
        qdd = pdd[params[k]]
        s = motion[k]
        x0, x1, x2, x3, x4, x5 = s[0] * qd, s[1] * qd, s[2] * qd, s[3] * qd, s[4] * qd, s[5] * qd
        if par < 0:
            v0, v1, v2, v3, v4, v5 = x0, x1, x2, x3, x4, x5
            a0, a1, a2 = s[0] * qdd, s[1] * qdd, s[2] * qdd
            a3 = s[3] * qdd - gravity[0]
            a4 = s[4] * qdd - gravity[1]
            a5 = s[5] * qdd - gravity[2]
        else:
            w = vel[par]
            v0, v1, v2 = w[0] + x0, w[1] + x1, w[2] + x2
            v3, v4, v5 = w[3] + x3, w[4] + x4, w[5] + x5
            u = acc[par]
            a0, a1, a2 = u[0] + s[0] * qdd, u[1] + s[1] * qdd, u[2] + s[2] * qdd
            a3, a4, a5 = u[3] + s[3] * qdd, u[4] + s[4] * qdd, u[5] + s[5] * qdd
        # a += v x (S qd)
        a0 += v1 * x2 - v2 * x1
        a1 += v2 * x0 - v0 * x2
        a2 += v0 * x1 - v1 * x0
        a3 += v1 * x5 - v2 * x4 + v4 * x2 - v5 * x1
        a4 += v2 * x3 - v0 * x5 + v5 * x0 - v3 * x2
        a5 += v0 * x4 - v1 * x3 + v3 * x1 - v4 * x0
        vel[k, 0], vel[k, 1], vel[k, 2], vel[k, 3], vel[k, 4], vel[k, 5] = v0, v1, v2, v3, v4, v5
        acc[k, 0], acc[k, 1], acc[k, 2], acc[k, 3], acc[k, 4], acc[k, 5] = a0, a1, a2, a3, a4, a5
        m = mass[k]
        if m == 0.0:
            for a in range(6):
                force[k, a] = 0.0
            continue
        h0, h1, h2 = first[k, 0], first[k, 1], first[k, 2]
        i = inertia[k]
        i00, i01, i02, i11, i12, i22 = i[0, 0], i[0, 1], i[0, 2], i[1, 1], i[1, 2], i[2, 2]
        # f = I a + v x* (I v), I = (m, h, I_O)
        f0 = i00 * a0 + i01 * a1 + i02 * a2 + h1 * a5 - h2 * a4
        f1 = i01 * a0 + i11 * a1 + i12 * a2 + h2 * a3 - h0 * a5
        f2 = i02 * a0 + i12 * a1 + i22 * a2 + h0 * a4 - h1 * a3
        f3 = m * a3 + a1 * h2 - a2 * h1
        f4 = m * a4 + a2 * h0 - a0 * h2
        f5 = m * a5 + a0 * h1 - a1 * h0
        y0 = i00 * v0 + i01 * v1 + i02 * v2 + h1 * v5 - h2 * v4
        y1 = i01 * v0 + i11 * v1 + i12 * v2 + h2 * v3 - h0 * v5
        y2 = i02 * v0 + i12 * v1 + i22 * v2 + h0 * v4 - h1 * v3
        y3 = m * v3 + v1 * h2 - v2 * h1
        y4 = m * v4 + v2 * h0 - v0 * h2
        y5 = m * v5 + v0 * h1 - v1 * h0
        force[k, 0] = f0 + v1 * y2 - v2 * y1 + v4 * y5 - v5 * y4
        force[k, 1] = f1 + v2 * y0 - v0 * y2 + v5 * y3 - v3 * y5
        force[k, 2] = f2 + v0 * y1 - v1 * y0 + v3 * y4 - v4 * y3
        force[k, 3] = f3 + v1 * y5 - v2 * y4
        force[k, 4] = f4 + v2 * y3 - v0 * y5
        force[k, 5] = f5 + v0 * y4 - v1 * y3
    for i in range(tau.shape[0]):
        tau[i] = 0.0
    for k in range(n_nodes - 1, -1, -1):
        tau[params[k]] += _dot6(motion[k], force[k])
        par = node_parent[k]
        if par >= 0:
            for a in range(6):
                force[par, a] += force[k, a]


@numba.njit(cache=True, fastmath={"contract"}, error_model="numpy")
def rnea_kernel(
    p, pd, pdd, gravity, parents, offsets, prim_start, kinds, axes, params, scales, biases,
    node_parent, attach, body_mass, body_com, body_inertia,
    pre_rot, pre_org, turned, node_mass, node_com, node_inertia, tau,
):  # fmt: skip
    """τ (N, P) = RNEA(p, ṗ, p̈) for a batch of N states; gravity (N, 3)."""
    n_nodes = node_parent.shape[0]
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


@numba.njit(cache=True, fastmath={"contract"}, error_model="numpy")
def _crba_one(node_parent, params, motion, mass, first, inertia, col, out):
    """M (P, P) by the composite-rigid-body algorithm; mass/first/inertia become composite."""
    n_nodes = node_parent.shape[0]
    for a in range(out.shape[0]):
        for b in range(out.shape[1]):
            out[a, b] = 0.0
    for k in range(n_nodes - 1, -1, -1):  # every node below k is done: k's composite is
        _inertia_mul(mass[k], first[k], inertia[k], motion[k], col)
        par = node_parent[k]
        if par >= 0:
            mass[par] += mass[k]
            for a in range(3):
                first[par, a] += first[k, a]
                for b in range(3):
                    inertia[par, a, b] += inertia[k, a, b]
        c0, c1, c2, c3, c4, c5 = col[0], col[1], col[2], col[3], col[4], col[5]
        pk = params[k]
        node = k
        while node >= 0:  # S_node · (I_k S_k) for k and each of its ancestors
            s = motion[node]
            value = s[0] * c0 + s[1] * c1 + s[2] * c2 + s[3] * c3 + s[4] * c4 + s[5] * c5
            pl = params[node]
            out[pk, pl] += value
            if node != k:
                out[pl, pk] += value
            node = node_parent[node]


@numba.njit(cache=True, fastmath={"contract"}, error_model="numpy")
def crba_kernel(
    p, parents, offsets, prim_start, kinds, axes, params, scales, biases, node_parent, attach,
    body_mass, body_com, body_inertia,
    pre_rot, pre_org, turned, node_mass, node_com, node_inertia, out,
):  # fmt: skip
    """M (N, P, P), the joint-space mass matrix, for a batch of N poses."""
    n_nodes = node_parent.shape[0]
    rot = np.empty((n_nodes, 3, 3))
    org = np.empty((n_nodes, 3))
    motion = np.empty((n_nodes, 6))
    mass = np.empty(n_nodes)
    first = np.empty((n_nodes, 3))
    inertia = np.empty((n_nodes, 3, 3))
    col = np.empty(6)
    for n in range(p.shape[0]):
        _frames(
            p[n], parents, offsets, prim_start, kinds, axes, params, scales, biases,
            node_parent, pre_rot, pre_org, turned, node_mass, node_com, node_inertia,
            rot, org, motion, mass, first, inertia,
        )  # fmt: skip
        _crba_one(node_parent, params, motion, mass, first, inertia, col, out[n])


@numba.njit(cache=True, fastmath={"contract"}, error_model="numpy")
def aba_kernel(
    p, pd, tau, gravity, parents, offsets, prim_start, kinds, axes, params, scales, biases,
    node_parent, attach, body_mass, body_com, body_inertia,
    pre_rot, pre_org, turned, node_mass, node_com, node_inertia, pdd,
):  # fmt: skip
    """p̈ (N, P) by the articulated-body algorithm (one node per parameter)."""
    n_nodes = node_parent.shape[0]
    rot = np.empty((n_nodes, 3, 3))
    org = np.empty((n_nodes, 3))
    motion = np.empty((n_nodes, 6))
    mass = np.empty(n_nodes)
    first = np.empty((n_nodes, 3))
    inertia = np.empty((n_nodes, 3, 3))
    vel = np.empty((n_nodes, 6))
    bias = np.empty((n_nodes, 6))  # c_k = v_k x S_k qd
    art = np.empty((n_nodes, 6, 6))  # articulated inertia
    art_force = np.empty((n_nodes, 6))
    u_vec = np.empty((n_nodes, 6))
    d_inv = np.empty(n_nodes)
    u_scalar = np.empty(n_nodes)
    node_acc = np.empty((n_nodes, 6))
    tmp = np.empty(6)
    ia = np.empty((6, 6))
    for n in range(p.shape[0]):
        _frames(
            p[n], parents, offsets, prim_start, kinds, axes, params, scales, biases,
            node_parent, pre_rot, pre_org, turned, node_mass, node_com, node_inertia,
            rot, org, motion, mass, first, inertia,
        )  # fmt: skip
        for k in range(n_nodes):
            par = node_parent[k]
            qd = pd[n, params[k]]
            for a in range(6):
                tmp[a] = motion[k, a] * qd
                vel[k, a] = tmp[a] if par < 0 else vel[par, a] + tmp[a]
            _crm(vel[k], tmp, bias[k])
            # the body's spatial inertia as a 6x6 matrix, and its bias force v x* I v
            m = mass[k]
            h = first[k]
            for a in range(3):
                for b in range(3):
                    art[k, a, b] = inertia[k, a, b]
                    art[k, 3 + a, 3 + b] = m if a == b else 0.0
            art[k, 0, 3], art[k, 0, 4], art[k, 0, 5] = 0.0, -h[2], h[1]
            art[k, 1, 3], art[k, 1, 4], art[k, 1, 5] = h[2], 0.0, -h[0]
            art[k, 2, 3], art[k, 2, 4], art[k, 2, 5] = -h[1], h[0], 0.0
            for a in range(3):
                for b in range(3):
                    art[k, 3 + a, b] = art[k, b, 3 + a]
            _inertia_mul(m, h, inertia[k], vel[k], tmp)
            for a in range(6):
                art_force[k, a] = 0.0
            _crf_add(vel[k], tmp, art_force[k])
        for k in range(n_nodes - 1, -1, -1):
            s = motion[k]
            for a in range(6):
                acc_a = 0.0
                for b in range(6):
                    acc_a += art[k, a, b] * s[b]
                u_vec[k, a] = acc_a
            d_inv[k] = 1.0 / _dot6(s, u_vec[k])
            u_scalar[k] = tau[n, params[k]] - _dot6(s, art_force[k])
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
            qdd = (u_scalar[k] - _dot6(u_vec[k], node_acc[k])) * d_inv[k]
            pdd[n, params[k]] = qdd
            for a in range(6):
                node_acc[k, a] += motion[k, a] * qdd


@numba.njit(cache=True, fastmath={"contract"}, error_model="numpy")
def momentum_kernel(
    p, parents, offsets, prim_start, kinds, axes, params, scales, biases, node_parent, attach,
    body_mass, body_com, body_inertia,
    pre_rot, pre_org, turned, node_mass, node_com, node_inertia, out_matrix, out_first,
):  # fmt: skip
    """The momentum matrix about the world origin, (N, 6, P): rows 0-2 the linear momentum,
    rows 3-5 the angular momentum about the origin, per unit ṗ; and Σ m c over the moving
    bodies (N, 3)."""
    n_nodes = node_parent.shape[0]
    rot = np.empty((n_nodes, 3, 3))
    org = np.empty((n_nodes, 3))
    motion = np.empty((n_nodes, 6))
    mass = np.empty(n_nodes)
    first = np.empty((n_nodes, 3))
    inertia = np.empty((n_nodes, 3, 3))
    col = np.empty(6)
    for n in range(p.shape[0]):
        _frames(
            p[n], parents, offsets, prim_start, kinds, axes, params, scales, biases,
            node_parent, pre_rot, pre_org, turned, node_mass, node_com, node_inertia,
            rot, org, motion, mass, first, inertia,
        )  # fmt: skip
        for a in range(3):
            out_first[n, a] = 0.0
        for k in range(n_nodes):
            for a in range(3):
                out_first[n, a] += first[k, a]
        for a in range(6):
            for b in range(out_matrix.shape[2]):
                out_matrix[n, a, b] = 0.0
        for k in range(n_nodes - 1, -1, -1):
            par = node_parent[k]
            if par >= 0:
                mass[par] += mass[k]
                for a in range(3):
                    first[par, a] += first[k, a]
                    for b in range(3):
                        inertia[par, a, b] += inertia[k, a, b]
            _inertia_mul(mass[k], first[k], inertia[k], motion[k], col)
            i = params[k]
            for a in range(3):
                out_matrix[n, a, i] += col[3 + a]
                out_matrix[n, 3 + a, i] += col[a]


@numba.njit(cache=True, fastmath={"contract"}, error_model="numpy")
def lagrangian_gradient_kernel(
    p, pd, gravity, parents, offsets, prim_start, kinds, axes, params, scales, biases,
    node_parent, attach, body_mass, body_com, body_inertia,
    pre_rot, pre_org, turned, node_mass, node_com, node_inertia, out,
):  # fmt: skip
    """∂L/∂p (N, P) at fixed ṗ, for L = T - V: the kinetic part ∂T/∂p_i is
    Σ_k (v_parent(k) × S_k) · H_k over the primitives k of p_i (H_k the spatial momentum of
    the subtree below node k: moving p_i carries that subtree rigidly along S_k); the
    potential part is the gravity torque, subtracted."""
    n_nodes = node_parent.shape[0]
    rot = np.empty((n_nodes, 3, 3))
    org = np.empty((n_nodes, 3))
    motion = np.empty((n_nodes, 6))
    mass = np.empty(n_nodes)
    first = np.empty((n_nodes, 3))
    inertia = np.empty((n_nodes, 3, 3))
    vel = np.empty((n_nodes, 6))
    momentum = np.empty((n_nodes, 6))
    weight = np.empty((n_nodes, 6))
    base = np.zeros(6)
    tmp = np.empty(6)
    zero = np.zeros(6)
    for n in range(p.shape[0]):
        _frames(
            p[n], parents, offsets, prim_start, kinds, axes, params, scales, biases,
            node_parent, pre_rot, pre_org, turned, node_mass, node_com, node_inertia,
            rot, org, motion, mass, first, inertia,
        )  # fmt: skip
        base[3], base[4], base[5] = -gravity[n, 0], -gravity[n, 1], -gravity[n, 2]
        for k in range(n_nodes):
            par = node_parent[k]
            qd = pd[n, params[k]]
            for a in range(6):
                vel[k, a] = (vel[par, a] if par >= 0 else 0.0) + motion[k, a] * qd
            _inertia_mul(mass[k], first[k], inertia[k], vel[k], momentum[k])
            _inertia_mul(mass[k], first[k], inertia[k], base, weight[k])
        for i in range(out.shape[1]):
            out[n, i] = 0.0
        for k in range(n_nodes - 1, -1, -1):
            par = node_parent[k]
            _crm(vel[par] if par >= 0 else zero, motion[k], tmp)
            out[n, params[k]] += _dot6(tmp, momentum[k]) - _dot6(motion[k], weight[k])
            if par >= 0:
                for a in range(6):
                    momentum[par, a] += momentum[k, a]
                    weight[par, a] += weight[k, a]
