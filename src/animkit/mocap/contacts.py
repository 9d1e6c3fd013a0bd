"""Foot contacts, from height and speed, and foot skate, the standard measure of sliding."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from animkit.errors import InputError
from animkit.mocap._figure import figure_of
from animkit.mocap._names import find_roles, missing_chain
from animkit.skeleton import Motion, Skeleton

__all__ = ["contact_runs", "foot_contacts", "foot_joints", "foot_skate"]

#: A joint is planted within this height of its lowest (5th percentile) height ...
HEIGHT = 0.08
#: ... and slower than this, both in leg lengths (per second).
SPEED = 0.15
#: Shorter contacts (or gaps between contacts) than this are dropped (filled), seconds.
MIN_RUN = 0.05
#: A contact keeps its joint within this distance of its mean place, in leg lengths (about
#: 2 cm on a human): a run along which it wanders farther is a slide (a dragged or turning
#: foot), not a plant, and is dropped whole.
RADIUS = 0.02


def _roles(sk: Skeleton) -> dict[str, int]:
    found = find_roles(sk)
    gap = missing_chain(found, ("spine", "left leg", "right leg"))
    if gap:
        raise InputError(
            f"foot contacts: the skeleton has no {gap[0]} chain (no joint for {', '.join(gap[1])})"
        )
    return {r: sk.joint_index(n) for r, n in found.items()}


def foot_joints(sk: Skeleton) -> list[str]:
    """The default contact joints: the ankles and, where the figure has them, the toes."""
    roles = find_roles(sk)
    return [roles[r] for r in ("left_ankle", "left_toe", "right_ankle", "right_toe") if r in roles]


def contact_runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """(start, stop) frame ranges of the True runs of a (F,) mask, stop exclusive."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    edges = np.flatnonzero(np.diff(m.astype(np.int8)))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def _clean(mask: NDArray[np.bool_], shortest: int) -> NDArray[np.bool_]:
    out = mask.copy()
    for a, b in contact_runs(~out):  # fill short gaps inside contacts
        if a > 0 and b < len(out) and b - a < shortest:
            out[a:b] = True
    for a, b in contact_runs(out):
        if b - a < shortest:
            out[a:b] = False
    return out


def _joints(motion: Motion, joints: Sequence[str] | None) -> list[int]:
    sk = motion.skeleton
    names = foot_joints(sk) if joints is None else list(joints)
    if isinstance(joints, str):
        raise InputError("joints: expected a list of joint names, found a string")
    return [sk.joint_index(n) for n in names]


def foot_contacts(
    motion: Motion,
    joints: Sequence[str] | None = None,
    *,
    height: float = HEIGHT,
    speed: float = SPEED,
    radius: float = RADIUS,
) -> NDArray[np.bool_]:
    """Which joints are planted at which frames: (F, C) bool, one column per joint.

    A joint is planted where it is within ``height`` leg lengths of its own lowest height
    (the 5th percentile over the clip) and moves slower than ``speed`` leg lengths per
    second; gaps shorter than 0.05 s are filled and shorter runs dropped; a run along which
    the joint strays farther than ``radius`` leg lengths from its mean place is dropped (a
    slide, not a plant). Heights are along the figure's up axis (see :mod:`animkit.mocap`),
    so any unit and up axis works.

    Args:
        motion: the clip.
        joints: C joint names; default the ankles and toes (:func:`foot_joints`).
        height, speed, radius: thresholds, in leg lengths (per second).
    """
    if not isinstance(motion, Motion):
        raise InputError(f"motion: expected a Motion, found {type(motion).__name__}")
    idx = _joints(motion, joints)
    fig = figure_of(motion.skeleton, _roles(motion.skeleton), motion.params)
    x = motion.positions()[:, idx]  # (F, C, 3)
    h = x @ fig.up
    low = np.percentile(h, 5, axis=0)
    near = h - low < height * fig.leg
    v = np.gradient(x, axis=0) / motion.frame_time if len(x) > 1 else np.zeros_like(x)
    slow = np.linalg.norm(v, axis=-1) < speed * fig.leg
    planted = near & slow
    shortest = max(2, round(MIN_RUN / motion.frame_time))
    out = np.stack([_clean(planted[:, c], shortest) for c in range(len(idx))], axis=1)
    for c in range(len(idx)):  # a run that wanders off its place is a slide
        for a, b in contact_runs(out[:, c]):
            off = np.linalg.norm(x[a:b, c] - x[a:b, c].mean(axis=0), axis=-1)
            if off.max() > radius * fig.leg:
                out[a:b, c] = False
    return out


def foot_skate(
    motion: Motion,
    contacts: NDArray[np.bool_],
    joints: Sequence[str] | None = None,
    *,
    metres_per_unit: float | None = None,
) -> NDArray[np.float64]:
    """Foot skate: how far each contact joint slides while planted, mm per frame, (C,).

    The mean horizontal displacement (across the up axis) between consecutive frames that
    are both in contact, in millimetres: the figure's length unit times its metres per unit
    (``sk.unit`` or the unit its size implies; see :mod:`animkit.mocap`). A joint never in
    contact for two frames running gets 0.

    Args:
        motion: the clip.
        contacts: (F, C) bool, as :func:`foot_contacts` gives.
        joints: the C joints; default :func:`foot_joints`.
        metres_per_unit: overrides the unit.
    """
    idx = _joints(motion, joints)
    c = np.asarray(contacts, dtype=bool)
    if c.shape != (motion.num_frames, len(idx)):
        raise InputError(
            f"contacts: expected shape ({motion.num_frames}, {len(idx)}) (frames, joints), "
            f"found {c.shape}"
        )
    fig = figure_of(motion.skeleton, _roles(motion.skeleton), motion.params)
    scale = fig.metres if metres_per_unit is None else float(metres_per_unit)
    x = motion.positions()[:, idx]
    d = np.diff(x, axis=0)
    d -= (d @ fig.up)[..., None] * fig.up
    step = np.linalg.norm(d, axis=-1)  # (F - 1, C)
    both = c[1:] & c[:-1]
    total = np.where(both, step, 0.0).sum(axis=0)
    count = both.sum(axis=0)
    out: NDArray[np.float64] = np.where(count > 0, total / np.maximum(count, 1), 0.0)
    return out * scale * 1000.0
