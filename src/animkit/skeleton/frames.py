"""A figure's frame at the edges: its up axis, its length unit, and changing either.

Files disagree on which way is up (URDF: +Z; BVH, glTF and animkit's scenes and renderer:
+Y) and on the unit of length (URDF and glTF: metres; BVH: whatever the capture used,
often centimetres). A :class:`~animkit.skeleton.Skeleton` records both
(``sk.up_axis``, ``sk.unit``) and keeps its own frame for :meth:`~Skeleton.fk`; where
frames meet, :func:`up_to_y` gives the one rotation that stands it up in a Y-up world.

    sk = ak.io.load_urdf("panda.urdf")          # sk.up_axis == "z", sk.unit == "m"
    world = up_to_y(sk.up_axis) @ sk.fk(p)      # (..., J, 4, 4), +Y up
    cm = scaled(sk, 100.0, unit="cm")           # the same figure in centimetres
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from animkit.errors import InputError
from animkit.skeleton.skeleton import Skeleton
from animkit.typing import FloatArray

__all__ = [
    "UP_AXES",
    "scaled",
    "stand_up",
    "translation_params",
    "up_to_y",
    "with_frame",
]


#: The up axes a figure may record.
UP_AXES = ("x", "y", "z")


def up_to_y(up_axis: str) -> FloatArray:
    """The rigid transform (4, 4) that turns a frame whose up is ``up_axis`` into a Y-up
    frame, right-handed, keeping +X forward where it can: Z-up ``(x, y, z) -> (x, z, -y)``
    (a -90 degree turn about X, as Blender's glTF exporter does), X-up
    ``(x, y, z) -> (-y, x, z)`` (+90 degrees about Z), Y-up the identity."""
    out = np.eye(4)
    if up_axis == "z":
        out[:3, :3] = [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]
    elif up_axis == "x":
        out[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    elif up_axis != "y":
        raise InputError(f"up_axis: expected one of {', '.join(UP_AXES)}, found {up_axis!r}")
    return out


def translation_params(sk: Skeleton) -> NDArray[np.bool_]:
    """(P,) which parameters of ``sk`` are lengths (prismatic and positional channels),
    not angles."""
    mask = np.zeros(sk.dof, dtype=bool)
    for j, jt in enumerate(sk.joints):
        sl = sk.param_slice(j)
        if sl.stop <= sl.start:
            continue
        for prim in jt.primitives:
            if prim.kind == "translate":
                mask[sl.start + prim.param] = True
    return mask


def _rebuild(
    sk: Skeleton,
    offsets: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    rest: FloatArray,
    up_axis: str,
    unit: str | None,
) -> Skeleton:
    return Skeleton(
        sk.names,
        sk.parents,
        offsets,
        sk.joints,
        lower=lower,
        upper=upper,
        rest=rest,
        param_names=sk.param_names,
        param_aliases=sk.param_aliases,
        up_axis=up_axis,
        unit=unit,
    )


def with_frame(sk: Skeleton, up_axis: str | None = None, unit: str | None = None) -> Skeleton:
    """``sk`` recording another up axis and/or unit name (nothing else changes; None keeps
    the skeleton's own). For files whose authors chose another convention than their
    format's (a Y-up URDF)."""
    axis = sk.up_axis if up_axis is None else up_axis
    name = sk.unit if unit is None else unit
    if axis == sk.up_axis and name == sk.unit:
        return sk
    return _rebuild(
        sk, np.asarray(sk.offsets), sk.lower.copy(), sk.upper.copy(), sk.rest.copy(), axis, name
    )


def scaled(sk: Skeleton, factor: float, unit: str | None = None) -> Skeleton:
    """``sk`` with every length multiplied by ``factor`` (> 0): offsets, and the rest pose
    and limits of its translation parameters (:func:`translation_params`). ``unit`` names
    the new unit (default: None unless ``factor`` is 1)."""
    f = float(factor)
    if not (np.isfinite(f) and f > 0.0):
        raise InputError(f"scale: expected a positive number, found {factor!r}")
    if f == 1.0:
        return with_frame(sk, unit=unit)
    offsets = np.array(sk.offsets, dtype=np.float64)
    offsets[..., :3, 3] *= f
    lengths = translation_params(sk)
    lower, upper, rest = sk.lower.copy(), sk.upper.copy(), sk.rest.copy()
    for a in (lower, upper, rest):
        a[lengths] *= f
    return _rebuild(sk, offsets, lower, upper, rest, sk.up_axis, unit)


def stand_up(sk: Skeleton) -> Skeleton:
    """``sk`` in a Y-up frame: its roots' rest transforms premultiplied by
    :func:`up_to_y` (``stand_up(sk).fk(p) == up_to_y(sk.up_axis) @ sk.fk(p)``, the same
    parameters), recording ``up_axis="y"``. For drawing a Z-up figure where +Y is up."""
    if sk.up_axis == "y":
        return sk
    turn = up_to_y(sk.up_axis)
    offsets = np.array(sk.offsets, dtype=np.float64)
    roots = np.flatnonzero(np.asarray(sk.parents) < 0)
    offsets[roots] = turn @ offsets[roots]
    return _rebuild(sk, offsets, sk.lower.copy(), sk.upper.copy(), sk.rest.copy(), "y", sk.unit)
