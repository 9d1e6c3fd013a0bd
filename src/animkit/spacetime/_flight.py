"""The conservation laws of a flight, imposed exactly at every collocation row.

In a phase without contact only gravity acts, so the centre of mass C follows one
parabola and the angular momentum L about it stays constant. Imposing the unactuated
root's equations of motion at the rows makes both hold only to the collocation error
between them; here they are imposed as equalities at every row r of the flight instead:

    C(p_r) = c0 + v0 s_r - g e_z s_r^2 / 2,     L(p_r, v_r) = L0,

with s_r the time since take-off (a multiple of the phase duration) and c0, v0, L0 five
unknowns per flight. At the take-off row the root's equations of motion are kept and
V(p_0, v_0) = v0 ties the parabola's velocity to the motion; the root's equations of
motion at the other flight rows are dropped (the counts match: the laws determine the
root's accelerations). The five unknowns touch every row of their flight, like the phase
duration, and the fill-reducing order of the KKT factorization keeps them at the end.

The price: the root's accelerations in flight are then tied to the motion only through
the collocation rows, so the root's equations of motion do not hold at the other flight
rows (on the Luxo jump at 50 samples the unactuated root's residual forces there reach
hundreds of newtons, and the effort integral, computed from those accelerations, is no
longer the physical one). The option is off by default for that reason.

Values and first derivatives are analytic; the second derivatives of the weighted laws
are a complex step through the analytic Jacobian (every term is complex-analytic).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["FlightLaws", "centroidal_laws"]

Array = NDArray[Any]

#: the laws per row: C (x, z), V (x, z), L
NLAWS = 5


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


class FlightLaws:
    """The layout of the flight laws of a transcription ``tr`` (see the module): their
    equality rows and the five unknowns per flight, numbered from column ``col0``. Empty
    unless the problem asks for them (``Problem(flight_laws=True)``) and the root is free
    (x, z translation and a pitch)."""

    def __init__(self, tr: Any, col0: int) -> None:
        model = tr.model
        P = tr.P
        free_root = int(model.root_params.sum()) == 3 and int(model.root_translation.sum()) == 2
        on = free_root and bool(getattr(tr.prob, "flight_laws", False))
        self.flights = [ph for ph, (_, _, act) in enumerate(tr.phases) if not act] if on else []
        self.nvar = NLAWS * len(self.flights)
        self.cols = col0 + np.arange(self.nvar, dtype=np.int64).reshape(-1, NLAWS)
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
        #: rows whose root equations of motion the laws replace
        self.replaced = self.rows[local > 0]
        self.replaced_rows = set(self.replaced.tolist())
        nr, nf = self.rows.size, len(self.flights)
        self.m = 3 * nr + 2 * nf
        L, ts, M = tr.L, tr.ts, tr.M
        self.scale = np.concatenate(
            [np.full(2 * nr, L), np.full(nr, M * L * L / ts), np.full(2 * nf, L / ts)]
        )
        self.D = np.tile([L, L, L / ts, L / ts, M * L * L / ts], nf)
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

    def laws(self, Z: Array) -> tuple[Array, Array]:
        """The laws (nr, 5) and their Jacobians (nr, 5, 2P) at the flight rows of Z."""
        P = self.pv.shape[1] // 2
        z = Z[self.rows]
        return centroidal_laws(self.model, z[:, :P], z[:, P : 2 * P])

    def unknowns(self, Z: Array) -> Array:
        """c0, v0, L0 of every flight, flat (5 nF,), as the motion Z has them at take-off."""
        if not self.flights:
            return np.zeros(0)
        vals, _ = self.laws(Z)
        return vals[self.take_off].reshape(-1)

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
        z = Z[self.rows, : 2 * P].astype(np.complex128)
        x = z[None] + np.eye(2 * P)[:, None, :] * (1j * eps)  # (2P, nr, 2P)
        _, J = centroidal_laws(self.model, x[..., :P], x[..., P:])
        blocks = np.einsum("rk,jrki->rij", w, J.imag / eps)
        blocks = 0.5 * (blocks + np.swapaxes(blocks, -1, -2))
        tt = w[:, 1] * self.g * self.coef**2
        tv = -w[:, :2] * self.coef[:, None]
        return blocks, tt, tv
