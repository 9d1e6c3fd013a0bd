"""The same transcription written with CasADi and solved by IPOPT: the peer that the
tests and ``benchmarks/spacetime.py`` compare against (needs ``pip install casadi``).

Every constraint and the objective are built from the :class:`Transcription`'s own
matrices and scales; only the row functions (dynamics, points) are rewritten as CasADi
expressions, so both solvers see one and the same nonlinear program in the same scaled
variables.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from animkit.spacetime.model import PointSet
from animkit.spacetime.transcription import Transcription

__all__ = ["IpoptResult", "IpoptSolver", "solve_ipopt"]


@dataclass
class IpoptResult:
    """What IPOPT returned: scaled x, iterations, seconds (wall; cpu_seconds of this
    process), objective (scaled), violation,
    and IPOPT's return status."""

    x: NDArray[np.float64]
    iterations: int
    seconds: float
    objective: float
    violation: float
    status: str
    success: bool
    cpu_seconds: float = 0.0


def _dm(a: sp.spmatrix) -> Any:
    import casadi as ca

    c = sp.csc_matrix(a)
    c.sort_indices()
    spar = ca.Sparsity(c.shape[0], c.shape[1], c.indptr.tolist(), c.indices.tolist())
    return ca.DM(spar, c.data.tolist())


def _points(ca: Any, pts: PointSet, p: Any, v: Any) -> tuple[Any, Any]:
    """Positions (2Q) and velocities (2Q) of a point set as CasADi column vectors."""
    phi = pts.term_phi0 + ca.mtimes(pts.term_sel, p)
    rate = ca.mtimes(pts.term_sel, v)
    pos, vel = [], []
    for q in range(pts.count):
        x = pts.const[q] + ca.mtimes(pts.lin[q], p)
        dx = ca.mtimes(pts.lin[q], v)
        for t in np.flatnonzero(pts.incidence[q]):
            c, s = ca.cos(phi[t]), ca.sin(phi[t])
            a = pts.term_vec[t]
            ea = pts.term_vec_e[t]
            x = x + ca.vertcat(c * a[0] + s * a[1], -s * a[0] + c * a[1])
            dx = dx + ca.vertcat(c * ea[0] + s * ea[1], -s * ea[0] + c * ea[1]) * rate[t]
        pos.append(x)
        vel.append(dx)
    return ca.vertcat(*pos), ca.vertcat(*vel)


def _row_function(ca: Any, tr: Transcription) -> Any:
    """Y(z) for one row, by Lagrange's equations on the CasADi graph."""
    P, ncp = tr.P, tr.ncp
    z = ca.SX.sym("z", tr.nz)
    p, v, a = z[:P], z[P : 2 * P], z[2 * P : 3 * P]
    f = z[3 * P :]
    model = tr.model
    com, comv = _points(ca, model.coms, p, v)
    spin = ca.mtimes(model.body_sel, v)
    ke = 0.0
    pe = 0.0
    for b in range(len(model.masses)):
        vb = comv[2 * b : 2 * b + 2]
        ke += 0.5 * model.masses[b] * ca.dot(vb, vb) + 0.5 * model.inertias[b] * spin[b] ** 2
        pe += model.masses[b] * model.gravity * com[2 * b + 1]
    dl_dv = ca.gradient(ke, v)
    tau = ca.jtimes(dl_dv, p, v) + ca.jtimes(dl_dv, v, a) - ca.gradient(ke - pe, p)
    cpos, _ = _points(ca, tr.contact_points, p, v)
    if ncp:
        tau = tau - ca.mtimes(ca.jacobian(cpos, p).T, f)
    pos, _ = _points(ca, tr.points, p, v)
    _, cvel = _points(ca, tr.contact_points, p, v)
    parts = [tau, pos] + ([cvel] if ncp else []) + [v]
    return ca.Function("row", [z], [ca.vertcat(*parts)])


def _laws_function(ca: Any, tr: Transcription) -> Any:
    """(C, V, L) of one row (p, v): centre of mass, its velocity, angular momentum."""
    P = tr.P
    p, v = ca.SX.sym("p", P), ca.SX.sym("v", P)
    model = tr.model
    com, comv = _points(ca, model.coms, p, v)
    M = float(model.total_mass)
    C = sum(model.masses[b] * com[2 * b : 2 * b + 2] for b in range(len(model.masses))) / M
    V = sum(model.masses[b] * comv[2 * b : 2 * b + 2] for b in range(len(model.masses))) / M
    L = -M * (C[1] * V[0] - C[0] * V[1])
    for b in range(len(model.masses)):
        c, u = com[2 * b : 2 * b + 2], comv[2 * b : 2 * b + 2]
        L = L + model.masses[b] * (c[1] * u[0] - c[0] * u[1])
    L = L + ca.dot(ca.DM(model.inertias @ model.body_sel), v)
    return ca.Function("laws", [p, v], [ca.vertcat(C, V, L)])


def _flight_residuals(ca: Any, tr: Transcription, Zm: Any, xu: Any, T: Any) -> Any:
    """The flight laws (see :mod:`animkit.spacetime._flight`) on the CasADi graph."""
    fl, P = tr.flight, tr.P
    laws = _laws_function(ca, tr)
    com, ang, vel = [], [], []
    for i, r in enumerate(fl.rows):
        val = laws(Zm[:P, int(r)], Zm[P : 2 * P, int(r)])
        u = [xu[int(c)] for c in fl.cols[fl.flight[i]]]
        s = fl.coef[i] * T[int(fl.phase[i])]
        com += [val[0] - u[0] - u[2] * s, val[1] - u[1] - u[3] * s + 0.5 * fl.g * s * s]
        ang.append(val[4] - u[4])
        if fl.coef[i] == 0.0:
            vel += [val[2] - u[2], val[3] - u[3]]
    return ca.vertcat(*com, *ang, *vel)


