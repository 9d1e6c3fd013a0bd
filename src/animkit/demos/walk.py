"""The walk: a procedural walk cycle on a built skeleton, the feet planted by IK.

A 22-joint figure with motion-capture names (``Hips``, ``LeftUpLeg``, ``LeftLeg``,
``LeftFoot``, ... facing ``+x``, ``+y`` up, metres) walks with no motion-capture file.
Everything is a periodic curve of the gait cycle (:data:`PERIOD` seconds, two steps):

- the hips travel at constant speed, bob twice a cycle (highest over the supporting foot),
  sway towards the supporting foot, turn and roll with the stride;
- each foot is planted for :data:`STANCE` of the cycle and swings forward for the rest:
  its forward position is a Hermite curve repeated with ``"cycle_offset"`` extrapolation
  (each cycle a stride further on), its lift a monotone curve (no overshoot, so the foot
  never dips below the ground) and its pitch a keyed curve, repeated with ``"cycle"``;
  the right foot runs half a cycle behind the left;
- the arms swing against the legs, the chest turns against the hips (periodic cubic
  splines), bound by parameter name in a :class:`~animkit.channels.Clip`.

:func:`animkit.ik.solve_motion` puts the hips on their path and each ankle on its foot
target (position and orientation) at every frame; a :class:`~animkit.ik.NaturalPose`
objective keeps the knees bending forward. The camera travels along with the hips.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Unpack

import numpy as np

import animkit.io.scenefile.paths  # noqa: F401  (registers the scene paths of clips)
from animkit import channels as ch
from animkit.curves import Curve, cubic_spline, hermite, linear, monotone
from animkit.demos._common import (
    Euler,
    FloatArray,
    OutPath,
    Stack,
    VideoKeywords,
    render_to,
    video_frames,
    video_options,
)
from animkit.ik import IKResult, NaturalPose, Pose, solve_motion
from animkit.render import Camera, Ground, SkeletonPose, SkeletonStyle, motion_style
from animkit.rotations import transform_from_quat
from animkit.skeleton import Ball, Fixed, Free, Motion, Revolute, Skeleton, SkeletonBuilder

__all__ = [
    "ANKLE_HEIGHT",
    "DURATION",
    "PERIOD",
    "SPEED",
    "STANCE",
    "Walk",
    "walk",
    "walk_clip",
    "walker_skeleton",
    "write_walk",
]

#: One gait cycle (a left and a right step), seconds.
PERIOD = 1.1
#: Walking speed, metres per second.
SPEED = 1.0
#: Fraction of the cycle a foot is on the ground.
STANCE = 0.6
#: Height of the ankle joint above the ground when the foot is planted, metres.
ANKLE_HEIGHT = 0.08
#: Length of the animation: four cycles, seconds.
DURATION = 4 * PERIOD
_STRIDE = SPEED * PERIOD  # how far a foot moves each cycle
_HIP_HEIGHT = 0.99
_HIP_WIDTH = 0.1  # half the distance between the hip joints
_FEET = {"Left": 0.0, "Right": 0.5}  # phase of each foot's cycle
_SIDE = {"Left": -1.0, "Right": 1.0}  # facing +x with +y up, the right is +z


def walker_skeleton() -> Skeleton:
    """The walker: Hips (Free, Y-Z-X), a spine of Ball joints to the Head, legs (Ball hip,
    Revolute knee about z -- negative bends it --, Ball ankle, Fixed toe) and arms (Ball
    shoulder, Revolute elbow about z -- positive bends it); metres, facing ``+x``."""
    b = SkeletonBuilder().add("Hips", Free("YZX"), rest=(0.0, _HIP_HEIGHT, 0.0, 0.0, 0.0, 0.0))
    b.add("Spine", Ball("YZX"), parent="Hips", offset=(0, 0.12, 0))
    b.add("Chest", Ball("YZX"), parent="Spine", offset=(0, 0.2, 0))
    b.add("Neck", Ball("YZX"), parent="Chest", offset=(0, 0.24, 0))
    b.add("Head", Fixed(), parent="Neck", offset=(0, 0.12, 0))
    b.add("HeadTop", Fixed(), parent="Head", offset=(0.02, 0.14, 0))
    for side, s in _SIDE.items():
        b.add(f"{side}UpLeg", Ball("ZXY"), parent="Hips", offset=(0, -0.06, s * _HIP_WIDTH))
        b.add(
            f"{side}Leg",
            Revolute((0, 0, 1)),
            parent=f"{side}UpLeg",
            offset=(0, -0.45, 0),
            rest=-0.25,
            lower=-2.4,
            upper=-0.02,
        )
        b.add(
            f"{side}Foot", Ball("ZXY"), parent=f"{side}Leg", offset=(0, -0.44, 0), rest=(0.25, 0, 0)
        )
        b.add(f"{side}ToeBase", Fixed(), parent=f"{side}Foot", offset=(0.15, -0.06, 0))
        b.add(f"{side}Shoulder", Fixed(), parent="Chest", offset=(0, 0.2, s * 0.05))
        b.add(f"{side}Arm", Ball("ZXY"), parent=f"{side}Shoulder", offset=(0, 0, s * 0.14))
        b.add(
            f"{side}ForeArm",
            Revolute((0, 0, 1)),
            parent=f"{side}Arm",
            offset=(0, -0.28, 0),
            lower=0.0,
            upper=2.4,
        )
        b.add(f"{side}Hand", Fixed(), parent=f"{side}ForeArm", offset=(0, -0.25, 0))
    return b.build()


# --------------------------------------------------------------------------- curves
def _periodic(values: list[float], phase: float = 0.0) -> Curve:
    """A smooth loop through evenly spaced values over one cycle (shifted by ``phase`` of
    a cycle), repeating: a periodic cubic spline with ``"cycle"`` extrapolation."""
    n = len(values)
    times = PERIOD * (np.arange(n + 1) / n + phase)
    return cubic_spline(times, [*values, values[0]], bc="periodic", extrapolation="cycle")


def _foot_curves(phase: float) -> tuple[Curve, Curve, Curve]:
    """Forward position (m), lift above the ankle's planted height (m) and pitch (radians,
    + toe up) of the foot whose cycle starts ``phase`` of a cycle late.

    The cycle starts with the foot striking the ground: planted for :data:`STANCE`, then
    it swings one stride forward. It is planted under the middle of the hips' travel
    during its stance.
    """
    t0 = PERIOD * phase
    plant = SPEED * (t0 + 0.5 * STANCE * PERIOD)
    off = t0 + STANCE * PERIOD
    end = t0 + PERIOD
    forward = hermite(
        [t0, off, end], [plant, plant, plant + _STRIDE], [0.0, 0.0, 0.0],
        extrapolation="cycle_offset",
    )  # fmt: skip
    swing = (end - off) / 4.0
    lift = monotone(
        [t0, off, off + swing, off + 2.5 * swing, end],
        [0.0, 0.0, 0.1, 0.06, 0.0],
        extrapolation="cycle",
    )
    pitch = hermite(
        [t0, off, off + swing, off + 3 * swing, end], [0.0, 0.0, -0.45, 0.25, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0], extrapolation="cycle",
    )  # fmt: skip
    return forward, lift, pitch


def walk_clip() -> ch.Clip:
    """The walk as a :class:`~animkit.channels.Clip`.

    Paths: ``skeletons/walker/ik/Hips/position`` and ``.../orientation``, the same for
    ``LeftFoot`` and ``RightFoot`` (IK targets), and the free parameters of the upper body
    (``skeletons/walker/Chest.y``, ``LeftArm.z``, ...), radians.
    """
    hips_x = linear([0.0, 1.0], [0.0, SPEED], extrapolation="linear")
    # highest over the supporting foot (mid-stance at 0.3 and 0.8 of the cycle)
    bob = _periodic([-0.035, 0.035, -0.035, 0.035], phase=0.05)
    sway = _periodic([0.0, -0.025, 0.0, 0.025], phase=0.05)  # towards the supporting foot
    bindings: dict[str, object] = {
        "skeletons/walker/ik/Hips/position": Stack(
            [hips_x, ch.expression("h + b", {"h": _HIP_HEIGHT, "b": bob}), sway]
        ),
        "skeletons/walker/ik/Hips/orientation": Euler(
            [
                _periodic([-0.08, 0.0, 0.08, 0.0]),
                ch.Constant(-0.04),
                _periodic([0.0, 0.03, 0.0, -0.03], phase=0.05),
            ],
            "YZX",
        ),
    }
    for side, phase in _FEET.items():
        forward, lift, pitch = _foot_curves(phase)
        y = ch.expression("h + l", {"h": ANKLE_HEIGHT, "l": lift})
        bindings[f"skeletons/walker/ik/{side}Foot/position"] = Stack(
            [forward, y, ch.Constant(_SIDE[side] * _HIP_WIDTH)]
        )
        bindings[f"skeletons/walker/ik/{side}Foot/orientation"] = Euler(
            [ch.Constant(0.0), ch.Constant(0.0), pitch], "XYZ"
        )
        # the arm swings back (-z rotation) as the same side's leg strikes forward
        shift = phase
        bindings[f"skeletons/walker/{side}Arm.z"] = _periodic([-0.32, 0.0, 0.32, 0.0], shift)
        bindings[f"skeletons/walker/{side}Arm.x"] = ch.Constant(-_SIDE[side] * 0.12)
        bindings[f"skeletons/walker/{side}ForeArm.angle"] = _periodic([0.2, 0.35, 0.6, 0.35], shift)
    bindings["skeletons/walker/Chest.y"] = _periodic([0.14, 0.0, -0.14, 0.0])
    bindings["skeletons/walker/Spine.z"] = ch.Constant(0.03)
    bindings["skeletons/walker/Neck.z"] = ch.Constant(-0.05)
    bindings["skeletons/walker/Neck.y"] = _periodic([0.0, 0.04, 0.0, -0.04])
    return ch.Clip(bindings)


@dataclass(frozen=True, eq=False)
class Walk:
    """The walk solved at frame times.

    Attributes:
        times: (F,) seconds.
        skeleton: :func:`walker_skeleton`.
        motion: params (F, P): the legs and hips from IK, the upper body from the clip.
        ik: the :class:`~animkit.ik.IKResult` of the hips and legs (fields (F,)).
        targets: joint name -> (F, 4, 4) the IK targets (Hips, LeftFoot, RightFoot).
    """

    times: FloatArray
    skeleton: Skeleton
    motion: Motion
    ik: IKResult
    targets: dict[str, FloatArray]

    @cached_property
    def positions(self) -> FloatArray:
        """(F, J, 3) world positions of the joints."""
        return self.motion.positions()

    @cached_property
    def style(self) -> SkeletonStyle:
        """Left bones blue, right bones red, as :func:`animkit.render.motion_style`."""
        return motion_style(self.skeleton.joint_names, SkeletonStyle(joint_radius=0.028))

    def meshes(self, frame: int) -> list[SkeletonPose]:
        """The figure at ``frame`` (one :class:`~animkit.render.SkeletonPose`)."""
        return [SkeletonPose(self.positions[frame], self.skeleton.parents, self.style)]

    def camera(self, count: int) -> Camera:
        """A camera travelling beside the figure for ``count`` frames (F = count)."""
        x = self.positions[:count, 0, 0]
        target = np.stack([x + 0.3, np.full(count, 0.85), np.zeros(count)], axis=-1)
        return Camera(target + np.array([1.1, 0.45, 3.7]), target, fov=math.radians(40.0))


def walk(fps: float = 24.0) -> Walk:
    """Solve the walk at ``fps`` over :data:`DURATION` (frame ``i`` at ``i / fps`` s)."""
    times = video_options(fps=fps).times(DURATION)
    sk = walker_skeleton()
    poses = walk_clip().sample(times)
    targets = {
        joint: transform_from_quat(
            poses[f"skeletons/walker/ik/{joint}/orientation"],
            poses[f"skeletons/walker/ik/{joint}/position"],
        )
        for joint in ("Hips", "LeftFoot", "RightFoot")
    }
    motion, result = solve_motion(
        sk,
        [Pose(j, t) for j, t in targets.items()],
        times,
        objective=NaturalPose(weight=0.01),
        return_result=True,
        position_tolerance=1e-7,
        orientation_tolerance=1e-7,
    )
    upper = poses.skeleton_params("walker", sk.param_names, sk.rest, sk.param_aliases)
    params = motion.params.copy()
    bound = [sk.param_index(p.split("/", 2)[2]) for p in poses if p.count("/") == 2]
    params[:, bound] = upper[:, bound]
    return Walk(times, sk, Motion(sk, params, motion.frame_time), result, targets)


def write_walk(out: OutPath = "walk.mp4", **options: Unpack[VideoKeywords]) -> Path:
    """Render the walk to ``out`` (.mp4, .gif, or a folder of PNGs), with the
    :class:`~animkit.demos._common.VideoKeywords` ``options``."""
    opts, n = video_frames(options, DURATION)
    w = walk(opts.fps)
    ground = Ground(tile=0.5, colors=("#9aa19a", "#8a918a"), shadow=0.55)
    return render_to(out, (w.meshes(i) for i in range(n)), w.camera(n), opts, n, ground=ground)
