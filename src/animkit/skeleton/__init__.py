"""Articulated figures: joint types, the :class:`Skeleton`, batched FK and Jacobians.

    from animkit.skeleton import Skeleton, SkeletonBuilder, Free, Ball, Revolute

    sk = (SkeletonBuilder()
          .add("Hips", Free("ZYX"), offset=(0, 0.9, 0))
          .add("LeftUpLeg", Ball("ZXY"), parent="Hips", offset=(0.1, 0, 0))
          .add("LeftLeg", Revolute((1, 0, 0)), parent="LeftUpLeg", offset=(0, -0.45, 0))
          .build())
    X = sk.fk(p)                               # (..., J, 4, 4) joint_to_world, p (..., P)
    x = sk.points(p, "LeftLeg", (0, -0.4, 0))  # (..., 3) world position of a local point
    J = sk.jacobian(p, "LeftLeg")              # (..., 6, P) linear rows, then angular

Joint types (:mod:`animkit.skeleton.joints`): :class:`Revolute`, :class:`Prismatic`,
:class:`Universal`, :class:`Ball` (any Euler order), :class:`BallExp` (exp map),
:class:`Fixed`, :class:`Free`, :class:`BVHChannels` (a BVH channel list) and :class:`Mimic`
(follows other parameters, as URDF mimic joints do). A :class:`Motion` is a skeleton with
parameters at every frame of a clip.
"""

from __future__ import annotations

from animkit.skeleton import joints
from animkit.skeleton.builder import SkeletonBuilder
from animkit.skeleton.joints import *  # noqa: F403  (the joint types)
from animkit.skeleton.motion import Motion
from animkit.skeleton.skeleton import Skeleton
from animkit.skeleton.tables import KinematicTables

__all__ = ["KinematicTables", "Motion", "Skeleton", "SkeletonBuilder"]
__all__ += joints.__all__
