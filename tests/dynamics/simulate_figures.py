"""The figures of the simulation tests: a pendulum chain, a floating figure, a point mass
and a real capture figure with anthropometric bodies."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import animkit as ak
import animkit.dynamics as dyn
from animkit.skeleton import Ball, Free, Prismatic, Revolute, Skeleton, SkeletonBuilder
from animkit.skeleton.frames import with_frame
from animkit.typing import FloatArray

CAPTURE = Path(__file__).resolve().parents[2] / "examples" / "scenes" / "mocap.bvh"


def pendulum_chain() -> Skeleton:
    """Three links (revolute, ball, revolute) hanging from a fixed point, Z-up."""
    sk = (
        SkeletonBuilder()
        .add("a", Revolute((1, 0, 0)), offset=(0, 0, 2))
        .add("b", Ball("XYZ"), parent="a", offset=(0, 0.1, -0.5))
        .add("c", Revolute((0.3, 1, 0)), parent="b", offset=(0, 0, -0.4))
        .build()
    )
    sk = with_frame(sk, up_axis="z")  # these figures are drawn Z-up
    return sk.with_bodies(dyn.Bodies({
        "a": dyn.Body(1.0, (0, 0.1, -0.25), (0.02, 0.03, 0.01)),
        "b": dyn.Body(0.7, (0, 0, -0.2), (0.01, 0.02, 0.015)),
        "c": dyn.Body(0.4, (0.05, 0, -0.15), (0.01, 0.01, 0.005)),
    }))  # fmt: skip


def floating_figure() -> Skeleton:
    """A free root with a hinged arm and a ball-jointed leg, Z-up."""
    sk = (
        SkeletonBuilder()
        .add("root", Free("ZYX"), offset=(0, 0, 1))
        .add("arm", Revolute((0, 1, 0)), parent="root", offset=(0.2, 0, 0.1))
        .add("leg", Ball("XYZ"), parent="root", offset=(0, -0.1, -0.3))
        .build()
    )
    sk = with_frame(sk, up_axis="z")  # these figures are drawn Z-up
    return sk.with_bodies(dyn.Bodies({
        "root": dyn.Body(5.0, (0, 0, 0), (0.2, 0.3, 0.25)),
        "arm": dyn.Body(1.0, (0.2, 0, 0), (0.01, 0.03, 0.03)),
        "leg": dyn.Body(2.0, (0, 0, -0.2), (0.04, 0.04, 0.01)),
    }))  # fmt: skip


def block() -> Skeleton:
    """A 2 kg point mass on three prismatic joints (x, y, z), Z-up."""
    sk = (
        SkeletonBuilder()
        .add("x", Prismatic((1, 0, 0)))
        .add("y", Prismatic((0, 1, 0)), parent="x")
        .add("block", Prismatic((0, 0, 1)), parent="y")
        .build()
    )
    sk = with_frame(sk, up_axis="z")  # these figures are drawn Z-up
    return sk.with_bodies(dyn.Bodies({"block": dyn.Body(2.0, (0, 0, 0), (0.1, 0.1, 0.1))}))


def capture(path: Path | str = CAPTURE) -> tuple[Skeleton, FloatArray, FloatArray]:
    """A CMU capture (the figure's unit 0.056 m) with de Leva's bodies for 70 kg, and its
    first pose and rates (96 parameters, +y up)."""
    motion = ak.io.load_bvh(str(path), scale=0.056, unit="m")
    sk = motion.skeleton.with_bodies(dyn.anthropometric(motion.skeleton, total_mass=70.0))
    pd = np.gradient(motion.params, motion.frame_time, axis=0)
    return sk, motion.params[0], pd[0]
