"""``animkit.ik.solve``: one entry point for the three solver families, batched, with restarts.

    res = ak.ik.solve(sk, [ak.ik.Pose("panda_hand_tcp", target)], method="differential")
    res.params, res.converged, res.position_error, res.orientation_error, res.iterations

Targets with a leading batch shape (and p0 with one) are solved at once: the numpy solvers
work on the whole batch with array operations, the compiled solver runs over problems in
parallel. ``restarts=N`` retries the problems that did not converge from up to N seeded
random poses inside the limits, keeping the best answer. Returned params are always finite
and inside the joint limits; an unreachable target gives ``converged`` False and the
closest pose found.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import InputError, UnknownNameError
from animkit.ik import _kernel
from animkit.ik._random import problem_keys, uniform
from animkit.ik.constraints import Constraint
from animkit.ik.differential import (
    DifferentialOptions,
    adaptive_damping,
    iterate,
    least_norm_step,
    nullspace_pull,
)
from animkit.ik.objectives import NaturalPose, Objective, _metric
from animkit.ik.penalty import OPTIMIZERS, PenaltyOptions
from animkit.ik.penalty import minimize as penalty_minimize
from animkit.ik.problem import Problem, involved_parameters, skeleton_problem
from animkit.ik.sqp import SQPOptions
from animkit.ik.sqp import minimize as sqp_minimize
from animkit.skeleton import Skeleton

__all__ = ["BACKENDS", "METHODS", "IKResult", "differential_step", "solve"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

METHODS = ("differential", "penalty", "sqp")
BACKENDS = ("auto", "numba", "numpy")
_DEFAULT_ITERATIONS = {"differential": 100, "penalty": 100, "sqp": 100}
_GRADIENT_ITERATIONS = 1000


@dataclass(eq=False)
class IKResult:
    """What :func:`solve` found, for every problem of the batch (leading shape ``B``).

    Attributes:
        params: (*B, P) joint parameters, finite, inside the limits.
        converged: (*B,) the constraints meet their tolerances (for "sqp" also the KKT
            conditions).
        position_error: (*B,) largest position error over the constraints, length unit.
        orientation_error: (*B,) largest orientation error, radians.
        iterations: (*B,) iterations over all attempts.
        attempts: (*B,) 1 + the restarts used.
        method: the solver family.
        objective: (*B,) g(params), 0 without an objective.
        history: "penalty": (*B, K) f at the start and after every iteration of the
            returned attempt (past its last iteration it repeats the last value); else None.
        multipliers: "sqp": (*B, m) Lagrange multipliers of the stacked constraint rows;
            else None.
        kkt_residual: "sqp": (*B,) |grad g + J^T lambda| (less components held at a
            bound); else None.
    """

    params: FloatArray
    converged: BoolArray
    position_error: FloatArray
    orientation_error: FloatArray
    iterations: IntArray
    attempts: IntArray
    method: str
    objective: FloatArray
    history: FloatArray | None = None
    multipliers: FloatArray | None = None
    kkt_residual: FloatArray | None = None


# --------------------------------------------------------------------------- preparation


@dataclass
class _Plan:
    """What a set of constraints on a skeleton fixes, whatever the targets (cached).

    joints: the constrained joints; free: (n,) the variables (parameters that move a
    constrained joint, less the locked ones); span: (n,) restart spread, -1 where both
    limits are finite (draw between them), pi for other angles, 0 for other translations.
    """

    sk: Skeleton
    joints: list[int]
    free: IntArray
    lower: FloatArray
    upper: FloatArray
    span: FloatArray
    kernel: dict[str, Any]


@dataclass
class _Setup:
    sk: Skeleton
    constraints: tuple[Constraint, ...]
    shape: tuple[int, ...]
    targets: list[FloatArray]  # per constraint, (N, packed_size)
    base: FloatArray  # (N, P), p0 clipped into the limits
    plan: _Plan
    objective: Objective | None

    @property
    def free(self) -> IntArray:
        return self.plan.free


def _as_constraints(constraints: Constraint | Sequence[Constraint]) -> tuple[Constraint, ...]:
    items = (constraints,) if isinstance(constraints, Constraint) else tuple(constraints)
    if not items:
        raise InputError("constraints: expected at least one constraint, found none")
    for i, c in enumerate(items):
        if not isinstance(c, Constraint):
            raise InputError(
                f"constraints[{i}]: expected a Position, Orientation or Pose, found {c!r}"
            )
        if c.time_varying:
            raise InputError(
                f"constraints[{i}] {c!r}: the target varies in time; sample it with .at(t) "
                "or use animkit.ik.solve_motion"
            )
    return items


def _check_joints(sk: Skeleton, constraints: Sequence[Constraint]) -> list[int]:
    joints = []
    for i, c in enumerate(constraints):
        try:
            joints.append(sk.joint_index(c.joint))
        except UnknownNameError as exc:
            raise UnknownNameError(f"constraints[{i}]: {exc}") from None
        except InputError as exc:
            raise InputError(f"constraints[{i}]: {exc}") from None
    return joints


def _locked_mask(sk: Skeleton, locked: Sequence[str | int] | ArrayLike | None) -> BoolArray:
    mask = np.zeros(sk.dof, dtype=bool)
    if locked is None:
        return mask
    if isinstance(locked, np.ndarray) and locked.dtype == bool:
        if locked.shape != (sk.dof,):
            raise InputError(f"locked: expected a mask of shape ({sk.dof},), found {locked.shape}")
        return locked.copy()
    items = [locked] if isinstance(locked, str | int) else list(locked)  # type: ignore[arg-type]
    for k, item in enumerate(items):
        if isinstance(item, str):
            if item in sk.param_names:
                mask[sk.param_index(item)] = True
            elif item in sk.names:
                mask[sk.param_slice(item)] = True
            else:
                raise UnknownNameError(
                    f"locked[{k}]: unknown joint or parameter {item!r}; parameters: "
                    f"{', '.join(sk.param_names[:40])}{' ...' if sk.dof > 40 else ''}"
                )
        elif isinstance(item, int | np.integer) and not isinstance(item, bool):
            if not 0 <= int(item) < sk.dof:
                raise InputError(
                    f"locked[{k}]: expected a parameter index 0..{sk.dof - 1}, found {item}"
                )
            mask[int(item)] = True
        else:
            raise InputError(
                f"locked[{k}]: expected a joint or parameter name or index, found {item!r}"
            )
    return mask


def _rotational(sk: Skeleton) -> BoolArray:
    """(P,) True for rotation parameters (angles), False for translations."""
    out = np.zeros(sk.dof, dtype=bool)
    for j, jt in enumerate(sk.joints):
        first = sk.param_slice(j).start
        if first >= sk.param_slice(j).stop:
            continue
        for prim in jt.primitives:
            if prim.kind == "exp":
                out[first + prim.param : first + prim.param + 3] = True
            elif prim.kind == "rotate":
                out[first + prim.param] = True
    return out


_PLANS: dict[Any, _Plan] = {}
_PLAN_CACHE_SIZE = 256


def _locked_key(locked: object) -> Any:
    if locked is None:
        return None
    if isinstance(locked, np.ndarray):
        return ("mask", locked.dtype.str, locked.shape, locked.tobytes())
    if isinstance(locked, str | int):
        return (locked,)
    try:
        key: tuple[Any, ...] = tuple(cast(Iterable[Any], locked))
        hash(key)
    except TypeError:
        return NotImplemented
    return key


def _plan(
    sk: Skeleton, cons: tuple[Constraint, ...], locked: Sequence[str | int] | ArrayLike | None
) -> _Plan:
    lk = _locked_key(locked)
    key = (
        id(sk),
        tuple((type(c), c.joint, c.point.tobytes(), c.weight) for c in cons),
        lk,
    )
    plan = _PLANS.get(key) if lk is not NotImplemented else None
    if plan is not None and plan.sk is sk:
        return plan
    joints = _check_joints(sk, cons)
    free = involved_parameters(sk, joints)
    free = free[~_locked_mask(sk, locked)[free]]
    lo = np.ascontiguousarray(sk.lower[free])
    hi = np.ascontiguousarray(sk.upper[free])
    finite = np.isfinite(lo) & np.isfinite(hi)
    span = np.where(finite, -1.0, np.where(_rotational(sk)[free], math.pi, 0.0))
    plan = _Plan(sk, joints, free, lo, hi, span, {})
    if lk is not NotImplemented:
        if len(_PLANS) >= _PLAN_CACHE_SIZE:
            _PLANS.clear()
        _PLANS[key] = plan
    return plan


def _prepare(
    sk: Skeleton,
    constraints: Constraint | Sequence[Constraint],
    p0: ArrayLike | None,
    objective: Objective | None,
    locked: Sequence[str | int] | ArrayLike | None,
) -> _Setup:
    if not isinstance(sk, Skeleton):
        raise InputError(f"sk: expected a Skeleton, found {type(sk).__name__}")
    cons = _as_constraints(constraints)
    plan = _plan(sk, cons, locked)
    if p0 is None:
        start = np.clip(sk.rest, sk.lower, sk.upper)
    else:
        try:
            start = np.asarray(p0, dtype=np.float64)
        except (TypeError, ValueError):
            raise InputError(
                f"p0: expected numbers of shape (..., {sk.dof}), found {p0!r}"
            ) from None
        if start.ndim == 0 or start.shape[-1] != sk.dof:
            raise InputError(
                f"p0: expected shape (..., {sk.dof}) (one value per parameter), found {start.shape}"
            )
        if not np.isfinite(start).all():
            index = np.argwhere(~np.isfinite(start))[0].tolist()
            raise InputError(
                f"p0: expected finite numbers, found {start[tuple(index)]} at index {index}"
            )
        start = np.minimum(np.maximum(start, sk.lower), sk.upper)
    shapes = [start.shape[:-1]] + [c.batch_shape for c in cons]
    shape = shapes[0] if all(s == shapes[0] for s in shapes) else None
    if shape is None:
        try:
            shape = np.broadcast_shapes(*shapes)
        except ValueError:
            listed = ", ".join(f"constraints[{i}]: {c.batch_shape}" for i, c in enumerate(cons))
            raise InputError(
                f"batch shapes do not broadcast: p0: {start.shape[:-1]}, {listed}"
            ) from None
    n = math.prod(shape)
    if start.shape[:-1] == shape:
        base = np.array(start.reshape(n, sk.dof), dtype=np.float64, order="C")
    else:
        base = np.ascontiguousarray(np.broadcast_to(start, (*shape, sk.dof)).reshape(n, sk.dof))
    targets = [
        c.packed.reshape(n, c.packed_size)
        if c.batch_shape == shape
        else np.broadcast_to(c.packed, (*shape, c.packed_size)).reshape(n, c.packed_size)
        for c in cons
    ]
    bound = None
    if objective is not None:
        if not isinstance(objective, Objective):
            raise InputError(f"objective: expected an animkit.ik Objective, found {objective!r}")
        bound = objective.bind(sk)
    return _Setup(sk, cons, shape, targets, base, plan, bound)


def _restart_starts(
    plan: _Plan, keys: NDArray[np.uint64], attempt: int, start: FloatArray
) -> FloatArray:
    """(N, n) restart poses: uniform between the limits where both are finite, else the
    start value + (2u - 1) span; clipped into the limits (the compiled solver's formula)."""
    u = uniform(keys, attempt, plan.free.size)
    finite = plan.span < 0.0
    lo = np.where(finite, plan.lower, 0.0)
    inside = lo + u * (np.where(finite, plan.upper, 0.0) - lo)
    around = start + (2.0 * u - 1.0) * plan.span
    return np.clip(np.where(plan.span < 0.0, inside, around), plan.lower, plan.upper)


def _metric_inverse(setup: _Setup, M: ArrayLike | None) -> FloatArray:
    """(n, n) inverse of the metric M restricted to the free parameters."""
    n = setup.free.size
    if M is None:
        eye = setup.plan.kernel.get("eye")
        if eye is None:
            eye = setup.plan.kernel["eye"] = np.eye(n)
        return eye
    m = _metric(M, "M", allow_zero=False)
    if m.shape[0] != setup.sk.dof:
        raise InputError(
            f"M: expected shape ({setup.sk.dof},) or ({setup.sk.dof}, {setup.sk.dof}), "
            f"found {m.shape}"
        )
    if m.ndim == 1:
        return np.diag(1.0 / m[setup.free])
    return np.asarray(np.linalg.inv(m[np.ix_(setup.free, setup.free)]), dtype=np.float64)


# --------------------------------------------------------------------------- running


@dataclass
class _Outcome:
    """Per-problem outcome of one method over all attempts (N problems)."""

    z: FloatArray
    score: FloatArray
    converged: BoolArray
    iterations: IntArray
    attempts: IntArray
    position_error: FloatArray
    orientation_error: FloatArray
    extras: dict[str, FloatArray]


def _run_numpy(
    method: str,
    problem: Problem,
    z0: FloatArray,
    options: Any,
    m_inv: FloatArray,
    stall: bool,
) -> _Outcome:
    """One attempt of a numpy solver on the batch."""
    n_batch = z0.shape[0]
    ones = np.ones(n_batch, dtype=np.int64)
    if method == "differential":
        d = iterate(problem, z0, m_inv, options, stall=stall)
        return _Outcome(
            d.z,
            d.energy,
            d.converged,
            d.iterations,
            ones,
            d.position_error,
            d.orientation_error,
            {},
        )
    if method == "penalty":
        p = penalty_minimize(problem, z0, options)
        return _Outcome(
            p.z,
            p.f,
            p.converged,
            p.iterations,
            ones,
            p.position_error,
            p.orientation_error,
            {"history": p.history},
        )
    s = sqp_minimize(problem, z0, options)
    return _Outcome(
        s.z,
        s.merit,
        s.converged,
        s.iterations,
        ones,
        s.position_error,
        s.orientation_error,
        {"multipliers": s.multipliers, "kkt": s.kkt},
    )


def _pad_history(a: FloatArray, width: int) -> FloatArray:
    if a.shape[1] >= width:
        return a
    return np.concatenate((a, np.repeat(a[:, -1:], width - a.shape[1], axis=1)), axis=1)


def _merge(best: _Outcome, idx: IntArray, new: _Outcome) -> None:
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
            old, value = _pad_history(old, width), _pad_history(value, width)
            best.extras[key] = old
        old[sel] = value[better]


def _solve_numpy(
    method: str,
    setup: _Setup,
    problem: Problem,
    options: Any,
    m_inv: FloatArray,
    restarts: int,
    seed: int,
) -> _Outcome:
    z0 = setup.base[:, setup.free]
    out = _run_numpy(method, problem, z0, options, m_inv, stall=restarts > 0)
    if restarts > 0:
        _restart(method, setup, problem, options, m_inv, restarts, seed, z0, out)
    if method == "sqp":
        _restore(problem, options, out)
    return out


def _restart(
    method: str,
    setup: _Setup,
    problem: Problem,
    options: Any,
    m_inv: FloatArray,
    restarts: int,
    seed: int,
    z0: FloatArray,
    out: _Outcome,
) -> None:
    """Retry the problems that did not converge from seeded random starts (in place)."""
    keys = problem_keys(seed, np.concatenate(setup.targets, axis=1))
    for attempt in range(1, restarts + 1):
        idx = np.flatnonzero(~out.converged)
        if idx.size == 0:
            break
        z_start = _restart_starts(setup.plan, keys[idx], attempt, z0[idx])
        new = _run_numpy(
            method, problem.take(idx), z_start, options, m_inv, stall=attempt < restarts
        )
        _merge(out, idx, new)


def _restore(problem: Problem, options: SQPOptions, out: _Outcome) -> None:
    """Where SQP could not meet the constraints (an unreachable target has no KKT point),
    the closest pose: least squares on the constraints (the differential solver) from
    SQP's last iterate, kept where it comes closer. The multipliers stay SQP's."""
    tol = (options.position_tolerance, options.orientation_tolerance)
    idx = np.flatnonzero((out.position_error > tol[0]) | (out.orientation_error > tol[1]))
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


_CONSTRAINT_KIND = {
    "Position": _kernel.POSITION,
    "Orientation": _kernel.ORIENTATION,
    "Pose": _kernel.POSE,
}


def kernel_supports(constraints: Sequence[Constraint], objective: Objective | None) -> bool:
    """Whether the compiled solver handles these constraints and objective."""
    return all(type(c).__name__ in _CONSTRAINT_KIND for c in constraints) and (
        objective is None or objective.quadratic() is not None
    )


def _kernel_layout(setup: _Setup) -> dict[str, Any]:
    """The compiled solver's tables for the plan (built once per plan)."""
    plan = setup.plan
    if "tables" in plan.kernel:
        return plan.kernel
    sk = setup.sk
    tables = _kernel.build_tables(sk, sorted(set(plan.joints)))
    n_cons = len(setup.constraints)
    con_i = np.empty((n_cons, 4), dtype=np.int64)
    con_f = np.empty((n_cons, 4))
    anc = np.zeros((n_cons, tables.slot_parent.shape[0]), dtype=np.int8)
    row = toff = 0
    for k, (c, j) in enumerate(zip(setup.constraints, plan.joints, strict=True)):
        con_i[k] = (_CONSTRAINT_KIND[type(c).__name__], tables.slot_of_joint[j], row, toff)
        con_f[k, :3] = c.point
        con_f[k, 3] = math.sqrt(c.weight)
        for a in sk.ancestors(j):
            anc[k, tables.slot_of_joint[a]] = 1
        row += c.size
        toff += c.packed_size
    colmap = np.full(sk.dof, -1, dtype=np.int64)
    colmap[plan.free] = np.arange(plan.free.size)
    plan.kernel.update(
        tables=tables,
        con_i=con_i,
        con_f=con_f,
        anc=anc,
        colmap=colmap,
        rows=row,
        no_rows=np.zeros((0, sk.dof)),
        no_h=np.zeros(plan.free.size),
    )
    return plan.kernel


def _solve_kernel(
    setup: _Setup,
    options: DifferentialOptions,
    m_inv: FloatArray,
    restarts: int,
    seed: int,
    sequential: bool = False,
) -> tuple[FloatArray, _Outcome]:
    lay = _kernel_layout(setup)
    plan = setup.plan
    free = plan.free
    targets = setup.targets[0] if len(setup.targets) == 1 else np.concatenate(setup.targets, axis=1)
    targets = np.ascontiguousarray(targets)
    if not targets.flags.writeable:
        targets = targets.copy()
    quad = None if setup.objective is None else setup.objective.quadratic()
    if quad is None:
        g_rows = lay["no_rows"]
        h_free = lay["no_h"]
    else:
        g_rows = np.ascontiguousarray(quad[0][free])
        h_free = np.ascontiguousarray(quad[1][free])
    opt_f = np.array(
        [
            options.alpha,
            options.nullspace_gain,
            options.damping,
            options.min_damping,
            options.position_tolerance,
            options.orientation_tolerance,
        ]
    )
    diagonal = m_inv is lay.get("eye") or not np.any(m_inv - np.diag(np.diagonal(m_inv)))
    opt_i = np.array(
        [options.max_iterations, restarts, 0 if quad is None else 1, seed, int(diagonal)],
        dtype=np.int64,
    )
    params, out_f, out_i = _kernel.solve_batch(
        lay["tables"], lay["con_i"], lay["con_f"], lay["anc"], lay["colmap"], free,
        lay["rows"], setup.base, targets, plan.lower, plan.upper, plan.span,
        np.ascontiguousarray(m_inv), g_rows, h_free, opt_f, opt_i, sequential,
    )  # fmt: skip
    outcome = _Outcome(
        params[:, free],
        out_f[:, 0],
        out_i[:, 2].astype(bool),
        out_i[:, 0],
        out_i[:, 1],
        out_f[:, 1],
        out_f[:, 2],
        {},
    )
    return params, outcome


def _options(
    method: str,
    optimizer: str,
    max_iterations: int | None,
    tolerances: dict[str, float],
    extra: dict[str, Any],
) -> Any:
    if method == "differential":
        its = _DEFAULT_ITERATIONS[method] if max_iterations is None else max_iterations
        return DifferentialOptions(max_iterations=its, **tolerances, **extra)
    if method == "penalty":
        default = _GRADIENT_ITERATIONS if optimizer == "gradient" else _DEFAULT_ITERATIONS[method]
        its = default if max_iterations is None else max_iterations
        return PenaltyOptions(optimizer=optimizer, max_iterations=its, **tolerances, **extra)
    its = _DEFAULT_ITERATIONS[method] if max_iterations is None else max_iterations
    return SQPOptions(max_iterations=its, **tolerances, **extra)


def _check_int(value: object, what: str, low: int) -> int:
    if not isinstance(value, int | np.integer) or isinstance(value, bool) or value < low:
        raise InputError(f"{what}: expected an integer >= {low}, found {value!r}")
    return int(value)


def _check_positive(value: object, what: str) -> float:
    if type(value) is float and 0.0 < value < math.inf:
        return value
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"{what}: expected a number > 0, found {value!r}") from None
    if not (math.isfinite(v) and v > 0.0):
        raise InputError(f"{what}: expected a finite number > 0, found {value!r}")
    return v


