"""The :class:`FCurve` class and its :func:`fcurve` constructor (see the package docstring)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from operator import attrgetter
from typing import TypeAlias

import numpy as np
from numpy.typing import NDArray

from animkit.curves.base import Curve, Extrapolation
from animkit.curves.fcurve._bezier import BezierSegments
from animkit.curves.fcurve._blender_eval import BlenderEvaluator
from animkit.curves.fcurve._blender_handles import BlenderHandles
from animkit.curves.fcurve._handles import Handles
from animkit.curves.fcurve._keys import (
    BEZIER,
    CONSTANT,
    DEFAULT_SMOOTHING,
    INTERPOLATIONS,
    KEY_SNAP,
    LINEAR,
    MODES,
    PRECISIONS,
    SMOOTHINGS,
    Key,
    check_choice,
    check_key_list,
    check_number,
    parse_keys,
)
from animkit.easing import EASINGS, elastic_offset, unit_shape
from animkit.errors import CurveError

__all__ = ["FCurve", "fcurve"]

FloatArray: TypeAlias = NDArray[np.float64]

_EPS32 = float(np.finfo(np.float32).eps)
_CYCLIC = ("cycle", "cycle_offset")


class FCurve(Curve):
    """A Blender F-curve (see the package docstring); :func:`fcurve` builds one.

    ``c(t)`` evaluates at times of any shape and ``c.derivative(t, order)`` gives the
    first or second time derivative (orders 0 to 2: the parametric Bézier form, analytic
    easing), in value units per time unit**order. A Bézier handle of zero time length
    makes the slope infinite at its key.

    Attributes (read-only, fixed when the curve is built):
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
        *,
        precision: str = "blender",
        smoothing: str = DEFAULT_SMOOTHING,
        key_snap: float = KEY_SNAP,
    ) -> None:
        check_key_list(keys)
        smoothing = check_choice("smoothing", smoothing, SMOOTHINGS)
        precision = check_choice("precision", precision, PRECISIONS)
        snap = check_number("key_snap", key_snap, 0.0)
        table = parse_keys(keys)
        times, values = table.times, table.values
        super().__init__(times, values, table.scalar, extrapolation)
        self._key_list = table.keys
        self._smoothing = smoothing
        self._precision = precision
        self._key_snap = snap
        before, after = self._extrapolation
        cyclic = before in _CYCLIC and after in _CYCLIC
        extend_constant = "linear" not in (before, after)
        if times.size == 1:  # a cycle of one key does nothing: Blender's extrapolation rules
            extend = "constant" if extend_constant else "linear"
            self._extrapolation = tuple(  # type: ignore[assignment]
                m if m in ("constant", "linear") else extend for m in (before, after)
            )
        hl, hr = table.left, table.right
        # key times are C floats in Blender (and its handle gap in both precisions); values
        # too in Blender's precision: what cannot be one is refused
        _check_float32(times, "keys.time")
        if precision == "blender":
            _check_float32(values, "keys.value")
        smooth = smoothing == "cont_accel"
        for j in range(self.dim):
            if precision == "blender":
                calc32 = BlenderHandles(table.column(j))
                calc32.recalc(cyclic, extend_constant, smooth)
                calc32.store()
            else:
                Handles(table.column(j)).recalc(cyclic, extend_constant, smooth)
        self._hl, self._hr = hl, hr
        self._ipo, self._mode = table.ipo, table.mode
        self._back, self._amp, self._per = table.easing
        self._prepare()
        self._blender: BlenderEvaluator | None = None
        if precision == "blender":
            self._blender = BlenderEvaluator(
                times,
                values,
                hl,
                hr,
                self._ipo,
                self._code,
                (self._back, self._amp, self._per),
                self._extrapolation,
                snap,
            )

    # ------------------------------------------------------------------ preparation
    def _prepare(self) -> None:
        t, v, hl, hr = self._times, self._keys, self._hl, self._hr
        k = t.size
        self._times32 = t.astype(np.float32)
        self._tmax = float(np.abs(t).max())
        self._snap32 = np.float32(self._key_snap)
        # end slopes for linear extrapolation (Blender's rule)
        self._slopes = (self._end_slope(0, hl[0], 1), self._end_slope(k - 1, hr[-1], -1))
        self._code = np.zeros(0, dtype=np.int64)
        if k < 2:
            return
        self._dur = np.diff(t)
        self._change = np.diff(v, axis=0)  # (K-1, D)
        # segment codes: constant, linear, bezier, then 3 + 3 * easing kind + easing mode
        ipo = self._ipo[:-1]
        self._code = np.where(ipo <= BEZIER, ipo, 3 + 3 * (ipo - 3) + self._mode[:-1])
        self._codes = np.unique(self._code)
        self._bezier = BezierSegments(t, v, hl, hr)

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
        if order == 0 and self._blender is not None:
            return self._blender.sample(t)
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

    # ------------------------------------------------------------------- accessors
    @property
    def keys(self) -> tuple[Key, ...]:
        """The keys as given (mappings turned into :class:`Key`)."""
        return self._key_list

    smoothing = property(
        attrgetter("_smoothing"), doc='Auto-handle smoothing: "none" or "cont_accel".'
    )
    precision = property(attrgetter("_precision"), doc='Arithmetic: "blender" or "float64".')
    key_snap = property(attrgetter("_key_snap"), doc="Times this close to a key give its value.")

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
            raise CurveError(
                f"order: an FCurve has derivatives of order 0, 1 and 2; found {order}",
                field="order",
                expected="0, 1 or 2",
                found=order,
            )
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
            snap = self._key_snap
            margin = (2.0 * snap + 4.0 * _EPS32 * self._tmax) if snap else 0.0
            near = np.flatnonzero(np.minimum(du, dur - du) <= margin)
            if near.size:
                self._snap(out, u[near], seg[near], near)
        return out

    def _snap(
        self, out: FloatArray, u: FloatArray, seg: NDArray[np.intp], idx: NDArray[np.intp]
    ) -> None:
        last = u >= self._times[-1]
        out[idx[last]] = self._keys[-1]
        if self._key_snap <= 0.0:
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
        if code == BEZIER:
            return self._bezier.evaluate(seg, x, order)
        v0 = self._keys[seg]
        if code == CONSTANT:
            return v0 if order == 0 else np.zeros_like(v0)
        change = self._change[seg]
        dur = self._dur[seg][:, None]
        if code == LINEAR:
            if order == 0:
                return v0 + change * x[:, None]
            return change / dur if order == 1 else np.zeros_like(v0)
        kind = EASINGS[(code - 3) // 3]
        mode = MODES[(code - 3) % 3]
        scale = dur**order
        if kind == "elastic":
            y = elastic_offset(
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
            shape = np.asarray(unit_shape(kind, mode, x, order, back), dtype=np.float64)
            with np.errstate(invalid="ignore"):  # circ is vertical at one end
                y = np.where(change == 0.0, 0.0, change * (shape[:, None] / scale))
        return v0 + y if order == 0 else y


def fcurve(
    keys: Sequence[Key | Mapping[str, object]],
    extrapolation: Extrapolation = "constant",
    smoothing: str = DEFAULT_SMOOTHING,
    key_snap: float = KEY_SNAP,
    precision: str = "blender",
) -> FCurve:
    """A Blender F-curve through ``keys``: see the package docstring.

    Args:
        keys: :class:`Key` records (or mappings of their fields), times strictly increasing.
        extrapolation: "constant", "linear", "cycle", "cycle_offset", "mirror", or a
            (before, after) pair of them.
        smoothing: auto-handle smoothing, "cont_accel" (Blender's default for new curves)
            or "none".
        key_snap: times within this distance of a key evaluate to the key's value
            (Blender's 1e-4); 0 evaluates the exact curve there.
        precision: "blender" (default): Blender's float32 arithmetic, reproducing its
            numbers; "float64": the exact curve in double precision. See the package
            docstring.

    Returns:
        An :class:`FCurve`; ``c(t)`` has shape ``t.shape`` (scalar keys) or
        ``t.shape + (D,)``.

    Raises:
        CurveError: naming the key and field, for unknown names, missing handle points,
            non-finite numbers, or times that do not increase; its ``field``, ``index``,
            ``component``, ``expected`` and ``found`` attributes say the same as data.
    """
    return FCurve(
        keys,
        extrapolation=extrapolation,
        smoothing=smoothing,
        key_snap=key_snap,
        precision=precision,
    )


_FLOAT32_MAX = float(np.finfo(np.float32).max)


def _check_float32(a: NDArray[np.float64], field: str) -> None:
    """Refuse key numbers beyond float32 (Blender's precision), naming the key."""
    big = np.abs(a) > _FLOAT32_MAX
    if big.any():
        where = tuple(np.argwhere(big)[0])
        index, found = int(where[0]), float(a[where])
        raise CurveError(
            f"keys[{index}]: {found:g} does not fit Blender's single precision (at most "
            f"{_FLOAT32_MAX:.4g}); use precision='float64' for such numbers",
            field=field,
            index=index,
            expected=f"|x| <= {_FLOAT32_MAX:.4g}",
            found=found,
        )
