"""Solving a spacetime problem and reading the motion back, at the knots or at any time."""

from __future__ import annotations

import copy
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import InputError
from animkit.skeleton import Motion
from animkit.spacetime._flight import applies, bubbles
from animkit.spacetime.problem import Problem
from animkit.spacetime.solver import SolverOptions, interior_point
from animkit.spacetime.transcription import Transcription

__all__ = ["Result", "Sample", "initial_guess", "solve"]

Array = NDArray[Any]


@dataclass(frozen=True)
class Sample:
    """The motion at times t (shape S): p, pd, pdd, tau (S + (P,)), forces S + (K, 2) (x, z)
    of every contact point (zero where it does not touch)."""

    t: Array
    p: Array
    pd: Array
    pdd: Array
    tau: Array
    forces: Array


@dataclass
class Result:
    """A solved (or not) spacetime problem.

    Attributes:
        problem: the problem.
        converged: KKT residual <= tolerance and constraints met.
        kkt_residual: final scaled optimality error (as IPOPT measures it).
        violation: largest constraint violation, in the scaled units (lengths / L).
        iterations: SQP iterations.
        history: per iteration: objective, violation, kkt, mu, alpha, shift.
        times: (R,) s, the collocation times (knots and midpoints, phase by phase).
        params, rates, accelerations, torques: (R, P) at the collocation times.
        contact_forces: (R, K, 2) newtons on every contact point.
        phase_times: (phases + 1,) s, the optimized phase boundaries (take-off, landing).
        objective: the effort integral, sum over actuated joints of integral tau^2 dt.
        seconds: wall time of the solve.
    """

    problem: Problem
    converged: bool
    kkt_residual: float
    violation: float
    iterations: int
    history: list[dict[str, float]]
    times: Array
    params: Array
    rates: Array
    accelerations: Array
    torques: Array
    contact_forces: Array
    phase_times: Array
    objective: float
    x: Array = field(repr=False)
    transcription: Transcription = field(repr=False)
    duals: tuple[Array, Array, Array] = field(repr=False, default=())  # type: ignore[assignment]
    seconds: float = 0.0

    @property
    def knots(self) -> Array:
        """Indices of the knot rows (every other collocation row, phase ends included)."""
        return np.flatnonzero(self.transcription.row_local % 2 == 0)

    def sample(self, t: ArrayLike) -> Sample:
        """p, pd, pdd, tau and contact forces at times t (any shape), by the collocation
        polynomials: a and f quadratic on each interval (in flight the root's a quartic,
        see :mod:`animkit.spacetime._flight`), pd and p its exact integrals."""
        tr = self.transcription
        ta = np.asarray(t, dtype=np.float64)
        flat = ta.reshape(-1)
        bounds = self.phase_times
        if (flat < bounds[0] - 1e-9).any() or (flat > bounds[-1] + 1e-9).any():
            raise InputError(f"sample: expected times in [{bounds[0]}, {bounds[-1]}] s")
        ph = np.clip(np.searchsorted(bounds, flat, side="right") - 1, 0, tr.nT - 1)
        nint = np.array(tr.nint)
        h = (bounds[1:] - bounds[:-1])[ph] / nint[ph]
        u = (flat - bounds[ph]) / h
        i = np.clip(np.floor(u).astype(np.int64), 0, nint[ph] - 1)
        s = u - i
        r0 = np.array(tr.phase_row0)[ph] + 2 * i
        Z, _ = tr.unscale(self.x)
        zk, zm, zk1 = Z[r0], Z[r0 + 1], Z[r0 + 2]
        P = tr.P
        s_ = s[:, None]
        b0, bm, b1 = 2 * s_**2 - 3 * s_ + 1, 4 * s_ - 4 * s_**2, 2 * s_**2 - s_
        # integrals of the Lagrange basis: once (i1) and twice (i2), in units of h, h^2
        i1 = (
            2 * s_**3 / 3 - 1.5 * s_**2 + s_,
            2 * s_**2 - 4 * s_**3 / 3,
            2 * s_**3 / 3 - s_**2 / 2,
        )
        i2 = (s_**4 / 6 - s_**3 / 2 + s_**2 / 2, 2 * s_**3 / 3 - s_**4 / 3, s_**4 / 6 - s_**3 / 6)
        A = [zk[:, 2 * P : 3 * P], zm[:, 2 * P : 3 * P], zk1[:, 2 * P : 3 * P]]
        hh = h[:, None]
        pdd = b0 * A[0] + bm * A[1] + b1 * A[2]
        pd = zk[:, P : 2 * P] + hh * sum(c * a for c, a in zip(i1, A, strict=True))
        p = (
            zk[:, :P]
            + hh * s_ * zk[:, P : 2 * P]
            + hh**2 * sum(c * a for c, a in zip(i2, A, strict=True))
        )
        # in flight, the root's acceleration bubbles (animkit.spacetime._flight)
        cols = tr.flight.bubble[ph, i]  # (N, P, 2)
        if (cols >= 0).any():
            xu = self.x * tr.D
            b = np.where(cols >= 0, xu[np.maximum(cols, 0)], 0.0)
            w, w1, w2 = (q[:, None, :] for q in bubbles(s))
            pdd = pdd + (w * b).sum(-1)
            pd = pd + hh * (w1 * b).sum(-1)
            p = p + hh**2 * (w2 * b).sum(-1)
        F = [zk[:, 3 * P :], zm[:, 3 * P :], zk1[:, 3 * P :]]
        f = b0 * F[0] + bm * F[1] + b1 * F[2]
        zz = np.concatenate([p, pd, pdd, f], axis=-1)
        Y, _ = tr.rows(zz)
        shape = ta.shape
        return Sample(
            ta,
            p.reshape(*shape, P),
            pd.reshape(*shape, P),
            pdd.reshape(*shape, P),
            Y[:, :P].reshape(*shape, P),
            f.reshape(*shape, tr.ncp, 2),
        )

    @property
    def motion(self) -> Motion:
        """The motion at 60 frames per second (:meth:`to_motion` for another rate)."""
        return self.to_motion(60.0)

    def to_motion(self, fps: float = 60.0) -> Motion:
        """The motion sampled at ``fps`` frames per second, as a :class:`Motion`."""
        t = np.arange(0.0, self.phase_times[-1] + 1e-9, 1.0 / fps)
        p = self.problem.model.skeleton_params(self.sample(t).p)
        return Motion(self.problem.skeleton, p, 1.0 / fps)


