"""The channel protocol: anything that varies in time answers ``sample(t)``.

A *channel* maps times ``t`` (seconds, an array of any shape) to values of shape
``t.shape + channel_shape``: ``t.shape`` for a scalar channel, ``t.shape + (D,)`` for a
vector (a position is ``(3,)``, a quaternion ``(4,)``), ``t.shape + (3, 3)`` for a matrix.
Curves (:class:`animkit.curves.Curve`, whose ``sample`` is ``c(t)``), expressions, the
principles of animation and the layers of a clip all meet in this one interface. A
channel's ``derivative(t, order)``, where it has one, has the shape of ``sample(t)``, except
for quaternion curves, whose derivatives are angular velocities and accelerations
``t.shape + (3,)`` (see :mod:`animkit.curves.quaternion`).

:class:`Channel` is the :class:`typing.Protocol` (one method). :class:`Differentiable`
adds ``derivative(t, order)``. :func:`as_channel` turns what users hand in -- a channel, a
curve (or any callable curve-like object) or a constant -- into a channel; every function of
:mod:`animkit.channels` that takes a channel goes through it, so a number or a ``Curve``
can be passed wherever a channel is expected.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol, TypeAlias, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import InputError

__all__ = [
    "Channel",
    "ChannelBase",
    "ChannelError",
    "ChannelLike",
    "Component",
    "Constant",
    "CurveChannel",
    "Differentiable",
    "as_channel",
    "channel_shape",
    "check_number",
    "frame_times",
    "shaped_channel",
]

FloatArray: TypeAlias = NDArray[np.float64]


class ChannelError(InputError):
    """A channel that cannot be used where it was given (wrong shape, no derivative, ...)."""


@runtime_checkable
class Channel(Protocol):
    """Anything that varies in time.

    ``sample(t)`` takes times ``t`` (seconds, any shape) and returns float values of shape
    ``t.shape + shape`` (``shape`` is ``()`` for a scalar channel).
    """

    def sample(self, t: ArrayLike) -> FloatArray: ...


@runtime_checkable
class Differentiable(Channel, Protocol):
    """A channel that also gives its time derivatives.

    ``derivative(t, order)`` returns the ``order``-th time derivative at ``t`` in the shape
    of ``sample(t)``, in value units per second**order.
    """

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray: ...


#: What the functions of :mod:`animkit.channels` accept as a channel: a :class:`Channel`,
#: a :class:`~animkit.curves.Curve` (or a callable curve-like object), or a constant
#: (a number or an array of numbers).
ChannelLike: TypeAlias = Any


def _times(t: ArrayLike) -> FloatArray:
    return np.asarray(t, dtype=np.float64)


class ChannelBase:
    """Base class of the channels of this package.

    Subclasses set :attr:`shape` and implement :meth:`sample`; those that can differentiate
    override :meth:`derivative` (the default refuses with a :class:`ChannelError`).
    ``channel(t)`` is ``channel.sample(t)``.
    """

    #: Shape of one value: ``()`` for a scalar channel, ``(D,)`` for a vector.
    shape: tuple[int, ...] = ()

    def sample(self, t: ArrayLike) -> FloatArray:
        """Values at times ``t`` (seconds, any shape) -> ``t.shape + self.shape``."""
        raise NotImplementedError

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        """The ``order``-th time derivative at ``t`` -> ``t.shape + self.shape``."""
        raise ChannelError(f"{type(self).__name__}: this channel offers no time derivative")

    def __call__(self, t: ArrayLike) -> FloatArray:
        return self.sample(t)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(shape={self.shape})"


def check_number(
    name: str, value: object, *, low: float | None = None, positive: bool = False
) -> float:
    """Validate a finite real number (not a bool), optionally positive or >= ``low``."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.number):
        raise ChannelError(f"{name}: expected a number, found {value!r}")
    v = float(value)
    if not np.isfinite(v):
        raise ChannelError(f"{name}: expected a finite number, found {value!r}")
    if positive and not v > 0.0:
        raise ChannelError(f"{name}: expected a positive number, found {value!r}")
    if low is not None and v < low:
        raise ChannelError(f"{name}: expected a number >= {low:g}, found {value!r}")
    return v


