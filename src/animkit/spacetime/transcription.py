"""Direct collocation of a spacetime problem: the nonlinear program the solver sees.

Every phase is cut into n intervals of length h = T / n (T, the phase duration, is a
variable). On each interval the acceleration a(t) is the quadratic through its values at
the two knots and the midpoint; the rate and the pose are its exact integrals, so the
collocation rows

    v_m  = v_k + h (5 a_k + 8 a_m - a_k1) / 24
    v_k1 = v_k + h (a_k + 4 a_m + a_k1) / 6
    p_m  = p_k + h v_k / 2 + h^2 (7 a_k + 6 a_m - a_k1) / 96
    p_k1 = p_k + h v_k + h^2 (a_k + 2 a_m) / 6

make p(t) a C2 piecewise quartic (Hermite-Simpson for the second-order system). At every
knot and midpoint ("row") the equations of motion hold: tau = ID(p, v, a) - J_c^T f with
tau = 0 on the unactuated root. Rows carry z = (p, v, a, f) with f the contact forces of
the phase's active contacts; phases meet with p and v continuous (a and f may jump).

The effort integral is Simpson's rule on each interval. Internally every quantity is made
dimensionless by the figure's length L, mass M and time sqrt(L / g), so the solver's
tolerances mean the same for a lamp and a giant.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from animkit.spacetime._assembly import Assembler
from animkit.spacetime._flight import FlightLaws
from animkit.spacetime._objective import hessian_pairs, objective_terms
from animkit.spacetime._rows import (
    gauss_newton_kernel,
    hessian_kernel,
    point_tables,
    rows_kernel,
    rows_numpy,
    values_kernel,
)
from animkit.spacetime._sparse import Triplets
from animkit.spacetime.problem import Problem

__all__ = ["Transcription"]

Array = NDArray[Any]


class Transcription:
    """The collocation NLP of a :class:`~animkit.spacetime.Problem` (scaled variables).

    ``functions(x)`` gives (objective, equalities c, inequalities g >= 0);
    ``derivatives(x)`` their gradient and sparse Jacobians; ``hessian(x, y, z)`` the sparse
    Hessian of f + y.c - z.g. ``x`` is the scaled variable vector of length ``n``.
    """

    def __init__(self, prob: Problem) -> None:
        self.prob = prob
        model = prob.model
        self.model = model
        sk = prob.skeleton
        P = self.P = model.dof
        phases = prob.phases()
        nint = prob.knots_per_phase()
        self.phases, self.nint = phases, nint
        contacts = prob.contacts
        # contact points, globally numbered
        cp_contact, cp_joint, cp_off = [], [], []
        for ci, c in enumerate(contacts):
            for pt in c.points:
                cp_contact.append(ci)
                cp_joint.append(sk.joint_index(c.joint))
                cp_off.append((pt[0], pt[2]))
        self.ncp = ncp = len(cp_contact)
        self.contact_points = model.point_set(cp_joint, np.array(cp_off).reshape(-1, 2))
        nz = self.nz = 3 * P + 2 * ncp
        # points tracked in Y: clearance points, then contact points, then target points
        qj = [j for j, _ in prob.clearance_points]
        qo = [o for _, o in prob.clearance_points]
        self.q_clear = list(range(len(qj)))
        self.q_contact = list(range(len(qj), len(qj) + ncp))
        qj += cp_joint
        qo += cp_off
        self.q_target: dict[int, int] = {}
        for ti, t in enumerate(prob.targets):
            if t.kind == "position":
                self.q_target[ti] = len(qj)
                qj.append(t.joint)
                qo.append(t.point)
        self.points = model.point_set(qj, np.array(qo).reshape(-1, 2))
        Q = self.Q = len(qj)
        self.qv = 2 * ncp  # contact point velocities follow the positions in Y
        self.nY = nY = 2 * P + 2 * Q + self.qv

        # scales: length, mass, time
        reach = np.abs(model.coms.term_vec).sum(-1)
        length = max(float(reach.max(initial=0.0)), 1e-3)
        if self.points.count:
            pts = self.points.positions(sk.rest)
            length = max(length, float(np.ptp(pts, axis=0).max(initial=0.0)))
        self.L, self.M = length, model.total_mass
        self.g = model.gravity if model.gravity > 0 else 9.81
        self.ts = math.sqrt(self.L / self.g)
        unit_p = np.where(model.root_translation, self.L, 1.0)
        self.unit_p = unit_p
        self.unit_f = self.M * self.g
        unit_tau = np.where(model.root_translation, self.M * self.g, self.M * self.g * self.L)
        self.unit_tau = unit_tau
        self.f_scale = (self.M * self.g * self.L) ** 2 * self.ts

        # rows
        row_phase: list[int] = []
        row_local: list[int] = []
        self.phase_row0: list[int] = []
        for ph, n in enumerate(nint):
            self.phase_row0.append(len(row_phase))
            row_phase += [ph] * (2 * n + 1)
            row_local += list(range(2 * n + 1))
        self.R = R = len(row_phase)
        self.row_phase = np.array(row_phase)
        self.row_local = np.array(row_local)
        nint_a = np.array(nint, dtype=np.float64)
        # Simpson weights per row, in units of h
        w = np.where(self.row_local % 2 == 1, 4.0 / 6.0, 2.0 / 6.0)
        ends = (self.row_local == 0) | (self.row_local == 2 * nint_a[self.row_phase])
        self.row_weight = np.where(ends, 1.0 / 6.0, w)

        # variables: masked row entries, then phase durations
        mask = np.zeros((R, nz), dtype=bool)
        mask[:, : 3 * P] = True
        active_cp = np.zeros((R, ncp), dtype=bool)
        for r in range(R):
            act = phases[row_phase[r]][2]
            for k in range(ncp):
                if cp_contact[k] in act:
                    active_cp[r, k] = True
                    mask[r, 3 * P + 2 * k : 3 * P + 2 * k + 2] = True
        self.active_cp = active_cp
        self.mask = mask
        vi = -np.ones((R, nz), dtype=np.int64)
        vi[mask] = np.arange(int(mask.sum()))
        self.var_index = vi
        self.nzv = int(mask.sum())
        self.nT = len(phases)
        # flights: the conservation laws replace the root's equations of motion
        self.flight = FlightLaws(self, self.nzv + self.nT)
        self.n = n_all = self.nzv + self.nT + self.flight.nvar
        tcol = self.nzv  # first phase-duration column
        zunit = np.concatenate(
            [unit_p, unit_p / self.ts, unit_p / self.ts**2, np.full(2 * ncp, self.unit_f)]
        )
        dz = np.broadcast_to(zunit, (R, nz))[mask]
        self.D = np.concatenate([dz, np.full(self.nT, self.ts), self.flight.D])

        def zi(r: int, block: int, j: int) -> int:
            return int(vi[r, block * P + j])

        # collocation (linear in z with h-dependent coefficients); in flight the root's
        # acceleration bubbles (see animkit.spacetime._flight) add to the integrals
        col: list[Triplets] = [Triplets(), Triplets(), Triplets()]
        col_phase: list[int] = []
        for ph, n in enumerate(nint):
            r0 = self.phase_row0[ph]
            for i in range(n):
                k, m, k1 = r0 + 2 * i, r0 + 2 * i + 1, r0 + 2 * i + 2
                for j in range(P):
                    pk, pm, pk1 = zi(k, 0, j), zi(m, 0, j), zi(k1, 0, j)
                    vk, vm, vk1 = zi(k, 1, j), zi(m, 1, j), zi(k1, 1, j)
                    ak, am, ak1 = zi(k, 2, j), zi(m, 2, j), zi(k1, 2, j)
                    su, sv = unit_p[j], unit_p[j] / self.ts
                    rows = [
                        (
                            [(vm, 1.0), (vk, -1.0)],
                            [(ak, -5 / 24), (am, -8 / 24), (ak1, 1 / 24)],
                            [],
                            sv,
                        ),
                        (
                            [(vk1, 1.0), (vk, -1.0)],
                            [(ak, -1 / 6), (am, -4 / 6), (ak1, -1 / 6)],
                            [],
                            sv,
                        ),
                        (
                            [(pm, 1.0), (pk, -1.0)],
                            [(vk, -0.5)],
                            [(ak, -7 / 96), (am, -6 / 96), (ak1, 1 / 96)],
                            su,
                        ),
                        ([(pk1, 1.0), (pk, -1.0)], [(vk, -1.0)], [(ak, -1 / 6), (am, -2 / 6)], su),
                    ]
                    for q, extra in enumerate(self.flight.collocation_terms(ph, i, j)):
                        rows[q][1 if q < 2 else 2].extend(extra)  # h and h^2 terms
                    for e0, e1, e2, s in rows:
                        col[0].row(e0, scale=s)
                        col[1].row(e1, scale=s)
                        col[2].row(e2, scale=s)
                        col_phase.append(ph)
        self.col_A = [t.matrix(n_all) for t in col]
        self.col_phase = np.array(col_phase, dtype=np.int64)
        self.col_scale = np.array(col[0].scale)

        # linear equalities: continuity, pose and velocity targets, timing
        lin = Triplets()
        for ph in range(len(nint) - 1):
            a_end = self.phase_row0[ph + 1] - 1
            b0 = self.phase_row0[ph + 1]
            for block in (0, 1):
                for j in range(P):
                    s = unit_p[j] / self.ts**block
                    lin.row([(zi(a_end, block, j), 1.0), (zi(b0, block, j), -1.0)], scale=s)
        self.target_rows: list[int] = []
        for t in prob.targets:
            r = self.row_at(t.time)
            self.target_rows.append(r)
            if t.kind in ("pose", "velocity"):
                block = 0 if t.kind == "pose" else 1
                for j, v in zip(t.params, t.values, strict=True):
                    s = unit_p[j] / self.ts**block
                    lin.row([(zi(r, block, int(j)), 1.0)], rhs=float(v), scale=s)
        spans = [b - a for a, b, _ in phases]
        if prob.free_timing:
            lin.row([(tcol + i, 1.0) for i in range(self.nT)], rhs=prob.duration, scale=self.ts)
        else:
            for i, s in enumerate(spans):
                lin.row([(tcol + i, 1.0)], rhs=s, scale=self.ts)
        self.lin_A = lin.matrix(n_all)
        self.lin_b = np.array(lin.b)
        self.lin_scale = np.array(lin.scale)

        # equalities linear in Y: root dynamics, contacts, position targets
        ey = Triplets()
        root = np.flatnonzero(model.root_params)
        for r in range(R):
            for jr in root:
                ey.row([(r * nY + int(jr), 1.0)], scale=float(unit_tau[jr]))
        qy = P  # first point coordinate in Y
        for ph, (_, _, act) in enumerate(phases):
            r0 = self.phase_row0[ph]
            qvel = P + 2 * Q
            for ci in act:
                ks = [k for k in range(ncp) if cp_contact[k] == ci]
                # a rigid body is held by x of its first point and z of its first and last
                held = [(ks[0], 0), (ks[0], 1)] + ([(ks[-1], 1)] if len(ks) > 1 else [])
                height = contacts[ci].height
                # held at the knots and the first midpoint, at rest at the knots: this
                # pins the point at every collocation row without a redundant equation
                for k, d in held:
                    q = self.q_contact[k]
                    for r in range(r0, r0 + 2 * nint[ph] + 1, 2):
                        ey.row([(r * nY + qvel + 2 * k + d, 1.0)], scale=self.L / self.ts)
                    held_rows = [r0, r0 + 1, *range(r0 + 2, r0 + 2 * nint[ph] + 1, 2)]
                    for i, r in enumerate(held_rows):
                        if d == 1:
                            ey.row([(r * nY + qy + 2 * q + 1, 1.0)], rhs=height, scale=self.L)
                        elif i > 0:  # x stays where it was at the previous held row
                            prev = held_rows[i - 1]
                            ey.row(
                                [(r * nY + qy + 2 * q, 1.0), (prev * nY + qy + 2 * q, -1.0)],
                                scale=self.L,
                            )
        for ti, q in self.q_target.items():
            t = prob.targets[ti]
            r = self.target_rows[ti]
            for d in t.params:
                ey.row([(r * nY + qy + 2 * q + d, 1.0)], rhs=float(t.values[d]), scale=self.L)
        self.ey_A = ey.matrix(R * nY)
        self.ey_b = np.array(ey.b)
        self.ey_scale = np.array(ey.scale)

        # inequalities linear in x: friction cone, joint limits, phase durations
        gl = Triplets()
        for r in range(R):
            for k in range(ncp):
                if not active_cp[r, k]:
                    continue
                mu = contacts[cp_contact[k]].friction
                fx, fz = int(vi[r, 3 * P + 2 * k]), int(vi[r, 3 * P + 2 * k + 1])
                gl.row([(fz, 1.0)], scale=self.unit_f)
                gl.row([(fz, mu), (fx, -1.0)], scale=self.unit_f)
                gl.row([(fz, mu), (fx, 1.0)], scale=self.unit_f)
            for j in range(P):
                if math.isfinite(sk.lower[j]):
                    gl.row([(zi(r, 0, j), 1.0)], rhs=float(sk.lower[j]), scale=unit_p[j])
                if math.isfinite(sk.upper[j]):
                    gl.row([(zi(r, 0, j), -1.0)], rhs=-float(sk.upper[j]), scale=unit_p[j])
        # f is quadratic on each interval, (f_k, 2 f_m - (f_k + f_k1) / 2, f_k1) its Bernstein
        # coefficients: with the middle one in the cone too, the cone holds between the rows
        for ph, nph in enumerate(nint):
            r0 = self.phase_row0[ph]
            for i, kc in itertools.product(range(nph), np.flatnonzero(active_cp[r0])):
                mu = contacts[cp_contact[kc]].friction
                bx, bz = (vi[r0 + 2 * i : r0 + 2 * i + 3, 3 * P + 2 * kc + d] for d in (0, 1))
                for sgn in (-1.0, 1.0):
                    ent = [(int(v), mu * b) for v, b in zip(bz, (-0.5, 2.0, -0.5), strict=True)]
                    ent += [(int(v), sgn * b) for v, b in zip(bx, (-0.5, 2.0, -0.5), strict=True)]
                    gl.row(ent, scale=self.unit_f)
        if prob.free_timing:
            for i in range(self.nT):
                lo = max(prob.min_phase, prob.timing_range[0] * spans[i])
                gl.row([(tcol + i, 1.0)], rhs=lo, scale=self.ts)
                gl.row([(tcol + i, -1.0)], rhs=-prob.timing_range[1] * spans[i], scale=self.ts)
        self.gl_A = gl.matrix(n_all)
        self.gl_b = np.array(gl.b)
        self.gl_scale = np.array(gl.scale)

        # inequalities linear in Y: clearance above the ground, torque limits
        gy = Triplets()
        contact_joints = {
            ph: {sk.joint_index(contacts[c].joint) for c in act}
            for ph, (_, _, act) in enumerate(phases)
        }
        for r in range(R):
            ph = int(row_phase[r])
            for q, (j, _) in enumerate(prob.clearance_points):
                if j in contact_joints[ph]:
                    continue
                gy.row([(r * nY + qy + 2 * q + 1, 1.0)], scale=self.L)
            for k in range(ncp):
                c = contacts[cp_contact[k]]
                first_last = k in (
                    cp_contact.index(cp_contact[k]),
                    len(cp_contact) - 1 - cp_contact[::-1].index(cp_contact[k]),
                )
                if not active_cp[r, k] or not first_last:
                    gy.row(
                        [(r * nY + qy + 2 * self.q_contact[k] + 1, 1.0)],
                        rhs=c.height if active_cp[r, k] else 0.0,
                        scale=self.L,
                    )
            if prob.torque_limit is not None:
                for ja in np.flatnonzero(model.actuated):
                    j = int(ja)
                    lim = float(prob.torque_limit[j])
                    if math.isfinite(lim):
                        gy.row([(r * nY + int(j), -1.0)], rhs=-lim, scale=float(unit_tau[j]))
                        gy.row([(r * nY + int(j), 1.0)], rhs=-lim, scale=float(unit_tau[j]))
        self.gy_A = gy.matrix(R * nY)
        self.gy_b = np.array(gy.b)
        self.gy_scale = np.array(gy.scale)

        # obstacles: (x - cx)^2 + (z - cz)^2 - r^2 >= 0 for clearance points
        obs = [
            (r, q, o)
            for r in range(R)
            for o in prob.obstacles
            for q in self.q_clear + self.q_contact
        ]
        self.obs_row = np.array([o[0] for o in obs], dtype=np.int64)
        self.obs_q = np.array([o[1] for o in obs], dtype=np.int64)
        self.obs_c = np.array([o[2].center for o in obs]).reshape(-1, 2)
        self.obs_r = np.array([o[2].radius for o in obs])
        self.m_eq = self.col_A[0].shape[0] + self.lin_A.shape[0] + self.ey_A.shape[0]
        self.m_eq += self.flight.m
        self.m_in = self.gl_A.shape[0] + self.gy_A.shape[0] + len(obs)
        fl = self.flight
        self.c_scale = np.concatenate([self.col_scale, self.lin_scale, self.ey_scale, fl.scale])
        self.g_scale = np.concatenate([self.gl_scale, self.gy_scale, np.full(len(obs), self.L**2)])
        # Jacobian pattern of Y in x: row r*nY + i, columns var_index[r, mask]
        cols_r = [vi[r, mask[r]] for r in range(R)]
        counts = np.array([c.size for c in cols_r])
        self._jy_indices = np.concatenate([np.tile(c, nY) for c in cols_r]).astype(np.int32)
        self._jy_indptr = np.concatenate([[0], np.cumsum(np.repeat(counts, nY))]).astype(np.int32)
        self._jy_select = [np.flatnonzero(mask[r]) for r in range(R)]
        rn = np.arange(nY)[:, None] * nz
        flat = [(r * nY * nz + rn + self._jy_select[r][None, :]).ravel() for r in range(R)]
        self._jy_flat = np.concatenate(flat)
        # The tangential forces of one body's points on a flat ground act only through
        # their sum, so their split is free: a quadratic on the spread about the mean
        # (zero for an equal split) makes it unique without touching the motion.
        spread = Triplets()
        for r in range(R):
            for ci in range(len(contacts)):
                ks = [k for k in range(ncp) if cp_contact[k] == ci and active_cp[r, k]]
                for k in ks if len(ks) > 1 else []:
                    spread.row(
                        [(int(vi[r, 3 * P + 2 * m]), float(m == k) - 1.0 / len(ks)) for m in ks]
                    )
        Cs = spread.matrix(n_all)
        self.force_reg = (Cs.T @ Cs / R).tocsr()
        if prob.smoothness > 0:
            # smoothness * sum over rows of Simpson weight x (scaled acceleration)^2
            acc = vi[:, 2 * P : 3 * P]
            wts = np.repeat(self.row_weight / nint_a[self.row_phase], P)
            diag = np.zeros(n_all)
            np.add.at(diag, acc.reshape(-1), 2.0 * prob.smoothness * wts)
            self.force_reg = (self.force_reg + sp.diags(diag)).tocsr()
        # Hessian blocks: (row, column) in x of every variable pair of one collocation row
        hr_l, hc_l, hs_l = [], [], []
        for r in range(R):
            sel = np.flatnonzero(mask[r])
            idx = vi[r, sel]
            hr_l.append(np.repeat(idx, idx.size))
            hc_l.append(np.tile(idx, idx.size))
            hs_l.append((r * nz * nz + sel[:, None] * nz + sel[None, :]).reshape(-1))
        self._hess_pattern = (np.concatenate(hr_l), np.concatenate(hc_l), np.concatenate(hs_l))
        #: where each variable lies in time (its row; phase durations last): the solver
        #: orders the KKT system by it, which makes it banded
        self.variable_time = np.concatenate(
            [
                np.broadcast_to(np.arange(R)[:, None], (R, nz))[mask],
                np.full(self.nT, np.inf),
                self.flight.time,
            ]
        ).astype(np.float64)
        self._kernel_model = (
            point_tables(model.coms),
            np.asarray(model.masses, dtype=np.float64),
            np.asarray(model.inertias, dtype=np.float64),
            np.ascontiguousarray(model.body_sel, dtype=np.float64),
            float(model.gravity),
            point_tables(self.contact_points),
            point_tables(self.points),
        )
        self._cache_key: bytes | None = None
        self._jy_cache: tuple[Array, sp.csr_matrix] | None = None
        self._assembly = Assembler(self)
        self._hy_pairs = hessian_pairs(self)
        self._cache: tuple[Array, Array] | None = None
        self._vcache_key: bytes | None = None
        self._vcache: Array | None = None
        self.spans0 = np.array(spans)

    # --- layout helpers -----------------------------------------------------------------------

    def row_at(self, t: float) -> int:
        """The knot row nearest to time t (at the initial phase times)."""
        for ph, (a, b, _) in enumerate(self.phases):
            if a - 1e-12 <= t <= b + 1e-12:
                n = self.nint[ph]
                k = round((t - a) / (b - a) * n)
                return self.phase_row0[ph] + 2 * min(max(k, 0), n)
        return self.R - 1

    def unscale(self, x: Array) -> tuple[Array, Array]:
        """Rows z (R, nz) in physical units and phase durations (nT,) s from scaled x."""
        xu = x * self.D
        Z = np.zeros((self.R, self.nz))
        Z[self.mask] = xu[: self.nzv]
        return Z, xu[self.nzv : self.nzv + self.nT]

    def scale(self, Z: Array, T: Array) -> Array:
        """Scaled x from rows (R, nz) and phase durations (nT,); the flights' unknowns
        (parabola and angular momentum) fitted to the rows (see FlightLaws.unknowns)."""
        Zf = np.where(self.mask, Z, 0.0)
        return np.concatenate([Z[self.mask], T, self.flight.unknowns(Zf, T)]) / self.D

    def row_h(self, T: Array) -> Array:
        return T[self.row_phase] / np.array(self.nint)[self.row_phase]

    # --- row functions --------------------------------------------------------------------

    def rows(self, Z: Array) -> tuple[Array, Array]:
        """Y (..., nY) = (tau, point positions, contact point velocities, v) and dY/dz
        (..., nY, nz) for rows z (..., nz), by the compiled kernel."""
        lead = Z.shape[:-1]
        Zf = np.ascontiguousarray(Z.reshape(-1, self.nz))
        Y = np.zeros((Zf.shape[0], self.nY), dtype=Zf.dtype)
        dY = np.zeros((Zf.shape[0], self.nY, self.nz), dtype=Zf.dtype)
        rows_kernel(Zf, self.P, *self._kernel_model, Y, dY)
        return Y.reshape(*lead, self.nY), dY.reshape(*lead, self.nY, self.nz)

    def rows_reference(self, Z: Array) -> tuple[Array, Array]:
        """:meth:`rows` by numpy, through :class:`~animkit.spacetime.PlanarModel`."""
        return rows_numpy(self, Z)

    def _rows_at(self, x: Array) -> tuple[Array, Array, Array, Array]:
        key = x.tobytes()
        if key != self._cache_key or self._cache is None:
            Z, _ = self.unscale(x)
            self._cache = self.rows(Z)
            self._cache_key = key
        Z, T = self.unscale(x)
        return Z, T, *self._cache

    def _values_at(self, x: Array) -> tuple[Array, Array]:
        """T and Y at scaled x without dY (the rows' full evaluation when cached)."""
        key = x.tobytes()
        Z, T = self.unscale(x)
        if key == self._cache_key and self._cache is not None:
            return T, self._cache[0]
        if key != self._vcache_key or self._vcache is None:
            self._vcache, self._vcache_key = np.zeros((self.R, self.nY)), key
            values_kernel(np.ascontiguousarray(Z), self.P, *self._kernel_model, self._vcache)
        return T, self._vcache

    def _obstacle_values(self, Y: Array) -> tuple[Array, Array]:
        base = self.P + 2 * self.obs_q
        pts = np.stack([Y[self.obs_row, base], Y[self.obs_row, base + 1]], axis=-1)
        d = pts - self.obs_c
        return (d * d).sum(-1) - self.obs_r**2, d

    def _obstacle_matrix(self, d: Array) -> sp.csr_matrix:
        m = d.shape[0]
        base = self.obs_row * self.nY + self.P + 2 * self.obs_q
        rows = np.repeat(np.arange(m), 2)
        cols = np.stack([base, base + 1], axis=-1).reshape(-1)
        return sp.csr_matrix((2.0 * d.reshape(-1), (rows, cols)), shape=(m, self.R * self.nY))

    def _jy(self, dY: Array) -> sp.csr_matrix:
        if self._jy_cache is not None and self._jy_cache[0] is dY:
            return self._jy_cache[1]
        data = dY.reshape(-1)[self._jy_flat]
        out = sp.csr_matrix(
            (data, self._jy_indices, self._jy_indptr), shape=(self.R * self.nY, self.n)
        )
        self._jy_cache = (dY, out)
        return out

    # --- the NLP ---------------------------------------------------------------------------

    def functions(self, x: Array) -> tuple[float, Array, Array]:
        """Scaled objective, equalities (m_eq,) and inequalities (m_in,) at scaled x."""
        T, Y = self._values_at(x)
        h = self.row_h(T)
        phi, _, _ = objective_terms(self, Y, value_only=True)
        f = float((h * self.row_weight * phi).sum()) / self.f_scale
        f += 0.5 * float(x @ (self._assembly.force_reg @ x))
        xu = x * self.D
        c, g = self._assembly.values(xu, T, Y)
        laws = self.flight.values(self.unscale(x)[0], T, xu)
        c = np.concatenate([c, laws / self.flight.scale])
        obs, _ = self._obstacle_values(Y)
        return f, c, np.concatenate([g, obs / self.g_scale[g.size :]])

    def derivatives(self, x: Array) -> tuple[Array, sp.csr_matrix, sp.csr_matrix]:
        """Scaled objective gradient (n,) and sparse Jacobians of c (m_eq, n) and g (m_in, n)."""
        Z, T, Y, dY = self._rows_at(x)
        xu = x * self.D
        JY = self._jy(dY)
        h = self.row_h(T)
        phi, gphi, _ = objective_terms(self, Y)
        wr = self.row_weight
        grad = JY.T @ ((h * wr)[:, None] * gphi).reshape(-1)
        nint = np.array(self.nint, dtype=np.float64)
        grad[self.nzv : self.nzv + self.nT] += np.bincount(self.row_phase, wr * phi, self.nT) / nint
        grad = grad * self.D / self.f_scale
        grad += self.force_reg @ x
        hc = T[self.col_phase] / nint[self.col_phase]
        _, A1, A2 = self.col_A
        dT = (A1 @ xu + 2.0 * hc * (A2 @ xu)) / nint[self.col_phase]
        _, d = self._obstacle_values(Y)
        laws = self.flight.jacobian(Z, T, xu)
        A, G = self._assembly.jacobians(hc, dT, JY.data, d, laws)
        return grad, A, G

    def hessian(self, x: Array, y: Array, z: Array) -> sp.csr_matrix:
        """Sparse Hessian (n, n) of f + y.c - z.g in scaled variables (y, z scaled too)."""
        Z, T, Y, dY = self._rows_at(x)
        xu = x * self.D
        R, nY, nz = self.R, self.nY, self.nz
        yu = y / self.c_scale * self.f_scale
        zu = z / self.g_scale * self.f_scale
        ncol, nlin = self.col_A[0].shape[0], self.lin_A.shape[0]
        y_col, _, y_ey, y_laws = np.split(yu, np.cumsum([ncol, nlin, self.ey_A.shape[0]]))
        ngl, ngy = self.gl_A.shape[0], self.gy_A.shape[0]
        z_gy, z_obs = zu[ngl : ngl + ngy], zu[ngl + ngy :]
        h = self.row_h(T)
        wr = self.row_weight
        _phi, gphi, hy = objective_terms(self, Y)
        _, d = self._obstacle_values(Y)
        asm = self._assembly
        omega = ((h * wr)[:, None] * gphi).reshape(-1) + asm.eyT @ y_ey - asm.gyT @ z_gy
        omega = (omega - self._obstacle_matrix(d).T @ z_obs).reshape(R, nY)
        hy *= (h * wr)[:, None]
        hi, hk, obs_pair = self._hy_pairs
        if z_obs.size:
            np.add.at(hy, (self.obs_row, obs_pair), -2.0 * z_obs)
            np.add.at(hy, (self.obs_row, obs_pair + 1), -2.0 * z_obs)
        # second derivatives of omega . Y(z), in closed form, compiled
        blocks = np.empty((R, nz, nz))
        hessian_kernel(
            np.ascontiguousarray(Z),
            np.ascontiguousarray(omega),
            self.P,
            *self._kernel_model,
            blocks,
        )
        gauss_newton_kernel(dY, hi, hk, hy, blocks)
        _, _, hsel = self._hess_pattern
        # phase durations: collocation is bilinear in h, the effort linear in h
        nint = np.array(self.nint, dtype=np.float64)
        hc = T[self.col_phase] / nint[self.col_phase]
        asm = self._assembly
        wcol = y_col / nint[self.col_phase]
        csel, rsel = asm.col_sel, asm.row_sel  # (nT, ncol), (nT, R) phase indicators
        gw = (rsel * (wr / nint[self.row_phase]))[:, :, None] * gphi[None]
        cross = (
            asm.A1T @ (csel * wcol).T
            + asm.A2T @ (csel * (2.0 * hc * wcol)).T
            + self._jy(dY).T @ gw.reshape(self.nT, -1).T
        ).T
        tt = 2.0 * (csel @ (y_col * (self.col_A[2] @ xu))) / nint**2
        laws = self.flight.hessian(Z, y_laws) if self.flight.m else None
        return asm.hessian(blocks.reshape(-1)[hsel], cross, tt, laws)
