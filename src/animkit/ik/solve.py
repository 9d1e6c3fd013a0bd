"""``animkit.ik.solve`` and ``animkit.ik.differential_step``: the one-call faces of
:class:`~animkit.ik.Solver`.

    res = ak.ik.solve(sk, [ak.ik.Pose("panda_hand_tcp", target)], method="differential")
    res.params, res.converged, res.position_error, res.orientation_error, res.iterations

Each call builds a :class:`~animkit.ik.Solver` (hold one yourself to reuse it across
calls). The keywords are turned into the method's options dataclass by
:func:`solver_options`; ``restarts=None`` (the default) retries the problems that did not
converge from up to ``AUTO_RESTARTS`` seeded random poses inside the limits, scheduled per
problem inside the batch.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import InputError
from animkit.ik.constraints import Constraint
from animkit.ik.differential import DifferentialOptions
from animkit.ik.objectives import Objective
from animkit.ik.options import SolverOptions, StepOptions
from animkit.ik.penalty import PenaltyOptions
from animkit.ik.result import IKResult
from animkit.ik.solver import AUTO_RESTARTS, BACKENDS, Solver
from animkit.ik.sqp import SQPOptions
from animkit.skeleton import Skeleton

__all__ = [
    "AUTO_RESTARTS",
    "BACKENDS",
    "METHODS",
    "IKResult",
    "differential_step",
    "solve",
    "solver_options",
]

METHODS = ("differential", "penalty", "sqp")
_OPTIONS: dict[str, type[SolverOptions]] = {
    "differential": DifferentialOptions,
    "penalty": PenaltyOptions,
    "sqp": SQPOptions,
}
_ONLY = {
    "optimizer": "penalty",
    "kkt_tolerance": "sqp",
    "alpha": "differential",
    "nullspace_gain": "differential",
    "damping_factor": "differential",
    "min_damping": "differential",
    "gradient_tolerance": "penalty",
}


def solver_options(method: str = "differential", **keywords: Any) -> SolverOptions:
    """The options dataclass of ``method`` from keywords (None values are left out).

    ``damping`` is read as ``damping_factor`` (its former name). Raises InputError on an
    unknown method, a keyword of another method or a bad value."""
    cls = _OPTIONS.get(method) if isinstance(method, str) else None
    if cls is None:
        raise InputError(f"method: expected one of {', '.join(METHODS)}, found {method!r}")
    if "damping" in keywords:
        keywords.setdefault("damping_factor", keywords.pop("damping"))
    given = {k: v for k, v in keywords.items() if v is not None}
    for key in given:
        owner = _ONLY.get(key)
        if owner is not None and owner != method:
            raise InputError(f"{key}: an option of method {owner!r}, not {method!r}")
    try:
        return cls(**given)
    except TypeError as exc:
        raise InputError(f"{method} options: {exc}") from None


def solve(
    sk: Skeleton,
    constraints: Constraint | Sequence[Constraint],
    p0: ArrayLike | None = None,
    method: str = "differential",
    objective: Objective | None = None,
    restarts: int | None = None,
    *,
    M: ArrayLike | None = None,
    locked: Sequence[str | int] | ArrayLike | None = None,
    seed: int = 0,
    backend: str = "auto",
    options: SolverOptions | None = None,
    **keywords: Any,
) -> IKResult:
    """Find joint parameters that meet the constraints (inverse kinematics).

    Args:
        sk: the skeleton.
        constraints: one or more :class:`Position`, :class:`Orientation`, :class:`Pose`;
            targets may carry a leading batch shape (broadcast together and with p0).
        p0: (..., P) start pose(s); default the rest pose. Clipped into the limits.
        method: "differential" (iterated damped least-norm steps, the default), "penalty"
            (minimize g + sum w |C|^2) or "sqp" (Lagrange multipliers, Newton-KKT).
        objective: g(p), e.g. :class:`NaturalPose` (see :class:`Solver`).
        restarts: retries from seeded random poses for the problems that did not
            converge; None (default): up to ``AUTO_RESTARTS`` (50), or none when
            ``max_iterations`` is given (an explicit budget of iterations); 0: none.
        M, locked, seed, backend: as for :class:`Solver` (M: "differential" only).
        options: the method's options dataclass (then no option keywords).
        **keywords: the fields of the method's options: ``max_iterations``,
            ``position_tolerance`` (file's length unit; default 1e-7 characteristic
            lengths), ``orientation_tolerance`` (radians, 1e-6); "differential":
            ``alpha``, ``nullspace_gain``, ``damping_factor`` (``damping``, its former
            name, is accepted), ``min_damping``; "penalty": ``optimizer``
            ("gradient", "newton", "bfgs"), ``gradient_tolerance``; "sqp":
            ``kkt_tolerance``.

    Returns:
        :class:`IKResult`; its fields carry the batch shape.

    Raises:
        InputError: bad arguments (NaN targets are refused when the constraint is made);
            UnknownNameError for an unknown joint or parameter.
    """
    if restarts is None and keywords.get("max_iterations") is not None:
        restarts = 0  # an explicit iteration budget asks for that many iterations
    if options is None:
        options = solver_options(method, **keywords)
    elif keywords:
        raise InputError(f"options: given with option keywords {', '.join(sorted(keywords))}")
    elif options.method != method and method != "differential":
        raise InputError(f"method {method!r}: the options are {options.method!r} options")
    if M is not None and options.method != "differential":
        raise InputError(
            f"M: the step metric is an option of method 'differential', not {options.method!r}"
        )
    solver = Solver(
        sk, constraints, options, objective=objective, M=M, locked=locked, restarts=restarts,
        seed=seed, backend=backend,
    )  # fmt: skip
    return solver.solve(p0)


def differential_step(
    sk: Skeleton,
    p: ArrayLike,
    constraints: Constraint | Sequence[Constraint],
    *,
    M: ArrayLike | None = None,
    objective: Objective | None = None,
    locked: Sequence[str | int] | ArrayLike | None = None,
    **step: Any,
) -> NDArray[np.float64]:
    """One differential IK step from p (see :meth:`Solver.step`).

    Args:
        sk: the skeleton. p: (..., P) current pose(s).
        constraints: as for :func:`solve`. M, objective, locked: as for :class:`Solver`.
        **step: the fields of :class:`~animkit.ik.options.StepOptions`: ``alpha`` in
            (0, 1], ``damping`` (mu >= 0 or None: adaptive), ``singular_threshold`` in
            (0, 1], ``nullspace_gain`` >= 0.

    Returns:
        (..., P) the new pose(s), inside the limits.
    """
    try:
        options = StepOptions(**step)
    except TypeError as exc:
        raise InputError(f"differential_step: {exc}") from None
    solver = Solver(sk, constraints, objective=objective, M=M, locked=locked, restarts=0)
    return solver.step(p, options=options)
