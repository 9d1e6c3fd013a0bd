"""What an IK solve returns: :class:`IKResult`, and the per-problem outcome the runners share."""

from __future__ import annotations

from dataclasses import dataclass

from animkit.typing import BoolArray, FloatArray, IntArray

__all__ = ["IKResult", "Outcome"]


@dataclass(eq=False)
class IKResult:
    """What :meth:`animkit.ik.Solver.solve` found, for every problem of the batch (shape B).

    Attributes:
        params: (*B, P) joint parameters, finite, inside the limits.
        converged: (*B,) the constraints meet their tolerances (for "sqp" also the KKT
            conditions).
        position_error: (*B,) largest position error over the constraints, length unit
            (inf where the forward kinematics of the answer is not finite).
        orientation_error: (*B,) largest orientation error, radians (inf likewise).
        iterations: (*B,) iterations over all attempts.
        attempts: (*B,) 1 + the restarts used.
        method: the solver family.
        objective: (*B,) g(params), 0 without an objective.
        history: "penalty": (*B, K) f at the start and after every iteration of the
            returned attempt (past its last iteration it repeats the last value); else None.
        multipliers: "sqp": (*B, m) Lagrange multipliers of the stacked constraint rows;
            else None.
        kkt_residual: "sqp": (*B,) |grad g + J^T lambda| (less components held at a
            bound), dimensionless (lengths in characteristic lengths); else None.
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


@dataclass
class Outcome:
    """Per-problem outcome of one method over all attempts (N problems); z are the free
    variables in the solver's units."""

    z: FloatArray
    score: FloatArray
    converged: BoolArray
    iterations: IntArray
    attempts: IntArray
    position_error: FloatArray
    orientation_error: FloatArray
    extras: dict[str, FloatArray]
