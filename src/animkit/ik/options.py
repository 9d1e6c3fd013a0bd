"""Settings of the IK solvers, one frozen dataclass per solver family, checked when made.

The class of the options names the method: :class:`~animkit.ik.DifferentialOptions`
("differential"), :class:`~animkit.ik.PenaltyOptions` ("penalty"),
:class:`~animkit.ik.SQPOptions` ("sqp"); :class:`StepOptions` sets one differential step
(:meth:`animkit.ik.Solver.step`).

Lengths: ``position_tolerance=None`` (the default) means ``RELATIVE_TOLERANCE`` times the
figure's characteristic length (:attr:`animkit.Skeleton.characteristic_length`), so that a
figure in centimetres converges as the same figure in metres; a number is in the file's
length unit. Every other setting is dimensionless: the solvers see lengths divided by the
characteristic length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import ClassVar, TypeVar

import numpy as np

from animkit.errors import InputError

__all__ = ["RELATIVE_TOLERANCE", "SolverOptions", "StepOptions", "check_int", "check_number"]

RELATIVE_TOLERANCE = 1e-7  # default position tolerance, in characteristic lengths

_T = TypeVar("_T", bound="SolverOptions")


def check_int(value: object, what: str, low: int) -> int:
    """value as an int >= low, or an InputError naming ``what``."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
        raise InputError(f"{what}: expected an integer >= {low}, found {value!r}")
    return int(value)


def check_number(
    value: object,
    what: str,
    *,
    low: float = 0.0,
    low_open: bool = True,
    high: float = math.inf,
    high_open: bool = True,
) -> float:
    """value as a finite float in the interval (or an InputError naming ``what``)."""
    if isinstance(value, bool):
        v = math.nan
    else:
        try:
            v = float(value)  # type: ignore[arg-type]
        except (TypeError, ValueError, OverflowError):
            v = math.nan
    inside = (
        math.isfinite(v)
        and (v > low if low_open else v >= low)
        and (v < high if high_open else v <= high)
    )
    if not inside:
        left = "(" if low_open else "["
        right = ")" if high_open else "]"
        hi = "inf" if high == math.inf else f"{high:g}"
        raise InputError(
            f"{what}: expected a finite number in {left}{low:g}, {hi}{right}, found {value!r}"
        )
    return v


@dataclass(frozen=True)
class SolverOptions:
    """What every solver family shares.

    Attributes:
        max_iterations: per attempt (>= 1).
        position_tolerance: length unit; None: ``RELATIVE_TOLERANCE`` times the figure's
            characteristic length.
        orientation_tolerance: radians.
        restart_spread: in (0, 1], the middle fraction of each finite limit interval that
            the restarts draw their start values from.
    """

    method: ClassVar[str] = ""

    max_iterations: int = 100
    position_tolerance: float | None = None
    orientation_tolerance: float = 1e-6
    restart_spread: float = 1.0

    def __post_init__(self) -> None:
        check_int(self.max_iterations, "max_iterations", 1)
        if self.position_tolerance is not None:
            check_number(self.position_tolerance, "position_tolerance")
        check_number(self.orientation_tolerance, "orientation_tolerance")
        check_number(self.restart_spread, "restart_spread", high=1.0, high_open=False)

    @property
    def tolerances(self) -> tuple[float, float]:
        """(position, orientation) tolerances; a relative position tolerance is taken in
        the problem's own length unit (a characteristic length of 1)."""
        pos = RELATIVE_TOLERANCE if self.position_tolerance is None else self.position_tolerance
        return float(pos), float(self.orientation_tolerance)

    def resolved(self: _T, length: float) -> _T:
        """The options with the position tolerance in the length unit of a figure whose
        characteristic length is ``length``."""
        if self.position_tolerance is not None:
            return self
        return replace(self, position_tolerance=RELATIVE_TOLERANCE * length)

    def describe(self) -> str:
        """The settings, ``name=value`` separated by commas (for reports)."""
        return ", ".join(f"{f.name}={getattr(self, f.name)!r}" for f in fields(self))


@dataclass(frozen=True)
class StepOptions:
    """One differential step (:meth:`animkit.ik.Solver.step`).

    Attributes:
        alpha: fraction of the residual to remove, in (0, 1].
        damping: mu >= 0 of the damped least-norm system (dimensionless: position rows are
            divided by the characteristic length); None: zero away from singularities and
            growing near them, mu = max(0, (t s_max)^2 - s_min^2), s the singular values of
            J M^-1/2, t = ``singular_threshold``.
        singular_threshold: t in (0, 1], relative to the largest singular value.
        nullspace_gain: >= 0, gain of the pull toward the objective's minimum.
    """

    alpha: float = 1.0
    damping: float | None = None
    singular_threshold: float = 0.05
    nullspace_gain: float = 0.1

    def __post_init__(self) -> None:
        check_number(self.alpha, "alpha", high=1.0, high_open=False)
        if self.damping is not None:
            check_number(self.damping, "damping", low_open=False)
        check_number(self.singular_threshold, "singular_threshold", high=1.0, high_open=False)
        check_number(self.nullspace_gain, "nullspace_gain", low_open=False)
