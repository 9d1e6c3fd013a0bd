"""Checks done once, at the edge, when a curve is built (never again while evaluating)."""

from __future__ import annotations

from collections.abc import Sequence

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import CurveError

__all__ = ["check_choice", "check_tangents", "check_times", "check_values"]


@numba.njit(cache=True, nogil=True)
def _first_bad_time(t: NDArray[np.float64]) -> int:
    """Index of the first non-finite or not strictly increasing time, or -1."""
    n = t.shape[0]
    for i in range(n):
        v = t[i]
        if not np.isfinite(v):
            return i
        if i > 0 and not v > t[i - 1]:
            return i
    return -1


@numba.njit(cache=True, nogil=True)
def _first_non_finite(v: NDArray[np.float64]) -> int:
    """Flat index of the first non-finite value, or -1."""
    for i in range(v.shape[0]):
        if not np.isfinite(v[i]):
            return i
    return -1


def check_choice(name: str, value: object, allowed: Sequence[str]) -> str:
    """Return ``value`` if it is one of ``allowed``, else raise a :class:`CurveError`."""
    if not isinstance(value, str) or value not in allowed:
        raise CurveError(f"{name}: expected one of {', '.join(allowed)}; found {value!r}")
    return value


def check_times(times: ArrayLike, minimum: int = 1, kind: str = "curve") -> NDArray[np.float64]:
    """Validate key times: shape (K,), finite, strictly increasing, K >= ``minimum``.

    Returns a new read-only float64 array (seconds).
    """
    try:
        t = np.array(times, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise CurveError(f"times: expected numbers, could not convert: {exc}") from None
    if t.ndim != 1:
        raise CurveError(f"times: expected shape (K,), found shape {t.shape}")
    if t.shape[0] < minimum:
        raise CurveError(
            f"times: a {kind} needs at least {minimum} key{'s' if minimum > 1 else ''}, "
            f"found {t.shape[0]}"
        )
    i = int(_first_bad_time(t))
    if i >= 0:
        if not np.isfinite(t[i]):
            raise CurveError(f"times[{i}]: expected a finite number, found {t[i]}")
        what = "repeated" if t[i] == t[i - 1] else "out of order"
        raise CurveError(
            f"times[{i}] = {t[i]:g} is {what}: times must be strictly increasing, "
            f"expected a value greater than times[{i - 1}] = {t[i - 1]:g}"
        )
    t.setflags(write=False)
    return t


def check_values(values: ArrayLike, k: int, name: str = "values") -> NDArray[np.float64]:
    """Validate key values of shape (K,) or (K, D): finite numbers, K matching the times.

    Returns a float64 array of shape (K, D) (D = 1 for scalar curves) and does not keep
    a reference to the caller's array.
    """
    try:
        v = np.array(values, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise CurveError(f"{name}: expected numbers, could not convert: {exc}") from None
    if v.ndim not in (1, 2) or v.shape[0] != k:
        raise CurveError(
            f"{name}: expected shape ({k},) or ({k}, D) to match {k} key times, "
            f"found shape {v.shape}"
        )
    if v.ndim == 2 and v.shape[1] == 0:
        raise CurveError(f"{name}: expected at least one component, found shape {v.shape}")
    flat = v.reshape(k, -1)
    first = int(_first_non_finite(flat.reshape(-1)))
    if first >= 0:
        i, j = divmod(first, flat.shape[1])
        where = f"{name}[{i}]" if v.ndim == 1 else f"{name}[{i}][{j}]"
        raise CurveError(f"{where}: expected a finite number, found {flat[i, j]}")
    return np.ascontiguousarray(flat)


def check_tangents(
    tangents: ArrayLike, k: int, d: int, scalar: bool, name: str
) -> NDArray[np.float64]:
    """Validate per-key tangents (value units per second) against K keys of D components."""
    try:
        m = np.array(tangents, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise CurveError(f"{name}: expected numbers, could not convert: {exc}") from None
    expected = f"({k},)" if scalar else f"({k}, {d})"
    if (scalar and m.shape not in ((k,), (k, 1))) or (not scalar and m.shape != (k, d)):
        raise CurveError(f"{name}: expected shape {expected} like the values, found {m.shape}")
    flat = m.reshape(k, d)
    first = int(_first_non_finite(flat.reshape(-1)))
    if first >= 0:
        i, j = divmod(first, d)
        where = f"{name}[{i}]" if scalar else f"{name}[{i}][{j}]"
        raise CurveError(f"{where}: expected a finite number, found {flat[i, j]}")
    return np.ascontiguousarray(flat)
