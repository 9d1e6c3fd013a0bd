"""The lamp's springy cable: secondary motion driven by the hop (follow-through by physics).

The cable is a chain of hinged links (about the lamp's z, in the plane of the hop) leaving
the back of the base. Its root follows the base frame by frame (a free joint set to the
base's pose); the links are springs held at their rest curve, swung by the base's
accelerations through :func:`animkit.dynamics.secondary`: the cable lags at the push-off,
whips in the flight and settles after the landing, while a lamp that stands still keeps
its cable still.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from animkit import dynamics as dyn
from animkit.render import Mesh, capsule, sphere
from animkit.rotations import euler_from_matrix
from animkit.skeleton import Fixed, Free, Motion, Revolute, Skeleton, SkeletonBuilder
from animkit.typing import FloatArray

__all__ = ["CABLE_JOINTS", "Cable", "cable_skeleton"]

#: The cable's links (each a hinge about the lamp's z).
CABLE_JOINTS = ("cable1", "cable2", "cable3", "cable4", "cable5")
_LINK = 0.16  # length of a link
_REST = (-1.0, 0.4, 0.35, 0.3, 0.25)  # the rest curve: up and back, drooping
_MASS = 0.03  # per link
_STIFFNESS = (20.0, 10.0, 5.0, 2.5, 1.2)  # torque per radian, stiffest at the plug
_DAMPING = 0.05
_RADIUS = 0.018
_COLOR = "#2b2d31"


def cable_skeleton(plug: tuple[float, float, float]) -> Skeleton:
    """The cable with its root at the base's frame (a free joint) and its plug at ``plug``
    (3,) in that frame; each link's body a thin rod."""
    b = SkeletonBuilder().add("base", Free("ZYX"))
    b.add("plug", Fixed(), parent="base", offset=plug)
    parent, offset = "plug", (0.0, 0.0, 0.0)
    for name, rest in zip(CABLE_JOINTS, _REST, strict=True):
        b.add(name, Revolute((0, 0, 1)), parent=parent, offset=offset, rest=rest)
        parent, offset = name, (-_LINK, 0.0, 0.0)
    b.add("tip", Fixed(), parent=parent, offset=offset)
    sk = b.build()
    rod = _MASS * _LINK**2 / 12.0
    bodies = {
        name: dyn.Body(_MASS, (-0.5 * _LINK, 0.0, 0.0), (1e-3 * rod, rod, rod))
        for name in CABLE_JOINTS
    }
    return sk.with_bodies(dyn.Bodies(bodies))


@dataclass(frozen=True, eq=False)
class Cable:
    """The cable over the frames of a motion: ``motion`` of :func:`cable_skeleton`."""

    motion: Motion

    @classmethod
    def follow(
        cls, times: FloatArray, base_to_world: FloatArray, plug: tuple[float, float, float]
    ) -> Cable:
        """The cable behind a base at ``base_to_world`` (F, 4, 4) at evenly spaced
        ``times`` (F,) seconds; gravity -y, 9.81 length units per s²."""
        sk = cable_skeleton(plug)
        frames = times.shape[0]
        params = np.broadcast_to(sk.rest, (frames, sk.dof)).copy()
        params[:, :3] = base_to_world[:, :3, 3]
        angles = euler_from_matrix(base_to_world[:, :3, :3], "ZYX")
        params[:, 3:6] = np.unwrap(angles, axis=0)
        frame_time = float(times[1] - times[0]) if frames > 1 else 1.0 / 24.0
        primary = Motion(sk, params, frame_time, start_time=float(times[0]))
        moved = dyn.secondary(
            primary,
            list(CABLE_JOINTS),
            stiffness=np.array(_STIFFNESS),
            damping=_DAMPING,
            gravity=(0.0, -9.81, 0.0),
            max_step=1 / 240,
        )
        return cls(moved)

    @cached_property
    def joint_to_world(self) -> FloatArray:
        """(F, J, 4, 4) of the cable's joints."""
        out: FloatArray = self.motion.skeleton.fk(self.motion.params)
        return out

    @property
    def bend(self) -> FloatArray:
        """(F, links) each link's angle off its rest curve, radians."""
        sk = self.motion.skeleton
        idx = [sk.param_index(f"{name}.angle") for name in CABLE_JOINTS]
        out: FloatArray = self.motion.params[:, idx] - sk.rest[idx]
        return out

    def meshes(self, frame: int) -> list[Mesh]:
        """The cable's links and plug at ``frame``, world space."""
        link = capsule(_RADIUS, _LINK, _COLOR, segments=8, rings=2).placed(
            position=(-0.5 * _LINK, 0.0, 0.0),
            rotation=(math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)),  # +y onto -x
        )
        sk = self.motion.skeleton
        x = self.joint_to_world[frame]
        out = [link.transformed(x[sk.joint_index(name)]) for name in CABLE_JOINTS]
        out.append(sphere(1.6 * _RADIUS, _COLOR, subdivisions=1).transformed(x[1]))
        return out
