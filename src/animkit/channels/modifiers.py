"""Principles of traditional animation as channel modifiers.

- :func:`squash_stretch`: a volume-preserving stretch along the direction of motion,
  growing with speed, and a squash along the ground's normal on impact.
- :func:`anticipation`: a counter-movement before an action (the wind-up).
- :func:`follow_through`: an overshoot past the action's end and a damped settle back.

(Timing -- charts, ease in/out, holds -- is in :mod:`animkit.channels.timing`.)

Each returns a channel (:class:`~animkit.channels.Channel`), vectorized over times of any
shape. Anticipation and follow-through add a keyed offset (a Hermite curve) to the
channel, so they have every derivative the channel has.
"""

from __future__ import annotations

from typing import overload

import numpy as np
from numpy.typing import ArrayLike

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
from animkit.curves.base import Curve

__all__ = ["Offset", "SquashStretch", "anticipation", "follow_through", "squash_stretch"]


def _value_channel(channel: ChannelLike) -> tuple[Channel, tuple[int, ...]]:
    ch, shape = shaped_channel(channel, "channel")
    if len(shape) > 1:
        raise ChannelError(f"channel: expected a scalar or vector channel, found shape {shape}")
    return ch, shape


# ------------------------------------------------------------------ squash, stretch
class _Level:
    """``reference_speed``, ``ground`` or ``contact`` of a :class:`SquashStretch`: read-only,
    one of its :attr:`~SquashStretch.levels`."""

    def __set_name__(self, owner: type, name: str) -> None:
        self.index = ("reference_speed", "ground", "contact").index(name)
        self.name = name

    @overload
    def __get__(self, obj: None, owner: type | None = None) -> _Level: ...
    @overload
    def __get__(self, obj: SquashStretch, owner: type | None = None) -> float: ...
    def __get__(self, obj: SquashStretch | None, owner: type | None = None) -> float | _Level:
        return self if obj is None else obj.levels[self.index]

    def __set__(self, obj: SquashStretch, value: float) -> None:
        raise AttributeError(f"squash and stretch: {self.name} is read-only")


