"""Timing: retime a channel by a timing chart, ease in and out, hold a key.

Every function here returns a :class:`Retimed` channel: the source channel read through a
*time map* ``u(t)`` (new time -> the source's time, seconds), ``sample(t) =
source.sample(u(t))``. Its derivatives follow the chain rule (orders 1 and 2) when the
source offers derivatives.

A *timing chart* is what an animator draws next to a key: where the inbetweens fall
between two keys, as fractions ``0 < f_1 < ... < f_n < 1`` of the way from the first key
to the second, the drawings being evenly spaced in time. :func:`timing_chart` makes the
classic charts (even, halves, thirds); :func:`retime_keys` moves keys to new times and
spaces the inbetweens of every interval by a chart.

Mode names follow the easing functions: ``"in"`` starts slowly (drawings crowd near the
first key: accelerating; animators say "slow out" of that key), ``"out"`` ends slowly
(drawings crowd near the second key: decelerating, "slow in" to it), ``"in_out"`` does
both.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.channels.protocol import (
    Channel,
    ChannelBase,
    ChannelError,
    ChannelLike,
    FloatArray,
    check_number,
    check_order,
    derivative_of,
    shaped_channel,
)

__all__ = [
    "EASE_MODES",
    "SPACINGS",
    "Retimed",
    "ease_between",
    "hold",
    "retime",
    "retime_keys",
    "timing_chart",
]

#: Named spacings of :func:`timing_chart` and the fraction q each drawing takes of the gap
#: between the favoured key and the drawing before it.
SPACINGS: dict[str, float] = {"halves": 0.5, "thirds": 1.0 / 3.0}
EASE_MODES = ("in", "out", "in_out")


def _mode(value: object) -> str:
    if value not in EASE_MODES:
        raise ChannelError(f"mode: expected one of {', '.join(EASE_MODES)}; found {value!r}")
    return str(value)


def _increasing(name: str, values: ArrayLike, minimum: int = 2) -> FloatArray:
    try:
        v = np.array(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise ChannelError(f"{name}: expected numbers, found {values!r:.60}") from None
    if v.ndim != 1 or v.shape[0] < minimum:
        raise ChannelError(f"{name}: expected shape (K,) with K >= {minimum}, found {v.shape}")
    for i, x in enumerate(v):
        if not np.isfinite(x):
            raise ChannelError(f"{name}[{i}]: expected a finite number, found {x}")
        if i and not x > v[i - 1]:
            raise ChannelError(
                f"{name}[{i}] = {x:g}: expected strictly increasing values, greater than "
                f"{name}[{i - 1}] = {v[i - 1]:g}"
            )
    return v


# ------------------------------------------------------------------------- charts
def timing_chart(
    inbetweens: int, spacing: str | float = "even", mode: str = "in_out"
) -> FloatArray:
    """The fractions ``(n,)`` at which ``n`` inbetweens fall between two keys.

    ``0 < f_1 < ... < f_n < 1``: drawing i (drawn at the evenly spaced time
    ``i / (n + 1)`` of the interval) shows the motion ``f_i`` of the way from the first key
    to the second.

    Args:
        inbetweens: n >= 0.
        spacing: ``"even"`` (``f_i = i / (n + 1)``), ``"halves"``, ``"thirds"`` or a number
            q in (0, 1). With q (1/2 for halves, 1/3 for thirds) each drawing is placed q
            of the way from the favoured key to the drawing before it, as animators
            construct an ease: favouring the second key, drawings at ``1 - q**i`` (halves:
            1/2, 3/4, 7/8, ...).
        mode: ``"in"`` favours the first key (``f = q**(n + 1 - i)``), ``"out"`` the second
            (``f = 1 - q**i``), ``"in_out"`` both: a breakdown at 1/2 when n is odd and each
            half eased towards its key (halves, n = 3: 1/4, 1/2, 3/4). Ignored for
            ``"even"``.
    """
    if isinstance(inbetweens, bool) or not isinstance(inbetweens, int | np.integer):
        raise ChannelError(f"inbetweens: expected a whole number, found {inbetweens!r}")
    n = int(inbetweens)
    if n < 0:
        raise ChannelError(f"inbetweens: expected a number >= 0, found {n}")
    m = _mode(mode)
    if isinstance(spacing, str):
        if spacing == "even":
            return np.arange(1, n + 1, dtype=np.float64) / (n + 1)
        if spacing not in SPACINGS:
            raise ChannelError(
                f"spacing: expected even, {', '.join(SPACINGS)} or a number in (0, 1); "
                f"found {spacing!r}"
            )
        q = SPACINGS[spacing]
    else:
        q = check_number("spacing", spacing)
        if not 0.0 < q < 1.0:
            raise ChannelError(f"spacing: expected a number in (0, 1), found {spacing!r}")
    i = np.arange(1, n + 1, dtype=np.float64)
    if m == "out":
        return 1.0 - q**i
    if m == "in":
        return q ** (n + 1 - i)
    half = n // 2
    j = np.arange(half, 0, -1, dtype=np.float64)  # far from the key first
    left = 0.5 * q**j
    middle = np.array([0.5]) if n % 2 else np.zeros(0)
    return np.concatenate([left, middle, 1.0 - left[::-1]])


# ------------------------------------------------------------------------ channel
class Retimed(ChannelBase):
    """A channel read through a time map: ``sample(t) = source.sample(time_map(t))``.

    Attributes:
        source: the channel being retimed; values ``t.shape + shape``.
        time_map: scalar channel, new time (s) -> source time (s).
    """

    def __init__(self, source: ChannelLike, time_map: ChannelLike) -> None:
        self.source: Channel
        self.time_map: Channel
        self.source, self.shape = shaped_channel(source, "channel")
        self.time_map, map_shape = shaped_channel(time_map, "time_map")
        if map_shape != ():
            raise ChannelError(f"time_map: expected a scalar channel, found shape {map_shape}")

    def sample(self, t: ArrayLike) -> FloatArray:
        """Values at times ``t`` (seconds, any shape) -> ``t.shape + shape``."""
        return self.source.sample(self.time_map.sample(t))

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        """Chain rule, orders 0 to 2 -> ``t.shape + shape`` per second**order."""
        k = check_order(order, 2, "Retimed.derivative")
        u = self.time_map.sample(t)
        if k == 0:
            return self.source.sample(u)
        tail = (1,) * len(self.shape)
        du = derivative_of(self.time_map, t, 1, "time_map")
        df = derivative_of(self.source, u, 1, "channel")
        if k == 1:
            return df * du.reshape(du.shape + tail)
        ddu = derivative_of(self.time_map, t, 2, "time_map")
        ddf = derivative_of(self.source, u, 2, "channel")
        return ddf * (du * du).reshape(du.shape + tail) + df * ddu.reshape(ddu.shape + tail)


class _PiecewiseLinearTime(ChannelBase):
    """A time map through points (new, old), linear between them and slope 1 outside."""

    shape = ()

    def __init__(self, new: FloatArray, old: FloatArray) -> None:
        from animkit.curves import linear

        # one extra point at each end gives slope 1 before and after
        x = np.concatenate([[new[0] - 1.0], new, [new[-1] + 1.0]])
        y = np.concatenate([[old[0] - 1.0], old, [old[-1] + 1.0]])
        self.points = (new, old)
        self._curve = linear(x, y, extrapolation="linear")

    def sample(self, t: ArrayLike) -> FloatArray:
        return self._curve(t)

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        return self._curve.derivative(t, check_order(order))


class _EaseTime(ChannelBase):
    """Eased time between ``start`` and ``end``; the identity outside."""

    shape = ()

    def __init__(self, start: float, end: float, ease: _Ease) -> None:
        self.start, self.end, self._ease = start, end, ease

    def _x(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
        tt = np.asarray(t, dtype=np.float64)
        x = np.clip((tt - self.start) / (self.end - self.start), 0.0, 1.0)
        inside = (tt > self.start) & (tt < self.end)
        return tt, x, inside

    def sample(self, t: ArrayLike) -> FloatArray:
        tt, x, inside = self._x(t)
        span = self.end - self.start
        return np.where(inside, self.start + span * self._ease(x, 0), tt)

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        k = check_order(order, 2, "ease_between derivative")
        if k == 0:
            return self.sample(t)
        _, x, inside = self._x(t)
        span = self.end - self.start
        with np.errstate(all="ignore"):
            d = self._ease(x, k) * span ** (1 - k)
        return np.where(inside, d, 1.0 if k == 1 else 0.0)


_Ease: TypeAlias = Callable[[FloatArray, int], FloatArray]


def _power_ease(mode: str, p: float) -> _Ease:
    """``x**p`` eases (in, out, in_out) and their derivatives in x (orders 0 to 2)."""

    def pw(y: FloatArray, k: int) -> FloatArray:  # d^k/dy^k of y**p
        c = 1.0
        for j in range(k):
            c *= p - j
        return c * y ** (p - k)

    def f(x: FloatArray, order: int) -> FloatArray:
        sign = (-1.0) ** (order + 1)  # d^k/dx^k of -(1 - x)**p is sign * pw(1 - x, k)
        if mode == "in":
            return pw(x, order)
        if mode == "out":
            return (1.0 if order == 0 else 0.0) + sign * pw(1.0 - x, order)
        scale = 2.0 ** (p - 1.0)
        low = x < 0.5
        xl = np.where(low, x, 0.5)
        xh = np.where(low, 0.5, 1.0 - x)
        high = (1.0 if order == 0 else 0.0) + sign * scale * pw(xh, order)
        return np.where(low, scale * pw(xl, order), high)

    return f


def _named_ease(kind: str, mode: str, params: dict[str, float]) -> _Ease:
    from animkit import easing

    easing.ease(np.zeros(1), kind, mode, **params)  # validates kind, mode and parameters

    def f(x: FloatArray, order: int) -> FloatArray:
        if order == 0:
            return easing.ease(x, kind, mode, **params)
        return easing.derivative(x, kind, mode, order, **params)

    return f


# ------------------------------------------------------------------------ builders
def retime(channel: ChannelLike, time_map: ChannelLike) -> Retimed:
    """Read ``channel`` through ``time_map``: ``sample(t) = channel.sample(time_map(t))``.

    Args:
        channel: any channel (values ``t.shape + shape``).
        time_map: scalar channel or curve, new time (s) -> the channel's time (s);
            normally non-decreasing (decreasing plays the motion backwards).
    """
    return Retimed(channel, time_map)


def retime_keys(
    channel: ChannelLike,
    key_times: ArrayLike,
    new_times: ArrayLike,
    charts: Sequence[ArrayLike | None] | None = None,
) -> Retimed:
    """Move the keys of ``channel`` to new times, spacing the inbetweens by timing charts.

    Key k of the channel, at ``key_times[k]``, is shown at ``new_times[k]`` with its value
    unchanged. Interval k (between keys k and k + 1) runs evenly in time unless
    ``charts[k]`` gives fractions ``0 < f_1 < ... < f_n < 1`` (:func:`timing_chart`): the
    drawing at ``new_times[k] + i / (n + 1) * (new_times[k+1] - new_times[k])`` then shows the
    channel at ``key_times[k] + f_i * (key_times[k+1] - key_times[k])``. Between drawings
    the time map is linear; before the first and after the last key time runs at the
    normal rate (shifted).

    Args:
        channel: any channel.
        key_times: (K,) seconds, strictly increasing, K >= 2: the keys' times now.
        new_times: (K,) seconds, strictly increasing: their new times.
        charts: None, or K - 1 entries, each None (even) or fractions (n,).
    """
    old = _increasing("key_times", key_times)
    new = _increasing("new_times", new_times)
    if new.shape != old.shape:
        raise ChannelError(
            f"new_times: expected {old.shape[0]} times like key_times, found {new.shape[0]}"
        )
    k = old.shape[0]
    if charts is not None and (isinstance(charts, str) or len(charts) != k - 1):
        found = "a string" if isinstance(charts, str) else f"{len(charts)} entries"
        raise ChannelError(f"charts: expected {k - 1} entries (one per interval), found {found}")
    xs: list[FloatArray] = [new[:1]]
    ys: list[FloatArray] = [old[:1]]
    for seg in range(k - 1):
        chart = None if charts is None else charts[seg]
        if chart is not None:
            f = _increasing(f"charts[{seg}]", chart, minimum=0)
            if f.size and not (f[0] > 0.0 and f[-1] < 1.0):
                raise ChannelError(
                    f"charts[{seg}]: expected fractions strictly between 0 and 1, found "
                    f"{f.min():g} .. {f.max():g}"
                )
            n = f.shape[0]
            s = np.arange(1, n + 1) / (n + 1)
            xs.append(new[seg] + s * (new[seg + 1] - new[seg]))
            ys.append(old[seg] + f * (old[seg + 1] - old[seg]))
        xs.append(new[seg + 1 : seg + 2])
        ys.append(old[seg + 1 : seg + 2])
    return Retimed(channel, _PiecewiseLinearTime(np.concatenate(xs), np.concatenate(ys)))


def hold(channel: ChannelLike, time: float, duration: float) -> Retimed:
    """Hold the pose at ``time`` for ``duration`` seconds, then play on (delayed).

    ``sample(t)`` is the channel at ``t`` before ``time``, at ``time`` during
    ``[time, time + duration]``, and at ``t - duration`` after. For a hold of n frames at
    ``fps``, ``duration = n / fps``.
    """
    at = check_number("time", time)
    d = check_number("duration", duration, positive=True)
    return Retimed(channel, _PiecewiseLinearTime(np.array([at, at + d]), np.array([at, at])))


def ease_between(
    channel: ChannelLike,
    start: float,
    end: float,
    mode: str = "in_out",
    kind: str | float = "quad",
    **params: float,
) -> Retimed:
    """Ease the motion between ``start`` and ``end`` (seconds); unchanged outside.

    Between the two times the channel's own time is eased:
    ``u = start + (end - start) * f((t - start) / (end - start))`` with the easing ``f`` of
    :mod:`animkit.easing` named ``kind`` (``"quad"``, ``"cubic"``, ``"sine"``, ``"back"``,
    ``"elastic"``, ...; ``params`` go to it, e.g. ``overshoot=`` for back) or, for a number
    ``kind = p >= 1``, the power ease ``x**p`` (``"in"``), ``1 - (1 - x)**p`` (``"out"``),
    ``2**(p-1) x**p`` mirrored (``"in_out"``). The values at ``start`` and ``end`` (the
    keys) are kept; with quad or stronger the eased ends start and stop at rest. Kinds
    that overshoot (back, elastic) read the channel a little before ``start`` or after
    ``end``. Derivatives of orders 1 and 2.
    """
    a = check_number("start", start)
    b = check_number("end", end)
    if not b > a:
        raise ChannelError(f"end: expected a time after start = {a:g}, found {b:g}")
    m = _mode(mode)
    if isinstance(kind, str):
        ease = _named_ease(kind, m, dict(params))
    else:
        if params:
            raise ChannelError(f"ease_between: a power ease takes no parameters, found {params}")
        ease = _power_ease(m, check_number("kind (power)", kind, low=1.0))
    return Retimed(channel, _EaseTime(a, b, ease))
