"""The clock: a classical procedural animation, three hands driven by one parameter.

:func:`~animkit.channels.clock` makes the hour, minute and second hands' angles from one
``seconds`` channel, so they always agree. Here the clock runs sixty times fast from
10:08:30 (``seconds = 36510 + 60 t``, an :func:`~animkit.channels.expression`): the
second hand sweeps a turn each second, the minute hand a minute, and the hour hand
creeps on; a pendulum below swings on its own expression, ``0.22 sin(2 pi t)``.
The clock hangs on a wall, which catches its shadow.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Unpack

import numpy as np

from animkit import channels as ch
from animkit.demos._common import (
    FloatArray,
    OutPath,
    VideoKeywords,
    render_to,
    rotation_about,
    transforms,
    video_frames,
    video_options,
)
from animkit.render import Camera, Ground, Mesh, box, cylinder, sphere

__all__ = [
    "DURATION",
    "RATE",
    "START",
    "Clock",
    "clock_animation",
    "clock_channels",
    "clock_face",
    "write_clock",
]

#: Length of the animation, seconds.
DURATION = 4.0
#: The time the clock shows at t = 0: seconds after 12:00:00 (10:08:30).
START = 10 * 3600 + 8 * 60 + 30
#: Clock seconds per second of animation.
RATE = 60.0
_FACE_R = 1.0
_Z = (0.0, 0.0, 1.0)

#: the hands: (name, length, width, thickness, tail, colour, height above the face)
_HANDS = (
    ("hour", 0.5, 0.075, 0.025, 0.1, "#1f2329", 0.035),
    ("minute", 0.78, 0.05, 0.02, 0.12, "#1f2329", 0.06),
    ("second", 0.86, 0.016, 0.012, 0.22, "#d23c2c", 0.082),
)


def clock_channels(
    start: float = START, rate: float = RATE
) -> tuple[ch.ClockHands, ch.Expression, ch.Expression]:
    """The hands (:class:`~animkit.channels.ClockHands`), the ``seconds`` channel that
    drives them (``start + rate t``: the time shown, seconds after 12:00:00) and the
    pendulum's angle (radians, + towards +x)."""
    seconds = ch.expression(
        "s0 + rate*t", {"s0": float(start), "rate": float(rate)}, name="seconds"
    )
    pendulum = ch.expression("a*sin(tau*t)", {"a": 0.22}, name="pendulum")
    return ch.clock(seconds), seconds, pendulum


def _hand_mesh(length: float, width: float, thick: float, tail: float, color: str) -> Mesh:
    """A hand pointing to 12 (``+y``) from the centre, with a short tail behind it."""
    span = length + tail
    return box((width, span, thick), color).placed(position=(0.0, 0.5 * span - tail, 0.0))


@dataclass(frozen=True)
class _Parts:
    still: list[Mesh]
    hands: list[Mesh]
    rod: Mesh
    bob: Mesh


def clock_face() -> list[Mesh]:
    """The case, the dial and its 60 marks (bold at the hours), in world space: the dial
    faces ``+z`` and its centre is at the origin."""
    case_turn = (math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0)  # +y onto +z
    parts = [
        cylinder(_FACE_R + 0.12, 0.12, "#6b3f24", segments=64).placed((0, 0, -0.04), case_turn),
        cylinder(_FACE_R, 0.02, "#f5efe2", segments=64).placed((0, 0, 0.025), case_turn),
        sphere(0.05, "#c9a24a", subdivisions=2).placed((0.0, 0.0, 0.09)),
    ]
    for k in range(60):
        a = 2.0 * math.pi * k / 60
        hour = k % 5 == 0
        size = (0.05, 0.16, 0.01) if hour else (0.015, 0.06, 0.01)
        r = _FACE_R - (0.12 if hour else 0.07)
        turn = (math.cos(-a / 2), 0.0, 0.0, math.sin(-a / 2))  # clockwise from 12
        parts.append(box(size, "#2a2d33").placed((r * math.sin(a), r * math.cos(a), 0.04), turn))
    return parts


@dataclass(frozen=True, eq=False)
class Clock:
    """The clock sampled at frame times.

    Attributes:
        times: (F,) seconds.
        seconds: (F,) the time shown, seconds after 12:00:00.
        angles: (F, 3) hour, minute and second hands' angles, clockwise from 12, radians.
        pendulum: (F,) the pendulum's angle, radians.
    """

    times: FloatArray
    seconds: FloatArray
    angles: FloatArray
    pendulum: FloatArray

    @cached_property
    def _parts(self) -> _Parts:
        hands = [_hand_mesh(*spec[1:6]) for spec in _HANDS]
        rod = box((0.03, 1.0, 0.02), "#c9a24a").placed(position=(0.0, -0.5, 0.0))
        bob = cylinder(0.16, 0.05, "#c9a24a", segments=40).placed(
            position=(0.0, -1.0, 0.0), rotation=(math.cos(math.pi / 4), math.sin(math.pi / 4), 0, 0)
        )
        return _Parts(clock_face(), hands, rod, bob)

    def hand_to_world(self, frame: int) -> FloatArray:
        """(3, 4, 4) placements of the hour, minute and second hands at ``frame``."""
        rot = rotation_about(_Z, -self.angles[frame])  # clockwise seen from the front
        lift = np.array([[0.0, 0.0, spec[6]] for spec in _HANDS])
        return transforms(rot, lift)

    def meshes(self, frame: int) -> list[Mesh]:
        """The clock at ``frame``, world space."""
        p = self._parts
        out = list(p.still)
        out += [m.transformed(x) for m, x in zip(p.hands, self.hand_to_world(frame), strict=True)]
        swing = transforms(rotation_about(_Z, self.pendulum[frame]), [0.0, -_FACE_R - 0.05, -0.1])
        out += [p.rod.transformed(swing), p.bob.transformed(swing)]
        return out


def clock_animation(fps: float = 24.0, start: float = START, rate: float = RATE) -> Clock:
    """Sample the clock at ``fps`` over :data:`DURATION` (frame ``i`` at ``i / fps`` s),
    showing ``start + rate t`` (see :func:`clock_channels`)."""
    times = video_options(fps=fps).times(DURATION)
    hands, seconds, pendulum = clock_channels(start, rate)
    angles = np.stack([hands.hour(times), hands.minute(times), hands.second(times)], axis=-1)
    return Clock(times, seconds(times), angles, pendulum(times))


def write_clock(out: OutPath = "clock.mp4", **options: Unpack[VideoKeywords]) -> Path:
    """Render the clock to ``out`` (.mp4, .gif, or a folder of PNGs), with the
    :class:`~animkit.demos._common.VideoKeywords` ``options``."""
    opts, n = video_frames(options, DURATION)
    c = clock_animation(opts.fps)
    camera = Camera((0.9, 0.2, 5.6), (0.0, -0.55, 0.0), fov=math.radians(40.0))
    wall = Ground(
        height=-0.2,
        up=(0.0, 0.0, 1.0),
        kind="grid",
        tile=0.5,
        colors=("#c9c0ae", "#b8ae9a"),
        line_width=0.03,
        shadow=0.5,
    )
    return render_to(out, (c.meshes(i) for i in range(n)), camera, opts, n, ground=wall)