def solve(
    sk: Skeleton,
    constraints: Constraint | Sequence[Constraint],
    p0: ArrayLike | None = None,
    method: str = "differential",
    objective: Objective | None = None,
    restarts: int = 0,
    *,
    optimizer: str = "newton",
    M: ArrayLike | None = None,
    locked: Sequence[str | int] | ArrayLike | None = None,
    max_iterations: int | None = None,
    position_tolerance: float = 1e-6,
    orientation_tolerance: float = 1e-6,
    alpha: float = 1.0,
    nullspace_gain: float = 0.1,
    damping: float = 0.3,
    kkt_tolerance: float = 1e-6,
    seed: int = 0,
    backend: str = "auto",
) -> IKResult:
    """Find joint parameters that meet the constraints (inverse kinematics).

    Args:
        sk: the skeleton.
        constraints: one or more :class:`Position`, :class:`Orientation`, :class:`Pose`;
            targets may carry a leading batch shape (broadcast together and with p0).
        p0: (..., P) start pose(s); default the rest pose. Clipped into the limits.
        method: "differential" (iterated damped least-norm steps, the default), "penalty"
            (minimize g + sum w |C|^2 with ``optimizer``) or "sqp" (Lagrange multipliers,
            Newton-KKT). See :mod:`animkit.ik.differential`, :mod:`animkit.ik.penalty`,
            :mod:`animkit.ik.sqp`.
        objective: g(p), e.g. :class:`NaturalPose`. "differential": its gradient drives
            the null-space pull (``nullspace_gain``); "penalty": added to f; "sqp": the
            function minimized (default: NaturalPose of the rest pose, identity M).
        restarts: retries from seeded random poses inside the limits, for the problems
            that did not converge.
        optimizer: "penalty" only: "gradient", "newton" (default) or "bfgs".
        M: "differential" only: metric of the step, None (identity), (P,) per-parameter
            stiffness (> 0: stiff joints move less) or (P, P) symmetric positive definite.
        locked: joints or parameters (names or indices, or a (P,) bool mask) that keep
            their p0 values. Parameters that move no constrained joint always do.
        max_iterations: per attempt (default 100; 1000 for the gradient optimizer).
        position_tolerance: length unit; orientation_tolerance: radians.
        alpha, nullspace_gain, damping: "differential" step fraction (dv = -alpha C),
            gain of the null-space pull toward the objective, initial factor lam of the
            Levenberg-Marquardt damping mu = lam * E (see :mod:`animkit.ik.differential`).
        kkt_tolerance: "sqp": bound on the KKT residual for convergence.
        seed: of the restarts (the draws depend on seed and target, not on batch order).
        backend: "auto" (compiled where supported: method "differential" with position,
            orientation and pose constraints and a quadratic or no objective), "numba"
            (the same, an error where unsupported) or "numpy" (the reference).

    Returns:
        :class:`IKResult`; its fields carry the batch shape.

    Raises:
        InputError: bad arguments (NaN targets are refused when the constraint is made);
            UnknownNameError for an unknown joint or parameter.
    """
    setup = _prepare(sk, constraints, p0, objective, locked)
    return _run(
        setup,
        method,
        restarts,
        optimizer=optimizer,
        M=M,
        max_iterations=max_iterations,
        position_tolerance=position_tolerance,
        orientation_tolerance=orientation_tolerance,
        alpha=alpha,
        nullspace_gain=nullspace_gain,
        damping=damping,
        kkt_tolerance=kkt_tolerance,
        seed=seed,
        backend=backend,
    )


