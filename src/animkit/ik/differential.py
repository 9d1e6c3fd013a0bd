"""Differential IK: the damped least-norm step, one step or iterated (numpy reference).

At a pose, the constraints are linearized, J dz = dv with dv = -alpha c (c the residual,
rows scaled by sqrt(weight)), and the step is the solution of the quadratic program

    dz* = argmin (dz - dz0)^T M (dz - dz0) + (1/mu) |J dz - dv|^2,

solved by eliminating y = (dv - J dz) / mu: dz = dz0 + M^-1 J^T y with
(J M^-1 J^T + mu I) y = dv - J dz0. With mu = 0 and dz0 = 0 this is the closed form
M^-1 J^T (J M^-1 J^T)^-1 dv; mu > 0 damps the step near singularities (damped least
squares: Buss, "Introduction to Inverse Kinematics with Jacobian Transpose, Pseudoinverse
and Damped Least Squares Methods", 2004); dz0 = -gain/2 M^-1 grad g(z) pulls toward the
natural pose (only in the null space of J when mu = 0).

Joint limits: a variable whose step would cross its bound is locked at the bound (an
extra equality row dz_i = bound_i - z_i) and the step is solved again, up to
``schedule.CLAMP_PASSES`` times; the trial pose is finally clipped into the bounds.

The full solve (:func:`iterate`) iterates that step with Levenberg-Marquardt control of the
damping, on the schedule of :mod:`animkit.ik.schedule`: mu = lam |c_w| + min_damping (1 +
tr(J M^-1 J^T) / m), with |c_w| = sqrt(2 E) the weighted residual's norm (damping from the
error norm, so mu -> 0 and convergence is quadratic near a solution); a trial pose that
lowers E is accepted and lam shrinks, otherwise it is rejected and lam grows. A run stops
when the constraints meet their tolerances, after ``max_iterations``, or (when a restart
follows) when E fell by less than ``STALL_RATIO`` over ``STALL_WINDOW`` iterations: a local
minimum, where a restart is the better use of time.
The compiled solver of :mod:`animkit.ik._kernel` runs the same algorithm.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from animkit.ik import schedule
from animkit.ik.options import SolverOptions, check_number
from animkit.ik.problem import Problem
from animkit.typing import BoolArray, FloatArray, IntArray

__all__ = [
    "DifferentialOptions",
    "DifferentialRun",
    "adaptive_damping",
    "iterate",
    "least_norm_step",
    "lock_crossings",
]


@dataclass(frozen=True)
class DifferentialOptions(SolverOptions):
    """Settings of the iterated differential solve: those of
    :class:`~animkit.ik.options.SolverOptions` and

    Attributes:
        alpha: step fraction, dv = -alpha c, in (0, 1].
        nullspace_gain: gain of the pull toward the objective's minimum (0: none), >= 0.
        damping_factor: lam0 > 0, the initial factor of the Levenberg-Marquardt damping
            mu = lam |r| + min_damping (|r| the norm of the dimensionless weighted
            residual).
        min_damping: floor of mu (keeps the system solvable at a singularity), > 0.
        restart_spread: as for every family; by default the middle
            ``schedule.RESTART_SPREAD`` (a start away from the limits converges more often).
    """

    method: ClassVar[str] = "differential"

    alpha: float = 1.0
    nullspace_gain: float = 0.1
    damping_factor: float = 0.05
    min_damping: float = 1e-12
    restart_spread: float = schedule.RESTART_SPREAD

    def __post_init__(self) -> None:
        super().__post_init__()
        check_number(self.alpha, "alpha", high=1.0, high_open=False)
        check_number(self.nullspace_gain, "nullspace_gain", low_open=False)
        check_number(self.damping_factor, "damping_factor")
        check_number(self.min_damping, "min_damping")


@dataclass
class DifferentialRun:
    """Outcome of :func:`iterate` for a batch of N: z (N, n), c (N, m) residuals,
    E (N,) = |c_w|^2 / 2, iterations (N,), converged (N,), position/orientation errors."""

    z: FloatArray
    c: FloatArray
    energy: FloatArray
    iterations: IntArray
    converged: BoolArray
    position_error: FloatArray
    orientation_error: FloatArray


def _solve_locked(
    jac: FloatArray,
    rhs: FloatArray,
    m_inv: FloatArray,
    mu: FloatArray,
    dz0: FloatArray,
    locked: BoolArray,
    d_lock: FloatArray,
) -> FloatArray:
    """dz = dz0 + M^-1 B^T y, [B M^-1 B^T + D] y = [rhs; d_lock - dz0], B = [J; rows of
    locked variables]; D = mu on the J rows, 0 on locked rows (1 on unused rows)."""
    n_batch, m, n = jac.shape
    if not locked.any():
        a = jac @ m_inv @ np.swapaxes(jac, -1, -2)
        a[:, np.arange(m), np.arange(m)] += mu[:, None]
        y = np.linalg.solve(a, rhs[..., None])[..., 0]
        return dz0 + np.einsum("ij,nkj,nk->ni", m_inv, jac, y)
    sel = np.zeros((n_batch, n, n))
    sel[:, np.arange(n), np.arange(n)] = locked
    b = np.concatenate((jac, sel), axis=1)
    a = b @ m_inv @ np.swapaxes(b, -1, -2)
    diag = np.concatenate((np.broadcast_to(mu[:, None], (n_batch, m)), (~locked) * 1.0), axis=1)
    a[:, np.arange(m + n), np.arange(m + n)] += diag
    full_rhs = np.concatenate((rhs, np.where(locked, d_lock - dz0, 0.0)), axis=1)
    y = np.linalg.solve(a, full_rhs[..., None])[..., 0]
    return dz0 + np.einsum("ij,nkj,nk->ni", m_inv, b, y)


def least_norm_step(
    jac: FloatArray,
    dv: FloatArray,
    m_inv: FloatArray,
    mu: FloatArray,
    z: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    dz0: FloatArray | None = None,
) -> FloatArray:
    """The damped least-norm step with limits, for a batch.

    Args:
        jac: (N, m, n) Jacobian (weighted rows). dv: (N, m) wanted change of the residual.
        m_inv: (n, n) inverse of the metric M. mu: (N,) damping >= 0.
        z: (N, n) current variables, inside [lower, upper] (n,).
        dz0: (N, n) preferred step (the null-space pull), or None for none.

    Returns:
        (N, n) step dz; z + dz is clipped into the bounds by the caller.
    """
    n_batch, _, n = jac.shape
    dz0 = np.zeros((n_batch, n)) if dz0 is None else dz0
    rhs = dv - np.einsum("nij,nj->ni", jac, dz0)
    locked = np.zeros((n_batch, n), dtype=bool)
    d_lock = np.zeros((n_batch, n))
    dz = _solve_locked(jac, rhs, m_inv, mu, dz0, locked, d_lock)
    for _ in range(schedule.CLAMP_PASSES):
        new, locked, d_lock = lock_crossings(z, dz, lower, upper, locked, d_lock)
        if not new:
            break
        dz = _solve_locked(jac, rhs, m_inv, mu, dz0, locked, d_lock)
    return dz


def lock_crossings(
    z: FloatArray,
    dz: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    locked: NDArray[np.bool_],
    d_lock: FloatArray,
) -> tuple[bool, NDArray[np.bool_], FloatArray]:
    """Lock the variables whose step dz crosses a bound (d_lock: the step to the bound):
    (any newly locked, locked, d_lock), each (N, n) like z."""
    trial = z + dz
    over = ~locked & (trial > upper)
    under = ~locked & (trial < lower)
    new = over | under
    if not new.any():
        return False, locked, d_lock
    d_lock = np.where(over, upper - z, np.where(under, lower - z, d_lock))
    return True, locked | new, d_lock


def adaptive_damping(jac: FloatArray, m_inv: FloatArray, threshold: float) -> FloatArray:
    """Damping that is zero away from singularities: mu = max(0, (t s_max)^2 - s_min^2),
    with s the singular values of J M^-1/2 (t = ``threshold``, relative). (N,)."""
    a = jac @ m_inv @ np.swapaxes(jac, -1, -2)
    ev = np.linalg.eigvalsh(a)
    return np.maximum(0.0, threshold**2 * ev[:, -1] - np.maximum(ev[:, 0], 0.0))


def nullspace_pull(
    problem: Problem, z: FloatArray, m_inv: FloatArray, gain: float
) -> FloatArray | None:
    """dz0 = -gain/2 M^-1 grad g(z), or None without an objective (or with gain 0)."""
    if problem.objective is None or gain == 0.0:
        return None
    return -0.5 * gain * problem.objective_gradient(z) @ m_inv.T


def _evaluate(
    problem: Problem, z: FloatArray, sqrt_w: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    c, jac = problem.constraint.value_and_jacobian(z)
    r = c * sqrt_w
    energy = 0.5 * np.einsum("ni,ni->n", r, r)
    pos, ori = problem.constraint.errors(c)
    return c, jac * sqrt_w[:, None], energy, pos, ori


def iterate(
    problem: Problem,
    z0: FloatArray,
    m_inv: FloatArray,
    options: DifferentialOptions,
    stall: bool = False,
) -> DifferentialRun:
    """The iterated differential solve from z0 (N, n), one attempt (numpy reference).

    See the module docstring for the algorithm; ``stall``: stop early at a local minimum
    (when a restart follows). Returns the last accepted pose of each problem.
    """
    o = options
    tol_p, tol_o = o.tolerances
    sqrt_w = np.sqrt(problem.constraint.weights)
    z = problem.clip(np.array(z0, dtype=np.float64))
    c, jac, energy, pos, ori = _evaluate(problem, z, sqrt_w)
    n_batch = z.shape[0]
    lam = np.full(n_batch, o.damping_factor)
    iterations = np.zeros(n_batch, dtype=np.int64)
    check = energy.copy()
    since = np.zeros(n_batch, dtype=np.int64)
    converged = (pos <= tol_p) & (ori <= tol_o)
    done = converged.copy()
    for _ in range(o.max_iterations):
        idx = np.flatnonzero(~done)
        if idx.size == 0:
            break
        sub = problem.take(idx)
        zi = z[idx]
        iterations[idx] += 1
        ji = jac[idx]
        trace = np.einsum("nai,ij,naj->n", ji, m_inv, ji)
        mu = lam[idx] * np.sqrt(2.0 * energy[idx]) + o.min_damping * (1.0 + trace / ji.shape[1])
        dz0 = nullspace_pull(sub, zi, m_inv, o.nullspace_gain)
        dv = -o.alpha * c[idx] * sqrt_w
        dz = least_norm_step(ji, dv, m_inv, mu, zi, problem.lower, problem.upper, dz0)
        zt = problem.clip(zi + dz)
        ct, jt, et, post, orit = _evaluate(sub, zt, sqrt_w)
        acc = et < energy[idx]
        a = idx[acc]
        z[a], c[a], jac[a], energy[a], pos[a], ori[a] = (
            zt[acc],
            ct[acc],
            jt[acc],
            et[acc],
            post[acc],
            orit[acc],
        )
        lam[a] = np.maximum(lam[a] * schedule.LAM_DOWN, schedule.LAM_MIN)
        r = idx[~acc]
        lam[r] = np.minimum(lam[r] * schedule.LAM_UP, schedule.LAM_MAX)
        converged[idx] = (pos[idx] <= tol_p) & (ori[idx] <= tol_o)
        since[idx] += 1
        full = idx[since[idx] >= schedule.STALL_WINDOW]
        stalled = (
            full[energy[full] > (1.0 - schedule.STALL_RATIO) * check[full]] if stall else full[:0]
        )
        check[full] = energy[full]
        since[full] = 0
        done[idx] = converged[idx]
        done[stalled] = True
    return DifferentialRun(z, c, energy, iterations, converged, pos, ori)
