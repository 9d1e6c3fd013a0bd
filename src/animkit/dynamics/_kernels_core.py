"""What every compiled dynamics kernel shares: the workspace, the forward pass over the
nodes (world frames, motion subspaces and bodies), the RNEA sweep, composite inertias and
the spatial algebra, written once as inlined numba functions.

Every primitive of :class:`~animkit.skeleton.KinematicTables` is a one-degree-of-freedom
virtual joint ("node" k; an exp-map ball is three, on the columns of the exp map's
Jacobian, see :mod:`._kernels_ball`); the frames between a joint's primitives are
massless, and joint j's body hangs on the node of its last primitive (or, for a joint
without primitives, on its nearest ancestor's: ``attach[j]``, -1 for the world). Node
k's parent node is ``node_parent[k]`` (-1 for the world), always ``< k``.

Everything is expressed in the world frame (Featherstone's world-coordinate forms): a
spatial motion vector is 6 numbers (angular ω, then the linear velocity of the body point at
the world origin), a spatial force is (moment about the origin, force). In these coordinates
velocities and composite inertias of a tree are plain sums, with no transforms between
bodies. A body's spatial inertia is kept as mass m, first moment h = m c (c the world
centre of mass) and the 3x3 rotational inertia about the origin I_O.

Node k's motion subspace S_k (6,) is per unit of its parameter ``p[params[k]]`` (the scale
of a mimic or negated axis folded in), so a node's velocity is v_parent + S_k ṗ[params[k]]
and τ_p = Σ_{k: params[k] = p} S_k · F_k.

Kernels take a batch (N, P), the :class:`~animkit.dynamics._model.Model` as one argument,
and write into caller-owned outputs; gravity is (N, 3), the acceleration of free fall.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from animkit.dynamics import _kernels_ball as ball
from animkit.dynamics._model import BALL
from animkit.skeleton.primitives import axis_angle, exp_coefficients, skew_series
from animkit.skeleton.tables import ROT, ROTX, ROTY, ROTZ, TX, TY, TZ
from animkit.typing import FloatArray

_R0, _R1, _R2, _R3 = ROT, ROTX, ROTY, ROTZ
_T1, _T2, _T3 = TX, TY, TZ
_B0, _B2 = BALL, BALL + 2


class Workspace(NamedTuple):
    """Per-node arrays of one state, allocated once per batch (K = number of nodes)."""

    rot: FloatArray  # (K, 3, 3) node_to_world rotation after the node's primitive
    org: FloatArray  # (K, 3) node_to_world origin
    motion: FloatArray  # (K, 6) S_k
    mass: FloatArray  # (K,) the node's body (composite after composite_inertias)
    first: FloatArray  # (K, 3) m c
    inertia: FloatArray  # (K, 3, 3) I_O
    vel: FloatArray  # (K, 6) spatial velocities
    acc: FloatArray  # (K, 6) spatial accelerations (gravity folded in at the roots)
    force: FloatArray  # (K, 6) body forces; the subtree's after the RNEA's backward sweep
    cos: FloatArray  # (K,) cosine and sine of each node's primitive value
    sin: FloatArray


jit = numba.njit(cache=True, fastmath={"contract"}, error_model="numpy")
"""The kernels' compile options (cached, contracted multiply-adds, numpy error model)."""
inline = numba.njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")
"""The same for the pieces that the kernels inline."""


@inline
def workspace(n_nodes):
    return Workspace(
        np.empty((n_nodes, 3, 3)),
        np.empty((n_nodes, 3)),
        np.empty((n_nodes, 6)),
        np.empty(n_nodes),
        np.empty((n_nodes, 3)),
        np.empty((n_nodes, 3, 3)),
        np.empty((n_nodes, 6)),
        np.empty((n_nodes, 6)),
        np.empty((n_nodes, 6)),
        np.empty(n_nodes),
        np.empty(n_nodes),
    )


# π/2 as two 33-bit parts and a remainder: k·HI and k·MID are exact for |k| < 2^20, so the
# reduced argument is good to the last bit for |x| below _TRIG_LIMIT (libm beyond it).
_HALF_PI_HI = 1.5707963267341256
_HALF_PI_MID = 6.077100506303966e-11
_HALF_PI_LO = 2.0222662487959506e-21
_TWO_OVER_PI = 0.6366197723675814
_TRIG_LIMIT = 1.0e5


