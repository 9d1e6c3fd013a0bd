"""F-curve keys: the :class:`Key` record, the names it may use, and its validation.

Everything a key says is checked here, once, when the curve is built; :func:`parse_keys`
turns the keys into arrays that the handle recalculation and the evaluation trust.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.curves._validate import check_choice, curve_error, first_close_step, not_increasing
from animkit.easing import AUTO_MODES, EASINGS
from animkit.errors import CurveError

__all__ = [
    "ALIGNED",
    "AUTO",
    "AUTO_CLAMPED",
    "BEZIER",
    "CONSTANT",
    "DEFAULT_SMOOTHING",
    "EASING_MODES",
    "FREE",
    "HANDLE_TYPES",
    "INTERPOLATIONS",
    "KEY_SNAP",
    "LINEAR",
    "MODES",
    "PRECISIONS",
    "SMOOTHINGS",
    "VECTOR",
    "Column",
    "Key",
    "KeyTable",
    "check_choice",
    "check_key_list",
    "check_number",
    "parse_keys",
]

FloatArray: TypeAlias = NDArray[np.float64]

#: Per-key interpolation of the segment that starts at the key.
INTERPOLATIONS = ("constant", "linear", "bezier", *EASINGS)
#: Easing modes of the easing interpolations; "auto" is Blender's per-kind default.
EASING_MODES = ("auto", "in", "out", "in_out")
#: Handle types, Blender's names in lower case.
HANDLE_TYPES = ("free", "aligned", "vector", "auto", "auto_clamped")
#: Auto-handle smoothing modes: Blender's "None" and "Continuous Acceleration".
SMOOTHINGS = ("none", "cont_accel")
#: Smoothing of a new F-curve in Blender 4.x and 5.x (``U.auto_smoothing_new``).
DEFAULT_SMOOTHING = "cont_accel"
#: Blender's key-time threshold (frames): closer times evaluate to the key's value.
KEY_SNAP = 1e-4
#: Arithmetic of the handles and values: Blender's single precision, or exact double.
PRECISIONS = ("blender", "float64")

#: Handle type codes, in the order of HANDLE_TYPES.
FREE, ALIGNED, VECTOR, AUTO, AUTO_CLAMPED = range(5)
_HANDLE_CODE = {name: i for i, name in enumerate(HANDLE_TYPES)}
#: Interpolation codes of the first three INTERPOLATIONS (easing kinds follow).
CONSTANT, LINEAR, BEZIER = 0, 1, 2
#: Resolved easing modes.
MODES = ("in", "out", "in_out")


@dataclass(frozen=True)
class Key:
    """One key of an F-curve (Blender's ``Keyframe``; names in lower case).

    Attributes:
        time: key time (seconds, or frames: the curve does not care).
        value: key value: a number, or D numbers for a vector curve.
        interpolation: interpolation of the segment that starts here (INTERPOLATIONS).
        easing: easing mode of an easing interpolation (EASING_MODES).
        handle_left, handle_right: (time, value) handle points, shape (2,), or (D, 2) for a
            vector key; needed for "free" and "aligned" handles, recomputed for the others.
        handle_left_type, handle_right_type: a handle type (HANDLE_TYPES), or D of them.
        back: overshoot of "back" easing.
        amplitude: amplitude of "elastic" easing (value units, >= 0).
        period: period of "elastic" easing (time units; 0: 0.3 of the segment, 0.45
            for "in_out").

    The defaults are those of a key inserted in Blender: bezier, auto-clamped handles,
    automatic easing, back 1.70158, amplitude 0.8, period 4.1.
    """

    time: float
    value: ArrayLike
    interpolation: str = "bezier"
    easing: str = "auto"
    handle_left: ArrayLike | None = None
    handle_right: ArrayLike | None = None
    handle_left_type: str | Sequence[str] = "auto_clamped"
    handle_right_type: str | Sequence[str] = "auto_clamped"
    back: float = 1.70158
    amplitude: float = 0.8
    period: float = 4.1


_KEY_FIELDS = tuple(f.name for f in fields(Key))


@dataclass(frozen=True)
class Column:
    """One component of the keys, what one Blender F-curve holds: times ``x`` (K,),
    values ``y`` (K,), handle points ``hl``, ``hr`` (K, 2) and handle type codes ``tl``,
    ``tr`` (K,); views into a :class:`KeyTable`, so handles written here land there."""

    x: FloatArray
    y: FloatArray
    hl: FloatArray
    hr: FloatArray
    tl: NDArray[np.int8]
    tr: NDArray[np.int8]


@dataclass(frozen=True)
class KeyTable:
    """The keys of a curve as arrays (K keys, D components), validated.

    Attributes:
        keys: the keys as given (mappings turned into :class:`Key`).
        scalar: the values are numbers (D = 1), not sequences.
        times: (K,) key times, strictly increasing, read-only.
        values: (K, D) key values.
        ipo: (K,) interpolation codes (indices into INTERPOLATIONS).
        mode: (K,) easing modes resolved (indices into MODES; 0 for other kinds).
        easing: the (K,) easing parameters back, amplitude and period.
        left_type, right_type: (K, D) handle type codes.
        left, right: (K, D, 2) handle points (time, value) as given, or where Blender
            puts a new key's handles (one time unit to the side, at the key's value).
    """

    keys: tuple[Key, ...]
    scalar: bool
    times: FloatArray
    values: FloatArray
    ipo: NDArray[np.int64]
    mode: NDArray[np.int64]
    easing: tuple[FloatArray, FloatArray, FloatArray]
    left_type: NDArray[np.int8]
    right_type: NDArray[np.int8]
    left: FloatArray
    right: FloatArray

    def column(self, j: int) -> Column:
        """Component ``j`` as a :class:`Column` of views."""
        return Column(
            self.times,
            self.values[:, j],
            self.left[:, j],
            self.right[:, j],
            self.left_type[:, j],
            self.right_type[:, j],
        )


def _as_key(i: int, key: object) -> Key:
    if isinstance(key, Key):
        return key
    if isinstance(key, Mapping):
        unknown = [str(name) for name in key if name not in _KEY_FIELDS]
        if unknown:
            known = ", ".join(_KEY_FIELDS)
            raise curve_error(
                f"keys[{i}]", f"unknown field {unknown[0]!r}; expected {known}", known, unknown[0]
            )
        missing = [name for name in ("time", "value") if name not in key]
        if missing:
            raise curve_error(
                f"keys[{i}]", f"missing field {missing[0]!r}", f"a field {missing[0]!r}", None
            )
        return Key(**key)
    raise curve_error(
        f"keys[{i}]",
        f"expected a Key or a mapping of its fields, found {type(key).__name__}",
        "a Key or a mapping of its fields",
        key,
    )


def check_number(where: str, value: object, minimum: float | None = None) -> float:
    """``value`` as a finite float (>= ``minimum`` if given), else a :class:`CurveError`."""
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise curve_error(where, f"expected a number, found {value!r}", "a number", value) from None
    if not math.isfinite(v):
        raise curve_error(where, f"expected a finite number, found {v}", "a finite number", v)
    if minimum is not None and v < minimum:
        want = f"a number >= {minimum:g}"
        raise curve_error(where, f"expected {want}, found {v:g}", want, v)
    return v


def _key_value(at: str, value: object, scalar: bool, d: int) -> FloatArray | float:
    """A key's value: a finite number (scalar curve) or D finite numbers."""
    where = f"{at}.value"
    if scalar and isinstance(value, (float, int)) and not isinstance(value, bool):
        v = float(value)
        if not math.isfinite(v):
            raise curve_error(where, f"expected a finite number, found {v}", "a finite number", v)
        return v
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise curve_error(where, f"expected numbers, found {value!r}", "numbers", value) from None
    if (scalar and arr.ndim != 0) or (not scalar and arr.shape != (d,)):
        want = "a number like keys[0]" if scalar else f"{d} components like keys[0]"
        raise curve_error(where, f"expected {want}, found shape {arr.shape}", want, arr.shape)
    arr = arr.reshape(d)
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        j = int(bad[0])
        at_j = where if scalar else f"{where}[{j}]"
        raise curve_error(
            at_j, f"expected a finite number, found {arr[j]}", "a finite number", float(arr[j])
        )
    return arr


