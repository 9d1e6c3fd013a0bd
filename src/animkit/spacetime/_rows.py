"""The collocation rows, compiled: Y(z), dY/dz and the Hessian blocks of omega . Y(z).

Row by row this is what :meth:`Transcription.rows_reference` computes with numpy (the
planar kinematics and Newton-Euler forces of :mod:`animkit.spacetime.model`), written as
loops over the point sets' terms. The row kernel is generic in the number type (it runs
on complex rows too, for complex-step references); the Hessian kernel gives the blocks in
closed form.

Point-set tables (one tuple per set): const (Q, 2), lin (Q, 2, P), term point (T,),
term selector (T, P), term angle offset (T,), term vector a (T, 2) and E a (T, 2).
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = [
    "gauss_newton_kernel",
    "hessian_kernel",
    "point_tables",
    "rows_kernel",
    "rows_numpy",
    "values_kernel",
]

Array = NDArray[Any]


def point_tables(pts: Any) -> tuple[Array, ...]:
    """The compiled kernels' view of a :class:`~animkit.spacetime.PointSet`."""
    tq = np.argmax(pts.incidence, axis=0).astype(np.int64) if pts.incidence.size else None
    if tq is None:
        tq = np.zeros(0, dtype=np.int64)
    return (
        np.ascontiguousarray(pts.const, dtype=np.float64).reshape(-1, 2),
        np.ascontiguousarray(pts.lin, dtype=np.float64),
        tq,
        np.ascontiguousarray(pts.term_sel, dtype=np.float64),
        np.ascontiguousarray(pts.term_phi0, dtype=np.float64),
        np.ascontiguousarray(pts.term_vec, dtype=np.float64).reshape(-1, 2),
        np.ascontiguousarray(pts.term_vec_e, dtype=np.float64).reshape(-1, 2),
    )


@numba.njit(cache=True)
def _terms(p, v, a, sel, phi0, vec, vece, u, w, rate, acc):
    for t in range(sel.shape[0]):
        phi = p[0] * 0.0 + phi0[t]
        rt = v[0] * 0.0
        at = a[0] * 0.0
        for j in range(sel.shape[1]):
            if sel[t, j] != 0.0:
                phi = phi + sel[t, j] * p[j]
                rt = rt + sel[t, j] * v[j]
                at = at + sel[t, j] * a[j]
        c = np.cos(phi)
        s = np.sin(phi)
        u[t, 0] = c * vec[t, 0] + s * vec[t, 1]
        u[t, 1] = -s * vec[t, 0] + c * vec[t, 1]
        w[t, 0] = c * vece[t, 0] + s * vece[t, 1]
        w[t, 1] = -s * vece[t, 0] + c * vece[t, 1]
        rate[t] = rt
        acc[t] = at


@numba.njit(cache=True)
def _jac(p, tabs, u, w, pos, jac):
    """Positions (Q, 2) and Jacobians (Q, 2, P) of a point set from its terms."""
    const, lin, tq, sel, _phi0, _vec, _vece = tabs
    Q, P = const.shape[0], sel.shape[1]
    for q in range(Q):
        for d in range(2):
            x = p[0] * 0.0 + const[q, d]
            for j in range(P):
                x = x + lin[q, d, j] * p[j]
                jac[q, d, j] = lin[q, d, j]
            pos[q, d] = x
    for t in range(tq.size):
        q = tq[t]
        for d in range(2):
            pos[q, d] = pos[q, d] + u[t, d]
            for j in range(P):
                if sel[t, j] != 0.0:
                    jac[q, d, j] = jac[q, d, j] + w[t, d] * sel[t, j]


@numba.njit(cache=True)
def _term_space(T, dt):
    """u, w (T, 2), rate, acc (T,) of a point set's terms (see :func:`_terms`)."""
    return (np.zeros((T, 2), dt), np.zeros((T, 2), dt), np.zeros(T, dt), np.zeros(T, dt))


@numba.njit(cache=True)
def _point_space(Q, P, dt):
    """Positions (Q, 2) and Jacobians (Q, 2, P) of a point set (see :func:`_jac`)."""
    return (np.zeros((Q, 2), dt), np.zeros((Q, 2, P), dt))