def _run(
    setup: _Setup,
    method: str,
    restarts: int,
    *,
    optimizer: str = "newton",
    M: ArrayLike | None = None,
    max_iterations: int | None = None,
    position_tolerance: float = 1e-6,
    orientation_tolerance: float = 1e-6,
    alpha: float = 1.0,
    nullspace_gain: float = 0.1,
    damping: float = 0.3,
    kkt_tolerance: float = 1e-6,
    seed: int = 0,
    backend: str = "auto",
    sequential: bool = False,
) -> IKResult:
    """Check the options of :func:`solve` and run the chosen solver on a prepared batch
    (``sequential``: each problem starts from the previous answer)."""
    if method not in METHODS:
        raise InputError(f"method: expected one of {', '.join(METHODS)}, found {method!r}")
    if backend not in BACKENDS:
        raise InputError(f"backend: expected one of {', '.join(BACKENDS)}, found {backend!r}")
    if method == "penalty" and optimizer not in OPTIMIZERS:
        raise InputError(f"optimizer: expected one of {', '.join(OPTIMIZERS)}, found {optimizer!r}")
    if M is not None and method != "differential":
        raise InputError(
            f"M: the step metric is an option of method 'differential', not {method!r}"
        )
    restarts = _check_int(restarts, "restarts", 0)
    if max_iterations is not None:
        max_iterations = _check_int(max_iterations, "max_iterations", 1)
    tolerances = {
        "position_tolerance": _check_positive(position_tolerance, "position_tolerance"),
        "orientation_tolerance": _check_positive(orientation_tolerance, "orientation_tolerance"),
    }
    seed = _check_int(seed, "seed", 0)
    if method == "sqp" and setup.objective is None:
        setup.objective = NaturalPose(setup.sk.rest)
    extra: dict[str, Any] = {}
    if method == "differential":
        alpha = _check_positive(alpha, "alpha")
        if alpha > 1.0:
            raise InputError(f"alpha: expected a step fraction in (0, 1], found {alpha}")
        gain = float(nullspace_gain)
        if not (math.isfinite(gain) and gain >= 0.0):
            raise InputError(
                f"nullspace_gain: expected a finite number >= 0, found {nullspace_gain!r}"
            )
        extra = {
            "alpha": alpha,
            "nullspace_gain": gain,
            "damping": _check_positive(damping, "damping"),
        }
    elif method == "sqp":
        extra = {"kkt_tolerance": _check_positive(kkt_tolerance, "kkt_tolerance")}
    options = _options(method, optimizer, max_iterations, tolerances, extra)
    m_inv = _metric_inverse(setup, M) if method == "differential" else np.eye(setup.free.size)
    use_kernel = method == "differential" and backend != "numpy"
    if use_kernel and not kernel_supports(setup.constraints, setup.objective):
        if backend == "numba":
            raise InputError(
                "backend 'numba': the compiled solver takes Position, Orientation and Pose "
                "constraints and a quadratic objective (sums of NaturalPose) only"
            )
        use_kernel = False
    return _finish(setup, method, options, m_inv, restarts, seed, use_kernel, sequential)