def check_order(order: object, highest: int | None = None, who: str = "derivative") -> int:
    """Validate a derivative order: a non-negative integer, at most ``highest``."""
    if isinstance(order, bool) or not isinstance(order, int | np.integer) or order < 0:
        raise ChannelError(f"{who}: order: expected a non-negative integer, found {order!r}")
    if highest is not None and order > highest:
        raise ChannelError(
            f"{who}: order: derivatives up to order {highest} are available, found {order}"
        )
    return int(order)


class CurveChannel(ChannelBase):
    """Any callable ``f(t)`` seen as a channel (curves need no wrapper: they have ``sample``).

    ``sample(t)`` is ``curve(t)``; ``derivative(t, order)`` is ``curve.derivative(t, order)``
    when the wrapped object has that method. The value shape is read from ``is_scalar`` and
    ``dim`` when the object has them, else from one sample at t = 0.

    Attributes:
        curve: the wrapped object.
        shape: ``()`` for a scalar curve, ``(D,)`` for a curve with D components.
    """

    def __init__(self, curve: Callable[..., Any], shape: tuple[int, ...] | None = None) -> None:
        self.curve = curve
        if shape is None:
            if hasattr(curve, "is_scalar") and hasattr(curve, "dim"):
                shape = () if curve.is_scalar else (int(curve.dim),)
            else:
                shape = _probe_shape(self, "curve")
        self.shape = shape

    def sample(self, t: ArrayLike) -> FloatArray:
        """Values ``curve(t)`` -> ``t.shape + shape``."""
        return np.asarray(self.curve(_times(t)), dtype=np.float64)

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        """``curve.derivative(t, order)`` -> ``t.shape + shape``, per second**order."""
        d = getattr(self.curve, "derivative", None)
        if d is None:
            return super().derivative(t, order)
        return np.asarray(d(_times(t), check_order(order)), dtype=np.float64)

    def __repr__(self) -> str:
        return f"CurveChannel({self.curve!r})"


class Constant(ChannelBase):
    """A value that does not change: ``sample(t)`` broadcasts it to ``t.shape + shape``.

    Attributes:
        value: the value, a read-only float array of shape :attr:`shape`.
    """

    def __init__(self, value: ArrayLike, name: str = "value") -> None:
        v = _finite_array(value, name)
        v.setflags(write=False)
        self.value = v
        self.shape = v.shape

    def sample(self, t: ArrayLike) -> FloatArray:
        """The value at every time: ``t.shape + shape``."""
        tt = _times(t)
        return np.broadcast_to(self.value, tt.shape + self.shape).copy()

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        """Zero for ``order >= 1`` (the value itself for order 0)."""
        if check_order(order) == 0:
            return self.sample(t)
        return np.zeros(_times(t).shape + self.shape)

    def __repr__(self) -> str:
        return f"Constant({self.value.tolist()!r})"


class Component(ChannelBase):
    """One component ``index`` of a vector channel: a scalar channel.

    ``sample(t)`` is ``source.sample(t)[..., index]`` -> ``t.shape``.
    """

    def __init__(self, source: ChannelLike, index: int, name: str = "channel") -> None:
        self.source = as_channel(source, name)
        shape = channel_shape(self.source)
        if len(shape) != 1:
            raise ChannelError(
                f"{name}: expected a vector channel (shape (D,)) to take a component of, "
                f"found shape {shape}"
            )
        if not -shape[0] <= index < shape[0]:
            raise ChannelError(
                f"{name}: component index {index} out of range for a channel of {shape[0]} "
                "components"
            )
        self.index = int(index) % shape[0]
        self.shape = ()

    def sample(self, t: ArrayLike) -> FloatArray:
        """Component ``index`` of the source: ``t.shape``."""
        return self.source.sample(t)[..., self.index]

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        """Component ``index`` of the source's derivative: ``t.shape``."""
        return derivative_of(self.source, t, order)[..., self.index]


