"""Channels: everything that varies in time, and clips that bind channels to targets.

The protocol (:mod:`~animkit.channels.protocol`): a channel answers ``sample(t)`` for
times ``t`` (seconds, any shape) with values ``t.shape + shape``; :func:`as_channel` turns
curves and constants into channels. On top of it:

- procedural channels: :func:`expression` (a safe formula of ``t`` and parameters that may
  be animated), the built-ins :func:`clock` and :func:`bouncing_ball`;
- the principles of animation as modifiers: :func:`squash_stretch`,
  :func:`anticipation`, :func:`follow_through`, and timing: :func:`timing_chart`,
  :func:`retime`, :func:`retime_keys`, :func:`ease_between`, :func:`hold`;
- :class:`Clip` (channels bound to paths such as ``"objects/ball/position.y"``, sampled
  into :class:`Poses`) and :class:`LayerStack` (clips blended as cels).

Example::

    import animkit as ak
    import animkit.io.scenefile.paths              # the scene files' path names
    ch = ak.channels
    y = ch.bouncing_ball(omega=6.0, theta0=0.3, k=0.8)
    clip = ch.Clip({"objects/ball/position.y": y,
                    "objects/ball/stretch": ch.squash_stretch(y, strength=0.6)})
    poses = clip.sample_frames(0, 48, fps=24)      # poses["objects/ball/position"]: (49, 3)
"""

from __future__ import annotations

from animkit.channels.clip import BLEND_KINDS, Animation, Clip, Poses, Target, parse_path
from animkit.channels.expression import (
    CONSTANTS,
    FUNCTIONS,
    Expression,
    ExpressionError,
    expression,
)
from animkit.channels.layers import BLEND_MODES, Layer, LayerStack
from animkit.channels.modifiers import (
    Offset,
    SquashStretch,
    anticipation,
    follow_through,
    squash_stretch,
)
from animkit.channels.procedural import ClockHands, bouncing_ball, clock
from animkit.channels.protocol import (
    Channel,
    ChannelBase,
    ChannelError,
    ChannelLike,
    Component,
    Constant,
    CurveChannel,
    Differentiable,
    as_channel,
    channel_shape,
    frame_times,
)
from animkit.channels.timing import (
    Retimed,
    ease_between,
    hold,
    retime,
    retime_keys,
    timing_chart,
)

__all__ = [
    "BLEND_KINDS",
    "BLEND_MODES",
    "CONSTANTS",
    "FUNCTIONS",
    "Animation",
    "Channel",
    "ChannelBase",
    "ChannelError",
    "ChannelLike",
    "Clip",
    "ClockHands",
    "Component",
    "Constant",
    "CurveChannel",
    "Differentiable",
    "Expression",
    "ExpressionError",
    "Layer",
    "LayerStack",
    "Offset",
    "Poses",
    "Retimed",
    "SquashStretch",
    "Target",
    "anticipation",
    "as_channel",
    "bouncing_ball",
    "channel_shape",
    "clock",
    "ease_between",
    "expression",
    "follow_through",
    "frame_times",
    "hold",
    "parse_path",
    "retime",
    "retime_keys",
    "squash_stretch",
    "timing_chart",
]