def _finish(
    setup: _Setup,
    method: str,
    options: Any,
    m_inv: FloatArray,
    restarts: int,
    seed: int,
    use_kernel: bool,
    sequential: bool = False,
) -> IKResult:
    sk = setup.sk
    if use_kernel and setup.free.size:
        params, out = _solve_kernel(setup, options, m_inv, restarts, seed, sequential)
        return _result(setup, method, params, out, clip=False)
    problem, model = skeleton_problem(
        sk, setup.constraints, setup.targets, setup.base, setup.free, setup.objective
    )
    if setup.free.size == 0:
        c = model.value(np.zeros((setup.base.shape[0], 0)))
        pos, ori = model.errors(c)
        conv = (pos <= options.position_tolerance) & (ori <= options.orientation_tolerance)
        zeros = np.zeros(setup.base.shape[0], dtype=np.int64)
        out = _Outcome(
            np.zeros((setup.base.shape[0], 0)),
            np.zeros_like(pos),
            conv,
            zeros,
            zeros + 1,
            pos,
            ori,
            {},
        )
        params = setup.base.copy()
    else:
        if sequential:
            out = _solve_sequential(method, setup, options, m_inv, restarts, seed)
        else:
            out = _solve_numpy(method, setup, problem, options, m_inv, restarts, seed)
        params = model.expand(out.z)
    return _result(setup, method, params, out)


