"""The :class:`Curve` base class: evaluation, derivatives and extrapolation.

A curve maps time ``t`` (seconds) to values. Subclasses only say how to evaluate inside
the key range, through :meth:`Curve._eval`; this class maps times outside the range
(extrapolation), reshapes, and reports overshoot.

Extrapolation modes, before the first key and after the last (Blender's names):

``"constant"``      hold the end value.
``"linear"``        continue with the end slope.
``"cycle"``         repeat the keyed range.
``"cycle_offset"``  repeat it, each repetition offset by (last value - first value).
``"mirror"``        play it forwards, then backwards, and so on.
"""

from __future__ import annotations

import abc
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.curves._validate import check_choice, curve_error

if TYPE_CHECKING:
    from animkit.curves._overshoot import Extrema

__all__ = ["EXTRAPOLATIONS", "Curve", "Overshoot"]

EXTRAPOLATIONS = ("constant", "linear", "cycle", "cycle_offset", "mirror")

Extrapolation: TypeAlias = str | tuple[str, str]

FloatArray: TypeAlias = NDArray[np.float64]


@dataclass(frozen=True)
class TimeMap:
    """Flat times mapped into the keyed range by the extrapolation modes.

    Attributes (all (N,)):
        u: the time inside [t0, t1] to evaluate, seconds.
        below: the time is before the first key (else after the last, where outside).
        hold: on a constant or linear side: evaluated at the end key.
        linear: on a linear side.
        linear_dt: seconds past the end key on a linear side, else 0.
        cycles: the repetition index on a cycle_offset side, else 0.
        backward: on a backward pass of a mirror side.
    """

    u: FloatArray
    below: NDArray[np.bool_]
    hold: NDArray[np.bool_]
    linear: NDArray[np.bool_]
    linear_dt: FloatArray
    cycles: FloatArray
    backward: NDArray[np.bool_]


@dataclass(frozen=True)
class Overshoot:
    """One place where a curve leaves the value range of the two keys bounding a segment.

    Attributes:
        segment: index k of the segment between keys k and k + 1.
        time: time of the extreme value (seconds).
        value: the curve's value there.
        amount: how far it is outside ``[min, max]`` of the two keys (> 0).
        component: which component of a vector curve (0 for scalar curves).
    """

    segment: int
    time: float
    value: float
    amount: float
    component: int = 0


def _parse_extrapolation(extrapolation: Extrapolation) -> tuple[str, str]:
    if isinstance(extrapolation, str):
        mode = check_choice("extrapolation", extrapolation, EXTRAPOLATIONS)
        return mode, mode
    if isinstance(extrapolation, Sequence) and len(extrapolation) == 2:
        before = check_choice("extrapolation[0] (before)", extrapolation[0], EXTRAPOLATIONS)
        after = check_choice("extrapolation[1] (after)", extrapolation[1], EXTRAPOLATIONS)
        return before, after
    want = f"a mode or a (before, after) pair of modes from {', '.join(EXTRAPOLATIONS)}"
    raise curve_error(
        "extrapolation", f"expected {want}; found {extrapolation!r}", want, extrapolation
    )