@numba.njit(cache=True)
def _workspace(z, P, coms, cps, pts):
    """Scratch arrays of z's number type for :func:`_row`: the body terms and centres,
    the centres' acceleration and its derivatives, then the contact points' and the
    tracked points' terms and positions."""
    B = coms[0].shape[0]
    dt = z.dtype
    bodies = (
        np.zeros((B, 2), dt),
        np.zeros((B, 2, P), dt),
        np.zeros((B, 2, P), dt),
        np.zeros((B, 2), dt),
    )
    return (
        _term_space(coms[3].shape[0], dt)
        + _point_space(B, P, dt)
        + bodies
        + _term_space(cps[3].shape[0], dt)
        + _point_space(cps[0].shape[0], P, dt)
        + _term_space(pts[3].shape[0], dt)
        + _point_space(pts[0].shape[0], P, dt)
    )


@numba.njit(cache=True)
def _row(z, P, coms, masses, inertias, body_sel, gravity, cps, pts, Y, dY, ws, with_jac):
    """Y (nY,) and, when ``with_jac``, dY (nY, nz) of one row z (nz,) = (p, v, a, f);
    ``ws`` from :func:`_workspace`. Y takes the same operations either way."""
    (u, w, rate, acc, cpos, jac, cdd, ddv, ddp, yb) = ws[:10]
    (uk, wk, ratek, acck, kpos, kjac, up, wp, ratep, accp, ppos, pjac) = ws[10:]
    p = z[:P]
    v = z[P : 2 * P]
    a = z[2 * P : 3 * P]
    f = z[3 * P :]
    Y[:] = 0.0
    if with_jac:
        dY[:, :] = 0.0
    # --- Newton-Euler forces of the bodies
    Tc = coms[3].shape[0]
    B = coms[0].shape[0]
    _terms(p, v, a, coms[3], coms[4], coms[5], coms[6], u, w, rate, acc)
    _jac(p, coms, u, w, cpos, jac)
    lin, tq, sel = coms[1], coms[2], coms[3]
    ddv[:, :, :] = 0.0
    ddp[:, :, :] = 0.0
    for b in range(B):
        for d in range(2):
            x = a[0] * 0.0
            for j in range(P):
                x = x + lin[b, d, j] * a[j]
            cdd[b, d] = x
    for t in range(Tc):
        b = tq[t]
        r2 = rate[t] * rate[t]
        for d in range(2):
            cdd[b, d] = cdd[b, d] + w[t, d] * acc[t] - u[t, d] * r2
            if not with_jac:
                continue
            for j in range(P):
                st = sel[t, j]
                if st != 0.0:
                    ddv[b, d, j] = ddv[b, d, j] - 2.0 * u[t, d] * rate[t] * st
                    ddp[b, d, j] = ddp[b, d, j] + (-u[t, d] * acc[t] - w[t, d] * r2) * st
    for b in range(B):
        yb[b, 0] = masses[b] * cdd[b, 0]
        yb[b, 1] = masses[b] * (cdd[b, 1] + gravity)
    for j in range(P):
        x = a[0] * 0.0
        for b in range(B):
            x = x + jac[b, 0, j] * yb[b, 0] + jac[b, 1, j] * yb[b, 1]
            spin = a[0] * 0.0
            for k in range(P):
                spin = spin + body_sel[b, k] * a[k]
            x = x + inertias[b] * spin * body_sel[b, j]
        Y[j] = x
        if not with_jac:
            continue
        for k in range(P):
            m_jk = a[0] * 0.0
            dv_jk = a[0] * 0.0
            dp_jk = a[0] * 0.0
            for b in range(B):
                mb = masses[b]
                for d in range(2):
                    m_jk = m_jk + mb * jac[b, d, j] * jac[b, d, k]
                    dv_jk = dv_jk + mb * jac[b, d, j] * ddv[b, d, k]
                    dp_jk = dp_jk + mb * jac[b, d, j] * ddp[b, d, k]
                m_jk = m_jk + inertias[b] * body_sel[b, j] * body_sel[b, k]
            dY[j, 2 * P + k] = m_jk
            dY[j, P + k] = dv_jk
            dY[j, k] = dp_jk
    for t in range(Tc):
        if not with_jac:
            break
        b = tq[t]
        uy = u[t, 0] * yb[b, 0] + u[t, 1] * yb[b, 1]
        for j in range(P):
            if sel[t, j] != 0.0:
                for k in range(P):
                    if sel[t, k] != 0.0:
                        dY[j, k] = dY[j, k] - uy * sel[t, j] * sel[t, k]
    # --- contact forces: tau = ID - sum_k J_k^T f_k; contact point velocities
    K = cps[0].shape[0]
    Tk = cps[3].shape[0]
    _terms(p, v, a, cps[3], cps[4], cps[5], cps[6], uk, wk, ratek, acck)
    _jac(p, cps, uk, wk, kpos, kjac)
    Qn = pts[0].shape[0]
    o = P + 2 * Qn
    for k in range(K):
        for d in range(2):
            fk = f[2 * k + d]
            x = v[0] * 0.0
            for j in range(P):
                Y[j] = Y[j] - kjac[k, d, j] * fk
                x = x + cps[1][k, d, j] * v[j]
                if with_jac:
                    dY[j, 3 * P + 2 * k + d] = -kjac[k, d, j]
                    dY[o + 2 * k + d, P + j] = kjac[k, d, j]
            Y[o + 2 * k + d] = x
    ksel = cps[3]
    for t in range(Tk):
        k = cps[2][t]
        uf = uk[t, 0] * f[2 * k] + uk[t, 1] * f[2 * k + 1]
        for d in range(2):
            Y[o + 2 * k + d] = Y[o + 2 * k + d] + wk[t, d] * ratek[t]
        if not with_jac:
            continue
        for j in range(P):
            sj = ksel[t, j]
            if sj != 0.0:
                for d in range(2):
                    dY[o + 2 * k + d, j] = dY[o + 2 * k + d, j] - uk[t, d] * ratek[t] * sj
                for m in range(P):
                    if ksel[t, m] != 0.0:
                        dY[j, m] = dY[j, m] + uf * sj * ksel[t, m]
    # --- tracked points
    _terms(p, v, a, pts[3], pts[4], pts[5], pts[6], up, wp, ratep, accp)
    _jac(p, pts, up, wp, ppos, pjac)
    for q in range(Qn):
        for d in range(2):
            Y[P + 2 * q + d] = ppos[q, d]
            if with_jac:
                for j in range(P):
                    dY[P + 2 * q + d, j] = pjac[q, d, j]
    o2 = o + 2 * K
    for j in range(P):
        Y[o2 + j] = v[j]
        if with_jac:
            dY[o2 + j, P + j] = 1.0