def _handle_types(where: str, value: object, d: int) -> list[int]:
    if isinstance(value, str):
        code = _HANDLE_CODE.get(value)
        if code is not None:
            return [code] * d
        return [_HANDLE_CODE[check_choice(where, value, HANDLE_TYPES)]] * d
    if isinstance(value, Sequence) and len(value) == d:
        return [
            _HANDLE_CODE[check_choice(f"{where}[{j}]", v, HANDLE_TYPES)]
            for j, v in enumerate(value)
        ]
    want = f"one of {', '.join(HANDLE_TYPES)} or a sequence of {d} of them"
    raise curve_error(where, f"expected {want}; found {value!r}", want, value)


def _handle_point(
    where: str, value: object, d: int, scalar: bool, needed: bool, kind: str
) -> NDArray[np.float64] | None:
    if value is None:
        if needed:
            raise curve_error(
                where,
                f"a {kind!r} handle needs its (time, value); found None",
                "(time, value)",
                None,
            )
        return None
    if scalar and isinstance(value, tuple) and len(value) == 2:
        t, v = value
        if isinstance(t, float) and isinstance(v, float) and math.isfinite(t + v):
            return np.array([[t, v]])
    try:
        h = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise curve_error(
            where,
            f"expected (time, value) numbers, found {value!r}",
            "(time, value) numbers",
            value,
        ) from None
    if scalar and h.shape == (2,):
        h = h.reshape(1, 2)
    if h.shape != (d, 2):
        expected = "(2,): (time, value)" if scalar else f"({d}, 2): one (time, value) per component"
        raise curve_error(
            where, f"expected shape {expected}, found shape {h.shape}", f"shape {expected}", h.shape
        )
    bad = np.argwhere(~np.isfinite(h))
    if bad.size:
        j, c = (int(v) for v in bad[0])
        at = f"[{c}]" if scalar else f"[{j}][{c}]"
        raise curve_error(
            f"{where}{at}",
            f"expected a finite number, found {h[j, c]}",
            "a finite number",
            float(h[j, c]),
        )
    return h


