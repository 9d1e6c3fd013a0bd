"""The exp-map ball joint in the dynamics: its left Jacobian, the Jacobian's derivatives
and the ball's velocity-product acceleration, as inlined numba functions on 3-vectors
(tuples of three floats).

A ball joint rotates its child by R = exp([r]x) (r = p[first:first + 3]); the child's
angular velocity in the frame before the joint is ω = J(r) ṙ with the left Jacobian

    J(r) x = x + A(s) r × x + B(s) r × (r × x),   s = |r|²,
    A = (1 - cos θ)/θ², B = (θ - sin θ)/θ³ (θ = |r|),

so the ball is three one-parameter nodes (kinds BALL, BALL + 1, BALL + 2) at the joint's
origin whose motion subspaces are J's columns e_a (in world coordinates); only the last
turns its frame by R. Chained as nodes, their accelerations carry Σ_{b<a} (e_b ṙ_b) ×
(e_a ṙ_a) where the joint's is J̇ ṙ = (∂J·ṙ) ṙ: the difference z = J̇ ṙ - Σ_{b<a}
(e_b ṙ_b) × (e_a ṙ_a), in the frame before the joint, is added to the last node's
acceleration (:func:`bias`). Near r = 0 the coefficients come from their series.
"""

from __future__ import annotations

import math

import numba

inline = numba.njit(cache=True, fastmath={"contract"}, error_model="numpy", inline="always")

_SERIES_BELOW = 1.0  # s = |r|² below which A, B and their derivatives come from series
_SERIES_TERMS = 16  # s^16 / 34! is below 1e-38


@inline
def coefficients(s):
    """A, B and their first and second derivatives with respect to s = |r|²."""
    if s < _SERIES_BELOW:
        a = b = da = db = dda = ddb = 0.0
        fa, fb = 0.5, 1.0 / 6.0  # 1/(2k+2)!, 1/(2k+3)!
        pk, pk1, pk2 = 1.0, 0.0, 0.0  # s^k, s^(k-1), s^(k-2)
        sign = 1.0
        for k in range(_SERIES_TERMS):
            ca, cb = sign * fa, sign * fb
            a += ca * pk
            b += cb * pk
            da += k * ca * pk1
            db += k * cb * pk1
            dda += k * (k - 1) * ca * pk2
            ddb += k * (k - 1) * cb * pk2
            fa /= (2 * k + 3) * (2 * k + 4)
            fb /= (2 * k + 4) * (2 * k + 5)
            pk2, pk1, pk = pk1, pk, pk * s
            sign = -sign
        return a, b, da, db, dda, ddb
    t = math.sqrt(s)
    c0 = math.cos(t)
    s0 = math.sin(t) / t
    a = (1.0 - c0) / s
    b = (1.0 - s0) / s
    da = (0.5 * s0 - a) / s
    db = (a - 3.0 * b) / (2.0 * s)
    ds0 = (c0 - s0) / (2.0 * s)
    dda = (0.5 * ds0 - 2.0 * da) / s
    ddb = (da - 5.0 * db) / (2.0 * s)
    return a, b, da, db, dda, ddb


@inline
def cross(x, y):
    return (x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0])


@inline
def dot(x, y):
    return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]


@inline
def comb(a, x, b, y):
    """a x + b y."""
    return (a * x[0] + b * y[0], a * x[1] + b * y[1], a * x[2] + b * y[2])


@inline
def scale(a, x):
    return (a * x[0], a * x[1], a * x[2])


@inline
def unit(i):
    return (1.0 if i == 0 else 0.0, 1.0 if i == 1 else 0.0, 1.0 if i == 2 else 0.0)


@inline
def jac(r, co, x):
    """J(r) x."""
    rx = cross(r, x)
    return comb(1.0, comb(1.0, x, co[0], rx), co[1], cross(r, rx))