@inline
def sincos(x):
    """(cos x, sin x) for |x| < _TRIG_LIMIT without branches (so that a loop over nodes
    vectorizes): x = k π/2 + r, |r| <= π/4, Taylor series to r^17 (truncation below 1e-19),
    then the quadrant k mod 4 picks and signs the pair."""
    k = math.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - k * _HALF_PI_HI) - k * _HALF_PI_MID) - k * _HALF_PI_LO
    z = r * r
    sr = r + r * z * (
        -1.0 / 6 + z * (1.0 / 120 + z * (-1.0 / 5040 + z * (1.0 / 362880 + z * (
            -1.0 / 39916800 + z * (1.0 / 6227020800 + z * (-1.0 / 1307674368000
            + z * (1.0 / 355687428096000)))))))
    )  # fmt: skip
    cr = 1.0 + z * (
        -0.5 + z * (1.0 / 24 + z * (-1.0 / 720 + z * (1.0 / 40320 + z * (
            -1.0 / 3628800 + z * (1.0 / 479001600 + z * (-1.0 / 87178291200
            + z * (1.0 / 20922789888000)))))))
    )  # fmt: skip
    q = np.int64(k) & 3
    odd = (q & 1) == 1
    sin_abs = cr if odd else sr
    cos_abs = sr if odd else cr
    sin_sign = 1.0 - 2.0 * ((q >> 1) & 1)
    cos_sign = 1.0 - 2.0 * (((q + 1) >> 1) & 1)
    return cos_sign * cos_abs, sin_sign * sin_abs


@inline
def _load3(m):
    return (m[0, 0], m[0, 1], m[0, 2], m[1, 0], m[1, 1], m[1, 2], m[2, 0], m[2, 1], m[2, 2])


@inline
def _mul3(a, b):
    """The product of two row-major 3x3 matrices given as nine scalars."""
    return (
        a[0] * b[0] + a[1] * b[3] + a[2] * b[6],
        a[0] * b[1] + a[1] * b[4] + a[2] * b[7],
        a[0] * b[2] + a[1] * b[5] + a[2] * b[8],
        a[3] * b[0] + a[4] * b[3] + a[5] * b[6],
        a[3] * b[1] + a[4] * b[4] + a[5] * b[7],
        a[3] * b[2] + a[4] * b[5] + a[5] * b[8],
        a[6] * b[0] + a[7] * b[3] + a[8] * b[6],
        a[6] * b[1] + a[7] * b[4] + a[8] * b[7],
        a[6] * b[2] + a[7] * b[5] + a[8] * b[8],
    )