def _result(
    setup: _Setup, method: str, params: FloatArray, out: _Outcome, clip: bool = True
) -> IKResult:
    """The :class:`IKResult` of a batch; ``clip``: clip params into the limits (the compiled
    solver's answers already are)."""
    sk = setup.sk
    if clip:
        params = np.clip(params, sk.lower, sk.upper)
    shape = setup.shape
    obj = np.zeros(params.shape[0]) if setup.objective is None else setup.objective.value(params)
    history = out.extras.get("history")
    multipliers = out.extras.get("multipliers")
    kkt = out.extras.get("kkt")
    return IKResult(
        params=params.reshape(*shape, sk.dof),
        converged=out.converged.reshape(shape),
        position_error=out.position_error.reshape(shape),
        orientation_error=out.orientation_error.reshape(shape),
        iterations=out.iterations.reshape(shape),
        attempts=out.attempts.reshape(shape),
        method=method,
        objective=obj.reshape(shape),
        history=None if history is None else history.reshape(*shape, history.shape[-1]),
        multipliers=None
        if multipliers is None
        else multipliers.reshape(*shape, multipliers.shape[-1]),
        kkt_residual=None if kkt is None else kkt.reshape(shape),
    )


def _solve_sequential(
    method: str, setup: _Setup, options: Any, m_inv: FloatArray, restarts: int, seed: int
) -> _Outcome:
    """Problems in order, each starting from the previous answer (numpy reference of IK
    over time)."""
    n_batch = setup.base.shape[0]
    outs: list[_Outcome] = []
    z_prev: FloatArray | None = None
    for i in range(n_batch):
        sub_setup = replace(
            setup,
            targets=[t[i : i + 1] for t in setup.targets],
            base=setup.base[i : i + 1].copy(),
        )
        if z_prev is not None:
            sub_setup.base[:, setup.free] = z_prev
        sub_problem, _ = skeleton_problem(
            setup.sk,
            setup.constraints,
            sub_setup.targets,
            sub_setup.base,
            setup.free,
            setup.objective,
        )
        out = _solve_numpy(method, sub_setup, sub_problem, options, m_inv, restarts, seed)
        outs.append(out)
        z_prev = out.z
    extras: dict[str, FloatArray] = {}
    for key in outs[0].extras:
        parts = [o.extras[key] for o in outs]
        if key == "history":
            width = max(p.shape[1] for p in parts)
            parts = [_pad_history(p, width) for p in parts]
        extras[key] = np.concatenate(parts, axis=0)
    return _Outcome(
        np.concatenate([o.z for o in outs]),
        np.concatenate([o.score for o in outs]),
        np.concatenate([o.converged for o in outs]),
        np.concatenate([o.iterations for o in outs]),
        np.concatenate([o.attempts for o in outs]),
        np.concatenate([o.position_error for o in outs]),
        np.concatenate([o.orientation_error for o in outs]),
        extras,
    )