@inline
def jac_d(r, co, y, x):
    """(∂J/∂r · y) x: J's derivative along y applied to x."""
    rx = cross(r, x)
    rrx = cross(r, rx)
    yx = cross(y, x)
    ry = 2.0 * dot(r, y)
    left = comb(ry * co[2], rx, ry * co[3], rrx)
    right = comb(co[0], yx, co[1], comb(1.0, cross(y, rx), 1.0, cross(r, yx)))
    return comb(1.0, left, 1.0, right)


@inline
def jac_dd(r, co, w, y, x):
    """∂/∂r (along w) of (∂J/∂r · y) x."""
    _, b, da, db, dda, ddb = co
    rx = cross(r, x)
    rrx = cross(r, rx)
    yx = cross(y, x)
    wx = cross(w, x)
    ry, rw, wy = 2.0 * dot(r, y), 2.0 * dot(r, w), 2.0 * dot(w, y)
    out = comb(wy * da, rx, wy * db, rrx)
    out = comb(1.0, out, ry * rw, comb(dda, rx, ddb, rrx))
    out = comb(1.0, out, ry, comb(da, wx, db, comb(1.0, cross(w, rx), 1.0, cross(r, wx))))
    out = comb(1.0, out, rw, comb(da, yx, db, comb(1.0, cross(y, rx), 1.0, cross(r, yx))))
    return comb(1.0, out, b, comb(1.0, cross(y, wx), 1.0, cross(w, yx)))


@inline
def _columns(r, co, rd):
    """J's columns scaled by the rates, e_a ṙ_a."""
    e0, e1, e2 = jac(r, co, unit(0)), jac(r, co, unit(1)), jac(r, co, unit(2))
    return scale(rd[0], e0), scale(rd[1], e1), scale(rd[2], e2)


@inline
def bias(r, rd):
    """z = J̇ ṙ - Σ_{b<a} (e_b ṙ_b) × (e_a ṙ_a), in the frame before the joint."""
    co = coefficients(dot(r, r))
    w0, w1, w2 = _columns(r, co, rd)
    chain = comb(1.0, cross(w0, comb(1.0, w1, 1.0, w2)), 1.0, cross(w1, w2))
    return comb(1.0, jac_d(r, co, rd, rd), -1.0, chain)


@inline
def bias_d_rate(r, rd, c):
    """∂z/∂ṙ_c."""
    co = coefficients(dot(r, r))
    ec = unit(c)
    e = (jac(r, co, unit(0)), jac(r, co, unit(1)), jac(r, co, unit(2)))
    below = (0.0, 0.0, 0.0)
    above = (0.0, 0.0, 0.0)
    for a in range(3):
        if a < c:
            below = comb(1.0, below, rd[a], e[a])
        elif a > c:
            above = comb(1.0, above, rd[a], e[a])
    chain = comb(1.0, cross(e[c], above), 1.0, cross(below, e[c]))
    u = comb(1.0, jac_d(r, co, ec, rd), 1.0, jac_d(r, co, rd, ec))
    return comb(1.0, u, -1.0, chain)


@inline
def bias_d_angle(r, rd, c):
    """∂z/∂r_c."""
    co = coefficients(dot(r, r))
    ec = unit(c)
    e = (jac(r, co, unit(0)), jac(r, co, unit(1)), jac(r, co, unit(2)))
    de = (jac_d(r, co, ec, unit(0)), jac_d(r, co, ec, unit(1)), jac_d(r, co, ec, unit(2)))
    chain = (0.0, 0.0, 0.0)
    for a in range(3):
        for b in range(a):
            term = comb(1.0, cross(de[b], e[a]), 1.0, cross(e[b], de[a]))
            chain = comb(1.0, chain, rd[a] * rd[b], term)
    return comb(1.0, jac_dd(r, co, ec, rd, rd), -1.0, chain)


@inline
def column_d(r, c, a):
    """∂e_a/∂r_c: the change of J's column a along r_c."""
    co = coefficients(dot(r, r))
    return jac_d(r, co, unit(c), unit(a))


@inline
def rate_d(r, rd, c):
    """∂(J ṙ)/∂r_c."""
    co = coefficients(dot(r, r))
    return jac_d(r, co, unit(c), rd)
