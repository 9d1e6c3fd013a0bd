"""The :class:`Skeleton`: an articulated figure, its batched forward kinematics and Jacobians.

A skeleton is J joints in topological order (every parent before its children), each with a
rest offset (child_to_parent at rest), a joint type (:mod:`animkit.skeleton.joints`) and the
joint's slice of the P parameters. A pose is ``p`` of shape (..., P): radians for rotations,
the skeleton's length unit for translations.

Joint j's local transform (child_to_parent) is ``offsets[j] @ prim_1(q_1) @ prim_2(q_2) ...``
and its joint_to_world transform is ``joint_to_world[parent] @ child_to_parent``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit._checks import float_array
from animkit.errors import InputError
from animkit.skeleton import _kernels as K
from animkit.skeleton import _small
from animkit.skeleton.compiling import first_call, use_compiled
from animkit.skeleton.joints import JointType, Mimic
from animkit.skeleton.naming import resolve_aliases, unknown_name
from animkit.skeleton.tables import ChainTables, KinematicTables, chain_tables, flatten_primitives
from animkit.typing import FloatArray, IntArray

__all__ = ["Skeleton"]


_RIGID_TOL = 1e-6
_FK_KERNEL: Any = K.fk_kernel  # numba dispatchers, called with the skeleton's tables
_CHAIN_KERNEL: Any = K.chain_kernel


def _check_unique(names: Sequence[object], what: str, noun: str) -> dict[str, int]:
    """Every entry a non-empty string, none twice (InputError naming the entry): name ->
    index."""
    seen: dict[str, int] = {}
    for i, name in enumerate(names):
        if not isinstance(name, str) or not name:
            raise InputError(f"{what}[{i}]: expected a non-empty string, found {name!r}")
        if name in seen:
            raise InputError(
                f"{what}[{i}]: duplicate {noun} name {name!r} (also {what}[{seen[name]}]); "
                f"{noun} names must be unique"
            )
        seen[name] = i
    return seen


def _readonly(a: np.ndarray) -> Any:
    """A read-only C-contiguous copy whose flag cannot be turned back (its base is frozen)."""
    base = np.array(a, order="C", copy=True)
    base.flags.writeable = False
    return base.view()


def _param_vector(
    value: ArrayLike | None, n: int, default: float, what: str, scalar: bool = False
) -> FloatArray:
    """(n,) numbers, one per parameter (``default`` for None; ``scalar``: one number
    stands for all n, a joint's limits in the builder)."""
    if value is None:
        return np.full(n, default)
    many = f"a number or {n} numbers" if scalar else f"{n} numbers"
    a = float_array(value, what, many)
    if scalar and a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape != (n,) and scalar:
        raise InputError(
            f"{what}: expected {many} (one per parameter of the joint), found shape {a.shape}"
        )
    if a.shape != (n,):
        raise InputError(f"{what}: expected shape ({n},) (one per parameter), found {a.shape}")
    if np.isnan(a).any():
        raise InputError(
            f"{what}: expected numbers, found NaN at index {int(np.isnan(a).argmax())}"
        )
    return a.copy()


def _last_axis(value: ArrayLike, name: str, size: int, numbers: str, shape: str) -> FloatArray:
    """``value`` as float64 with ``size`` entries along its last axis; else InputError
    ``name: expected {numbers}, found ...`` (not numbers) or ``name: expected {shape}``."""
    a = float_array(value, name, numbers)
    if a.ndim == 0 or a.shape[-1] != size:
        raise InputError(f"{name}: expected {shape}, found {a.shape}")
    return a


def _rigid_offsets(offsets: ArrayLike, n: int) -> FloatArray:
    try:
        a = np.asarray(offsets, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("offsets: expected numbers of shape (J, 3) or (J, 4, 4)") from None
    if a.shape == (n, 3):
        out = np.tile(np.eye(4), (n, 1, 1))
        out[:, :3, 3] = a
        a = out
    elif a.shape != (n, 4, 4):
        raise InputError(f"offsets: expected shape ({n}, 3) or ({n}, 4, 4), found {a.shape}")
    bad = ~np.isfinite(a).all(axis=(1, 2))
    if bad.any():
        raise InputError(f"offsets[{int(bad.argmax())}]: expected finite numbers")
    r = a[:, :3, :3]
    gram_error = np.abs(np.swapaxes(r, -1, -2) @ r - np.eye(3)).max(axis=(1, 2), initial=0.0)
    row_error = np.abs(a[:, 3] - (0.0, 0.0, 0.0, 1.0)).max(axis=1, initial=0.0)
    bad = (gram_error > _RIGID_TOL) | (row_error > 1e-12) | (np.linalg.det(r) <= 0.0)
    if bad.any():
        j = int(bad.argmax())
        raise InputError(
            f"offsets[{j}]: expected a rigid transform (orthonormal rotation with "
            f"determinant +1, last row 0 0 0 1), found {a[j].tolist()}"
        )
    out = a.copy()
    out[:, 3] = (0.0, 0.0, 0.0, 1.0)
    return out


class Skeleton:
    """An articulated figure: joints in topological order, offsets, joint types, limits.

    Args:
        names: J unique joint names.
        parents: J parent indices, -1 for a root; ``parents[j] < j`` (topological order;
            :class:`~animkit.skeleton.SkeletonBuilder` sorts joints for you).
        offsets: (J, 3) rest translation of each joint in its parent's frame, or (J, 4, 4)
            rigid child_to_parent rest transforms.
        joints: J joint types (:mod:`animkit.skeleton.joints`).
        lower, upper: (P,) joint limits; default -inf / +inf.
        rest: (P,) rest pose; default zeros.
        param_names: (P,) unique parameter names; default ``f"{joint}.{channel}"`` with the
            joint type's channels ("tx", "rz", "r", ...): one rule for every source, see
            :mod:`animkit.skeleton.joints`.
        param_aliases: alias -> parameter name, other names that every API taking a
            parameter name accepts (a URDF joint's own name). Every parameter also answers
            to its rule name and to its former default name (``knee.angle``, ``Hips.z``)
            where these are not taken.
        up_axis: the axis that points up in the figure's own frame, ``"x"``, ``"y"``
            (default) or ``"z"``: loaders record their format's (URDF ``"z"``; BVH and
            glTF ``"y"``). :meth:`fk` keeps this frame; scenes, the renderer and glTF
            export turn it to +Y (:func:`animkit.skeleton.frames.up_to_y`).
        unit: the length unit of offsets and translations (``"m"`` for URDF and glTF), or
            None when the file does not say (BVH: its own unit).

    Parameters are laid out joint by joint in order; :meth:`param_slice` gives a joint's.
    A :class:`~animkit.skeleton.Mimic` joint owns no parameter and follows others by name.
    The skeleton is immutable: its arrays are read-only. :meth:`param_index` and
    :meth:`param_name` resolve a name or an alias; :attr:`param_aliases` lists aliases.

    Attributes:
        characteristic_length: the figure's size in its length unit, the longest path of
            rest offsets from a root to a joint (1 when every offset is zero); the solvers
            measure lengths against it, so that a figure behaves the same at any unit.
        length_params: (P,) True for the parameters that are lengths (translations),
            False for angles and exp-map components.

    Raises:
        InputError: on a bad shape, an out-of-order or unknown parent, a duplicate name, a
            non-rigid offset, lower > upper, a NaN limit or a non-finite rest value.
        UnknownNameError: on a Mimic master that is no parameter name (lists the known ones).
    """

    names: tuple[str, ...]
    parents: IntArray
    num_joints: int
    dof: int
    param_names: tuple[str, ...]
    param_aliases: Mapping[str, str]
    lower: FloatArray
    upper: FloatArray
    rest: FloatArray
    offsets: FloatArray
    joints: tuple[JointType, ...]
    param_joint: IntArray
    tables: KinematicTables
    up_axis: str
    unit: str | None
    characteristic_length: float
    length_params: NDArray[np.bool_]

    def __init__(
        self,
        names: Sequence[str],
        parents: Sequence[int] | ArrayLike,
        offsets: ArrayLike,
        joints: Sequence[JointType],
        *,
        lower: ArrayLike | None = None,
        upper: ArrayLike | None = None,
        rest: ArrayLike | None = None,
        param_names: Sequence[str] | None = None,
        param_aliases: Mapping[str, str] | None = None,
        up_axis: str = "y",
        unit: str | None = None,
    ) -> None:
        if up_axis not in ("x", "y", "z"):
            raise InputError(f"up_axis: expected 'x', 'y' or 'z', found {up_axis!r}")
        if unit is not None and (not isinstance(unit, str) or not unit):
            raise InputError(f"unit: expected a unit name such as 'm' or None, found {unit!r}")
        names_t = self._check_names(names)
        n = len(names_t)
        parents_a = self._check_parents(parents, names_t)
        joints_t = tuple(joints)
        if len(joints_t) != n:
            raise InputError(
                f"joints: expected {n} joint types (one per name), found {len(joints_t)}"
            )
        for j, jt in enumerate(joints_t):
            if not isinstance(jt, JointType):
                raise InputError(
                    f"joints[{j}] ({names_t[j]!r}): expected a joint type (Revolute, Prismatic, "
                    f"Universal, Ball, BallExp, Fixed, Free, BVHChannels, Mimic), found {jt!r}"
                )
        offsets_a = _rigid_offsets(offsets, n)

        starts = np.zeros(n + 1, dtype=np.int64)
        for j, jt in enumerate(joints_t):
            starts[j + 1] = starts[j] + jt.dof
        p_count = int(starts[-1])
        if param_names is None:
            pnames = tuple(
                f"{names_t[j]}.{s}" for j, jt in enumerate(joints_t) for s in jt.param_suffixes
            )
        else:
            if isinstance(param_names, str):
                raise InputError("param_names: expected a sequence of names, found a string")
            pnames = tuple(param_names)
            if len(pnames) != p_count:
                raise InputError(
                    f"param_names: expected {p_count} names (one per parameter), found "
                    f"{len(pnames)}"
                )
        first_seen = _check_unique(pnames, "param_names", "parameter")

        lower_a = _param_vector(lower, p_count, -math.inf, "lower")
        upper_a = _param_vector(upper, p_count, math.inf, "upper")
        bad = lower_a > upper_a
        if bad.any():
            i = int(bad.argmax())
            raise InputError(
                f"limits of parameter {pnames[i]!r}: expected lower <= upper, found lower "
                f"{lower_a[i]} > upper {upper_a[i]}"
            )
        rest_a = _param_vector(rest, p_count, 0.0, "rest")
        if not np.isfinite(rest_a).all():
            i = int((~np.isfinite(rest_a)).argmax())
            raise InputError(
                f"rest[{i}] ({pnames[i]!r}): expected a finite number, found {rest_a[i]}"
            )

        aliases = resolve_aliases(names_t, joints_t, pnames, param_aliases)
        lookup = {**first_seen, **aliases}
        parents_ro, offsets_ro, starts_ro = (
            _readonly(parents_a),
            _readonly(offsets_a),
            _readonly(starts),
        )
        tables = flatten_primitives(joints_t, starts_ro, parents_ro, offsets_ro, lookup, names_t)
        param_joint = np.repeat(np.arange(n, dtype=np.int64), np.diff(starts))
        # The figure's size: the longest path of rest offsets from a root to a joint.
        reach = np.zeros(n)
        with np.errstate(over="ignore"):  # offsets near the float limit: no finite size
            link = np.linalg.norm(offsets_a[:, :3, 3], axis=-1)
            for j in range(n):
                reach[j] = link[j] + (reach[parents_a[j]] if parents_a[j] >= 0 else 0.0)
        longest = float(reach.max(initial=0.0))
        length_params = np.zeros(p_count, dtype=bool)
        for j, jt in enumerate(joints_t):
            if not isinstance(jt, Mimic):
                for prim in jt.primitives:
                    if prim.kind == "translate":
                        length_params[int(starts[j]) + prim.param] = True
        init = object.__setattr__
        init(self, "names", names_t)
        init(self, "parents", parents_ro)
        init(self, "num_joints", n)
        init(self, "dof", p_count)
        init(self, "param_names", pnames)
        init(self, "lower", _readonly(lower_a))
        init(self, "upper", _readonly(upper_a))
        init(self, "rest", _readonly(rest_a))
        init(self, "offsets", offsets_ro)
        init(self, "joints", joints_t)
        init(self, "up_axis", up_axis)
        init(self, "unit", unit)
        init(self, "param_joint", _readonly(param_joint))
        init(self, "characteristic_length", longest if 0.0 < longest < math.inf else 1.0)
        init(self, "length_params", _readonly(length_params))
        init(self, "_starts", starts_ro)
        init(self, "_joint_lookup", {name: j for j, name in enumerate(names_t)})
        init(self, "_param_lookup", lookup)
        init(
            self,
            "param_aliases",
            MappingProxyType({a: pnames[i] for a, i in aliases.items()}),
        )
        init(self, "tables", tables)
        init(self, "_chains", {})
        init(self, "_chain_tables", {})

    # --- construction checks ---------------------------------------------------------------

    @staticmethod
    def _check_names(names: Sequence[str]) -> tuple[str, ...]:
        if isinstance(names, str):
            raise InputError("names: expected a sequence of joint names, found a string")
        names_t = tuple(names)
        _check_unique(names_t, "names", "joint")
        return names_t

    @staticmethod
    def _check_parents(parents: Sequence[int] | ArrayLike, names: tuple[str, ...]) -> IntArray:
        n = len(names)
        raw = np.asarray(parents)
        if raw.shape != (n,):
            raise InputError(f"parents: expected shape ({n},) (one per joint), found {raw.shape}")
        if (
            n
            and not np.issubdtype(raw.dtype, np.integer)
            and not (np.issubdtype(raw.dtype, np.floating) and np.all(raw == np.round(raw)))
        ):
            raise InputError(f"parents: expected integers, found {raw.tolist()}")
        a = raw.astype(np.int64)
        for j in range(n):
            par = int(a[j])
            if par < -1 or par >= n:
                raise InputError(
                    f"parents[{j}] of joint {names[j]!r}: expected -1 (a root) or the index of "
                    f"a joint in 0..{n - 1}, found {par}"
                )
            if par == j:
                raise InputError(f"parents[{j}]: joint {names[j]!r} is its own parent (a cycle)")
            if par > j:
                raise InputError(
                    f"parents[{j}]: joint {names[j]!r} has parent {par} ({names[par]!r}), which "
                    f"comes after it; joints must be in topological order (parents[j] < j), "
                    "which also rules out cycles (SkeletonBuilder sorts joints for you)"
                )
        return a

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"Skeleton is immutable: cannot set {name!r}")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"Skeleton is immutable: cannot delete {name!r}")

    def __repr__(self) -> str:
        return (
            f"Skeleton({self.num_joints} joints, {self.dof} parameters, roots {list(self.roots)})"
        )

    #: Inertial parameters (an :class:`animkit.dynamics.Bodies`), or None: see with_bodies.
    bodies: Any = None

    def with_bodies(self, bodies: Any) -> Skeleton:
        """This figure carrying ``bodies`` (an :class:`animkit.dynamics.Bodies`: mass, centre
        of mass and inertia per joint) for the dynamics; everything else is shared.

        Raises:
            UnknownNameError: for a body on a joint this skeleton does not have.
        """
        bodies.arrays(self.names)  # refuses unknown joint names here, at the edge
        out = object.__new__(type(self))
        out.__dict__.update(self.__dict__)
        object.__setattr__(out, "bodies", bodies)
        return out

    # --- names and layout ------------------------------------------------------------------

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Alias of :attr:`names`."""
        return self.names

    @property
    def roots(self) -> tuple[int, ...]:
        """Indices of the joints that have no parent."""
        return tuple(int(j) for j in np.flatnonzero(self.parents < 0))

    def joint_index(self, joint: str | int) -> int:
        """Index of a joint given by name (or index, checked).

        Raises:
            UnknownNameError: for an unknown name; the message lists the known names.
            InputError: for an index out of range.
        """
        if isinstance(joint, str):
            index = self._joint_lookup.get(joint)  # type: ignore[attr-defined]
            if index is None:
                unknown_name("joint", joint, self.names)
            return int(index)
        if isinstance(joint, int | np.integer) and not isinstance(joint, bool):
            if -self.num_joints <= joint < self.num_joints:
                return int(joint) % self.num_joints
            raise InputError(
                f"joint index: expected 0..{self.num_joints - 1} (or a name), found {joint}"
            )
        raise InputError(f"joint: expected a joint name or index, found {joint!r}")

    def param_index(self, name: str) -> int:
        """Index of a parameter by name or alias (:attr:`param_aliases`);
        UnknownNameError (with the closest name, listing the names) if unknown."""
        index = self._param_lookup.get(name) if isinstance(name, str) else None  # type: ignore[attr-defined]
        if index is None:
            unknown_name("parameter", name, self.param_names, tuple(self.param_aliases))
        return int(index)

    def param_name(self, name: str) -> str:
        """The parameter name that ``name`` (a name or an alias) stands for; UnknownNameError
        as :meth:`param_index`."""
        return self.param_names[self.param_index(name)]

    def has_param(self, name: object) -> bool:
        """Whether ``name`` is a parameter name or alias."""
        return isinstance(name, str) and name in self._param_lookup  # type: ignore[attr-defined]

    def param_slice(self, joint: str | int) -> slice:
        """The slice of ``p`` that holds a joint's own parameters (empty for Fixed, Mimic)."""
        j = self.joint_index(joint)
        starts = self._starts  # type: ignore[attr-defined]
        return slice(int(starts[j]), int(starts[j + 1]))

    def ancestors(self, joint: str | int) -> tuple[int, ...]:
        """The chain of joint indices from the root down to ``joint`` (inclusive)."""
        return tuple(int(j) for j in self._chain(self.joint_index(joint)))

    def _chain(self, j: int) -> IntArray:
        chains: dict[int, IntArray] = self._chains  # type: ignore[attr-defined]
        chain = chains.get(j)
        if chain is None:
            out = []
            k = j
            while k >= 0:
                out.append(k)
                k = int(self.parents[k])
            chain = _readonly(np.array(out[::-1], dtype=np.int64))
            chains[j] = chain
        return chain

    def chains(self, joints: Sequence[str | int]) -> ChainTables:
        """The read-only sub-tables of the chains from the roots to ``joints`` (names or
        indices), gathered from :attr:`tables` once and kept (the skeleton is immutable):
        what a solver on those joints walks. See :class:`~animkit.skeleton.tables.ChainTables`."""
        key = tuple(sorted({self.joint_index(j) for j in joints}))
        cache: dict[tuple[int, ...], ChainTables] = self._chain_tables  # type: ignore[attr-defined]
        hit = cache.get(key)
        if hit is None:
            if len(cache) >= 256:
                cache.clear()
            hit = chain_tables(self.tables, key, [self._chain(j) for j in key], self.dof)
            cache[key] = hit
        return hit

    def clamp_to_limits(self, p: ArrayLike) -> FloatArray:
        """``p`` (..., P) clipped into [lower, upper]."""
        return np.clip(self._poses(p)[0], self.lower, self.upper).reshape(np.shape(p))

    # --- kinematics ------------------------------------------------------------------------

    def _poses(self, p: ArrayLike) -> tuple[FloatArray, tuple[int, ...]]:
        """p as a writable C-contiguous (N, P) float64 array, and the batch shape."""
        n = self.dof
        a = _last_axis(
            p, "p", n, f"numbers of shape (..., {n})", f"shape (..., {n}) (one value per parameter)"
        )
        batch = a.shape[:-1]
        flat = np.ascontiguousarray(a.reshape(math.prod(batch), self.dof))
        if not flat.flags.writeable:  # one compiled kernel signature: writable arrays
            flat = flat.copy()
        return flat, batch

    def fk(self, p: ArrayLike) -> FloatArray:
        """Forward kinematics: joint_to_world of every joint.

        Args:
            p: pose(s), shape (..., P), radians and the length unit.

        Returns:
            (..., J, 4, 4) joint_to_world transforms.
        """
        return self._fk(p, False)

    def _fk(self, p: ArrayLike, local: bool) -> FloatArray:
        flat, batch = self._poses(p)
        if use_compiled(_FK_KERNEL, flat.shape[0] * self.tables.num_primitives):
            out = np.empty((flat.shape[0], self.num_joints, 4, 4))
            first_call(_FK_KERNEL, flat, local, out, *self.tables)
        else:
            out = _small.fk(self.tables, flat, local)
        return out.reshape(*batch, self.num_joints, 4, 4)

    def _chain_eval(
        self, p: ArrayLike, joint: str | int, point: ArrayLike, want_jacobian: bool
    ) -> tuple[FloatArray, FloatArray, FloatArray, tuple[int, ...]]:
        j = self.joint_index(joint)
        flat, batch = self._poses(p)
        pt = _last_axis(
            point, "point", 3, "3 numbers (or shape (..., 3))", "shape (3,) or (..., 3)"
        )
        if pt.ndim == 1:  # one point for every pose: the common case, kept cheap
            shape = batch
            n = flat.shape[0]
            pts = np.empty((n, 3))
            pts[...] = pt
        else:
            try:
                shape = np.broadcast_shapes(batch, pt.shape[:-1])
            except ValueError:
                raise InputError(
                    f"point: batch shape {pt.shape[:-1]} does not broadcast with the poses' "
                    f"batch shape {batch}"
                ) from None
            if shape != batch:
                flat = np.ascontiguousarray(
                    np.broadcast_to(flat.reshape(*batch, self.dof), (*shape, self.dof)).reshape(
                        math.prod(shape), self.dof
                    )
                )
            n = flat.shape[0]
            pts = np.array(np.broadcast_to(pt, (*shape, 3)).reshape(n, 3), order="C")
        chain = self._chain(j)
        if not use_compiled(_CHAIN_KERNEL, n * self.tables.num_primitives):
            return (*_small.chain_eval(self.tables, flat, chain, pts, want_jacobian), shape)
        out_t = np.empty((n, 4, 4))
        out_x = np.empty((n, 3))
        out_j = np.zeros((n if want_jacobian else 0, 6, self.dof))
        first_call(
            _CHAIN_KERNEL, flat, chain, pts, out_t, out_x, out_j, want_jacobian, *self.tables
        )  # fmt: skip
        return out_t, out_x, out_j, shape

    def joint_to_world(self, p: ArrayLike, joint: str | int) -> FloatArray:
        """joint_to_world of one joint, (..., 4, 4), computed along its chain only."""
        out_t, _, _, shape = self._chain_eval(p, joint, (0.0, 0.0, 0.0), False)
        return out_t.reshape(*shape, 4, 4)

    def points(
        self, p: ArrayLike, joint: str | int, point: ArrayLike = (0.0, 0.0, 0.0)
    ) -> FloatArray:
        """World position of a point given in a joint's frame.

        Args:
            p: pose(s), shape (..., P).
            joint: joint name or index.
            point: (3,) or (..., 3) in the joint's frame (length unit); broadcasts with p.

        Returns:
            (..., 3) world positions.
        """
        _, out_x, _, shape = self._chain_eval(p, joint, point, False)
        return out_x.reshape(*shape, 3)

    def jacobian(
        self, p: ArrayLike, joint: str | int, point: ArrayLike = (0.0, 0.0, 0.0)
    ) -> FloatArray:
        """Analytic Jacobian of a point attached to a joint, in the world frame.

        Rows 0-2: d(world position of ``point``)/dp; rows 3-5: the world angular velocity of
        the joint's frame per unit dp (Pinocchio's LOCAL_WORLD_ALIGNED frame Jacobian at that
        point). Columns of parameters that do not move the joint are zero; a Mimic joint's
        motion goes to its master's column, times the multiplier.

        Args:
            p: pose(s), shape (..., P).
            joint: joint name or index.
            point: (3,) or (..., 3) in the joint's frame; broadcasts with p.

        Returns:
            (..., 6, P).
        """
        _, _, out_j, shape = self._chain_eval(p, joint, point, True)
        return out_j.reshape(*shape, 6, self.dof)

    def points_and_jacobian(
        self, p: ArrayLike, joint: str | int, point: ArrayLike = (0.0, 0.0, 0.0)
    ) -> tuple[FloatArray, FloatArray]:
        """:meth:`points` and :meth:`jacobian` in one pass: ((..., 3), (..., 6, P))."""
        _, out_x, out_j, shape = self._chain_eval(p, joint, point, True)
        return out_x.reshape(*shape, 3), out_j.reshape(*shape, 6, self.dof)

    def local_transforms(self, p: ArrayLike) -> FloatArray:
        """child_to_parent of every joint at pose(s) p (..., P): (..., J, 4, 4)."""
        return self._fk(p, True)
