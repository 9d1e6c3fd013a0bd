"""Checks and preparation of an IK call: constraints, locked parameters, start poses, targets.

Everything a solver is given is checked here once, with errors that name the argument:
constraints (kinds, joints, fixed targets), locked joints, start poses (finite, of sane
magnitude) and targets (of sane magnitude: positions within ``MAX_LENGTHS`` characteristic
lengths of the origin, so that no residual overflows).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from animkit.errors import InputError, UnknownNameError
from animkit.ik.constraints import Constraint
from animkit.skeleton import Skeleton
from animkit.skeleton.tables import ChainTables
from animkit.typing import BoolArray, FloatArray, IntArray

__all__ = [
    "MAX_LENGTHS",
    "as_constraints",
    "check_joints",
    "check_reach",
    "locked_mask",
    "prepare",
    "start_bound",
]


MAX_LENGTHS = 1e15  # largest |target position| and |p0| in characteristic lengths (radians)
_MAX_ABSOLUTE = 1e150  # and in absolute value (their squares stay finite)


def as_constraints(constraints: Constraint | Sequence[Constraint]) -> tuple[Constraint, ...]:
    """The constraints as a tuple, checked (at least one, fixed targets)."""
    items = (constraints,) if isinstance(constraints, Constraint) else tuple(constraints)
    if not items:
        raise InputError("constraints: expected at least one constraint, found none")
    for i, c in enumerate(items):
        if not isinstance(c, Constraint):
            raise InputError(
                f"constraints[{i}]: expected a Position, Orientation or Pose, found {c!r}"
            )
        if c.time_varying:
            raise InputError(
                f"constraints[{i}] {c!r}: the target varies in time; sample it with .at(t) "
                "or use animkit.ik.solve_motion"
            )
    return items


def check_joints(sk: Skeleton, constraints: Sequence[Constraint]) -> list[int]:
    """The constrained joints' indices."""
    joints = []
    for i, c in enumerate(constraints):
        try:
            joints.append(sk.joint_index(c.joint))
        except UnknownNameError as exc:
            raise UnknownNameError(f"constraints[{i}]: {exc}") from None
        except InputError as exc:
            raise InputError(f"constraints[{i}]: {exc}") from None
    return joints


def check_reach(
    sk: Skeleton,
    constraints: Sequence[Constraint],
    joints: Sequence[int],
    free: IntArray,
    chains: ChainTables,
) -> None:
    """Refuse a position constraint that no free parameter can move: its chain (rest
    offsets and point) has zero length and no free translation."""
    rows = np.searchsorted(chains.joints, joints)
    for i, (c, r) in enumerate(zip(constraints, rows, strict=True)):
        if not c.has_position or chains.reach[r] > 0.0 or np.abs(c.point).max() > 0.0:
            continue
        slots = chains.slot_of[sk.param_joint[free]]
        on = np.where(slots >= 0, chains.on_chain[r, np.maximum(slots, 0)], 0) > 0
        if not (on & sk.length_params[free]).any():
            raise InputError(
                f"constraints[{i}] {c!r}: no free parameter moves the point (the chain from "
                "the root has zero length and no translation)"
            )


def locked_mask(sk: Skeleton, locked: Sequence[str | int] | ArrayLike | None) -> BoolArray:
    """(P,) True for the locked parameters."""
    mask = np.zeros(sk.dof, dtype=bool)
    if locked is None:
        return mask
    if isinstance(locked, np.ndarray) and locked.dtype == bool:
        if locked.shape != (sk.dof,):
            raise InputError(f"locked: expected a mask of shape ({sk.dof},), found {locked.shape}")
        return locked.copy()
    items = [locked] if isinstance(locked, str | int) else list(locked)  # type: ignore[arg-type]
    for k, item in enumerate(items):
        if isinstance(item, str):
            if sk.has_param(item):  # a parameter name or alias
                mask[sk.param_index(item)] = True
            elif item in sk.names:
                mask[sk.param_slice(item)] = True
            else:
                known = [*sk.param_names, *sk.names, *sk.param_aliases]
                close = difflib.get_close_matches(item, known, n=1, cutoff=0.6)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise UnknownNameError(
                    f"locked[{k}]: unknown joint or parameter {item!r}{hint}; parameters: "
                    f"{', '.join(sk.param_names[:40])}{' ...' if sk.dof > 40 else ''}"
                )
        elif isinstance(item, int | np.integer) and not isinstance(item, bool):
            if not 0 <= int(item) < sk.dof:
                raise InputError(
                    f"locked[{k}]: expected a parameter index 0..{sk.dof - 1}, found {item}"
                )
            mask[int(item)] = True
        else:
            raise InputError(
                f"locked[{k}]: expected a joint or parameter name or index, found {item!r}"
            )
    return mask