def check_key_list(keys: object) -> None:
    """Refuse anything but a non-empty sequence of keys."""
    if isinstance(keys, (str, bytes, Mapping)) or not isinstance(keys, Sequence):
        raise CurveError(
            f"keys: expected a sequence of Key (or mappings), found {type(keys).__name__}",
            field="keys",
            expected="a sequence of Key (or mappings)",
            found=type(keys).__name__,
        )
    if len(keys) == 0:
        raise CurveError(
            "keys: an F-curve needs at least 1 key, found 0",
            field="keys",
            expected="at least 1 key",
            found=0,
        )


def parse_keys(keys: Sequence[Key | Mapping[str, object]]) -> KeyTable:
    """Validate ``keys`` (see :class:`Key`) and lay them out as a :class:`KeyTable`.

    Raises:
        CurveError: naming the key and field (``keys[3].time``), for unknown names,
            missing handle points, non-finite numbers, or times that do not increase.
    """
    check_key_list(keys)
    parsed = tuple(_as_key(i, key) for i, key in enumerate(keys))
    k = len(parsed)
    times = np.empty(k)
    first_value = np.asarray(parsed[0].value)
    scalar = first_value.ndim == 0
    d = 1 if scalar else (first_value.shape[0] if first_value.ndim == 1 else -1)
    if d < 1:
        raise curve_error(
            "keys[0].value",
            f"expected a number or a 1-D sequence of numbers, found shape {first_value.shape}",
            "a number or a 1-D sequence of numbers",
            first_value.shape,
        )
    values = np.empty((k, d))
    ipo = np.empty(k, dtype=np.int64)
    mode = np.zeros(k, dtype=np.int64)
    back, amp, per = np.empty(k), np.empty(k), np.empty(k)
    tl = np.empty((k, d), dtype=np.int8)
    tr = np.empty((k, d), dtype=np.int8)
    hl = np.empty((k, d, 2))
    hr = np.empty((k, d, 2))
    for i, key in enumerate(parsed):
        at = f"keys[{i}]"
        times[i] = check_number(f"{at}.time", key.time)
        values[i] = _key_value(at, key.value, scalar, d)
        name = check_choice(f"{at}.interpolation", key.interpolation, INTERPOLATIONS)
        ease_mode = check_choice(f"{at}.easing", key.easing, EASING_MODES)
        ipo[i] = INTERPOLATIONS.index(name)
        if name in EASINGS:
            resolved = AUTO_MODES[name] if ease_mode == "auto" else ease_mode
            mode[i] = MODES.index(resolved)
        back[i] = check_number(f"{at}.back", key.back)
        amp[i] = check_number(f"{at}.amplitude", key.amplitude, 0.0)
        per[i] = check_number(f"{at}.period", key.period)
        tl[i] = _handle_types(f"{at}.handle_left_type", key.handle_left_type, d)
        tr[i] = _handle_types(f"{at}.handle_right_type", key.handle_right_type, d)
        for side, given, types, store, dt in (
            ("handle_left", key.handle_left, tl[i], hl, -1.0),
            ("handle_right", key.handle_right, tr[i], hr, 1.0),
        ):
            if given is None:
                user = types <= ALIGNED
                if user.any():
                    kind = HANDLE_TYPES[int(types[np.argmax(user)])]
                    _handle_point(f"{at}.{side}", None, d, scalar, True, kind)
                store[i, :, 0] = times[i] + dt  # where Blender puts a new key's handles
                store[i, :, 1] = values[i]
            else:
                store[i] = _handle_point(f"{at}.{side}", given, d, scalar, False, "")
    bad = first_close_step(times)
    if bad >= 0:
        raise not_increasing(times, bad, "keys[{}].time", "key times")
    times.setflags(write=False)
    return KeyTable(parsed, scalar, times, values, ipo, mode, (back, amp, per), tl, tr, hl, hr)
