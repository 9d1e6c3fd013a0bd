"""Constraints of the scene graph: each rewrites its owner's world transform per frame.

A constraint sees the owner's ``node_to_world`` (T..., 4, 4) after parenting and after the
constraints before it, the times ``t`` (T...,) in seconds, and the world transforms of
its targets; it returns the constrained transform, which is blended with the incoming one
by its ``influence`` (0: no effect, 1: full effect; positions lerp, rotations slerp).
Targets are node names (or the nodes themselves). Transforms are rigid.
"""

from __future__ import annotations

import abc
from collections.abc import Callable, Sequence
from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.curves import Curve
from animkit.errors import InputError
from animkit.rotations import euler_from_matrix, matrix_from_euler
from animkit.scenegraph._frames import (
    aim_rotation,
    as_unit3,
    as_vec3,
    axis_rotation,
    blend_rigid,
    check_influence,
    sample_animatable,
    with_position,
    with_rotation,
)
from animkit.scenegraph.path import ArcLength

FloatArray: TypeAlias = NDArray[np.float64]
Lookup: TypeAlias = Callable[[str], FloatArray]

__all__ = [
    "Aim",
    "ChildOf",
    "Constraint",
    "CopyLocation",
    "CopyRotation",
    "CopyTransforms",
    "FollowPath",
    "LimitLocation",
    "LimitRotation",
    "LookAt",
    "Pole",
]


def target_name(target: object, where: str) -> str:
    """The node name of a target given as a name or as a node (anything with ``.name``)."""
    name = target if isinstance(target, str) else getattr(target, "name", None)
    if not isinstance(name, str) or not name:
        raise InputError(f"{where}: expected a node or a node name, found {target!r}")
    return name


class Constraint(abc.ABC):
    """One constraint; subclasses say their targets and how they rewrite the transform.

    Attributes:
        influence: a number in [0, 1], a function of time or a channel (``.sample(t)``).
    """

    kind: str = "constraint"

    def __init__(self, influence: object = 1.0) -> None:
        self.influence = check_influence(influence, self.kind)

    def targets(self) -> tuple[str, ...]:
        """Names of the nodes this constraint reads (evaluated before its owner)."""
        return ()

    @abc.abstractmethod
    def apply(self, world: FloatArray, t: FloatArray, lookup: Lookup) -> FloatArray:
        """The fully constrained ``node_to_world`` (T..., 4, 4)."""

    def evaluate(self, world: FloatArray, t: FloatArray, lookup: Lookup) -> FloatArray:
        """``world`` (T..., 4, 4) blended towards :meth:`apply` by the influence at ``t``."""
        w = sample_animatable(self.influence, t, f"{self.kind}.influence")
        if np.all(w == 0.0):
            return world
        return blend_rigid(world, self.apply(world, t, lookup), w)


class _Targeted(Constraint):
    def __init__(self, target: object, influence: object = 1.0) -> None:
        super().__init__(influence)
        self.target = target_name(target, f"{self.kind}.target")

    def targets(self) -> tuple[str, ...]:
        return (self.target,)


class ChildOf(_Targeted):
    """world = target_to_world @ inverse @ world (Blender's Child Of; ``inverse`` is the
    "set inverse" matrix (4, 4), identity by default)."""

    kind = "child_of"

    def __init__(self, target: object, inverse: ArrayLike | None = None, influence: object = 1.0):
        super().__init__(target, influence)
        inv = np.eye(4) if inverse is None else np.asarray(inverse, dtype=np.float64)
        if inv.shape != (4, 4) or not np.all(np.isfinite(inv)):
            raise InputError(
                f"child_of.inverse: expected a finite (4, 4) matrix, found {inv.shape}"
            )
        self.inverse = inv

    def apply(self, world: FloatArray, t: FloatArray, lookup: Lookup) -> FloatArray:
        return lookup(self.target) @ self.inverse @ world


