"""Lagrange multipliers: Newton on the KKT conditions (sequential quadratic programming).

The constrained problem min g(z) s.t. c(z) = 0, lower <= z <= upper has the Lagrangian
L = g + lam^T c; at a solution grad g + J^T lam = 0 and c = 0 (the KKT conditions, with
bound multipliers for variables held at a bound). Each iteration solves the Newton system

    [ W   J^T ] [ dz      ]   [ -grad g ]
    [ J  -eps ] [ lam_new ] = [ -c      ]

with W the Hessian of the Lagrangian: hess g + sum lam_i hess c_i when the constraint model
provides its second derivatives (then shifted to be positive definite when needed), else a
BFGS approximation with Powell's damping (IK constraints: the second derivatives of forward
kinematics are not formed). eps (tiny) keeps the system solvable where J loses rank.
Variables whose step would cross a bound are fixed at it (an extra row dz_i = bound - z_i)
and the system is solved again. The step length t comes from a backtracking line search on
the l1 merit function phi = g + rho |c|_1 (rho > max |lam|); then z += t dz and
lam += t (lam_new - lam). The first multipliers are the least-squares ones,
lam = -(J J^T)^-1 J grad g.

A problem has converged when the constraints meet their tolerances and the KKT residual
(grad g + J^T lam, less the components held at a bound) is below ``kkt_tolerance``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import ClassVar

import numpy as np

from animkit.ik.differential import lock_crossings
from animkit.ik.options import SolverOptions, check_number
from animkit.ik.problem import Problem, backtrack
from animkit.typing import BoolArray, FloatArray, IntArray

__all__ = ["SQPOptions", "SQPRun", "kkt_residual", "minimize"]


_EPS = 1e-10
_ARMIJO = 1e-4
_MAX_HALVINGS = 30
_CLAMP_PASSES = 3
_MAX_STABILIZATION = 1e-2
_MAX_STEP = 1.0  # largest |dz|_inf of one iteration (radians, characteristic lengths)
_MAX_FAILURES = 2  # line searches in a row that find no decrease before a problem stops


@dataclass(frozen=True)
class SQPOptions(SolverOptions):
    """Settings of the SQP solve: those of :class:`~animkit.ik.options.SolverOptions` and

    Attributes:
        kkt_tolerance: bound on the KKT residual for convergence (dimensionless: gradients
            with respect to parameters whose lengths are divided by the characteristic
            length).
    """

    method: ClassVar[str] = "sqp"

    kkt_tolerance: float = 1e-6

    def __post_init__(self) -> None:
        super().__post_init__()
        check_number(self.kkt_tolerance, "kkt_tolerance")


@dataclass
class SQPRun:
    """Outcome for a batch of N: z (N, n), multipliers (N, m), c (N, m), merit (N,),
    kkt (N,) residual norm, iterations (N,), converged (N,), errors (N,)."""

    z: FloatArray
    multipliers: FloatArray
    c: FloatArray
    merit: FloatArray
    kkt: FloatArray
    iterations: IntArray
    converged: BoolArray
    position_error: FloatArray
    orientation_error: FloatArray


def _held(z: FloatArray, grad_l: FloatArray, lower: FloatArray, upper: FloatArray) -> BoolArray:
    return ((z <= lower) & (grad_l > 0.0)) | ((z >= upper) & (grad_l < 0.0))


def kkt_residual(
    grad_g: FloatArray,
    jac: FloatArray,
    lam: FloatArray,
    z: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
) -> FloatArray:
    """|grad g + J^T lam| (N,) over the variables not held at a bound (whose bound
    multipliers absorb the rest)."""
    grad_l = grad_g + np.einsum("nij,ni->nj", jac, lam)
    return np.linalg.norm(np.where(_held(z, grad_l, lower, upper), 0.0, grad_l), axis=-1)


def _least_squares_multipliers(grad_g: FloatArray, jac: FloatArray) -> FloatArray:
    a = jac @ np.swapaxes(jac, -1, -2)
    m = a.shape[-1]
    a[:, np.arange(m), np.arange(m)] += _EPS * (1.0 + np.einsum("nii->n", a)[:, None] / m)
    return -np.linalg.solve(a, np.einsum("nij,nj->ni", jac, grad_g)[..., None])[..., 0]


def _make_positive(w: FloatArray) -> FloatArray:
    """Shift symmetric (N, n, n) matrices so that their smallest eigenvalue is >= 1e-8 of
    their scale (inertia correction of the Newton-KKT system)."""
    w = 0.5 * (w + np.swapaxes(w, -1, -2))
    ev = np.linalg.eigvalsh(w)
    scale = np.maximum(np.abs(ev).max(axis=-1), 1.0)
    shift = np.maximum(0.0, 1e-8 * scale - ev[:, 0])
    n = w.shape[-1]
    w[:, np.arange(n), np.arange(n)] += shift[:, None]
    return w


def _kkt_step(
    w: FloatArray,
    jac: FloatArray,
    grad_g: FloatArray,
    c: FloatArray,
    z: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    eps: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """(dz (N, n), lam_new (N, m)) of the Newton-KKT system, with bound clamping; eps (N,)
    is the (stabilizing) regularization of the multiplier block."""
    n_batch, m, n = jac.shape
    locked = np.zeros((n_batch, n), dtype=bool)
    d_lock = np.zeros((n_batch, n))
    size = n + m + n
    for _ in range(_CLAMP_PASSES + 1):
        k = np.zeros((n_batch, size, size))
        k[:, :n, :n] = w
        k[:, :n, n : n + m] = np.swapaxes(jac, -1, -2)
        k[:, n : n + m, :n] = jac
        k[:, np.arange(n, n + m), np.arange(n, n + m)] = -eps[:, None]
        eye = np.eye(n)
        sel = locked[:, :, None] * eye  # rows of the locked variables
        k[:, n + m :, :n] = sel
        k[:, :n, n + m :] = np.swapaxes(sel, -1, -2)
        k[:, np.arange(n + m, size), np.arange(n + m, size)] = (~locked) * 1.0
        rhs = np.concatenate((-grad_g, -c, np.where(locked, d_lock, 0.0)), axis=1)
        sol = np.linalg.solve(k, rhs[..., None])[..., 0]
        dz, lam = sol[:, :n], sol[:, n : n + m]
        new, locked, d_lock = lock_crossings(z, dz, lower, upper, locked, d_lock)
        if not new:
            break
    return dz, lam


def _bfgs(b: FloatArray, s: FloatArray, y: FloatArray) -> FloatArray:
    """Powell-damped BFGS update of Hessian approximations b (N, n, n)."""
    bs = np.einsum("nij,nj->ni", b, s)
    sbs = np.einsum("ni,ni->n", s, bs)
    sy = np.einsum("ni,ni->n", s, y)
    ok = sbs > 1e-16
    theta = np.where(sy >= 0.2 * sbs, 1.0, 0.8 * sbs / np.where(ok, sbs - sy, 1.0))
    r = theta[:, None] * y + (1.0 - theta[:, None]) * bs
    sr = np.einsum("ni,ni->n", s, r)
    ok &= sr > 1e-16
    out = b.copy()
    if ok.any():
        out[ok] = (
            b[ok]
            - bs[ok][:, :, None] * bs[ok][:, None, :] / sbs[ok][:, None, None]
            + r[ok][:, :, None] * r[ok][:, None, :] / sr[ok][:, None, None]
        )
    return out


def minimize(problem: Problem, z0: FloatArray, options: SQPOptions) -> SQPRun:
    """SQP from z0 (N, n), one attempt (see the module docstring)."""
    o = options
    lower, upper = problem.lower, problem.upper
    model = problem.constraint
    z = problem.clip(np.array(z0, dtype=np.float64))
    n_batch, n = z.shape
    c, jac = model.value_and_jacobian(z)
    g, grad_g = problem.objective_value(z), problem.objective_gradient(z)
    lam = _least_squares_multipliers(grad_g, jac)
    exact = model.hessian(z, lam) is not None
    b = problem.objective_hessian(z)
    if not exact:
        # Start BFGS from the objective's Hessian, made positive definite.
        b = _make_positive(b + 1e-6 * np.eye(n))
    b0 = b.copy()
    failures = np.zeros(n_batch, dtype=np.int64)
    rho = 2.0 * np.abs(lam).max(axis=-1, initial=0.0) + 1.0
    iterations = np.zeros(n_batch, dtype=np.int64)
    pos, ori = model.errors(c)
    kkt = kkt_residual(grad_g, jac, lam, z, lower, upper)

    tol_p, tol_o = o.tolerances

    def is_converged(idx: IntArray | slice) -> BoolArray:
        return (pos[idx] <= tol_p) & (ori[idx] <= tol_o) & (kkt[idx] <= o.kkt_tolerance)

    converged = is_converged(slice(None))
    done = converged.copy()
    merit = g + rho * np.abs(c).sum(axis=-1)
    for _ in range(o.max_iterations):
        idx = np.flatnonzero(~done)
        if idx.size == 0:
            break
        sub = problem.take(idx)
        zi, ci, ji, gi, ggi, li = z[idx], c[idx], jac[idx], g[idx], grad_g[idx], lam[idx]
        if exact:
            hc = sub.constraint.hessian(zi, li)
            assert hc is not None
            w = _make_positive(sub.objective_hessian(zi) + hc)
        else:
            w = b[idx]
        # Stabilized SQP: the multiplier block is regularized so that a rank-deficient J
        # gives bounded multipliers, while the linearized constraints still remove at least
        # nine tenths of the infeasibility (|eps lam| <= |c| / 10); it vanishes at a solution.
        scale = 1.0 + np.einsum("nij,nij->n", ji, ji) / max(ji.shape[1], 1)
        c_max = np.abs(ci).max(axis=-1, initial=0.0)
        lam_max = np.abs(li).max(axis=-1, initial=0.0)
        eps = np.minimum(_MAX_STABILIZATION * scale, 0.1 * c_max / np.maximum(lam_max, 1e-300))
        eps = np.maximum(eps, 1e-14 * scale)
        dz, lam_new = _kkt_step(w, ji, ggi, ci, zi, lower, upper, eps)
        longest = np.abs(dz).max(axis=-1, initial=0.0)
        dz *= np.minimum(1.0, _MAX_STEP / np.maximum(longest, 1e-300))[:, None]
        rho_i = np.maximum(rho[idx], 2.0 * np.abs(lam_new).max(axis=-1, initial=0.0) + 1e-3)
        phi = gi + rho_i * np.abs(ci).sum(axis=-1)
        # Predicted change of phi along dz by its linear model g + grad g dz + rho |c + J dz|_1.
        c_lin = ci + np.einsum("nij,nj->ni", ji, dz)
        slope = (
            np.einsum("ni,ni->n", ggi, dz)
            + rho_i * np.abs(c_lin).sum(axis=-1)
            - rho_i * np.abs(ci).sum(axis=-1)
        )
        t = np.ones(idx.size)
        accepted = np.zeros(idx.size, dtype=bool)
        z_new = zi.copy()
        pending = np.arange(idx.size)
        # The full step first, and where the merit refuses it (the Maratos effect near a
        # solution), the full step plus a second-order correction toward c = 0.
        full = np.clip(zi + dz, lower, upper)
        c_full = sub.constraint.value(full)
        phi_full = sub.objective_value(full) + rho_i * np.abs(c_full).sum(axis=-1)
        ok = phi_full <= phi + _ARMIJO * np.minimum(slope, 0.0)
        accepted[ok] = True
        z_new[ok] = full[ok]
        pending = np.flatnonzero(~ok)
        if pending.size:
            jp = ji[pending]
            a_mat = jp @ np.swapaxes(jp, -1, -2)
            a_mat[:, np.arange(a_mat.shape[1]), np.arange(a_mat.shape[1])] += eps[pending, None]
            y = np.linalg.solve(a_mat, c_full[pending][..., None])[..., 0]
            soc = np.clip(full[pending] - np.einsum("nij,ni->nj", jp, y), lower, upper)
            sp = sub.take(pending)
            c_soc = sp.constraint.value(soc)
            phi_soc = sp.objective_value(soc) + rho_i[pending] * np.abs(c_soc).sum(axis=-1)
            ok = phi_soc <= phi[pending] + _ARMIJO * np.minimum(slope[pending], 0.0)
            accepted[pending[ok]] = True
            z_new[pending[ok]] = soc[ok]
            pending = pending[~ok]
            t[pending] = 0.5

        test = partial(_merit_decrease, sub, rho_i, phi, slope)
        backtrack(zi, dz, t, pending, (lower, upper), test, (accepted, z_new), _MAX_HALVINGS)
        a_loc = np.flatnonzero(accepted)
        a = idx[a_loc]
        failed = idx[~accepted]
        failures[failed] += 1
        failures[a] = 0
        done[failed[failures[failed] >= _MAX_FAILURES]] = True
        if not exact and failed.size:  # a poor quasi-Newton model: start it again
            b[failed] = b0[failed]
        if a.size == 0:
            continue
        sa = problem.take(a)
        za = z_new[a_loc]
        lam_a = li[a_loc] + t[a_loc, None] * (lam_new[a_loc] - li[a_loc])
        ca, ja = sa.constraint.value_and_jacobian(za)
        ga, gga = sa.objective_value(za), sa.objective_gradient(za)
        if not exact:
            grad_l_old = ggi[a_loc] + np.einsum("nij,ni->nj", ji[a_loc], lam_a)
            grad_l_new = gga + np.einsum("nij,ni->nj", ja, lam_a)
            b[a] = _bfgs(b[a], za - zi[a_loc], grad_l_new - grad_l_old)
        z[a], c[a], jac[a], g[a], grad_g[a], lam[a] = za, ca, ja, ga, gga, lam_a
        rho[a] = rho_i[a_loc]
        iterations[a] += 1
        pos[a], ori[a] = sa.constraint.errors(ca)
        kkt[a] = kkt_residual(gga, ja, lam_a, za, lower, upper)
        merit[a] = ga + rho[a] * np.abs(ca).sum(axis=-1)
        converged[a] = is_converged(a)
        done[a] = converged[a]
    return SQPRun(z, lam, c, merit, kkt, iterations, converged, pos, ori)


def _merit_decrease(
    sub: Problem,
    rho: FloatArray,
    phi: FloatArray,
    slope: FloatArray,
    pending: IntArray,
    trial: FloatArray,
    t: FloatArray,
) -> BoolArray:
    """The Armijo test of the l1 merit function g + rho |c| at the trial points."""
    sp = sub.take(pending)
    ct = sp.constraint.value(trial)
    phit = sp.objective_value(trial) + rho[pending] * np.abs(ct).sum(axis=-1)
    return phit <= phi[pending] + _ARMIJO * t * np.minimum(slope[pending], 0.0)
