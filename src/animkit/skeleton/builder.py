"""Writing a skeleton in code: :class:`SkeletonBuilder`.

    sk = (
        SkeletonBuilder()
        .add("Hips", Free(), offset=(0, 0.9, 0))
        .add("LeftUpLeg", Ball("ZXY"), parent="Hips", offset=(0.1, 0, 0))
        .add("LeftLeg", Revolute((1, 0, 0)), parent="LeftUpLeg", offset=(0, -0.45, 0),
             lower=0.0, upper=2.6)
        .build()
    )

Joints may be added in any order; :meth:`SkeletonBuilder.build` sorts them so that every
parent comes before its children (keeping the order of addition otherwise) and refuses
unknown parents and cycles.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import InputError, UnknownNameError
from animkit.skeleton.joints import Fixed, JointType
from animkit.skeleton.naming import list_names
from animkit.skeleton.skeleton import Skeleton, _param_vector, _rigid_offsets

__all__ = ["SkeletonBuilder", "UniqueNames", "unique_names"]


class UniqueNames:
    """Blender's way to make names unique: ``name``, then ``name.001``, ``name.002`` ...

    ``take(name)`` returns ``name`` when it is free, else the first free ``name.NNN``, and
    marks the result taken. The next suffix to try is remembered per name, so that taking n
    names costs O(n) in all (each taken name is skipped at most once), however many repeat.
    """

    def __init__(self, taken: Iterable[str] = ()) -> None:
        self._taken: set[str] = set(taken)
        self._next: dict[str, int] = {}

    def __contains__(self, name: object) -> bool:
        return name in self._taken

    def take(self, name: str) -> str:
        """``name`` or its first free ``name.NNN`` (3 digits at least), now taken."""
        candidate = name
        if candidate in self._taken:
            n = self._next.get(name, 1)
            candidate = f"{name}.{n:03d}"
            while candidate in self._taken:
                n += 1
                candidate = f"{name}.{n:03d}"
            self._next[name] = n + 1
        self._taken.add(candidate)
        return candidate


def unique_names(names: Iterable[str]) -> list[str]:
    """``names`` with repeats renamed as Blender does (see :class:`UniqueNames`), O(n)."""
    taken = UniqueNames()
    return [taken.take(name) for name in names]


@dataclass(frozen=True)
class _Entry:
    name: str
    joint: JointType
    parent: str | None
    offset: NDArray[np.float64]  # (4, 4)
    lower: NDArray[np.float64]  # (dof,)
    upper: NDArray[np.float64]
    rest: NDArray[np.float64]
    param_names: tuple[str, ...] | None


class SkeletonBuilder:
    """Collects joints one by one, then :meth:`build` makes an immutable :class:`Skeleton`."""

    def __init__(self) -> None:
        self._entries: list[_Entry] = []
        self._names: dict[str, int] = {}

    def add(
        self,
        name: str,
        joint: JointType | None = None,
        *,
        parent: str | None = None,
        offset: ArrayLike | None = None,
        lower: ArrayLike | None = None,
        upper: ArrayLike | None = None,
        rest: ArrayLike | None = None,
        param_names: Sequence[str] | None = None,
    ) -> SkeletonBuilder:
        """Add a joint; returns the builder, so calls chain.

        Args:
            name: unique joint name.
            joint: joint type; default :class:`Fixed`.
            parent: name of the parent joint (added before or after); None for a root.
            offset: rest child_to_parent: a translation (3,) or a rigid (4, 4) transform;
                default identity.
            lower, upper, rest: a number for every parameter of the joint or one per
                parameter (dof,); default -inf, +inf, 0.
            param_names: the joint's parameter names (dof,); default ``f"{name}.{suffix}"``.
        """
        if not isinstance(name, str) or not name:
            raise InputError(f"joint name: expected a non-empty string, found {name!r}")
        where = f"joint {name!r}"
        if name in self._names:
            raise InputError(f"{where}: duplicate joint name (added as joint {self._names[name]})")
        jt = Fixed() if joint is None else joint
        if not isinstance(jt, JointType):
            raise InputError(f"{where}: expected a joint type, found {jt!r}")
        if parent is not None and not isinstance(parent, str):
            raise InputError(f"{where}: parent: expected a joint name or None, found {parent!r}")
        off = np.zeros(3) if offset is None else offset
        try:
            off_a = np.asarray(off, dtype=np.float64)
        except (TypeError, ValueError):
            raise InputError(f"{where}: offset: expected 3 numbers or a 4x4 matrix") from None
        if off_a.shape not in ((3,), (4, 4)):
            raise InputError(f"{where}: offset: expected shape (3,) or (4, 4), found {off_a.shape}")
        try:
            off44 = _rigid_offsets(off_a[None], 1)[0]
        except InputError as e:
            raise InputError(f"{where}: {str(e).replace('offsets[0]: ', 'offset: ')}") from None
        dof = jt.dof
        names: tuple[str, ...] | None = None
        if param_names is not None:
            if isinstance(param_names, str):
                param_names = (param_names,)
            names = tuple(param_names)
            if len(names) != dof:
                raise InputError(
                    f"{where}: param_names: expected {dof} names, found {len(names)}: {names!r}"
                )
        entry = _Entry(
            name,
            jt,
            parent,
            off44,
            _param_vector(lower, dof, -np.inf, f"{where}: lower", scalar=True),
            _param_vector(upper, dof, np.inf, f"{where}: upper", scalar=True),
            _param_vector(rest, dof, 0.0, f"{where}: rest", scalar=True),
            names,
        )
        self._names[name] = len(self._entries)
        self._entries.append(entry)
        return self

    def build(self) -> Skeleton:
        """The skeleton, joints sorted parents-first (order of addition otherwise).

        Raises:
            UnknownNameError: a parent that names no joint (the message lists the names).
            InputError: a cycle among parents (the message names its joints), or any check
                of :class:`Skeleton` (limits, names).
        """
        entries = self._entries
        known = list(self._names)
        for e in entries:
            if e.parent is not None and e.parent not in self._names:
                raise UnknownNameError(
                    f"joint {e.name!r}: unknown parent {e.parent!r}; known: {list_names(known)}"
                )
        order: list[int] = []
        state = [0] * len(entries)  # 0 new, 1 on the path, 2 placed
        for start in range(len(entries)):
            path: list[int] = []
            i: int | None = start
            while i is not None and state[i] == 0:  # walk up to a placed joint or a root
                state[i] = 1
                path.append(i)
                parent = entries[i].parent
                i = None if parent is None else self._names[parent]
            if i is not None and state[i] == 1:
                loop = path[path.index(i) :]
                names = " -> ".join(entries[k].name for k in [*loop, i])
                raise InputError(f"cycle among joint parents: {names}")
            for k in reversed(path):
                state[k] = 2
                order.append(k)
        index = {entries[k].name: n for n, k in enumerate(order)}
        sorted_entries = [entries[k] for k in order]
        param_names = None
        if any(e.param_names is not None for e in sorted_entries):
            param_names = [
                name
                for e in sorted_entries
                for name in (
                    e.param_names
                    if e.param_names is not None
                    else tuple(f"{e.name}.{s}" for s in e.joint.param_suffixes)
                )
            ]

        def cat(field: str) -> NDArray[np.float64]:
            parts = [getattr(e, field) for e in sorted_entries]
            return np.concatenate(parts) if parts else np.zeros(0)

        return Skeleton(
            [e.name for e in sorted_entries],
            [-1 if e.parent is None else index[e.parent] for e in sorted_entries],
            np.stack([e.offset for e in sorted_entries]) if sorted_entries else np.zeros((0, 4, 4)),
            [e.joint for e in sorted_entries],
            lower=cat("lower"),
            upper=cat("upper"),
            rest=cat("rest"),
            param_names=param_names,
        )