class SquashStretch(ChannelBase):
    """A volume-preserving stretch matrix per time: ``sample(t)`` -> ``t.shape + (3, 3)``.

    ``M = perp I + (along - perp) n n^T`` with the unit axis ``n`` (:meth:`axis`) and the
    scales ``along = exp(a)`` on it and ``perp = exp(-a / 2)`` across it (:meth:`scales`),
    so ``det M = along * perp * perp = 1``: the volume is kept. ``M`` is symmetric and acts
    in world axes about the object's origin (apply it after the object's own rotation and
    scale: ``object_to_world = T @ M @ R @ S``).

    The log-stretch ``a`` and the axis come from the motion (see :func:`squash_stretch`):
    ``a = strength * ((1 - c) tanh(speed / reference_speed) - c tanh(impact / reference_speed))``
    with ``c`` the contact weight.
    """

    shape = (3, 3)
    reference_speed = _Level()
    ground = _Level()
    contact = _Level()

    def __init__(
        self,
        motion: Channel,
        scalar: bool,
        strength: float,
        reference_speed: float,
        up: FloatArray,
        ground: float,
        contact: float,
        step: float,
    ) -> None:
        self.motion = motion
        self.scalar_motion = scalar
        self.strength = strength
        self.up = up
        self.step = step
        self._levels = (reference_speed, ground, contact)

    @property
    def levels(self) -> tuple[float, float, float]:
        """``(reference_speed, ground, contact)``: the values that scale the motion (length
        units per second, length units, length units)."""
        return self._levels

    def _positions(self, t: FloatArray) -> FloatArray:
        p = self.motion.sample(t)
        return p[..., None] * self.up if self.scalar_motion else p

    def _velocity(self, t: FloatArray) -> FloatArray:
        if callable(getattr(self.motion, "derivative", None)):
            try:
                v = derivative_of(self.motion, t, 1)
                return v[..., None] * self.up if self.scalar_motion else v
            except ChannelError:
                pass
        h = self.step
        return (self._positions(t + h) - self._positions(t - h)) / (2.0 * h)

    def evaluate(self, t: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Log-stretch ``a`` (``t.shape``) and unit axis ``n`` (``t.shape + (3,)``) at ``t``."""
        tt = np.asarray(t, dtype=np.float64)
        pos = self._positions(tt)
        vel = self._velocity(tt)
        with np.errstate(over="ignore", invalid="ignore"):  # refused just below
            speed = np.linalg.norm(vel, axis=-1)
        if not np.isfinite(speed).all():
            bad = np.broadcast_to(tt, speed.shape)[~np.isfinite(speed)].flat[0]
            raise ChannelError(
                f"squash and stretch: the motion's speed overflows at t = {bad:g} s "
                "(expected a motion whose velocity is finite)"
            )
        up = self.up
        r, ground, contact = self.levels
        # the speed into or out of the ground: a frame just after a bounce (rising, at
        # the ground) squashes as the frame just before it does; a body at rest does not
        impact = np.abs(vel @ up)
        height = pos @ up - ground
        if contact > 0.0:
            x = np.clip(height / contact, 0.0, 1.0)
            c = 1.0 - x * x * (3.0 - 2.0 * x)
        else:
            c = (height <= 0.0).astype(np.float64)
        a = self.strength * ((1.0 - c) * np.tanh(speed / r) - c * np.tanh(impact / r))
        # direction of motion, on the side of `up` (the stretch does not care about sign)
        moving = speed > 1e-12 * r
        n = np.where(moving[..., None], vel / np.where(moving, speed, 1.0)[..., None], up)
        n = np.where(((n @ up) < 0.0)[..., None], -n, n)
        n = (1.0 - c)[..., None] * n + c[..., None] * up
        n = n / np.linalg.norm(n, axis=-1, keepdims=True)
        return a, n

    def scales(self, t: ArrayLike) -> FloatArray:
        """``(along, perp, perp)`` at ``t`` -> ``t.shape + (3,)``; their product is 1."""
        a, _ = self.evaluate(t)
        perp = np.exp(-0.5 * a)
        return np.stack([np.exp(a), perp, perp], axis=-1)

    def axis(self, t: ArrayLike) -> FloatArray:
        """Unit axis of the stretch (world) at ``t`` -> ``t.shape + (3,)``."""
        return self.evaluate(t)[1]

    def sample(self, t: ArrayLike) -> FloatArray:
        """Stretch matrices at ``t`` -> ``t.shape + (3, 3)``, determinant 1."""
        a, n = self.evaluate(t)
        along = np.exp(a)
        perp = np.exp(-0.5 * a)
        outer = n[..., :, None] * n[..., None, :]
        return perp[..., None, None] * np.eye(3) + (along - perp)[..., None, None] * outer


def squash_stretch(
    motion: ChannelLike,
    *,
    strength: float = 0.5,
    reference_speed: float = 1.0,
    up: ArrayLike = (0.0, 1.0, 0.0),
    ground: float = 0.0,
    contact: float = 0.05,
    step: float = 1e-4,
) -> SquashStretch:
    """Squash and stretch driven by a motion: a channel of 3x3 volume-preserving matrices.

    Stretch at speed: along the direction of motion the scale is ``exp(a)``, across it
    ``exp(-a/2)`` twice, with ``a = strength * tanh(speed / reference_speed)`` (so the
    stretch grows with speed and is at most ``exp(strength)``). Squash on impact: where
    the height ``dot(position, up) - ground`` is within ``contact`` of the ground (a
    smoothstep weight c, 1 on the ground), the axis turns to ``up`` and ``a`` to
    ``-strength * tanh(impact / reference_speed)``, ``impact`` being the speed towards or
    away from the ground (so the sampled frames on either side of a bounce both squash);
    a body resting on the ground is not squashed. Between, the two blend with c.

    Args:
        motion: position channel (3,) (length units, seconds), or a scalar height channel
            (taken along ``up``). Its ``derivative`` gives the velocity when it has one;
            else central differences over ``step`` seconds.
        strength: >= 0; 0 gives the identity.
        reference_speed: speed (length units per second) at which the stretch reaches
            tanh(1) = 76% of its most.
        up: the ground's normal (normalized here); y is up by default.
        ground: height of the ground for the animated point (for a ball's centre: the
            ground's height plus the radius).
        contact: distance above ground within which the squash acts (length units;
            the default 0.05 suits scenes in metres); 0 squashes only at or below the
            ground, which sampled frames seldom hit exactly.
        step: time step for differences, seconds.

    Returns:
        :class:`SquashStretch`: ``sample(t)`` -> ``t.shape + (3, 3)`` (determinant 1);
        ``scales(t)`` -> ``(along, perp, perp)`` and ``axis(t)`` -> unit axis.
    """
    ch, shape = shaped_channel(motion, "motion")
    if shape not in ((), (3,)):
        raise ChannelError(
            f"motion: expected a position channel (3,) or a scalar height channel, found shape "
            f"{shape}"
        )
    s = check_number("strength", strength, low=0.0)
    r = check_number("reference_speed", reference_speed, positive=True)
    try:
        u = np.array(up, dtype=np.float64)
    except (TypeError, ValueError):
        raise ChannelError(f"up: expected a vector (3,), found {up!r}") from None
    if u.shape != (3,) or not np.all(np.isfinite(u)) or not np.linalg.norm(u) > 0.0:
        raise ChannelError(f"up: expected a non-zero finite vector (3,), found {up!r}")
    g = check_number("ground", ground)
    c = check_number("contact", contact, low=0.0)
    h = check_number("step", step, positive=True)
    return SquashStretch(ch, shape == (), s, r, u / np.linalg.norm(u), g, c, h)


# --------------------------------------------------------------- keyed offsets
class Offset(ChannelBase):
    """A channel plus a keyed offset curve: ``sample(t) = source(t) + offset(t)``.

    Attributes:
        source: the channel modified.
        offset: a curve of the same shape (zero outside the range it acts on).
    """

    def __init__(self, source: Channel, offset: Channel, shape: tuple[int, ...]) -> None:
        self.source = source
        self.offset = offset
        self.shape = shape

    def sample(self, t: ArrayLike) -> FloatArray:
        """Values at ``t`` -> ``t.shape + shape``."""
        return self.source.sample(t) + self.offset.sample(t)

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        """Sum of the derivatives -> ``t.shape + shape`` (needs the source's derivative)."""
        k = check_order(order, who="Offset.derivative")
        if k == 0:
            return self.sample(t)
        return derivative_of(self.source, t, k) + derivative_of(self.offset, t, k)


def _action(
    channel: ChannelLike, start: float, end: float
) -> tuple[Channel, tuple[int, ...], float, float, FloatArray]:
    ch, shape = _value_channel(channel)
    a = check_number("start", start)
    b = check_number("end", end)
    if not b > a:
        raise ChannelError(f"end: expected a time after start = {a:g}, found {b:g}")
    ends = ch.sample(np.array([a, b]))
    return ch, shape, a, b, np.asarray(ends[1] - ends[0], dtype=np.float64)


def _offset_curve(
    times: FloatArray, values: FloatArray, tangents: FloatArray, scalar: bool
) -> Curve:
    from animkit.curves import hermite

    if scalar:
        return hermite(times, values[:, 0], tangents[:, 0])
    return hermite(times, values, tangents)


def anticipation(
    channel: ChannelLike,
    start: float,
    end: float,
    amount: float = 0.2,
    duration: float = 0.25,
) -> Offset:
    """Add a counter-movement before the action from ``start`` to ``end`` (seconds).

    The action is the channel's change ``D = channel(end) - channel(start)``. Over
    ``[start - duration, start]`` the motion first winds back, against the action, to
    ``channel(start) - amount * D`` (reached at ``start``, with zero velocity there); over
    the action ``[start, end]`` the wind-up is paid back, so the value at ``end`` is the
    channel's own. Outside ``[start - duration, end]`` nothing changes. The offset is a
    Hermite curve with zero tangents at its three keys.

    Args:
        channel: scalar or vector channel.
        start, end: the action's first and last key times (seconds), ``end > start``.
        amount: size of the counter-movement as a fraction of the action (>= 0).
        duration: length of the wind-up before ``start`` (seconds, > 0).
    """
    ch, shape, a, b, delta = _action(channel, start, end)
    amt = check_number("amount", amount, low=0.0)
    d = check_number("duration", duration, positive=True)
    dd = delta.reshape(1, -1)
    values = np.concatenate([np.zeros_like(dd), -amt * dd, np.zeros_like(dd)])
    curve = _offset_curve(np.array([a - d, a, b]), values, np.zeros_like(values), shape == ())
    return Offset(ch, curve, shape)


def follow_through(
    channel: ChannelLike,
    start: float,
    end: float,
    amount: float = 0.1,
    duration: float = 0.5,
    bounces: int = 2,
    damping: float = 0.4,
) -> Offset:
    """Overshoot past the end of the action at ``end`` and settle back (a damped settle).

    With ``D = channel(end) - channel(start)``, the offset keys after ``end`` are, at the
    evenly spaced times ``end + j * duration / (bounces + 1)`` (j = 1 .. bounces), the
    extremes ``amount * D * (-damping)**(j - 1)`` -- past the key, back a little less, ...
    -- and 0 at ``end + duration``: the motion is back on the key value from then on.
    The offset leaves ``end`` with the velocity the channel loses there (its arrival
    minus its departure velocity, limited per component so that the first swing peaks at
    ``amount * D``), so the motion carries through the key.

    Args:
        channel: scalar or vector channel.
        start, end: the action's first and last key times (seconds), ``end > start``.
        amount: the overshoot as a fraction of the action (>= 0).
        duration: settling time after ``end`` (seconds, > 0).
        bounces: number of swings (>= 1).
        damping: each swing's size relative to the one before, in [0, 1).
    """
    ch, shape, a, b, delta = _action(channel, start, end)
    amt = check_number("amount", amount, low=0.0)
    d = check_number("duration", duration, positive=True)
    if isinstance(bounces, bool) or not isinstance(bounces, int | np.integer) or bounces < 1:
        raise ChannelError(f"bounces: expected a whole number >= 1, found {bounces!r}")
    damp = check_number("damping", damping, low=0.0)
    if not damp < 1.0:
        raise ChannelError(f"damping: expected a number in [0, 1), found {damping!r}")
    n = int(bounces)
    dd = delta.reshape(1, -1)
    j = np.arange(1, n + 1, dtype=np.float64)
    times = np.concatenate([[b], b + j * d / (n + 1), [b + d]])
    swings = amt * dd * ((-damp) ** (j - 1))[:, None]
    values = np.concatenate([np.zeros_like(dd), swings, np.zeros_like(dd)])
    tangents = np.zeros_like(values)
    # the velocity lost at the key, carried into the first swing (monotone up to its peak)
    h = 1e-4 * min(b - a, d)
    around = ch.sample(np.array([b - h, b, b + h])).reshape(3, -1)
    lost = (around[1] - around[0]) / h - (around[2] - around[1]) / h
    peak = swings[0]
    limit = 3.0 * np.abs(peak) / (d / (n + 1))
    carried = np.where(np.sign(lost) == np.sign(peak), np.minimum(np.abs(lost), limit), 0.0)
    tangents[0] = np.sign(peak) * carried
    curve = _offset_curve(times, values, tangents, shape == ())
    return Offset(ch, curve, shape)