class IpoptSolver:
    """The transcription's NLP built once as a CasADi graph with IPOPT behind it; call
    :meth:`solve` for every start (the graph build is the slow part)."""

    def __init__(
        self,
        tr: Transcription,
        tolerance: float = 1e-6,
        constraint_tolerance: float = 1e-8,
        max_iterations: int = 500,
        print_level: int = 0,
        mu_init: float = 0.1,
    ) -> None:
        import casadi as ca

        self.tr = tr
        nlp = _nlp(ca, tr)
        opts: dict[str, Any] = {
            "ipopt.tol": tolerance,
            "ipopt.constr_viol_tol": constraint_tolerance,
            "ipopt.max_iter": max_iterations,
            "ipopt.print_level": print_level,
            "ipopt.mu_init": mu_init,
            "print_time": False,
            "ipopt.sb": "yes",
        }
        self.solver = ca.nlpsol("spacetime", "ipopt", nlp, opts)
        self.lbg = np.zeros(tr.m_eq + tr.m_in)
        self.ubg = np.concatenate([np.zeros(tr.m_eq), np.full(tr.m_in, np.inf)])

    def solve(self, x0: NDArray[np.float64]) -> IpoptResult:
        """Solve from scaled x0 (n,)."""
        tr, solver = self.tr, self.solver
        t0, c0 = time.perf_counter(), time.process_time()
        out = solver(x0=x0, lbg=self.lbg, ubg=self.ubg)
        seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
        stats = solver.stats()
        x = np.asarray(out["x"]).reshape(-1)
        _, cv, gv = tr.functions(x)
        viol = float(max(np.abs(cv).max(initial=0.0), np.maximum(-gv, 0.0).max(initial=0.0)))
        return IpoptResult(
            x,
            int(stats["iter_count"]),
            seconds,
            float(out["f"]),
            viol,
            str(stats["return_status"]),
            bool(stats["success"]),
            cpu,
        )


def solve_ipopt(tr: Transcription, x0: NDArray[np.float64], **options: Any) -> IpoptResult:
    """Solve the transcription with IPOPT (exact Hessian from CasADi's AD) from scaled x0;
    ``options`` as :class:`IpoptSolver` takes them (tolerance, constraint_tolerance,
    max_iterations, print_level, mu_init: IPOPT's first barrier parameter, default 0.1)."""
    return IpoptSolver(tr, **options).solve(x0)


def _nlp(ca: Any, tr: Transcription) -> dict[str, Any]:
    """The NLP of the transcription on the CasADi graph: x, f, g (equalities first)."""
    n = tr.n
    xs = ca.SX.sym("x", n)
    xu = xs * tr.D
    R, nz = tr.R, tr.nz
    zflat = ca.SX.zeros(R * nz)
    idx = np.flatnonzero(tr.mask.reshape(-1))
    for k, i in enumerate(idx):
        zflat[int(i)] = xu[k]
    Zm = ca.reshape(zflat, nz, R)  # column r is row r
    row = _row_function(ca, tr)
    Ym = row.map(R)(Zm)  # (nY, R)
    yflat = ca.reshape(Ym, R * tr.nY, 1)
    T = xu[tr.nzv : tr.nzv + tr.nT]
    nint = np.array(tr.nint, dtype=np.float64)
    hrow = ca.vertcat(*[T[int(ph)] / nint[ph] for ph in tr.row_phase])
    hcol = ca.vertcat(*[T[int(ph)] / nint[ph] for ph in tr.col_phase])
    P = tr.P
    act = tr.model.actuated.astype(np.float64)
    tau = Ym[:P, :] * act
    phi = tr.prob.effort * ca.sum1(tau**2)
    if tr.prob.power > 0:
        phi = phi + tr.prob.power * ca.sum1((tau * Ym[-P:, :]) ** 2)
    obj = ca.dot(hrow * tr.row_weight, phi.T) / tr.f_scale
    obj = obj + 0.5 * ca.dot(xs, ca.mtimes(_dm(tr.force_reg), xs))
    A0, A1, A2 = (_dm(a) for a in tr.col_A)
    col = ca.mtimes(A0, xu) + hcol * ca.mtimes(A1, xu) + hcol**2 * ca.mtimes(A2, xu)
    c_parts = [
        col,
        ca.mtimes(_dm(tr.lin_A), xu) - tr.lin_b,
        ca.mtimes(_dm(tr.ey_A), yflat) - tr.ey_b,
    ]
    if tr.flight.m:
        c_parts.append(_flight_residuals(ca, tr, Zm, xu, T))
    c = ca.vertcat(*c_parts) / tr.c_scale
    g_parts = [ca.mtimes(_dm(tr.gl_A), xu) - tr.gl_b, ca.mtimes(_dm(tr.gy_A), yflat) - tr.gy_b]
    if tr.obs_row.size:
        base = tr.P + 2 * tr.obs_q
        px = ca.vertcat(*[Ym[int(b), int(r)] for b, r in zip(base, tr.obs_row, strict=True)])
        pz = ca.vertcat(*[Ym[int(b) + 1, int(r)] for b, r in zip(base, tr.obs_row, strict=True)])
        g_parts.append((px - tr.obs_c[:, 0]) ** 2 + (pz - tr.obs_c[:, 1]) ** 2 - tr.obs_r**2)
    g = ca.vertcat(*g_parts) / tr.g_scale
    return {"x": xs, "f": obj, "g": ca.vertcat(c, g)}
