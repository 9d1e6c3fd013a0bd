"""IK over time: effector targets given as curves or channels -> a :class:`Motion`.

Every frame starts from the previous frame's answer (warm start), so the joint curves stay
continuous: a solver that starts next to the last pose stays on the same branch of the
solutions instead of flipping to another one.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from animkit.errors import InputError
from animkit.ik.constraints import Constraint
from animkit.ik.objectives import Objective
from animkit.ik.options import SolverOptions
from animkit.ik.solve import solver_options
from animkit.ik.solver import Solver
from animkit.skeleton import Motion, Skeleton

__all__ = ["solve_motion"]


def _frame_times(times: ArrayLike) -> tuple[np.ndarray, float]:
    try:
        t = np.asarray(times, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"times: expected numbers (seconds), found {times!r}") from None
    if t.ndim != 1 or t.size < 2:
        raise InputError(f"times: expected shape (F,) with F >= 2 frame times, found {t.shape}")
    if not np.isfinite(t).all():
        raise InputError(f"times[{int(np.argmax(~np.isfinite(t)))}]: expected a finite time")
    dt = np.diff(t)
    step = float(t[-1] - t[0]) / (t.size - 1)
    if not step > 0 or np.abs(dt - step).max() > 1e-9 * max(1.0, abs(float(t[-1]))):
        k = int(np.argmax(np.abs(dt - step)))
        raise InputError(
            f"times[{k + 1}]: expected equally spaced, increasing frame times (step {step:g} s), "
            f"found {t[k + 1]:g} after {t[k]:g}"
        )
    return t, step


def solve_motion(
    sk: Skeleton,
    constraints_over_time: Constraint | Sequence[Constraint],
    times: ArrayLike,
    p0: ArrayLike | None = None,
    method: str = "differential",
    objective: Objective | None = None,
    restarts: int = 0,
    *,
    M: ArrayLike | None = None,
    locked: Sequence[str | int] | ArrayLike | None = None,
    seed: int = 0,
    backend: str = "auto",
    options: SolverOptions | None = None,
    return_result: bool = False,
    **keywords: Any,
) -> Any:
    """Solve IK at every frame time, each frame warm-started from the previous one.

    Args:
        sk: the skeleton.
        constraints_over_time: constraints whose targets are curves or channels (anything
            with ``sample(t)`` or ``__call__(t)``, e.g. ``ak.curves.cubic_spline``), or
            fixed targets.
        times: (F,) equally spaced frame times, seconds (F >= 2).
        p0: (P,) start pose of the first frame; default the rest pose.
        method, objective, restarts, M, locked, seed, backend, options, **keywords: as
            for :func:`animkit.ik.solve`. Restarts (default none) apply to frames that did
            not converge from the warm start.
        return_result: also return the :class:`~animkit.ik.IKResult` (fields of shape (F,)).

    Returns:
        a :class:`Motion` with params (F, P), ``frame_time`` the step of ``times`` and
        ``start_time`` its first value; or ``(motion, result)``.
    """
    t, step = _frame_times(times)
    items = (
        (constraints_over_time,)
        if isinstance(constraints_over_time, Constraint)
        else tuple(constraints_over_time)
    )
    sampled = []
    for i, c in enumerate(items):
        if not isinstance(c, Constraint):
            raise InputError(
                f"constraints_over_time[{i}]: expected a Position, Orientation or Pose, found {c!r}"
            )
        if c.time_varying:
            s = c.at(t)
        elif c.batch_shape in ((), (t.size,)):
            s = c
        else:
            raise InputError(
                f"constraints_over_time[{i}] {c!r}: a fixed target must have no batch shape "
                f"or one value per frame ({t.size},), found {c.batch_shape}"
            )
        sampled.append(s)
    start = sk.rest if p0 is None else p0
    if np.ndim(start) != 1:
        raise InputError(
            f"p0: expected one start pose of shape ({sk.dof},), found {np.shape(start)}"
        )
    try:
        first = np.asarray(start, dtype=np.float64)
        frames = np.broadcast_to(first, (t.size, first.shape[0]))
    except (TypeError, ValueError):
        raise InputError(f"p0: expected {sk.dof} numbers, found {p0!r}") from None
    if options is None:
        options = solver_options(method, **keywords)
    elif keywords:
        raise InputError(f"options: given with option keywords {', '.join(sorted(keywords))}")
    solver = Solver(
        sk, sampled, options, objective=objective, M=M, locked=locked, restarts=restarts,
        seed=seed, backend=backend,
    )  # fmt: skip
    result = solver.solve(frames, warm_start=True)
    motion = Motion(sk, result.params, frame_time=step, start_time=float(t[0]))
    return (motion, result) if return_result else motion
