"""The numpy reference runners of :class:`animkit.ik.Solver`: one attempt of a method on a
batch, restarts for the problems that did not converge, IK over time frame by frame.

Every runner works on the dimensionless problem (:mod:`animkit.ik.scaling`): variables
z' = z / cols; the restart draws are made in the file's units (the compiled solver's
formula) and divided by cols.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from animkit.ik._random import uniform
from animkit.ik.differential import DifferentialOptions, iterate
from animkit.ik.penalty import minimize as penalty_minimize
from animkit.ik.problem import Problem
from animkit.ik.result import Outcome
from animkit.ik.sqp import SQPOptions
from animkit.ik.sqp import minimize as sqp_minimize
from animkit.typing import FloatArray, IntArray

__all__ = ["Restarts", "run_attempts", "run_one"]


class Restarts:
    """Seeded restart poses of the free variables (n,): uniform over the middle fraction
    ``spread`` of the limit interval where both limits are finite, else the start value +
    (2u - 1) span; clipped into the limits.

    lower, upper, span: (n,) in the file's units (span -1 where both limits are finite);
    cols: (n,) the variables' scales; keys: (N,) problem keys; spread: in (0, 1]."""

    def __init__(
        self,
        lower: FloatArray,
        upper: FloatArray,
        span: FloatArray,
        cols: FloatArray,
        keys: NDArray[np.uint64],
        spread: float,
    ) -> None:
        self.lower, self.upper, self.span, self.cols, self.keys = lower, upper, span, cols, keys
        self.spread = spread

    def starts(self, idx: IntArray, attempt: int, z_start: FloatArray) -> FloatArray:
        """(len(idx), n) scaled start variables of ``attempt`` for the problems idx, whose
        first start was z_start (scaled)."""
        u = uniform(self.keys[idx], attempt, self.span.size)
        finite = self.span < 0.0
        lo = np.where(finite, self.lower, 0.0)
        hi = np.where(finite, self.upper, 0.0)
        inside = 0.5 * (lo + hi) + (u - 0.5) * (hi - lo) * self.spread
        around = z_start * self.cols + (2.0 * u - 1.0) * self.span
        z = np.clip(np.where(finite, inside, around), self.lower, self.upper)
        return np.asarray(z / self.cols, dtype=np.float64)


def run_one(
    method: str,
    problem: Problem,
    z0: FloatArray,
    options: Any,
    m_inv: FloatArray,
    stall: bool,
    report: Any = None,
) -> Outcome:
    """One attempt of a numpy solver on the batch (``report``: what the penalty history
    records, see :func:`animkit.ik.penalty.minimize`)."""
    ones = np.ones(z0.shape[0], dtype=np.int64)
    if method == "differential":
        d = iterate(problem, z0, m_inv, options, stall=stall)
        return Outcome(
            d.z, d.energy, d.converged, d.iterations, ones, d.position_error,
            d.orientation_error, {},
        )  # fmt: skip
    if method == "penalty":
        p = penalty_minimize(problem, z0, options, report)
        return Outcome(
            p.z, p.f, p.converged, p.iterations, ones, p.position_error, p.orientation_error,
            {"history": p.history},
        )  # fmt: skip
    s = sqp_minimize(problem, z0, options)
    return Outcome(
        s.z, s.merit, s.converged, s.iterations, ones, s.position_error, s.orientation_error,
        {"multipliers": s.multipliers, "kkt": s.kkt},
    )  # fmt: skip


def pad_history(a: FloatArray, width: int) -> FloatArray:
    if a.shape[1] >= width:
        return a
    return np.concatenate((a, np.repeat(a[:, -1:], width - a.shape[1], axis=1)), axis=1)


