"""BVH (Biovision Hierarchy) motion capture: :func:`load_bvh` and :func:`save_bvh`.

A BVH file is a joint hierarchy (names, OFFSETs, CHANNELS) followed by one line of numbers per
frame. :func:`load_bvh` turns it into a :class:`~animkit.skeleton.motion.Motion` whose skeleton
has one :class:`~animkit.skeleton.BVHChannels` joint per BVH joint and one
:class:`~animkit.skeleton.Fixed` joint per ``End Site``, so that the skeleton's parameters are the
file's channels (radians for rotations, the file's length unit for positions) and ``sk.fk`` puts
every joint where Blender's BVH importer puts it.

How a file is read, and why (Blender's ``io_anim_bvh`` importer is the reference):

- Position channels *replace* the joint's OFFSET (``position_channels="replace"``, the
  convention of Blender and most tools), on the root and on any other joint. As in Blender, the
  whole vector is replaced: a joint with only some of the three position channels sits at 0
  along the missing axes (bvhio keeps the OFFSET there instead). ``position_channels="add"``
  follows three.js: the values are added to the OFFSET (missing axes keep the OFFSET).
- A joint's translation is applied before its rotations, whatever the channel order (Blender,
  three.js and bvhio all do so). Within a joint the skeleton therefore lists position channels
  first and rotation channels after, each group in file order; for the usual layouts
  (``Xposition Yposition Zposition Zrotation ...``) that is exactly the file's order.
- Rotation channels compose in the order listed (intrinsic): ``Zrotation Xrotation Yrotation``
  is ``Rz @ Rx @ Ry``. Any number of rotation channels is accepted (Blender itself needs all
  three or none).
- ``End Site`` becomes a ``Fixed`` joint named ``"<parent>_end"``, the name Blender gives the
  end empties of its object import. A name already taken gets Blender's ``.001``, ``.002`` ...
  suffix, as do repeated joint names. A joint name of several words is joined with ``_``, as
  Blender does.
- A ``Frames:`` count that disagrees with the number of data lines is a :class:`BVHWarning`,
  not an error: the frames present are read, as Blender does. A truncated last line is an error
  (wrong count of numbers).

Errors are :class:`~animkit.errors.FileFormatError` with a ``path:line:`` prefix. Reading is
bounded (see :mod:`animkit.io._bvh_parse`): at most 1,000,000 frames and 64 M numbers, a
``Frame Time:`` from 1e-6 to 3600 s, OFFSETs and values at most 1e12 in size, any depth of
nesting, and linear time in the file's size.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from animkit._files import atomic_path
from animkit.errors import FileFormatError, InputError
from animkit.io._bvh_parse import AXIS as _AXIS
from animkit.io._bvh_parse import POSITIONS as _POSITIONS
from animkit.io._bvh_parse import BVHWarning, read_bvh_file
from animkit.skeleton import BallExp, BVHChannels, Fixed, JointType, Mimic, Motion, Skeleton

__all__ = ["BVHWarning", "load_bvh", "save_bvh"]


def load_bvh(
    path: str | os.PathLike[str],
    *,
    position_channels: Literal["replace", "add"] = "replace",
    up_axis: str = "y",
    scale: float = 1.0,
    unit: str | None = None,
) -> Motion:
    """Read a BVH file into a :class:`~animkit.skeleton.motion.Motion`.

    Args:
        path: the ``.bvh`` file.
        position_channels: ``"replace"`` (default; Blender, bvhio): a joint's position channels
            replace its OFFSET, so the joint sits at the channel values (0 along an axis with no
            channel). ``"add"`` (three.js): the values are added to the OFFSET.
        up_axis: the capture's up axis, recorded as ``skeleton.up_axis`` (BVH: ``"y"``).
        scale: multiplies every length (0.01: centimetres to metres).
        unit: the name of the length unit after ``scale`` (``"m"``), recorded as
            ``skeleton.unit``; default None (the file does not say).

    Returns:
        A motion whose skeleton has one joint per BVH joint and per End Site, in file order:
        ``BVHChannels([...])`` joints (position channels first, then rotation channels, each in
        file order) and ``Fixed`` End Sites named ``"<parent>_end"``. ``params`` has shape
        (F, P): the file's numbers, rotations converted from degrees to radians, positions in
        the file's unit. ``skeleton.rest`` puts position channels at the OFFSET under
        ``"replace"`` (0 under ``"add"``) and rotations at 0. ``frame_time`` is in seconds.

    Raises:
        FileFormatError: the file is not a BVH file that can be read; the message starts with
            ``path:line:`` and says what was expected and what was found.
        InputError: ``position_channels`` is neither ``"replace"`` nor ``"add"``.

    Warns:
        BVHWarning: the ``Frames:`` count disagrees with the number of data lines (the data
            lines present are read).
    """
    if position_channels not in ("replace", "add"):
        raise InputError(
            f"position_channels: expected 'replace' or 'add', found {position_channels!r}"
        )
    replace = position_channels == "replace"
    parsed = read_bvh_file(os.fspath(path))
    joints = parsed.joints
    offsets = np.zeros((len(joints), 3))
    types: list[JointType] = []
    rest: list[float] = []
    order: list[int] = []  # file column of each skeleton parameter
    column = 0
    for j, joint in enumerate(joints):
        if joint.end_site:
            offsets[j] = joint.offset
            types.append(Fixed())
            continue
        positions = [k for k, c in enumerate(joint.channels) if c in _POSITIONS]
        rotations = [k for k, c in enumerate(joint.channels) if c not in _POSITIONS]
        channels = [joint.channels[k] for k in positions + rotations]
        types.append(BVHChannels(channels))
        order.extend(column + k for k in positions + rotations)
        column += len(joint.channels)
        if replace and positions:
            rest.extend(joint.offset[_AXIS[c[0]]] for c in channels if c in _POSITIONS)
        else:
            offsets[j] = joint.offset
            rest.extend(0.0 for c in channels if c in _POSITIONS)
        rest.extend(0.0 for c in channels if c not in _POSITIONS)
    file_channels = [c for joint in joints for c in joint.channels]
    to_params = np.array([1.0 if c in _POSITIONS else math.pi / 180.0 for c in file_channels])
    if order == list(range(len(order))):
        params = parsed.data * to_params
    else:
        index = np.array(order, dtype=np.intp)
        params = parsed.data[:, index] * to_params[index]
    try:
        skeleton = Skeleton(
            [j.name for j in joints],
            [j.parent for j in joints],
            offsets,
            types,
            rest=np.array(rest, dtype=np.float64),
            up_axis=up_axis,
        )
        motion = Motion(skeleton, params, parsed.frame_time)
    except InputError as exc:  # the parser's checks should leave nothing for these
        raise FileFormatError(f"{os.fspath(path)}: {exc}") from None
    return motion.scaled(scale, unit)


@dataclass
class _Out:
    """One joint as it will be written: its channels and their values in file units."""

    joint: int
    end_site: bool
    offset: tuple[float, float, float]
    channels: list[str]
    columns: list[NDArray[np.float64]]  # (F,) per channel: length unit or degrees


def _coordinate_axis(axis: tuple[float, float, float]) -> tuple[str, float] | None:
    """("X" | "Y" | "Z", sign) for a unit coordinate axis of either sign, else None."""
    for c, letter in enumerate("XYZ"):
        if abs(abs(axis[c]) - 1.0) < 1e-12 and all(
            abs(axis[d]) < 1e-12 for d in range(3) if d != c
        ):
            return letter, math.copysign(1.0, axis[c])
    return None


def _joint_out(motion: Motion, j: int, end_site: bool) -> _Out:
    """How joint ``j`` of the motion's skeleton is written (see :func:`save_bvh`)."""
    sk = motion.skeleton
    name = sk.names[j]
    offset = sk.offsets[j, :3, 3]
    joint_type = sk.joints[j]
    if end_site:
        return _Out(j, True, (float(offset[0]), float(offset[1]), float(offset[2])), [], [])
    if isinstance(joint_type, BallExp):
        raise InputError(
            f"joint {name!r}: a BallExp (rotation vector) joint has no BVH channels; BVH stores "
            "Euler angles about X, Y and Z: use Ball(order) or BVHChannels([...]) for BVH export"
        )
    start = sk.param_slice(j).start
    translations: dict[str, NDArray[np.float64]] = {}
    rest_translation: dict[str, float] = {}
    rotations: list[tuple[str, NDArray[np.float64]]] = []
    for prim in joint_type.primitives:
        found = _coordinate_axis(prim.axis)
        if prim.kind not in ("rotate", "translate") or found is None:
            raise InputError(
                f"joint {name!r}: a {prim.kind} about/along {prim.axis} has no BVH channel; BVH "
                "channels turn about or slide along the joint's X, Y or Z axis only"
            )
        letter, sign = found
        if isinstance(joint_type, Mimic):
            master = sk.param_index(joint_type.master[prim.param])
            scale = sign * joint_type.multiplier[prim.param]
            bias = sign * joint_type.offset[prim.param]
        else:
            master, scale, bias = start + prim.param, sign, 0.0
        values = motion.params[:, master] * scale + bias
        rest = float(sk.rest[master] * scale + bias)
        if prim.kind == "translate":
            if rotations:
                raise InputError(
                    f"joint {name!r}: translates after it rotates; BVH applies a joint's "
                    "position channels before its rotation channels"
                )
            translations[letter] = translations.get(letter, 0.0) + values
            rest_translation[letter] = rest_translation.get(letter, 0.0) + rest
        else:
            rotations.append((f"{letter}rotation", np.degrees(values)))
    channels: list[str] = []
    columns: list[NDArray[np.float64]] = []
    written_offset = [float(v) for v in offset]
    if translations:
        # Readers replace the OFFSET with the position channels (0 along a missing axis), so
        # an axis with a non-zero offset and no channel gets a constant channel of its own.
        for c, letter in enumerate("XYZ"):
            if letter not in translations and offset[c] != 0.0:
                translations[letter] = np.zeros(motion.num_frames)
                rest_translation[letter] = 0.0
        for letter, values in translations.items():
            c = _AXIS[letter]
            channels.append(f"{letter}position")
            columns.append(values + offset[c])
            written_offset[c] = float(offset[c] + rest_translation[letter])
    letters = [channel[0] for channel, _ in rotations]
    if 0 < len(letters) < 3 and len(set(letters)) == len(letters):
        # Blender (and others) read a joint with 1 or 2 rotation channels wrongly or not at
        # all: complete the three with constant-zero channels, which rotate by nothing.
        rotations.extend(
            (f"{c}rotation", np.zeros(motion.num_frames)) for c in "XYZ" if c not in letters
        )
    for channel, values in rotations:
        channels.append(channel)
        columns.append(values)
    return _Out(
        j, False, (written_offset[0], written_offset[1], written_offset[2]), channels, columns
    )