class CopyLocation(_Targeted):
    """The owner's world position takes the target's on the chosen ``axes`` (x, y, z)."""

    kind = "copy_location"

    def __init__(
        self, target: object, axes: Sequence[bool] = (True, True, True), influence: object = 1.0
    ):
        super().__init__(target, influence)
        if len(axes) != 3:
            raise InputError(f"copy_location.axes: expected 3 booleans, found {axes!r}")
        self.axes = np.array([bool(a) for a in axes])

    def apply(self, world: FloatArray, t: FloatArray, lookup: Lookup) -> FloatArray:
        p = np.where(self.axes, lookup(self.target)[..., :3, 3], world[..., :3, 3])
        return with_position(world, p)


class CopyRotation(_Targeted):
    """The owner's world rotation becomes the target's."""

    kind = "copy_rotation"

    def apply(self, world: FloatArray, t: FloatArray, lookup: Lookup) -> FloatArray:
        return with_rotation(world, lookup(self.target)[..., :3, :3])


class CopyTransforms(_Targeted):
    """The owner's world transform becomes the target's."""

    kind = "copy_transforms"

    def apply(self, world: FloatArray, t: FloatArray, lookup: Lookup) -> FloatArray:
        return np.broadcast_to(lookup(self.target), world.shape).copy()


class Aim(_Targeted):
    """Track-to: the owner's local ``axis`` points at the target's origin, its local ``up``
    axis as close to ``world_up`` as that allows; the position is kept."""

    kind = "aim"

    def __init__(
        self,
        target: object,
        axis: ArrayLike = (0.0, 0.0, 1.0),
        up: ArrayLike = (0.0, 1.0, 0.0),
        world_up: ArrayLike = (0.0, 1.0, 0.0),
        influence: object = 1.0,
    ):
        super().__init__(target, influence)
        self.axis = as_unit3(axis, f"{self.kind}.axis")
        self.up = as_unit3(up, f"{self.kind}.up")
        self.world_up = as_unit3(world_up, f"{self.kind}.world_up")
        if np.linalg.norm(np.cross(self.axis, self.up)) < 1e-9:
            raise InputError(f"{self.kind}.up: expected an axis not parallel to axis {self.axis}")

    def apply(self, world: FloatArray, t: FloatArray, lookup: Lookup) -> FloatArray:
        d = lookup(self.target)[..., :3, 3] - world[..., :3, 3]
        n = np.linalg.norm(d, axis=-1)
        safe = np.where((n > 1e-12)[..., None], d, world[..., :3, :3] @ self.axis)
        return with_rotation(world, aim_rotation(safe, self.axis, self.up, self.world_up))


class LookAt(Aim):
    """A camera's aim: local −Z toward the target, +Y up towards ``world_up``."""

    kind = "look_at"

    def __init__(
        self, target: object, world_up: ArrayLike = (0.0, 1.0, 0.0), influence: object = 1.0
    ):
        super().__init__(target, (0.0, 0.0, -1.0), (0.0, 1.0, 0.0), world_up, influence)


def _bounds(value: Sequence[float | None] | None, fill: float, name: str) -> FloatArray:
    if value is None:
        return np.full(3, fill)
    raw = np.array([fill if v is None else v for v in value], dtype=np.float64)
    if raw.shape != (3,) or np.any(np.isnan(raw)):
        raise InputError(f"{name}: expected 3 numbers (None for no bound), found {value!r}")
    return raw


def limit_bounds(
    low: Sequence[float | None] | None, high: Sequence[float | None] | None, kind: str
) -> tuple[FloatArray, FloatArray]:
    """(min, max) per axis (3,) of a limit constraint (None: unbounded on that side),
    ``min <= max`` on every axis; ``kind`` names the constraint in its errors."""
    lo = _bounds(low, -np.inf, f"{kind}.min")
    hi = _bounds(high, np.inf, f"{kind}.max")
    if np.any(lo > hi):
        raise InputError(f"{kind}: expected min <= max on every axis")
    return lo, hi


class LimitLocation(Constraint):
    """Clips the owner's world position to [``min``, ``max``] per axis (None: no bound)."""

    kind = "limit_location"

    def __init__(
        self,
        min: Sequence[float | None] | None = None,
        max: Sequence[float | None] | None = None,
        influence: object = 1.0,
    ):
        super().__init__(influence)
        self.low, self.high = limit_bounds(min, max, "limit_location")

    def apply(self, world: FloatArray, t: FloatArray, lookup: Lookup) -> FloatArray:
        return with_position(world, np.clip(world[..., :3, 3], self.low, self.high))