def start_bound(sk: Skeleton, length: float) -> FloatArray:
    """(P,) the largest |p0| accepted per parameter."""
    unit = np.where(sk.length_params, length, 1.0)
    return np.asarray(np.minimum(MAX_LENGTHS * unit, _MAX_ABSOLUTE), dtype=np.float64)


def _start(sk: Skeleton, p0: Any, bound: FloatArray) -> FloatArray:
    if p0 is None:
        return np.clip(sk.rest, sk.lower, sk.upper)
    try:
        start = np.asarray(p0, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"p0: expected numbers of shape (..., {sk.dof}), found {p0!r}") from None
    if start.ndim == 0 or start.shape[-1] != sk.dof:
        raise InputError(
            f"p0: expected shape (..., {sk.dof}) (one value per parameter), found {start.shape}"
        )
    if np.abs(start).max(initial=0.0) <= bound.min(initial=np.inf):
        return np.minimum(np.maximum(start, sk.lower), sk.upper)
    bad = ~(np.abs(start) <= bound)
    if bad.any():
        index = np.argwhere(bad)[0].tolist()
        raise InputError(
            f"p0: expected finite numbers of sane magnitude (|p| <= {MAX_LENGTHS:g} radians or "
            f"characteristic lengths), found {start[tuple(index)]} at index {index}"
        )
    return np.minimum(np.maximum(start, sk.lower), sk.upper)


def _check_targets(cons: Sequence[Constraint], length: float) -> None:
    bound = min(MAX_LENGTHS * length, _MAX_ABSOLUTE)
    for i, c in enumerate(cons):
        if not c.has_position:
            continue
        far = np.abs(c.packed[..., :3]).max(initial=0.0)
        if not far <= bound:
            raise InputError(
                f"constraints[{i}] {c!r}: expected target positions of sane magnitude "
                f"(within {bound:g}, {MAX_LENGTHS:g} characteristic lengths of {length:g}), "
                f"found {far:g}"
            )


def prepare(
    sk: Skeleton, cons: Sequence[Constraint], p0: Any, length: float, bound: FloatArray
) -> tuple[tuple[int, ...], list[FloatArray], FloatArray]:
    """(batch shape B, packed targets per constraint (N, T), start poses (N, P)): p0 and the
    targets broadcast together, checked (``bound``: :func:`start_bound`)."""
    start = _start(sk, p0, bound)
    _check_targets(cons, length)
    shapes = [start.shape[:-1]] + [c.batch_shape for c in cons]
    shape = shapes[0] if all(s == shapes[0] for s in shapes) else None
    if shape is None:
        try:
            shape = np.broadcast_shapes(*shapes)
        except ValueError:
            listed = ", ".join(f"constraints[{i}]: {c.batch_shape}" for i, c in enumerate(cons))
            raise InputError(
                f"batch shapes do not broadcast: p0: {start.shape[:-1]}, {listed}"
            ) from None
    n = math.prod(shape)
    if start.shape[:-1] == shape:
        base = np.array(start.reshape(n, sk.dof), dtype=np.float64, order="C")
    else:
        base = np.ascontiguousarray(np.broadcast_to(start, (*shape, sk.dof)).reshape(n, sk.dof))
    targets = [
        c.packed.reshape(n, c.packed_size)
        if c.batch_shape == shape
        else np.broadcast_to(c.packed, (*shape, c.packed_size)).reshape(n, c.packed_size)
        for c in cons
    ]
    return shape, targets, base
