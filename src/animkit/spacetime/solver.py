"""A sparse primal-dual interior-point SQP for the collocation NLP.

    minimize f(x)  subject to  c(x) = 0,  g(x) >= 0

Each iteration is one Newton (SQP) step on the barrier problem with slacks s > 0:
the KKT system

    [ H + G^T (Z/S) G + dw I   A^T  ] [dx]   [ -r_d + G^T (r_c - Z r_g) / S ]
    [ A                       -dc I ] [dy] = [ -c                           ]

(H the Hessian of the Lagrangian f + y.c - z.g, exact to rounding) keeps one sparsity
pattern for the whole solve; it is factored by a compiled sparse LDL^T with diagonal
pivots (:mod:`animkit.spacetime._ldl`, minimum-degree order computed once), so the signs
of D give its inertia, and the Hessian is shifted until the inertia is right (n
positive, m_eq negative). Steps keep s and z inside the positive orthant (fraction to
the boundary) and are accepted by a filter line search on (violation, barrier
objective), with second-order corrections of a rejected full step (a step cut below
``ALPHA_MIN`` of the longest allowed clears the filter instead); the barrier parameter
falls superlinearly once the barrier problem is solved well enough. Near the end,
least-norm projections polish the equalities.

The KKT residual is the scaled optimality error of the primal-dual point (dual
infeasibility scaled by the multipliers' size, as IPOPT scales it; primal infeasibility;
complementarity), so a tolerance here means what it means to IPOPT.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from animkit.spacetime._ldl import SparseLDL

__all__ = ["NLP", "SolverOptions", "SolverResult", "interior_point"]

Array = NDArray[Any]
#: the line search gives up (forgets the filter and takes a short step) once the step is
#: this fraction of the longest one the slacks allow: a filter full of early, far-off
#: points otherwise blocks every step for many iterations
ALPHA_MIN = 3e-3


class NLP(Protocol):
    """What the solver needs of a problem (a :class:`Transcription` is one)."""

    n: int
    m_eq: int
    m_in: int

    def functions(self, x: Array) -> tuple[float, Array, Array]: ...

    def derivatives(self, x: Array) -> tuple[Array, sp.csr_matrix, sp.csr_matrix]: ...

    def hessian(self, x: Array, y: Array, z: Array) -> sp.csr_matrix: ...


@dataclass(frozen=True)
class SolverOptions:
    """Settings of :func:`interior_point`.

    Attributes:
        max_iterations: Newton steps at most.
        tolerance: KKT residual (scaled optimality error) to stop at.
        constraint_tolerance: largest equality or inequality violation accepted at the end
            (in the problem's scaled units).
        mu_init: initial barrier parameter.
        centred: start the inequality multipliers on the central path, z = mu / s;
            by default z = sqrt(mu / s), which weighs the slack constraints less.
    """

    max_iterations: int = 200
    tolerance: float = 1e-6
    constraint_tolerance: float = 1e-8
    mu_init: float = 0.1
    centred: bool = False


@dataclass
class SolverResult:
    """The final primal-dual point and how the solve went.

    Attributes:
        x, y, z, s: variables (n,), equality multipliers (m_eq,), inequality multipliers
            (m_in,), slacks (m_in,).
        converged: the KKT residual and violation reached their tolerances.
        iterations: Newton steps taken.
        kkt_residual: the final scaled optimality error.
        violation: the final largest constraint violation.
        history: one dict per iteration (objective, violation, kkt, mu, alpha, shift: the
            Hessian shift dw the inertia needed).
    """

    x: Array
    y: Array
    z: Array
    s: Array
    converged: bool
    iterations: int
    kkt_residual: float
    violation: float
    history: list[dict[str, float]] = field(default_factory=list)


def _acceptable(
    th_t: float,
    ph_t: float,
    step: float,
    theta: float,
    phi: float,
    gphi: float,
    theta_max: float,
    filt: list[tuple[float, float]],
) -> tuple[bool, bool]:
    """Filter acceptance of a trial point (violation th_t, barrier objective ph_t) after a
    step of length ``step`` from (theta, phi) with directional derivative gphi; and
    whether the Armijo condition (rather than the filter's margin) decided."""
    if th_t > theta_max:
        return False, False
    switching = gphi < 0 and step * (-gphi) ** 2.3 > theta**1.1
    if switching and theta <= 1e-4 * max(1.0, theta_max / 1e4):
        ok, armijo = ph_t <= phi + 1e-4 * step * gphi, True
    else:
        ok, armijo = th_t <= (1 - 1e-5) * theta or ph_t <= phi - 1e-5 * theta, False
    return ok and not any(th_t >= tf and ph_t >= pf for tf, pf in filt), armijo


def _kkt_times(
    H: sp.csr_matrix,
    G: sp.csr_matrix,
    GT: sp.spmatrix,
    sigma: Array,
    A: sp.csr_matrix,
    AT: sp.spmatrix,
    dw: float,
    v: Array,
) -> Array:
    """The KKT matrix without its constraint regularization, times v (n + m_eq,): H the
    Hessian, G and A the inequality and equality Jacobians (``GT``, ``AT`` their
    transposes), sigma the inequalities' weights z / s."""
    n = H.shape[0]
    vx, vy = v[:n], v[n:]
    return np.concatenate([H @ vx + GT @ (sigma * (G @ vx)) + dw * vx + AT @ vy, A @ vx])


def _csr(M: sp.spmatrix) -> sp.csr_matrix:
    return M if isinstance(M, sp.csr_matrix) else sp.csr_matrix(M)  # type: ignore[call-overload]


def _fraction_to_boundary(v: Array, dv: Array, tau: float) -> float:
    neg = dv < 0
    if not neg.any():
        return 1.0
    return float(min(1.0, np.min(-tau * v[neg] / dv[neg])))


def _least_norm_step(ldl: SparseLDL | None, A: sp.csr_matrix, c: Array) -> Array:
    """The least-norm dx with A dx = -c: the quasi-definite system [I A^T; A -eps I] by the
    KKT pattern's LDL^T (its pivots need no exchange; factored with the KKT system's
    constraint regularization, refined against eps); SuperLU where that fails."""
    n, me = A.shape[1], A.shape[0]
    rhs = np.concatenate([np.zeros(n), -c])
    eps = 1e-14
    A = sp.csr_matrix(A)
    diag = np.concatenate([np.ones(n), np.full(me, -1e-10)])  # factored: a pivot may come first
    if ldl is None or not ldl.factor_parts([(A, n, 0)], diag):
        Kp = sp.bmat([[sp.eye(n), A.T], [A, -eps * sp.eye(me)]], format="csc")  # type: ignore[call-overload]
        return np.asarray(spla.spsolve(Kp, rhs))[:n]
    AT = A.T
    sol = ldl.solve(rhs)
    for _ in range(6):
        vx, vy = sol[:n], sol[n:]
        res = rhs - np.concatenate([vx + AT @ vy, A @ vx - eps * vy])
        if np.abs(res).max() <= 1e-15 * max(1.0, np.abs(rhs).max()):
            break
        sol = sol + ldl.solve(res)
    return sol[:n]


def interior_point(
    nlp: NLP,
    x0: Array,
    options: SolverOptions | None = None,
    callback: Callable[[int, dict[str, float]], None] | None = None,
    y0: Array | None = None,
    z0: Array | None = None,
    s0: Array | None = None,
) -> SolverResult:
    """Solve ``nlp`` from ``x0`` (n,); never raises on non-convergence (see ``converged``)."""
    opt = options or SolverOptions()
    n, me, mi = nlp.n, nlp.m_eq, nlp.m_in
    x = np.array(x0, dtype=np.float64)
    f, c, g = nlp.functions(x)
    mu = opt.mu_init
    s = np.maximum(g, 1e-2) if s0 is None else np.maximum(np.asarray(s0, dtype=np.float64), 1e-12)
    z0_default = mu / s if opt.centred else np.sqrt(mu / s)
    z = z0_default if z0 is None else np.maximum(np.asarray(z0, dtype=np.float64), 1e-8)
    y = np.zeros(me) if y0 is None else np.asarray(y0, dtype=np.float64).copy()
    theta_max = 1e4 * max(1.0, float(np.abs(c).sum() + np.abs(g - s).sum()))
    filt: list[tuple[float, float]] = []
    history: list[dict[str, float]] = []
    ldl: SparseLDL | None = None
    dw_last = 0.0
    kkt = math.inf
    viol = math.inf
    converged = False
    it = 0
    for it in range(opt.max_iterations + 1):
        grad, A, G = nlp.derivatives(x)
        A, G = _csr(A), _csr(G)
        AT, GT = A.T, G.T
        rd = grad + AT @ y - GT @ z
        sd = max(100.0, (np.abs(y).sum() + np.abs(z).sum()) / max(me + mi, 1)) / 100.0
        sc = max(100.0, np.abs(z).sum() / max(mi, 1)) / 100.0
        viol = float(max(np.abs(c).max(initial=0.0), np.maximum(-g, 0.0).max(initial=0.0)))
        primal = float(max(np.abs(c).max(initial=0.0), np.abs(g - s).max(initial=0.0)))
        dual = float(np.abs(rd).max(initial=0.0)) / sd
        kkt = float(max(dual, primal, float(np.abs(s * z).max(initial=0.0)) / sc))
        rec = {"objective": f, "violation": viol, "kkt": kkt, "mu": mu}
        if kkt <= opt.tolerance and viol > opt.constraint_tolerance and me:
            # polish: least-norm Newton projections onto the equalities
            for _ in range(4):
                step = _least_norm_step(ldl, A, c)
                xt = x + step
                ft, ct, gt = nlp.functions(xt)
                if np.abs(ct).max() >= np.abs(c).max():
                    break
                x, f, c, g = xt, ft, ct, gt
                s = np.maximum(s, g) if (g > 0).all() else s
                grad, A, G = nlp.derivatives(x)
                if np.abs(c).max() <= opt.constraint_tolerance:
                    break
            viol = float(max(np.abs(c).max(initial=0.0), np.maximum(-g, 0.0).max(initial=0.0)))
            AT, GT = A.T, G.T
            rd = grad + AT @ y - GT @ z
            primal = float(max(np.abs(c).max(initial=0.0), np.abs(g - s).max(initial=0.0)))
            dual = float(np.abs(rd).max(initial=0.0)) / sd
            kkt = float(max(dual, primal, float(np.abs(s * z).max(initial=0.0)) / sc))
            rec = {"objective": f, "violation": viol, "kkt": kkt, "mu": mu}
        if kkt <= opt.tolerance and viol <= opt.constraint_tolerance:
            converged = True
            history.append(rec)
            if callback:
                callback(it, rec)
            break
        if it == opt.max_iterations:
            history.append(rec)
            break
        # barrier update
        while mu > opt.tolerance / 10:
            e_mu = max(dual, primal, float(np.abs(s * z - mu).max(initial=0.0)) / sc)
            if e_mu > 10.0 * mu:
                break
            mu = max(opt.tolerance / 10, min(0.2 * mu, mu**1.5))
            filt = []
        H = _csr(nlp.hessian(x, y, z))
        sigma = z / s
        rg = g - s
        rc = mu - s * z
        rhs = np.concatenate([-rd + GT @ ((rc - z * rg) / s), -c])
        if ldl is None:
            ldl = SparseLDL.for_kkt(H, G, A)
        # Inertia correction: factor with diagonal pivots (D's signs are the inertia) and
        # shift the Hessian until it has n positive and m_eq negative eigenvalues.
        dw = dw_last / 3.0 if dw_last > 1e-12 else 0.0  # a Hessian that needed a shift
        dc = 1e-10
        dx = dy = np.zeros(0)
        lin_solve: Callable[[Array], Array] | None = None
        for _attempt in range(30):
            diag = np.concatenate([np.full(n, dw), np.full(me, -dc)])
            ok = ldl.factor_kkt(H, G, sigma, A, diag) and ldl.negative == me
            if ok:
                sol = ldl.solve(rhs)

                # iterative refinement against the unregularized system
                for _ in range(3):
                    res_k = rhs - _kkt_times(H, G, GT, sigma, A, AT, dw, sol)
                    if np.abs(res_k).max() <= 1e-14 * max(1.0, np.abs(rhs).max()):
                        break
                    sol = sol + ldl.solve(res_k)
                if np.isfinite(sol).all():
                    dx, dy = sol[:n], sol[n:]
                    lin_solve = ldl.solve
                    break
            if dw == 0.0:
                dw = 1e-4 if dw_last == 0.0 else max(1e-20, dw_last / 3.0)
            else:
                dw *= 8.0 if dw_last > 0.0 else 100.0
        dw_last = dw
        ds = G @ dx + rg
        dz = (rc - z * ds) / s
        tau = max(0.99, 1.0 - mu)
        a_p = _fraction_to_boundary(s, ds, tau)
        a_d = _fraction_to_boundary(z, dz, tau)
        # filter line search
        theta = float(np.abs(c).sum() + np.abs(g - s).sum())
        phi = f - mu * float(np.log(s).sum())
        gphi = float(grad @ dx - mu * (ds / s).sum())
        alpha = a_p
        accepted = False
        trial: tuple[Array, Array, float, Array, Array] | None = None

        for _ls in range(40):
            xt, st = x + alpha * dx, s + alpha * ds
            ft, ct, gt = nlp.functions(xt)
            if not (np.isfinite(ft) and np.isfinite(ct).all() and np.isfinite(gt).all()):
                alpha *= 0.5
                continue
            th_t = float(np.abs(ct).sum() + np.abs(gt - st).sum())
            ph_t = ft - mu * float(np.log(st).sum())
            ok, armijo = _acceptable(th_t, ph_t, alpha, theta, phi, gphi, theta_max, filt)
            if not ok and _ls == 0 and th_t >= theta and lin_solve is not None:
                # second-order correction: the same factorization, the constraints' curvature
                # along the step added to the right-hand side (against the Maratos effect)
                c_soc, rg_soc = alpha * c + ct, alpha * rg + (gt - st)
                for _soc in range(4):
                    rhs_soc = np.concatenate([-rd + GT @ ((rc - z * rg_soc) / s), -c_soc])
                    d_soc = lin_solve(rhs_soc)
                    dx_soc = d_soc[:n]
                    ds_soc = G @ dx_soc + rg_soc
                    a_soc = _fraction_to_boundary(s, ds_soc, tau)
                    xs, ss = x + a_soc * dx_soc, s + a_soc * ds_soc
                    fs, cs, gs = nlp.functions(xs)
                    if not (np.isfinite(fs) and np.isfinite(cs).all() and np.isfinite(gs).all()):
                        break
                    th_s = float(np.abs(cs).sum() + np.abs(gs - ss).sum())
                    ph_s = fs - mu * float(np.log(ss).sum())
                    ok_s, arm_s = _acceptable(th_s, ph_s, alpha, theta, phi, gphi, theta_max, filt)
                    if ok_s:
                        xt, st, ft, ct, gt, th_t, ph_t = xs, ss, fs, cs, gs, th_s, ph_s
                        ok, armijo = True, arm_s
                        break
                    if th_s > 0.99 * th_t:
                        break
                    th_t = th_s
                    c_soc, rg_soc = a_soc * c_soc + cs, a_soc * rg_soc + (gs - ss)
            if ok:
                if not armijo:
                    filt.append(((1 - 1e-5) * theta, phi - 1e-5 * theta))
                trial = (xt, st, ft, ct, gt)
                accepted = True
                break
            alpha *= 0.5
            if alpha < ALPHA_MIN * a_p:
                break
        if not accepted:
            # take a short step anyway and forget the filter (a cheap restoration)
            alpha = min(a_p, 1e-2)
            xt, st = x + alpha * dx, s + alpha * ds
            ft, ct, gt = nlp.functions(xt)
            trial = (xt, st, ft, ct, gt)
            filt = []
        assert trial is not None
        x, s, f, c, g = trial
        y = y + alpha * dy
        z = z + a_d * dz
        z = np.clip(z, mu / (1e10 * s), 1e10 * mu / s)
        rec["alpha"] = alpha
        rec["shift"] = dw
        history.append(rec)
        if callback:
            callback(it, rec)
    return SolverResult(x, y, z, s, converged, it, kkt, viol, history)