@numba.njit(cache=True)
def rows_kernel(Z, P, coms, masses, inertias, body_sel, gravity, cps, pts, Y, dY):
    """Y (R, nY) and dY (R, nY, nz) of rows Z (R, nz), in place."""
    if Z.shape[0] == 0:
        return
    ws = _workspace(Z[0], P, coms, cps, pts)
    for r in range(Z.shape[0]):
        _row(Z[r], P, coms, masses, inertias, body_sel, gravity, cps, pts, Y[r], dY[r], ws, True)


@numba.njit(cache=True)
def values_kernel(Z, P, coms, masses, inertias, body_sel, gravity, cps, pts, Y):
    """Y (R, nY) of rows Z (R, nz), in place: :func:`rows_kernel` without dY."""
    if Z.shape[0] == 0:
        return
    ws = _workspace(Z[0], P, coms, cps, pts)
    dY = np.zeros((1, 1), Z.dtype)
    for r in range(Z.shape[0]):
        _row(Z[r], P, coms, masses, inertias, body_sel, gravity, cps, pts, Y[r], dY, ws, False)


@numba.njit(cache=True)
def _selected(sel, om, out):
    """out[t] = sel[t] . om[:P] for every term t (sel (T, P))."""
    for t in range(sel.shape[0]):
        x = 0.0
        for j in range(sel.shape[1]):
            x += sel[t, j] * om[j]
        out[t] = x


@numba.njit(cache=True)
def _add_outer(out, sel, c_pp, c_pv, c_vv, c_pa):
    """Add sel sel^T (sel (P,), a term's selector) times c_pp to out's (p, p) block, c_pv to
    (p, v) and (v, p), c_vv to (v, v), c_pa to (p, a) and (a, p); out (nz, nz)."""
    P = sel.size
    for j in range(P):
        if sel[j] == 0.0:
            continue
        for k in range(P):
            ss = sel[j] * sel[k]
            if ss == 0.0:
                continue
            out[j, k] += c_pp * ss
            out[j, P + k] += c_pv * ss
            out[P + k, j] += c_pv * ss
            out[P + j, P + k] += c_vv * ss
            out[j, 2 * P + k] += c_pa * ss
            out[2 * P + k, j] += c_pa * ss