def _bvh_name(name: str) -> str:
    return "_".join(name.split())


def save_bvh(path: str | os.PathLike[str], motion: Motion, *, precision: int = 6) -> None:
    """Write a motion as a BVH file that :func:`load_bvh` and Blender read back to it.

    The file is written to a private temporary beside ``path`` and renamed over it, so that
    a failure never leaves a half-written file; it keeps the mode (and owner) of the file it
    replaces, and a symlinked ``path`` has its target written, the link kept.

    How the skeleton maps to BVH:

    - Joints are written depth first from each root (children in index order); a ``Fixed``
      joint without children becomes an ``End Site`` of its parent (its name is not stored:
      :func:`load_bvh` names it ``"<parent>_end"``).
    - Each rotation or translation primitive about/along a coordinate axis (either sign)
      becomes a rotation or position channel: ``BVHChannels``, ``Ball``, ``Free``, ``Revolute``,
      ``Prismatic`` and ``Universal`` about X, Y or Z, and ``Mimic`` joints (their values are
      computed from their masters). Rotations are written in degrees.
    - A joint with one or two rotation channels gets the missing axes as constant-zero
      channels after them (Blender cannot read fewer than three); read back, they are
      parameters of their own.
    - The file uses the *replace* convention: a joint with position channels gets the values
      ``offset + translation``, and its OFFSET is that at the rest pose. An axis with a
      non-zero offset but no position channel gets a constant channel, since readers put the
      joint at 0 along a missing axis.
    - OFFSETs are written with ``max(precision, 6)`` decimals. ``start_time`` is not stored
      (BVH has none). Whitespace in names becomes ``_``.

    Args:
        path: the ``.bvh`` file to write.
        motion: the motion; its skeleton's offsets must be pure translations.
        precision: digits after the decimal point of every number of the MOTION block
            (positions in the length unit, rotations in degrees).

    Raises:
        InputError: the motion cannot be written as BVH (a BallExp joint, an axis that is not
            X, Y or Z, a translation after a rotation within a joint, a rotated offset,
            non-finite parameters) or ``precision`` is not a whole number from 0 to 17.
    """
    if not isinstance(motion, Motion):
        raise InputError(f"motion: expected a Motion, found {type(motion).__name__}")
    if isinstance(precision, bool) or not isinstance(precision, int) or not 0 <= precision <= 17:
        raise InputError(f"precision: expected a whole number from 0 to 17, found {precision!r}")
    sk = motion.skeleton
    params = np.asarray(motion.params, dtype=np.float64)
    if params.shape != (motion.num_frames, sk.dof):
        raise InputError(f"motion.params: expected shape (F, {sk.dof}), found {params.shape}")
    if not np.isfinite(params).all():
        frame = int(np.argwhere(~np.isfinite(params))[0, 0])
        raise InputError(f"motion.params[{frame}]: expected finite numbers")
    if not (math.isfinite(motion.frame_time) and motion.frame_time > 0.0):
        raise InputError(f"motion.frame_time: expected seconds > 0, found {motion.frame_time}")
    rotated = np.abs(sk.offsets[:, :3, :3] - np.eye(3)).max(axis=(1, 2)) > 1e-9
    if rotated.any():
        j = int(rotated.argmax())
        raise InputError(
            f"joint {sk.names[j]!r}: its offset rotates; a BVH OFFSET is a translation only"
        )
    children: list[list[int]] = [[] for _ in range(sk.num_joints)]
    for j, parent in enumerate(sk.parents):
        if parent >= 0:
            children[int(parent)].append(j)

    def is_end_site(j: int) -> bool:
        return isinstance(sk.joints[j], Fixed) and not children[j] and sk.parents[j] >= 0

    outs = {j: _joint_out(motion, j, is_end_site(j)) for j in range(sk.num_joints)}
    header: list[str] = ["HIERARCHY"]
    columns: list[NDArray[np.float64]] = []

    # depth-first with an explicit stack: any depth of hierarchy, no recursion
    stack: list[tuple[int, int, bool]] = [(root, 0, False) for root in reversed(sk.roots)]
    while stack:
        j, depth, closing = stack.pop()
        pad = "\t" * depth
        if closing:
            header.append(f"{pad}}}")
            continue
        out = outs[j]
        ox, oy, oz = (f"{v:.{max(precision, 6)}f}" for v in out.offset)
        if out.end_site:
            header.extend(
                [f"{pad}End Site", f"{pad}{{", f"{pad}\tOFFSET {ox} {oy} {oz}", f"{pad}}}"]
            )
            continue
        keyword = "ROOT" if depth == 0 else "JOINT"
        header.extend([f"{pad}{keyword} {_bvh_name(sk.names[j])}", f"{pad}{{"])
        header.append(f"{pad}\tOFFSET {ox} {oy} {oz}")
        header.append(f"{pad}\tCHANNELS {len(out.channels)} {' '.join(out.channels)}".rstrip())
        columns.extend(out.columns)
        stack.append((j, depth, True))
        stack.extend((child, depth + 1, False) for child in reversed(children[j]))

    header.extend(
        ["MOTION", f"Frames: {motion.num_frames}", f"Frame Time: {float(motion.frame_time)!r}"]
    )
    data = np.stack(columns, axis=1) if columns else np.zeros((motion.num_frames, 0))
    with atomic_path(path) as temporary, temporary.open("w", encoding="utf-8", newline="\n") as f:
        f.write("\n".join(header))
        f.write("\n")
        if data.shape[1] > 0:
            np.savetxt(f, data, fmt=f"%.{precision}f", delimiter=" ")
        else:
            f.write("\n" * motion.num_frames)
