"""Input checks shared across packages: each returns the value in the form the caller
computes with, or raises an :class:`~animkit.errors.InputError` that names the place
(``what``) and says what was expected and what was found."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import InputError

__all__ = ["direction", "float_array", "positive_number"]


def float_array(value: ArrayLike, what: str, expected: str) -> NDArray[np.float64]:
    """``value`` as a float64 array of any shape; a value that is not numbers raises
    ``InputError("<what>: expected <expected>, found <value>")``. Shapes and finiteness
    are the caller's to check."""
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{what}: expected {expected}, found {value!r}") from None


def positive_number(value: object, what: str) -> float:
    """``value`` as a finite float > 0 (a number or a numpy scalar), else an InputError."""
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"{what}: expected a number > 0, found {value!r}") from None
    if not (math.isfinite(v) and v > 0.0):
        raise InputError(f"{what}: expected a finite number > 0, found {value!r}")
    return v


def direction(value: ArrayLike) -> NDArray[np.float64] | None:
    """``value`` divided by its largest magnitude: the same direction with components in
    [-1, 1], whose norm cannot overflow (a file's axis of 1e200), or None for a zero
    vector."""
    a = np.asarray(value, dtype=np.float64)
    m = float(np.abs(a).max()) if a.size else 0.0
    return a / m if m > 0.0 else None