@inline
def _turn(r, kind, ax, ay, az, c, s):
    """r (nine scalars) times the rotation of a primitive of ``kind`` by the angle whose
    cosine and sine are c, s."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    if kind == _R1:  # about x: columns 1 and 2 turn
        return (
            r00, c * r01 + s * r02, c * r02 - s * r01,
            r10, c * r11 + s * r12, c * r12 - s * r11,
            r20, c * r21 + s * r22, c * r22 - s * r21,
        )  # fmt: skip
    if kind == _R2:
        return (
            c * r00 - s * r02, r01, s * r00 + c * r02,
            c * r10 - s * r12, r11, s * r10 + c * r12,
            c * r20 - s * r22, r21, s * r20 + c * r22,
        )  # fmt: skip
    if kind == _R3:
        return (
            c * r00 + s * r01, c * r01 - s * r00, r02,
            c * r10 + s * r11, c * r11 - s * r10, r12,
            c * r20 + s * r21, c * r21 - s * r20, r22,
        )  # fmt: skip
    return _mul3(r, axis_angle(ax, ay, az, c, s))


@inline
def _store_body(k, m, com, j, r, o, mass, first, inertia):
    """Node k's body (mass m, centre ``com`` and inertia ``j`` about it, node axes) in world
    coordinates: m, m c and I_O = R J Rᵀ + m (c² 1 - c cᵀ)."""
    mass[k] = m
    if m == 0.0:
        first[k, :] = 0.0
        inertia[k, :, :] = 0.0
        return
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    l0, l1, l2 = com[0], com[1], com[2]
    c0 = o[0] + r00 * l0 + r01 * l1 + r02 * l2
    c1 = o[1] + r10 * l0 + r11 * l1 + r12 * l2
    c2 = o[2] + r20 * l0 + r21 * l1 + r22 * l2
    first[k, 0], first[k, 1], first[k, 2] = m * c0, m * c1, m * c2
    u00, u01, u02, u10, u11, u12, u20, u21, u22 = _mul3(r, _load3(j))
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


@inline
def _ball_node(p, k, sub, param, r, o0, o1, o2, motion):
    """Node k, column ``sub`` of an exp-map ball (see :mod:`._kernels_ball`): its motion
    subspace R e_sub at the origin o (R = r, the frame before the joint), and the frame
    after it (turned by exp([r]x) at the last column)."""
    first = param - sub
    rx, ry, rz = p[first], p[first + 1], p[first + 2]
    sa, b1, b2 = exp_coefficients(rx * rx + ry * ry + rz * rz)
    jl = skew_series(rx, ry, rz, b1, b2)
    cx, cy, cz = jl[sub], jl[3 + sub], jl[6 + sub]
    wx = r[0] * cx + r[1] * cy + r[2] * cz
    wy = r[3] * cx + r[4] * cy + r[5] * cz
    wz = r[6] * cx + r[7] * cy + r[8] * cz
    motion[k, 0], motion[k, 1], motion[k, 2] = wx, wy, wz
    motion[k, 3] = o1 * wz - o2 * wy
    motion[k, 4] = o2 * wx - o0 * wz
    motion[k, 5] = o0 * wy - o1 * wx
    if sub == 2:
        return _mul3(r, skew_series(rx, ry, rz, sa, b1))
    return r


@inline
def to_world(k, ws, x):
    """The spatial motion (R x, o × R x) of a rotation rate x (3-vector) in node k's frame
    (R, o: its rotation and origin)."""
    rot, org = ws.rot[k], ws.org[k]
    w0 = rot[0, 0] * x[0] + rot[0, 1] * x[1] + rot[0, 2] * x[2]
    w1 = rot[1, 0] * x[0] + rot[1, 1] * x[1] + rot[1, 2] * x[2]
    w2 = rot[2, 0] * x[0] + rot[2, 1] * x[1] + rot[2, 2] * x[2]
    o0, o1, o2 = org[0], org[1], org[2]
    return w0, w1, w2, o1 * w2 - o2 * w1, o2 * w0 - o0 * w2, o0 * w1 - o1 * w0


@inline
def ball_rates(p, pd, k, params, kinds):
    """The rotation vector and its rates (3-vectors) of the ball whose node k is."""
    first = params[k] - (kinds[k] - _B0)
    r = (p[first], p[first + 1], p[first + 2])
    return r, (pd[first], pd[first + 1], pd[first + 2])


@inline
def ball_extra(p, pd, k, model, ws):
    """The acceleration that the last node k of a ball adds (see :mod:`._kernels_ball`),
    six scalars in world coordinates."""
    r, rd = ball_rates(p, pd, k, model.params, model.kinds)
    return to_world(k - 2, ws, ball.bias(r, rd))


@inline
def frames(p, model, ws):
    """World frames, motion subspaces and bodies of every node at parameters p (P,).

    Node k's frame before its primitive is its parent node's frame (the world's for a root
    node) moved by the fixed ``pre_rot[k]``, ``pre_org[k]`` (``turned[k]`` false when that
    rotation is the identity); the bodies that hang on it are merged once per model
    (:func:`animkit.dynamics._model.node_tables`). Writes ws.rot, org, motion, mass, first,
    inertia, and ws.cos, ws.sin of the node values.
    """
    rot, org, motion = ws.rot, ws.org, ws.motion
    node_parent, pre_rot, pre_org = model.node_parent, model.pre_rot, model.pre_org
    params, scales, biases, cos, sin = model.params, model.scales, model.biases, ws.cos, ws.sin
    for k in range(params.shape[0]):  # no dependencies: the loop vectorizes
        cos[k], sin[k] = sincos(scales[k] * p[params[k]] + biases[k])
    for k in range(node_parent.shape[0]):
        par = node_parent[k]
        t0, t1, t2 = pre_org[k, 0], pre_org[k, 1], pre_org[k, 2]
        if par < 0:
            o0, o1, o2 = t0, t1, t2
            r = _load3(pre_rot[k])
        else:
            a = _load3(rot[par])
            o0 = org[par, 0] + a[0] * t0 + a[1] * t1 + a[2] * t2
            o1 = org[par, 1] + a[3] * t0 + a[4] * t1 + a[5] * t2
            o2 = org[par, 2] + a[6] * t0 + a[7] * t1 + a[8] * t2
            r = _mul3(a, _load3(pre_rot[k])) if model.turned[k] else a
        s = model.scales[k]
        value = s * p[model.params[k]] + model.biases[k]
        kind = model.kinds[k]
        ax, ay, az = model.axes[k, 0], model.axes[k, 1], model.axes[k, 2]
        if kind >= _B0:
            r = _ball_node(p, k, kind - _B0, model.params[k], r, o0, o1, o2, motion)
        elif kind in (_R1, _T1):  # the axis is the frame's x column
            wx, wy, wz = r[0], r[3], r[6]
        elif kind in (_R2, _T2):
            wx, wy, wz = r[1], r[4], r[7]
        elif kind in (_R3, _T3):
            wx, wy, wz = r[2], r[5], r[8]
        else:
            wx = r[0] * ax + r[1] * ay + r[2] * az
            wy = r[3] * ax + r[4] * ay + r[5] * az
            wz = r[6] * ax + r[7] * ay + r[8] * az
        if kind >= _B0:
            pass
        elif kind in (_R0, _R1, _R2, _R3):
            motion[k, 0], motion[k, 1], motion[k, 2] = s * wx, s * wy, s * wz
            motion[k, 3] = s * (o1 * wz - o2 * wy)
            motion[k, 4] = s * (o2 * wx - o0 * wz)
            motion[k, 5] = s * (o0 * wy - o1 * wx)
            if abs(value) < _TRIG_LIMIT:
                r = _turn(r, kind, ax, ay, az, ws.cos[k], ws.sin[k])
            else:
                r = _turn(r, kind, ax, ay, az, math.cos(value), math.sin(value))
        else:
            motion[k, 0], motion[k, 1], motion[k, 2] = 0.0, 0.0, 0.0
            motion[k, 3], motion[k, 4], motion[k, 5] = s * wx, s * wy, s * wz
            o0 += wx * value
            o1 += wy * value
            o2 += wz * value
        org[k, 0], org[k, 1], org[k, 2] = o0, o1, o2
        rot[k, 0, 0], rot[k, 0, 1], rot[k, 0, 2] = r[0], r[1], r[2]
        rot[k, 1, 0], rot[k, 1, 1], rot[k, 1, 2] = r[3], r[4], r[5]
        rot[k, 2, 0], rot[k, 2, 1], rot[k, 2, 2] = r[6], r[7], r[8]
        _store_body(
            k, model.node_mass[k], model.node_com[k], model.node_inertia[k], r, org[k],
            ws.mass, ws.first, ws.inertia,
        )  # fmt: skip


@inline
def crm(v, x, out):
    """out = v ×_motion x for spatial motion vectors (6,)."""
    out[0] = v[1] * x[2] - v[2] * x[1]
    out[1] = v[2] * x[0] - v[0] * x[2]
    out[2] = v[0] * x[1] - v[1] * x[0]
    out[3] = v[1] * x[5] - v[2] * x[4] + v[4] * x[2] - v[5] * x[1]
    out[4] = v[2] * x[3] - v[0] * x[5] + v[5] * x[0] - v[3] * x[2]
    out[5] = v[0] * x[4] - v[1] * x[3] + v[3] * x[1] - v[4] * x[0]


@inline
def crf_add(v, f, out):
    """out += v ×_force f for a spatial motion v and force f (6,)."""
    out[0] += v[1] * f[2] - v[2] * f[1] + v[4] * f[5] - v[5] * f[4]
    out[1] += v[2] * f[0] - v[0] * f[2] + v[5] * f[3] - v[3] * f[5]
    out[2] += v[0] * f[1] - v[1] * f[0] + v[3] * f[4] - v[4] * f[3]
    out[3] += v[1] * f[5] - v[2] * f[4]
    out[4] += v[2] * f[3] - v[0] * f[5]
    out[5] += v[0] * f[4] - v[1] * f[3]


@inline
def _inertia_times(m, h, io, w0, w1, w2, u0, u1, u2):
    """I x for a body (m, h, I_O) and x = (w, u), as six scalars."""
    return (
        io[0, 0] * w0 + io[0, 1] * w1 + io[0, 2] * w2 + h[1] * u2 - h[2] * u1,
        io[1, 0] * w0 + io[1, 1] * w1 + io[1, 2] * w2 + h[2] * u0 - h[0] * u2,
        io[2, 0] * w0 + io[2, 1] * w1 + io[2, 2] * w2 + h[0] * u1 - h[1] * u0,
        m * u0 + w1 * h[2] - w2 * h[1],
        m * u1 + w2 * h[0] - w0 * h[2],
        m * u2 + w0 * h[1] - w1 * h[0],
    )


@inline
def inertia_mul(m, h, io, x, out):
    """out = I x: the momentum of a body (m, h, I_O) moving with spatial velocity x."""
    y = _inertia_times(m, h, io, x[0], x[1], x[2], x[3], x[4], x[5])
    out[0], out[1], out[2], out[3], out[4], out[5] = y


@inline
def dot6(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5]


@inline
def velocities(pd, model, ws):
    """ws.vel: every node's spatial velocity at rates pd (P,)."""
    node_parent, params, motion, vel = model.node_parent, model.params, ws.motion, ws.vel
    for k in range(node_parent.shape[0]):
        par = node_parent[k]
        qd = pd[params[k]]
        for a in range(6):
            vel[k, a] = motion[k, a] * qd + (vel[par, a] if par >= 0 else 0.0)