def differential_step(
    sk: Skeleton,
    p: ArrayLike,
    constraints: Constraint | Sequence[Constraint],
    *,
    M: ArrayLike | None = None,
    objective: Objective | None = None,
    alpha: float = 1.0,
    damping: float | None = None,
    singular_threshold: float = 0.05,
    nullspace_gain: float = 0.1,
    locked: Sequence[str | int] | ArrayLike | None = None,
) -> FloatArray:
    """One differential IK step from p: the pose an interactive editor shows next.

    dp = dp0 + M^-1 J^T y with (J M^-1 J^T + mu I) y = -alpha C(p) - J dp0 (the course's
    elimination procedure; see :mod:`animkit.ik.differential`), dp0 = -gain/2 M^-1 grad g
    the pull toward the objective's minimum, joints that would cross a limit clamped.

    Args:
        sk: the skeleton. p: (..., P) current pose(s) (clipped into the limits first).
        constraints: as for :func:`solve` (batch shapes broadcast with p's).
        M: None (identity), (P,) stiffness or (P, P) metric: stiff joints move less.
        objective: its gradient gives the null-space pull; None: no pull.
        alpha: fraction of the residual to remove in this step, in (0, 1].
        damping: mu >= 0; None: zero away from singularities and growing near them,
            mu = max(0, (t s_max)^2 - s_min^2) with s the singular values of J M^-1/2 and
            t = ``singular_threshold``. With mu = 0 the step is the closed form
            M^-1 J^T (J M^-1 J^T)^-1 (-alpha C) (plus the pull).
        locked: joints or parameters that do not move.

    Returns:
        (..., P) the new pose(s), inside the limits.
    """
    setup = _prepare(sk, constraints, p, objective, locked)
    alpha = _check_positive(alpha, "alpha")
    m_inv = _metric_inverse(setup, M)
    problem, model = skeleton_problem(
        sk, setup.constraints, setup.targets, setup.base, setup.free, setup.objective
    )
    out = setup.base.copy()
    if setup.free.size:
        z = setup.base[:, setup.free]
        c, jac = model.value_and_jacobian(z)
        sqrt_w = np.sqrt(model.weights)
        jw = jac * sqrt_w[:, None]
        if damping is None:
            mu = adaptive_damping(
                jw, m_inv, _check_positive(singular_threshold, "singular_threshold")
            )
        else:
            if not (math.isfinite(float(damping)) and float(damping) >= 0.0):
                raise InputError(f"damping: expected a number >= 0 or None, found {damping!r}")
            mu = np.full(z.shape[0], float(damping))
        dz0 = nullspace_pull(problem, z, m_inv, float(nullspace_gain))
        dz = least_norm_step(
            jw, -alpha * c * sqrt_w, m_inv, mu, z, problem.lower, problem.upper, dz0
        )
        out[:, setup.free] = problem.clip(z + dz)
    return out.reshape(*setup.shape, sk.dof)
