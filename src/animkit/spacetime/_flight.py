"""The conservation laws of a flight, imposed exactly at every collocation row together
with the equations of motion.

In a phase without contact only gravity acts, so the centre of mass C follows one
parabola and the angular momentum L about it stays constant. The unactuated root's
equations of motion at the rows make C'' = -g e_z and L' = 0 hold there, but on the
quartic interpolant C and L drift between the rows (C is not polynomial in p). Here both
laws are imposed as equalities at every row r of the flight as well:

    C(p_r) = c0 + v0 s_r - g e_z s_r^2 / 2,     L(p_r, v_r) = L0,

with s_r the time since take-off (a multiple of the phase duration) and c0, v0, L0 five
unknowns per flight (V(p_0, v_0) = v0 at take-off ties the parabola's velocity to the
motion). The equations of motion are kept at every row, so on each flight interval the
root's coordinates need two more degrees of freedom: their acceleration is a quartic,
the quadratic through the rows' values plus two "bubbles"

    w1(s) = s (s - 1/2) (s - 1),    w2(s) = w1(s) (s - 1/2)     (s in [0, 1] on the interval)

which vanish at the knots and the midpoint, so the rows' accelerations (and the
equations of motion there) are unchanged while their once and twice integrated weights
enter the rate and pose collocation rows. Per interval and root coordinate, two bubble
coefficients meet two more laws (at the midpoint and the far knot): the counts match,
and the 2 x 2 systems are regular (the laws fix the root's positions for C, its rate
for L). The five unknowns touch every row of their flight, like the phase duration, and
the fill-reducing order of the KKT factorization keeps them at the end; the bubbles lie
at their interval's midpoint in time.

Values and first derivatives are analytic; the second derivatives of the weighted laws
are a complex step through the analytic Jacobian (every term is complex-analytic).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["FlightLaws", "applies", "bubbles", "centroidal_laws"]

Array = NDArray[Any]

#: the laws per row: C (x, z), V (x, z), L
NLAWS = 5


def bubbles(s: Array) -> tuple[Array, Array, Array]:
    """The two acceleration bubbles at interval fractions s (any shape), (..., 2), and
    their integrals from 0 once and twice (in units of h and h^2)."""
    s = np.asarray(s, dtype=np.float64)[..., None]
    w = np.concatenate([s**3 - 1.5 * s**2 + 0.5 * s, s**4 - 2 * s**3 + 1.25 * s**2 - 0.25 * s], -1)
    w1 = np.concatenate(
        [s**4 / 4 - s**3 / 2 + s**2 / 4, s**5 / 5 - s**4 / 2 + 1.25 * s**3 / 3 - s**2 / 8], -1
    )
    w2 = np.concatenate(
        [
            s**5 / 20 - s**4 / 8 + s**3 / 12,
            s**6 / 30 - s**5 / 10 + 1.25 * s**4 / 12 - s**3 / 24,
        ],
        -1,
    )
    return w, w1, w2


def centroidal_laws(model: Any, p: Array, v: Array) -> tuple[Array, Array]:
    """(C_x, C_z, V_x, V_z, L) of the figure, (..., 5), and their Jacobian by (p, v),
    (..., 5, 2P): centre of mass (length), its velocity, angular momentum about it
    (mass x length^2 / s, about +y as :meth:`PlanarModel.angular_momentum`)."""
    pts = model.coms
    pos, jac = pts.jacobians(p)
    vel, vel_p, _ = pts.velocity_jacobians(p, v)
    m = np.asarray(model.masses, dtype=np.float64)
    M = float(m.sum())
    w = m / M
    C = np.einsum("b,...bd->...d", w, pos)
    Jc = np.einsum("b,...bdj->...dj", w, jac)
    V = np.einsum("b,...bd->...d", w, vel)
    Vp = np.einsum("b,...bdj->...dj", w, vel_p)
    spin = np.asarray(model.inertias, dtype=np.float64) @ model.body_sel  # (P,)
    cross = pos[..., 1] * vel[..., 0] - pos[..., 0] * vel[..., 1]
    L = cross @ m - M * (C[..., 1] * V[..., 0] - C[..., 0] * V[..., 1]) + v @ spin
    dL_dv = np.einsum(
        "b,...bj->...j", m, pos[..., 1, None] * jac[..., 0, :] - pos[..., 0, None] * jac[..., 1, :]
    )
    dL_dv = dL_dv - M * (C[..., 1, None] * Jc[..., 0, :] - C[..., 0, None] * Jc[..., 1, :]) + spin
    dL_dp = np.einsum(
        "b,...bj->...j",
        m,
        jac[..., 1, :] * vel[..., 0, None]
        + pos[..., 1, None] * vel_p[..., 0, :]
        - jac[..., 0, :] * vel[..., 1, None]
        - pos[..., 0, None] * vel_p[..., 1, :],
    )
    dL_dp = dL_dp - M * (
        Jc[..., 1, :] * V[..., 0, None]
        + C[..., 1, None] * Vp[..., 0, :]
        - Jc[..., 0, :] * V[..., 1, None]
        - C[..., 0, None] * Vp[..., 1, :]
    )
    values = np.concatenate([C, V, L[..., None]], axis=-1)
    zero = np.zeros_like(Jc)
    J = np.concatenate(
        [
            np.concatenate([Jc, zero], axis=-1),
            np.concatenate([Vp, Jc], axis=-1),
            np.concatenate([dL_dp, dL_dv], axis=-1)[..., None, :],
        ],
        axis=-2,
    )
    return values, J


def applies(prob: Any) -> bool:
    """Whether a problem's transcription carries flight laws: asked for, a free root (x, z
    translation and a pitch) and a phase without contact."""
    model = prob.model
    free_root = int(model.root_params.sum()) == 3 and int(model.root_translation.sum()) == 2
    flying = any(not act for _, _, act in prob.phases())
    return free_root and flying and bool(getattr(prob, "flight_laws", False))


class FlightLaws:
    """The layout of the flight laws of a transcription ``tr`` (see the module): their
    equality rows, the five unknowns per flight and the root's bubble coefficients of every
    flight interval, numbered from column ``col0``. Empty
    unless the problem asks for them (``Problem(flight_laws=True)``) and the root is free
    (x, z translation and a pitch)."""

    def __init__(self, tr: Any, col0: int) -> None:
        model = tr.model
        P = tr.P
        on = applies(tr.prob)
        self.flights = [ph for ph, (_, _, act) in enumerate(tr.phases) if not act] if on else []
        nlaw = NLAWS * len(self.flights)
        self.cols = col0 + np.arange(nlaw, dtype=np.int64).reshape(-1, NLAWS)
        # the bubbles: per flight interval and root coordinate, two columns
        root = np.flatnonzero(model.root_params)
        self.root = root
        #: (phases, most intervals, P, 2) bubble columns, -1 where there are none
        self.bubble = -np.ones((len(tr.phases), max(tr.nint), P, 2), dtype=np.int64)
        #: the midpoint row of each bubble column (where it lies in time)
        mids: list[int] = []
        nxt = col0 + nlaw
        for ph in self.flights:
            for i in range(tr.nint[ph]):
                for j in root:
                    self.bubble[ph, i, j] = (nxt, nxt + 1)
                    nxt += 2
                    mids += [tr.phase_row0[ph] + 2 * i + 1] * 2
        self.nvar = nxt - col0
        self.time = np.concatenate([np.full(nlaw, np.inf), np.array(mids, dtype=np.float64)])
        rows: list[int] = []  # the collocation row of each flight row
        fl: list[int] = []
        for f, ph in enumerate(self.flights):
            r0 = tr.phase_row0[ph]
            rows += list(range(r0, r0 + 2 * tr.nint[ph] + 1))
            fl += [f] * (2 * tr.nint[ph] + 1)
        self.rows = np.array(rows, dtype=np.int64)
        self.flight = np.array(fl, dtype=np.int64)
        self.phase = np.array([self.flights[f] for f in fl], dtype=np.int64)
        nint = np.array(tr.nint, dtype=np.float64)
        local = tr.row_local[self.rows] if rows else np.zeros(0, np.int64)
        #: s_r = coef T of the phase: the time since take-off
        self.coef = local / (2.0 * nint[self.phase]) if rows else np.zeros(0)
        self.take_off = np.flatnonzero(local == 0)
        nr, nf = self.rows.size, len(self.flights)
        self.m = 3 * nr + 2 * nf
        L, ts, M = tr.L, tr.ts, tr.M
        self.scale = np.concatenate(
            [np.full(2 * nr, L), np.full(nr, M * L * L / ts), np.full(2 * nf, L / ts)]
        )
        unit_a = np.asarray(tr.unit_p, dtype=np.float64)[root] / ts**2
        nb = (self.nvar - nlaw) // (2 * max(root.size, 1))
        self.D = np.concatenate(
            [np.tile([L, L, L / ts, L / ts, M * L * L / ts], nf), np.tile(np.repeat(unit_a, 2), nb)]
        )
        self.g = float(model.gravity)
        self.model = model
        vi = tr.var_index
        pv = vi[self.rows, : 2 * P] if nr else np.zeros((0, 2 * P), np.int64)
        tcol = (tr.nzv + self.phase).astype(np.int64)
        # Jacobian entries, in a fixed order: rows (equations), columns
        er: list[Array] = []
        ec: list[Array] = []
        for d in range(2):  # C_d rows: p (P), c0_d, v0_d, T
            eq = 2 * np.arange(nr) + d
            er += [np.repeat(eq, P), eq, eq, eq]
            ec += [pv[:, :P].reshape(-1), self.cols[self.flight, d]]
            ec += [self.cols[self.flight, 2 + d], tcol]
        eq = 2 * nr + np.arange(nr)  # L rows: p, v (2P), L0
        er += [np.repeat(eq, 2 * P), eq]
        ec += [pv.reshape(-1), self.cols[self.flight, 4]]
        for d in range(2):  # take-off V_d rows: p, v (2P), v0_d
            eq = 3 * nr + 2 * np.arange(nf) + d
            er += [np.repeat(eq, 2 * P), eq]
            ec += [pv[self.take_off].reshape(-1), self.cols[:, 2 + d]]
        self.jac_rows = np.concatenate(er).astype(np.int64)
        self.jac_cols = np.concatenate(ec).astype(np.int64)
        self.pv = pv
        self.tcol = tcol

    def collocation_terms(self, ph: int, i: int, j: int) -> list[list[tuple[int, float]]]:
        """The bubbles' entries (column, weight) in the collocation rows (v_m, v_k1, p_m,
        p_k1) of interval i of phase ph, parameter j: h (V(s) . b) in the rates and
        h^2 (P(s) . b) in the poses, s = 1/2, 1 (empty lists off the flights' root)."""
        cols = self.bubble[ph, i, j]
        if cols[0] < 0:
            return [[], [], [], []]
        _, once, twice = bubbles(np.array([0.5, 1.0]))
        out = []
        for w in (once[0], once[1], twice[0], twice[1]):
            out.append([(int(c), -float(v)) for c, v in zip(cols, w, strict=True) if v])
        return out

    def laws(self, Z: Array) -> tuple[Array, Array]:
        """The laws (nr, 5) and their Jacobians (nr, 5, 2P) at the flight rows of Z."""
        P = self.pv.shape[1] // 2
        z = Z[self.rows]
        return centroidal_laws(self.model, z[:, :P], z[:, P : 2 * P])

    def unknowns(self, Z: Array, T: Array) -> Array:
        """The unknowns (nvar,) for rows Z and phase durations T: per flight the parabola
        (c0, v0) and L0 nearest (least squares) to the motion's centre of mass and angular
        momentum over the flight's rows, then the bubbles, zero."""
        if not self.flights:
            return np.zeros(0)
        vals, _ = self.laws(Z)
        out = np.zeros(self.nvar)
        s = self.coef * T[self.phase]
        for f in range(len(self.flights)):
            sel = self.flight == f
            basis = np.stack([np.ones(int(sel.sum())), s[sel]], axis=-1)
            target = vals[sel, :2].copy()
            target[:, 1] += 0.5 * self.g * s[sel] ** 2
            coef, *_ = np.linalg.lstsq(basis, target, rcond=None)
            out[NLAWS * f : NLAWS * f + 5] = (*coef[0], *coef[1], vals[sel, 4].mean())
        return out

    def values(self, Z: Array, T: Array, xu: Array) -> Array:
        """The laws' residuals (m,), unscaled, at rows Z, durations T and variables xu."""
        if not self.flights:
            return np.zeros(0)
        vals, _ = self.laws(Z)
        return self._residuals(vals, T, xu)

    def _residuals(self, vals: Array, T: Array, xu: Array) -> Array:
        u = xu[self.cols][self.flight]  # (nr, 5)
        s = self.coef * T[self.phase]
        com = vals[:, :2] - u[:, :2] - u[:, 2:4] * s[:, None]
        com[:, 1] += 0.5 * self.g * s * s
        ang = vals[:, 4] - u[:, 4]
        vel = vals[self.take_off, 2:4] - xu[self.cols[:, 2:4]]
        return np.concatenate([com.reshape(-1), ang, vel.reshape(-1)])

    def jacobian(self, Z: Array, T: Array, xu: Array) -> Array:
        """The Jacobian's values in (jac_rows, jac_cols) order."""
        if not self.flights:
            return np.zeros(0)
        _, J = self.laws(Z)
        P = self.pv.shape[1] // 2
        u = xu[self.cols][self.flight]
        s = self.coef * T[self.phase]
        nr = self.rows.size
        parts: list[Array] = []
        for d in range(2):
            dT = (-u[:, 2 + d] + (self.g * s if d == 1 else 0.0)) * self.coef
            parts += [J[:, d, :P].reshape(-1), -np.ones(nr), -s, dT]
        parts += [J[:, 4, :].reshape(-1), -np.ones(nr)]
        for d in range(2):
            parts += [J[self.take_off, 2 + d, :].reshape(-1), -np.ones(len(self.flights))]
        return np.concatenate(parts)

    def hessian(self, Z: Array, y: Array, eps: float = 1e-30) -> tuple[Array, Array, Array]:
        """Second derivatives of y . residuals (y unscaled, (m,)): the (p, v) blocks of the
        flight rows (nr, 2P, 2P), by a complex step through the analytic Jacobian, and per
        flight row the (T, T) and (T, v0_d) entries, (nr,) and (nr, 2)."""
        P = self.pv.shape[1] // 2
        nr = self.rows.size
        w = np.zeros((nr, NLAWS))
        w[:, :2] = y[: 2 * nr].reshape(nr, 2)
        w[:, 4] = y[2 * nr : 3 * nr]
        w[self.take_off, 2:4] = y[3 * nr :].reshape(-1, 2)
        # the laws are linear in v and do not curve along a translation of the figure:
        # only the other pose directions need a complex step (their rows and columns)
        dirs = np.flatnonzero(~np.asarray(self.model.root_translation, dtype=bool))
        z = Z[self.rows, : 2 * P].astype(np.complex128)
        x = z[None] + np.eye(2 * P)[dirs][:, None, :] * (1j * eps)  # (d, nr, 2P)
        _, J = centroidal_laws(self.model, x[..., :P], x[..., P:])
        part = np.einsum("rk,jrki->rji", w, J.imag / eps)  # (nr, d, 2P)
        blocks = np.zeros((nr, 2 * P, 2 * P))
        blocks[:, :, dirs] = np.swapaxes(part, -1, -2)
        blocks[:, dirs, :] = part
        square = part[:, :, dirs]
        blocks[:, dirs[:, None], dirs[None, :]] = 0.5 * (square + np.swapaxes(square, -1, -2))
        tt = w[:, 1] * self.g * self.coef**2
        tv = -w[:, :2] * self.coef[:, None]
        return blocks, tt, tv