def _merge(best: Outcome, idx: IntArray, new: Outcome) -> None:
    """Keep, for the problems idx, the new outcome where it is better."""
    old_conv = best.converged[idx]
    better = (new.converged & ~old_conv) | (
        (new.converged == old_conv) & (new.score < best.score[idx])
    )
    best.iterations[idx] += new.iterations
    best.attempts[idx] += 1
    sel = idx[better]
    best.z[sel] = new.z[better]
    best.score[sel] = new.score[better]
    best.converged[sel] = new.converged[better]
    best.position_error[sel] = new.position_error[better]
    best.orientation_error[sel] = new.orientation_error[better]
    for key, value in new.extras.items():
        old = best.extras[key]
        if key == "history":
            width = max(old.shape[1], value.shape[1])
            old, value = pad_history(old, width), pad_history(value, width)
            best.extras[key] = old
        old[sel] = value[better]


def run_attempts(
    method: str,
    problem: Problem,
    z0: FloatArray,
    options: Any,
    m_inv: FloatArray,
    restarts: int,
    draws: Restarts,
    rows: FloatArray,
) -> Outcome:
    """The first attempt from z0 (N, n), then up to ``restarts`` more for the problems
    that did not converge, keeping each problem's best answer. ``rows``: the residual rows'
    scales; the penalty history records f in the file's units."""
    weights = problem.constraint.weights

    def report(z: FloatArray, c: FloatArray) -> FloatArray:
        u = c / rows
        return np.asarray(problem.objective_value(z) + np.einsum("ni,i,ni->n", u, weights, u))

    out = run_one(method, problem, z0, options, m_inv, restarts > 0, report)
    for attempt in range(1, restarts + 1):
        idx = np.flatnonzero(~out.converged)
        if idx.size == 0:
            break
        z_start = draws.starts(idx, attempt, z0[idx])
        sub = problem.take(idx)

        def sub_report(z: FloatArray, c: FloatArray, sub: Problem = sub) -> FloatArray:
            u = c / rows
            return np.asarray(sub.objective_value(z) + np.einsum("ni,i,ni->n", u, weights, u))

        new = run_one(method, sub, z_start, options, m_inv, attempt < restarts, sub_report)
        _merge(out, idx, new)
    if method == "sqp":
        _restore(problem, options, out)
    return out


def _restore(problem: Problem, options: SQPOptions, out: Outcome) -> None:
    """Where SQP could not meet the constraints (an unreachable target has no KKT point),
    the closest pose: least squares on the constraints (the differential solver) from
    SQP's last iterate, kept where it comes closer. The multipliers stay SQP's."""
    tol = options.tolerances
    idx = np.flatnonzero(~((out.position_error <= tol[0]) & (out.orientation_error <= tol[1])))
    if idx.size == 0:
        return
    sub = problem.take(idx)
    d = iterate(
        sub,
        out.z[idx],
        np.eye(out.z.shape[1]),
        DifferentialOptions(
            position_tolerance=tol[0], orientation_tolerance=tol[1], nullspace_gain=0.0
        ),
    )
    c = sub.constraint.value(out.z[idx])
    w = problem.constraint.weights
    before = 0.5 * np.einsum("ni,i,ni->n", c, w, c)
    better = d.energy < before
    sel = idx[better]
    out.z[sel] = d.z[better]
    out.position_error[sel] = d.position_error[better]
    out.orientation_error[sel] = d.orientation_error[better]


def concatenate(outs: list[Outcome]) -> Outcome:
    """The outcomes of consecutive sub-batches as one."""
    extras: dict[str, FloatArray] = {}
    for key in outs[0].extras:
        parts = [o.extras[key] for o in outs]
        if key == "history":
            width = max(p.shape[1] for p in parts)
            parts = [pad_history(p, width) for p in parts]
        extras[key] = np.concatenate(parts, axis=0)
    return Outcome(
        np.concatenate([o.z for o in outs]),
        np.concatenate([o.score for o in outs]),
        np.concatenate([o.converged for o in outs]),
        np.concatenate([o.iterations for o in outs]),
        np.concatenate([o.attempts for o in outs]),
        np.concatenate([o.position_error for o in outs]),
        np.concatenate([o.orientation_error for o in outs]),
        extras,
    )
