"""The ragdoll: a figure with anthropometric masses pushed off a ledge onto the ground.

A 31-parameter figure with motion-capture names (``Hips`` a free root, Ball spine, neck,
hips and shoulders, hinged knees and elbows, each joint limited; metres, ``+y`` up) gets
de Leva's segment masses for 70 kg (:func:`animkit.dynamics.anthropometric`). It stands on
the edge of a ledge 1 m high, is pushed forward and spun a little, and
:func:`animkit.dynamics.simulate` does the rest: it falls, tumbles, lands on the ground
(friction 0.8, every joint a contact point) and comes to rest, its joints held inside their
limits and lightly damped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Unpack

import numpy as np

from animkit import dynamics as dyn
from animkit.demos._common import OutPath, VideoKeywords, render_to, video_frames
from animkit.render import Camera, Ground, Mesh, SkeletonPose, SkeletonStyle, box, motion_style
from animkit.skeleton import Ball, Fixed, Free, Revolute, Skeleton, SkeletonBuilder
from animkit.typing import FloatArray

__all__ = ["DURATION", "LEDGE_HEIGHT", "Ragdoll", "ragdoll", "ragdoll_skeleton", "write_ragdoll"]

#: Seconds simulated.
DURATION = 3.0
#: The ledge's top above the ground, metres.
LEDGE_HEIGHT = 1.0
_HIP_HEIGHT = 0.97  # the toes on the ledge
_STEP = 1 / 240  # longest simulation step, seconds
_UP = (0.0, 1.0, 0.0)
_GRAVITY = (0.0, -9.81, 0.0)


def ragdoll_skeleton() -> Skeleton:
    """The ragdoll's figure (see the module docstring), standing with the hips at
    :data:`LEDGE_HEIGHT` + 0.97 m."""
    b = SkeletonBuilder().add(
        "Hips", Free("ZYX"), rest=(0.0, LEDGE_HEIGHT + _HIP_HEIGHT, 0.0, 0.0, 0.0, 0.0)
    )
    low, high = (-0.5, -0.4, -0.4), (0.5, 0.4, 0.4)  # the spine's limits
    b.add("Spine", Ball("ZXY"), parent="Hips", offset=(0, 0.12, 0), lower=low, upper=high)
    b.add("Chest", Ball("ZXY"), parent="Spine", offset=(0, 0.22, 0), lower=low, upper=high)
    b.add("Neck", Ball("ZXY"), parent="Chest", offset=(0, 0.24, 0), lower=low, upper=high)
    b.add("Head", Fixed(), parent="Neck", offset=(0, 0.1, 0))
    b.add("HeadTop", Fixed(), parent="Head", offset=(0.02, 0.16, 0))
    for side, s in (("Left", -1.0), ("Right", 1.0)):
        b.add(f"{side}UpLeg", Ball("ZXY"), parent="Hips", offset=(0, -0.06, 0.1 * s),
              lower=(-1.6, -0.5, -0.6), upper=(0.6, 0.5, 0.6))  # fmt: skip
        b.add(f"{side}Leg", Revolute((0, 0, 1)), parent=f"{side}UpLeg", offset=(0, -0.43, 0),
              lower=(-2.4,), upper=(0.0,))  # fmt: skip
        b.add(f"{side}Foot", Fixed(), parent=f"{side}Leg", offset=(0, -0.42, 0))
        b.add(f"{side}Toe", Fixed(), parent=f"{side}Foot", offset=(0.16, -0.06, 0))
        b.add(f"{side}Shoulder", Fixed(), parent="Chest", offset=(0, 0.2, 0.05 * s))
        b.add(f"{side}Arm", Ball("ZXY"), parent=f"{side}Shoulder", offset=(0, 0, 0.14 * s),
              lower=(-1.5, -1.0, -1.2), upper=(1.5, 1.0, 1.2))  # fmt: skip
        b.add(f"{side}ForeArm", Revolute((0, 0, 1)), parent=f"{side}Arm",
              offset=(0, -0.29, 0), lower=(0.0,), upper=(2.4,))  # fmt: skip
        b.add(f"{side}Hand", Fixed(), parent=f"{side}ForeArm", offset=(0, -0.26, 0))
        b.add(f"{side}HandTip", Fixed(), parent=f"{side}Hand", offset=(0, -0.18, 0))
    sk = b.build()
    return sk.with_bodies(dyn.anthropometric(sk, total_mass=70.0))


@dataclass
class Ragdoll:
    """The simulated fall: the figure, its motion (frames every 1 / fps s) and the ledge."""

    skeleton: Skeleton
    motion: dyn.SimulatedMotion

    @cached_property
    def positions(self) -> FloatArray:
        """(F, J, 3) joint positions, metres."""
        return self.motion.positions()

    def meshes(self, frame: int) -> list[Mesh | SkeletonPose]:
        """The ledge and the figure at ``frame``."""
        style = motion_style(self.skeleton.names, SkeletonStyle(joint_radius=0.035))
        ledge = box((2.0, LEDGE_HEIGHT, 2.0), "#a0907a").placed(
            position=(-1.0 + 0.12, LEDGE_HEIGHT / 2, 0.0)
        )
        return [ledge, SkeletonPose(self.positions[frame], self.skeleton.parents, style)]

    def camera(self) -> Camera:
        """A still camera beside the ledge, looking at where the figure lands."""
        return Camera((1.6, 2.2, 6.4), (0.8, 1.0, 0.0), fov=math.radians(45.0))


def ragdoll(fps: float = 24.0, duration: float = DURATION) -> Ragdoll:
    """Simulate the fall for ``duration`` seconds, frames at ``fps``."""
    sk = ragdoll_skeleton()
    p0 = sk.rest.copy()
    pd0 = np.zeros(sk.dof)
    pd0[sk.param_index("Hips.tx")] = 1.6  # the push
    pd0[sk.param_index("Hips.z")] = -1.5  # pitching forward
    pd0[sk.param_index("Hips.x")] = 0.6  # and rolling a little
    floor = dyn.Ground(height=0.0, friction=0.8, up=_UP)
    ledge = dyn.Ground(height=LEDGE_HEIGHT, friction=0.8, up=_UP,
                       bounds=((-3.0, 0.0, -1.0), (0.12, LEDGE_HEIGHT, 1.0)))  # fmt: skip
    dt = 1.0 / fps
    substeps = max(1, math.ceil(dt / _STEP - 1e-9))
    motion = dyn.simulate(sk, p0, pd0, duration, dt=dt, substeps=substeps,
                          contacts=[floor, ledge], damping=0.5, gravity=_GRAVITY)  # fmt: skip
    return Ragdoll(sk, motion)


def write_ragdoll(out: OutPath = "ragdoll.mp4", **options: Unpack[VideoKeywords]) -> Path:
    """Render the ragdoll to ``out`` (.mp4, .gif, or a folder of PNGs), with the
    :class:`~animkit.demos._common.VideoKeywords` ``options``."""
    opts, n = video_frames(options, DURATION)
    r = ragdoll(opts.fps, duration=(n - 1) / opts.fps if n > 1 else 1.0 / opts.fps)
    ground = Ground(tile=0.5, colors=("#9aa19a", "#8a918a"), shadow=0.55)
    return render_to(out, (r.meshes(i) for i in range(n)), r.camera(), opts, n, ground=ground)
