"""What a figure is in the world: its up and forward axes, length unit, leg length, the pose
to align at, and a floating-base copy of its skeleton for solving.

Files state their frames differently (BVH is Y-up in its own unit, a URDF is Z-up by its
format, yet the example-robot-data human stands along Y while Talos is Z-up), so a figure's
axes are read from the skeleton's ``up_axis`` attribute when the figure agrees with it and
otherwise from the figure itself: up is the mean direction from the ankles to the head over
the frames, forward is left x up, each snapped to the nearest coordinate axis. The length
unit comes from ``sk.unit`` (a name or metres per unit) or, failing that, from the figure's
size: the unit among metres, centimetres, millimetres, inches and the CMU unit (1/0.45 inch)
that makes a standing human 2.2 leg lengths tall closest to 1.7 m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from animkit.errors import InputError
from animkit.skeleton import BVHChannels, Fixed, Free, JointType, Motion, Skeleton
from animkit.typing import FloatArray

__all__ = ["Figure", "FloatingBase", "figure_of", "metres_per_unit"]


UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254, "cmu": 0.0254 / 0.45}
_NAMES = {
    "metre": "m",
    "meter": "m",
    "metres": "m",
    "meters": "m",
    "centimetre": "cm",
    "centimeter": "cm",
    "millimetre": "mm",
    "millimeter": "mm",
    "inch": "in",
    "inches": "in",
}
_AXES = np.eye(3)


def _snap(v: FloatArray, exclude: FloatArray | None = None) -> FloatArray:
    """The signed coordinate axis nearest to v (not along ``exclude``)."""
    scores = _AXES @ v
    if exclude is not None:
        scores[np.abs(_AXES @ exclude) > 0.5] = 0.0
    i = int(np.argmax(np.abs(scores)))
    out: FloatArray = _AXES[i] * (1.0 if scores[i] >= 0 else -1.0)
    return out


def _axis_attr(sk: Skeleton) -> FloatArray | None:
    value = getattr(sk, "up_axis", None)
    if value is None:
        return None
    if isinstance(value, str):
        text = value.strip().upper()
        sign = -1.0 if text.startswith("-") else 1.0
        letter = text.lstrip("+-")
        if letter in ("X", "Y", "Z"):
            return sign * _AXES["XYZ".index(letter)]
        raise InputError(f"up_axis: expected X, Y or Z (with an optional sign), found {value!r}")
    a = np.asarray(value, dtype=np.float64)
    if a.shape != (3,) or not np.linalg.norm(a) > 0:
        raise InputError(f"up_axis: expected a letter or 3 numbers, found {value!r}")
    return _snap(a)


def metres_per_unit(sk: Skeleton, leg: float) -> float:
    """Metres per length unit of ``sk``: its ``unit`` attribute, else from its leg length."""
    unit = getattr(sk, "unit", None)
    if isinstance(unit, str):
        key = _NAMES.get(unit.strip().lower(), unit.strip().lower())
        if key not in UNITS:
            raise InputError(f"unit: expected one of {', '.join(UNITS)}, found {unit!r}")
        return UNITS[key]
    if isinstance(unit, int | float) and not isinstance(unit, bool) and unit > 0:
        return float(unit)
    stature = 2.2 * leg
    return min(UNITS.values(), key=lambda u: abs(math.log(stature * u / 1.7)))


@dataclass(frozen=True)
class Figure:
    """A skeleton with its roles and frames.

    Attributes:
        skeleton: the skeleton.
        roles: role -> joint index (:func:`animkit.mocap.joint_map` roles).
        up, forward: (3,) unit coordinate axes of the world, as the figure stands.
        leg: hip-to-ankle length (the mean of both legs), length unit.
        metres: metres per length unit.
        reference: (P,) the pose to align at (the rest pose when it stands, else frame 0).
    """

    skeleton: Skeleton
    roles: dict[str, int]
    up: FloatArray
    forward: FloatArray
    leg: float
    metres: float
    reference: FloatArray

    @property
    def frame(self) -> FloatArray:
        """(3, 3) columns forward, up, forward x up: the figure's axes in its world."""
        return np.stack([self.forward, self.up, np.cross(self.forward, self.up)], axis=1)


def _leg(positions: FloatArray, roles: dict[str, int]) -> float:
    total = 0.0
    for side in ("left", "right"):
        h, k, a = (roles[f"{side}_{p}"] for p in ("hip", "knee", "ankle"))
        total += float(np.linalg.norm(positions[k] - positions[h]))
        total += float(np.linalg.norm(positions[a] - positions[k]))
    return total / 2.0


