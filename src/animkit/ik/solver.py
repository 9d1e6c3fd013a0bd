"""``animkit.ik.Solver``: the state of an IK problem on a skeleton, held by the caller.

    solver = ak.ik.Solver(sk, [ak.ik.Pose("panda_hand_tcp", target)])
    res = solver.solve()                       # from the rest pose, restarts as needed
    res = solver.solve(p0, [ak.ik.Pose("panda_hand_tcp", other_target)])
    p = solver.step(p, constraints)            # one differential step (an editor's drag)

A solver fixes what does not depend on the targets: the constrained joints, the variables
(the parameters that move them, less the locked ones), their bounds and restart spreads,
the metric, the objective, the options (whose class names the method) and the compiled
solver's tables. Calls give new targets as constraints of the same kinds on the same
joints, points and weights, and start poses; targets with a leading batch shape (and p0
with one) are solved at once.

Units: lengths are measured against the figure's characteristic length L
(:attr:`animkit.Skeleton.characteristic_length`, see :mod:`animkit.ik.scaling`), so a
figure and its targets scaled by any factor converge alike. The metric M and the objective's
stiffness apply to lengths divided by L; an explicit ``position_tolerance`` is in the file's
unit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from animkit.errors import InputError
from animkit.ik import _batch, _compiled
from animkit.ik._kernel import KernelProblem
from animkit.ik._random import problem_keys
from animkit.ik.constraints import Constraint
from animkit.ik.differential import (
    DifferentialOptions,
    adaptive_damping,
    least_norm_step,
    nullspace_pull,
)
from animkit.ik.objectives import NaturalPose, Objective, _metric
from animkit.ik.options import SolverOptions, StepOptions, check_int
from animkit.ik.problem import skeleton_problem
from animkit.ik.result import IKResult, Outcome
from animkit.ik.scaling import scaled_problem
from animkit.ik.setup import (
    as_constraints,
    check_joints,
    check_reach,
    locked_mask,
    prepare,
    start_bound,
)
from animkit.skeleton import Skeleton
from animkit.typing import FloatArray, IntArray

__all__ = ["AUTO_RESTARTS", "BACKENDS", "Batch", "Solver"]


BACKENDS = ("auto", "numba", "numpy")
AUTO_RESTARTS = 50  # restarts=None: attempts for the problems that did not converge


@dataclass
class Batch:
    """One call's problems: shape B, packed targets per constraint (N, T), full start
    poses (N, P) clipped into the limits."""

    shape: tuple[int, ...]
    targets: list[FloatArray]
    base: FloatArray


class Solver:
    """IK on one skeleton with constraints of fixed kinds: reusable across calls.

    Args:
        sk: the skeleton.
        constraints: one or more :class:`Position`, :class:`Orientation`, :class:`Pose`
            (their targets are the default targets of :meth:`solve` and :meth:`step`).
        options: :class:`DifferentialOptions` (the default), :class:`PenaltyOptions` or
            :class:`SQPOptions`: the class names the method.
        objective: g(p), e.g. :class:`NaturalPose`. "differential": its gradient drives the
            null-space pull; "penalty": added to f; "sqp": the function minimized (default
            ``NaturalPose()``: the rest pose, identity stiffness).
        M: metric of the differential steps: None (identity), (P,) per-parameter stiffness
            (> 0: stiff joints move less) or (P, P) symmetric positive definite; lengths
            count in characteristic lengths.
        locked: joints or parameters (names or indices, or a (P,) bool mask) that keep
            their start values. Parameters that move no constrained joint always do.
        restarts: retries from seeded random poses inside the limits for the problems that
            did not converge, scheduled per problem inside the batch; None: up to
            ``AUTO_RESTARTS`` (50).
        seed: of the restarts (the draws depend on seed and target, not on batch order).
        backend: "auto" (compiled where supported: differential options, constraints with
            a ``kernel_kind`` and a quadratic or no objective; a small batch runs the
            reference while the compiled solver has not been compiled in this process, see
            :func:`animkit.skeleton.compiling.use_compiled`), "numba" (compiled, an error
            where unsupported) or "numpy" (the reference).

    Raises:
        InputError: bad arguments; a position constraint that no parameter can move (a
            chain of zero length without translations); UnknownNameError for an unknown
            joint or parameter.
    """

    def __init__(
        self,
        sk: Skeleton,
        constraints: Constraint | Sequence[Constraint],
        options: SolverOptions | None = None,
        *,
        objective: Objective | None = None,
        M: ArrayLike | None = None,
        locked: Sequence[str | int] | ArrayLike | None = None,
        restarts: int | None = None,
        seed: int = 0,
        backend: str = "auto",
    ) -> None:
        if not isinstance(sk, Skeleton):
            raise InputError(f"sk: expected a Skeleton, found {type(sk).__name__}")
        options = DifferentialOptions() if options is None else options
        if not isinstance(options, SolverOptions) or not options.method:
            raise InputError(
                "options: expected DifferentialOptions, PenaltyOptions or SQPOptions, found "
                f"{options!r}"
            )
        if backend not in BACKENDS:
            raise InputError(f"backend: expected one of {', '.join(BACKENDS)}, found {backend!r}")
        self.sk = sk
        self.constraints = as_constraints(constraints)
        self.method = options.method
        self.length = sk.characteristic_length
        self.options: Any = options.resolved(self.length)
        self.joints = check_joints(sk, self.constraints)
        self.chains = sk.chains(self.joints)
        free = self.chains.params
        # (a fresh writable array either way: the compiled solver sees one array type)
        self.free: IntArray = np.array(
            free[~locked_mask(sk, locked)[free]] if locked is not None else free
        )
        check_reach(sk, self.constraints, self.joints, self.free, self.chains)
        self.lower = np.ascontiguousarray(sk.lower[self.free])
        self.upper = np.ascontiguousarray(sk.upper[self.free])
        lengths = sk.length_params[self.free]
        finite = np.isfinite(self.lower) & np.isfinite(self.upper)
        self.span = np.where(finite, -1.0, np.where(lengths, 0.0, math.pi))
        self.cols = np.where(lengths, self.length, 1.0)
        self.rows = np.concatenate(
            [
                np.where(np.arange(c.size) < (3 if c.has_position else 0), 1.0 / self.length, 1.0)
                for c in self.constraints
            ]
        )
        if objective is None and self.method == "sqp":
            objective = NaturalPose()
        if objective is not None and not isinstance(objective, Objective):
            raise InputError(f"objective: expected an animkit.ik Objective, found {objective!r}")
        self.objective = None if objective is None else objective.bind(sk)
        self.m_inv = self._metric_inverse(M)
        self.metric_is_diagonal = M is None or np.ndim(M) == 1
        if not self.metric_is_diagonal:
            self.metric_is_diagonal = not np.any(self.m_inv - np.diag(np.diagonal(self.m_inv)))
        self.restarts = AUTO_RESTARTS if restarts is None else check_int(restarts, "restarts", 0)
        self.seed = check_int(seed, "seed", 0)
        self.compiled = self._use_compiled(backend)
        self.backend = backend
        self._structure = _structure(self.constraints)
        self._start_bound = start_bound(sk, self.length)
        self._layout: KernelProblem | None = None

    def __repr__(self) -> str:
        return (
            f"Solver({self.method}, {len(self.constraints)} constraint(s), "
            f"{self.free.size} variables, L={self.length:g})"
        )

    # ------------------------------------------------------------------- setup

    def _metric_inverse(self, M: ArrayLike | None) -> FloatArray:
        """(n, n) inverse of the metric on the free variables, in the file's units."""
        if M is None:
            return np.diag(self.cols * self.cols)
        m = _metric(M, "M", allow_zero=False)
        if m.shape[0] != self.sk.dof:
            raise InputError(
                f"M: expected shape ({self.sk.dof},) or ({self.sk.dof}, {self.sk.dof}), "
                f"found {m.shape}"
            )
        if m.ndim == 1:
            return np.diag(self.cols * self.cols / m[self.free])
        inv = np.linalg.inv(m[np.ix_(self.free, self.free)])
        return np.asarray(inv * self.cols[:, None] * self.cols, dtype=np.float64)

    def _use_compiled(self, backend: str) -> bool:
        if backend == "numpy" or not isinstance(self.options, DifferentialOptions):
            if backend == "numba":
                raise InputError(
                    f"backend 'numba': the compiled solver runs method 'differential', not "
                    f"{self.method!r}"
                )
            return False
        ok = all(c.kernel_kind is not None for c in self.constraints) and (
            self.objective is None or self.objective.quadratic() is not None
        )
        if not ok and backend == "numba":
            raise InputError(
                "backend 'numba': the compiled solver takes Position, Orientation and Pose "
                "constraints and a quadratic objective (sums of NaturalPose) only"
            )
        return ok

    @property
    def compiled_layout(self) -> KernelProblem:
        """The compiled solver's tables (built at the first compiled solve)."""
        if self._layout is None:
            self._layout = _compiled.layout(self)
        return self._layout

    def _batch(self, constraints: Constraint | Sequence[Constraint] | None, p0: Any) -> Batch:
        cons = self.constraints
        if constraints is not None:
            cons = as_constraints(constraints)
            if _structure(cons) != self._structure:
                raise InputError(
                    "constraints: expected the solver's kinds on the same joints, points and "
                    f"weights ({', '.join(map(repr, self.constraints))}), found "
                    f"{', '.join(map(repr, cons))}"
                )
        shape, targets, base = prepare(self.sk, cons, p0, self.length, self._start_bound)
        return Batch(shape, targets, base)

    # ------------------------------------------------------------------- solving

    def solve(
        self,
        p0: ArrayLike | None = None,
        constraints: Constraint | Sequence[Constraint] | None = None,
        *,
        warm_start: bool = False,
    ) -> IKResult:
        """Joint parameters that meet the constraints, for every problem of the batch.

        Args:
            p0: (..., P) start pose(s); default the rest pose. Clipped into the limits.
            constraints: new targets (the solver's kinds, joints, points and weights);
                default the solver's own.
            warm_start: the batch is a sequence (one leading dimension): problem i starts
                from problem i - 1's answer (IK over time).

        Returns:
            :class:`IKResult`; its fields carry the batch shape. Params are finite and
            inside the limits; an unreachable target gives ``converged`` False and the
            closest pose found.
        """
        batch = self._batch(constraints, p0)
        if (
            self.compiled
            and self.free.size
            and (self.backend == "numba" or _compiled.worth_compiling(self, batch.base.shape[0]))
        ):
            params, out = _compiled.solve(self, batch, warm_start)
            return self._result(batch, params, out)
        _, model = skeleton_problem(
            self.sk, self.constraints, batch.targets, batch.base, self.free, self.objective
        )
        if self.free.size == 0:
            c = model.value(np.zeros((batch.base.shape[0], 0)))
            pos, ori = model.errors(c)
            tol_p, tol_o = self.options.tolerances
            zeros = np.zeros(batch.base.shape[0], dtype=np.int64)
            out = Outcome(
                np.zeros((batch.base.shape[0], 0)), np.zeros_like(pos),
                (pos <= tol_p) & (ori <= tol_o), zeros, zeros + 1, pos, ori, {},
            )  # fmt: skip
            return self._result(batch, batch.base.copy(), out)
        with np.errstate(all="ignore"):  # a pose whose FK overflows is never accepted
            if warm_start:
                out = self._solve_sequence(batch)
            else:
                out = self._solve_numpy(batch, np.arange(batch.base.shape[0]))
        params = model.expand(out.z * self.cols)
        return self._result(batch, np.clip(params, self.sk.lower, self.sk.upper), out)

    def _solve_numpy(self, batch: Batch, index: IntArray, z0: FloatArray | None = None) -> Outcome:
        """The numpy reference on the problems ``index`` of the batch."""
        targets = [t[index] for t in batch.targets]
        base = batch.base[index]
        problem, _ = skeleton_problem(
            self.sk, self.constraints, targets, base, self.free, self.objective
        )
        scaled = scaled_problem(problem, self.rows, self.cols)
        z_start = base[:, self.free] / self.cols if z0 is None else z0
        keys = problem_keys(self.seed, np.concatenate(targets, axis=1))
        draws = _batch.Restarts(
            self.lower, self.upper, self.span, self.cols, keys, self.options.restart_spread
        )
        m_inv = self.m_inv / (self.cols[:, None] * self.cols)
        out = _batch.run_attempts(
            self.method, scaled, z_start, self.options, m_inv, self.restarts, draws, self.rows
        )
        if "multipliers" in out.extras:
            out.extras["multipliers"] = out.extras["multipliers"] * self.rows
        return out

    def _solve_sequence(self, batch: Batch) -> Outcome:
        """Problems in order, each starting from the previous answer."""
        outs: list[Outcome] = []
        for i in range(batch.base.shape[0]):
            z0 = None if not outs else outs[-1].z
            outs.append(self._solve_numpy(batch, np.array([i]), z0))
        return _batch.concatenate(outs)

    def _result(self, batch: Batch, params: FloatArray, out: Outcome) -> IKResult:
        sk = self.sk
        shape = batch.shape
        n = params.shape[0]
        obj = np.zeros(n) if self.objective is None else self.objective.value(params)
        history = out.extras.get("history")
        multipliers = out.extras.get("multipliers")
        kkt = out.extras.get("kkt")
        pos, ori = out.position_error, out.orientation_error
        if np.isnan(pos).any() or np.isnan(ori).any():  # forward kinematics overflowed
            pos = np.where(np.isnan(pos), np.inf, pos)
            ori = np.where(np.isnan(ori), np.inf, ori)
        return IKResult(
            params=params.reshape(*shape, sk.dof),
            converged=out.converged.reshape(shape),
            position_error=pos.reshape(shape),
            orientation_error=ori.reshape(shape),
            iterations=out.iterations.reshape(shape),
            attempts=out.attempts.reshape(shape),
            method=self.method,
            objective=obj.reshape(shape),
            history=None if history is None else history.reshape(*shape, history.shape[-1]),
            multipliers=None
            if multipliers is None
            else multipliers.reshape(*shape, multipliers.shape[-1]),
            kkt_residual=None if kkt is None else kkt.reshape(shape),
        )

    # ------------------------------------------------------------------- one step

    def step(
        self,
        p: ArrayLike,
        constraints: Constraint | Sequence[Constraint] | None = None,
        options: StepOptions | None = None,
    ) -> FloatArray:
        """One differential IK step from p: the pose an interactive editor shows next.

        dp = dp0 + M^-1 J^T y with (J M^-1 J^T + mu I) y = -alpha C(p) - J dp0 (the damped
        least-norm step; see :mod:`animkit.ik.differential`), dp0 = -gain/2 M^-1 grad g
        the pull toward the objective's minimum, joints that would cross a limit clamped;
        in the dimensionless units of :mod:`animkit.ik.scaling`.

        Args:
            p: (..., P) current pose(s) (clipped into the limits first).
            constraints: new targets, as for :meth:`solve`.
            options: :class:`~animkit.ik.options.StepOptions` (alpha, damping, singular
                threshold, null-space gain).

        Returns:
            (..., P) the new pose(s), finite and inside the limits.
        """
        o = StepOptions() if options is None else options
        if not isinstance(o, StepOptions):
            raise InputError(f"options: expected StepOptions, found {o!r}")
        batch = self._batch(constraints, p)
        out = batch.base.copy()
        if self.free.size:
            problem, _ = skeleton_problem(
                self.sk, self.constraints, batch.targets, batch.base, self.free, self.objective
            )
            sp = scaled_problem(problem, self.rows, self.cols)
            m_inv = self.m_inv / (self.cols[:, None] * self.cols)
            z = batch.base[:, self.free] / self.cols
            with np.errstate(all="ignore"):
                c, jac = sp.constraint.value_and_jacobian(z)
            # a pose whose forward kinematics is not finite stays where it is
            ok = np.isfinite(c).all(axis=-1) & np.isfinite(jac).all(axis=(-2, -1))
            if not ok.all():
                sp, z, c, jac = sp.take(np.flatnonzero(ok)), z[ok], c[ok], jac[ok]
            sqrt_w = np.sqrt(sp.constraint.weights)
            jw = jac * sqrt_w[:, None]
            if o.damping is None:
                mu = adaptive_damping(jw, m_inv, o.singular_threshold)
                trace = np.einsum("nai,ij,naj->n", jw, m_inv, jw)
                mu = np.maximum(mu, 1e-12 * (1.0 + trace / jw.shape[1]))
            else:
                mu = np.full(z.shape[0], o.damping)
            dz0 = nullspace_pull(sp, z, m_inv, o.nullspace_gain)
            try:
                dz = least_norm_step(
                    jw, -o.alpha * c * sqrt_w, m_inv, mu, z, sp.lower, sp.upper, dz0
                )
            except np.linalg.LinAlgError:
                raise InputError(
                    f"damping={o.damping!r}: the constraints' Jacobian is singular at p (a "
                    "direction no parameter can move); use damping=None (adaptive) or > 0"
                ) from None
            new = sp.clip(z + dz)
            if not np.isfinite(new).all():
                raise InputError(
                    f"damping={o.damping!r}: the step is not finite at p; use damping=None"
                )
            out[np.ix_(ok, self.free)] = np.clip(new * self.cols, self.lower, self.upper)
        return out.reshape(*batch.shape, self.sk.dof)


def _structure(cons: Sequence[Constraint]) -> tuple[Any, ...]:
    return tuple((type(c), c.joint, c.point.tobytes(), c.weight) for c in cons)
