"""The penalty method: minimize f(z) = g(z) + sum_i w_i |c_i(z)|^2 inside the bounds.

Three optimizers, all vectorized over the batch and all monotone (every accepted iterate
has a strictly smaller f than the one before; the history of f is returned):

- ``"gradient"``: projected steepest descent. The trial point is z(t) = clip(z - t grad f),
  accepted when f(z(t)) <= f(z) + c grad f . (z(t) - z) (Armijo's condition for a
  projected step, which implies f(z(t)) < f(z)); t halves until it holds, and the next
  iteration starts from twice the accepted t.
- ``"newton"``: Gauss-Newton on the penalty terms plus the objective's Hessian,
  H = hess g + 2 sum_i w_i J_i^T J_i, damped Levenberg-Marquardt style: the step solves
  (H + mu I) d = -grad f on the variables that are not held at a bound, the trial point is
  clip(z + d); a trial that fails Armijo's condition is refused and mu grows tenfold
  (turning the step toward the gradient) before the next try, a success divides mu by 3.
- ``"bfgs"``: quasi-Newton with the BFGS update of an inverse Hessian approximation
  (skipped when s^T y <= 0, reset when the direction is not a descent direction), the
  same projected backtracking line search, and variables held at a bound frozen.

A problem stops when the constraints meet their tolerances (without an objective, the
minimum of f is where they do), when the projected gradient is below
``gradient_tolerance``, when no decrease can be found or an accepted step lowers f by less
than a relative 1e-12 (rounding level); after ``max_iterations``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from animkit.errors import InputError
from animkit.ik.options import SolverOptions, check_number
from animkit.ik.problem import Problem, backtrack
from animkit.typing import BoolArray, FloatArray, IntArray

__all__ = ["OPTIMIZERS", "PenaltyOptions", "PenaltyRun", "minimize"]


OPTIMIZERS = ("gradient", "newton", "bfgs")
_ARMIJO = 1e-4
_MAX_HALVINGS = 40
_MAX_DAMPING_TRIES = 12
_GRADIENT_ITERATIONS = 1000
_STALL = 1e-12  # relative decrease of f below which a problem stops


@dataclass(frozen=True)
class PenaltyOptions(SolverOptions):
    """Settings of the penalty solve: those of :class:`~animkit.ik.options.SolverOptions`
    (``max_iterations`` counts accepted steps; None: 100, 1000 for "gradient") and

    Attributes:
        optimizer: "gradient", "newton" or "bfgs".
        gradient_tolerance: stop when the projected gradient's norm is below
            (dimensionless).
        damping_factor: initial mu of the damped Newton step, relative to the mean
            diagonal of H.
    """

    method: ClassVar[str] = "penalty"

    max_iterations: int | None = None  # type: ignore[assignment]
    optimizer: str = "newton"
    gradient_tolerance: float = 1e-10
    damping_factor: float = 1e-3

    def __post_init__(self) -> None:
        if self.optimizer not in OPTIMIZERS:
            raise InputError(
                f"optimizer: expected one of {', '.join(OPTIMIZERS)}, found {self.optimizer!r}"
            )
        if self.max_iterations is None:
            its = _GRADIENT_ITERATIONS if self.optimizer == "gradient" else 100
            object.__setattr__(self, "max_iterations", its)
        super().__post_init__()
        check_number(self.gradient_tolerance, "gradient_tolerance")
        check_number(self.damping_factor, "damping_factor")


@dataclass
class PenaltyRun:
    """Outcome for a batch of N: z (N, n), c (N, m), f (N,), history (N, K) of f (entry 0
    at the start; past a problem's last iteration it repeats its last value),
    iterations (N,), converged (N,) (constraints within tolerance), errors (N,)."""

    z: FloatArray
    c: FloatArray
    f: FloatArray
    history: FloatArray
    iterations: IntArray
    converged: BoolArray
    position_error: FloatArray
    orientation_error: FloatArray


class _Penalty:
    """f, its gradient and its Gauss-Newton Hessian for a (sub-)problem."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        self.w = problem.constraint.weights

    def f(self, z: FloatArray) -> tuple[FloatArray, FloatArray]:
        c = self.problem.constraint.value(z)
        return self.problem.objective_value(z) + np.einsum("ni,i,ni->n", c, self.w, c), c

    def f_grad(
        self, z: FloatArray, hessian: bool
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray | None]:
        c, jac = self.problem.constraint.value_and_jacobian(z)
        f = self.problem.objective_value(z) + np.einsum("ni,i,ni->n", c, self.w, c)
        grad = self.problem.objective_gradient(z) + 2.0 * np.einsum("nij,i,ni->nj", jac, self.w, c)
        if not hessian:
            return f, c, grad, None
        h = self.problem.objective_hessian(z) + 2.0 * np.einsum("nij,i,nik->njk", jac, self.w, jac)
        return f, c, grad, h


def _held(z: FloatArray, grad: FloatArray, lower: FloatArray, upper: FloatArray) -> BoolArray:
    """Variables at a bound that the negative gradient pushes outward."""
    return ((z <= lower) & (grad > 0.0)) | ((z >= upper) & (grad < 0.0))


def _projected_gradient(
    z: FloatArray, grad: FloatArray, lower: FloatArray, upper: FloatArray
) -> FloatArray:
    return np.where(_held(z, grad, lower, upper), 0.0, grad)


def minimize(
    problem: Problem,
    z0: FloatArray,
    options: PenaltyOptions,
    report: Callable[[FloatArray, FloatArray], FloatArray] | None = None,
) -> PenaltyRun:
    """Minimize the penalty function from z0 (N, n), one attempt (see the module docstring).

    ``report(z, c)`` (N,): the value the history records (default f itself)."""
    o = options
    tol_p, tol_o = o.tolerances
    lower, upper = problem.lower, problem.upper
    z = problem.clip(np.array(z0, dtype=np.float64))
    n_batch, n = z.shape
    pen = _Penalty(problem)
    want_h = o.optimizer == "newton"
    f, c, grad, hess = pen.f_grad(z, want_h)
    pos, ori = problem.constraint.errors(c)
    history = [f.copy() if report is None else report(z, c)]
    iterations = np.zeros(n_batch, dtype=np.int64)
    step = np.full(n_batch, 1.0)  # gradient: last accepted t; newton: mu
    if o.optimizer == "gradient":
        step = 1.0 / np.maximum(np.linalg.norm(grad, axis=-1), 1e-12)
    elif o.optimizer == "newton" and hess is not None:
        scale = np.einsum("nii->n", hess) / n
        step = o.damping_factor * np.maximum(scale, 1e-12)
    inv_h = np.broadcast_to(np.eye(n), (n_batch, n, n)).copy()
    has_objective = problem.objective is not None
    converged = (pos <= tol_p) & (ori <= tol_o)
    done = converged & (not has_objective)
    for _ in range(int(o.max_iterations or 0)):
        pg = _projected_gradient(z, grad, lower, upper)
        done |= np.linalg.norm(pg, axis=-1) <= o.gradient_tolerance
        idx = np.flatnonzero(~done)
        if idx.size == 0:
            break
        sub = _Penalty(problem.take(idx))
        zi, fi, gi = z[idx], f[idx], grad[idx]
        if o.optimizer == "gradient":
            accepted, z_new, t_acc = _gradient_step(sub, zi, fi, gi, step[idx] * 2.0, lower, upper)
            step[idx[accepted]] = t_acc[accepted]
        elif o.optimizer == "newton":
            assert hess is not None
            accepted, z_new, mu = _newton_step(sub, zi, fi, gi, hess[idx], step[idx], lower, upper)
            step[idx] = mu
        else:
            accepted, z_new = _bfgs_step(sub, zi, fi, gi, inv_h[idx], lower, upper)
        a = idx[accepted]
        done[idx[~accepted]] = True  # no decrease found: a (local) minimum within the bounds
        if a.size:
            sub_a = _Penalty(problem.take(a))
            fa, ca, ga, ha = sub_a.f_grad(z_new[accepted], want_h)
            if o.optimizer == "bfgs":
                inv_h[a] = _bfgs_update(inv_h[a], z_new[accepted] - z[a], ga - grad[a])
            # a decrease at the level of rounding: a minimum (stop before rounding decides)
            done[a] |= f[a] - fa <= _STALL * np.abs(f[a])
            z[a], f[a], c[a], grad[a] = z_new[accepted], fa, ca, ga
            if ha is not None and hess is not None:
                hess[a] = ha
            iterations[a] += 1
            pa, oa = problem.constraint.errors(ca)
            pos[a], ori[a] = pa, oa
            converged[a] = (pa <= tol_p) & (oa <= tol_o)
            if not has_objective:
                done[a] |= converged[a]
        history.append(f.copy() if report is None else report(z, c))
    return PenaltyRun(z, c, f, np.stack(history, axis=-1), iterations, converged, pos, ori)


def _armijo(f_new: FloatArray, f: FloatArray, grad: FloatArray, dz: FloatArray) -> BoolArray:
    decrease = np.einsum("ni,ni->n", grad, dz)
    return (f_new <= f + _ARMIJO * decrease) & (f_new < f)


def _gradient_step(
    pen: _Penalty,
    z: FloatArray,
    f: FloatArray,
    grad: FloatArray,
    t: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
) -> tuple[BoolArray, FloatArray, FloatArray]:
    """Projected backtracking along -grad: (accepted, new z, accepted t), each (N, ...)."""
    return _backtrack(pen, z, f, grad, -grad, t.copy(), lower, upper)


def _backtrack(
    pen: _Penalty,
    z: FloatArray,
    f: FloatArray,
    grad: FloatArray,
    d: FloatArray,
    t: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
) -> tuple[BoolArray, FloatArray, FloatArray]:
    """Projected backtracking from z along d, halving each problem's step t (N,) (updated
    in place) until the Armijo test passes: (accepted, new z, t)."""
    accepted = np.zeros(z.shape[0], dtype=bool)
    z_new = z.copy()

    def armijo(pending: IntArray, trial: FloatArray, _: FloatArray) -> BoolArray:
        ft, _f = _Penalty(pen.problem.take(pending)).f(trial)
        return _armijo(ft, f[pending], grad[pending], trial - z[pending])

    pending = np.arange(z.shape[0])
    backtrack(z, d, t, pending, (lower, upper), armijo, (accepted, z_new), _MAX_HALVINGS)
    return accepted, z_new, t


def _newton_step(
    pen: _Penalty,
    z: FloatArray,
    f: FloatArray,
    grad: FloatArray,
    hess: FloatArray,
    mu: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
) -> tuple[BoolArray, FloatArray, FloatArray]:
    """Damped Gauss-Newton with mu adaptation: (accepted, new z, new mu)."""
    n_batch, n = z.shape
    accepted = np.zeros(n_batch, dtype=bool)
    z_new = z.copy()
    mu = mu.copy()
    held = _held(z, grad, lower, upper)
    free = (~held).astype(np.float64)
    # Frozen variables: their rows and columns become the identity, their step zero.
    h = hess * free[:, :, None] * free[:, None, :]
    h[:, np.arange(n), np.arange(n)] += 1.0 - free
    g = grad * free
    pending = np.arange(n_batch)
    for _ in range(_MAX_DAMPING_TRIES):
        hp = h[pending].copy()
        hp[:, np.arange(n), np.arange(n)] += mu[pending, None] * free[pending]
        d = -np.linalg.solve(hp, g[pending][..., None])[..., 0]
        trial = np.clip(z[pending] + d, lower, upper)
        sub = _Penalty(pen.problem.take(pending))
        ft, _ = sub.f(trial)
        ok = _armijo(ft, f[pending], grad[pending], trial - z[pending])
        accepted[pending[ok]] = True
        z_new[pending[ok]] = trial[ok]
        mu[pending[ok]] /= 3.0
        pending = pending[~ok]
        if pending.size == 0:
            break
        mu[pending] = np.maximum(mu[pending] * 10.0, 1e-12)
    return accepted, z_new, mu


def _bfgs_step(
    pen: _Penalty,
    z: FloatArray,
    f: FloatArray,
    grad: FloatArray,
    inv_h: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
) -> tuple[BoolArray, FloatArray]:
    """Quasi-Newton direction with a projected backtracking line search."""
    n_batch = z.shape[0]
    free = (~_held(z, grad, lower, upper)).astype(np.float64)
    d = -np.einsum("nij,nj->ni", inv_h * free[:, :, None] * free[:, None, :], grad)
    not_descent = np.einsum("ni,ni->n", d, grad) >= 0.0
    d[not_descent] = -(grad * free)[not_descent]
    inv_h[not_descent] = np.eye(z.shape[1])
    accepted, z_new, _ = _backtrack(pen, z, f, grad, d, np.ones(n_batch), lower, upper)
    return accepted, z_new


def _bfgs_update(inv_h: FloatArray, s: FloatArray, y: FloatArray) -> FloatArray:
    """BFGS update of inverse Hessians (N, n, n) with steps s and gradient changes y."""
    sy = np.einsum("ni,ni->n", s, y)
    ok = sy > 1e-12 * np.linalg.norm(s, axis=-1) * np.linalg.norm(y, axis=-1)
    out = inv_h.copy()
    if not ok.any():
        return out
    h, s, y, sy = inv_h[ok], s[ok], y[ok], sy[ok]
    rho = 1.0 / sy
    eye = np.eye(h.shape[-1])
    left = eye - rho[:, None, None] * s[:, :, None] * y[:, None, :]
    out[ok] = (
        left @ h @ np.swapaxes(left, -1, -2) + rho[:, None, None] * s[:, :, None] * s[:, None, :]
    )
    return out