def initial_guess(prob: Problem, tr: Transcription) -> Array:
    """A standing guess: the pose at t = 0 slid linearly to the pose at the end, at rest
    otherwise, with the weight shared by the contact points of each stance."""
    sk = prob.skeleton
    start = np.array(sk.rest, dtype=np.float64)
    end = start.copy()
    for t in prob.targets:
        if t.kind == "pose":
            (start if t.time <= 1e-12 else end)[t.params] = t.values
            if t.time <= 1e-12 and not any(
                u.kind == "pose" and u.time >= prob.duration - 1e-12 for u in prob.targets
            ):
                end[t.params] = t.values
    starts = np.concatenate([[0.0], np.cumsum(tr.spans0)])
    times = starts[tr.row_phase] + tr.row_local / 2 * (tr.spans0 / np.array(tr.nint))[tr.row_phase]
    w = (times / prob.duration)[:, None]
    Z = np.zeros((tr.R, tr.nz))
    P = tr.P
    start, end = prob.model.problem_params(start), prob.model.problem_params(end)
    Z[:, :P] = (1 - w) * start + w * end
    Z[:, P : 2 * P] = (end - start) / prob.duration
    # flights: the root translations follow the ballistic arc between the stances
    trans = np.flatnonzero(prob.model.root_translation)
    up = [j for j in trans if abs(prob.model.origin_lin[0][1, j]) > 0.5]
    for ph, (_, _, act) in enumerate(tr.phases):
        if act:
            continue
        rows = tr.row_phase == ph
        t0, t1 = starts[ph], starts[ph + 1]
        tau = times[rows] - t0
        span = t1 - t0
        for j in trans:
            q0, q1 = Z[rows, j][0], Z[rows, j][-1]
            grav = prob.model.gravity if j in up else 0.0
            v0 = (q1 - q0) / span + 0.5 * grav * span
            Z[rows, j] = q0 + v0 * tau - 0.5 * grav * tau**2
            Z[rows, P + j] = v0 - grav * tau
            Z[rows, 2 * P + j] = -grav
    weight = prob.model.total_mass * prob.model.gravity
    for r in range(tr.R):
        k = np.flatnonzero(tr.active_cp[r])
        if k.size:
            Z[r, 3 * P + 2 * k + 1] = weight / k.size
    return tr.scale(Z, tr.spans0.copy())


#: the acceleration weight of the first, easier solve (see :func:`solve`)
WARMUP_SMOOTHNESS = 1e-3
#: iterations allowed to the solve that adds the flight laws to the first solve's answer
CONTINUATION_ITERATIONS = 50


