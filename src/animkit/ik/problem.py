"""The problem the solvers see: min g(z) s.t. c(z) = 0, lower <= z <= upper, batched.

A :class:`Problem` holds a batch of N problems over the same n variables z (N, n): a
constraint model (residuals c (N, m), Jacobians (N, m, n)), an optional objective model
(g (N,), gradient (N, n), Hessian (N, n, n)) and box bounds (n,). The solvers of
:mod:`animkit.ik.penalty`, :mod:`animkit.ik.sqp` and :mod:`animkit.ik.differential` work
on any such problem, so a toy problem written with :class:`FunctionConstraint` and
:class:`~animkit.ik.objectives.FunctionObjective` runs through the same code as IK.

For IK, :func:`skeleton_problem` builds it: z are the free parameters of the skeleton (the
ones that move some constrained joint, less the locked ones), the other parameters stay at
their start values.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from animkit.ik.constraints import Constraint
from animkit.ik.objectives import Objective
from animkit.skeleton import Skeleton
from animkit.typing import BoolArray, FloatArray, IntArray

__all__ = [
    "ConstraintModel",
    "FunctionConstraint",
    "ObjectiveModel",
    "Problem",
    "SkeletonConstraints",
    "SkeletonObjective",
    "backtrack",
    "skeleton_problem",
]


def backtrack(
    z: FloatArray,
    d: FloatArray,
    t: FloatArray,
    pending: IntArray,
    bounds: tuple[FloatArray, FloatArray],
    accept: Callable[[IntArray, FloatArray, FloatArray], BoolArray],
    out: tuple[BoolArray, FloatArray],
    halvings: int,
) -> IntArray:
    """Projected backtracking of the problems ``pending`` from z (N, n) along d (N, n):
    the trial clip(z + t d) into ``bounds`` (lower, upper), its step t (N,) halved (in
    place) until ``accept(pending, trial, t[pending])`` passes, at most ``halvings`` times.
    Writes the accepted problems into ``out`` = (accepted (N,), new z (N, n)); returns the
    problems still pending."""
    accepted, z_new = out
    for _ in range(halvings):
        if pending.size == 0:
            break
        trial = np.clip(z[pending] + t[pending, None] * d[pending], *bounds)
        ok = accept(pending, trial, t[pending])
        accepted[pending[ok]] = True
        z_new[pending[ok]] = trial[ok]
        pending = pending[~ok]
        if pending.size == 0:
            break
        t[pending] *= 0.5
    return pending


class ConstraintModel(Protocol):
    """What the solvers need of the stacked constraints c(z) (N, m)."""

    size: int
    weights: FloatArray  # (m,) row weights of the least-squares / penalty terms

    def value(self, z: FloatArray) -> FloatArray: ...

    def value_and_jacobian(self, z: FloatArray) -> tuple[FloatArray, FloatArray]: ...

    def hessian(self, z: FloatArray, lam: FloatArray) -> FloatArray | None:
        """sum_i lam_i d2c_i/dz2 (N, n, n), or None when not available."""
        ...

    def errors(self, c: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(position error, orientation error), each (N,)."""
        ...

    def take(self, index: IntArray) -> ConstraintModel: ...


class ObjectiveModel(Protocol):
    """What the solvers need of the objective g(z) (N,)."""

    def value(self, z: FloatArray) -> FloatArray: ...

    def gradient(self, z: FloatArray) -> FloatArray: ...

    def hessian(self, z: FloatArray) -> FloatArray: ...


@dataclass
class Problem:
    """A batch of problems min g(z) s.t. c(z) = 0, lower <= z <= upper.

    Attributes:
        constraint: the stacked constraints (:class:`ConstraintModel`).
        objective: g, or None for g = 0.
        lower, upper: (n,) bounds (may be infinite).
    """

    constraint: ConstraintModel
    objective: ObjectiveModel | None
    lower: FloatArray
    upper: FloatArray

    def take(self, index: IntArray) -> Problem:
        """The sub-batch ``index``."""
        obj = self.objective
        take = getattr(obj, "take", None)
        return Problem(
            self.constraint.take(index),
            take(index) if take is not None else obj,
            self.lower,
            self.upper,
        )

    def clip(self, z: FloatArray) -> FloatArray:
        """z (N, n) clipped into the bounds."""
        return np.clip(z, self.lower, self.upper)

    def objective_value(self, z: FloatArray) -> FloatArray:
        if self.objective is None:
            return np.zeros(z.shape[0])
        return self.objective.value(z)

    def objective_gradient(self, z: FloatArray) -> FloatArray:
        if self.objective is None:
            return np.zeros_like(z)
        return self.objective.gradient(z)

    def objective_hessian(self, z: FloatArray) -> FloatArray:
        if self.objective is None:
            return np.zeros((*z.shape, z.shape[-1]))
        return self.objective.hessian(z)


