"""Inverse kinematics: constraints, objectives and three families of solvers.

    import animkit as ak
    res = ak.ik.solve(sk, [ak.ik.Position("LeftHand", target),
                           ak.ik.Orientation("LeftHand", rotation),
                           ak.ik.Pose("RightFoot", target_4x4)],
                      p0=None, method="differential", objective=None, restarts=None)
    res.params, res.converged, res.position_error, res.orientation_error, res.iterations

- :mod:`~animkit.ik.constraints`: :class:`Position`, :class:`Orientation`, :class:`Pose`
  (residual ``value`` and exact ``jacobian``).
- :mod:`~animkit.ik.objectives`: :class:`NaturalPose` and sums (value, gradient, Hessian).
- solvers: :mod:`~animkit.ik.differential` (damped least-norm steps; compiled fast path in
  :mod:`animkit.ik._kernel`), :mod:`~animkit.ik.penalty` (gradient, Gauss-Newton, BFGS),
  :mod:`~animkit.ik.sqp` (Newton-KKT with multipliers). They work on any
  :class:`~animkit.ik.problem.Problem`, not only on skeletons.
- :class:`Solver`: the state of a problem (variables, metric, options, compiled tables),
  held by the caller and reused: :meth:`Solver.solve`, :meth:`Solver.step`.
- :func:`solve`, :func:`differential_step` (one step, for an interactive editor),
  :func:`solve_motion` (targets over time -> a :class:`~animkit.skeleton.Motion`): one-call
  faces over a Solver. Options: :class:`DifferentialOptions`, :class:`PenaltyOptions`,
  :class:`SQPOptions` (the class names the method), :class:`StepOptions`.
- Units: lengths count in the figure's characteristic length (:mod:`animkit.ik.scaling`),
  so that any unit of length gives the same iterations.
"""

from __future__ import annotations

from animkit.ik.constraints import Constraint, Orientation, Pose, Position
from animkit.ik.differential import DifferentialOptions
from animkit.ik.motion import solve_motion
from animkit.ik.objectives import FunctionObjective, NaturalPose, Objective, Sum
from animkit.ik.options import SolverOptions, StepOptions
from animkit.ik.penalty import PenaltyOptions
from animkit.ik.pole import PolePlane
from animkit.ik.problem import FunctionConstraint, Problem
from animkit.ik.result import IKResult
from animkit.ik.solve import METHODS, differential_step, solve, solver_options
from animkit.ik.solver import AUTO_RESTARTS, Solver
from animkit.ik.sqp import SQPOptions

__all__ = [
    "AUTO_RESTARTS",
    "METHODS",
    "Constraint",
    "DifferentialOptions",
    "FunctionConstraint",
    "FunctionObjective",
    "IKResult",
    "NaturalPose",
    "Objective",
    "Orientation",
    "PenaltyOptions",
    "PolePlane",
    "Pose",
    "Position",
    "Problem",
    "SQPOptions",
    "Solver",
    "SolverOptions",
    "StepOptions",
    "Sum",
    "differential_step",
    "solve",
    "solve_motion",
    "solver_options",
]