class Curve(abc.ABC):
    """A function of time through keys, with derivatives and extrapolation.

    ``c(t)`` takes ``t`` of any shape (seconds) and returns ``t.shape`` for a scalar
    curve or ``t.shape + (D,)`` for a curve with D components.
    ``c.derivative(t, order)`` returns the ``order``-th time derivative in the same shape
    (value units per second**order).

    Attributes:
        times: key times, shape (K,), seconds, strictly increasing.
        values: key values, shape (K,) or (K, D).
        extrapolation: the (before, after) extrapolation modes.
    """

    #: Width of the values of one sample: D; 1 for scalar curves.
    dim: int

    def __init__(
        self,
        times: FloatArray,
        values: FloatArray,
        scalar: bool,
        extrapolation: Extrapolation = "constant",
    ) -> None:
        self._times = times
        self._keys = values  # (K, D)
        self._scalar = scalar
        self.dim = values.shape[1]
        self._extrapolation = _parse_extrapolation(extrapolation)

    # ----------------------------------------------------------------------------- data
    @property
    def times(self) -> FloatArray:
        """Key times, shape (K,), seconds."""
        return self._times

    @property
    def values(self) -> FloatArray:
        """Key values, shape (K,) or (K, D) (a copy)."""
        v = self._keys[:, 0] if self._scalar else self._keys
        return v.copy()

    @property
    def is_scalar(self) -> bool:
        """True when the curve was built from values of shape (K,)."""
        return self._scalar

    @property
    def extrapolation(self) -> tuple[str, str]:
        """(before, after) extrapolation modes."""
        return self._extrapolation

    @property
    def domain(self) -> tuple[float, float]:
        """(first key time, last key time), seconds."""
        return float(self._times[0]), float(self._times[-1])

    def __repr__(self) -> str:
        before, after = self._extrapolation
        ext = before if before == after else f"{before}/{after}"
        return (
            f"{type(self).__name__}(keys={len(self._times)}, dim={self.dim}, "
            f"domain=[{self._times[0]:g}, {self._times[-1]:g}], extrapolation={ext})"
        )

    # ------------------------------------------------------------------------ evaluation
    def __call__(self, t: ArrayLike) -> FloatArray:
        """Values at times ``t`` (any shape, seconds) -> ``t.shape`` or ``t.shape + (D,)``."""
        return self.derivative(t, order=0)

    def sample(self, t: ArrayLike) -> FloatArray:
        """The channel protocol: values at ``t`` (any shape, seconds), same as ``c(t)``."""
        return self.derivative(t, order=0)

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        """The ``order``-th time derivative at ``t`` (any shape, seconds).

        Returns ``t.shape`` (scalar curve) or ``t.shape + (D,)``, in value units per
        second**order. ``order=0`` gives the values.
        """
        if not isinstance(order, int | np.integer) or order < 0:
            raise curve_error(
                "order",
                f"expected a non-negative integer, found {order!r}",
                "a non-negative integer",
                order,
            )
        tt = np.asarray(t, dtype=np.float64)
        flat = np.ascontiguousarray(tt.reshape(-1))
        out = self._sample(flat, int(order))
        shape = tt.shape if self._scalar else (*tt.shape, self.dim)
        return out.reshape(shape)

    # -------------------------------------------------------------- subclass interface
    @abc.abstractmethod
    def _eval(self, u: FloatArray, order: int) -> FloatArray:
        """Evaluate inside the key range. ``u`` (N,) lies in [t0, t1]; returns (N, D)."""

    def _end_slopes(self) -> tuple[FloatArray, FloatArray]:
        """Slopes (D,) used by linear extrapolation before the first and after the last key."""
        ends = np.array([self._times[0], self._times[-1]])
        d = self._eval(ends, 1)
        return d[0], d[1]

    # ---------------------------------------------------------------- extrapolation
    def _map_times(self, t: FloatArray) -> TimeMap | None:
        """Where each flat time ``t`` (N,) falls in the keyed range under the extrapolation
        modes (see :class:`TimeMap`); None when every time is already inside."""
        t0, t1 = self._times[0], self._times[-1]
        below = t < t0
        above = t > t1
        if not (below.any() or above.any()):
            return None
        period = t1 - t0
        u = t.copy()
        hold = np.zeros(t.shape, dtype=bool)
        linear = np.zeros(t.shape, dtype=bool)
        cycles = np.zeros(t.shape)
        backward = np.zeros(t.shape, dtype=bool)
        for mask, mode, end in (
            (below, self._extrapolation[0], t0),
            (above, self._extrapolation[1], t1),
        ):
            if not mask.any():
                continue
            if mode in ("constant", "linear") or period <= 0.0:
                u[mask] = end
                hold |= mask
                if mode == "linear":
                    linear |= mask
                continue
            rel = t[mask] - t0
            if mode == "mirror":
                r = np.mod(rel, 2.0 * period)
                back = r > period
                u[mask] = np.where(back, t1 - (r - period), t0 + r)
                backward[mask] = back
            else:
                n = np.floor(rel / period)
                u[mask] = t0 + (rel - n * period)
                if mode == "cycle_offset":
                    cycles[mask] = n
        np.clip(u, t0, t1, out=u)
        linear_dt = np.where(linear, t - np.where(below, t0, t1), 0.0)
        return TimeMap(u, below, hold, linear, linear_dt, cycles, backward)

    def _sample(self, t: FloatArray, order: int) -> FloatArray:
        """Evaluate at flat times ``t`` (N,) with extrapolation; returns (N, D)."""
        m = self._map_times(t)
        if m is None:
            return self._eval(t, order)
        out = self._eval(m.u, order)
        if m.linear.any():
            s0, s1 = self._end_slopes()
            slope = np.where(m.below[:, None], s0[None, :], s1[None, :])
        if order == 0:
            if m.linear.any():
                out += slope * m.linear_dt[:, None]
            if m.cycles.any():
                step = self._keys[-1] - self._keys[0]
                out += m.cycles[:, None] * step[None, :]
            return out
        # derivatives outside the key range: zero where held, the end slope where linear,
        # odd orders reversed on a backward mirror pass
        out[m.hold] = 0.0
        if order == 1 and m.linear.any():
            out[m.linear] = slope[m.linear]
        if order % 2 == 1:
            out[m.backward] *= -1.0
        return out

    # ------------------------------------------------------------------- overshoot
    def overshoot(self, tolerance: float = 1e-9) -> list[Overshoot]:
        """Where the curve leaves the value range of the two keys bounding each segment.

        Interpolating splines undershoot and overshoot between keys, which makes feet go
        through floors. For every segment k (keys k and k + 1) and
        every component, the curve's extreme value above ``max(v_k, v_k+1)`` and its
        extreme value below ``min(v_k, v_k+1)`` are reported when they exceed the range
        by more than ``tolerance`` (value units). Returns a list of :class:`Overshoot`,
        sorted by segment; empty when the curve stays inside every range.
        """
        from animkit.curves._overshoot import find_overshoot

        return find_overshoot(self, tolerance)

    def _extrema(self) -> Extrema:
        """Candidate interior extremes of every segment and component.

        Returns (segment (M,), component (M,), time (M,), value (M,)). The default samples
        each segment's slope and refines every sign change; piecewise polynomials
        override it with exact roots.
        """
        from animkit.curves._overshoot import sampled_extrema

        return sampled_extrema(self)