def solve(
    prob: Problem,
    initial: Result | ArrayLike | None = None,
    max_iterations: int = 200,
    tolerance: float = 1e-6,
    callback: Callable[[int, dict[str, float]], None] | None = None,
    warmup: bool = True,
) -> Result:
    """Solve ``prob`` by sparse interior-point SQP.

    ``initial``: a previous :class:`Result` of a problem with the same grid and constraints
    (continuation: its primal-dual point starts this solve), (n,) scaled variables, or None
    for the standing guess. From the standing guess (``warmup``), the problem is first
    solved with a mean-squared-acceleration term of weight 1e-3 (well conditioned: light
    parts cannot wander) and without the flight's conservation laws (the plain
    collocation; from a standing guess the laws alone lead to a worse minimum that does
    not crouch), then re-solved from that answer with the problem's own weight and laws
    (at most ``CONTINUATION_ITERATIONS`` with the laws; where that fails, as when the
    plain collocation's flight is far from ballistic, the problem is solved from the
    standing guess directly).
    A solve that does not converge is tried once more with the inequality multipliers
    started on the central path (``SolverOptions.centred``); ``iterations`` and
    ``history`` then count both. Never raises on non-convergence: read ``converged``.
    """
    t0 = time.perf_counter()
    spent: Result | None = None  # a continuation that did not converge
    easier = prob.smoothness < WARMUP_SMOOTHNESS or applies(prob)
    if initial is None and warmup and easier:
        easy = copy.copy(prob)
        easy.smoothness = max(prob.smoothness, WARMUP_SMOOTHNESS)
        easy.flight_laws = False
        first = _solve(easy, None, max_iterations, tolerance, callback, 0.1)
        if first.converged:
            left = max(max_iterations - first.iterations, 1)
            if easy.flight_laws != prob.flight_laws:
                left = min(left, CONTINUATION_ITERATIONS)
            out = _solve(prob, first, left, tolerance, callback, 1e-4)
            out.iterations += first.iterations
            out.history = first.history + out.history
            if out.converged:
                out.seconds = time.perf_counter() - t0
                return out
            spent = out
            max_iterations = max(max_iterations - out.iterations, 1)
    mu0 = 0.1 if initial is None else 1e-4
    out = _solve(prob, initial, max_iterations, tolerance, callback, mu0)
    if spent is not None:
        out.iterations += spent.iterations
        out.history = spent.history + out.history
    if not out.converged:
        # a second start with the inequality multipliers on the central path
        again = _solve(prob, initial, max_iterations, tolerance, callback, mu0, centred=True)
        again.iterations += out.iterations
        again.history = out.history + again.history
        if again.converged or again.kkt_residual < out.kkt_residual:
            out = again
    out.seconds = time.perf_counter() - t0
    return out


def _solve(
    prob: Problem,
    initial: Result | ArrayLike | None,
    max_iterations: int,
    tolerance: float,
    callback: Callable[[int, dict[str, float]], None] | None,
    mu_init: float,
    centred: bool = False,
) -> Result:
    tr = Transcription(prob)
    y0 = z0 = s0 = None
    if initial is None:
        x0 = initial_guess(prob, tr)
    elif isinstance(initial, Result):
        old = initial.transcription
        if old.n == tr.n and old.m_eq == tr.m_eq and old.m_in == tr.m_in:
            x0 = initial.x.copy()
            y0, z0, s0 = initial.duals
        elif _adds_flight_laws(old, tr):
            # the same grid plus the flight laws: their rows and unknowns come last
            x0 = tr.scale(*old.unscale(initial.x))
            y, z0, s0 = initial.duals
            y0 = np.concatenate([y, np.zeros(tr.m_eq - old.m_eq)])
        else:
            Zo, To = old.unscale(initial.x)
            x0 = tr.scale(Zo, To) if Zo.shape == (tr.R, tr.nz) else initial_guess(prob, tr)
    else:
        x0 = np.asarray(initial, dtype=np.float64)
    opts = SolverOptions(
        max_iterations=max_iterations, tolerance=tolerance, mu_init=mu_init, centred=centred
    )
    out = interior_point(tr, x0, opts, callback, y0, z0, s0)
    Z, T = tr.unscale(out.x)
    Y, _ = tr.rows(Z)
    P = tr.P
    bounds = np.concatenate([[0.0], np.cumsum(T)])
    times = bounds[tr.row_phase] + tr.row_local / 2 * (T / np.array(tr.nint))[tr.row_phase]
    h = T[tr.row_phase] / np.array(tr.nint)[tr.row_phase]
    act = Y[:, :P] * prob.model.actuated
    effort = float((h * tr.row_weight * (act * act).sum(-1)).sum())
    return Result(
        prob,
        out.converged,
        out.kkt_residual,
        out.violation,
        out.iterations,
        out.history,
        times,
        Z[:, :P],
        Z[:, P : 2 * P],
        Z[:, 2 * P : 3 * P],
        Y[:, :P],
        Z[:, 3 * P :].reshape(tr.R, tr.ncp, 2),
        bounds,
        effort,
        out.x,
        tr,
        (out.y, out.z, out.s),
    )


def _adds_flight_laws(old: Transcription, tr: Transcription) -> bool:
    """Whether ``tr`` is ``old``'s transcription with the flight laws added (same rows,
    inequalities, and equalities before the laws')."""
    return (
        old.flight.m == 0
        and tr.flight.m > 0
        and old.mask.shape == tr.mask.shape
        and bool((old.mask == tr.mask).all())
        and old.m_in == tr.m_in
        and old.m_eq + tr.flight.m == tr.m_eq
    )
