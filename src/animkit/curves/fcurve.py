"""Blender-style F-curves: per-key interpolation, Bézier handles, easing, cycles.

:func:`fcurve` builds an :class:`FCurve` from :class:`Key` records and evaluates it the way
Blender 5.0 evaluates an F-curve (checked against it): the same handle recalculation as
when keys are inserted or ``fcurve.update()`` is called, the same segment interpolation,
and the same extrapolation and Cycles-modifier behaviour. Times are in the curve's own
unit (seconds in animkit); Blender's frames map onto them one to one.

Keys
    A key's ``interpolation`` governs the segment that starts at it: ``"constant"``,
    ``"linear"``, ``"bezier"`` or an easing kind (``"sine"`` ... ``"elastic"``, see
    :mod:`animkit.easing`) with ``easing`` ``"auto"``, ``"in"``, ``"out"`` or ``"in_out"``.
    ``"auto"`` means ``"out"`` for back, bounce and elastic and ``"in"`` for the others,
    as in Blender. ``back`` is the overshoot of back easing; ``amplitude`` (value units)
    and ``period`` (time units; 0 means 0.3 of the segment, 0.45 for ``in_out``) shape
    elastic easing. The defaults 1.70158, 0.8 and 4.1 are those of a new Blender key.

Handles
    Each key has a left and a right handle, a (time, value) point, of type ``"free"``,
    ``"aligned"``, ``"vector"``, ``"auto"`` or ``"auto_clamped"`` (Blender's default for
    new keys). Free and aligned handles need their points; auto and vector handles are
    computed (a point given for one only matters when both handles of the key are on the
    wrong side of it: Blender then swaps the two points before recomputing). As in
    Blender 5.0, a handle's time is kept more than 0.001 time units on its side of the
    key (Blender 4.x only kept it on its side); where both handles of a key are aligned
    the right one is turned to line up with the left one (Blender's rule for a key whose
    left handle is selected, as after inserting it), and an aligned handle keeps its
    length; auto-clamped handles are flat at local extremes and never overshoot the
    neighbouring key values; with ``extrapolation`` other than linear the auto handles of
    the first and last keys are flat; with cycles on both sides the end keys' auto
    handles see the keys of the neighbouring cycle.

Smoothing
    ``smoothing="cont_accel"`` (Blender's "Continuous Acceleration", the smoothing of a
    new F-curve: ``U.auto_smoothing_new`` defaults to it) makes the auto handles one
    third of the key interval long and, over every run of auto keys between fixed ones
    (other handle types, flat extremes of auto-clamped keys, flat end keys), solves for
    the handle heights that make the acceleration continuous, auto-clamped ones within
    their limits; vector handles next to such a run are solved with it.
    ``smoothing="none"`` is Blender's classic local rule (handles along the mean of the
    neighbouring slopes, 1 / 2.5614 of the key interval long).

Vector keys
    A key's ``value`` may have D components; each is interpolated as a separate Blender
    F-curve sharing the key times, interpolation and easing. Handles of a vector key are
    arrays of shape (D, 2): one (time, value) point per component (shape (2,) for scalar
    keys); a handle type may be one name for every component or a sequence of D names.

Extrapolation (before the first key and after the last)
    ``"constant"`` and ``"linear"`` are Blender's F-curve extrapolation; linear uses the
    slope of the end key's outer handle, or the line to the neighbouring key when the end
    key's interpolation is linear, and stays constant when it is constant. ``"cycle"``,
    ``"cycle_offset"`` and ``"mirror"`` are the Cycles modifier's repeat, repeat with
    offset and repeat mirrored. Blender has one extrapolation mode per curve: the handles
    are computed as for linear when either side is linear, and a curve of one key, which
    cycles cannot repeat, extrapolates linearly on its cyclic sides too then.

Precision
    ``precision="blender"`` (the default) computes as Blender does, in single precision:
    keys and handles are stored as float32, the handles are recalculated with Blender's
    operations in Blender's order (``calchandleNurb_intern``, the continuous-acceleration
    solve with its double-precision Thomas elimination), and values come from Blender's
    own evaluation: the Bézier time solved with its ``findzero``/``solve_cubic`` (its
    epsilons and branches) and ``berekeny``, the ``BLI_easing`` functions, the
    extrapolation slopes and the Cycles modifier's time mapping, all in float32. On
    random key sets of every kind this reproduces Blender 5.0's ``fcurve.evaluate`` to
    1.2e-7 (bit for bit nearly everywhere). ``precision="float64"`` evaluates the exact
    curve in double precision, which is off Blender's float32 numbers by Blender's own
    rounding (up to a few 1e-5, more far out in cycles of large values). Derivatives
    are computed in double precision in both modes (from the handles of the mode).

Blender quirks kept, so that values agree with Blender to single precision
    - a time within ``key_snap`` (default 1e-4, Blender's threshold in frames) of a key
      evaluates to the key's value (compared in single precision, as Blender does);
      derivatives ignore this snap. Pass ``key_snap=0`` for the exact curve.
    - Bézier handles longer than their segment are shortened (keeping their direction),
      so that the curve is a function of time.

Differences from Blender
    - Blender merges keys closer than 0.01 frames when an F-curve is updated; here key
      times need only increase strictly.
    - With ``precision="float64"``: Blender computes in single precision, this mode in
      double; and Blender returns the start value of a segment whose four Bézier points
      differ by less than 1.2e-7 in value, this mode evaluates the exact curve there
      (the difference is below 1.2e-7).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any, TypeAlias

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from animkit.curves.base import Curve, Extrapolation
from animkit.easing import AUTO_MODES, KINDS, _elastic, _shape
from animkit.errors import CurveError

__all__ = [
    "DEFAULT_SMOOTHING",
    "EASINGS",
    "HANDLE_TYPES",
    "INTERPOLATIONS",
    "KEY_SNAP",
    "PRECISIONS",
    "SMOOTHINGS",
    "FCurve",
    "Key",
    "fcurve",
]

FloatArray: TypeAlias = NDArray[np.float64]

#: Per-key interpolation of the segment that starts at the key.
INTERPOLATIONS = ("constant", "linear", "bezier", *KINDS)
#: Easing modes of the easing interpolations; "auto" is Blender's per-kind default.
EASINGS = ("auto", "in", "out", "in_out")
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

_FREE, _ALIGNED, _VECTOR, _AUTO, _AUTO_CLAMPED = range(5)
_HANDLE_CODE = {name: i for i, name in enumerate(HANDLE_TYPES)}
_CONSTANT, _LINEAR, _BEZIER = 0, 1, 2
_MODES = ("in", "out", "in_out")
_FLT_MAX = 3.4028234663852886e38
_EPS32 = float(np.finfo(np.float32).eps)
_CYCLIC = ("cycle", "cycle_offset")


@dataclass(frozen=True)
class Key:
    """One key of an F-curve (Blender's ``Keyframe``; names in lower case).

    Attributes:
        time: key time (seconds, or frames: the curve does not care).
        value: key value: a number, or D numbers for a vector curve.
        interpolation: interpolation of the segment that starts here (INTERPOLATIONS).
        easing: easing mode of an easing interpolation (EASINGS).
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


# ================================================================ validation (the edge)
def _as_key(i: int, key: object) -> Key:
    if isinstance(key, Key):
        return key
    if isinstance(key, Mapping):
        unknown = [str(name) for name in key if name not in _KEY_FIELDS]
        if unknown:
            raise CurveError(
                f"keys[{i}]: unknown field {unknown[0]!r}; expected {', '.join(_KEY_FIELDS)}"
            )
        missing = [name for name in ("time", "value") if name not in key]
        if missing:
            raise CurveError(f"keys[{i}]: missing field {missing[0]!r}")
        return Key(**key)
    raise CurveError(
        f"keys[{i}]: expected a Key or a mapping of its fields, found {type(key).__name__}"
    )


def _number(where: str, value: object, minimum: float | None = None) -> float:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise CurveError(f"{where}: expected a number, found {value!r}") from None
    if not math.isfinite(v):
        raise CurveError(f"{where}: expected a finite number, found {v}")
    if minimum is not None and v < minimum:
        raise CurveError(f"{where}: expected a number >= {minimum:g}, found {v:g}")
    return v


def _choice(where: str, value: object, allowed: Sequence[str]) -> str:
    if not isinstance(value, str) or value not in allowed:
        raise CurveError(f"{where}: expected one of {', '.join(allowed)}; found {value!r}")
    return value


def _key_value(at: str, value: object, scalar: bool, d: int) -> FloatArray | float:
    """A key's value: a finite number (scalar curve) or D finite numbers."""
    if scalar and isinstance(value, (float, int)) and not isinstance(value, bool):
        v = float(value)
        if not math.isfinite(v):
            raise CurveError(f"{at}.value: expected a finite number, found {v}")
        return v
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise CurveError(f"{at}.value: expected numbers, found {value!r}") from None
    if (scalar and arr.ndim != 0) or (not scalar and arr.shape != (d,)):
        want = "a number like keys[0]" if scalar else f"{d} components like keys[0]"
        raise CurveError(f"{at}.value: expected {want}, found shape {arr.shape}")
    arr = arr.reshape(d)
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        j = int(bad[0])
        where = f"{at}.value" if scalar else f"{at}.value[{j}]"
        raise CurveError(f"{where}: expected a finite number, found {arr[j]}")
    return arr


def _handle_types(where: str, value: object, d: int) -> list[int]:
    if isinstance(value, str):
        code = _HANDLE_CODE.get(value)
        if code is not None:
            return [code] * d
        return [_HANDLE_CODE[_choice(where, value, HANDLE_TYPES)]] * d
    if isinstance(value, Sequence) and len(value) == d:
        return [
            _HANDLE_CODE[_choice(f"{where}[{j}]", v, HANDLE_TYPES)] for j, v in enumerate(value)
        ]
    raise CurveError(
        f"{where}: expected one of {', '.join(HANDLE_TYPES)} or a sequence of {d} of them; "
        f"found {value!r}"
    )


def _handle_point(
    where: str, value: object, d: int, scalar: bool, needed: bool, kind: str
) -> NDArray[np.float64] | None:
    if value is None:
        if needed:
            raise CurveError(f"{where}: a {kind!r} handle needs its (time, value); found None")
        return None
    if scalar and isinstance(value, tuple) and len(value) == 2:
        t, v = value
        if isinstance(t, float) and isinstance(v, float) and math.isfinite(t + v):
            return np.array([[t, v]])
    try:
        h = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise CurveError(f"{where}: expected (time, value) numbers, found {value!r}") from None
    if scalar and h.shape == (2,):
        h = h.reshape(1, 2)
    if h.shape != (d, 2):
        expected = "(2,): (time, value)" if scalar else f"({d}, 2): one (time, value) per component"
        raise CurveError(f"{where}: expected shape {expected}, found shape {h.shape}")
    bad = np.argwhere(~np.isfinite(h))
    if bad.size:
        j, c = (int(v) for v in bad[0])
        at = f"[{c}]" if scalar else f"[{j}][{c}]"
        raise CurveError(f"{where}{at}: expected a finite number, found {h[j, c]}")
    return h


# ======================================================================= handles (Blender)
def _is_auto(t: NDArray[np.int8]) -> NDArray[np.bool_]:
    return (t == _AUTO) | (t == _AUTO_CLAMPED)


def _solve_tridiagonal_cyclic(
    a: FloatArray, b: FloatArray, c: FloatArray, d: FloatArray
) -> FloatArray | None:
    """Solve ``a[i] h[i-1] + b[i] h[i] + c[i] h[i+1] = d[i]`` with indices mod n.

    Returns None when the system is singular or the solution is not finite.
    """
    n = b.size
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        if n == 1:
            h = d / (a + b + c)
        elif n == 2:
            m = np.array([[b[0], a[0] + c[0]], [a[1] + c[1], b[1]]])
            try:
                h = np.linalg.solve(m, d)
            except np.linalg.LinAlgError:
                return None
        else:
            ab = np.zeros((3, n))
            ab[0, 1:] = c[:-1]
            ab[1] = b
            ab[2, :-1] = a[1:]
            a0, cn = a[0], c[-1]
            try:
                if a0 == 0.0 and cn == 0.0:
                    h = scipy.linalg.solve_banded((1, 1), ab, d, check_finite=False)
                else:
                    # Sherman-Morrison: the corners a0 (row 0) and cn (row n-1) as a rank-1
                    # update u v^T with u = (a0, 0, ..., cn) and v = (1, 0, ..., 1)
                    ab[1, 0] -= a0
                    ab[1, -1] -= cn
                    rhs = np.zeros((n, 2))
                    rhs[:, 0] = d
                    rhs[0, 1] = a0
                    rhs[-1, 1] = cn
                    sol = scipy.linalg.solve_banded((1, 1), ab, rhs, check_finite=False)
                    x, z = sol[:, 0], sol[:, 1]
                    h = x - (x[0] + x[-1]) / (1.0 + z[0] + z[-1]) * z
            except (np.linalg.LinAlgError, ValueError):
                return None
    if not np.all(np.isfinite(h)):
        return None
    return np.asarray(h, dtype=np.float64)


def _solve_with_limits(
    a: FloatArray, b: FloatArray, c: FloatArray, d: FloatArray, hmin: FloatArray, hmax: FloatArray
) -> FloatArray | None:
    """Blender's tridiagonal solve with handle limits: lock violators, release, repeat."""
    a0, b0, c0, d0 = a.copy(), b.copy(), c.copy(), d.copy()
    a, b, c, d = a.copy(), b.copy(), c.copy(), d.copy()
    n = b.size
    is_locked = np.zeros(n, dtype=bool)
    unlocks = np.zeros(n, dtype=np.int64)
    for _ in range(8 * n + 16):
        h = _solve_tridiagonal_cyclic(a, b, c, d)
        if h is None:
            return None
        h[is_locked] = d[is_locked]  # a locked equation reads h = target exactly
        overshoot = locked = unlocked = False
        take_all = False
        while True:
            out = ~((h >= hmin) & (h <= hmax))
            overshoot = overshoot or bool(out.any())
            target = np.where(h > hmax, hmax, hmin)
            lock = out & ((target != 0.0) | take_all)
            if lock.any():
                is_locked |= lock
                a[lock] = 0.0
                c[lock] = 0.0
                b[lock] = 1.0
                d[lock] = target[lock]
                locked = True
            take_all = True
            if not (overshoot and not locked):
                break
        if not locked:
            state = a0 * np.roll(h, 1) + b0 * h + c0 * np.roll(h, -1) - d0
            relax = -state * b0
            free = is_locked & (unlocks < 2)
            free &= ((relax > 0) & (h < hmax)) | ((relax < 0) & (h > hmin))
            if free.any():
                a[free], b[free], c[free], d[free] = a0[free], b0[free], c0[free], d0[free]
                is_locked[free] = False
                unlocks[free] += 1
                unlocked = True
        if not (overshoot or unlocked):
            return h
    return h


def _solve_blocks_with_limits(
    a: FloatArray,
    b: FloatArray,
    c: FloatArray,
    d: FloatArray,
    hmin: FloatArray,
    hmax: FloatArray,
    block: NDArray[np.intp],
    blocks: int,
) -> FloatArray | None:
    """:func:`_solve_with_limits` for independent (non-cyclic) tridiagonal blocks at once.

    The blocks lie end to end (``a`` at a block's start and ``c`` at its end are 0) and
    ``block`` names each unknown's block. Every block goes through Blender's lock and
    release steps as if solved alone; a block that has settled is left as it is.
    """
    n = b.size
    a0, b0, c0, d0 = a.copy(), b.copy(), c.copy(), d.copy()
    a, b, c, d = a.copy(), b.copy(), c.copy(), d.copy()
    is_locked = np.zeros(n, dtype=bool)
    unlocks = np.zeros(n, dtype=np.int64)
    running = np.ones(blocks, dtype=bool)
    prev = np.arange(n) - 1
    nxt = np.arange(n) + 1
    prev[0], nxt[-1] = 0, n - 1

    def per_block(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
        return np.bincount(block[mask], minlength=blocks) > 0

    h = np.zeros(n)
    for _ in range(8 * n + 16):
        new = _solve_tridiagonal_cyclic(a, b, c, d)
        if new is None:
            return None
        live = running[block]
        h = np.where(live, new, h)
        h[is_locked] = d[is_locked]
        out = ~((h >= hmin) & (h <= hmax)) & live
        overshoot = per_block(out)
        target = np.where(h > hmax, hmax, hmin)
        lock = out & (target != 0.0)
        locked = per_block(lock)
        lock |= out & (overshoot & ~locked)[block]  # where nothing moved: lock all
        locked = per_block(lock)
        if lock.any():
            is_locked |= lock
            a[lock], c[lock], b[lock], d[lock] = 0.0, 0.0, 1.0, target[lock]
        state = a0 * h[prev] + b0 * h + c0 * h[nxt] - d0
        relax = -state * b0
        free = is_locked & (unlocks < 2) & live & ~locked[block]
        free &= ((relax > 0) & (h < hmax)) | ((relax < 0) & (h > hmin))
        unlocked = per_block(free)
        if free.any():
            a[free], b[free], c[free], d[free] = a0[free], b0[free], c0[free], d0[free]
            is_locked[free] = False
            unlocks[free] += 1
        running &= overshoot | unlocked
        if not running.any():
            return h
    return h


class _Handles:
    """Blender's handle recalculation for one component (one F-curve)."""

    def __init__(
        self,
        x: FloatArray,
        y: FloatArray,
        hl: FloatArray,
        hr: FloatArray,
        tl: NDArray[np.int8],
        tr: NDArray[np.int8],
    ) -> None:
        self.x, self.y = x, y
        self.hl, self.hr = hl, hr
        self.tl, self.tr = tl, tr
        self.locked = np.zeros(x.size, dtype=bool)

    # ---------------------------------------------------------------- local rule
    def recalc(self, cyclic_modifier: bool, extend_constant: bool, smooth: bool) -> None:
        x, y, hl, hr, tl, tr = self.x, self.y, self.hl, self.hr, self.tl, self.tr
        k = x.size
        # sort_time_fcurve: swap handles that both crossed their key, else clamp their times
        swap = (hl[:, 0] > x) & (hr[:, 0] < x)
        if swap.any():
            hl[swap], hr[swap] = hr[swap].copy(), hl[swap].copy()
        np.minimum(hl[:, 0], x, out=hl[:, 0])
        np.maximum(hr[:, 0], x, out=hr[:, 0])
        if k < 2:
            return
        # Blender 5.0 keeps handles a little more than 0.001 from their key (#141029),
        # computed in single precision
        x32 = x.astype(np.float32)
        gap = np.float32(1e-3)
        lo = np.nextafter(x32 - gap, np.float32(-np.inf)).astype(np.float64)
        hi = np.nextafter(x32 + gap, np.float32(np.inf)).astype(np.float64)
        np.minimum(hl[:, 0], lo, out=hl[:, 0])
        np.maximum(hr[:, 0], hi, out=hr[:, 0])
        auto_l, auto_r = _is_auto(tl), _is_auto(tr)
        autoh = auto_l & auto_r
        cycle = cyclic_modifier and bool(autoh[0] and autoh[-1])
        px, py = np.empty(k), np.empty(k)
        nx, ny = np.empty(k), np.empty(k)
        px[1:], py[1:] = x[:-1], y[:-1]
        nx[:-1], ny[:-1] = x[1:], y[1:]
        both = np.ones(k, dtype=bool)
        if cycle:  # neighbours from the adjacent cycles
            px[0], py[0] = x[-2] + x[0] - x[-1], y[-2] + y[0] - y[-1]
            nx[-1], ny[-1] = x[1] + x[-1] - x[0], y[1] + y[-1] - y[0]
        else:  # mirror the only neighbour
            px[0], py[0] = 2.0 * x[0] - nx[0], 2.0 * y[0] - ny[0]
            nx[-1], ny[-1] = 2.0 * x[-1] - px[-1], 2.0 * y[-1] - py[-1]
            both[0] = both[-1] = False
        ax, ay = x - px, y - py
        bx, by = nx - x, ny - y
        la = np.where(ax == 0.0, 1.0, ax)
        lb = np.where(bx == 0.0, 1.0, bx)
        tvx = bx / lb + ax / la
        tvy = by / lb + ay / la
        length = np.full(k, 6.0) if smooth else tvx * 2.5614
        ok = length != 0.0
        length = np.where(ok, length, 1.0)
        if not smooth:
            la = np.where(la > 5.0 * lb, 5.0 * lb, la)
            lb = np.where(lb > 5.0 * la, 5.0 * la, lb)
        any_auto = auto_l | auto_r
        yd1, yd2 = py - y, ny - y
        extreme = ((yd1 <= 0) & (yd2 <= 0)) | ((yd1 >= 0) & (yd2 >= 0))
        rising = yd1 <= 0
        # auto handles along (slope in + slope out), clamped ones limited
        m = any_auto & auto_l & ok
        f = la / length
        hl[m, 0] = (x - tvx * f)[m]
        hl[m, 1] = (y - tvy * f)[m]
        clamp = m & (tl == _AUTO_CLAMPED) & both
        flat = clamp & extreme
        hl[flat, 1] = y[flat]
        self.locked |= flat
        left_violate = clamp & ~extreme & np.where(rising, py > hl[:, 1], py < hl[:, 1])
        hl[left_violate, 1] = py[left_violate]
        m = any_auto & auto_r & ok
        f = lb / length
        hr[m, 0] = (x + tvx * f)[m]
        hr[m, 1] = (y + tvy * f)[m]
        clamp = m & (tr == _AUTO_CLAMPED) & both
        flat = clamp & extreme
        hr[flat, 1] = y[flat]
        self.locked |= flat
        right_violate = clamp & ~extreme & np.where(rising, ny < hr[:, 1], ny > hr[:, 1])
        hr[right_violate, 1] = ny[right_violate]
        with np.errstate(divide="ignore", invalid="ignore"):
            h1x, h2x = hl[:, 0] - x, x - hr[:, 0]
            m = left_violate
            hr[m, 1] = (y + (y - hl[:, 1]) / h1x * h2x)[m]
            m = right_violate & ~left_violate
            hl[m, 1] = (y + (y - hr[:, 1]) / h2x * h1x)[m]
        # vector handles: a third of the way to the neighbour
        m = tl == _VECTOR
        hl[m, 0], hl[m, 1] = (x - ax / 3.0)[m], (y - ay / 3.0)[m]
        m = tr == _VECTOR
        hr[m, 0], hr[m, 1] = (x + bx / 3.0)[m], (y + by / 3.0)[m]
        # aligned handles: the right one follows the left one, each keeps its length
        m = ~((tl == _FREE) | (tr == _FREE)) & ((tl == _ALIGNED) | (tr == _ALIGNED))
        if m.any():
            len_a = np.hypot(x - hl[:, 0], y - hl[:, 1])
            len_b = np.hypot(x - hr[:, 0], y - hr[:, 1])
            len_a = np.where(len_a == 0.0, 1.0, len_a)
            len_b = np.where(len_b == 0.0, 1.0, len_b)
            ratio = len_a / len_b
            m2 = m & (tr == _ALIGNED) & (len_a > 1e-5)
            hr[m2, 0] = (x + (x - hl[:, 0]) / ratio)[m2]
            hr[m2, 1] = (y + (y - hl[:, 1]) / ratio)[m2]
            m1 = m & (tl == _ALIGNED) & (len_b > 1e-5)
            hl[m1, 0] = (x + ratio * (x - hr[:, 0]))[m1]
            hl[m1, 1] = (y + ratio * (y - hr[:, 1]))[m1]
        # flat auto handles on the end keys (ease in and out) unless extrapolating
        if not cycle and extend_constant:
            for i in (0, k - 1):
                if autoh[i]:
                    hl[i, 1] = hr[i, 1] = y[i]
                    self.locked[i] = True
        if cycle and (self.locked[0] or self.locked[-1]):
            for i in (0, k - 1):
                hl[i, 1] = hr[i, 1] = y[i]
                self.locked[i] = True
        if smooth:
            self._smooth(cycle)

    # ------------------------------------------------------- continuous acceleration
    def _smooth(self, cycle: bool, batched: bool = True) -> None:
        """Blender's second pass: smooth every run of free auto keys between fixed ones."""
        k = self.x.size
        free = _is_auto(self.tl) & _is_auto(self.tr) & ~self.locked
        cyclic = cycle and bool(free[0] and free[-1])
        base = 0
        if cyclic:
            stops = np.flatnonzero(~free[1 : k - 1])
            if stops.size == 0:
                self._sequence(0, k, True)
                return
            base = int(stops[0]) + 1
        # walk the keys after ``base`` (in a cycle the last key is the first one again);
        # each fixed key closes a run that started at the previous one
        walk = np.arange(base + 1, base + k)
        keys = np.where(walk <= k - 1, walk, walk - (k - 1))
        stop = walk[~free[keys]]
        starts = np.concatenate([[base], stop[:-1]]) if stop.size else np.zeros(0, np.intp)
        counts = stop - starts + 1 if stop.size else np.zeros(0, np.intp)
        if stop.size == 0 or stop[-1] != walk[-1]:
            tail = int(stop[-1]) if stop.size else base
            starts = np.append(starts, tail)
            counts = np.append(counts, walk[-1] - tail + 1)
        keep = counts > 1
        starts = np.where(starts <= k - 1, starts, starts - (k - 1))[keep]
        counts = counts[keep]
        hazard = bool(np.any((self.tl == _VECTOR) & (self.tr == _ALIGNED)))
        if batched and not hazard and self._batch(starts, counts, cyclic):
            return
        for start, count in zip(starts.tolist(), counts.tolist(), strict=True):
            self._sequence(start, count, cyclic)

    def _batch(self, starts: NDArray[np.intp], counts: NDArray[np.intp], cycle: bool) -> bool:
        """All runs at once, as one block-diagonal system; False if that cannot be done.

        Equivalent to smoothing the runs one after another (Blender's order) because no
        run reads what another one writes (the caller checks the one way it could: a key
        with a vector left and an aligned right handle between two runs).
        """
        x, y, hl, hr, tl, tr = self.x, self.y, self.hl, self.hr, self.tl, self.tr
        total = x.size
        auto_l, auto_r = _is_auto(tl), _is_auto(tr)
        last = np.where(
            starts + counts - 1 <= total - 1, starts + counts - 1, starts + counts - total
        )
        solve_first = (tr[starts] == _VECTOR) | (
            (starts == 0) & auto_r[starts] & ~self.locked[starts]
        )
        solve_last = (tl[last] == _VECTOR) | (
            (starts + counts == total) & auto_l[last] & ~self.locked[last]
        )
        keep = ~((counts == 2) & (solve_first == solve_last))
        if not keep.any():
            return True
        starts, counts, last = starts[keep], counts[keep], last[keep]
        solve_first, solve_last = solve_first[keep], solve_last[keep]
        m = counts.size
        # positions: runs laid end to end; i is the position within its run
        offset = np.concatenate([[0], np.cumsum(counts)[:-1]])
        n = int(counts.sum())
        run = np.repeat(np.arange(m), counts)
        i = np.arange(n) - offset[run]
        pos = starts[run] + i
        js = np.where(pos <= total - 1, pos, pos - (total - 1))
        first_pos, last_pos = offset, offset + counts - 1
        inner = (i > 0) & (i < counts[run] - 1)
        dx = np.where(i > 0, x[js] - x[js - 1], np.nan)
        dy = np.where(i > 0, y[js] - y[js - 1], np.nan)
        nxt = np.minimum(np.arange(n) + 1, n - 1)
        ell = np.ones(n)
        ell[inner] = dx[nxt][inner] / dx[inner]
        # limits of auto-clamped handles
        clamped = (tl[js] == _AUTO_CLAMPED) | (tr[js] == _AUTO_CLAMPED)
        if cycle:
            wrap = (js == total - 1) & (i > 0)
            clamped |= wrap & bool((tl[0] == _AUTO_CLAMPED) or (tr[0] == _AUTO_CLAMPED))
        hmax = np.full(n, _FLT_MAX)
        hmin = np.full(n, -_FLT_MAX)
        has_next = i < counts[run] - 1
        for idx, val in (
            (np.flatnonzero(has_next & clamped), dy[nxt]),  # own right handle, next gap
            (np.flatnonzero((i > 0) & clamped), dy * ell),  # own left handle, own gap
        ):
            hmin[idx] = np.maximum(hmin[idx], np.minimum(val[idx], 0.0))
            hmax[idx] = np.minimum(hmax[idx], np.maximum(val[idx], 0.0))
        # equations: continuity inside, zero acceleration or the fixed handle at the ends
        a = np.zeros(n)
        b = np.ones(n)
        c = np.zeros(n)
        d = np.zeros(n)
        e = np.flatnonzero(inner)
        a[e] = ell[e] * ell[e]
        b[e] = 2.0 * (ell[e] + 1.0)
        c[e] = 1.0 / ell[nxt[e]]
        d[e] = dy[e] * ell[e] * ell[e] + dy[nxt[e]]
        first_adj = np.zeros(m)
        last_adj = np.zeros(m)
        f = first_pos[solve_first]
        b[f], c[f], d[f] = 2.0, 1.0 / ell[f + 1], dy[f + 1]
        fixed = ~solve_first
        if fixed.any():
            kf = starts[fixed]
            _, hy, first_adj[fixed] = self._adjust_many(
                hr[kf, 0] - x[kf], hr[kf, 1] - y[kf], dx[first_pos[fixed] + 1]
            )
            d[first_pos[fixed]] = hy
        f = last_pos[solve_last]
        a[f], b[f], d[f] = ell[f] * ell[f], 2.0 * ell[f], dy[f] * ell[f] * ell[f]
        fixed = ~solve_last
        if fixed.any():
            kl = last[fixed]
            _, hy, last_adj[fixed] = self._adjust_many(
                x[kl] - hl[kl, 0], y[kl] - hl[kl, 1], dx[last_pos[fixed]]
            )
            d[last_pos[fixed]] = hy
        use = (counts > 2) | solve_last
        np.add.at(b, first_pos[use] + 1, ell[first_pos[use] + 1] * first_adj[use])
        use = (counts > 2) | solve_first
        np.add.at(b, last_pos[use] - 1, last_adj[use])
        h = _solve_blocks_with_limits(a, b, c, d, hmin, hmax, run, m)
        if h is None:
            return False
        # write the handles: the inner keys of every run, then the run ends
        k_in = js[e]
        end = k_in == total - 1
        self._output_many(k_in, False, -h[e] / ell[e], end)
        self._output_many(np.where(end, 0, k_in), True, h[e], end)
        self._output_many(
            starts[solve_first], True, h[first_pos[solve_first]], starts[solve_first] == 0
        )
        sl = solve_last
        self._output_many(
            last[sl], False, -h[last_pos[sl]] / ell[last_pos[sl]], starts[sl] + counts[sl] == total
        )
        return True

    @staticmethod
    def _adjust_many(
        hx: FloatArray, hy: FloatArray, dx: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Vectorized :meth:`_adjust`."""
        fac = dx / (hx + dx / 3.0)
        scale = np.where(fac < 1.0, fac, 1.0)
        hx, hy = hx * scale, hy * scale
        return hx, hy, 1.0 - 3.0 * hx / dx

    def _output_many(
        self,
        keys: NDArray[np.intp],
        right: bool,
        dy: FloatArray,
        endpoint: NDArray[np.bool_] | bool,
    ) -> None:
        """Vectorized :meth:`_output` over distinct keys."""
        this, other = (self.hr, self.hl) if right else (self.hl, self.hr)
        t_this = (self.tr if right else self.tl)[keys]
        t_other = (self.tl if right else self.tr)[keys]
        endpoint = np.broadcast_to(endpoint, keys.shape)
        ok = (t_this == _AUTO) | (t_this == _AUTO_CLAMPED) | (t_this == _VECTOR)
        keys, dy, t_other, endpoint = keys[ok], dy[ok], t_other[ok], endpoint[ok]
        x, y = self.x[keys], self.y[keys]
        this[keys, 1] = y + dy
        tx, ty = this[keys, 0], this[keys, 1]
        al = t_other == _ALIGNED
        if al.any():
            ka = keys[al]
            h_other = np.hypot(x[al] - other[ka, 0], y[al] - other[ka, 1])
            h_this = np.hypot(x[al] - tx[al], y[al] - ty[al])
            with np.errstate(divide="ignore", invalid="ignore"):
                sc = h_other / h_this
            other[ka, 0] = x[al] + (x[al] - tx[al]) * sc
            other[ka, 1] = y[al] + (y[al] - ty[al]) * sc
        mirror = ~al & endpoint & (_is_auto(t_other) | (t_other == _VECTOR))
        if mirror.any():
            km = keys[mirror]
            other[km, 0] = 2.0 * x[mirror] - tx[mirror]
            other[km, 1] = 2.0 * y[mirror] - ty[mirror]

    def _output(self, i: int, right: bool, dy: float, endpoint: bool) -> None:
        """Set the height of an auto or vector handle; fix up its partner."""
        x, y = self.x[i], self.y[i]
        this, other = (self.hr, self.hl) if right else (self.hl, self.hr)
        t_this = self.tr[i] if right else self.tl[i]
        t_other = self.tl[i] if right else self.tr[i]
        if t_this not in (_AUTO, _AUTO_CLAMPED, _VECTOR):
            return
        this[i, 1] = y + dy
        if t_other == _ALIGNED:
            h_other = math.hypot(x - other[i, 0], y - other[i, 1])
            h_this = math.hypot(x - this[i, 0], y - this[i, 1])
            with np.errstate(divide="ignore", invalid="ignore"):
                s = np.float64(h_other) / np.float64(h_this)
            other[i, 0] = x + (x - this[i, 0]) * s
            other[i, 1] = y + (y - this[i, 1]) * s
        elif endpoint and t_other in (_AUTO, _AUTO_CLAMPED, _VECTOR):
            other[i, 0] = 2.0 * x - this[i, 0]
            other[i, 1] = 2.0 * y - this[i, 1]

    def _sequence(self, start: int, count: int, cycle: bool) -> None:
        """Smooth the run of auto keys from ``start`` over ``count`` keys (wrapping)."""
        x, y, hl, hr, tl, tr = self.x, self.y, self.hl, self.hr, self.tl, self.tr
        total = x.size
        if count < 2:
            return
        full = start == 0 and count == total and cycle
        pos = start + np.arange(count)
        js = np.where(pos <= total - 1, pos, pos - (total - 1))  # last key == first key
        first, last = start, int(js[-1])
        solve_first = bool(tr[first] == _VECTOR) or (
            start == 0 and bool(_is_auto(tr[first])) and not self.locked[first]
        )
        solve_last = bool(tl[last] == _VECTOR) or (
            start + count == total and bool(_is_auto(tl[last])) and not self.locked[last]
        )
        if count == 2 and not full and solve_first == solve_last:
            return
        dx = np.full(count, np.nan)
        dy = np.full(count, np.nan)
        dx[1:] = x[js[1:]] - x[js[1:] - 1]
        dy[1:] = y[js[1:]] - y[js[1:] - 1]
        ell = np.ones(count)
        if full:
            dx[0], dy[0] = dx[-1], dy[-1]
            ell[0] = ell[-1] = dx[1] / dx[0]
        ell[1 : count - 1] = dx[2:] / dx[1 : count - 1]
        # limits of auto-clamped handles: no reversal, no overshoot of the neighbours
        clamped = (tl[js] == _AUTO_CLAMPED) | (tr[js] == _AUTO_CLAMPED)
        if cycle:
            wrap = js == total - 1
            wrap[0] = False
            clamped |= wrap & bool((tl[0] == _AUTO_CLAMPED) or (tr[0] == _AUTO_CLAMPED))
        hmax = np.full(count, _FLT_MAX)
        hmin = np.full(count, -_FLT_MAX)
        for idx, val, use in (
            (np.arange(count - 1), dy[1:], clamped[:-1]),  # right handle of i-1 vs dy[i]
            (np.arange(1, count), dy[1:] * ell[1:], clamped[1:]),  # left handle of i
        ):
            hmin[idx] = np.where(use, np.maximum(hmin[idx], np.minimum(val, 0.0)), hmin[idx])
            hmax[idx] = np.where(use, np.minimum(hmax[idx], np.maximum(val, 0.0)), hmax[idx])
        a, b, c, d = np.zeros(count), np.zeros(count), np.zeros(count), np.zeros(count)
        n = count

        def continuous(i: int) -> None:
            a[i] = ell[i] * ell[i]
            b[i] = 2.0 * (ell[i] + 1.0)
            c[i] = 1.0 / ell[i + 1 if i + 1 < count else 0]
            d[i] = dy[i] * ell[i] * ell[i] + dy[i + 1 if i + 1 < count else 0]

        first_adj = last_adj = 0.0
        if full:
            n = count - 1
            hmin[0] = max(hmin[0], hmin[count - 1])
            hmax[0] = min(hmax[0], hmax[count - 1])
            solve_first = solve_last = True
            continuous(0)
        else:
            if not solve_first:
                _, hy, first_adj = self._adjust(
                    hr[first, 0] - x[first], hr[first, 1] - y[first], dx[1]
                )
                a[0], b[0], c[0], d[0] = 0.0, 1.0, 0.0, hy
            else:
                a[0], b[0], c[0], d[0] = 0.0, 2.0, 1.0 / ell[1], dy[1]
            e = count - 1
            if not solve_last:
                _, hy, last_adj = self._adjust(x[last] - hl[last, 0], y[last] - hl[last, 1], dx[e])
                a[e], b[e], c[e], d[e] = 0.0, 1.0, 0.0, hy
            else:
                a[e], b[e], c[e], d[e] = ell[e] * ell[e], 2.0 * ell[e], 0.0, dy[e] * ell[e] ** 2
        for i in range(1, count - 1):
            continuous(i)
        if not full:
            if count > 2 or solve_last:
                b[1] += ell[1] * first_adj
            if count > 2 or solve_first:
                b[count - 2] += last_adj
        h = _solve_with_limits(a[:n], b[:n], c[:n], d[:n], hmin[:n], hmax[:n])
        if h is None:
            return
        if full:
            h = np.append(h, h[0])
        for i in range(1, count - 1):
            j = int(js[i])
            end = j == total - 1
            self._output(j, False, -h[i] / ell[i], end)
            if end:
                j = 0
            self._output(j, True, h[i], end)
        if solve_first:
            self._output(first, True, h[0], start == 0)
        if solve_last:
            self._output(last, False, -h[count - 1] / ell[count - 1], start + count == total)

    @staticmethod
    def _adjust(hx: float, hy: float, dx: float) -> tuple[float, float, float]:
        """A fixed handle longer than 2/3 of the interval is scaled to fit; its correction."""
        fac = dx / (hx + dx / 3.0)
        if fac < 1.0:
            hx, hy = hx * fac, hy * fac
        return hx, hy, 1.0 - 3.0 * hx / dx


# ======================================================================= evaluation
_TABLE = 16  # intervals of the per-segment table of u(s) that starts Newton


def _solve_bezier_param(
    s: FloatArray,
    a1: FloatArray,
    a2: FloatArray,
    a3: FloatArray,
    table: FloatArray | None = None,
) -> FloatArray:
    """Roots u in [0, 1] of ``a3 u^3 + a2 u^2 + a1 u = s``, monotone in u; flat arrays.

    Starts from ``table`` ((n, _TABLE + 1): u at s = 0, 1/_TABLE, ..., 1, interpolated)
    or from u = s, takes three Newton steps, and what has not settled then (flat spots of
    x(u)) goes on with Newton steps kept inside a bisection bracket.
    """
    if table is None:
        u = s.copy()
    else:
        pos = s * _TABLE
        j = np.minimum(pos.astype(np.intp), _TABLE - 1)
        rows = np.arange(s.size) * (_TABLE + 1) + j
        flat = table.reshape(-1)
        lo, hi = flat[rows], flat[rows + 1]
        u = lo + (pos - j) * (hi - lo)
    step = np.zeros_like(s)
    fp = np.ones_like(s)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for _ in range(3):
            f = ((a3 * u + a2) * u + a1) * u - s
            fp = (3.0 * a3 * u + 2.0 * a2) * u + a1
            step = f / fp
            u = np.clip(u - step, 0.0, 1.0)
        # Newton's error after a step is about step^2 f'' / (2 f')
        settled = (fp > 1e-6) & (step * step * np.abs(6.0 * a3 * u + 2.0 * a2) <= 2e-14 * fp)
    rest = np.flatnonzero(~settled)
    if rest.size:
        u[rest] = _bracketed_newton(s[rest], a1[rest], a2[rest], a3[rest])
    return u


def _bracketed_newton(s: FloatArray, a1: FloatArray, a2: FloatArray, a3: FloatArray) -> FloatArray:
    u = np.clip(s, 0.0, 1.0)
    lo = np.zeros_like(s)
    hi = np.ones_like(s)
    active = np.arange(s.size)
    for _ in range(100):
        uu, ss = u[active], s[active]
        c1, c2, c3 = a1[active], a2[active], a3[active]
        f = ((c3 * uu + c2) * uu + c1) * uu - ss
        fp = (3.0 * c3 * uu + 2.0 * c2) * uu + c1
        below = f < 0.0
        lo_a = np.where(below, uu, lo[active])
        hi_a = np.where(below, hi[active], uu)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            step = f / fp
        un = uu - step
        bad = ~((un > lo_a) & (un < hi_a))
        un = np.where(bad, 0.5 * (lo_a + hi_a), un)
        done = (f == 0.0) | (hi_a - lo_a <= 4e-16) | (~bad & (np.abs(step) <= 4e-16))
        u[active] = np.where(done & (f == 0.0), uu, un)
        lo[active], hi[active] = lo_a, hi_a
        active = active[~done]
        if active.size == 0:
            break
    return u


# ============================================== Blender's single precision (precision="blender")
# Ports of Blender's own arithmetic, operation by operation, in np.float32 (C float) with
# np.float64 where Blender uses double; used when ``precision="blender"``.
_F = np.float32
_F0, _F1, _F2, _F3 = _F(0.0), _F(1.0), _F(2.0), _F(3.0)
_THIRD = _F(1.0) / _F(3.0)
_AUTO_LEN = _F(6.0) / _F(2.5614)  # Blender's continuous-acceleration handle length factor
_F2_5614 = _F(2.5614)
_F_ALIGN_EPS = _F(1e-5)
_FLT_MAX32 = _F(_FLT_MAX)
_F_GAP = _F(1e-3)


def _len32(dx: np.float32, dy: np.float32) -> np.float32:
    """``len_v3`` of (dx, dy, 0) in single precision."""
    return _F(np.sqrt(dx * dx + dy * dy))


def _thomas64(
    a: list[np.float32], b: list[np.float32], c: list[np.float32], d: list[np.float32]
) -> list[np.float32] | None:
    """``BLI_tridiagonal_solve``: float inputs, double elimination, float results."""
    n = len(b)
    c1 = [np.float64(0.0)] * n
    d1 = [np.float64(0.0)] * n
    with np.errstate(all="ignore"):
        cp = np.float64(c[0]) / np.float64(b[0])
        dp = np.float64(d[0]) / np.float64(b[0])
        c1[0], d1[0] = cp, dp
        for i in range(1, n):
            den = np.float64(b[i]) - np.float64(a[i]) * cp
            cp = np.float64(c[i]) / den
            dp = (np.float64(d[i]) - np.float64(a[i]) * dp) / den
            c1[i], d1[i] = cp, dp
        x = dp
        out = [_F0] * n
        out[n - 1] = _F(x)
        for i in range(n - 2, -1, -1):
            x = d1[i] - c1[i] * x
            out[i] = _F(x)
    return out if math.isfinite(float(x)) else None


def _solve_cyclic32(
    a: list[np.float32], b: list[np.float32], c: list[np.float32], d: list[np.float32]
) -> list[np.float32] | None:
    """``BLI_tridiagonal_solve_cyclic`` (Sherman-Morrison in single precision)."""
    n = len(b)
    with np.errstate(all="ignore"):
        if n == 1:
            r = d[0] / (a[0] + b[0] + c[0])
            return [r] if math.isfinite(float(r)) else None
        if n == 2:
            return _thomas64([_F0, a[1] + c[1]], b, [a[0] + c[0], _F0], d)
        a0, cn = a[0], c[n - 1]
        if a0 == _F0 and cn == _F0:
            return _thomas64(a, b, c, d)
        b2 = list(b)
        b2[0] = b2[0] - a0
        b2[n - 1] = b2[n - 1] - cn
        tmp = [_F0] * n
        tmp[0], tmp[n - 1] = a0, cn
        t = _thomas64(a, b2, c, tmp)
        x = _thomas64(a, b2, c, d) if t is not None else None
        if t is None or x is None:
            return None
        coeff = (x[0] + x[n - 1]) / (_F1 + t[0] + t[n - 1])
        return [x[i] - coeff * t[i] for i in range(n)]


def _solve_with_limits32(
    a: list[np.float32],
    b: list[np.float32],
    c: list[np.float32],
    d: list[np.float32],
    hmin: list[np.float32],
    hmax: list[np.float32],
) -> list[np.float32] | None:
    """``tridiagonal_solve_with_limits`` of Blender's curve.cc, in single precision."""
    n = len(b)
    a0, b0, c0, d0 = list(a), list(b), list(c), list(d)
    a, b, c, d = list(a), list(b), list(c), list(d)
    is_locked = [False] * n
    unlocks = [0] * n
    for _ in range(64 * n + 64):  # Blender loops until settled; this bound is never reached
        h = _solve_cyclic32(a, b, c, d)
        if h is None:
            return None
        take_all = locked = overshoot = unlocked = False
        while True:
            for i in range(n):
                if hmin[i] <= h[i] <= hmax[i]:
                    continue
                overshoot = True
                target = hmax[i] if h[i] > hmax[i] else hmin[i]
                if target != _F0 or take_all:
                    is_locked[i] = True
                    a[i] = c[i] = _F0
                    b[i], d[i] = _F1, target
                    locked = True
            take_all = True
            if not (overshoot and not locked):
                break
        if not locked:
            with np.errstate(all="ignore"):
                for i in range(n):
                    if not is_locked[i] or unlocks[i] >= 2:
                        continue
                    state = (
                        a0[i] * h[(i + n - 1) % n] + b0[i] * h[i] + c0[i] * h[(i + 1) % n] - d0[i]
                    )
                    relax = -state * b0[i]
                    if (relax > _F0 and h[i] < hmax[i]) or (relax < _F0 and h[i] > hmin[i]):
                        a[i], b[i], c[i], d[i] = a0[i], b0[i], c0[i], d0[i]
                        is_locked[i] = False
                        unlocks[i] += 1
                        unlocked = True
        if not (overshoot or unlocked):
            return h
    return h


class _Handles32:
    """Blender's handle recalculation for one component in Blender's single precision.

    A port, operation by operation, of ``BKE_fcurve_handles_recalc_ex`` (fcurve.cc) with
    ``calchandleNurb_intern`` and ``BKE_nurb_handle_smooth_fcurve`` (curve.cc).
    """

    def __init__(
        self,
        x: FloatArray,
        y: FloatArray,
        hl: FloatArray,
        hr: FloatArray,
        tl: NDArray[np.int8],
        tr: NDArray[np.int8],
    ) -> None:
        self.k = x.size
        self.x = [_F(v) for v in x]
        self.y = [_F(v) for v in y]
        self.hl = [[_F(p[0]), _F(p[1])] for p in hl]
        self.hr = [[_F(p[0]), _F(p[1])] for p in hr]
        self.tl = [int(v) for v in tl]
        self.tr = [int(v) for v in tr]
        self.locked = [False] * self.k

    def store(self, hl: FloatArray, hr: FloatArray) -> None:
        hl[:] = np.array(self.hl, dtype=np.float32)
        hr[:] = np.array(self.hr, dtype=np.float32)

    def _autoh(self, i: int) -> bool:
        return self.tl[i] in (_AUTO, _AUTO_CLAMPED) and self.tr[i] in (_AUTO, _AUTO_CLAMPED)

    def recalc(self, cyclic_modifier: bool, extend_constant: bool, smooth: bool) -> None:
        k, x, y, hl, hr = self.k, self.x, self.y, self.hl, self.hr
        for i in range(k):  # sort_time_fcurve
            if hl[i][0] > x[i] and hr[i][0] < x[i]:
                hl[i], hr[i] = hr[i], hl[i]
            else:
                hl[i][0] = min(hl[i][0], x[i])
                hr[i][0] = max(hr[i][0], x[i])
        if k < 2:
            return
        cycle = cyclic_modifier and self._autoh(0) and self._autoh(k - 1)
        with np.errstate(all="ignore"):
            for i in range(k):
                lo = np.nextafter(x[i] - _F_GAP, _F(-np.inf))
                hi = np.nextafter(x[i] + _F_GAP, _F(np.inf))
                hl[i][0] = min(hl[i][0], lo)
                hr[i][0] = max(hr[i][0], hi)
                prev: tuple[np.float32, np.float32] | None = None
                nxt: tuple[np.float32, np.float32] | None = None
                if i > 0:
                    prev = (x[i - 1], y[i - 1])
                elif cycle:
                    dx, dy = x[0] - x[k - 1], y[0] - y[k - 1]
                    prev = (x[k - 2] + dx, y[k - 2] + dy)
                if i < k - 1:
                    nxt = (x[i + 1], y[i + 1])
                elif cycle:
                    dx, dy = x[k - 1] - x[0], y[k - 1] - y[0]
                    nxt = (x[1] + dx, y[1] + dy)
                self._calc(i, prev, nxt, smooth)
                if self._autoh(i) and not cycle and i in (0, k - 1) and extend_constant:
                    hl[i][1] = hr[i][1] = y[i]
                    self.locked[i] = True
        if cycle and (self.locked[0] or self.locked[k - 1]):
            for i in (0, k - 1):
                hl[i][1] = hr[i][1] = y[i]
                self.locked[i] = True
        if smooth:
            with np.errstate(all="ignore"):
                self._smooth_all(cycle)

    def _calc(
        self,
        i: int,
        prev: tuple[np.float32, np.float32] | None,
        nxt: tuple[np.float32, np.float32] | None,
        smooth: bool,
    ) -> None:
        """``calchandleNurb_intern`` for an F-curve key (left handle selected)."""
        h1, h2 = self.tl[i], self.tr[i]
        self.locked[i] = False
        if h1 == _FREE and h2 == _FREE:
            return
        p2x, p2y = self.x[i], self.y[i]
        hl, hr = self.hl[i], self.hr[i]
        if prev is None:
            assert nxt is not None
            p3x, p3y = nxt
            p1x, p1y = _F2 * p2x - p3x, _F2 * p2y - p3y
        else:
            p1x, p1y = prev
        if nxt is None:
            p3x, p3y = _F2 * p2x - p1x, _F2 * p2y - p1y
        else:
            p3x, p3y = nxt
        dax, day = p2x - p1x, p2y - p1y
        dbx, dby = p3x - p2x, p3y - p2y
        len_a = dax if dax != _F0 else _F1
        len_b = dbx if dbx != _F0 else _F1
        auto1, auto2 = h1 in (_AUTO, _AUTO_CLAMPED), h2 in (_AUTO, _AUTO_CLAMPED)
        if auto1 or auto2:
            tvx = dbx / len_b + dax / len_a
            tvy = dby / len_b + day / len_a
            length = (_AUTO_LEN if smooth else tvx) * _F2_5614
            if length != _F0:
                left_violate = right_violate = False
                if not smooth:
                    if len_a > _F(5.0) * len_b:
                        len_a = _F(5.0) * len_b
                    if len_b > _F(5.0) * len_a:
                        len_b = _F(5.0) * len_a
                both = prev is not None and nxt is not None
                ydiff1 = p1y - p2y
                ydiff2 = p3y - p2y
                extreme = (ydiff1 <= _F0 and ydiff2 <= _F0) or (ydiff1 >= _F0 and ydiff2 >= _F0)
                if auto1:
                    len_a = len_a / length
                    hl[0], hl[1] = p2x + tvx * -len_a, p2y + tvy * -len_a
                    if h1 == _AUTO_CLAMPED and both:
                        if extreme:
                            hl[1] = p2y
                            self.locked[i] = True
                        elif (p1y > hl[1]) if ydiff1 <= _F0 else (p1y < hl[1]):
                            hl[1] = p1y
                            left_violate = True
                if auto2:
                    len_b = len_b / length
                    hr[0], hr[1] = p2x + tvx * len_b, p2y + tvy * len_b
                    if h2 == _AUTO_CLAMPED and both:
                        if extreme:
                            hr[1] = p2y
                            self.locked[i] = True
                        elif (p3y < hr[1]) if ydiff1 <= _F0 else (p3y > hr[1]):
                            hr[1] = p3y
                            right_violate = True
                if left_violate or right_violate:
                    h1x = hl[0] - p2x
                    h2x = p2x - hr[0]
                    if left_violate:
                        hr[1] = p2y + ((p2y - hl[1]) / h1x) * h2x
                    else:
                        hl[1] = p2y + ((p2y - hr[1]) / h2x) * h1x
        if h1 == _VECTOR:
            hl[0], hl[1] = p2x + dax * -_THIRD, p2y + day * -_THIRD
        if h2 == _VECTOR:
            hr[0], hr[1] = p2x + dbx * _THIRD, p2y + dby * _THIRD
        if _FREE in (h1, h2) or _ALIGNED not in (h1, h2):
            return
        len_a = _len32(p2x - hl[0], p2y - hl[1])
        len_b = _len32(p2x - hr[0], p2y - hr[1])
        if len_a == _F0:
            len_a = _F1
        if len_b == _F0:
            len_b = _F1
        ratio = len_a / len_b
        if h2 == _ALIGNED and len_a > _F_ALIGN_EPS:
            f = _F1 / ratio
            hr[0], hr[1] = p2x + f * (p2x - hl[0]), p2y + f * (p2y - hl[1])
        if h1 == _ALIGNED and len_b > _F_ALIGN_EPS:
            hl[0], hl[1] = p2x + ratio * (p2x - hr[0]), p2y + ratio * (p2y - hr[1])

    # ------------------------------------------------------- continuous acceleration
    def _free_auto(self, i: int) -> bool:
        return self._autoh(i) and not self.locked[i]

    def _smooth_all(self, cyclic: bool) -> None:
        """``BKE_nurb_handle_smooth_fcurve``."""
        total = self.k
        cyclic = cyclic and self._free_auto(0) and self._free_auto(total - 1)
        base = 0
        if cyclic:
            for i in range(1, total - 1):
                if not self._free_auto(i):
                    base = i
                    break
            if base == 0:
                self._smooth(0, total, cyclic)
                return
        start, count = base, 1
        j = start + 1
        for _ in range(1, total):
            if j == total - 1 and cyclic:
                j = 0
            if not self._free_auto(j):
                self._smooth(start, count + 1, cyclic)
                start, count = j, 1
            else:
                count += 1
            j += 1
        if count > 1:
            self._smooth(start, count, cyclic)

    def _solve_end(self, i: int, htype: int, end: bool) -> bool:
        return htype == _VECTOR or (end and htype in (_AUTO, _AUTO_CLAMPED) and not self.locked[i])

    def _output(self, i: int, right: bool, dy: np.float32, endpoint: bool) -> None:
        """``bezier_output_handle``."""
        this, other = (self.hr[i], self.hl[i]) if right else (self.hl[i], self.hr[i])
        t_this = self.tr[i] if right else self.tl[i]
        t_other = self.tl[i] if right else self.tr[i]
        if t_this not in (_AUTO, _AUTO_CLAMPED, _VECTOR):
            return
        px, py = self.x[i], self.y[i]
        this[1] = py + dy
        if t_other == _ALIGNED:
            hlen = _len32(other[0] - px, other[1] - py)
            h2len = _len32(this[0] - px, this[1] - py)
            tx, ty = px - this[0], py - this[1]
            s = hlen / h2len
            other[0], other[1] = px + tx * s, py + ty * s
        elif endpoint and t_other in (_AUTO, _AUTO_CLAMPED, _VECTOR):
            tx, ty = px - this[0], py - this[1]
            other[0], other[1] = px + tx, py + ty

    @staticmethod
    def _adj(hx: np.float32, hy: np.float32, dx: np.float32) -> tuple[np.float32, np.float32]:
        """``bezier_calc_handle_adj``: the fixed handle's height and its correction."""
        fac = dx / (hx + dx / _F3)
        if fac < _F1:
            hx, hy = hx * fac, hy * fac
        return hy, _F1 - _F3 * hx / dx

    def _smooth(self, start: int, count: int, cycle: bool) -> None:
        """``bezier_handle_calc_smooth_fcurve``."""
        total, x, y, tl, tr = self.k, self.x, self.y, self.tl, self.tr
        if count < 2:
            return
        full = start == 0 and count == total and cycle
        first = start
        last = start + count - total if start + count > total else start + count - 1
        solve_first = self._solve_end(first, tr[first], start == 0)
        solve_last = self._solve_end(last, tl[last], start + count == total)
        if count == 2 and not full and solve_first == solve_last:
            return
        nan = _F(np.nan)
        dx, dy = [nan] * count, [nan] * count
        j = start + 1
        for i in range(1, count):
            dx[i] = x[j] - x[j - 1]
            dy[i] = y[j] - y[j - 1]
            if cycle and j == total - 1:
                j = 0
            j += 1
        ell = [_F1] * count
        if full:
            dx[0], dy[0] = dx[count - 1], dy[count - 1]
            ell[0] = ell[count - 1] = dx[1] / dx[0]
        for i in range(1, count - 1):
            ell[i] = dx[i + 1] / dx[i]
        hmax = [_FLT_MAX32] * count
        hmin = [-_FLT_MAX32] * count

        def clamp(i: int, d: np.float32, on: bool) -> None:
            if not on:
                return
            if d > _F0:
                hmax[i] = min(hmax[i], d)
                hmin[i] = _F0
            elif d < _F0:
                hmax[i] = _F0
                hmin[i] = max(hmin[i], d)
            else:
                hmax[i] = hmin[i] = _F0

        clamped_cur = _AUTO_CLAMPED in (tl[first], tr[first])
        j = start + 1
        for i in range(1, count):
            clamped_prev = clamped_cur
            clamped_cur = _AUTO_CLAMPED in (tl[j], tr[j])
            if cycle and j == total - 1:
                j = 0
                clamped_cur = clamped_cur or _AUTO_CLAMPED in (tl[j], tr[j])
            clamp(i - 1, dy[i], clamped_prev)
            clamp(i, dy[i] * ell[i], clamped_cur)
            j += 1
        a, b, c, d = [_F0] * count, [_F0] * count, [_F0] * count, [_F0] * count

        def continuous(i: int) -> None:
            a[i] = ell[i] * ell[i]
            b[i] = _F2 * (ell[i] + _F1)
            c[i] = _F1 / ell[i + 1]
            d[i] = dy[i] * ell[i] * ell[i] + dy[i + 1]

        first_adj = last_adj = _F0
        solve_count = count
        if full:
            solve_count = count - 1
            hmin[0] = max(hmin[0], hmin[count - 1])
            hmax[0] = min(hmax[0], hmax[count - 1])
            solve_first = solve_last = True
            continuous(0)
        else:
            if not solve_first:
                hy, first_adj = self._adj(
                    self.hr[first][0] - x[first], self.hr[first][1] - y[first], dx[1]
                )
                a[0], b[0], c[0], d[0] = _F0, _F1, _F0, hy
            else:
                a[0], b[0], c[0], d[0] = _F0, _F2, _F1 / ell[1], dy[1]
            e = count - 1
            if not solve_last:
                hy, last_adj = self._adj(
                    x[last] - self.hl[last][0], y[last] - self.hl[last][1], dx[e]
                )
                a[e], b[e], c[e], d[e] = _F0, _F1, _F0, hy
            else:
                a[e], b[e], c[e], d[e] = ell[e] * ell[e], _F2 * ell[e], _F0, dy[e] * ell[e] * ell[e]
        for i in range(1, count - 1):
            continuous(i)
        if not full:
            if count > 2 or solve_last:
                b[1] = b[1] + ell[1] * first_adj
            if count > 2 or solve_first:
                b[count - 2] = b[count - 2] + last_adj
        n = solve_count
        h = _solve_with_limits32(a[:n], b[:n], c[:n], d[:n], hmin[:n], hmax[:n])
        if h is None:
            return
        if full:
            h = [*h, h[0]]
        j = start + 1
        for i in range(1, count - 1):
            end = j == total - 1
            self._output(j, False, -h[i] / ell[i], end)
            if end:
                j = 0
            self._output(j, True, h[i], end)
            j += 1
        if solve_first:
            self._output(first, True, h[0], start == 0)
        if solve_last:
            self._output(last, False, -h[count - 1] / ell[count - 1], start + count == total)


_SMALL32 = _F(-1.0e-10)
_ONE_PLUS32 = _F(1.000001)
_FLT_EPSILON32 = _F(np.finfo(np.float32).eps)
_PI32 = _F(math.pi)
_HALF_PI32 = _F(math.pi / 2.0)
_POW_MIN32 = _F(0.0009765625)
_POW_SCALE32 = _F1 / (_F1 - _F(0.0009765625))
_CYCLE_MODES = ("cycle", "cycle_offset", "mirror")


def _sqrt3d(d: NDArray[np.float64]) -> NDArray[np.float64]:
    """Blender's ``sqrt3d``: the real cube root as exp(log(|d|) / 3), in double."""
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.exp(np.log(np.abs(d)) / 3.0)
    return np.where(d == 0.0, 0.0, np.where(d < 0.0, -r, r))


def _findzero32(
    x: NDArray[np.float32],
    q0: NDArray[np.float32],
    q1: NDArray[np.float32],
    q2: NDArray[np.float32],
    q3: NDArray[np.float32],
) -> tuple[NDArray[np.float32], NDArray[np.bool_]]:
    """Blender's ``findzero``/``solve_cubic``: the first root in [SMALL, 1.000001] and
    whether there is one (flat arrays)."""
    c0 = (q0 - x).astype(np.float64)
    c1 = (_F3 * (q1 - q0)).astype(np.float64)
    c2 = (_F3 * (q0 - _F2 * q1 + q2)).astype(np.float64)
    c3 = (q3 - q0 + _F3 * (q1 - q2)).astype(np.float64)
    n = x.size
    root = np.zeros(n, dtype=np.float32)
    found = np.zeros(n, dtype=bool)

    def take(mask: NDArray[np.bool_], cand: NDArray[np.float64]) -> None:
        o = cand.astype(np.float32)
        ok = mask & ~found & (o >= _SMALL32) & (o <= _ONE_PLUS32)
        root[ok] = o[ok]
        found[ok] = True

    with np.errstate(all="ignore"):
        cub = c3 != 0.0
        a = c2 / c3
        b = c1 / c3
        c = c0 / c3
        a = a / 3
        p = b / 3 - a * a
        q = (2 * a * a * a - a * b + c) / 2
        d = q * q + p * p * p
        m = cub & (d > 0.0)
        t = np.sqrt(d)
        take(m, _sqrt3d(-q + t) + _sqrt3d(-q - t) - a)
        m = cub & (d == 0.0)
        t = _sqrt3d(-q)
        take(m, 2 * t - a)
        take(m, -t - a)
        m = cub & (d < 0.0)
        phi = np.arccos(-q / np.sqrt(-(p * p * p)))
        t = np.sqrt(-p)
        pc = np.cos(phi / 3)
        qs = np.sqrt(3 - 3 * pc * pc)
        take(m, 2 * t * pc - a)
        take(m, -t * (pc + qs) - a)
        take(m, -t * (pc - qs) - a)
        quad = ~cub & (c2 != 0.0)
        disc = c1 * c1 - 4 * c2 * c0
        sd = np.sqrt(disc)
        m = quad & (disc > 0)
        take(m, (-c1 - sd) / (2 * c2))
        take(m, (-c1 + sd) / (2 * c2))
        take(quad & (disc == 0), -c1 / (2 * c2))
        lin = ~cub & (c2 == 0.0) & (c1 != 0.0)
        take(lin, -c0 / c1)
        const = ~cub & (c2 == 0.0) & (c1 == 0.0) & (c0 == 0.0)
        root[const & ~found] = _F0
        found |= const
    return root, found


def _sinf(v: NDArray[np.float32]) -> NDArray[np.float32]:
    return np.sin(v.astype(np.float64)).astype(np.float32)


def _cosf(v: NDArray[np.float32]) -> NDArray[np.float32]:
    return np.cos(v.astype(np.float64)).astype(np.float32)


def _pow2f(v: NDArray[np.float32]) -> NDArray[np.float32]:
    return np.exp2(v.astype(np.float64)).astype(np.float32)


def _asinf(v: NDArray[np.float32]) -> NDArray[np.float32]:
    return np.arcsin(v.astype(np.float64)).astype(np.float32)


def _sqrtf(v: NDArray[np.float32]) -> NDArray[np.float32]:
    return np.sqrt(v)


def _chain(start: NDArray[np.float32], v: NDArray[np.float32], p: int) -> NDArray[np.float32]:
    """``start * v * v ...`` (p factors v), left to right as C evaluates it."""
    out = start
    for _ in range(p):
        out = out * v
    return out


def _bounce_out32(t: NDArray[np.float32], b: Any, c: Any, d: Any) -> NDArray[np.float32]:
    t = t / d
    k = _F(7.5625)
    t1 = t - _F(1.5) / _F(2.75)
    t2 = t - _F(2.25) / _F(2.75)
    t3 = t - _F(2.625) / _F(2.75)
    return np.where(
        t < _F1 / _F(2.75),
        c * (k * t * t) + b,
        np.where(
            t < _F2 / _F(2.75),
            c * ((k * t1) * t1 + _F(0.75)) + b,
            np.where(
                t < _F(2.5) / _F(2.75),
                c * ((k * t2) * t2 + _F(0.9375)) + b,
                c * ((k * t3) * t3 + _F(0.984375)) + b,
            ),
        ),
    )


def _bounce_in32(t: NDArray[np.float32], b: Any, c: Any, d: Any) -> NDArray[np.float32]:
    return c - _bounce_out32(d - t, _F0, c, d) + b


def _elastic32(
    mode: str,
    time: NDArray[np.float32],
    begin: NDArray[np.float32],
    change: NDArray[np.float32],
    duration: NDArray[np.float32],
    amplitude: NDArray[np.float32],
    period: NDArray[np.float32],
) -> NDArray[np.float32]:
    """BLI_easing_elastic_ease_* with Blender's blend near the crossing (USE_ELASTIC_BLEND)."""
    two_pi = _F2 * _PI32
    if mode == "in_out":
        t = time / (duration / _F2)
        at_end = t == _F2
        period = np.where(period == _F0, duration * (_F(0.3) * _F(1.5)), period)
    else:
        t = time / duration
        at_end = t == _F1
        period = np.where(period == _F0, duration * _F(0.3), period)
    t = -t if mode == "out" else t - _F1
    small = (amplitude == _F0) | (amplitude < np.abs(change))
    with np.errstate(all="ignore"):
        s_small = period / _F(4.0)
        s_big = period / (_F2 * _PI32) * _asinf(change / amplitude)
        s = np.where(small, s_small, s_big)
        # elastic_blend (only where the amplitude is small)
        f = np.where(amplitude != _F0, _F1 * (amplitude / np.abs(change)), _F0)
        ts = np.abs(s_small)
        near = np.abs(t * duration) < ts
        ell = np.abs(t * duration) / ts
        f = np.where(near, (f * ell) + (_F1 - ell), f)
        f = np.where(small & (change != _F0), f, _F1)
        amp = np.where(small, change, amplitude)
        wave = amp * _pow2f(_F(10.0) * t) * _sinf((t * duration - s) * two_pi / period)
        if mode == "in":
            out = (-f * wave) + begin
        elif mode == "out":
            out = (f * wave) + change + begin
        else:
            lower = t < _F0
            t2 = -t
            wave2 = amp * _pow2f(_F(10.0) * t2) * _sinf((t2 * duration - s) * two_pi / period)
            out = np.where(
                lower, (f * _F(-0.5)) * wave + begin, (f * _F(0.5)) * wave2 + change + begin
            )
    out = np.where(at_end, begin + change, out)
    return np.where(time == _F0, begin, out)


def _easing32(
    kind: str,
    mode: str,
    t: NDArray[np.float32],
    b: NDArray[np.float32],
    c: NDArray[np.float32],
    d: NDArray[np.float32],
    back: NDArray[np.float32],
    amplitude: NDArray[np.float32],
    period: NDArray[np.float32],
) -> NDArray[np.float32]:
    """Blender's BLI_easing functions in single precision ((n, D) arrays).

    sinf, cosf, powf (of 2) and asinf are taken as correctly rounded: computed in double
    and rounded once.
    """
    half = _F2
    if kind == "elastic":
        return _elastic32(mode, t, b, c, d, amplitude, period)
    if kind == "bounce":
        if mode == "in":
            return _bounce_in32(t, b, c, d)
        if mode == "out":
            return _bounce_out32(t, b, c, d)
        return np.where(
            t < d / half,
            _bounce_in32(t * _F2, _F0, c, d) * _F(0.5) + b,
            _bounce_out32(t * _F2 - d, _F0, c, d) * _F(0.5) + c * _F(0.5) + b,
        )
    if kind == "sine":
        if mode == "in":
            return -c * _cosf(t / d * _HALF_PI32) + c + b
        if mode == "out":
            return c * _sinf(t / d * _HALF_PI32) + b
        return -c / half * (_cosf(_PI32 * t / d) - _F1) + b
    if kind == "back":
        o = back
        if mode == "in":
            s = t / d
            return c * s * s * ((o + _F1) * s - o) + b
        if mode == "out":
            s = t / d - _F1
            return c * (s * s * ((o + _F1) * s + o) + _F1) + b
        o = o * _F(1.525)
        s = t / (d / half)
        s2 = s - _F2
        return np.where(
            s < _F1,
            c / half * (s * s * ((o + _F1) * s - o)) + b,
            c / half * (s2 * s2 * ((o + _F1) * s2 + o) + _F2) + b,
        )
    if kind == "circ":
        with np.errstate(invalid="ignore"):
            if mode == "in":
                s = t / d
                return -c * (_sqrtf(_F1 - s * s) - _F1) + b
            if mode == "out":
                s = t / d - _F1
                return c * _sqrtf(_F1 - s * s) + b
            s = t / (d / half)
            s2 = s - _F2
            return np.where(
                s < _F1,
                -c / half * (_sqrtf(_F1 - s * s) - _F1) + b,
                c / half * (_sqrtf(_F1 - s2 * s2) + _F1) + b,
            )
    if kind == "expo":

        def expo_in(t: Any, b: Any, c: Any, d: Any) -> Any:
            v = c * (_pow2f(_F(10.0) * (t / d - _F1)) - _POW_MIN32) * _POW_SCALE32 + b
            return np.where(t == _F0, b, v)

        def expo_out(t: Any, b: Any, c: Any, d: Any) -> Any:
            v = c * (_F1 - (_pow2f(_F(-10.0) * t / d) - _POW_MIN32) * _POW_SCALE32) + b
            return np.where(t == _F0, b, v)

        if mode == "in":
            return expo_in(t, b, c, d)
        if mode == "out":
            return expo_out(t, b, c, d)
        dh = d / _F2
        ch = c / _F2
        return np.where(t <= dh, expo_in(t, b, ch, dh), expo_out(t - dh, b + ch, ch, dh))
    # quad, cubic, quart, quint: powers 2 to 5
    p = ("quad", "cubic", "quart", "quint").index(kind) + 2
    if mode == "in":
        return _chain(c, t / d, p) + b
    if kind == "quad":
        if mode == "out":
            s = t / d
            return -c * s * (s - _F2) + b
        s = t / (d / half)
        s1 = s - _F1
        return np.where(
            s < _F1, _chain(c / half, s, 2) + b, -c / half * (s1 * (s1 - _F2) - _F1) + b
        )
    odd = p % 2 == 1
    if mode == "out":
        s = t / d - _F1
        if odd:
            return c * (_chain(s, s, p - 1) + _F1) + b
        return -c * (_chain(s, s, p - 1) - _F1) + b
    s = t / (d / half)
    s2 = s - _F2
    inner = _chain(c / half, s, p) + b
    if odd:
        outer = c / half * (_chain(s2, s2, p - 1) + _F2) + b
    else:
        outer = -c / half * (_chain(s2, s2, p - 1) - _F2) + b
    return np.where(s < _F1, inner, outer)


def _bezier32(
    e: NDArray[np.float32],
    v1: tuple[NDArray[np.float32], NDArray[np.float32]],
    v2: tuple[NDArray[np.float32], NDArray[np.float32]],
    v3: tuple[NDArray[np.float32], NDArray[np.float32]],
    v4: tuple[NDArray[np.float32], NDArray[np.float32]],
) -> NDArray[np.float32]:
    """The Bézier branch of ``fcurve_eval_keyframes_interpolate`` (flat arrays)."""
    (x1, y1), (x2, y2), (x3, y3), (x4, y4) = v1, v2, v3, v4
    flat = (
        (np.abs(y1 - y4) < _FLT_EPSILON32)
        & (np.abs(y2 - y3) < _FLT_EPSILON32)
        & (np.abs(y3 - y4) < _FLT_EPSILON32)
    )
    # BKE_fcurve_correct_bezpart
    h1x, h1y = x1 - x2, y1 - y2
    h2x, h2y = x4 - x3, y4 - y3
    length = x4 - x1
    len1, len2 = np.abs(h1x), np.abs(h2x)
    with np.errstate(all="ignore"):
        some = (len1 + len2) != _F0
        m = some & (len1 > length)
        fac = length / len1
        x2 = np.where(m, x1 - fac * h1x, x2)
        y2 = np.where(m, y1 - fac * h1y, y2)
        m = some & (len2 > length)
        fac = length / len2
        x3 = np.where(m, x4 - fac * h2x, x3)
        y3 = np.where(m, y4 - fac * h2y, y3)
    u, found = _findzero32(e, x1, x2, x3, x4)
    # berekeny
    c0 = y1
    c1 = _F3 * (y2 - y1)
    c2 = _F3 * (y1 - _F2 * y2 + y3)
    c3 = y4 - y1 + _F3 * (y2 - y3)
    with np.errstate(all="ignore"):
        y = c0 + u * c1 + u * u * c2 + u * u * u * c3
    y = np.where(found, y, _F0)
    return np.where(flat, y1, y)


class FCurve(Curve):
    """A Blender F-curve (see the module docstring); :func:`fcurve` builds one.

    ``c(t)`` evaluates at times of any shape and ``c.derivative(t, order)`` gives the
    first or second time derivative (orders 0 to 2: the parametric Bézier form, analytic
    easing), in value units per time unit**order. A Bézier handle of zero time length
    makes the slope infinite at its key.

    Attributes:
        keys: the keys as given (mappings turned into :class:`Key`).
        handle_left, handle_right: the handle points after Blender's recalculation,
            (K, 2) of (time, value), or (K, D, 2) for a vector curve.
        smoothing: "none" or "cont_accel".
        precision: "blender" (Blender's single-precision arithmetic) or "float64".
        key_snap: times closer than this to a key evaluate to the key's value.
    """

    def __init__(
        self,
        keys: Sequence[Key | Mapping[str, object]],
        extrapolation: Extrapolation = "constant",
        smoothing: str = DEFAULT_SMOOTHING,
        key_snap: float = KEY_SNAP,
        precision: str = "blender",
    ) -> None:
        if isinstance(keys, (str, bytes, Mapping)) or not isinstance(keys, Sequence):
            raise CurveError(
                f"keys: expected a sequence of Key (or mappings), found {type(keys).__name__}"
            )
        if len(keys) == 0:
            raise CurveError("keys: an F-curve needs at least 1 key, found 0")
        smoothing = _choice("smoothing", smoothing, SMOOTHINGS)
        precision = _choice("precision", precision, PRECISIONS)
        snap = _number("key_snap", key_snap, 0.0)
        parsed = tuple(_as_key(i, key) for i, key in enumerate(keys))
        k = len(parsed)
        times = np.empty(k)
        first_value = np.asarray(parsed[0].value)
        scalar = first_value.ndim == 0
        d = 1 if scalar else (first_value.shape[0] if first_value.ndim == 1 else -1)
        if d < 1:
            raise CurveError(
                f"keys[0].value: expected a number or a 1-D sequence of numbers, "
                f"found shape {first_value.shape}"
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
            times[i] = _number(f"{at}.time", key.time)
            values[i] = _key_value(at, key.value, scalar, d)
            name = _choice(f"{at}.interpolation", key.interpolation, INTERPOLATIONS)
            ease_mode = _choice(f"{at}.easing", key.easing, EASINGS)
            ipo[i] = INTERPOLATIONS.index(name)
            if name in KINDS:
                resolved = AUTO_MODES[name] if ease_mode == "auto" else ease_mode
                mode[i] = _MODES.index(resolved)
            back[i] = _number(f"{at}.back", key.back)
            amp[i] = _number(f"{at}.amplitude", key.amplitude, 0.0)
            per[i] = _number(f"{at}.period", key.period)
            tl[i] = _handle_types(f"{at}.handle_left_type", key.handle_left_type, d)
            tr[i] = _handle_types(f"{at}.handle_right_type", key.handle_right_type, d)
            for side, given, types, store, dt in (
                ("handle_left", key.handle_left, tl[i], hl, -1.0),
                ("handle_right", key.handle_right, tr[i], hr, 1.0),
            ):
                if given is None:
                    user = types <= _ALIGNED
                    if user.any():
                        kind = HANDLE_TYPES[int(types[np.argmax(user)])]
                        _handle_point(f"{at}.{side}", None, d, scalar, True, kind)
                    store[i, :, 0] = times[i] + dt  # where Blender puts a new key's handles
                    store[i, :, 1] = values[i]
                else:
                    store[i] = _handle_point(f"{at}.{side}", given, d, scalar, False, "")
        steps = np.diff(times)
        bad = np.flatnonzero(~(steps > 0.0))
        if bad.size:
            i = int(bad[0]) + 1
            what = "repeated" if times[i] == times[i - 1] else "out of order"
            raise CurveError(
                f"keys[{i}].time = {times[i]:g} is {what}: key times must be strictly "
                f"increasing, expected a value greater than keys[{i - 1}].time = "
                f"{times[i - 1]:g}"
            )
        times.setflags(write=False)
        super().__init__(times, values, scalar, extrapolation)
        self._key_list = parsed
        self.smoothing = smoothing
        self.precision = precision
        self.key_snap = snap
        before, after = self._extrapolation
        cyclic = before in _CYCLIC and after in _CYCLIC
        extend_constant = "linear" not in (before, after)
        if k == 1:  # a cycle of one key does nothing: Blender's extrapolation takes over
            extend = "constant" if extend_constant else "linear"
            self._extrapolation = tuple(  # type: ignore[assignment]
                m if m in ("constant", "linear") else extend for m in (before, after)
            )
        for j in range(d):
            if precision == "blender":
                calc32 = _Handles32(times, values[:, j], hl[:, j], hr[:, j], tl[:, j], tr[:, j])
                calc32.recalc(cyclic, extend_constant, smoothing == "cont_accel")
                calc32.store(hl[:, j], hr[:, j])
            else:
                calc = _Handles(times, values[:, j], hl[:, j], hr[:, j], tl[:, j], tr[:, j])
                calc.recalc(cyclic, extend_constant, smoothing == "cont_accel")
        self._hl, self._hr = hl, hr
        self._ipo, self._mode = ipo, mode
        self._back, self._amp, self._per = back, amp, per
        self._prepare()
        if precision == "blender":
            self._prepare_blender()

    # ------------------------------------------------------------------ preparation
    def _prepare(self) -> None:
        t, v, hl, hr = self._times, self._keys, self._hl, self._hr
        k = t.size
        self._times32 = t.astype(np.float32)
        self._tmax = float(np.abs(t).max())
        self._snap32 = np.float32(self.key_snap)
        # end slopes for linear extrapolation (Blender's rule)
        self._slopes = (self._end_slope(0, hl[0], 1), self._end_slope(k - 1, hr[-1], -1))
        if k < 2:
            return
        dur = np.diff(t)
        self._dur = dur
        self._change = np.diff(v, axis=0)  # (K-1, D)
        code = np.where(
            self._ipo[:-1] <= _BEZIER,
            self._ipo[:-1],
            3 + 3 * (self._ipo[:-1] - 3) + self._mode[:-1],
        )
        self._code = code
        self._codes = np.unique(code)
        # Bezier segments: the four points, handles shortened to the segment (as Blender)
        x1, x4 = t[:-1, None], t[1:, None]
        y1, y4 = v[:-1], v[1:]
        x2, y2 = hr[:-1, :, 0].copy(), hr[:-1, :, 1].copy()
        x3, y3 = hl[1:, :, 0].copy(), hl[1:, :, 1].copy()
        length = x4 - x1
        len1 = np.abs(x1 - x2)
        len2 = np.abs(x4 - x3)
        with np.errstate(divide="ignore", invalid="ignore"):
            m = len1 > length
            fac = np.where(m, length / np.where(m, len1, 1.0), 1.0)
            x2, y2 = x1 - fac * (x1 - x2), y1 - fac * (y1 - y2)
            m = len2 > length
            fac = np.where(m, length / np.where(m, len2, 1.0), 1.0)
            x3, y3 = x4 - fac * (x4 - x3), y4 - fac * (y4 - y3)
        p1 = (x2 - x1) / length
        p2 = (x3 - x1) / length
        # per segment and component: x(u) = L (a1 u + a2 u^2 + a3 u^3), y(u) = sum c_i u^i
        a2 = 3.0 * (p2 - 2.0 * p1)
        a3 = 1.0 + 3.0 * (p1 - p2)
        self._coef = np.stack(
            [
                3.0 * p1,
                a2,
                a3,
                y1,
                3.0 * (y2 - y1),
                3.0 * (y1 - 2.0 * y2 + y3),
                y4 - y1 + 3.0 * (y2 - y3),
            ]
        )  # (7, K-1, D)
        # handles at a third of the segment (auto handles with continuous acceleration,
        # vector handles) make the time nearly linear in u: one Newton step from u = s
        self._x_linear = (np.abs(a2) <= 1e-9) & (np.abs(a3) <= 1e-9)
        # where it is not: a table of u at evenly spaced s, to start Newton close
        curved = np.flatnonzero(~self._x_linear.ravel())
        self._row_table = np.full(self._x_linear.size, -1, dtype=np.intp)
        self._row_table[curved] = np.arange(curved.size)
        grid = np.linspace(0.0, 1.0, _TABLE + 1)
        rows = curved.size
        c1, c2, c3 = (self._coef[i].ravel()[curved] for i in range(3))
        self._u_table = _solve_bezier_param(
            np.tile(grid, rows),
            np.repeat(c1, _TABLE + 1),
            np.repeat(c2, _TABLE + 1),
            np.repeat(c3, _TABLE + 1),
        ).reshape(rows, _TABLE + 1)

    def _end_slope(self, i: int, handle: FloatArray, toward: int) -> FloatArray:
        """Blender's linear extrapolation slope (D,) at end key ``i``."""
        t, v = self._times, self._keys
        name = INTERPOLATIONS[int(self._ipo[i])]
        if name == "constant":
            return np.zeros(self.dim)
        if name == "linear":
            if t.size == 1:
                return np.zeros(self.dim)
            n = i + toward
            return (v[n] - v[i]) / (t[n] - t[i])
        dt = t[i] - handle[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(dt == 0.0, 0.0, (v[i] - handle[:, 1]) / np.where(dt == 0, 1, dt))

    def _end_slopes(self) -> tuple[FloatArray, FloatArray]:
        return self._slopes

    def _sample(self, t: FloatArray, order: int) -> FloatArray:
        if order == 0 and self.precision == "blender":
            return self._sample_blender(t)
        if self._times.size > 1 or order == 0:
            return super()._sample(t, order)
        # one key: the base class holds every derivative at 0; the handles may slope
        out = np.zeros((t.size, self.dim))
        if order == 1:
            before, after = self._extrapolation
            t0 = self._times[0]
            if before == "linear":
                out[t < t0] = self._slopes[0]
            if after == "linear":
                out[t > t0] = self._slopes[1]
        return out

    # ------------------------------------------------------------ Blender's precision
    def _prepare_blender(self) -> None:
        self._x32 = self._times.astype(np.float32)
        self._v32 = self._keys.astype(np.float32)
        self._hl32 = self._hl.astype(np.float32)
        self._hr32 = self._hr.astype(np.float32)
        self._back32 = self._back.astype(np.float32)
        self._amp32 = self._amp.astype(np.float32)
        self._per32 = self._per.astype(np.float32)

    def _sample_blender(self, t: FloatArray) -> FloatArray:
        """Values at flat times ``t`` (N,) computed as Blender computes them: (N, D)."""
        x, v = self._x32, self._v32
        k, dim = x.size, self.dim
        e = t.astype(np.float32)
        given = e.copy()
        yofs = np.zeros((e.size, dim), dtype=np.float32)
        before, after = self._extrapolation
        t0, t1 = x[0], x[-1]
        cycdx = t1 - t0
        for side, mode in ((-1, before), (1, after)):  # fcm_cycles_time
            if mode not in _CYCLE_MODES or k < 2 or cycdx == _F0:
                continue
            mask = given < t0 if side < 0 else given > t1
            if not mask.any():
                continue
            rel = given[mask] - (t0 if side < 0 else t1)
            cycle = _F(side) * rel / cycdx
            cyct = np.fmod(rel, cycdx)
            if mode == "cycle_offset":
                q = rel / cycdx
                count = np.floor(q) if side < 0 else np.ceil(q)
                yofs[mask] = count[:, None] * (v[-1] - v[0])[None, :]
            edge = t1 if side == 1 else t0
            if mode == "mirror":
                odd = np.trunc(cycle).astype(np.int64) % 2 != 0
                odd1 = np.trunc(cycle + _F1).astype(np.int64) % 2 != 0
                at_edge = np.where(odd, t0 if side == 1 else t1, edge)
                played = np.where(odd1, (t0 if side < 0 else t1) - cyct, t0 + cyct)
            else:
                at_edge = np.full(rel.shape, edge)
                played = t0 + cyct
            new = np.where(cyct == _F0, at_edge, played).astype(np.float32)
            e[mask] = np.where(new < t0, new + cycdx, new)
        out = np.empty((e.size, dim), dtype=np.float32)
        extend_linear = "linear" in (before, after)
        lo = e <= t0
        hi = ~lo & (e >= t1)
        mid = ~(lo | hi)
        for mask, end, toward, handle in (
            (lo, 0, 1, self._hl32[0]),
            (hi, k - 1, k - 2, self._hr32[-1]),
        ):
            if mask.any():
                out[mask] = self._extrapolate32(e[mask], end, toward, handle, extend_linear)
        if mid.any():
            out[mid] = self._interpolate32(e[mid])
        return (out + yofs).astype(np.float64)

    def _extrapolate32(
        self,
        e: NDArray[np.float32],
        end: int,
        toward: int,
        handle: NDArray[np.float32],
        extend_linear: bool,
    ) -> NDArray[np.float32]:
        """``fcurve_eval_keyframes_extrapolate``: (n, D)."""
        x, v = self._x32, self._v32
        name = INTERPOLATIONS[int(self._ipo[end])]
        ve = v[end]
        flat = np.broadcast_to(ve, (e.size, ve.size))
        if name == "constant" or not extend_linear:
            return flat
        dx = (x[end] - e)[:, None]
        if name == "linear":
            if x.size == 1:
                return flat
            fac = x[toward] - x[end]
            if fac == _F0:
                return flat
            slope = (v[toward] - ve) / fac
            return ve - slope * dx
        fac = x[end] - handle[:, 0]
        flat_handle = fac == _F0  # a handle on the key's own time: Blender holds the value
        slope = (ve - handle[:, 1]) / np.where(flat_handle, np.float32(1.0), fac)
        return np.where(flat_handle, ve, ve - np.where(flat_handle, _F0, slope) * dx)

    def _interpolate32(self, e: NDArray[np.float32]) -> NDArray[np.float32]:
        """``fcurve_eval_keyframes_interpolate`` at times strictly inside: (n, D)."""
        x, v = self._x32, self._v32
        n, dim = e.size, self.dim
        nxt = np.clip(np.searchsorted(x, e, side="right"), 1, x.size - 1)
        seg = nxt - 1
        out = np.empty((n, dim), dtype=np.float32)
        begin, end_value = v[seg], v[nxt]
        change = end_value - begin
        duration = (x[nxt] - x[seg])[:, None]
        time = (e - x[seg])[:, None]
        code = self._code[seg]
        for c in np.unique(code).tolist():
            idx = np.flatnonzero(code == c)
            if c == _CONSTANT:
                out[idx] = begin[idx]
            elif c == _LINEAR:
                out[idx] = change[idx] * time[idx] / duration[idx] + begin[idx]
            elif c == _BEZIER:
                s, q = seg[idx], nxt[idx]
                shape = (idx.size, dim)
                xs = np.broadcast_to(x[s][:, None], shape).ravel()
                xq = np.broadcast_to(x[q][:, None], shape).ravel()
                ee = np.broadcast_to(e[idx][:, None], shape).ravel()
                y = _bezier32(
                    ee,
                    (xs, v[s].ravel()),
                    (self._hr32[s, :, 0].ravel(), self._hr32[s, :, 1].ravel()),
                    (self._hl32[q, :, 0].ravel(), self._hl32[q, :, 1].ravel()),
                    (xq, v[q].ravel()),
                )
                out[idx] = y.reshape(shape)
            else:
                kind = KINDS[(c - 3) // 3]
                mode = _MODES[(c - 3) % 3]
                s = seg[idx]
                shape = (idx.size, dim)

                back, amp, per = (
                    np.broadcast_to(p[s][:, None], shape)
                    for p in (self._back32, self._amp32, self._per32)
                )
                out[idx] = _easing32(
                    kind,
                    mode,
                    np.broadcast_to(time[idx], shape),
                    begin[idx],
                    change[idx],
                    np.broadcast_to(duration[idx], shape),
                    back,
                    amp,
                    per,
                )
        # the key snap of the binary search (threshold 0.0001 frames), and the next key
        d0 = np.abs(e - x[seg])
        d1 = np.abs(x[nxt] - e)
        at1 = ((d1 <= self._snap32) & (d1 < d0)) | (d1 < _F(1e-8))
        at0 = (d0 <= self._snap32) & ~at1
        out[at0] = v[seg[at0]]
        out[at1] = v[nxt[at1]]
        return out

    # ------------------------------------------------------------------- accessors
    @property
    def keys(self) -> tuple[Key, ...]:
        """The keys as given (mappings turned into :class:`Key`)."""
        return self._key_list

    @property
    def handle_left(self) -> FloatArray:
        """Left handle points after recalculation: (K, 2) or (K, D, 2) of (time, value)."""
        return self._hl[:, 0].copy() if self._scalar else self._hl.copy()

    @property
    def handle_right(self) -> FloatArray:
        """Right handle points after recalculation: (K, 2) or (K, D, 2) of (time, value)."""
        return self._hr[:, 0].copy() if self._scalar else self._hr.copy()

    # ------------------------------------------------------------------ evaluation
    def _eval(self, u: FloatArray, order: int) -> FloatArray:
        if order > 2:
            raise CurveError(f"order: an FCurve has derivatives of order 0, 1 and 2; found {order}")
        n, dim = u.size, self.dim
        t = self._times
        if t.size == 1:
            if order:
                return np.zeros((n, dim))
            return np.repeat(self._keys[:1], n, axis=0)
        seg = np.searchsorted(t, u, side="right") - 1
        np.clip(seg, 0, t.size - 2, out=seg)
        du = u - t[seg]
        dur = self._dur[seg]
        x = du / dur
        codes = self._codes
        if codes.size == 1:
            out = self._segments(int(codes[0]), seg, x, order)
        else:
            out = np.empty((n, dim))
            sample_code = self._code[seg]
            for code in codes:
                idx = np.flatnonzero(sample_code == code)
                if idx.size:
                    out[idx] = self._segments(int(code), seg[idx], x[idx], order)
        if order == 0:
            # near a key: Blender's snap (in single precision), and the last key, which
            # Blender evaluates as extrapolation rather than as a segment's end
            margin = (2.0 * self.key_snap + 4.0 * _EPS32 * self._tmax) if self.key_snap else 0.0
            near = np.flatnonzero(np.minimum(du, dur - du) <= margin)
            if near.size:
                self._snap(out, u[near], seg[near], near)
        return out

    def _snap(
        self, out: FloatArray, u: FloatArray, seg: NDArray[np.intp], idx: NDArray[np.intp]
    ) -> None:
        last = u >= self._times[-1]
        out[idx[last]] = self._keys[-1]
        if self.key_snap <= 0.0:
            return
        u32 = u.astype(np.float32)
        d0 = np.abs(u32 - self._times32[seg])
        d1 = np.abs(u32 - self._times32[seg + 1])
        at1 = (d1 <= self._snap32) & (d1 < d0)
        at0 = (d0 <= self._snap32) & ~at1
        out[idx[at0]] = self._keys[seg[at0]]
        out[idx[at1]] = self._keys[seg[at1] + 1]

    def _segments(self, code: int, seg: NDArray[np.intp], x: FloatArray, order: int) -> FloatArray:
        """Values or derivatives (n, D) at normalized times ``x`` of segments ``seg``."""
        if code == _BEZIER:
            return self._bezier(seg, x, order)
        v0 = self._keys[seg]
        if code == _CONSTANT:
            return v0 if order == 0 else np.zeros_like(v0)
        change = self._change[seg]
        dur = self._dur[seg][:, None]
        if code == _LINEAR:
            if order == 0:
                return v0 + change * x[:, None]
            return change / dur if order == 1 else np.zeros_like(v0)
        kind = KINDS[(code - 3) // 3]
        mode = _MODES[(code - 3) % 3]
        scale = dur**order
        if kind == "elastic":
            y = _elastic(
                x[:, None],
                mode,
                order,
                change,
                dur,
                self._amp[seg][:, None],
                self._per[seg][:, None],
            )
            y = y / scale
        else:
            back = self._back[seg]
            shape = np.asarray(_shape(kind, mode, x, order, back), dtype=np.float64)
            with np.errstate(invalid="ignore"):  # circ is vertical at one end
                y = np.where(change == 0.0, 0.0, change * (shape[:, None] / scale))
        return v0 + y if order == 0 else y

    def _bezier(self, seg: NDArray[np.intp], x: FloatArray, order: int) -> FloatArray:
        a1, a2, a3, c0, c1, c2, c3 = np.take(self._coef, seg, axis=1)  # each (n, D)
        s = np.broadcast_to(np.clip(x, 0.0, 1.0)[:, None], a1.shape)
        with np.errstate(divide="ignore", invalid="ignore"):  # one Newton step from u = s
            u = s - (((a3 * s + a2) * s + a1) * s - s) / ((3.0 * a3 * s + 2.0 * a2) * s + a1)
        curved = np.zeros(0, dtype=np.intp)
        if self._u_table.size:
            rows = self._row_table[seg[:, None] * self.dim + np.arange(self.dim)].ravel()
            curved = np.flatnonzero(rows >= 0)
        if curved.size:
            u = u.copy()
            flat = u.reshape(-1)
            flat[curved] = _solve_bezier_param(
                s.ravel()[curved],
                a1.ravel()[curved],
                a2.ravel()[curved],
                a3.ravel()[curved],
                self._u_table[rows[curved]],
            )
        if order == 0:
            return ((c3 * u + c2) * u + c1) * u + c0
        dur = self._dur[seg][:, None]
        xp = ((3.0 * a3 * u + 2.0 * a2) * u + a1) * dur
        yp = (3.0 * c3 * u + 2.0 * c2) * u + c1
        with np.errstate(divide="ignore", invalid="ignore"):
            if order == 1:
                return yp / xp
            xpp = (6.0 * a3 * u + 2.0 * a2) * dur
            ypp = 6.0 * c3 * u + 2.0 * c2
            return (ypp * xp - yp * xpp) / (xp * xp * xp)


def fcurve(
    keys: Sequence[Key | Mapping[str, object]],
    extrapolation: Extrapolation = "constant",
    smoothing: str = DEFAULT_SMOOTHING,
    key_snap: float = KEY_SNAP,
    precision: str = "blender",
) -> FCurve:
    """A Blender F-curve through ``keys``: see the module docstring.

    Args:
        keys: :class:`Key` records (or mappings of their fields), times strictly increasing.
        extrapolation: "constant", "linear", "cycle", "cycle_offset", "mirror", or a
            (before, after) pair of them.
        smoothing: auto-handle smoothing, "cont_accel" (Blender's default for new curves)
            or "none".
        key_snap: times within this distance of a key evaluate to the key's value
            (Blender's 1e-4); 0 evaluates the exact curve there.
        precision: "blender" (default): Blender's float32 arithmetic, reproducing its
            numbers; "float64": the exact curve in double precision. See the module
            docstring.

    Returns:
        An :class:`FCurve`; ``c(t)`` has shape ``t.shape`` (scalar keys) or
        ``t.shape + (D,)``.

    Raises:
        CurveError: naming the key and field, for unknown names, missing handle points,
            non-finite numbers, or times that do not increase.
    """
    return FCurve(
        keys,
        extrapolation=extrapolation,
        smoothing=smoothing,
        key_snap=key_snap,
        precision=precision,
    )
