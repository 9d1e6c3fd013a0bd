"""Joint types: how a joint's parameters move its child frame.

A joint's local transform (child_to_parent) at parameters q is

    offset @ prim_1(q_1) @ prim_2(q_2) @ ...

where each primitive is a translation along, or a rotation about, an axis of the joint's own,
already-offset frame (intrinsic, as BVH applies its channels in the order listed). Every
primitive takes one parameter, except the exponential-map ball (:class:`BallExp`), whose one
primitive takes a rotation vector of three.

Joint types are small immutable values; they hold no offsets, limits or names (the
:class:`~animkit.skeleton.Skeleton` does). Angles are in radians, translations in the
skeleton's length unit.

Parameter names follow one rule whatever the source (inline joints, BVH, URDF, glTF):
``<joint>.<channel>``, the channel from one vocabulary (:data:`CHANNEL_VOCABULARY`):

- ``tx``, ``ty``, ``tz``: translation along the joint frame's X, Y or Z axis;
- ``rx``, ``ry``, ``rz``: rotation about the joint frame's X, Y or Z axis (one Euler angle;
  for :class:`BallExp` the rotation vector's components);
- ``t`` / ``r``: a prismatic / revolute joint's motion along / about an axis that is none
  of +X, +Y, +Z (``r1``, ``r2`` for a universal joint's two);
- a channel repeated within a joint gets ``_2``, ``_3`` (``rz``, ``rx``, ``rz_2``).

So a BVH ``Zrotation`` channel, a revolute joint about +Z written inline or read from a
URDF, and a glTF node's rotation about Z are all ``<joint>.rz``, as Pinocchio calls those
joints RZ (and RevoluteUnaligned otherwise) and Blender's F-curves Z Euler rotation. The
names of earlier releases (``knee.angle``, ``slider.offset``, ``Hips.z``) are kept as
aliases, listed by :attr:`JointType.former_suffixes`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal, NamedTuple

from animkit.errors import InputError
from animkit.rotations import EULER_ORDERS as _ROTATION_ORDERS

# The joint types, which animkit.skeleton re-exports; the vocabularies below (AXIS_NAMES,
# CHANNEL_VOCABULARY, EULER_ORDERS) are imported from this module by name.
__all__ = [
    "BVHChannels",
    "Ball",
    "BallExp",
    "Fixed",
    "Free",
    "JointType",
    "Mimic",
    "Primitive",
    "Prismatic",
    "Revolute",
    "Universal",
]

Vec3 = tuple[float, float, float]
PrimitiveKind = Literal["rotate", "translate", "exp"]

#: The unit axes by letter.
AXIS_NAMES: dict[str, Vec3] = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}

#: The Euler orders a :class:`Ball` accepts: the six Tait-Bryan orders (every permutation of
#: XYZ, the ones BVH files use) and the six proper Euler orders (first axis repeated last),
#: the same as :data:`animkit.rotations.EULER_ORDERS`.
EULER_ORDERS: tuple[str, ...] = _ROTATION_ORDERS

_CHANNELS: dict[str, tuple[PrimitiveKind, str]] = {
    "XPOSITION": ("translate", "X"),
    "YPOSITION": ("translate", "Y"),
    "ZPOSITION": ("translate", "Z"),
    "XROTATION": ("rotate", "X"),
    "YROTATION": ("rotate", "Y"),
    "ZROTATION": ("rotate", "Z"),
}
#: Every channel a parameter name may end in (before a "_2", "_3" repeat mark).
CHANNEL_VOCABULARY: tuple[str, ...] = ("tx", "ty", "tz", "rx", "ry", "rz", "t", "r", "r1", "r2")

_CHANNEL_NAMES = ("Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation")


class Primitive(NamedTuple):
    """One elementary motion of a joint.

    Attributes:
        kind: "rotate" (about ``axis`` by the parameter, radians), "translate" (along
            ``axis`` by the parameter, length unit) or "exp" (rotation by the rotation vector
            made of three consecutive parameters; ``axis`` is unused).
        axis: unit axis in the joint's frame, shape (3,).
        param: index of the (first) parameter among the joint's own parameters.
        suffix: default parameter name suffix (the skeleton prefixes the joint name).
    """

    kind: PrimitiveKind
    axis: Vec3
    param: int
    suffix: str


def _axis(value: object, what: str) -> Vec3:
    """A finite non-zero 3-vector, normalized; InputError otherwise."""
    try:
        seq = [float(v) for v in value]  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        raise InputError(f"{what}: expected 3 numbers, found {value!r}") from None
    if len(seq) != 3:
        raise InputError(f"{what}: expected 3 numbers, found {len(seq)}: {value!r}")
    if not all(math.isfinite(v) for v in seq):
        raise InputError(f"{what}: expected finite numbers, found {value!r}")
    scale = max(abs(v) for v in seq)  # scaled first: an axis of 1e300 must not overflow
    if scale == 0.0:
        raise InputError(f"{what}: expected a non-zero axis, found {value!r}")
    unit = [v / scale for v in seq]
    norm = math.sqrt(unit[0] ** 2 + unit[1] ** 2 + unit[2] ** 2)
    if norm * scale < 1e-12:
        raise InputError(f"{what}: expected a non-zero axis, found {value!r}")
    return (unit[0] / norm, unit[1] / norm, unit[2] / norm)


def _axis_channel(kind: str, axis: Vec3, unaligned: str) -> str:
    """``rx``/``ry``/``rz`` (``tx``...) for a motion about (along) +X, +Y or +Z, else
    ``unaligned``."""
    for letter, unit in AXIS_NAMES.items():
        if axis == unit:
            return ("t" if kind == "translate" else "r") + letter.lower()
    return unaligned


def _unique_suffixes(suffixes: Sequence[str]) -> tuple[str, ...]:
    """Make repeated suffixes unique: the second "x" becomes "x_2", the third "x_3"."""
    seen: dict[str, int] = {}
    out = []
    for s in suffixes:
        seen[s] = seen.get(s, 0) + 1
        out.append(s if seen[s] == 1 else f"{s}_{seen[s]}")
    return tuple(out)


def _order(order: object, what: str) -> str:
    if not isinstance(order, str) or order not in EULER_ORDERS:
        raise InputError(
            f"{what}: expected an Euler order, one of {', '.join(EULER_ORDERS)} (intrinsic, "
            f"upper case, applied left to right), found {order!r}"
        )
    return order


class JointType:
    """Base of every joint type: ``dof`` parameters moved by ``primitives``."""

    @property
    def dof(self) -> int:
        """Number of parameters the joint owns."""
        raise NotImplementedError

    @property
    def primitives(self) -> tuple[Primitive, ...]:
        """The primitives, in the order they are applied (left to right)."""
        raise NotImplementedError

    @property
    def param_suffixes(self) -> tuple[str, ...]:
        """Default name suffix of each parameter, shape (dof,): its channel (see the module
        docstring for the rule)."""
        raise NotImplementedError

    @property
    def former_suffixes(self) -> tuple[str, ...]:
        """The suffixes earlier releases gave (``angle``, ``offset``, ``z``), shape (dof,):
        the skeleton accepts ``<joint>.<former>`` as an alias of each parameter."""
        return self.param_suffixes


class _PrimitiveList(JointType):
    """A joint whose every primitive has a parameter of its own, in order."""

    _prims: tuple[Primitive, ...]

    @property
    def dof(self) -> int:
        return len(self._prims)

    @property
    def primitives(self) -> tuple[Primitive, ...]:
        return self._prims

    @property
    def param_suffixes(self) -> tuple[str, ...]:
        return tuple(p.suffix for p in self._prims)

    @property
    def former_suffixes(self) -> tuple[str, ...]:
        # rotations about named axes were "x", "y", "z" (and "z_2")
        return tuple(
            p.suffix[1:] if p.kind == "rotate" and p.suffix[:2] in ("rx", "ry", "rz") else p.suffix
            for p in self._prims
        )


def _euler_prims(order: str, start: int) -> list[Primitive]:
    letters = _unique_suffixes([f"r{c.lower()}" for c in order])
    return [
        Primitive("rotate", AXIS_NAMES[c], start + i, s)
        for i, (c, s) in enumerate(zip(order, letters, strict=True))
    ]


@dataclass(frozen=True)
class Revolute(_PrimitiveList):
    """One rotation about a unit axis of the joint's frame (1 DOF: a knee, an elbow).

    The axis, shape (3,), is normalized by the constructor. Parameter suffix: "rx", "ry"
    or "rz" for an axis of +X, +Y or +Z, else "r" (formerly "angle").
    """

    axis: Vec3
    _prims: tuple[Primitive, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        a = _axis(self.axis, "Revolute axis")
        object.__setattr__(self, "axis", a)
        object.__setattr__(self, "_prims", (Primitive("rotate", a, 0, _axis_channel("r", a, "r")),))

    @property
    def former_suffixes(self) -> tuple[str, ...]:
        return ("angle",)


@dataclass(frozen=True)
class Prismatic(_PrimitiveList):
    """One translation along a unit axis (1 DOF). Parameter suffix: "tx", "ty" or "tz" for
    an axis of +X, +Y or +Z, else "t" (formerly "offset")."""

    axis: Vec3
    _prims: tuple[Primitive, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        a = _axis(self.axis, "Prismatic axis")
        object.__setattr__(self, "axis", a)
        prim = Primitive("translate", a, 0, _axis_channel("translate", a, "t"))
        object.__setattr__(self, "_prims", (prim,))

    @property
    def former_suffixes(self) -> tuple[str, ...]:
        return ("offset",)


@dataclass(frozen=True)
class Universal(_PrimitiveList):
    """Two rotations, about ``axis1`` then about ``axis2`` of the rotated frame (2 DOF).

    The axes must not be parallel. Parameter suffixes: "r1", "r2" (formerly "angle1",
    "angle2").
    """

    axis1: Vec3
    axis2: Vec3
    _prims: tuple[Primitive, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        a1 = _axis(self.axis1, "Universal axis1")
        a2 = _axis(self.axis2, "Universal axis2")
        cross = (
            a1[1] * a2[2] - a1[2] * a2[1],
            a1[2] * a2[0] - a1[0] * a2[2],
            a1[0] * a2[1] - a1[1] * a2[0],
        )
        if math.sqrt(sum(c * c for c in cross)) < 1e-9:
            raise InputError(
                f"Universal axes: expected two non-parallel axes, found {self.axis1!r} and "
                f"{self.axis2!r}"
            )
        object.__setattr__(self, "axis1", a1)
        object.__setattr__(self, "axis2", a2)
        prims = (Primitive("rotate", a1, 0, "r1"), Primitive("rotate", a2, 1, "r2"))
        object.__setattr__(self, "_prims", prims)

    @property
    def former_suffixes(self) -> tuple[str, ...]:
        return ("angle1", "angle2")


@dataclass(frozen=True)
class Ball(_PrimitiveList):
    """Three rotations about the joint's own axes in ``order`` (3 DOF: a shoulder, a hip).

    ``order="ZXY"`` gives R = Rz(q0) @ Rx(q1) @ Ry(q2) (intrinsic, as BVH applies channels).
    Any order of :data:`EULER_ORDERS`. Parameter suffixes: "r" and the axis letters, in
    order ("rz", "rx", "ry"); a repeated axis gets "_2" ("rz", "rx", "rz_2").
    """

    order: str = "ZXY"
    _prims: tuple[Primitive, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        order = _order(self.order, "Ball order")
        object.__setattr__(self, "_prims", tuple(_euler_prims(order, 0)))


@dataclass(frozen=True)
class BallExp(JointType):
    """A ball joint parameterized by a rotation vector r (exp map), free of gimbal lock.

    R = exp([r]x): rotation by |r| radians about r / |r|. Three parameters, suffixes
    "rx", "ry", "rz". Its Jacobian uses the exact derivative of the exp map.
    """

    @property
    def dof(self) -> int:
        return 3

    @property
    def primitives(self) -> tuple[Primitive, ...]:
        return (Primitive("exp", (0.0, 0.0, 0.0), 0, "r"),)

    @property
    def param_suffixes(self) -> tuple[str, ...]:
        return ("rx", "ry", "rz")


@dataclass(frozen=True)
class Fixed(_PrimitiveList):
    """No motion: the joint's transform is its offset (0 DOF)."""

    _prims: tuple[Primitive, ...] = field(default=(), init=False, repr=False, compare=False)


