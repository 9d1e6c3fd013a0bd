"""The bouncing ball: a procedural damped bounce with squash and stretch (Lasseter 1987).

The height is the built-in expression channel
:func:`~animkit.channels.bouncing_ball` ``height * abs(sin(omega t + theta0)) * exp(-k t)``
(above the ball's radius); the ball rolls across at constant speed, spinning as it goes.
:func:`~animkit.channels.squash_stretch` of its position channel stretches it along the
motion at speed and squashes it flat on every impact, keeping its volume. The contacts fall
every ``pi / omega`` seconds: at 24 fps the defaults put a frame on each of them.

The squashed or stretched ball is placed so that its lowest point is where the round
ball's would be: on an impact the flattened ball sits on the ground, not in it nor above.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Unpack

import numpy as np

from animkit import channels as ch
from animkit._geometry import sphere_rings
from animkit.demos._common import (
    FloatArray,
    Stack,
    VideoKeywords,
    about,
    render_to,
    rotation_about,
    transforms,
    video_options,
)
from animkit.render import Camera, Ground, Mesh, OnionSkin

__all__ = ["DURATION", "RADIUS", "Bounce", "ball_channels", "bounce", "write_bounce"]

#: Length of the animation, seconds.
DURATION = 4.0
#: The ball's radius (world length unit).
RADIUS = 0.4
#: The bounce's parameters: a bounce every pi / omega = 0.5 s, starting at the top.
OMEGA, THETA0, DECAY, HEIGHT = 2.0 * math.pi, 0.5 * math.pi, 0.45, 2.0
#: Rolling speed along x (length units per second) and the start.
SPEED, START_X = 1.1, -2.2

_COLORS = ("#e8473c", "#f4f1ea", "#3b7dd8", "#f4f1ea", "#f2c230", "#f4f1ea")


def ball_channels() -> tuple[Stack, ch.SquashStretch]:
    """The ball centre's position channel (3,) and its squash and stretch (3, 3)."""
    height = ch.bouncing_ball(OMEGA, THETA0, DECAY, HEIGHT)
    x = ch.expression("x0 + v*t", {"x0": START_X, "v": SPEED}, name="ball.x")
    y = ch.expression("r + h", {"r": RADIUS, "h": height}, name="ball.y")
    position = Stack([x, y, ch.Constant(0.0)], "ball.position")
    stretch = ch.squash_stretch(
        position, strength=0.3, reference_speed=8.0, ground=RADIUS, contact=0.02
    )
    return position, stretch


def _beach_ball(gores: int = 6, per_gore: int = 8, rings: int = 18) -> list[Mesh]:
    """A unit-radius beach ball: ``gores`` coloured gores (one mesh each, outward-wound;
    together a closed sphere), meeting at poles on an axis tipped towards the camera so
    that the spin shows."""
    n = gores * per_gore
    ring = sphere_rings(rings, n)  # the rings between the poles
    verts_local = np.concatenate([ring, [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]])
    north, south = ring.shape[0], ring.shape[0] + 1
    axis = np.array([0.25, 0.45, 1.0]) / np.linalg.norm([0.25, 0.45, 1.0])
    u = np.cross([0.0, 1.0, 0.0], axis)
    u /= np.linalg.norm(u)
    frame = np.stack([u, np.cross(axis, u), axis], axis=1)  # local (x, y, z) -> world
    verts = verts_local @ frame.T
    out = []
    for g, color in enumerate(_COLORS[:gores]):
        faces = []
        for j in range(g * per_gore, (g + 1) * per_gore):
            k = (j + 1) % n
            faces.append((north, j, k))
            for i in range(rings - 2):
                a0, a1 = i * n + j, i * n + k
                b0, b1 = a0 + n, a1 + n
                faces += [(a0, b0, b1), (a0, b1, a1)]
            last = (rings - 2) * n
            faces.append((south, last + k, last + j))
        out.append(Mesh(verts, faces, color, closed=True, name=f"gore{g}"))
    return out


@dataclass(frozen=True, eq=False)
class Bounce:
    """The bounce sampled at frame times.

    Attributes:
        times: (F,) seconds.
        centre: (F, 3) the ball's centre from the channels (round ball), world.
        stretch: (F, 3, 3) squash and stretch matrices (determinant 1), world axes.
        spin: (F,) the rolling angle about z, radians (distance / radius).
        drawn_centre: (F, 3) where the deformed ball is drawn (its lowest point kept).
    """

    times: FloatArray
    centre: FloatArray
    stretch: FloatArray
    spin: FloatArray
    drawn_centre: FloatArray

    @cached_property
    def _gores(self) -> list[Mesh]:
        return _beach_ball()

    def object_to_world(self, frame: int) -> FloatArray:
        """(4, 4) the ball's placement at ``frame``: ``T(centre) M R(spin) S(radius)``."""
        rot = rotation_about((0.0, 0.0, 1.0), self.spin[frame]) * RADIUS
        place = transforms(rot, self.drawn_centre[frame])
        return about(self.stretch[frame], self.drawn_centre[frame]) @ place

    def meshes(self, frame: int) -> list[Mesh]:
        """The ball's meshes at ``frame``, world space."""
        m = self.object_to_world(frame)
        return [g.transformed(m) for g in self._gores]


def bounce(fps: float = 24.0) -> Bounce:
    """Sample the bounce at ``fps`` over :data:`DURATION` (frame ``i`` at ``i / fps`` s)."""
    times = video_options(fps=fps).times(DURATION)
    position, stretch = ball_channels()
    centre = position.sample(times)
    m = stretch.sample(times)
    spin = -(centre[:, 0] - START_X) / RADIUS
    # how far below its centre the deformed mesh reaches: its lowest vertex
    vertices = np.concatenate([g.vertices for g in _beach_ball()])
    shape = m @ rotation_about((0.0, 0.0, 1.0), spin) * RADIUS  # (F, 3, 3)
    below = -(vertices @ np.swapaxes(shape, -1, -2))[..., 1].min(axis=-1)
    drawn = centre.copy()
    drawn[:, 1] += below - RADIUS  # the lowest point stays where the round ball's is
    return Bounce(times, centre, m, spin, drawn)


def write_bounce(
    out: str | os.PathLike[str] = "bounce.mp4",
    *,
    onion: bool = True,
    **options: Unpack[VideoKeywords],
) -> Path:
    """Render the bouncing ball to ``out`` (.mp4, .gif, or a folder of PNGs).

    Args:
        options: :class:`~animkit.demos._common.VideoKeywords`.
        onion: show ghosts of the last frames (the spacing of the drawings).
    """
    opts = video_options(**options)
    b = bounce(opts.fps)
    n = opts.count(DURATION)
    camera = Camera((0.0, 1.45, 6.2), (0.0, 1.2, 0.0), fov=math.radians(42.0))
    return render_to(
        out,
        (b.meshes(i) for i in range(n)),
        camera,
        opts,
        n,
        ground=Ground(tile=0.7, colors=("#7f9cb0", "#6f8ca0"), shadow=0.65),
        onion=OnionSkin(before=3, step=2, opacity=0.3, tint=0.25) if onion else None,
    )
