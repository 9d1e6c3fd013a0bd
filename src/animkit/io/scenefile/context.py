"""What every section builder of a scene shares: the problems found, the clip bindings,
and the checks of plain values (numbers and vectors of a slot's size, colours, units)."""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from animkit import curves
from animkit._checks import direction
from animkit.channels import Channel
from animkit.io.scenefile.messages import DataPath
from animkit.io.scenefile.settings import RGB
from animkit.rotations import quat_from_axis_angle, quat_from_euler
from animkit.typing import FloatArray

__all__ = [
    "CAMERA_SLOTS",
    "COMPONENTS",
    "FOV",
    "OBJECT_SLOTS",
    "ROTATION",
    "SCALAR",
    "VECTOR3",
    "VISIBILITY",
    "Context",
    "Section",
    "Slot",
]

_HEX = re.compile(r"^#([0-9a-fA-F]{3}|[0-9a-fA-F]{6})$")


@dataclass(frozen=True)
class Slot:
    """What a channel drives: one number, a vector, or a rotation (w, x, y, z)."""

    kind: str  # "scalar" | "vector" | "rotation"
    size: int
    interpolation: str
    unit: str = "radians"

    @property
    def what(self) -> str:
        if self.kind == "scalar":
            return "a number"
        if self.kind == "rotation":
            return "4 numbers: a quaternion (w, x, y, z)"
        return f"{self.size} numbers"


SCALAR = Slot("scalar", 1, "bezier")
VISIBILITY = Slot("scalar", 1, "step")
VECTOR3 = Slot("vector", 3, "bezier")
ROTATION = Slot("rotation", 4, "slerp")
FOV = Slot("scalar", 1, "bezier", unit="degrees")

COMPONENTS = {"position": "xyz", "scale": "xyz", "color": "rgb", "look_at": "xyz"}
OBJECT_SLOTS: dict[str, Slot] = {
    "position": VECTOR3,
    "rotation": ROTATION,
    "scale": VECTOR3,
    "color": VECTOR3,
    "visibility": VISIBILITY,
    **{f"{p}.{c}": SCALAR for p in ("position", "scale", "color") for c in COMPONENTS[p]},
}
CAMERA_SLOTS: dict[str, Slot] = {
    "position": VECTOR3,
    "look_at": VECTOR3,
    "fov": FOV,
    **{f"{p}.{c}": SCALAR for p in ("position", "look_at") for c in "xyz"},
}


@dataclass
class Context:
    """The state of one build: every problem found (path, message, line), the channels
    bound so far (clip path -> channel, and the field path each came from), the curves
    built from keys, the latest key time seen (for a default frame range), and the frame
    range when the file gives a valid one (for defaults taken from the motion)."""

    file: str
    base_dir: Path
    allow_outside: bool
    fps: float = 24.0
    problems: list[tuple[DataPath, str, int | None]] = field(default_factory=list)
    warnings: list[tuple[DataPath, str]] = field(default_factory=list)
    bindings: dict[str, Channel] = field(default_factory=dict)
    origins: dict[str, DataPath] = field(default_factory=dict)
    curves: dict[str, curves.Curve] = field(default_factory=dict)
    last_time: float | None = None
    frame_range: tuple[int, int] | None = None
    times_unknown: bool = False  # a part that could carry keys failed: no range from keys


class Section:
    """A builder of one part of a scene: it reports problems to the shared context."""

    def __init__(self, ctx: Context) -> None:
        self.ctx = ctx

    def add(self, path: Sequence[str | int], message: str, line: int | None = None) -> None:
        self.ctx.problems.append((tuple(path), message, line))

    def count(self) -> int:
        return len(self.ctx.problems)

    def note_time(self, t: float) -> None:
        last = self.ctx.last_time
        self.ctx.last_time = t if last is None else max(last, t)

    def bind(self, clip_path: str, channel: Channel, origin: DataPath) -> None:
        self.ctx.bindings[clip_path] = channel
        self.ctx.origins[clip_path] = origin

    def value(self, v: float | list[float], path: DataPath, slot: Slot) -> FloatArray | None:
        """A key value (or constant) of the slot's size, or None (problem added)."""
        if slot.size == 1:
            if isinstance(v, list):
                self.add(path, f"expected a number (a scalar channel), found a list of {len(v)}")
                return None
            return np.array(float(v))
        if not isinstance(v, list):
            hint = ""
            if slot.kind == "vector":
                hint = "; to animate one component, bind it alone (e.g. position.y)"
            self.add(path, f"expected {slot.what}, found the number {v:g}{hint}")
            return None
        if len(v) != slot.size:
            self.add(path, f"expected {slot.what}, found {len(v)}")
            return None
        a = np.array(v, dtype=np.float64)
        if slot.kind == "rotation":
            d = direction(a)  # scaled first: the norm of (1e200, 1e200, 0, 0) overflows
            if d is None:
                self.add(path, "expected a non-zero quaternion (w, x, y, z), found 0 0 0 0")
                return None
            a = d / np.linalg.norm(d)
        return a

    def quaternion(self, q: Any, path: DataPath) -> FloatArray:
        """A static rotation (w, x, y, z) from any of the schema's forms: a quaternion list,
        ``{quaternion}``, ``{euler, order, degrees, extrinsic}`` or ``{axis, angle,
        degrees}``; the identity (problem added) when it is not one."""
        identity = np.array([1.0, 0.0, 0.0, 0.0])
        if isinstance(q, list):
            a = self.value(q, path, ROTATION)
            return identity if a is None else a
        if hasattr(q, "quaternion"):
            return self.quaternion(q.quaternion, (*path, "quaternion"))
        if hasattr(q, "euler"):
            angles = np.array(q.euler, dtype=np.float64)
            if q.degrees:
                angles = np.radians(angles)
            return quat_from_euler(angles, q.order, extrinsic=q.extrinsic)
        axis = direction(q.axis)
        if axis is None:
            self.add((*path, "axis"), "expected a non-zero axis, found 0 0 0")
            return identity
        angle = math.radians(q.angle) if q.degrees else float(q.angle)
        return quat_from_axis_angle(axis / np.linalg.norm(axis), angle)

    def unit_factor(self, unit: str | None, path: DataPath, slot: Slot) -> float:
        if unit is not None and slot.kind != "scalar":
            self.add(
                (*path, "unit"), f"a unit applies to scalar (angle) channels, not to {slot.what}"
            )
            return 1.0
        return math.pi / 180.0 if (unit or slot.unit) == "degrees" else 1.0

    def color(self, value: object, path: DataPath) -> RGB | None:
        if value is None:
            return None
        if isinstance(value, list):
            r, g, b = (float(c) for c in value)
            return (r, g, b)
        assert isinstance(value, str)
        m = _HEX.match(value)
        if m:
            digits = m.group(1)
            if len(digits) == 3:
                digits = "".join(c * 2 for c in digits)
            r, g, b = (int(digits[i : i + 2], 16) / 255.0 for i in (0, 2, 4))
            return (r, g, b)
        from matplotlib.colors import to_rgb

        try:
            r, g, b = (float(c) for c in to_rgb(value))
        except ValueError:
            self.add(
                path,
                f"unknown colour {value!r}: expected (r, g, b) in [0, 1], '#rrggbb' or a "
                "colour name such as 'white' or 'tab:blue'",
            )
            return None
        return (r, g, b)