@dataclass(frozen=True)
class Free(_PrimitiveList):
    """A free root: translations tx, ty, tz along the joint's axes, then Ball(order) (6 DOF).

    Parameter suffixes: "tx", "ty", "tz", then "r" and the rotation letters in ``order``.
    """

    order: str = "ZYX"
    _prims: tuple[Primitive, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        order = _order(self.order, "Free order")
        prims = [
            Primitive("translate", AXIS_NAMES[c], i, f"t{c.lower()}") for i, c in enumerate("XYZ")
        ]
        prims += _euler_prims(order, 3)
        object.__setattr__(self, "_prims", tuple(prims))


@dataclass(frozen=True, init=False)
class BVHChannels(_PrimitiveList):
    """A BVH channel list, in file order: each ``?position`` channel is a translation along
    that local axis, each ``?rotation`` channel a rotation about it.

    ``BVHChannels(["Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation",
    "Yrotation"])``. Channel names are matched case-insensitively and stored in the BVH
    spelling. Parameter suffixes: "tx"/"ty"/"tz" for positions, "rx"/"ry"/"rz" for
    rotations (formerly "x"/"y"/"z"); a repeated one gets "_2", "_3".
    """

    channels: tuple[str, ...]
    _prims: tuple[Primitive, ...] = field(repr=False, compare=False)

    def __init__(self, channels: Sequence[str]) -> None:
        if isinstance(channels, str):
            raise InputError(
                f"BVHChannels: expected a sequence of channel names, found the string {channels!r}"
            )
        names = []
        kinds = []
        for i, ch in enumerate(channels):
            key = ch.upper() if isinstance(ch, str) else None
            if key is None or key not in _CHANNELS:
                raise InputError(
                    f"BVHChannels[{i}]: expected one of {', '.join(_CHANNEL_NAMES)}, found {ch!r}"
                )
            kinds.append(_CHANNELS[key])
            names.append(f"{key[0]}{key[1:].lower()}")
        suffixes = _unique_suffixes(
            [("t" if k == "translate" else "r") + a.lower() for k, a in kinds]
        )
        prims = tuple(
            Primitive(k, AXIS_NAMES[a], i, s)
            for i, ((k, a), s) in enumerate(zip(kinds, suffixes, strict=True))
        )
        object.__setattr__(self, "channels", tuple(names))
        object.__setattr__(self, "_prims", prims)


@dataclass(frozen=True, init=False)
class Mimic(JointType):
    """A joint that follows other parameters and owns none (URDF ``<mimic>``; 0 DOF).

    The wrapped ``joint``'s i-th parameter is ``multiplier[i] * p[master[i]] + offset[i]``,
    where ``master[i]`` names a parameter of the skeleton (any joint's). ``joint`` is a
    joint type whose every primitive has one parameter (not :class:`BallExp`, not another
    Mimic). ``master``, ``multiplier`` and ``offset`` are one value per parameter of
    ``joint``; a single value serves a 1-DOF joint. The Jacobian column of each master gets
    ``multiplier`` times the motion of the mimicking joint.
    """

    joint: JointType
    master: tuple[str, ...]
    multiplier: tuple[float, ...] = (1.0,)
    offset: tuple[float, ...] = (0.0,)

    def __init__(
        self,
        joint: JointType,
        master: str | Sequence[str],
        multiplier: float | Sequence[float] = 1.0,
        offset: float | Sequence[float] = 0.0,
    ) -> None:
        if not isinstance(joint, _PrimitiveList) or isinstance(joint, Fixed):
            raise InputError(
                f"Mimic: expected a joint type with parameters of one primitive each "
                f"(Revolute, Prismatic, Universal, Ball, Free, BVHChannels), found {joint!r}"
            )
        n = joint.dof
        masters = (master,) if isinstance(master, str) else tuple(master)
        if len(masters) != n or not all(isinstance(m, str) for m in masters):
            raise InputError(
                f"Mimic master: expected {n} parameter name(s), one per parameter of "
                f"{joint!r}, found {master!r}"
            )

        def per_dof(value: float | Sequence[float], what: str) -> tuple[float, ...]:
            try:
                vals = (
                    (float(value),) * n
                    if isinstance(value, int | float)
                    else tuple(float(v) for v in value)
                )
            except (TypeError, ValueError):
                raise InputError(f"Mimic {what}: expected numbers, found {value!r}") from None
            if len(vals) != n or not all(math.isfinite(v) for v in vals):
                raise InputError(f"Mimic {what}: expected {n} finite number(s), found {value!r}")
            return vals

        object.__setattr__(self, "joint", joint)
        object.__setattr__(self, "master", masters)
        object.__setattr__(self, "multiplier", per_dof(multiplier, "multiplier"))
        object.__setattr__(self, "offset", per_dof(offset, "offset"))

    @property
    def dof(self) -> int:
        return 0

    @property
    def primitives(self) -> tuple[Primitive, ...]:
        """The wrapped joint's primitives; their ``param`` indexes ``master``."""
        return self.joint.primitives

    @property
    def param_suffixes(self) -> tuple[str, ...]:
        return ()