def _finite_array(value: object, name: str) -> FloatArray:
    if isinstance(value, bool | np.bool_):
        raise ChannelError(f"{name}: expected a number, found {value!r}")
    try:
        v = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ChannelError(
            f"{name}: expected a channel (an object with sample(t)), a curve or a number; "
            f"found {type(value).__name__} {value!r:.60}"
        ) from None
    if not np.all(np.isfinite(v)):
        bad = np.argwhere(~np.isfinite(v))[0]
        where = name + "".join(f"[{int(i)}]" for i in bad)
        raise ChannelError(f"{where}: expected a finite number, found {v[tuple(bad)]}")
    return v


def as_channel(value: ChannelLike, name: str = "channel") -> Channel:
    """Turn a channel, a curve or a constant into a :class:`Channel`.

    - an object with a ``sample`` method (a channel, a :class:`~animkit.curves.Curve`) is
      returned as it is;
    - another callable ``f(t)`` (with or without ``f.derivative``) is wrapped in a
      :class:`CurveChannel`;
    - a number or an array of numbers becomes a :class:`Constant`.

    ``name`` is the place named in the error when ``value`` is none of these.
    """
    if callable(getattr(value, "sample", None)):
        return value
    if isinstance(value, str):
        raise ChannelError(
            f"{name}: expected a channel, a curve or a number; found the string {value!r:.60} "
            "(use animkit.channels.expression() for an expression)"
        )
    if callable(value):
        return CurveChannel(value)
    return Constant(_finite_array(value, name), name)


def _probe_shape(channel: Channel, name: str) -> tuple[int, ...]:
    try:
        out = np.asarray(channel.sample(np.zeros(1)), dtype=np.float64)
    except InputError:
        out = np.asarray(channel.sample(np.ones(1)), dtype=np.float64)
    if out.ndim < 1 or out.shape[0] != 1:
        raise ChannelError(
            f"{name}: sample(t) must return t.shape + value shape; for t of shape (1,) it "
            f"returned shape {out.shape}"
        )
    return tuple(int(n) for n in out.shape[1:])


def channel_shape(channel: Channel, name: str = "channel") -> tuple[int, ...]:
    """The shape of one value of ``channel``: ``()`` for a scalar, ``(D,)`` for a vector.

    Uses the channel's ``shape`` attribute when it has one (a curve's ``is_scalar`` and
    ``dim``), else samples it once at t = 0.
    """
    shape = getattr(channel, "shape", None)
    if isinstance(shape, tuple):
        return tuple(int(n) for n in shape)
    if isinstance(getattr(channel, "is_scalar", None), bool) and hasattr(channel, "dim"):
        # a Curve: scalar, or D components
        return () if channel.is_scalar else (int(channel.dim),)  # type: ignore[attr-defined]
    return _probe_shape(channel, name)


def shaped_channel(value: ChannelLike, name: str = "channel") -> tuple[Channel, tuple[int, ...]]:
    """(:func:`as_channel` of ``value``, its :func:`channel_shape`); ``name`` is the place
    named in their errors."""
    channel = as_channel(value, name)
    return channel, channel_shape(channel, name)


def derivative_of(
    channel: Channel, t: ArrayLike, order: int = 1, name: str = "channel"
) -> FloatArray:
    """``channel.derivative(t, order)``, or a :class:`ChannelError` when it has none."""
    d = getattr(channel, "derivative", None)
    if d is None:
        raise ChannelError(
            f"{name}: {type(channel).__name__} offers no time derivative (no derivative method)"
        )
    return np.asarray(d(t, order), dtype=np.float64)


def frame_times(first: int, last: int, fps: float) -> FloatArray:
    """Times (F,) in seconds of the frames ``first .. last`` (inclusive) at ``fps``.

    Frame ``f`` is at ``f / fps`` seconds, as the scene files' ``frame_range`` reads.
    """
    for label, v in (("first", first), ("last", last)):
        if isinstance(v, bool) or not isinstance(v, int | np.integer):
            raise ChannelError(f"frame range: {label}: expected an integer frame, found {v!r}")
    if last < first:
        raise ChannelError(
            f"frame range: expected last >= first, found first = {first}, last = {last}"
        )
    if (
        isinstance(fps, bool)
        or not isinstance(fps, int | float | np.number)
        or not (np.isfinite(fps) and fps > 0)
    ):
        raise ChannelError(f"fps: expected a positive number, found {fps!r}")
    return np.arange(int(first), int(last) + 1, dtype=np.float64) / float(fps)