def figure_of(sk: Skeleton, roles: dict[str, int], params: FloatArray) -> Figure:
    """Read a figure's frames from its poses ``params`` (N, P) (a clip, or its rest pose)."""
    rest = sk.clamp_to_limits(sk.rest)
    poses = np.concatenate([rest[None], np.asarray(params, dtype=np.float64)])
    step = max(1, poses.shape[0] // 200)
    x = sk.fk(poses[::step])[..., :3, 3]
    head, ankles = roles["head"], (roles["left_ankle"], roles["right_ankle"])
    rise = x[:, head] - x[:, ankles].mean(axis=1)
    moving = (rise[1:] if len(rise) > 1 else rise).mean(axis=0)
    up = _axis_attr(sk)
    if up is None or not up @ moving > 0.5 * np.linalg.norm(moving):
        # no axis recorded, or one the figure contradicts (a URDF is Z-up by its format,
        # but example-robot-data's human stands along Y): the figure's own head-over-feet
        up = _snap(moving)
    standing = rise[0] @ up > 0.8 * np.linalg.norm(rise[0])
    reference = rest if standing else np.asarray(params, dtype=np.float64)[0]
    xr = sk.fk(reference)[:, :3, 3]
    left = xr[roles["left_hip"]] - xr[roles["right_hip"]]
    forward = _snap(np.cross(left, up), exclude=up)
    leg = _leg(xr, roles)
    if not leg > 0:
        raise InputError("figure: its legs have no length (hip, knee and ankle coincide)")
    return Figure(sk, roles, up, forward, leg, metres_per_unit(sk, leg), reference)


def euler_from_matrix(matrices: FloatArray, order: str) -> FloatArray:
    """Intrinsic Euler angles (N, 3) in ``order`` (e.g. "ZYX") of rotations (N, 3, 3),
    unwrapped along N so that a turning figure's angles stay continuous."""
    from scipy.spatial.transform import Rotation

    rot: Any = Rotation.from_matrix(matrices)
    angles: FloatArray = np.unwrap(rot.as_euler(order), axis=0)
    return angles


def _yaw_first(up: FloatArray) -> str:
    return {0: "XYZ", 1: "YXZ", 2: "ZYX"}[int(np.argmax(np.abs(up)))]


class FloatingBase:
    """The skeleton the solver moves: the target's, with its root as a :class:`Free` joint
    whose Euler order turns about the up axis first (no gimbal lock while the figure turns).

    A Fixed root (a URDF's base link) gains 6 parameters; a root of 3 positions and 3
    rotations (a BVH root, a Free joint) is solved this way and written back in its own
    channels by :meth:`to_target`.
    """

    def __init__(self, sk: Skeleton, up: FloatArray) -> None:
        if len(sk.roots) != 1 or sk.roots[0] != 0:
            raise InputError(f"target skeleton: expected one root, found roots {list(sk.roots)}")
        root: JointType = sk.joints[0]
        order = _yaw_first(up)
        self.target = sk
        self.order = order
        self.root_slice = sk.param_slice(0)
        self.adds_root = isinstance(root, Fixed)
        prims = root.primitives
        kinds = [p.kind for p in prims]
        if not self.adds_root and (
            len(prims) != 6
            or kinds[:3] != ["translate"] * 3
            or kinds[3:] != ["rotate"] * 3
            or not isinstance(root, BVHChannels | Free)
        ):
            raise InputError(
                f"target root {sk.names[0]!r}: expected a fixed base, a Free joint or 3 "
                "position then 3 rotation channels"
            )
        self._root_axes = [int(np.argmax(np.abs(p.axis))) for p in prims]
        self._root_signs = [
            float(np.sign(p.axis[a])) for p, a in zip(prims, self._root_axes, strict=True)
        ]
        joints = (Free(order), *sk.joints[1:])
        root_names = [f"{sk.names[0]}.t{c}" for c in "xyz"] + [
            f"{sk.names[0]}.{c.lower()}" for c in order
        ]
        rest_s = slice(0, 0) if self.adds_root else self.root_slice
        other = np.ones(sk.dof, dtype=bool)
        other[rest_s] = False
        names = root_names + [n for i, n in enumerate(sk.param_names) if other[i]]
        if len(set(names)) != len(names):
            root_names = [f"{n}_base" for n in root_names]
            names = root_names + [n for i, n in enumerate(sk.param_names) if other[i]]
        inf = np.full(6, np.inf)
        self.skeleton = Skeleton(
            sk.names,
            sk.parents,
            sk.offsets,
            joints,
            lower=np.concatenate([-inf, sk.lower[other]]),
            upper=np.concatenate([inf, sk.upper[other]]),
            rest=np.concatenate([np.zeros(6), sk.rest[other]]),
            param_names=names,
        )
        self._other = other

    def from_root_transforms(self, root_to_world: FloatArray, body: FloatArray) -> FloatArray:
        """Parameters (F, P') from root_to_world (F, 4, 4) and the other parameters (F, P)."""
        local = np.linalg.inv(self.target.offsets[0]) @ root_to_world
        angles = euler_from_matrix(local[:, :3, :3], self.order)
        return np.concatenate([local[:, :3, 3], angles, body[:, self._other]], axis=1)

    def to_target(self, q: FloatArray) -> tuple[Skeleton, FloatArray]:
        """The solved parameters (F, P') as a motion of the target: (skeleton, (F, P))."""
        if self.adds_root:
            return self.skeleton, q
        local = self.skeleton.local_transforms(q[:, :6] @ np.eye(6, self.skeleton.dof))[:, 0]
        local = np.linalg.inv(self.target.offsets[0]) @ local
        out = np.empty((q.shape[0], self.target.dof))
        out[:, self._other] = q[:, 6:]
        s = self.root_slice.start
        for i in range(3):
            out[:, s + i] = local[:, self._root_axes[i], 3] * self._root_signs[i]
        order = "".join("XYZ"[a] for a in self._root_axes[3:])
        angles = euler_from_matrix(local[:, :3, :3], order) * np.asarray(self._root_signs[3:])
        out[:, s + 3 : s + 6] = angles
        return self.target, out


def motion_or_skeleton(target: Skeleton | Motion) -> tuple[Skeleton, FloatArray]:
    """The target's skeleton and its poses (F, P): a Motion's frames, or the rest pose."""
    if isinstance(target, Motion):
        return target.skeleton, np.asarray(target.params, dtype=np.float64)
    if isinstance(target, Skeleton):
        return target, target.clamp_to_limits(target.rest)[None]
    raise InputError(f"target: expected a Skeleton or a Motion, found {type(target).__name__}")