@numba.njit(cache=True)
def hessian_kernel(Z, omega, P, coms, masses, inertias, body_sel, gravity, cps, pts, out):
    """out (R, nz, nz) = d2 (omega[r] . Y(z_r)) / dz2, in closed form.

    Every point, Jacobian column and acceleration is a sum of rotating terms u_t (turning
    with angle phi_t = phi0_t + sel_t . p, d u_t / d phi_t = w_t, d w_t / d phi_t = -u_t), so
    the second derivatives are sums over terms of sel_t sel_t^T times scalars, plus the
    products of the bodies' first derivatives (the weighted Jacobian W_b = sum_j omega_j
    J_b[:, j] against the body force m_b (c''_b + g)). Y is linear in a and f.
    """
    R = Z.shape[0]
    if R == 0:
        return
    ws = _workspace(Z[0], P, coms, cps, pts)
    u, w, rate, acc, cpos, jac = ws[0], ws[1], ws[2], ws[3], ws[4], ws[5]
    uk, wk, ratek, acck = ws[10], ws[11], ws[12], ws[13]
    up, wp, ratep, accp = ws[16], ws[17], ws[18], ws[19]
    B = coms[0].shape[0]
    lin, tq, sel = coms[1], coms[2], coms[3]
    ksel, ktq = cps[3], cps[2]
    psel, ptq = pts[3], pts[2]
    Qn = pts[0].shape[0]
    o = P + 2 * Qn  # contact point velocities in Y
    W = np.zeros((B, 2))
    yb = np.zeros((B, 2))
    dW = np.zeros((B, 2, P))
    dF = np.zeros((B, 2, 3 * P))  # d (m_b (c''_b + g)) / d(p, v, a)
    sw = np.zeros(sel.shape[0])  # sel_t . omega_tau of every term
    skw = np.zeros(ksel.shape[0])
    for r in range(R):
        z = Z[r]
        om = omega[r]
        p, v, a, f = z[:P], z[P : 2 * P], z[2 * P : 3 * P], z[3 * P :]
        out[r, :, :] = 0.0
        # --- bodies: W_b . m_b (c''_b + g)
        _terms(p, v, a, sel, coms[4], coms[5], coms[6], u, w, rate, acc)
        _jac(p, coms, u, w, cpos, jac)
        dW[:, :, :] = 0.0
        dF[:, :, :] = 0.0
        for b in range(B):
            for d in range(2):
                wb = 0.0
                cb = 0.0
                for j in range(P):
                    wb += om[j] * jac[b, d, j]
                    cb += lin[b, d, j] * a[j]
                    dF[b, d, 2 * P + j] = masses[b] * jac[b, d, j]
                W[b, d] = wb
                yb[b, d] = cb
        _selected(sel, om, sw)
        for t in range(sel.shape[0]):
            b, mb, st = tq[t], masses[tq[t]], sw[t]
            r2 = rate[t] * rate[t]
            for d in range(2):
                yb[b, d] += w[t, d] * acc[t] - u[t, d] * r2
                for j in range(P):
                    if sel[t, j] != 0.0:
                        dW[b, d, j] -= u[t, d] * st * sel[t, j]
                        dF[b, d, j] += mb * (-u[t, d] * acc[t] - w[t, d] * r2) * sel[t, j]
                        dF[b, d, P + j] -= 2.0 * mb * u[t, d] * rate[t] * sel[t, j]
        for b in range(B):
            yb[b, 0] = masses[b] * yb[b, 0]
            yb[b, 1] = masses[b] * (yb[b, 1] + gravity)
        for t in range(sel.shape[0]):
            b, mb, st = tq[t], masses[tq[t]], sw[t]
            r2 = rate[t] * rate[t]
            c_pp = -st * (w[t, 0] * yb[b, 0] + w[t, 1] * yb[b, 1])
            c_pv = 0.0
            c_vv = 0.0
            c_pa = 0.0
            for d in range(2):
                c_pp += mb * W[b, d] * (u[t, d] * r2 - w[t, d] * acc[t])
                c_pv -= 2.0 * mb * W[b, d] * w[t, d] * rate[t]
                c_vv -= 2.0 * mb * W[b, d] * u[t, d]
                c_pa -= mb * W[b, d] * u[t, d]
            _add_outer(out[r], sel[t], c_pp, c_pv, c_vv, c_pa)
        for b in range(B):
            for j in range(P):
                if dW[b, 0, j] == 0.0 and dW[b, 1, j] == 0.0:
                    continue
                for c in range(3 * P):
                    x = dW[b, 0, j] * dF[b, 0, c] + dW[b, 1, j] * dF[b, 1, c]
                    out[r, j, c] += x
                    out[r, c, j] += x
        # --- contact forces (-W_k . f_k) and contact point velocities
        _terms(p, v, a, ksel, cps[4], cps[5], cps[6], uk, wk, ratek, acck)
        _selected(ksel, om, skw)
        for t in range(ksel.shape[0]):
            k, st = ktq[t], skw[t]
            f0, f1 = f[2 * k], f[2 * k + 1]
            o0, o1 = om[o + 2 * k], om[o + 2 * k + 1]
            c_pp = st * (wk[t, 0] * f0 + wk[t, 1] * f1) - (o0 * wk[t, 0] + o1 * wk[t, 1]) * ratek[t]
            c_pv = -(o0 * uk[t, 0] + o1 * uk[t, 1])
            _add_outer(out[r], ksel[t], c_pp, c_pv, 0.0, 0.0)
            for j in range(P):
                for d in range(2):
                    x = uk[t, d] * st * ksel[t, j]
                    out[r, j, 3 * P + 2 * k + d] += x
                    out[r, 3 * P + 2 * k + d, j] += x
        # --- tracked points
        _terms(p, v, a, psel, pts[4], pts[5], pts[6], up, wp, ratep, accp)
        for t in range(psel.shape[0]):
            q = ptq[t]
            c = -(om[P + 2 * q] * up[t, 0] + om[P + 2 * q + 1] * up[t, 1])
            _add_outer(out[r], psel[t], c, 0.0, 0.0, 0.0)


