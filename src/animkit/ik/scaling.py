"""Dimensionless problems: lengths measured in the figure's characteristic length.

An IK problem mixes lengths (translation parameters, position residuals) with angles. Its
solvers compare residuals with tolerances, damp steps, limit step sizes and weigh
translation against rotation; done in the file's unit, a figure in centimetres behaves
unlike the same figure in metres. :func:`scaled_problem` removes the unit: with L the
characteristic length, the variables become z' = z / D (D = L for length parameters, 1 for
angles) and the residual rows c' = R c (R = 1/L for position rows, 1 for orientation rows).
The solvers then see the same numbers for a figure and its targets scaled by any s.
Residual errors are still reported in the file's unit, against the tolerances of the
options (see :mod:`animkit.ik.options`).
"""

from __future__ import annotations

from dataclasses import dataclass

from animkit.ik.problem import ConstraintModel, ObjectiveModel, Problem
from animkit.typing import FloatArray, IntArray

__all__ = ["ScaledConstraints", "ScaledObjective", "scaled_problem"]


class ScaledConstraints:
    """c'(z') = rows * c(z' * cols), a :class:`~animkit.ik.problem.ConstraintModel`."""

    def __init__(self, inner: ConstraintModel, rows: FloatArray, cols: FloatArray) -> None:
        self.inner = inner
        self.rows = rows  # (m,)
        self.cols = cols  # (n,)
        self.size = inner.size
        self.weights = inner.weights

    def value(self, z: FloatArray) -> FloatArray:
        return self.inner.value(z * self.cols) * self.rows

    def value_and_jacobian(self, z: FloatArray) -> tuple[FloatArray, FloatArray]:
        c, jac = self.inner.value_and_jacobian(z * self.cols)
        return c * self.rows, jac * self.rows[:, None] * self.cols

    def hessian(self, z: FloatArray, lam: FloatArray) -> FloatArray | None:
        h = self.inner.hessian(z * self.cols, lam * self.rows)
        return None if h is None else h * self.cols[:, None] * self.cols

    def errors(self, c: FloatArray) -> tuple[FloatArray, FloatArray]:
        return self.inner.errors(c / self.rows)

    def take(self, index: IntArray) -> ConstraintModel:
        return ScaledConstraints(self.inner.take(index), self.rows, self.cols)


@dataclass
class ScaledObjective:
    """g'(z') = g(z' * cols), an :class:`~animkit.ik.problem.ObjectiveModel`."""

    inner: ObjectiveModel
    cols: FloatArray

    def value(self, z: FloatArray) -> FloatArray:
        return self.inner.value(z * self.cols)

    def gradient(self, z: FloatArray) -> FloatArray:
        return self.inner.gradient(z * self.cols) * self.cols

    def hessian(self, z: FloatArray) -> FloatArray:
        return self.inner.hessian(z * self.cols) * self.cols[:, None] * self.cols

    def take(self, index: IntArray) -> ScaledObjective:
        take = getattr(self.inner, "take", None)
        return ScaledObjective(take(index) if take is not None else self.inner, self.cols)


def scaled_problem(problem: Problem, rows: FloatArray, cols: FloatArray) -> Problem:
    """The problem in the variables z' = z / cols with residual rows scaled by ``rows``."""
    obj = problem.objective
    return Problem(
        ScaledConstraints(problem.constraint, rows, cols),
        None if obj is None else ScaledObjective(obj, cols),
        problem.lower / cols,
        problem.upper / cols,
    )
