"""The reach: a robot arm follows a moving target, solved by IK at every frame.

The target flies a closed loop keyed as a periodic cubic spline
(:func:`animkit.curves.cubic_spline` with ``bc="periodic"``, repeated by ``"cycle"``
extrapolation). The arm -- a turntable, a shoulder, an elbow and a wrist, four hinges for
a three-dimensional target, so one degree of freedom to spare -- keeps its gripper on the
target: :func:`animkit.ik.solve_motion` solves a :class:`~animkit.ik.Position`
constraint at every frame, warm-started from the frame before, with a
:class:`~animkit.ik.NaturalPose` objective that spends the spare freedom on staying close
to a comfortable pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Unpack

import numpy as np

from animkit.curves import Curve, cubic_spline
from animkit.demos._common import (
    FloatArray,
    OutPath,
    VideoKeywords,
    render_to,
    video_frames,
    video_options,
)
from animkit.ik import IKResult, NaturalPose, Position, solve_motion
from animkit.render import Camera, Ground, Mesh, box, capsule, cylinder, sphere
from animkit.skeleton import Fixed, Motion, Revolute, Skeleton, SkeletonBuilder

__all__ = ["DURATION", "PERIOD", "Reach", "arm_skeleton", "reach", "target_path", "write_reach"]

#: Length of the animation, seconds.
DURATION = 4.0
#: One loop of the target, seconds.
PERIOD = 4.0
#: Lengths of the upper arm, the forearm and the hand (to the gripper's tip).
LINKS = (1.0, 0.85, 0.3)

_ORANGE = "#ef8a2a"
_DARK = "#3a3f47"
_Z = (math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0)  # turns +y onto +z


def arm_skeleton() -> Skeleton:
    """The arm: ``waist`` (about y, on a pedestal 0.45 high), ``shoulder``, ``elbow`` and
    ``wrist`` (about z), and the gripper's ``tip``. Lengths :data:`LINKS`; radians."""
    upper, fore, hand = LINKS
    builder = SkeletonBuilder().add("pedestal", Fixed())
    builder.add("waist", Revolute((0, 1, 0)), parent="pedestal", offset=(0, 0.45, 0))
    # (joint, parent, its height up the parent's link, rest, +-limit): hinges about z
    for name, parent, length, rest, limit in (
        ("shoulder", "waist", 0.25, -0.6, 2.0),
        ("elbow", "shoulder", upper, -1.0, 2.6),
        ("wrist", "elbow", fore, -0.6, 2.0),
    ):
        builder.add(
            name,
            Revolute((0, 0, 1)),
            parent=parent,
            offset=(0, length, 0),
            rest=rest,
            lower=-limit,
            upper=limit,
        )
    return builder.add("tip", Fixed(), parent="wrist", offset=(0, hand, 0)).build()


def target_path() -> Curve:
    """The target's loop: a periodic cubic spline through 8 keys, one turn per
    :data:`PERIOD` seconds, repeating (world positions (3,), length units)."""
    s = 2.0 * np.pi * np.arange(9) / 8
    keys = np.stack(
        [1.3 + 0.35 * np.cos(s), 1.0 + 0.45 * np.sin(2.0 * s), 0.8 * np.sin(s)], axis=-1
    )
    keys[-1] = keys[0]
    times = PERIOD * np.arange(9) / 8
    return cubic_spline(times, keys, bc="periodic", extrapolation="cycle")


@dataclass(frozen=True, eq=False)
class Reach:
    """The reach solved at frame times.

    Attributes:
        times: (F,) seconds.
        skeleton: :func:`arm_skeleton`.
        motion: the solved motion, params (F, P).
        ik: the :class:`~animkit.ik.IKResult` of every frame (fields (F,)).
        target: (F, 3) the target's positions.
    """

    times: FloatArray
    skeleton: Skeleton
    motion: Motion
    ik: IKResult
    target: FloatArray

    @cached_property
    def joint_to_world(self) -> FloatArray:
        """(F, J, 4, 4) joint_to_world at every frame."""
        return self.skeleton.fk(self.motion.params)

    @cached_property
    def _scenery(self) -> list[Mesh]:
        loop = target_path()(np.linspace(0.0, PERIOD, 64, endpoint=False))
        dot = sphere(0.018, "#f2f2f2", subdivisions=0)
        pedestal = [
            cylinder(0.34, 0.06, _DARK, segments=32).placed((0.0, 0.03, 0.0)),
            cylinder(0.22, 0.4, "#5b616b", segments=32).placed((0.0, 0.25, 0.0)),
        ]
        return pedestal + [dot.placed(p) for p in loop]

    def meshes(self, frame: int) -> list[Mesh]:
        """The arm, the target and its path at ``frame``, world space."""
        x = self.joint_to_world[frame]
        sk = self.skeleton
        waist, shoulder, elbow, wrist = (
            x[sk.joint_index(n)] for n in ("waist", "shoulder", "elbow", "wrist")
        )
        upper, fore, hand = LINKS
        out = list(self._scenery)
        out.append(cylinder(0.2, 0.16, _DARK, segments=28).placed((0, 0.08, 0)).transformed(waist))
        out.append(box((0.22, 0.22, 0.3), _ORANGE).placed((0, 0.16, 0)).transformed(waist))
        for frame_, length, radius in ((shoulder, upper, 0.075), (elbow, fore, 0.06)):
            out.append(
                capsule(radius, length, _ORANGE).placed((0, 0.5 * length, 0)).transformed(frame_)
            )
            out.append(cylinder(radius * 1.45, 0.24, _DARK).placed(rotation=_Z).transformed(frame_))
        out.append(cylinder(0.07, 0.18, _DARK).placed(rotation=_Z).transformed(wrist))
        out.append(box((0.08, 0.12, 0.16), _ORANGE).placed((0, 0.1, 0)).transformed(wrist))
        for side in (-1.0, 1.0):
            finger = box((0.03, 0.17, 0.03), "#d9dce1").placed((0, hand - 0.03, 0.075 * side))
            out.append(finger.transformed(wrist))
        out.append(sphere(0.055, "#e0413a", subdivisions=2).placed(self.target[frame]))
        return out


def reach(fps: float = 24.0) -> Reach:
    """Solve the reach at ``fps`` over :data:`DURATION` (frame ``i`` at ``i / fps`` s)."""
    times = video_options(fps=fps).times(DURATION)
    sk = arm_skeleton()
    path = target_path()
    motion, result = solve_motion(
        sk,
        Position("tip", path),
        times,
        objective=NaturalPose(weight=0.05),
        return_result=True,
        position_tolerance=1e-7,
    )
    return Reach(times, sk, motion, result, path(times))


def write_reach(out: OutPath = "reach.mp4", **options: Unpack[VideoKeywords]) -> Path:
    """Render the reach to ``out`` (.mp4, .gif, or a folder of PNGs), with the
    :class:`~animkit.demos._common.VideoKeywords` ``options``."""
    opts, n = video_frames(options, DURATION)
    r = reach(opts.fps)
    camera = Camera((2.7, 2.0, 3.6), (0.7, 0.95, 0.0), fov=math.radians(42.0))
    ground = Ground(tile=0.5, colors=("#8e959e", "#7f868f"), shadow=0.6)
    return render_to(out, (r.meshes(i) for i in range(n)), camera, opts, n, ground=ground)