@inline
def rnea_sweep(p, pd, pdd, gravity, model, ws, tau):
    """One RNEA over the nodes (frames already computed): ws.vel, acc, force (the subtree
    forces after the backward sweep) and tau (P,)."""
    node_parent, params = model.node_parent, model.params
    motion, mass, first, inertia = ws.motion, ws.mass, ws.first, ws.inertia
    vel, acc, force = ws.vel, ws.acc, ws.force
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
        if model.has_ball and model.kinds[k] == _B2:
            e0, e1, e2, e3, e4, e5 = ball_extra(p, pd, k, model, ws)
            a0, a1, a2, a3, a4, a5 = a0 + e0, a1 + e1, a2 + e2, a3 + e3, a4 + e4, a5 + e5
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
            force[k, :] = 0.0
            continue
        i, h = inertia[k], first[k]
        # f = I a + v x* (I v), I = (m, h, I_O)
        f0, f1, f2, f3, f4, f5 = _inertia_times(m, h, i, a0, a1, a2, a3, a4, a5)
        y0, y1, y2, y3, y4, y5 = _inertia_times(m, h, i, v0, v1, v2, v3, v4, v5)
        force[k, 0] = f0 + v1 * y2 - v2 * y1 + v4 * y5 - v5 * y4
        force[k, 1] = f1 + v2 * y0 - v0 * y2 + v5 * y3 - v3 * y5
        force[k, 2] = f2 + v0 * y1 - v1 * y0 + v3 * y4 - v4 * y3
        force[k, 3] = f3 + v1 * y5 - v2 * y4
        force[k, 4] = f4 + v2 * y3 - v0 * y5
        force[k, 5] = f5 + v0 * y4 - v1 * y3
    tau[:] = 0.0
    for k in range(n_nodes - 1, -1, -1):
        tau[params[k]] += dot6(motion[k], force[k])
        par = node_parent[k]
        if par >= 0:
            for a in range(6):
                force[par, a] += force[k, a]


@inline
def add_composite(k, par, ws):
    """Adds node k's (composite) body into its parent node's."""
    ws.mass[par] += ws.mass[k]
    for a in range(3):
        ws.first[par, a] += ws.first[k, a]
        for b in range(3):
            ws.inertia[par, a, b] += ws.inertia[k, a, b]
