"""The lamp hop: a Luxo-style desk lamp jumps, animated with the principles of animation.

The lamp is a small articulated skeleton whose root is its head (the animator moves the
head, the "body"), with the arm hanging from it down to the base:

    head (Free root: the hinge at the back of the shade)
     └ neck (Ball Z-Y-Z: undoes the head's pitch and swivel)      upper arm, L long
        └ elbow (Revolute z)                                      lower arm, L long
           └ ankle (Revolute z)                                   the base's hinge
              └ foot (Fixed, the middle of the base's underside)

What the animator keys, all as channels bound in one :class:`~animkit.channels.Clip`:

- the head's path (Hermite keys: stand, push off, a ballistic flight, land, stand) with
  **anticipation** (:func:`~animkit.channels.anticipation`: the crouch down and back
  before the push-off), **follow-through** (:func:`~animkit.channels.follow_through`: the
  recovery from the landing crouch overshoots and settles) and **timing** (a
  :func:`~animkit.channels.hold` at the bottom of the crouch; an
  :func:`~animkit.channels.ease_between` slow-in/slow-out of the final turn of the head);
- the head's pitch and swivel, the base's path and tilt;
- **squash and stretch** (:func:`~animkit.channels.squash_stretch`) of the shade, driven
  by the head's motion: stretched along the motion at speed, squashed as it drops into
  the crouches.

**IK** (:func:`animkit.ik.solve_motion`) turns the head's and the base's targets into
joint angles at every frame: while the body crouches, springs and lands, the base stays
planted flat on the ground (it leaves it only during the flight).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

import animkit.io.scenefile.paths  # noqa: F401  (registers the scene paths of clips)
from animkit import channels as ch
from animkit.curves import hermite
from animkit.demos._cable import Cable
from animkit.demos._common import (
    Euler,
    FloatArray,
    VideoOptions,
    about,
    render_to,
    video_options,
)
from animkit.errors import InputError
from animkit.ik import IKResult, Pose, solve_motion
from animkit.render import (
    Camera,
    Ground,
    Mesh,
    OnionSkin,
    capsule,
    cylinder,
    render_frames,
    sphere,
)
from animkit.render.writers import encode_png
from animkit.rotations import transform_from_quat
from animkit.skeleton import Ball, Fixed, Free, Motion, Revolute, Skeleton, SkeletonBuilder

__all__ = [
    "ARM",
    "BASE_HEIGHT",
    "DURATION",
    "EVENTS",
    "LuxoHop",
    "lamp_skeleton",
    "luxo_hop",
    "write_luxo",
    "write_luxo_still",
]

#: Length of each of the two arm links (world length unit).
ARM = 1.0
#: Height of the ankle hinge above the base's underside.
BASE_HEIGHT = 0.14
#: Length of the animation, seconds.
DURATION = 3.75
#: Times (seconds) of the hop's beats (after the hold at the bottom of the crouch).
EVENTS = {
    "wind_up": 0.45,  # the anticipation starts
    "crouch": 1.05,  # bottom of the crouch, held ...
    "push_off": 1.17,  # ... until here
    "take_off": 1.34,  # the base leaves the ground
    "apex": 1.69,
    "landing": 2.04,  # the base touches down
    "squash": 2.29,  # bottom of the landing crouch
    "stand": 2.62,  # standing again (then the follow-through settles)
    "turn": 3.0,  # the head turns to the camera ...
    "turned": 3.45,  # ... until here
}
_HOLD = EVENTS["push_off"] - EVENTS["crouch"]
_GRAVITY = 9.0  # length units per s^2: a flight of 0.7 s peaks 0.55 above take-off
_LANDING_X = 1.7  # where the base lands

_BODY = "#dcdde1"
_DARK = "#50545c"
_SHADE = "#e59a2f"
_BULB = "#fff4c2"
_LINER = "#f6e7b8"


def lamp_skeleton() -> Skeleton:
    """The lamp's skeleton (see the module docstring); the rest pose stands it up.

    Parameters: ``head.tx ty tz`` (the head's hinge, world), ``head.y head.z head.x`` (its
    swivel, pitch and roll, radians, intrinsic Y-Z-X), ``neck.z neck.y neck.z_2`` (the
    neck's ball joint, intrinsic Z-Y-Z: it takes up the head's pitch and swivel, so that
    the arm stays in its plane), ``elbow.angle``, ``ankle.angle`` (hinges about z). The
    elbow bends one way only (0.15 .. 2.9 rad), as a real lamp's does.
    """
    return (
        SkeletonBuilder()
        .add("head", Free("YZX"), rest=(0.3, 1.7, 0.0, 0.0, -0.45, 0.0))
        .add("neck", Ball("ZYZ"), parent="head", rest=(-0.4, 0.0, 0.0))
        .add(
            "elbow",
            Revolute((0, 0, 1)),
            parent="neck",
            offset=(0.0, -ARM, 0.0),
            rest=1.2,
            lower=0.15,
            upper=2.9,
        )
        .add("ankle", Revolute((0, 0, 1)), parent="elbow", offset=(0.0, -ARM, 0.0), rest=-0.4)
        .add("foot", Fixed(), parent="ankle", offset=(0.0, -BASE_HEIGHT, 0.0))
        .build()
    )


# --------------------------------------------------------------------- the channels
def _head_path() -> ch.Offset:
    """The head hinge's world path (3,), before the hold: keys, anticipation, follow-through.

    Keys (unheld times): standing at (0.3, 1.7) until 1.05; push-off to (0.45, 2.0) at 1.22
    (the arm nearly straight: the stretch); a ballistic arc to (1.95, 1.9) at 1.92 (the
    tangents are the flight's velocities, so the Hermite segment is the parabola itself);
    down into the landing crouch at 2.17; standing at (2.0, 1.7) at 2.5.
    """
    t_off, t_land = 1.22, 1.92
    stand, take_off = np.array([0.3, 1.7, 0.0]), np.array([0.45, 2.0, 0.0])
    land = np.array([1.95, 1.9, 0.0])
    flight = t_land - t_off
    v_off = np.array(
        [
            (land[0] - take_off[0]) / flight,
            (land[1] - take_off[1] + 0.5 * _GRAVITY * flight**2) / flight,
            0.0,
        ]
    )
    v_land = v_off - [0.0, _GRAVITY * flight, 0.0]
    zero = np.zeros(3)
    crouch, end = np.array([2.12, 1.05, 0.0]), np.array([2.0, 1.7, 0.0])
    path = hermite(
        [0.0, 1.05, t_off, t_land, 2.17, 2.5],
        np.stack([stand, stand, take_off, land, crouch, end]),
        np.stack([zero, zero, v_off, v_land, zero, zero]),
    )
    # the wind-up: down and back, against the push-off, over the 0.6 s before it
    crouched = ch.anticipation(path, 1.05, t_off, amount=2.2, duration=0.6)
    # the recovery from the landing crouch carries past the standing pose and settles
    return ch.follow_through(crouched, 2.17, 2.5, amount=0.18, duration=0.5, bounces=2)


def _head_pitch() -> ch.Offset:
    """Pitch of the head (radians, + up), before the hold: look down before the push-off
    (anticipation), up as it springs, down at the landing spot, down into the squash."""
    times = [0.0, 0.15, 0.4, 1.05, 1.22, 1.57, 1.92, 2.17, 2.5]
    values = [-0.45, -0.45, -0.3, -0.3, 0.2, -0.15, -0.65, -0.95, -0.4]
    pitch = hermite(times, values, np.zeros(len(times)))
    return ch.anticipation(pitch, 1.05, 1.22, amount=0.9, duration=0.6)


def _foot_path() -> ch.Channel:
    """The base's world path (3,) (its underside's middle), before the hold: planted until
    the take-off at 1.22, an arc tucked up under the body, planted again from 1.92."""
    x = _LANDING_X
    return hermite(
        [0.0, 1.22, 1.57, 1.92, 2.5],
        np.array([[0, 0, 0], [0, 0, 0], [0.9, 0.72, 0], [x, 0, 0], [x, 0, 0]], dtype=float),
        in_tangents=np.array([[0, 0, 0], [0, 0, 0], [2.6, 0, 0], [2.0, -3.4, 0], [0, 0, 0]]),
        out_tangents=np.array([[0, 0, 0], [2.0, 3.0, 0], [2.6, 0, 0], [0, 0, 0], [0, 0, 0]]),
    )


def _foot_tilt() -> ch.Channel:
    """Tilt of the base about z (radians) in the air: toe down after the take-off, toe up
    before the landing; flat on the ground."""
    times = [0.0, 1.22, 1.4, 1.8, 1.92, 2.5]
    return hermite(times, [0.0, 0.0, -0.3, 0.25, 0.0, 0.0], np.zeros(len(times)))


def _head_turn() -> ch.Retimed:
    """The head's swivel about y (radians, already on the final timeline): it turns to the
    camera with a slow out and a slow in (an ease between the two keys)."""
    a, b = EVENTS["turn"], EVENTS["turned"]
    return ch.ease_between(hermite([0.0, a, b], [0.0, 0.0, -0.85], [0.0, 0.0, 0.0]), a, b)


def lamp_clip() -> ch.Clip:
    """The hop as a :class:`~animkit.channels.Clip`.

    Paths: ``skeletons/lamp/ik/head/position`` and ``.../orientation``,
    ``skeletons/lamp/ik/foot/position`` and ``.../orientation`` (the IK targets), and
    ``objects/shade/stretch`` (the shade's squash and stretch, 3 x 3, determinant 1).
    """

    def held(channel: ch.Channel) -> ch.Retimed:
        return ch.hold(channel, EVENTS["crouch"], _HOLD)

    head = held(_head_path())
    zero = ch.Constant(0.0)
    pitch = held(_head_pitch())
    swivel = _head_turn()
    # the head looks up a little as it turns to the camera
    look_up = ch.ease_between(
        hermite([0.0, EVENTS["turn"], EVENTS["turned"]], [0.0, 0.0, 0.25], [0.0, 0.0, 0.0]),
        EVENTS["turn"],
        EVENTS["turned"],
    )

    # the head never touches the ground; its "ground" is the height of the crouches, so that
    # it squashes as it drops into them (within 0.45 above) and stretches at speed
    stretch = ch.squash_stretch(head, strength=0.28, reference_speed=3.0, ground=1.1, contact=0.45)
    return ch.Clip(
        {
            "skeletons/lamp/ik/head/position": head,
            "skeletons/lamp/ik/head/orientation": Euler(
                [swivel, ch.Offset(pitch, look_up, ()), zero], "YZX"
            ),
            "skeletons/lamp/ik/foot/position": held(_foot_path()),
            "skeletons/lamp/ik/foot/orientation": Euler([zero, zero, held(_foot_tilt())], "XYZ"),
            "objects/shade/stretch": stretch,
        }
    )


# ------------------------------------------------------------------------- geometry
def _along_z(mesh: Mesh) -> Mesh:
    """A ``+y``-axis primitive turned onto ``z`` (for hinge pins)."""
    return mesh.placed(rotation=(math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0))


def _arm_parts(length: float) -> list[Mesh]:
    """One arm link in its joint's frame: two parallel rods from the origin down to
    ``(0, -length, 0)``, a spring beside them, and the hinge pin at the origin."""
    rod = capsule(0.024, length, _BODY, segments=10, rings=2)
    spring = cylinder(0.012, 0.62 * length, _DARK, segments=8)
    return [
        rod.placed(position=(0.0, -0.5 * length, 0.05)),
        rod.placed(position=(0.0, -0.5 * length, -0.05)),
        spring.placed(position=(-0.05, -0.5 * length, 0.0)),
        _along_z(cylinder(0.045, 0.16, _DARK, segments=14)),
    ]


def _open_cone(r0: float, r1: float, length: float, color: str, segments: int = 28) -> Mesh:
    """A lamp shade: the side of a frustum along ``y`` (radius ``r0`` at ``-length/2``, ``r1``
    at ``+length/2``), open at both ends and drawn from both sides."""
    a = 2.0 * np.pi * np.arange(segments) / segments
    ring = np.stack([np.cos(a), np.zeros(segments), -np.sin(a)], axis=1)
    verts = np.concatenate([ring * r0 - [0, 0.5 * length, 0], ring * r1 + [0, 0.5 * length, 0]])
    i = np.arange(segments)
    j = (i + 1) % segments
    n = segments
    faces = np.concatenate([np.stack([i, j, n + j], 1), np.stack([i, n + j, n + i], 1)])
    return Mesh(verts, faces, color, name="shade")


@dataclass(frozen=True)
class _Rig:
    """The lamp's meshes, each in the frame of the joint that carries it."""

    head: list[Mesh]  # the head's hinge and bracket (not stretched)
    shade: list[Mesh]  # shade and bulb, stretched about the shade's middle
    upper: list[Mesh]
    lower: list[Mesh]
    base: list[Mesh]
    shade_centre: FloatArray  # (3,) in the head's frame

    @classmethod
    def build(cls) -> _Rig:
        axis_start, length = 0.12, 0.46
        # the shade opens along the head's +x, hung a little below its hinge
        shade_at = np.array([axis_start + 0.5 * length, -0.07, 0.0])
        turn = (math.cos(-math.pi / 4), 0.0, 0.0, math.sin(-math.pi / 4))  # +y onto +x
        shade = _open_cone(0.1, 0.3, length, _SHADE).placed(position=shade_at, rotation=turn)
        liner = _open_cone(0.094, 0.288, length - 0.02, _LINER).placed(
            position=shade_at + np.array([0.01, 0.0, 0.0]), rotation=turn
        )
        bulb = sphere(0.1, _BULB, subdivisions=2).placed(
            position=shade_at + np.array([0.5 * length - 0.13, 0.0, 0.0])
        )
        cap = sphere(0.115, _SHADE, subdivisions=2).placed(
            position=shade_at - np.array([0.5 * length - 0.02, 0.0, 0.0])
        )
        bracket = capsule(0.03, 0.1, _BODY, segments=10, rings=2).placed(
            position=(0.06, -0.035, 0.0), rotation=(math.cos(0.55), 0.0, 0.0, math.sin(0.55))
        )
        pin = _along_z(cylinder(0.05, 0.17, _DARK, segments=14))
        base_top = -BASE_HEIGHT + 0.07
        base = [
            cylinder(0.42, 0.07, _BODY, segments=40).placed(
                position=(0.0, -BASE_HEIGHT + 0.035, 0)
            ),
            sphere(0.17, _BODY, subdivisions=2).placed(
                position=(0.0, base_top, 0.0), scale=(1.0, 0.4, 1.0)
            ),
            cylinder(0.035, 0.1, _DARK, segments=12).placed(position=(0.0, base_top + 0.04, 0.0)),
            _along_z(cylinder(0.045, 0.16, _DARK, segments=14)),
        ]
        arm = _arm_parts(ARM)
        return cls([pin, bracket], [shade, liner, bulb, cap], arm, arm, base, shade_at)


def _frame_meshes(
    rig: _Rig, joint_to_world: FloatArray, stretch: FloatArray, extras: list[Mesh]
) -> list[Mesh]:
    """The lamp's meshes in one pose: joint_to_world (J, 4, 4), the shade's stretch (3, 3)."""
    head, neck, elbow, ankle = (joint_to_world[i] for i in range(4))
    centre = head[:3, :3] @ rig.shade_centre + head[:3, 3]
    shade_to_world = about(stretch, centre) @ head
    out = [m.transformed(head) for m in rig.head]
    out += [m.transformed(shade_to_world) for m in rig.shade]
    out += [m.transformed(neck) for m in rig.upper]
    out += [m.transformed(elbow) for m in rig.lower]
    out += [m.transformed(ankle) for m in rig.base]
    return out + extras


def _scenery() -> list[Mesh]:
    """Luxo's ball: yellow, with a blue band, waiting where the lamp lands."""
    r = 0.3
    at = np.array([3.05, r, -0.55])
    tilt = np.array([math.cos(0.2), math.sin(0.2), 0.0, 0.3 * math.sin(0.2)])
    ball = sphere(r, "#f2cf3c", subdivisions=3).placed(position=at)
    band = cylinder(r * 1.012, 0.22 * r, "#3f6fd0", segments=40).placed(
        position=at, rotation=tilt / np.linalg.norm(tilt)
    )
    return [ball, band]


# ------------------------------------------------------------------------ animation
@dataclass(frozen=True, eq=False)
class LuxoHop:
    """The hop sampled at frame times, solved by IK: everything the pictures need.

    Attributes:
        times: (F,) seconds.
        skeleton: :func:`lamp_skeleton`.
        motion: the solved :class:`~animkit.skeleton.Motion` (params (F, P)).
        ik: the :class:`~animkit.ik.IKResult` of every frame (fields (F,)).
        head_target, foot_target: (F, 4, 4) the IK targets (joint_to_world wanted).
        stretch: (F, 3, 3) the shade's squash and stretch (determinant 1).
        clip: the :class:`~animkit.channels.Clip` the targets were sampled from.
    """

    times: FloatArray
    skeleton: Skeleton
    motion: Motion
    ik: IKResult
    head_target: FloatArray
    foot_target: FloatArray
    stretch: FloatArray
    clip: ch.Clip

    @cached_property
    def joint_to_world(self) -> FloatArray:
        """(F, J, 4, 4) joint_to_world of every joint at every frame."""
        return self.skeleton.fk(self.motion.params)

    @cached_property
    def _rig(self) -> _Rig:
        return _Rig.build()

    @cached_property
    def _scenery(self) -> list[Mesh]:
        return _scenery()

    @cached_property
    def cable(self) -> Cable:
        """The springy cable off the back of the base, swung by the hop (physics)."""
        return Cable.follow(self.times, self.joint_to_world[:, 3], (-0.36, 0.06 - BASE_HEIGHT, 0.0))

    def meshes(self, frame: int) -> list[Mesh]:
        """The lamp, its cable (and its ball) at ``frame``, world space."""
        x, m = self.joint_to_world[frame], self.stretch[frame]
        return _frame_meshes(self._rig, x, m, self._scenery + self.cable.meshes(frame))

    def bulb(self, frame: int) -> Mesh:
        """The bulb at ``frame`` (a closed mesh, stretched with the shade), world space."""
        return self.meshes(frame)[len(self._rig.head) + 2]


def luxo_hop(fps: float = 24.0, *, times: ArrayLike | None = None) -> LuxoHop:
    """Sample the hop's clip at ``fps`` over :data:`DURATION` and solve every frame's IK.

    Frame ``i`` is at ``i / fps`` seconds; or give ``times`` (F,) seconds, evenly spaced
    (F >= 2), to sample those instead. The head and the base follow their targets
    exactly (the IK converges at every frame, see :attr:`LuxoHop.ik`).
    """
    if times is None:
        times = video_options(fps=fps).times(DURATION)
    times = np.asarray(times, dtype=np.float64)
    clip = lamp_clip()
    poses = clip.sample(times)
    head = transform_from_quat(
        poses["skeletons/lamp/ik/head/orientation"], poses["skeletons/lamp/ik/head/position"]
    )
    foot = transform_from_quat(
        poses["skeletons/lamp/ik/foot/orientation"], poses["skeletons/lamp/ik/foot/position"]
    )
    sk = lamp_skeleton()
    motion, result = solve_motion(
        sk,
        [Pose("head", head), Pose("foot", foot, weight=4.0)],
        times,
        return_result=True,
        position_tolerance=1e-7,
        orientation_tolerance=1e-7,
    )
    return LuxoHop(times, sk, motion, result, head, foot, poses["objects/shade/stretch"], clip)


def _camera() -> Camera:
    return Camera((2.0, 1.9, 6.2), (1.25, 1.15, 0.0), fov=math.radians(35.0))


def _ground() -> Ground:
    return Ground(tile=0.5, colors=("#a79a86", "#978a77"), shadow=0.6)


def write_luxo(
    out: str | os.PathLike[str] = "luxo.mp4",
    *,
    size: tuple[int, int] = (640, 480),
    fps: float = 24.0,
    frames: int | None = None,
    supersample: int = 2,
    progress: bool | None = None,
) -> Path:
    """Render the lamp hop to ``out`` (.mp4, .gif, or a folder of PNGs); return the path.

    Args:
        size: ``(W, H)`` pixels (even numbers for MP4).
        fps: frames per second.
        frames: render only the first ``frames`` frames.
        supersample, progress: see :func:`animkit.render.render_frames` and
            :func:`animkit.render.write_video`.
    """
    opts: VideoOptions = video_options(size, fps, frames, supersample, progress)
    hop = luxo_hop(opts.fps)
    n = opts.count(DURATION)
    return render_to(out, (hop.meshes(i) for i in range(n)), _camera(), opts, n, ground=_ground())


def write_luxo_still(
    out: str | os.PathLike[str],
    time: float = 1.5,
    *,
    size: tuple[int, int] = (960, 720),
    trail: int = 0,
    step: float = 0.1,
) -> Path:
    """One picture of the hop at ``time`` (seconds; default just after the take-off, the
    arm stretched) as a PNG, for the README. ``trail`` > 0 adds an onion skin of that many
    earlier poses, ``step`` seconds apart."""
    from animkit._files import atomic_path

    opts = video_options(size)
    if not 0.0 <= time <= DURATION:
        raise InputError(f"time: expected seconds in 0..{DURATION:g}, found {time!r}")
    if isinstance(trail, bool) or not isinstance(trail, int) or trail < 0:
        raise InputError(f"trail: expected a whole number >= 0, found {trail!r}")
    if not step > 0.0:
        raise InputError(f"step: expected a positive time in seconds, found {step!r}")
    times = time - step * np.arange(trail, -1, -1, dtype=np.float64)
    times = times[times >= -1e-12]  # the trail starts no earlier than the animation
    pick = times.shape[0] - 1
    if pick == 0:  # IK over time solves two frames at least
        times = np.array([time, time + step])
    hop = luxo_hop(times=times)
    frames = [hop.meshes(i) for i in range(pick + 1)]
    onion = OnionSkin(before=pick, opacity=0.3, tint=0.3) if pick else None
    image: NDArray[np.uint8] | None = None
    for image in render_frames(  # noqa: B007 - the last picture carries the whole trail
        frames, _camera(), opts.size, supersample=3, ground=_ground(), onion=onion
    ):
        pass
    assert image is not None
    with atomic_path(out) as tmp:
        tmp.write_bytes(encode_png(image, compress_level=9))
    return Path(out)