class LimitRotation(Constraint):
    """Clips the owner's world rotation, as Euler angles in ``order`` (radians; intrinsic,
    as :func:`animkit.rotations.euler_from_matrix` reads them), to [``min``, ``max``]."""

    kind = "limit_rotation"

    def __init__(
        self,
        min: Sequence[float | None] | None = None,
        max: Sequence[float | None] | None = None,
        order: str = "XYZ",
        influence: object = 1.0,
    ):
        super().__init__(influence)
        self.low, self.high = limit_bounds(min, max, "limit_rotation")
        matrix_from_euler(np.zeros(3), order)  # refuses an unknown order here
        self.order = order

    def apply(self, world: FloatArray, t: FloatArray, lookup: Lookup) -> FloatArray:
        angles = euler_from_matrix(world[..., :3, :3], self.order)
        clipped = np.clip(angles, self.low, self.high)
        return with_rotation(world, matrix_from_euler(clipped, self.order))


class FollowPath(Constraint):
    """Moves the owner along ``path`` at constant speed (arc-length parameterised).

    The fraction of the path's length travelled is ``fraction`` (animatable; its rate, for
    banking, from its ``derivative(t)`` when it has one), by default
    ``(t - start) / duration`` clipped to [0, 1], with ``duration`` the path's key span.
    With ``follow`` the owner's local ``axis`` runs along the tangent and its ``up`` axis
    towards ``world_up``; ``banking`` (a factor, True = 1) tilts ``up`` into the turn like a
    coordinated turn: along ``gravity * world_up + banking * v² κ n``, with v the speed in
    length units per second, κ the curvature and n the principal normal.
    """

    kind = "follow_path"

    def __init__(
        self,
        path: Curve,
        *,
        start: float = 0.0,
        duration: float | None = None,
        fraction: object = None,
        follow: bool = True,
        axis: ArrayLike = (0.0, 0.0, 1.0),
        up: ArrayLike = (0.0, 1.0, 0.0),
        world_up: ArrayLike = (0.0, 1.0, 0.0),
        banking: float | bool = 0.0,
        gravity: float = 9.81,
        influence: object = 1.0,
    ):
        super().__init__(influence)
        self.table = ArcLength(path)
        lo, hi = path.domain
        self.start = float(start)
        self.duration = float(hi - lo if duration is None else duration)
        if not self.duration > 0.0:
            raise InputError(f"follow_path.duration: expected > 0 s, found {duration}")
        self.fraction = fraction
        self.follow = bool(follow)
        self.axis = as_unit3(axis, "follow_path.axis")
        self.up = as_unit3(up, "follow_path.up")
        self.world_up = as_unit3(world_up, "follow_path.world_up")
        self.banking = float(banking)
        self.gravity = float(gravity)

    def travelled(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(arc length s, its rate ds/dt) at ``t`` (T...,): length units, per second."""
        if self.fraction is None:
            f = (t - self.start) / self.duration
            inside = (f >= 0.0) & (f <= 1.0)
            rate = np.where(inside, 1.0 / self.duration, 0.0)
            f = np.clip(f, 0.0, 1.0)
        else:
            f = sample_animatable(self.fraction, t, "follow_path.fraction")
            derivative = getattr(self.fraction, "derivative", None)
            if callable(derivative):  # a curve or channel knows its rate
                rate = sample_animatable(derivative(t), t, "follow_path.fraction rate")
            else:  # central differences of a plain function
                h = 1e-5
                fp = sample_animatable(self.fraction, t + h, "follow_path.fraction")
                fm = sample_animatable(self.fraction, t - h, "follow_path.fraction")
                rate = (fp - fm) / (2 * h)
            rate = np.where((f >= 0.0) & (f <= 1.0), rate, 0.0)
        length = self.table.length
        return np.clip(f, 0.0, 1.0) * length, rate * length

    def apply(self, world: FloatArray, t: FloatArray, lookup: Lookup) -> FloatArray:
        s, speed = self.travelled(t)
        u = self.table.parameter(s)
        curve = self.table.curve
        out = with_position(world, curve(u))
        if not self.follow:
            return out
        d1 = curve.derivative(u)
        d2 = curve.derivative(u, order=2)
        n1 = np.linalg.norm(d1, axis=-1, keepdims=True)
        tangent = d1 / np.maximum(n1, 1e-300)
        up = self.gravity * np.broadcast_to(self.world_up, tangent.shape)
        if self.banking:
            normal_acc = d2 - np.sum(d2 * tangent, axis=-1, keepdims=True) * tangent
            curvature_vec = normal_acc / np.maximum(n1, 1e-300) ** 2
            up = up + self.banking * speed[..., None] ** 2 * curvature_vec
        up = up / np.linalg.norm(up, axis=-1, keepdims=True)
        return with_rotation(out, aim_rotation(tangent, self.axis, self.up, up))


class Pole(Constraint):
    """Swings the middle joint of a two-joint chain about the ``root``–``effector`` line
    into the half-plane of ``root``, ``effector`` and ``pole`` (the elbow/knee plane).

    The owner is the middle joint; its distances to root and effector (the bone lengths)
    are kept, and its rotation turns with it.
    """

    kind = "pole"

    def __init__(self, root: object, effector: object, pole: object, influence: object = 1.0):
        super().__init__(influence)
        self.root = target_name(root, "pole.root")
        self.effector = target_name(effector, "pole.effector")
        self.pole = target_name(pole, "pole.pole")

    def targets(self) -> tuple[str, ...]:
        return (self.root, self.effector, self.pole)

    def apply(self, world: FloatArray, t: FloatArray, lookup: Lookup) -> FloatArray:
        r = lookup(self.root)[..., :3, 3]
        k = lookup(self.effector)[..., :3, 3] - r
        k = k / np.maximum(np.linalg.norm(k, axis=-1, keepdims=True), 1e-300)
        m = world[..., :3, 3] - r
        p = lookup(self.pole)[..., :3, 3] - r
        m_perp = m - np.sum(m * k, axis=-1, keepdims=True) * k
        p_perp = p - np.sum(p * k, axis=-1, keepdims=True) * k
        angle = np.arctan2(
            np.sum(k * np.cross(m_perp, p_perp), axis=-1), np.sum(m_perp * p_perp, axis=-1)
        )
        turn = axis_rotation(k, angle)
        out = with_position(world, r + np.einsum("...ij,...j->...i", turn, m))
        return with_rotation(out, turn @ world[..., :3, :3])


def two_bone_ik(
    root: ArrayLike, target: ArrayLike, pole: ArrayLike, upper: float, lower: float
) -> tuple[FloatArray, FloatArray]:
    """Analytic two-joint IK: (middle, end) positions (..., 3) for a chain from ``root``
    (..., 3) with bone lengths ``upper``, ``lower`` reaching for ``target`` (..., 3) (as far
    as the chain reaches), bending in the plane of root, target and ``pole`` (..., 3)
    towards the pole."""
    r = as_vec3(root, "root")
    d = as_vec3(target, "target") - r
    pv = as_vec3(pole, "pole") - r
    if not (upper > 0 and lower > 0):
        raise InputError(f"two_bone_ik: expected bone lengths > 0, found {upper}, {lower}")
    dist = np.linalg.norm(d, axis=-1, keepdims=True)
    k = d / np.maximum(dist, 1e-300)
    reach = np.clip(dist, abs(upper - lower), upper + lower)
    cos_a = np.clip((upper**2 + reach**2 - lower**2) / (2 * upper * reach), -1.0, 1.0)
    side = pv - np.sum(pv * k, axis=-1, keepdims=True) * k
    side = side / np.maximum(np.linalg.norm(side, axis=-1, keepdims=True), 1e-300)
    middle = r + upper * (cos_a * k + np.sqrt(1.0 - cos_a**2) * side)
    return middle, r + reach * k
