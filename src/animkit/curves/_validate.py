"""Checks done once, at the edge, when a curve is built (never again while evaluating)."""

from __future__ import annotations

import re
from collections.abc import Sequence

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import CurveError
from animkit.skeleton.compiling import first_call, use_compiled

__all__ = [
    "KEY_GAP",
    "check_choice",
    "check_tangents",
    "check_times",
    "check_values",
    "curve_error",
    "first_close_step",
    "not_increasing",
]


_PLACE = re.compile(r"^(\w+)(?:\[(\d+)\])?((?:\.\w+)*)(?:\[(\d+)\])?(?:\[\d+\])*$")


def _field_of(where: str) -> tuple[str, int | None, int | None]:
    """``keys[2].value[1]`` -> ("keys.value", 2, 1); ``times[3]`` -> ("times", 3, None);
    ``values[1][2]`` -> ("values", 1, 2): the component is the first subscript after the
    field (``handle_left[0][1]``: component 0); a place of another form is its own field."""
    m = _PLACE.match(where)
    if m is None:
        return where, None, None
    head, index, rest, component = m.groups()
    return (
        head + rest,
        None if index is None else int(index),
        None if component is None else int(component),
    )


def curve_error(
    where: str, message: str, expected: str | None, found: object, sep: str = ": "
) -> CurveError:
    """The :class:`CurveError` "``where``: ``message``" with its structured fields, read
    from ``where``, a place such as ``times[3]``, ``values[1][2]`` or ``keys[2].time``."""
    field, index, component = _field_of(where)
    return CurveError(
        f"{where}{sep}{message}",
        field=field,
        index=index,
        component=component,
        expected=expected,
        found=found,
    )


KEY_GAP = 1e-12
"""The smallest gap between two key times, relative to max(1, |t|) (seconds): closer
keys would make slopes overflow (a key at 1e-320 s after another)."""


@numba.njit(cache=True, nogil=True)
def _first_bad_time(t: NDArray[np.float64]) -> int:
    """Index of the first non-finite time or one not above the previous by the key gap,
    or -1."""
    n = t.shape[0]
    for i in range(n):
        v = t[i]
        if not np.isfinite(v):
            return i
        if i > 0 and not v - t[i - 1] >= KEY_GAP * max(1.0, abs(v)):
            return i
    return -1


# While the two checks are cold, arrays of up to _SMALL values take numpy (one vectorized
# pass, equal results) until such calls have spent _BUDGET values: a first run compiles
# neither (see animkit.skeleton.compiling.use_compiled).
_SMALL = 1 << 16
_BUDGET = 1 << 20


def _first(bad: NDArray[np.bool_]) -> int:
    found = np.flatnonzero(bad)
    return int(found[0]) if found.size else -1


def first_bad_time(t: NDArray[np.float64]) -> int:
    """:func:`_first_bad_time`, in numpy while the kernel is cold."""
    if use_compiled(_first_bad_time, t.shape[0], _SMALL, _BUDGET):
        return int(first_call(_first_bad_time, t))
    bad = ~np.isfinite(t)
    with np.errstate(invalid="ignore", over="ignore"):  # the non-finite ones are bad anyway
        bad[1:] |= ~(np.diff(t) >= KEY_GAP * np.maximum(1.0, np.abs(t[1:])))
    return _first(bad)


def first_non_finite(v: NDArray[np.float64]) -> int:
    """:func:`_first_non_finite`, in numpy while the kernel is cold."""
    if use_compiled(_first_non_finite, v.shape[0], _SMALL, _BUDGET):
        return int(first_call(_first_non_finite, v))
    return _first(~np.isfinite(v))


def first_close_step(times: NDArray[np.float64]) -> int:
    """Index of the first time not above the previous one by the key gap, or -1."""
    gap = KEY_GAP * np.maximum(1.0, np.abs(times[1:]))
    bad = np.flatnonzero(~(np.diff(times) >= gap))
    return int(bad[0]) + 1 if bad.size else -1


@numba.njit(cache=True, nogil=True)
def _first_non_finite(v: NDArray[np.float64]) -> int:
    """Flat index of the first non-finite value, or -1."""
    for i in range(v.shape[0]):
        if not np.isfinite(v[i]):
            return i
    return -1