@dataclass
class FunctionConstraint:
    """A constraint model given by callables on z (N, n), for generic problems.

    ``value(z)`` -> (N, m); ``jacobian(z)`` -> (N, m, n); optional ``hessian(z, lam)`` ->
    (N, n, n), the sum over rows of lam_i times the Hessian of c_i. The position error it
    reports is max |c_i| (there is no orientation).
    """

    value_fn: Callable[[FloatArray], FloatArray]
    jacobian_fn: Callable[[FloatArray], FloatArray]
    size: int
    hessian_fn: Callable[[FloatArray, FloatArray], FloatArray] | None = None
    weights: FloatArray = field(default_factory=lambda: np.ones(0))

    def __post_init__(self) -> None:
        if self.weights.shape != (self.size,):
            self.weights = np.ones(self.size)

    def value(self, z: FloatArray) -> FloatArray:
        return np.asarray(self.value_fn(z), dtype=np.float64).reshape(z.shape[0], self.size)

    def value_and_jacobian(self, z: FloatArray) -> tuple[FloatArray, FloatArray]:
        jac = np.asarray(self.jacobian_fn(z), dtype=np.float64)
        return self.value(z), jac.reshape(z.shape[0], self.size, z.shape[1])

    def hessian(self, z: FloatArray, lam: FloatArray) -> FloatArray | None:
        if self.hessian_fn is None:
            return None
        return np.asarray(self.hessian_fn(z, lam), dtype=np.float64)

    def errors(self, c: FloatArray) -> tuple[FloatArray, FloatArray]:
        return np.abs(c).max(axis=-1, initial=0.0), np.zeros(c.shape[0])

    def take(self, index: IntArray) -> FunctionConstraint:
        return self


def _expand(base: FloatArray, free: IntArray, z: FloatArray) -> FloatArray:
    p = base.copy()
    p[:, free] = z
    return p


class SkeletonConstraints:
    """The stacked skeleton constraints of a batch, as a :class:`ConstraintModel`.

    Args:
        sk: the skeleton.
        constraints: the constraints, in row order.
        targets: per constraint, the packed targets (N, packed_size).
        base: (N, P) full poses; the variables z (N, n) replace ``base[:, free]``.
        free: (n,) parameter indices of the variables.
    """

    def __init__(
        self,
        sk: Skeleton,
        constraints: Sequence[Constraint],
        targets: Sequence[FloatArray],
        base: FloatArray,
        free: IntArray,
    ) -> None:
        self.sk = sk
        self.constraints = tuple(constraints)
        self.targets = tuple(targets)
        self.base = base
        self.free = free
        self.size = sum(c.size for c in self.constraints)
        self.weights = np.concatenate([np.full(c.size, c.weight) for c in self.constraints])
        starts = np.cumsum([0] + [c.size for c in self.constraints])
        self.rows = [slice(int(a), int(b)) for a, b in itertools.pairwise(starts)]

    def expand(self, z: FloatArray) -> FloatArray:
        """Full poses (N, P) from variables (N, n)."""
        return _expand(self.base, self.free, z)

    def value(self, z: FloatArray) -> FloatArray:
        p = self.expand(z)
        return np.concatenate(
            [
                c.evaluate(self.sk, p, t, False)[0]
                for c, t in zip(self.constraints, self.targets, strict=True)
            ],
            axis=-1,
        )

    def value_and_jacobian(self, z: FloatArray) -> tuple[FloatArray, FloatArray]:
        p = self.expand(z)
        values, jacs = [], []
        for c, t in zip(self.constraints, self.targets, strict=True):
            v, jac = c.evaluate(self.sk, p, t, True)
            assert jac is not None
            values.append(v)
            jacs.append(jac[:, :, self.free])
        return np.concatenate(values, axis=-1), np.concatenate(jacs, axis=-2)

    def hessian(self, z: FloatArray, lam: FloatArray) -> FloatArray | None:
        return None

    def per_constraint_errors(self, c: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(position, orientation) errors per constraint, each (N, K)."""
        pos, ori = [], []
        for con, rows in zip(self.constraints, self.rows, strict=True):
            a, b = con.errors(c[:, rows])
            pos.append(a)
            ori.append(b)
        return np.stack(pos, axis=-1), np.stack(ori, axis=-1)

    def errors(self, c: FloatArray) -> tuple[FloatArray, FloatArray]:
        pos, ori = self.per_constraint_errors(c)
        return pos.max(axis=-1), ori.max(axis=-1)

    def take(self, index: IntArray) -> SkeletonConstraints:
        return SkeletonConstraints(
            self.sk,
            self.constraints,
            [t[index] for t in self.targets],
            self.base[index],
            self.free,
        )


class SkeletonObjective:
    """A skeleton objective g(p) seen through the variables z (an :class:`ObjectiveModel`)."""

    def __init__(self, objective: Objective, base: FloatArray, free: IntArray) -> None:
        self.objective = objective
        self.base = base
        self.free = free

    def value(self, z: FloatArray) -> FloatArray:
        return self.objective.value(_expand(self.base, self.free, z))

    def gradient(self, z: FloatArray) -> FloatArray:
        return self.objective.gradient(_expand(self.base, self.free, z))[:, self.free]

    def hessian(self, z: FloatArray) -> FloatArray:
        h = self.objective.hessian(_expand(self.base, self.free, z))
        return h[:, self.free][:, :, self.free]

    def take(self, index: IntArray) -> SkeletonObjective:
        return SkeletonObjective(self.objective, self.base[index], self.free)


def involved_parameters(sk: Skeleton, joints: Sequence[int]) -> IntArray:
    """Sorted indices of the parameters that move any of ``joints`` (their ancestors'
    parameters, and the masters of Mimic joints among them): ``sk.chains(joints).params``."""
    return np.asarray(sk.chains(joints).params, dtype=np.int64)


def skeleton_problem(
    sk: Skeleton,
    constraints: Sequence[Constraint],
    targets: Sequence[FloatArray],
    base: FloatArray,
    free: IntArray,
    objective: Objective | None,
) -> tuple[Problem, SkeletonConstraints]:
    """The :class:`Problem` of skeleton constraints over the parameters ``free``."""
    model = SkeletonConstraints(sk, constraints, targets, base, free)
    obj = None if objective is None else SkeletonObjective(objective, base, free)
    return Problem(model, obj, sk.lower[free], sk.upper[free]), model
