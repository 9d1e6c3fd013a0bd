"""Small channels that adapt other channels: units, components, axis-angle, rigid poses.

- :class:`Scaled`: ``factor * source(t)`` (degrees -> radians);
- :class:`Assembled`: a vector whose components come from scalar channels
  (``position`` with ``position.y`` bound over it);
- :class:`AxisAngle`: a rotation about a fixed axis by an animated angle;
- :class:`PoseTarget`: rigid transforms (4, 4) from a position and a rotation channel;
- :class:`InFrame`: a position or rotation channel seen from another frame.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
from numpy.typing import ArrayLike

from animkit.channels.protocol import Channel, ChannelBase, derivative_of
from animkit.errors import InputError
from animkit.rotations import (
    matrix_from_quat,
    quat_from_axis_angle,
    quat_from_matrix,
    quat_multiply,
)
from animkit.typing import FloatArray

__all__ = ["Assembled", "AxisAngle", "InFrame", "PoseTarget", "Scaled"]


class Scaled(ChannelBase):
    """``factor * source(t)``: a channel in other units (degrees -> radians)."""

    def __init__(self, source: Channel, factor: float, shape: tuple[int, ...] = ()) -> None:
        self.source = source
        self.factor = factor
        self.shape = shape

    def sample(self, t: ArrayLike) -> FloatArray:
        return self.factor * np.asarray(self.source.sample(t), dtype=np.float64)

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        return self.factor * derivative_of(self.source, t, order)


class Assembled(ChannelBase):
    """A vector channel (D,) whose components ``parts`` (scalar channels) override
    those of ``base``: what a clip makes of ``position`` and ``position.y``."""

    def __init__(self, base: Channel, parts: Mapping[int, Channel], size: int) -> None:
        self.base = base
        self.parts = dict(parts)
        self.shape = (size,)

    def _combine(self, get: Callable[[Channel], FloatArray]) -> FloatArray:
        out = np.array(get(self.base), dtype=np.float64)
        for i, part in self.parts.items():
            out[..., i] = get(part)
        return out

    def sample(self, t: ArrayLike) -> FloatArray:
        return self._combine(lambda c: np.asarray(c.sample(t), dtype=np.float64))

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        return self._combine(lambda c: derivative_of(c, t, order))


class AxisAngle(ChannelBase):
    """A rotation (4,) about a fixed unit ``axis`` by a scalar ``angle`` channel (radians).

    ``derivative(t, k)`` is the world angular velocity (k = 1) or acceleration (k = 2),
    ``t.shape + (3,)``, as for quaternion curves.
    """

    shape = (4,)

    def __init__(self, axis: FloatArray, angle: Channel) -> None:
        self.axis = axis / np.linalg.norm(axis)
        self.angle = angle

    def sample(self, t: ArrayLike) -> FloatArray:
        a = np.asarray(self.angle.sample(t), dtype=np.float64)
        return quat_from_axis_angle(self.axis, a)

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        if order == 0:
            return self.sample(t)
        if order > 2:
            raise InputError("AxisAngle.derivative: orders 0, 1 and 2 are available")
        return derivative_of(self.angle, t, order)[..., None] * self.axis


class PoseTarget(ChannelBase):
    """Rigid transforms (4, 4) from a position channel (3,) and a rotation channel (4,)."""

    shape = (4, 4)

    def __init__(self, position: Channel, orientation: Channel) -> None:
        self.position = position
        self.orientation = orientation

    def sample(self, t: ArrayLike) -> FloatArray:
        p = np.asarray(self.position.sample(t), dtype=np.float64)
        q = np.asarray(self.orientation.sample(t), dtype=np.float64)
        q = q / np.linalg.norm(q, axis=-1, keepdims=True)
        out = np.zeros((*p.shape[:-1], 4, 4))
        out[..., :3, :3] = matrix_from_quat(q)
        out[..., :3, 3] = p
        out[..., 3, 3] = 1.0
        return out


class InFrame(ChannelBase):
    """A position (3,) or rotation (4,) channel given in one frame, seen from another:
    ``frame_from_source`` (4, 4), a rigid transform times a uniform scale, maps points
    (``T p``) or turns rotations (``R q``, the scale ignored). What a scene uses to give a
    figure IK targets in world coordinates when the figure stands in its own frame."""

    def __init__(self, source: Channel, frame_from_source: FloatArray, rotation: bool) -> None:
        m = np.asarray(frame_from_source, dtype=np.float64)
        self.source = source
        self.matrix = m
        self.rotation = rotation
        self.shape = (4,) if rotation else (3,)
        linear = m[:3, :3]
        s = float(np.cbrt(np.linalg.det(linear)))
        self._q = quat_from_matrix(linear / s)

    def sample(self, t: ArrayLike) -> FloatArray:
        v = np.asarray(self.source.sample(t), dtype=np.float64)
        if self.rotation:
            return quat_multiply(self._q, v)
        out: FloatArray = v @ self.matrix[:3, :3].T + self.matrix[:3, 3]
        return out

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        d = derivative_of(self.source, t, order)
        if self.rotation:
            if order == 0:
                return self.sample(t)
            out: FloatArray = d @ matrix_from_quat(self._q).T  # angular rates turn with the frame
            return out
        if order == 0:
            return self.sample(t)
        lin: FloatArray = d @ self.matrix[:3, :3].T
        return lin
