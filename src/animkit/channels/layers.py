"""Layers: clips stacked like cels, blended by weights that are themselves channels.

A :class:`LayerStack` samples its layers bottom to top. Each :class:`Layer` blends the
properties its source drives into what the layers below produced (``below``; a property
nothing below drives starts at its default), with its weight ``w(t)`` (a scalar channel
or a number):

==========  ==============================  ======================================
kind        ``"override"``                  ``"additive"``
==========  ==============================  ======================================
vector      ``(1 - w) below + w v``         ``below + w v``
scale       ``(1 - w) below + w v``         ``below * (1 + w (v - 1))``
rotation    ``slerp(below, v, w)``          ``below ⊗ slerp(1, v, w)`` (local frame)
visibility  ``(1 - w) below + w v``         refused
matrix      ``(1 - w) below + w v``         ``below @ ((1 - w) I + w v)``
==========  ==============================  ======================================

Only the components a layer's clip binds are blended (a layer binding
``objects/ball/position.y`` leaves x and z to the layers below). Rotations blend on the
sphere (slerp on the shorter arc, quaternion products), never component by component.
Override weights are meant to lie in [0, 1]; constant ones outside are refused, animated
ones extrapolate the blend.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from animkit.channels.clip import Animation, Poses, Target, default_poses, sample_frames
from animkit.channels.protocol import (
    Channel,
    ChannelError,
    ChannelLike,
    Constant,
    FloatArray,
    as_channel,
    channel_shape,
)
from animkit.rotations import quat_multiply, slerp

__all__ = ["BLEND_MODES", "Layer", "LayerStack"]

BLEND_MODES = ("override", "additive")


class Layer:
    """One layer: an animation (a :class:`~animkit.channels.Clip` or a stack), a weight, a mode.

    Attributes:
        source: what the layer plays: anything with ``targets`` and ``sample(t) -> Poses``.
        weight: scalar channel (a number becomes a constant channel).
        mode: ``"override"`` or ``"additive"``.
        name: a label for error messages.
    """

    def __init__(
        self,
        source: Animation,
        weight: ChannelLike = 1.0,
        mode: str = "override",
        name: str = "",
    ) -> None:
        label = f"layer {name!r}" if name else "layer"
        if not (hasattr(source, "targets") and callable(getattr(source, "sample", None))):
            raise ChannelError(
                f"{label}: source: expected a Clip or a LayerStack, found {type(source).__name__}"
            )
        if mode not in BLEND_MODES:
            raise ChannelError(
                f"{label}: mode: expected one of {', '.join(BLEND_MODES)}; found {mode!r}"
            )
        w = as_channel(weight, f"{label}: weight")
        if channel_shape(w, f"{label}: weight") != ():
            raise ChannelError(
                f"{label}: weight: expected a scalar channel, found shape {channel_shape(w)}"
            )
        if mode == "override" and isinstance(w, Constant) and not 0.0 <= float(w.value) <= 1.0:
            raise ChannelError(
                f"{label}: weight: an override weight must lie in [0, 1], found {float(w.value):g}"
            )
        if mode == "additive":
            for path, target in source.targets.items():
                if target.kind == "visibility":
                    raise ChannelError(
                        f"{label}: {path}: visibility cannot be blended additively; use an "
                        "override layer"
                    )
        self.source = source
        self.weight: Channel = w
        self.mode = mode
        self.name = name

    def __repr__(self) -> str:
        return f"Layer({self.source!r}, mode={self.mode!r}, name={self.name!r})"


def _expand(w: FloatArray, ndim: int) -> FloatArray:
    return w.reshape(w.shape + (1,) * ndim)


def _blend(
    target: Target, below: FloatArray, value: FloatArray, w: FloatArray, mode: str
) -> FloatArray:
    kind = target.kind
    ww = _expand(w, len(target.shape))
    if kind == "rotation":
        if mode == "override":
            return slerp(below, value, w)
        identity = np.broadcast_to(np.array([1.0, 0.0, 0.0, 0.0]), value.shape)
        return quat_multiply(below, slerp(identity, value, w))
    if mode == "override":
        return (1.0 - ww) * below + ww * value
    if kind == "scale":
        return below * (1.0 + ww * (value - 1.0))
    if kind == "matrix":
        return below @ ((1.0 - ww) * np.eye(3) + ww * value)
    return below + ww * value


class LayerStack:
    """Layers blended bottom (first) to top (last); samples like a clip.

    Attributes:
        layers: the layers, bottom first.
        targets: property path -> :class:`Target`, for every property any layer drives.
    """

    def __init__(self, layers: Sequence[Layer]) -> None:
        if isinstance(layers, Layer) or not isinstance(layers, Sequence) or not layers:
            raise ChannelError("layers: expected a non-empty sequence of Layer objects")
        for i, layer in enumerate(layers):
            if not isinstance(layer, Layer):
                raise ChannelError(f"layers[{i}]: expected a Layer, found {type(layer).__name__}")
        self.layers = tuple(layers)
        self.targets: dict[str, Target] = {}
        for layer in self.layers:
            for path, target in layer.source.targets.items():
                self.targets.setdefault(path, target)

    def __repr__(self) -> str:
        return f"LayerStack({list(self.layers)})"

    def sample(self, t: ArrayLike) -> Poses:
        """Blend every layer at times ``t`` (seconds, any shape) -> :class:`Poses`."""
        tt = np.asarray(t, dtype=np.float64)
        values, bound = default_poses(self.targets, tt)
        for layer in self.layers:
            poses = layer.source.sample(tt)
            w = np.broadcast_to(np.asarray(layer.weight.sample(tt), dtype=np.float64), tt.shape)
            for path in poses:
                target = self.targets[path]
                mask = poses.bound[path]
                if not mask.any():
                    continue
                mixed = _blend(target, values[path], poses[path], w, layer.mode)
                if mask.all():
                    values[path] = mixed
                else:
                    values[path][..., mask] = mixed[..., mask]
                bound[path] = bound[path] | mask
        return Poses(tt, values, self.targets, bound)

    def sample_frames(self, first: int, last: int, fps: float) -> Poses:
        """Frames ``first .. last`` (inclusive, frame f at f / fps seconds) -> :class:`Poses`."""
        return sample_frames(self, first, last, fps)