def not_increasing(t: NDArray[np.float64], i: int, place: str, noun: str) -> CurveError:
    """The error for time ``t[i]`` not greater than ``t[i - 1]``; ``place`` formats an
    index into the place (``"times[{}]"``, ``"keys[{}].time"``), ``noun`` names the times."""
    want = f"a value greater than {place.format(i - 1)} = {t[i - 1]:g}"
    if t[i] == t[i - 1]:
        what = "repeated"
    elif t[i] > t[i - 1]:
        what = f"closer than {KEY_GAP:g} (relative) to the previous one"
        want = f"a value at least {KEY_GAP:g} x max(1, |t|) above {want[21:]}"
    else:
        what = "out of order"
    return curve_error(
        place.format(i),
        f"= {t[i]:g} is {what}: {noun} must be strictly increasing, expected {want}",
        want,
        float(t[i]),
        sep=" ",
    )


def check_choice(name: str, value: object, allowed: Sequence[str]) -> str:
    """Return ``value`` if it is one of ``allowed``, else raise a :class:`CurveError`."""
    if not isinstance(value, str) or value not in allowed:
        want = ", ".join(allowed)
        raise curve_error(name, f"expected one of {want}; found {value!r}", want, value)
    return value


def _as_floats(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """``value`` as a new float64 array, else the error naming ``name``."""
    try:
        return np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise curve_error(
            name, f"expected numbers, could not convert: {exc}", "numbers", value
        ) from None


def _finite(flat: NDArray[np.float64], name: str, scalar: bool) -> NDArray[np.float64]:
    """``flat`` (K, D) if every entry is finite, else the error at the first one that is
    not (``name[i]`` for scalar keys, ``name[i][j]`` otherwise)."""
    first = first_non_finite(flat.reshape(-1))
    if first >= 0:
        i, j = divmod(first, flat.shape[1])
        where = f"{name}[{i}]" if scalar else f"{name}[{i}][{j}]"
        raise curve_error(
            where, f"expected a finite number, found {flat[i, j]}", "a finite number", flat[i, j]
        )
    return np.ascontiguousarray(flat)


def check_times(times: ArrayLike, minimum: int = 1, kind: str = "curve") -> NDArray[np.float64]:
    """Validate key times: shape (K,), finite, strictly increasing, K >= ``minimum``.

    Returns a new read-only float64 array (seconds).
    """
    t = _as_floats("times", times)
    if t.ndim != 1:
        raise curve_error(
            "times", f"expected shape (K,), found shape {t.shape}", "shape (K,)", t.shape
        )
    if t.shape[0] < minimum:
        want = f"at least {minimum} key{'s' if minimum > 1 else ''}"
        raise curve_error("times", f"a {kind} needs {want}, found {t.shape[0]}", want, t.shape[0])
    i = first_bad_time(t)
    if i >= 0:
        if not np.isfinite(t[i]):
            raise curve_error(
                f"times[{i}]", f"expected a finite number, found {t[i]}", "a finite number", t[i]
            )
        raise not_increasing(t, i, "times[{}]", "times")
    t.setflags(write=False)
    return t


def check_values(values: ArrayLike, k: int, name: str = "values") -> NDArray[np.float64]:
    """Validate key values of shape (K,) or (K, D): finite numbers, K matching the times.

    Returns a float64 array of shape (K, D) (D = 1 for scalar curves) and does not keep
    a reference to the caller's array.
    """
    v = _as_floats(name, values)
    if v.ndim not in (1, 2) or v.shape[0] != k:
        want = f"shape ({k},) or ({k}, D) to match {k} key times"
        raise curve_error(name, f"expected {want}, found shape {v.shape}", want, v.shape)
    if v.ndim == 2 and v.shape[1] == 0:
        raise curve_error(
            name,
            f"expected at least one component, found shape {v.shape}",
            "at least one component",
            v.shape,
        )
    return _finite(v.reshape(k, -1), name, v.ndim == 1)


def check_tangents(
    tangents: ArrayLike, k: int, d: int, scalar: bool, name: str
) -> NDArray[np.float64]:
    """Validate per-key tangents (value units per second) against K keys of D components."""
    m = _as_floats(name, tangents)
    expected = f"({k},)" if scalar else f"({k}, {d})"
    if (scalar and m.shape not in ((k,), (k, 1))) or (not scalar and m.shape != (k, d)):
        raise curve_error(
            name,
            f"expected shape {expected} like the values, found {m.shape}",
            f"shape {expected} like the values",
            m.shape,
        )
    return _finite(m.reshape(k, d), name, scalar)
