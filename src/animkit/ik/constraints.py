"""Pose constraints C_i(p): an effector of the skeleton meets a target.

Each constraint is a small immutable object: a joint, a target and a weight. Its residual
``value(sk, p)`` is zero when the effector meets the target, and ``jacobian(sk, p)`` is the
exact derivative of that residual (built from the skeleton's analytic Jacobian). Solvers
only stack them (:class:`animkit.ik.problem.SkeletonConstraints`).

- :class:`Position`: the world position of a point fixed in a joint's frame. Residual (3,):
  ``x(p) - target`` in the skeleton's length unit.
- :class:`Orientation`: the world rotation of a joint's frame. Residual (3,): the world
  rotation vector ``log(R(p) Rt^T)`` in radians (its norm is the angle between them).
- :class:`Pose`: both at once, from a (4, 4) rigid target. Residual (6,): position rows
  then orientation rows.

Targets may carry a leading batch shape (a batch of problems, solved at once), or vary in
time: any object with ``sample(t)`` or ``__call__(t)`` (a curve, a channel) is a
time-varying target, sampled by :meth:`Constraint.at` and by
:func:`animkit.ik.solve_motion`.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from animkit._checks import positive_number
from animkit.errors import InputError
from animkit.ik._pack import pack_poses_into, pack_rotations_into
from animkit.ik._rotation import left_jacobian_inverse, rotation_log
from animkit.rotations import matrix_from_quat, quat_from_matrix
from animkit.skeleton import Skeleton
from animkit.typing import FloatArray

__all__ = [
    "ORIENTATION", "POSE", "POSITION", "Constraint", "Orientation", "Pose", "Position", "shaped",
]  # fmt: skip

# Kinds of constraint the compiled solver evaluates (Constraint.kernel_kind).
POSITION = 0
ORIENTATION = 1
POSE = 2


_ORTHONORMAL_TOL = 1e-6
_ORIGIN = (0.0, 0.0, 0.0)
_ORIGIN_ARRAY = np.zeros(3)
_ORIGIN_ARRAY.flags.writeable = False


def _is_time_varying(target: object) -> bool:
    if isinstance(target, np.ndarray | list | tuple | float | int):
        return False
    return hasattr(target, "sample") or callable(target)


def _sample(source: Any, t: ArrayLike) -> Any:
    """Values of a time-varying target at times t (anything with sample(t) or __call__)."""
    if hasattr(source, "sample"):
        return source.sample(t)
    return source(t)


def _as_array(value: ArrayLike, what: str) -> FloatArray:
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{what}: expected numbers, found {value!r}") from None
    if np.isfinite(a).all():
        return a
    bad = ~np.isfinite(a)
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        raise InputError(
            f"{what}: expected finite numbers, found {a[index]} at index {list(index)}"
        )
    return a


_RENORMALIZE_FROM = 1e-12  # rotations less orthonormal than this are re-orthonormalized


def _check_report(report: FloatArray, shape: tuple[int, ...], what: str, found: FloatArray) -> None:
    """Refuse rotations that are not orthonormal / proper, and transforms whose last row is
    not 0 0 0 1, naming the first bad batch index."""
    bad = (report[:, 0] > _ORTHONORMAL_TOL) | ~(report[:, 1] > 0.0)
    if report.shape[1] > 2:
        last = report[:, 2] > 1e-9
        if last.any() and not bad[: int(last.argmax())].any():
            k = int(last.argmax())
            index = np.unravel_index(k, shape) if shape else ()
            where = f"{what}[{', '.join(map(str, index))}]" if index else what
            raise InputError(
                f"{where}: expected a rigid transform with last row 0 0 0 1, found "
                f"{found[k][3].tolist()}"
            )
    if bad.any():
        k = int(bad.argmax())
        index = np.unravel_index(k, shape) if shape else ()
        where = f"{what}[{', '.join(map(str, index))}]" if index else what
        rot = found[k][:3, :3]
        raise InputError(
            f"{where}: expected a rotation (orthonormal to {_ORTHONORMAL_TOL:g}, determinant "
            f"+1), found {rot.tolist()} (determinant {report[k, 1]:.6g})"
        )


def _renormalize(rows: FloatArray, report: FloatArray) -> None:
    """Replace, in place, packed rotations (N, 9) that are slightly off by the nearest
    rotation (through the quaternion)."""
    off = report[:, 0] > _RENORMALIZE_FROM
    if off.any():
        r = rows[off].reshape(-1, 3, 3)
        rows[off] = matrix_from_quat(quat_from_matrix(r)).reshape(-1, 9)


def shaped(target: object, what: str, tail: tuple[int, ...], meaning: str) -> FloatArray:
    """``target`` as a float array whose trailing dimensions are ``tail``, or an InputError
    naming ``what`` and what the shape means (e.g. "a position")."""
    t = _as_array(target, what)  # type: ignore[arg-type]
    if t.ndim < len(tail) or t.shape[-len(tail) :] != tail:
        dims = ", ".join(map(str, tail))
        raise InputError(f"{what}: expected shape (..., {dims}) ({meaning}), found {t.shape}")
    return t


def _weight(weight: float, what: str) -> float:
    return positive_number(weight, what)


def _joint_key(joint: object, what: str) -> str | int:
    if isinstance(joint, str) and joint:
        return joint
    if isinstance(joint, int | np.integer) and not isinstance(joint, bool):
        return int(joint)
    raise InputError(f"{what}: expected a joint name or index, found {joint!r}")


class Constraint:
    """Base of the pose constraints: a residual of :attr:`size` rows for one joint.

    Attributes:
        joint: joint name (or index).
        point: (3,) point in the joint's frame (length unit); the origin by default.
        weight: > 0, multiplies the constraint's squared residual in the penalty and
            least-squares objectives (rows are scaled by sqrt(weight)).
        size: number of residual rows.
        has_position, has_orientation: which error measures the constraint contributes
            (a position's rows come first); by default a position only.
        kernel_kind: the compiled solver's kind (``POSITION``, ``ORIENTATION``, ``POSE``),
            or None for a constraint it does not evaluate.
    """

    kernel_kind: ClassVar[int | None] = None

    size: ClassVar[int]
    has_position: ClassVar[bool] = True
    has_orientation: ClassVar[bool] = False
    packed_size: ClassVar[int]  # numbers per target in the packed (..., T) layout

    joint: str | int
    point: FloatArray
    weight: float
    _packed: FloatArray | None
    _source: Any

    def __init__(
        self,
        joint: str | int,
        target: Any,
        point: ArrayLike = (0.0, 0.0, 0.0),
        *,
        weight: float = 1.0,
    ) -> None:
        self._init(joint, target, point, weight)

    def _init(self, joint: object, target: object, point: ArrayLike, weight: float) -> None:
        name = type(self).__name__
        self.joint = _joint_key(joint, f"{name}.joint")
        where = f"{name}({self.joint!r})"
        if point is _ORIGIN or (isinstance(point, tuple) and point == _ORIGIN):
            self.point = _ORIGIN_ARRAY
        else:
            pt = _as_array(point, f"{where}.point")
            if pt.shape != (3,):
                raise InputError(f"{where}.point: expected shape (3,), found {pt.shape}")
            self.point = pt
            self.point.flags.writeable = False
        self.weight = (
            weight if type(weight) is float and 0.0 < weight < np.inf
            else _weight(weight, f"{where}.weight")
        )  # fmt: skip
        if _is_time_varying(target):
            self._packed = None
            self._source = target
        else:
            packed = self._pack(target, f"{where}.target")
            packed.flags.writeable = False
            self._packed = packed
            self._source = None

    def _pack(self, target: object, what: str) -> FloatArray:
        """The target as packed numbers (..., packed_size); validated."""
        raise NotImplementedError

    def _with_target(self, target: object) -> Constraint:
        raise NotImplementedError

    @property
    def target(self) -> FloatArray:
        """The target(s) as packed numbers (..., packed_size): the (..., 3) positions of
        :class:`Position` and :class:`~animkit.ik.PolePlane` (:class:`Pose` gives its
        (..., 4, 4) transforms; see also :attr:`Orientation.rotation`)."""
        return self.packed

    def __repr__(self) -> str:
        if self._packed is None:
            tgt = f"time-varying {type(self._source).__name__}"
        else:
            tgt = f"batch {self.batch_shape}" if self.batch_shape else "fixed"
        return f"{type(self).__name__}({self.joint!r}, {tgt}, weight={self.weight:g})"

    # --- targets -----------------------------------------------------------------------

    @property
    def time_varying(self) -> bool:
        """True when the target is a curve or channel (sample it with :meth:`at`)."""
        return self._packed is None

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Leading batch shape of the target; () for one target."""
        if self._packed is None:
            return ()
        return tuple(self._packed.shape[:-1])

    @property
    def packed(self) -> FloatArray:
        """The target as packed numbers (..., packed_size): position (3), then the
        row-major rotation matrix (9) where the constraint has one."""
        if self._packed is None:
            raise InputError(
                f"{self!r}: the target varies in time; sample it with .at(t) or solve it "
                "with animkit.ik.solve_motion"
            )
        return self._packed

    def at(self, t: ArrayLike) -> Constraint:
        """The constraint with its time-varying target sampled at times t (any shape).

        The result's batch shape is t's shape. A fixed target is returned unchanged.
        """
        if self._packed is not None:
            return self
        return self._with_target(_sample(self._source, np.asarray(t, dtype=np.float64)))

    # --- residuals -----------------------------------------------------------------------

    def evaluate(
        self, sk: Skeleton, p: FloatArray, packed: FloatArray, jacobian: bool
    ) -> tuple[FloatArray, FloatArray | None]:
        """Residual (N, size) and, when asked, its Jacobian (N, size, P) at poses p (N, P)
        against packed targets (N, packed_size) (no broadcasting, no checks)."""
        raise NotImplementedError

    def errors(self, value: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(position error, orientation error), each (...,), from residuals (..., size):
        the distance (length unit) and the angle (radians); 0 where not constrained."""
        zero = np.zeros(value.shape[:-1])
        pos = np.linalg.norm(value[..., :3], axis=-1) if self.has_position else zero
        ori = np.linalg.norm(value[..., -3:], axis=-1) if self.has_orientation else zero
        return pos, ori

    def _broadcast(
        self, sk: Skeleton, p: ArrayLike
    ) -> tuple[FloatArray, FloatArray, tuple[int, ...]]:
        a = np.asarray(p, dtype=np.float64)
        if a.ndim == 0 or a.shape[-1] != sk.dof:
            raise InputError(f"p: expected shape (..., {sk.dof}), found {a.shape}")
        packed = self.packed
        shape = np.broadcast_shapes(a.shape[:-1], packed.shape[:-1])
        flat_p = np.broadcast_to(a, (*shape, sk.dof)).reshape(-1, sk.dof)
        flat_t = np.broadcast_to(packed, (*shape, self.packed_size)).reshape(-1, self.packed_size)
        return np.ascontiguousarray(flat_p), flat_t, shape

    def value(self, sk: Skeleton, p: ArrayLike) -> FloatArray:
        """Residual C_i(p), shape (..., size): batch of p broadcast with the target's."""
        flat_p, flat_t, shape = self._broadcast(sk, p)
        v, _ = self.evaluate(sk, flat_p, flat_t, False)
        return v.reshape(*shape, self.size)

    def jacobian(self, sk: Skeleton, p: ArrayLike) -> FloatArray:
        """dC_i/dp, shape (..., size, P)."""
        return self.value_and_jacobian(sk, p)[1]

    def value_and_jacobian(self, sk: Skeleton, p: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """(:meth:`value`, :meth:`jacobian`) in one pass."""
        flat_p, flat_t, shape = self._broadcast(sk, p)
        v, jac = self.evaluate(sk, flat_p, flat_t, True)
        assert jac is not None
        return v.reshape(*shape, self.size), jac.reshape(*shape, self.size, sk.dof)


class Position(Constraint):
    """The world position of ``point`` (in ``joint``'s frame) equals ``target``.

    Args:
        joint: joint name or index.
        target: (..., 3) world position(s), length unit; or a time-varying target
            (``sample(t)`` / ``__call__(t)`` giving t.shape + (3,)).
        point: (3,) in the joint's frame; default the joint's origin.
        weight: > 0.

    Raises:
        InputError: a target of the wrong shape or with NaN or infinite values.
    """

    size = 3
    packed_size = 3
    kernel_kind = POSITION

    def _pack(self, target: object, what: str) -> FloatArray:
        return shaped(target, what, (3,), "a position").copy()

    def _with_target(self, target: object) -> Constraint:
        return Position(self.joint, target, self.point, weight=self.weight)

    def evaluate(
        self, sk: Skeleton, p: FloatArray, packed: FloatArray, jacobian: bool
    ) -> tuple[FloatArray, FloatArray | None]:
        if not jacobian:
            return sk.points(p, self.joint, self.point) - packed, None
        x, jac = sk.points_and_jacobian(p, self.joint, self.point)
        return x - packed, jac[..., :3, :]


def _pack_rotation(target: object, what: str) -> FloatArray:
    r = _as_array(target, what)  # type: ignore[arg-type]
    if r.ndim >= 2 and r.shape[-2:] == (3, 3):
        shape = r.shape[:-2]
        flat = np.ascontiguousarray(r.reshape(-1, 3, 3))
        packed = np.empty((flat.shape[0], 9))
        report = np.empty((flat.shape[0], 2))
        pack_rotations_into(flat, packed, report)
        _check_report(report, shape, what, flat)
        _renormalize(packed, report)
        return packed.reshape(*shape, 9)
    if r.ndim >= 1 and r.shape[-1] == 4:
        m = matrix_from_quat(r)
        return m.reshape(*m.shape[:-2], 9)
    raise InputError(
        f"{what}: expected rotation matrices (..., 3, 3) or unit quaternions (..., 4) "
        f"(w, x, y, z), found shape {r.shape}"
    )


def _orientation_rows(
    rotation: FloatArray, target_rows: FloatArray, angular: FloatArray | None
) -> tuple[FloatArray, FloatArray | None]:
    """log(R Rt^T) (N, 3) and J_l^-1 @ angular rows (N, 3, P)."""
    rt = target_rows.reshape(-1, 3, 3)
    e = rotation_log(rotation @ np.swapaxes(rt, -1, -2))
    if angular is None:
        return e, None
    return e, left_jacobian_inverse(e) @ angular


class Orientation(Constraint):
    """The world rotation of ``joint``'s frame equals ``rotation``.

    Args:
        joint: joint name or index.
        rotation: (..., 3, 3) rotation matrices or (..., 4) quaternions (w, x, y, z), or a
            time-varying target giving either.
        weight: > 0.

    The residual is the world rotation vector log(R Rt^T) (radians).

    Raises:
        InputError: a non-rotation matrix, a zero quaternion, NaN or infinite values.
    """

    size = 3
    has_position = False
    has_orientation = True
    packed_size = 9
    kernel_kind = ORIENTATION

    def __init__(self, joint: str | int, rotation: Any, *, weight: float = 1.0) -> None:
        self._init(joint, rotation, _ORIGIN, weight)

    def _pack(self, target: object, what: str) -> FloatArray:
        return _pack_rotation(target, what)

    def _with_target(self, target: object) -> Constraint:
        return Orientation(self.joint, target, weight=self.weight)

    @property
    def rotation(self) -> FloatArray:
        """(..., 3, 3) target rotation(s)."""
        return self.packed.reshape(*self.batch_shape, 3, 3)

    def evaluate(
        self, sk: Skeleton, p: FloatArray, packed: FloatArray, jacobian: bool
    ) -> tuple[FloatArray, FloatArray | None]:
        rot = sk.joint_to_world(p, self.joint)[..., :3, :3]
        angular = sk.jacobian(p, self.joint)[..., 3:, :] if jacobian else None
        return _orientation_rows(rot, packed, angular)


class Pose(Constraint):
    """The joint's world transform equals ``target`` (position of ``point`` and rotation).

    Args:
        joint: joint name or index.
        target: (..., 4, 4) rigid transforms (joint_to_world wanted), or a time-varying
            target giving them. The position rows compare ``point`` carried by the joint
            with ``target @ [point, 1]``.
        point: (3,) in the joint's frame; default the origin.
        weight: > 0.

    Raises:
        InputError: a non-rigid target, NaN or infinite values.
    """

    size = 6
    has_orientation = True
    packed_size = 12
    kernel_kind = POSE

    def _pack(self, target: object, what: str) -> FloatArray:
        t = shaped(target, what, (4, 4), "rigid transforms")
        shape = t.shape[:-2]
        flat = np.ascontiguousarray(t.reshape(-1, 4, 4))
        packed = np.empty((flat.shape[0], 12))
        report = np.empty((flat.shape[0], 3))
        pack_poses_into(flat, self.point, packed, report)
        _check_report(report, shape, what, flat)
        if (report[:, 0] > _RENORMALIZE_FROM).any():
            _renormalize(packed[:, 3:], report)  # a view: renormalized in place
            off = report[:, 0] > _RENORMALIZE_FROM
            rot = packed[off, 3:].reshape(-1, 3, 3)
            packed[off, :3] = flat[off, :3, 3] + rot @ self.point
        return packed.reshape(*shape, 12)

    def _with_target(self, target: object) -> Constraint:
        return Pose(self.joint, target, self.point, weight=self.weight)

    @property
    def target(self) -> FloatArray:
        """(..., 4, 4) target transform(s)."""
        packed = self.packed
        out = np.zeros((*self.batch_shape, 4, 4))
        rot = packed[..., 3:].reshape(*self.batch_shape, 3, 3)
        out[..., :3, :3] = rot
        out[..., :3, 3] = packed[..., :3] - rot @ self.point
        out[..., 3, 3] = 1.0
        return out

    def evaluate(
        self, sk: Skeleton, p: FloatArray, packed: FloatArray, jacobian: bool
    ) -> tuple[FloatArray, FloatArray | None]:
        frame = sk.joint_to_world(p, self.joint)
        rot = frame[..., :3, :3]
        x = rot @ self.point + frame[..., :3, 3]
        jac = sk.jacobian(p, self.joint, self.point) if jacobian else None
        e, ang = _orientation_rows(rot, packed[..., 3:], None if jac is None else jac[..., 3:, :])
        value = np.concatenate((x - packed[..., :3], e), axis=-1)
        if jac is None or ang is None:
            return value, None
        return value, np.concatenate((jac[..., :3, :], ang), axis=-2)
