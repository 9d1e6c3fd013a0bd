"""Inverse kinematics: constraints, objectives and the three solver families of the course.

    import animkit as ak
    res = ak.ik.solve(sk, [ak.ik.Position("LeftHand", target),
                           ak.ik.Orientation("LeftHand", rotation),
                           ak.ik.Pose("RightFoot", target_4x4)],
                      p0=None, method="differential", objective=None, restarts=0)
    res.params, res.converged, res.position_error, res.orientation_error, res.iterations

- :mod:`~animkit.ik.constraints`: :class:`Position`, :class:`Orientation`, :class:`Pose`
  (residual ``value`` and exact ``jacobian``).
- :mod:`~animkit.ik.objectives`: :class:`NaturalPose` and sums (value, gradient, Hessian).
- solvers: :mod:`~animkit.ik.differential` (damped least-norm steps; compiled fast path in
  :mod:`animkit.ik._kernel`), :mod:`~animkit.ik.penalty` (gradient, Gauss-Newton, BFGS),
  :mod:`~animkit.ik.sqp` (Newton-KKT with multipliers). They work on any
  :class:`~animkit.ik.problem.Problem`, not only on skeletons.
- :func:`solve`, :func:`differential_step` (one step, for an interactive editor),
  :func:`solve_motion` (targets over time -> a :class:`~animkit.skeleton.Motion`).
"""

from __future__ import annotations

from animkit.ik.constraints import Constraint, Orientation, Pose, Position
from animkit.ik.motion import solve_motion
from animkit.ik.objectives import FunctionObjective, NaturalPose, Objective, Sum
from animkit.ik.problem import FunctionConstraint, Problem
from animkit.ik.solve import METHODS, IKResult, differential_step, solve

__all__ = [
    "METHODS",
    "Constraint",
    "FunctionConstraint",
    "FunctionObjective",
    "IKResult",
    "NaturalPose",
    "Objective",
    "Orientation",
    "Pose",
    "Position",
    "Problem",
    "Sum",
    "differential_step",
    "solve",
    "solve_motion",
]