@numba.njit(cache=True)
def gauss_newton_kernel(dY, hi, hk, hy, out):
    """out (R, nz, nz) += sum over pairs t of hy[r, t] dY[r, hi[t]]^T dY[r, hk[t]] (a sparse
    (nY, nY) weight on the index pairs hi, hk)."""
    R, _, nz = dY.shape
    for r in range(R):
        for t in range(hi.size):
            c = hy[r, t]
            if c == 0.0:
                continue
            i, k = hi[t], hk[t]
            for m in range(nz):
                dm = dY[r, i, m]
                if dm == 0.0:
                    continue
                for n in range(nz):
                    out[r, m, n] += c * dm * dY[r, k, n]


def rows_numpy(tr: Any, Z: Array) -> tuple[Array, Array]:
    """The rows of a transcription ``tr`` by numpy, through its
    :class:`~animkit.spacetime.PlanarModel` (the reference of :func:`rows_kernel`)."""
    P, ncp = tr.P, tr.ncp
    p, v, a = Z[..., :P], Z[..., P : 2 * P], Z[..., 2 * P : 3 * P]
    f = Z[..., 3 * P :].reshape(*Z.shape[:-1], ncp, 2)
    tau, d_p, d_v, d_a = tr.model.inverse_dynamics_derivatives(p, v, a)
    gen, g_p, g_f = tr.contact_points.force_terms(p, f)
    pos, jac = tr.points.jacobians(p)
    vel, vel_p, vel_v = tr.contact_points.velocity_jacobians(p, v)
    lead = Z.shape[:-1]
    parts = [tau - gen, pos.reshape(*lead, 2 * tr.Q), vel.reshape(*lead, tr.qv), v]
    Y = np.concatenate(parts, axis=-1)
    dY = np.zeros((*lead, tr.nY, tr.nz), dtype=Z.dtype)
    dY[..., :P, :P] = d_p - g_p
    dY[..., :P, P : 2 * P] = d_v
    dY[..., :P, 2 * P : 3 * P] = d_a
    dY[..., :P, 3 * P :] = -g_f.reshape(*lead, P, 2 * ncp)
    dY[..., P : P + 2 * tr.Q, :P] = jac.reshape(*lead, 2 * tr.Q, P)
    o = P + 2 * tr.Q
    dY[..., o : o + tr.qv, :P] = vel_p.reshape(*lead, tr.qv, P)
    dY[..., o : o + tr.qv, P : 2 * P] = vel_v.reshape(*lead, tr.qv, P)
    dY[..., o + tr.qv :, P : 2 * P] = np.eye(P)
    return Y, dY
