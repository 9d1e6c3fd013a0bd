"""Building a :class:`~animkit.io.scene.Scene` from scene data: semantic checks, objects.

:func:`build` validates the data with the schema (:mod:`animkit.io._scene_schema`),
checks what a schema cannot (key order and counts, value sizes, names of channels,
parameters and joints, expressions, files, the frame range), turns every part into
library objects (curves, channels, modifiers, skeletons, a clip) and samples every
channel over the frame range once, so that a scene that loads also plays. Every problem
found is collected; if there is any, one :class:`~animkit.io.scene.SceneError` lists them
all and nothing is returned.
"""

from __future__ import annotations

import contextlib
import difflib
import json
import math
import os
import re
import stat
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from pydantic import TypeAdapter, ValidationError

from animkit import curves
from animkit.channels import (
    Channel,
    ChannelBase,
    Clip,
    Constant,
    ExpressionError,
    anticipation,
    bouncing_ball,
    channel_shape,
    clock,
    ease_between,
    expression,
    follow_through,
    frame_times,
    hold,
    retime_keys,
    squash_stretch,
    timing_chart,
)
from animkit.channels.protocol import FloatArray, derivative_of
from animkit.errors import InputError
from animkit.io import _scene_schema as S
from animkit.io._scene_text import MAX_DEPTH, TextProblem
from animkit.io.scene import (
    MAX_FILE_BYTES,
    RGB,
    CameraSettings,
    GroundSettings,
    IKConstraintSpec,
    OnionSkinSettings,
    Problem,
    RenderSettings,
    Scene,
    SceneError,
    SceneObject,
    SceneSkeleton,
)
from animkit.rotations import matrix_from_quat, quat_from_axis_angle
from animkit.skeleton import (
    Ball,
    BallExp,
    Fixed,
    Free,
    JointType,
    Motion,
    Prismatic,
    Revolute,
    Skeleton,
    SkeletonBuilder,
    Universal,
)

__all__ = ["PoseTarget", "build", "format_path", "plain", "rebase", "text_problem"]

DataPath = tuple[str | int, ...]

#: Most frames in a frame range.
MAX_FRAMES = 1_000_000
_DEFAULT_COLOR: RGB = (200 / 255, 200 / 255, 200 / 255)  # the renderer's default grey
_HEX = re.compile(r"^#([0-9a-fA-F]{3}|[0-9a-fA-F]{6})$")


# ================================================================================ paths
def format_path(path: Sequence[str | int]) -> str:
    """``("objects", 2, "keys", 3, "time")`` -> ``"objects[2].keys[3].time"`` (drops the
    ``<tag>`` parts of pydantic locations)."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part.startswith("<") and part.endswith(">") and part != "<<":
            continue
        else:
            out += f".{part}" if out else part
    return out


def _clean(loc: Sequence[str | int]) -> DataPath:
    return tuple(
        p for p in loc if not (isinstance(p, str) and p.startswith("<") and p.endswith(">"))
    )


def text_problem(name: str, problem: TextProblem) -> Problem:
    """A :class:`Problem` of ``name`` from a problem found while reading its text."""
    return Problem(name, problem.line, format_path(problem.path), problem.message)


def _suggest(name: object, known: Sequence[str]) -> str:
    if not isinstance(name, str):
        return ""
    close = difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _known(names: Sequence[str], limit: int = 40) -> str:
    names = list(names)
    if not names:
        return "none"
    if len(names) <= limit:
        return ", ".join(names)
    return ", ".join(names[:limit]) + f", ... ({len(names) - limit} more)"


def _found(value: object) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return f"the number {value!r}"
    if isinstance(value, str):
        shown = value if len(value) <= 40 else value[:40] + "..."
        return f"the string {shown!r}"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "a mapping" if value else "an empty mapping"
    return type(value).__name__


_TYPE_WORDS = {
    "float_type": "a number",
    "float_parsing": "a number",
    "int_type": "an integer",
    "int_parsing": "an integer",
    "int_from_float": "an integer",
    "string_type": "a string",
    "bool_type": "true or false",
    "list_type": "a list",
    "dict_type": "a mapping",
    "model_type": "a mapping",
    "model_attributes_type": "a mapping",
    "none_required": "null",
}
_BOUNDS = {
    "greater_than": ("gt", "greater than"),
    "greater_than_equal": ("ge", "at least"),
    "less_than": ("lt", "less than"),
    "less_than_equal": ("le", "at most"),
}


def _error_message(err: Mapping[str, Any]) -> str:
    """A pydantic error as the loader says it: what was expected, what was found."""
    kind = str(err["type"])
    ctx = err.get("ctx") or {}
    value = err.get("input")
    loc = _clean(err["loc"])
    field = next((p for p in reversed(loc) if isinstance(p, str)), "value")
    if kind == "missing":
        return "required field missing"
    if kind == "extra_forbidden":
        known = S.fields_at(tuple(err["loc"][:-1])) or []
        name = loc[-1] if loc else "?"
        return f"unknown field {name!r}{_suggest(name, known)}; known fields: {_known(known)}"
    if kind == "literal_error":
        choices = re.findall(r"'([^']*)'", str(ctx.get("expected", "")))
        if isinstance(value, str):
            return f"unknown {field} {value!r}{_suggest(value, choices)}; known: {_known(choices)}"
        return f"expected one of {_known(choices)}, found {_found(value)}"
    if kind in _BOUNDS:
        key, words = _BOUNDS[kind]
        return f"must be {words} {ctx.get(key)!r}, found {_found(value)}"
    if kind in ("too_short", "too_long"):
        if isinstance(value, list):
            if "min_length" in ctx and kind == "too_short":
                return f"expected at least {ctx['min_length']} items, found {len(value)}"
            return f"expected at most {ctx.get('max_length')} items, found {len(value)}"
        if isinstance(value, str) and kind == "too_short":
            return "expected a non-empty string"
        return f"too long: at most {ctx.get('max_length')} characters"
    if kind == "string_too_long":
        n = len(value) if isinstance(value, str) else "?"
        return f"too long: {n} characters, at most {ctx.get('max_length')}"
    if kind == "string_too_short":
        return "expected a non-empty string"
    if kind == "string_pattern_mismatch":
        return f"expected a name without '/' and without spaces at either end, found {value!r}"
    if kind == "finite_number":
        return f"expected a finite number, found {value!r}"
    if kind == "channel_kind":
        if isinstance(value, dict):
            fields = ", ".join(str(k) for k in value) or "none"
            return f"{err['msg']}; found the fields {fields}"
        return f"{err['msg']}; found {_found(value)}"
    if kind in _TYPE_WORDS:
        return f"expected {_TYPE_WORDS[kind]}, found {_found(value)}"
    msg = str(err["msg"]).replace("Input should be", "expected")
    return f"{msg}, found {_found(value)}"


# ============================================================================= channels
class Scaled(ChannelBase):
    """``factor * source(t)``: a channel in other units (degrees -> radians)."""

    def __init__(self, source: Channel, factor: float, shape: tuple[int, ...] = ()) -> None:
        self.source = source
        self.factor = factor
        self.shape = shape

    def sample(self, t: ArrayLike) -> FloatArray:
        return self.factor * np.asarray(self.source.sample(t), dtype=np.float64)

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        return self.factor * derivative_of(self.source, t, order)


class Assembled(ChannelBase):
    """A vector channel (D,) whose components ``parts`` (scalar channels) override
    those of ``base``: what a clip makes of ``position`` and ``position.y``."""

    def __init__(self, base: Channel, parts: Mapping[int, Channel], size: int) -> None:
        self.base = base
        self.parts = dict(parts)
        self.shape = (size,)

    def _combine(self, get: Callable[[Channel], FloatArray]) -> FloatArray:
        out = np.array(get(self.base), dtype=np.float64)
        for i, part in self.parts.items():
            out[..., i] = get(part)
        return out

    def sample(self, t: ArrayLike) -> FloatArray:
        return self._combine(lambda c: np.asarray(c.sample(t), dtype=np.float64))

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        return self._combine(lambda c: derivative_of(c, t, order))


class AxisAngle(ChannelBase):
    """A rotation (4,) about a fixed unit ``axis`` by a scalar ``angle`` channel (radians).

    ``derivative(t, k)`` is the world angular velocity (k = 1) or acceleration (k = 2),
    ``t.shape + (3,)``, as for quaternion curves.
    """

    shape = (4,)

    def __init__(self, axis: FloatArray, angle: Channel) -> None:
        self.axis = axis / np.linalg.norm(axis)
        self.angle = angle

    def sample(self, t: ArrayLike) -> FloatArray:
        a = np.asarray(self.angle.sample(t), dtype=np.float64)
        return quat_from_axis_angle(self.axis, a)

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        if order == 0:
            return self.sample(t)
        if order > 2:
            raise InputError("AxisAngle.derivative: orders 0, 1 and 2 are available")
        return derivative_of(self.angle, t, order)[..., None] * self.axis


class PoseTarget(ChannelBase):
    """Rigid transforms (4, 4) from a position channel (3,) and a rotation channel (4,)."""

    shape = (4, 4)

    def __init__(self, position: Channel, orientation: Channel) -> None:
        self.position = position
        self.orientation = orientation

    def sample(self, t: ArrayLike) -> FloatArray:
        p = np.asarray(self.position.sample(t), dtype=np.float64)
        q = np.asarray(self.orientation.sample(t), dtype=np.float64)
        q = q / np.linalg.norm(q, axis=-1, keepdims=True)
        out = np.zeros((*p.shape[:-1], 4, 4))
        out[..., :3, :3] = matrix_from_quat(q)
        out[..., :3, 3] = p
        out[..., 3, 3] = 1.0
        return out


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

_COMPONENTS = {"position": "xyz", "scale": "xyz", "color": "rgb", "look_at": "xyz"}
OBJECT_SLOTS: dict[str, Slot] = {
    "position": VECTOR3,
    "rotation": ROTATION,
    "scale": VECTOR3,
    "color": VECTOR3,
    "visibility": VISIBILITY,
    **{f"{p}.{c}": SCALAR for p in ("position", "scale", "color") for c in _COMPONENTS[p]},
}
CAMERA_SLOTS: dict[str, Slot] = {
    "position": VECTOR3,
    "look_at": VECTOR3,
    "fov": FOV,
    **{f"{p}.{c}": SCALAR for p in ("position", "look_at") for c in "xyz"},
}

_NEEDS_TWO = {"hermite", "cubic_spline", "catmull_rom", "cardinal", "kochanek_bartels", "monotone"}
_FAMILY = _NEEDS_TWO  # piecewise cubics with a slope at every key
_TANGENT_KINDS = {"hermite", "bezier"}
_EASINGS = set(S.INTERPOLATION_NAMES[S.INTERPOLATION_NAMES.index("sine") :])
_FCURVE_ONLY = {"bezier", *_EASINGS}
_ROTATION_KINDS = ("slerp", "squad", "step", "constant")
_BLENDER_FIELDS = (
    "easing",
    "handle_left",
    "handle_right",
    "handle_left_type",
    "handle_right_type",
    "back",
    "amplitude",
    "period",
)
_CHANNEL_ADAPTER: TypeAdapter[Any] = TypeAdapter(S.ChannelSpec)


# ============================================================================== builder
class _Builder:
    def __init__(self, file: str, base_dir: Path, allow_outside: bool) -> None:
        self.file = file
        self.base_dir = base_dir
        self.allow_outside = allow_outside
        self.problems: list[tuple[DataPath, str, int | None]] = []
        self.fps = 24.0
        self.bindings: dict[str, Channel] = {}
        self.origins: dict[str, DataPath] = {}
        self.curves: dict[str, curves.Curve] = {}
        self.last_time: float | None = None

    def add(self, path: Sequence[str | int], message: str, line: int | None = None) -> None:
        self.problems.append((tuple(path), message, line))

    def count(self) -> int:
        return len(self.problems)

    def note_time(self, t: float) -> None:
        self.last_time = t if self.last_time is None else max(self.last_time, t)

    def bind(self, clip_path: str, channel: Channel, origin: DataPath) -> None:
        self.bindings[clip_path] = channel
        self.origins[clip_path] = origin

    # ------------------------------------------------------------------ values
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
            n = float(np.linalg.norm(a))
            if not n > 0.0:
                self.add(path, "expected a non-zero quaternion (w, x, y, z), found 0 0 0 0")
                return None
            a = a / n
        return a

    def quaternion(self, q: list[float], path: DataPath) -> FloatArray:
        a = self.value(q, path, ROTATION)
        return np.array([1.0, 0.0, 0.0, 0.0]) if a is None else a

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

    # ---------------------------------------------------------------- channels
    def channel(
        self, spec: Any, path: DataPath, slot: Slot, clip_path: str | None = None
    ) -> Channel | None:
        """The channel of a channel spec for ``slot``, or None (problems added)."""
        if isinstance(spec, S.KeyedChannel):
            return self.keyed(spec, path, slot, clip_path)
        if isinstance(spec, S.ConstantChannel):
            factor = self.unit_factor(spec.unit, path, slot)
            v = self.value(spec.value, (*path, "value"), slot)
            return None if v is None else Constant(v * factor)
        if isinstance(spec, S.AxisAngleChannel):
            if slot.kind != "rotation":
                self.add(path, f"axis and angle make a rotation; this channel takes {slot.what}")
                return None
            axis = np.array(spec.axis)
            angle = self.param(spec.angle, (*path, "angle"))
            if not np.linalg.norm(axis) > 0.0:
                self.add((*path, "axis"), "expected a non-zero axis, found 0 0 0")
                return None
            if angle is None:
                return None
            return AxisAngle(axis, angle if not isinstance(angle, float) else Constant(angle))
        if slot.kind != "scalar":
            kind = type(spec).__name__.replace("Channel", "").lower()
            self.add(
                path,
                f"a{'n' if kind[0] in 'aeiou' else ''} {kind} channel gives one number per "
                f"time; this channel takes {slot.what} (bind a component such as position.y, "
                "or use keys)",
            )
            return None
        if isinstance(spec, S.ExpressionChannel):
            factor = self.unit_factor(spec.unit, path, slot)
            out = self.expression(spec, path)
            return out if out is None or factor == 1.0 else Scaled(out, factor)
        if isinstance(spec, S.BouncingBallChannel):
            bb = spec.bouncing_ball
            args = {
                name: self.param(getattr(bb, name), (*path, "bouncing_ball", name))
                for name in ("omega", "theta0", "k", "height")
            }
            if any(v is None for v in args.values()):
                return None
            try:
                return bouncing_ball(**args)
            except InputError as exc:
                self.add((*path, "bouncing_ball"), str(exc))
                return None
        assert isinstance(spec, S.ClockChannel)
        seconds = None
        if spec.clock.seconds is not None:
            seconds = self.param(spec.clock.seconds, (*path, "clock", "seconds"))
            if seconds is None:
                return None
        hands = clock(seconds)
        return {"hour": hands.hour, "minute": hands.minute, "second": hands.second}[spec.clock.hand]

    def param(self, value: Any, path: DataPath) -> float | Channel | None:
        if isinstance(value, float | int):
            return float(value)
        return self.channel(value, path, SCALAR)

    def expression(self, spec: S.ExpressionChannel, path: DataPath) -> Channel | None:
        params: dict[str, Any] = {}
        ok = True
        for name, p in spec.params.items():
            v = self.param(p, (*path, "params", name))
            ok = ok and v is not None
            params[name] = v
        if not ok:
            return None
        try:
            return expression(spec.expression, params, name=format_path(path))
        except ExpressionError as exc:
            where = f", column {exc.column}" if exc.column > 0 else ""
            self.add((*path, "expression"), f"{spec.expression!r}{where}: {exc.reason}")
        except InputError as exc:
            self.add((*path, "params"), str(exc).removeprefix("params: "))
        return None

    def keyed(
        self, spec: S.KeyedChannel, path: DataPath, slot: Slot, clip_path: str | None
    ) -> Channel | None:
        start = self.count()
        factor = self.unit_factor(spec.unit, path, slot)
        keys = spec.keys
        n = len(keys)
        kpath = [(*path, "keys", i) for i in range(n)]
        times: list[float | None] = []
        for i, k in enumerate(keys):
            if k.time is not None and k.frame is not None:
                self.add(kpath[i], "give time (seconds) or frame, not both")
                times.append(None)
            elif k.time is None and k.frame is None:
                self.add(kpath[i], "missing time: give time (seconds) or frame")
                times.append(None)
            else:
                times.append(k.time if k.time is not None else float(k.frame or 0.0) / self.fps)
        prev: int | None = None
        for i, t in enumerate(times):
            if t is None:
                continue
            if prev is not None:
                tp = times[prev]
                assert tp is not None
                if not t > tp:
                    field = "time" if keys[i].time is not None else "frame"
                    pfield = "time" if keys[prev].time is not None else "frame"
                    scale = 1.0 if field == "time" else self.fps
                    self.add(
                        (*kpath[i], field),
                        f"must be greater than {tp * scale:g} (keys[{prev}].{pfield}: key times "
                        f"increase strictly), found {t * scale:g}",
                    )
            prev = i
        default = spec.interpolation or slot.interpolation
        kinds = [k.interpolation or default for k in keys]
        self.check_kind(default, (*path, "interpolation"), slot)
        for i, k in enumerate(keys):
            if k.interpolation is not None and k.interpolation != default:
                self.check_kind(k.interpolation, (*kpath[i], "interpolation"), slot)
        values = [self.value(k.value, (*kpath[i], "value"), slot) for i, k in enumerate(keys)]
        need = 2 if default in _NEEDS_TWO else 1
        if n < need:
            self.add(
                (*path, "keys"), f"{default} interpolation needs at least {need} keys, found {n}"
            )
        blender = any(getattr(k, f) is not None for k in keys for f in _BLENDER_FIELDS)
        if slot.kind == "rotation" and (blender or len(set(kinds[:-1])) > 1):
            self.add(
                path,
                "a rotation channel takes one interpolation for all its keys (slerp, squad or "
                "step) and no Blender key fields",
            )
        tangents = self.tangents(keys, kinds, kpath, slot)
        if self.count() > start or tangents is None:
            return None
        m_in, m_out, given = tangents
        t_arr = np.array(times, dtype=np.float64)
        v_arr = np.stack([v for v in values if v is not None]) * factor
        m_in, m_out = m_in * factor, m_out * factor
        extrap: Any = (
            spec.extrapolation if isinstance(spec.extrapolation, str) else tuple(spec.extrapolation)
        )
        self.note_time(float(t_arr[-1]))
        curve: curves.Curve | None
        try:
            if not blender and len(set(kinds[:-1])) <= 1 and default not in _FCURVE_ONLY:
                curve = self.uniform(default, spec, t_arr, v_arr, m_in, m_out, given, extrap)
            else:
                curve = self.fcurve(
                    spec, keys, kinds, t_arr, v_arr, m_in, m_out, given, extrap, kpath, factor
                )
        except InputError as exc:
            self.add(path, str(exc))
            return None
        if curve is None:
            return None
        if clip_path is not None:
            self.curves[clip_path] = curve
        return curve

    def check_kind(self, kind: str, path: DataPath, slot: Slot) -> None:
        if slot.kind == "rotation" and kind not in _ROTATION_KINDS:
            self.add(
                path,
                f"{kind!r} does not interpolate rotations; expected one of "
                f"{', '.join(_ROTATION_KINDS)}",
            )
        elif slot.kind != "rotation" and kind in ("slerp", "squad"):
            self.add(
                path, f"{kind} interpolates rotations (quaternions); this channel takes {slot.what}"
            )

    def tangents(
        self,
        keys: Sequence[S.KeySpec],
        kinds: Sequence[str],
        kpath: Sequence[DataPath],
        slot: Slot,
    ) -> tuple[FloatArray, FloatArray, np.ndarray] | None:
        """In and out slopes per key, (K,) or (K, D) (NaN where none is given), and which
        keys give them (K,) bool; None when they are refused (problems added)."""
        nan = np.full(() if slot.size == 1 else (slot.size,), np.nan)
        ins: list[FloatArray] = []
        outs: list[FloatArray] = []
        given: list[bool] = []
        ok = True
        for i, k in enumerate(keys):
            got: dict[str, FloatArray | None] = {}
            for name in ("tangent", "in_tangent", "out_tangent"):
                raw = getattr(k, name)
                got[name] = None
                if raw is None:
                    continue
                if slot.kind == "rotation":
                    self.add((*kpath[i], name), "rotation keys take no tangents")
                    ok = False
                    continue
                got[name] = self.value(raw, (*kpath[i], name), slot)
                ok = ok and got[name] is not None
            tan, tin, tout = got["tangent"], got["in_tangent"], got["out_tangent"]
            if tan is not None and (tin is not None or tout is not None):
                self.add(kpath[i], "give tangent, or in_tangent and out_tangent, not both")
                ok = False
            m_in = tin if tin is not None else tan
            m_out = tout if tout is not None else tan
            # one side given: the same slope on both sides
            m_in = m_out if m_in is None else m_in
            m_out = m_in if m_out is None else m_out
            own = kinds[i] in _TANGENT_KINDS
            before = kinds[i - 1] in _TANGENT_KINDS if i > 0 else own
            for name, allowed in (
                ("tangent", own or before),
                ("in_tangent", before),
                ("out_tangent", own),
            ):
                if getattr(k, name) is not None and not allowed:
                    was = f" and the one before {kinds[i - 1]}" if i else ""
                    self.add(
                        (*kpath[i], name),
                        "only hermite and bezier keys take tangents; this key's segment is "
                        f"{kinds[i]}{was}",
                    )
                    ok = False
            given.append(m_in is not None)
            ins.append(nan if m_in is None else m_in)
            outs.append(nan if m_out is None else m_out)
        if not ok:
            return None
        return np.stack(ins), np.stack(outs), np.array(given, dtype=bool)

    def uniform(
        self,
        kind: str,
        spec: S.KeyedChannel,
        t: FloatArray,
        v: FloatArray,
        m_in: FloatArray,
        m_out: FloatArray,
        given: np.ndarray,
        extrap: Any,
    ) -> curves.Curve:
        """One library curve for the whole channel."""
        if kind in ("step", "constant"):
            return curves.step(t, v, extrapolation=extrap)
        if kind == "linear":
            return curves.linear(t, v, extrapolation=extrap)
        if kind == "hermite":
            m_in, m_out = _fill_tangents(t, v, m_in, m_out, given)
            return curves.hermite(t, v, in_tangents=m_in, out_tangents=m_out, extrapolation=extrap)
        if kind == "cubic_spline":
            return curves.cubic_spline(t, v, bc=spec.bc, extrapolation=extrap)
        if kind == "catmull_rom":
            return curves.catmull_rom(t, v, extrapolation=extrap)
        if kind == "cardinal":
            tension = 0.5 if spec.tension is None else spec.tension
            return curves.cardinal(t, v, tension=tension, extrapolation=extrap)
        if kind == "kochanek_bartels":
            return curves.kochanek_bartels(
                t,
                v,
                tension=spec.tension or 0.0,
                continuity=spec.continuity,
                bias=spec.bias,
                extrapolation=extrap,
            )
        if kind == "monotone":
            return curves.monotone(t, v, extrapolation=extrap)
        if kind == "lagrange":
            return curves.lagrange(t, v, extrapolation=extrap)
        if kind == "slerp":
            return curves.slerp(t, v, extrapolation=extrap)
        assert kind == "squad", kind
        return curves.squad(t, v, extrapolation=extrap)

    def fcurve(
        self,
        spec: S.KeyedChannel,
        keys: Sequence[S.KeySpec],
        kinds: Sequence[str],
        t: FloatArray,
        v: FloatArray,
        m_in: FloatArray,
        m_out: FloatArray,
        given: np.ndarray,
        extrap: Any,
        kpath: Sequence[DataPath],
        factor: float,
    ) -> curves.Curve | None:
        """A Blender F-curve: per-key kinds; hermite-like segments become Bézier ones."""
        n = t.shape[0]
        if "lagrange" in kinds[:-1]:
            self.add(
                (*kpath[0][:-2], "interpolation"),
                "lagrange is one polynomial through all the keys: it cannot be mixed with other "
                "interpolations or with Blender key fields",
            )
            return None
        family: dict[str, tuple[FloatArray, FloatArray]] = {}

        def slopes(kind: str, i: int) -> tuple[FloatArray, FloatArray]:
            """(in, out) slope at key i for a hermite-like kind."""
            if kind == "hermite":
                fin, fout = _fill_tangents(t, v, m_in, m_out, given)
                return fin[i], fout[i]
            if kind not in family:
                c = self.uniform(kind, spec, t, v, m_in, m_out, given, "constant")
                assert isinstance(c, curves.PiecewiseCubic)
                family[kind] = (np.asarray(c.in_tangents), np.asarray(c.out_tangents))
            fi, fo = family[kind]
            return fi[i], fo[i]

        def handle(i: int, m: FloatArray, side: int, h: float) -> FloatArray:
            pt = np.empty((*v.shape[1:], 2)) if v.ndim > 1 else np.empty(2)
            pt[..., 0] = t[i] + side * h / 3.0
            pt[..., 1] = v[i] + side * m * h / 3.0
            return pt

        start = self.count()
        out: list[dict[str, Any]] = []
        for i, k in enumerate(keys):
            kind = kinds[i]
            name = "constant" if kind == "step" else ("bezier" if kind in _FAMILY else kind)
            entry: dict[str, Any] = {"time": float(t[i]), "value": v[i], "interpolation": name}
            for f in ("easing", "back", "amplitude", "period"):
                if getattr(k, f) is not None:
                    entry[f] = getattr(k, f)
            for side in ("left", "right"):
                point = getattr(k, f"handle_{side}")
                htype = getattr(k, f"handle_{side}_type")
                if point is not None:
                    p = np.array(point, dtype=np.float64)
                    p[..., 1] *= factor
                    entry[f"handle_{side}"] = p
                    entry[f"handle_{side}_type"] = htype or "free"
                elif htype is not None:
                    if htype in ("free", "aligned"):
                        self.add(
                            (*kpath[i], f"handle_{side}"),
                            f"a {htype!r} handle needs its point: handle_{side}: [time, value]",
                        )
                    entry[f"handle_{side}_type"] = htype
            # handles from slopes: the key's own segment (right) and the one before (left);
            # a handle written in the file wins over a slope computed or taken from the
            # other side, not over a tangent written for the same side
            seg_right = kind if i < n - 1 else None
            seg_left = kinds[i - 1] if i > 0 else None
            h_right = float(t[i + 1] - t[i]) if i < n - 1 else float(t[i] - t[i - 1]) if i else 1.0
            h_left = float(t[i] - t[i - 1]) if i > 0 else h_right
            explicit = {
                "left": k.tangent is not None or k.in_tangent is not None,
                "right": k.tangent is not None or k.out_tangent is not None,
            }
            for side, seg, sign, h in (
                ("right", seg_right, 1, h_right),
                ("left", seg_left, -1, h_left),
            ):
                slope: FloatArray | None = None
                if seg in _FAMILY:
                    s_in, s_out = slopes(seg, i)
                    slope = s_out if side == "right" else s_in
                elif seg == "bezier" and given[i]:
                    slope = m_out[i] if side == "right" else m_in[i]
                if slope is None:
                    continue
                if f"handle_{side}" in entry:
                    if explicit[side]:
                        field = "in_tangent" if side == "left" else "out_tangent"
                        self.add(
                            (*kpath[i], f"handle_{side}"),
                            f"give handle_{side} or a tangent ({field}) for this side of the "
                            "key, not both",
                        )
                    continue
                entry[f"handle_{side}"] = handle(i, slope, sign, h)
                entry[f"handle_{side}_type"] = "free"
            out.append(entry)
        if self.count() > start:
            return None
        # segments converted from hermite-like kinds are exact cubics: evaluate them in
        # double precision; pure Blender-style keys are evaluated as Blender does (float32)
        converted = any(kind in _FAMILY for kind in kinds)
        precision = "float64" if converted else "blender"
        return curves.fcurve(
            out, extrapolation=extrap, smoothing=spec.smoothing, precision=precision
        )

    # ---------------------------------------------------------------- modifiers
    def modifiers(
        self,
        mods: Sequence[Any],
        path: DataPath,
        chans: dict[str, Channel],
        slots: dict[str, Slot],
        owner: str,
        base: Mapping[str, FloatArray] | None = None,
    ) -> None:
        """Apply the modifiers, in order, to ``chans`` (property -> channel), in place."""
        kinds = list(type(mods[0]).model_fields) if mods else []
        for j, m in enumerate(mods):
            mp = (*path, j)
            given = [name for name in kinds if getattr(m, name) is not None]
            if len(given) != 1:
                self.add(
                    mp,
                    f"expected one modifier per entry, one of {', '.join(kinds)}; found "
                    f"{', '.join(given) or 'none'}",
                )
                continue
            kind = given[0]
            spec = getattr(m, kind)
            kp = (*mp, kind)
            try:
                if kind == "squash_stretch":
                    self.squash(spec, kp, chans, base or {})
                elif kind in ("anticipation", "follow_through"):
                    target = spec.channel
                    if target not in chans:
                        self.add(
                            (*kp, "channel"),
                            f"unknown channel {target!r}{_suggest(target, list(chans))}; the "
                            f"{owner}'s channels: {_known(list(chans))}",
                        )
                        continue
                    if slots.get(target, SCALAR).kind == "rotation":
                        self.add((*kp, "channel"), f"{kind} moves values, not rotations")
                        continue
                    if kind == "anticipation":
                        chans[target] = anticipation(
                            chans[target], spec.start, spec.end, spec.amount, spec.duration
                        )
                    else:
                        chans[target] = follow_through(
                            chans[target],
                            spec.start,
                            spec.end,
                            spec.amount,
                            spec.duration,
                            spec.bounces,
                            spec.damping,
                        )
                else:
                    self.timing(spec, kp, chans, owner)
            except InputError as exc:
                self.add(kp, str(exc))

    def squash(
        self,
        spec: S.SquashStretchSpec,
        path: DataPath,
        chans: dict[str, Channel],
        base: Mapping[str, FloatArray],
    ) -> None:
        motion = spec.motion
        allowed = ["position", "position.x", "position.y", "position.z"]
        if motion not in allowed:
            self.add(
                (*path, "motion"),
                f"unknown motion {motion!r}{_suggest(motion, allowed)}; known: "
                f"{', '.join(allowed)}",
            )
            return
        if motion == "position":
            if not any(k in chans for k in allowed):
                self.add(
                    path, "the object's position is not animated: nothing to squash or stretch"
                )
                return
            driver = self.assembled(chans, "position", base["position"])
        else:
            if motion not in chans:
                self.add(
                    (*path, "motion"), f"{motion} is not animated: nothing to squash or stretch"
                )
                return
            driver = chans[motion]
        chans["stretch"] = squash_stretch(
            driver,
            strength=spec.strength,
            reference_speed=spec.reference_speed,
            up=spec.up,
            ground=spec.ground,
            contact=spec.contact,
        )

    def assembled(self, chans: Mapping[str, Channel], prop: str, base: FloatArray) -> Channel:
        whole = chans.get(prop) or Constant(base)
        parts = {
            i: chans[f"{prop}.{c}"]
            for i, c in enumerate(_COMPONENTS[prop])
            if f"{prop}.{c}" in chans
        }
        return Assembled(whole, parts, len(base)) if parts else whole

    def timing(
        self, spec: S.TimingSpec, path: DataPath, chans: dict[str, Channel], owner: str
    ) -> None:
        chosen = [n for n in ("hold", "ease", "retime_keys") if getattr(spec, n) is not None]
        if len(chosen) != 1:
            self.add(
                path,
                f"expected one of hold, ease, retime_keys; found {', '.join(chosen) or 'none'}",
            )
            return
        if spec.channel is not None and spec.channel not in chans:
            self.add(
                (*path, "channel"),
                f"unknown channel {spec.channel!r}{_suggest(spec.channel, list(chans))}; the "
                f"{owner}'s channels: {_known(list(chans))}",
            )
            return
        targets = [spec.channel] if spec.channel is not None else list(chans)
        if not targets:
            self.add(path, f"the {owner} has no channels to retime")
            return
        for name in targets:
            c = chans[name]
            if spec.hold is not None:
                chans[name] = hold(c, spec.hold.time, spec.hold.duration)
            elif spec.ease is not None:
                e = spec.ease
                chans[name] = ease_between(c, e.start, e.end, mode=e.mode, kind=e.kind)
            else:
                r = spec.retime_keys
                assert r is not None
                charts = None
                if r.charts is not None:
                    charts = [
                        timing_chart(x.inbetweens, x.spacing, x.mode)
                        if isinstance(x, S.ChartSpec)
                        else x
                        for x in r.charts
                    ]
                chans[name] = retime_keys(c, r.key_times, r.new_times, charts)

    # ---------------------------------------------------------------- objects
    def dimensions(
        self, shape: str, size: float | list[float] | None, path: DataPath
    ) -> dict[str, Any]:
        p = (*path, "size")
        defaults: dict[str, dict[str, Any]] = {
            "sphere": {"radius": 0.5},
            "box": {"size": 1.0},
            "cylinder": {"radius": 0.5, "height": 1.0},
            "capsule": {"radius": 0.25, "length": 1.0},
            "plane": {"size": 1.0},
            "lamp": {"scale": 1.0},
        }
        dims = dict(defaults[shape])
        if size is None:
            return dims
        values = size if isinstance(size, list) else [size]
        forms = {
            "sphere": ((1,), "a radius"),
            "box": ((1, 3), "an edge length or [x, y, z]"),
            "cylinder": ((1, 2), "a radius or [radius, height]"),
            "capsule": ((1, 2), "a radius or [radius, length]"),
            "plane": ((1, 2), "an edge length or [x, z]"),
            "lamp": ((1,), "a scale"),
        }
        counts, words = forms[shape]
        if len(values) not in counts or (isinstance(size, list) and len(values) == 1):
            self.add(p, f"a {shape}'s size is {words}; found {_found(size)}")
            return dims
        for j, x in enumerate(values):
            least_zero = shape == "capsule" and j == 1
            if not (x >= 0.0 if least_zero else x > 0.0):
                where = p if len(values) == 1 else (*p, j)
                self.add(
                    where,
                    f"expected a {'length >= 0' if least_zero else 'positive length'}, found {x:g}",
                )
                return dims
        if shape in ("box", "plane"):
            dims["size"] = values[0] if len(values) == 1 else tuple(values)
        elif shape == "sphere":
            dims["radius"] = values[0]
        elif shape == "lamp":
            dims["scale"] = values[0]
        else:
            dims["radius"] = values[0]
            if len(values) == 2:
                dims["height" if shape == "cylinder" else "length"] = values[1]
        return dims

    def scene_object(self, i: int, spec: S.ObjectSpec, seen: dict[str, int]) -> SceneObject | None:
        path: DataPath = ("objects", i)
        name = spec.name
        duplicate = name in seen
        if duplicate:
            self.add(
                (*path, "name"), f"duplicate object name {name!r} (also objects[{seen[name]}])"
            )
        else:
            seen[name] = i
        curves_before = dict(self.curves)
        dims = self.dimensions(spec.shape, spec.size, path)
        color = self.color(spec.color, (*path, "color")) or _DEFAULT_COLOR
        tr = spec.transform
        rotation = self.quaternion(tr.rotation, (*path, "transform", "rotation"))
        scale = np.full(3, tr.scale) if isinstance(tr.scale, float | int) else np.array(tr.scale)
        base = {
            "position": np.array(tr.position, dtype=np.float64),
            "rotation": rotation,
            "scale": scale,
            "color": np.array(color),
            "visibility": np.array(1.0 if spec.visible else 0.0),
        }
        chans, slots, origins = self.channel_table(
            spec.channels, (*path, "channels"), OBJECT_SLOTS, f"objects/{name}", "object property"
        )
        self.modifiers(spec.modifiers, (*path, "modifiers"), chans, slots, "object", base)
        for j, m in enumerate(spec.modifiers):
            for kind in ("squash_stretch", "anticipation", "follow_through", "timing"):
                if getattr(m, kind) is not None:
                    target = getattr(getattr(m, kind), "channel", None) or kind
                    origins.setdefault(
                        "stretch" if kind == "squash_stretch" else target, (*path, "modifiers", j)
                    )
        if duplicate:  # checked, not bound
            self.curves = curves_before
            return None
        paths: dict[str, str] = {}
        for prop in ("position", "rotation", "scale", "color", "visibility"):
            cp = f"objects/{name}/{prop}"
            self.bind(cp, chans.get(prop) or Constant(base[prop]), origins.get(prop, path))
            paths[prop] = cp
            for c in _COMPONENTS.get(prop, ""):
                key = f"{prop}.{c}"
                if key in chans:
                    self.bind(f"objects/{name}/{key}", chans[key], origins[key])
        if "stretch" in chans:
            paths["stretch"] = f"objects/{name}/stretch"
            self.bind(paths["stretch"], chans["stretch"], origins.get("stretch", path))
        return SceneObject(
            name,
            spec.shape,
            dims,
            color,
            base["position"],
            rotation,
            scale,
            spec.visible,
            spec.shadow,
            paths,
            np.array(tr.offset, dtype=np.float64),
        )

    def channel_table(
        self,
        specs: Mapping[str, Any],
        path: DataPath,
        table: Mapping[str, Slot],
        prefix: str,
        what: str,
        check_only: bool = False,
    ) -> tuple[dict[str, Channel], dict[str, Slot], dict[str, DataPath]]:
        """Channels by name (``what`` names the kind of name, e.g. "object property")."""
        chans: dict[str, Channel] = {}
        slots: dict[str, Slot] = {}
        origins: dict[str, DataPath] = {}
        for key, cspec in specs.items():
            cp = (*path, key)
            slot = table.get(key)
            if slot is None:
                known = list(table)
                named = what.format(repr(key)) if "{}" in what else f"{what} {key!r}"
                self.add(cp, f"unknown {named}{_suggest(key, known)}; known: {_known(known)}")
                continue
            if check_only:
                try:
                    cspec = _CHANNEL_ADAPTER.validate_python(cspec)
                except ValidationError:
                    continue  # reported with the rest of the document
            c = self.channel(cspec, cp, slot, None if check_only else f"{prefix}/{key}")
            if c is not None:
                chans[key], slots[key], origins[key] = c, slot, cp
        return chans, slots, origins

    def salvage_channels(
        self, item: object, path: DataPath, table: Mapping[str, Slot], what: str
    ) -> None:
        """Check the channels of a part that failed validation, for their own problems."""
        if isinstance(item, dict) and isinstance(item.get("channels"), dict):
            self.channel_table(item["channels"], (*path, "channels"), table, "", what, True)

    # --------------------------------------------------------------- camera
    def camera(self, spec: S.CameraSpec) -> CameraSettings:
        path: DataPath = ("camera",)
        pos = np.array(spec.position)
        look = np.array(spec.look_at)
        up = np.array(spec.up)
        fov = math.radians(spec.fov)
        if not np.linalg.norm(up) > 0.0:
            self.add((*path, "up"), "expected a non-zero direction, found 0 0 0")
        chans, _, origins = self.channel_table(
            spec.channels, (*path, "channels"), CAMERA_SLOTS, "camera", "camera property"
        )
        if not chans and np.allclose(pos, look):
            self.add(
                (*path, "look_at"), "the camera looks at its own position: expected another point"
            )
        base = {"position": pos, "look_at": look, "fov": np.array(fov)}
        for prop in ("position", "look_at", "fov"):
            self.bind(
                f"camera/{prop}", chans.get(prop) or Constant(base[prop]), origins.get(prop, path)
            )
            for c in _COMPONENTS.get(prop, ""):
                key = f"{prop}.{c}"
                if key in chans:
                    self.bind(f"camera/{key}", chans[key], origins[key])
        return CameraSettings(
            pos, look, up, fov, spec.projection, spec.height, spec.near, tuple(chans)
        )

    # ------------------------------------------------------------- skeletons
    def file_ref(
        self, value: str, path: DataPath, suffixes: Sequence[str], kind: str
    ) -> Path | None:
        """A referenced file, resolved safely against the scene's folder, or None."""
        if "\x00" in value or not value.strip():
            self.add(path, f"expected a {kind} file name, found {value!r}")
            return None
        given = Path(value)
        candidate = given if given.is_absolute() else self.base_dir / given
        try:
            resolved = candidate.resolve(strict=True)
        except (OSError, RuntimeError):
            self.add(path, f"{kind} file not found: {value!r} (looked for {candidate})")
            return None
        if not self.allow_outside:
            root = self.base_dir.resolve()
            if not resolved.is_relative_to(root):
                self.add(
                    path,
                    f"{value!r} is outside the scene's folder {root}, which is not allowed here",
                )
                return None
        try:
            info = resolved.stat()
        except OSError as exc:
            self.add(path, f"cannot read {value!r}: {exc.strerror}")
            return None
        if not stat.S_ISREG(info.st_mode):
            self.add(path, f"{value!r} is not a regular file")
            return None
        if info.st_size > MAX_FILE_BYTES:
            self.add(
                path, f"{value!r} is too large: {info.st_size} bytes, at most {MAX_FILE_BYTES}"
            )
            return None
        if resolved.suffix.lower() not in suffixes:
            self.add(path, f"expected a {kind} file ({', '.join(suffixes)}), found {value!r}")
            return None
        return resolved

    def joint_type(self, js: S.JointSpec, path: DataPath) -> JointType | None:
        needs = {
            "revolute": ("axis",),
            "prismatic": ("axis",),
            "universal": ("axis1", "axis2"),
        }.get(js.type, ())
        takes = set(needs) | ({"order"} if js.type in ("ball", "free") else set())
        ok = True
        for f in ("axis", "axis1", "axis2", "order"):
            if getattr(js, f) is not None and f not in takes:
                self.add((*path, f), f"a {js.type} joint takes no {f}")
                ok = False
        for f in needs:
            if getattr(js, f) is None:
                self.add((*path, f), f"a {js.type} joint needs its {f}")
                ok = False
        if not ok:
            return None
        try:
            if js.type == "revolute":
                return Revolute(tuple(js.axis or ()))  # type: ignore[arg-type]
            if js.type == "prismatic":
                return Prismatic(tuple(js.axis or ()))  # type: ignore[arg-type]
            if js.type == "universal":
                return Universal(tuple(js.axis1 or ()), tuple(js.axis2 or ()))  # type: ignore[arg-type]
            if js.type == "ball":
                return Ball(js.order or "ZXY")
            if js.type == "free":
                return Free(js.order or "ZYX")
            if js.type == "ball_exp":
                return BallExp()
            return Fixed()
        except InputError as exc:
            self.add(path, str(exc))
            return None

    def inline_skeleton(self, joints: Sequence[S.JointSpec], path: DataPath) -> Skeleton | None:
        start = self.count()
        names: dict[str, int] = {}
        for k, js in enumerate(joints):
            if js.name in names:
                self.add(
                    (*path, k, "name"),
                    f"duplicate joint name {js.name!r} (also joints[{names[js.name]}])",
                )
            else:
                names[js.name] = k
        builder = SkeletonBuilder()
        for k, js in enumerate(joints):
            jp = (*path, k)
            if js.parent is not None and js.parent not in names:
                self.add(
                    (*jp, "parent"),
                    f"unknown parent {js.parent!r}{_suggest(js.parent, list(names))}; "
                    f"known joints: {_known(list(names))}",
                )
            jt = self.joint_type(js, jp)
            if jt is None or self.count() > start:
                continue
            try:
                builder.add(
                    js.name,
                    jt,
                    parent=js.parent,
                    offset=js.offset,
                    lower=js.lower,
                    upper=js.upper,
                    rest=js.rest,
                )
            except InputError as exc:
                self.add(jp, str(exc))
        if self.count() > start:
            return None
        if not joints:
            self.add(path, "expected at least one joint")
            return None
        try:
            return builder.build()
        except InputError as exc:
            self.add(path, str(exc))
            return None

    def target(self, value: Any, path: DataPath, slot: Slot, clip_path: str) -> Channel | None:
        if isinstance(value, list):
            v = self.value(value, path, slot)
            return None if v is None else Constant(v)
        return self.channel(value, path, slot, clip_path)

    def skeleton(self, i: int, spec: S.SkeletonSpec, seen: dict[str, int]) -> SceneSkeleton | None:
        path: DataPath = ("skeletons", i)
        name = spec.name
        if name in seen:
            self.add(
                (*path, "name"), f"duplicate skeleton name {name!r} (also skeletons[{seen[name]}])"
            )
            return None
        seen[name] = i
        sources = [s for s in ("bvh", "urdf", "joints") if getattr(spec, s) is not None]
        if len(sources) != 1:
            self.add(
                path,
                "expected one of bvh (a file), urdf (a file) or joints (written inline); found "
                + (", ".join(sources) if sources else "none"),
            )
            return None
        source = sources[0]
        sk: Skeleton | None = None
        file: Path | None = None
        motion: Motion | None = None
        if source == "joints":
            sk = self.inline_skeleton(spec.joints or [], (*path, "joints"))
        else:
            ref = spec.bvh if source == "bvh" else spec.urdf
            assert ref is not None
            suffixes = (".bvh",) if source == "bvh" else (".urdf", ".xml")
            file = self.file_ref(ref, (*path, source), suffixes, source.upper())
            if file is not None:
                try:
                    if source == "bvh":
                        from animkit.io.bvh import load_bvh

                        motion = load_bvh(file, position_channels=spec.position_channels)
                        sk = motion.skeleton
                    else:
                        from animkit.io.urdf import load_urdf

                        sk = load_urdf(file)
                except (InputError, OSError) as exc:
                    self.add((*path, source), str(exc))
        if sk is None:
            return None
        params = list(sk.param_names)
        bad = [p for p in params if "/" in p]
        if bad:
            self.add(path, f"parameter names with '/' cannot be bound in a scene: {_known(bad)}")
            return None
        table = dict.fromkeys(params, SCALAR)
        chans, slots, origins = self.channel_table(
            spec.channels,
            (*path, "channels"),
            table,
            f"skeletons/{name}",
            f"parameter {{}} of skeleton {name!r}",
        )
        if motion is not None and spec.motion and motion.num_frames > 0:
            times = motion.times
            self.note_time(float(times[-1]))
            for col, pname in enumerate(params):
                if pname not in chans:
                    chans[pname] = curves.linear(times, motion.params[:, col])
                    slots[pname] = SCALAR
                    origins[pname] = (*path, source)
        self.modifiers(spec.modifiers, (*path, "modifiers"), chans, slots, "skeleton")
        for j, m in enumerate(spec.modifiers):
            for kind in ("anticipation", "follow_through", "timing"):
                sub = getattr(m, kind)
                if sub is not None and getattr(sub, "channel", None):
                    origins.setdefault(sub.channel, (*path, "modifiers", j))
        paths = {}
        for p, c in chans.items():
            paths[p] = f"skeletons/{name}/{p}"
            self.bind(paths[p], c, origins[p])
        ik = self.ik(spec, path, sk)
        return SceneSkeleton(name, sk, source, file, motion, tuple(ik), spec.ik_method, paths)

    def ik(self, spec: S.SkeletonSpec, path: DataPath, sk: Skeleton) -> list[IKConstraintSpec]:
        out: list[IKConstraintSpec] = []
        joints = list(sk.joint_names)
        name = spec.name
        for j, entry in enumerate(spec.ik):
            ep = (*path, "ik", j)
            given = [
                k for k in ("position", "orientation", "pose") if getattr(entry, k) is not None
            ]
            if len(given) != 1:
                self.add(
                    ep,
                    "expected one of position, orientation, pose; found "
                    f"{', '.join(given) or 'none'}",
                )
                continue
            kind = given[0]
            c = getattr(entry, kind)
            kp = (*ep, kind)
            if c.joint not in joints:
                self.add(
                    (*kp, "joint"),
                    f"unknown joint {c.joint!r} of skeleton {name!r}{_suggest(c.joint, joints)}; "
                    f"known: {_known(joints)}",
                )
                continue
            if "/" in c.joint:
                self.add((*kp, "joint"), "joint names with '/' cannot carry IK targets in a scene")
                continue
            pos_path = ori_path = None
            ok = True
            if kind == "position":
                wanted = [("position", "target", c.target, VECTOR3)]
            elif kind == "orientation":
                wanted = [("orientation", "target", c.target, ROTATION)]
            else:
                wanted = [
                    ("position", "position", c.position, VECTOR3),
                    ("orientation", "orientation", c.orientation, ROTATION),
                ]
            for prop, field, value, slot in wanted:
                cp = f"skeletons/{name}/ik/{c.joint}/{prop}"
                if cp in self.bindings:
                    self.add((*kp, "joint"), f"a second {prop} target for joint {c.joint!r}")
                    ok = False
                    continue
                chan = self.target(value, (*kp, field), slot, cp)
                if chan is None:
                    ok = False
                    continue
                self.bind(cp, chan, (*kp, field))
                if prop == "position":
                    pos_path = cp
                else:
                    ori_path = cp
            if ok:
                point = np.array(getattr(c, "point", [0.0, 0.0, 0.0]), dtype=np.float64)
                out.append(IKConstraintSpec(kind, c.joint, point, c.weight, pos_path, ori_path))
        return out

    # ---------------------------------------------------------------- render
    def render(self, spec: S.RenderSpec) -> RenderSettings:
        path: DataPath = ("render",)
        background = None
        if isinstance(spec.background, S.SkySpec):
            top = self.color(spec.background.top, (*path, "background", "top"))
            horizon = self.color(spec.background.horizon, (*path, "background", "horizon"))
            if top is not None and horizon is not None:
                background = (top, horizon)
        elif spec.background is not None:
            c = self.color(spec.background, (*path, "background"))
            background = None if c is None else (c, c)
        ground: GroundSettings | None
        if isinstance(spec.ground, S.GroundSpec):
            g = spec.ground
            colors = None
            if g.colors is not None:
                a = self.color(g.colors[0], (*path, "ground", "colors", 0))
                b = self.color(g.colors[1], (*path, "ground", "colors", 1))
                colors = (a, b) if a is not None and b is not None else None
            ground = GroundSettings(g.height, g.kind, g.tile, colors, g.shadow)
        else:
            ground = GroundSettings() if spec.ground else None
        onion: OnionSkinSettings | None
        if isinstance(spec.onion_skin, S.OnionSkinSpec):
            o = spec.onion_skin
            onion = OnionSkinSettings(
                o.before,
                o.after,
                o.step,
                o.opacity,
                self.color(o.tint_before, (*path, "onion_skin", "tint_before")),
                self.color(o.tint_after, (*path, "onion_skin", "tint_after")),
            )
        else:
            onion = OnionSkinSettings() if spec.onion_skin else None
        output = None
        if spec.output is not None:
            if "\x00" in spec.output or not spec.output.strip():
                self.add(
                    (*path, "output"), f"expected a file or folder name, found {spec.output!r}"
                )
            else:
                given = Path(spec.output)
                output = given if given.is_absolute() else self.base_dir / given
                if not self.allow_outside and not output.resolve().is_relative_to(
                    self.base_dir.resolve()
                ):
                    self.add((*path, "output"), f"{spec.output!r} is outside the scene's folder")
        return RenderSettings(
            (spec.size[0], spec.size[1]),
            spec.fps,
            background,
            ground,
            onion,
            output,
            spec.supersample,
        )

    # ---------------------------------------------------------------- checks
    def sample_check(self, times: FloatArray, first: int) -> None:
        """Sample every bound channel over the frame range: values must be finite."""
        for cpath, chan in self.bindings.items():
            origin = self.origins[cpath]
            try:
                v = np.asarray(chan.sample(times), dtype=np.float64)
            except ExpressionError as exc:
                self.add(origin, f"expression {exc.expression!r}: {exc.reason}")
                continue
            except InputError as exc:
                self.add(origin, str(exc))
                continue
            want = (*times.shape, *channel_shape(chan))
            if v.shape != want:  # a channel that breaks the protocol: not the user's doing
                raise InputError(
                    f"{format_path(origin)}: the channel gave values of shape {v.shape} for "
                    f"{times.shape[0]} times, expected {want}"
                )
            bad = ~np.isfinite(v.reshape(times.shape[0], -1)).all(axis=1)
            if bad.any():
                k = int(np.flatnonzero(bad)[0])
                self.add(origin, f"not a finite value at frame {first + k} (t = {times[k]:g} s)")
                continue
            if cpath == "camera/fov":
                out = (v <= 0.0) | (v >= math.pi)
                if out.any():
                    k = int(np.flatnonzero(out)[0])
                    self.add(
                        origin,
                        f"the field of view must stay between 0 and 180 degrees; at frame "
                        f"{first + k} it is {math.degrees(float(v[k])):g}",
                    )


def _fill_tangents(
    t: FloatArray, v: FloatArray, m_in: FloatArray, m_out: FloatArray, given: np.ndarray
) -> tuple[FloatArray, FloatArray]:
    """Hermite slopes: those given, Catmull-Rom slopes for keys without any."""
    if given.all():
        return m_in, m_out
    spline = curves.catmull_rom(t, v)
    assert isinstance(spline, curves.PiecewiseCubic)
    auto = np.array(spline.out_tangents)
    auto[-1] = np.asarray(spline.in_tangents)[-1]  # the slope arriving at the last key
    missing = ~given
    m_in, m_out = m_in.copy(), m_out.copy()
    m_in[missing] = auto[missing]
    m_out[missing] = auto[missing]
    return m_in, m_out


# ============================================================================ top level
def _salvage(b: _Builder, data: dict[str, Any]) -> tuple[Any, ...]:
    """The parts of a document that validate on their own (the rest was reported)."""

    def field(key: str, default: Any) -> tuple[Any, bool]:
        if key not in data:
            return default, True
        try:
            return getattr(S.SceneSpec.model_validate({key: data[key]}), key), True
        except ValidationError:
            return default, False

    fps, _ = field("fps", 24.0)
    frame_range, fr_ok = field("frame_range", None)
    camera = None
    if isinstance(data.get("camera"), dict):
        try:
            camera = S.CameraSpec.model_validate(data["camera"])
        except ValidationError:
            b.salvage_channels(data["camera"], ("camera",), CAMERA_SLOTS, "camera property")
    objects: list[tuple[int, S.ObjectSpec]] = []
    if isinstance(data.get("objects"), list):
        for i, item in enumerate(data["objects"]):
            try:
                objects.append((i, S.ObjectSpec.model_validate(item)))
            except ValidationError:
                b.salvage_channels(item, ("objects", i), OBJECT_SLOTS, "object property")
    skeletons: list[tuple[int, S.SkeletonSpec]] = []
    if isinstance(data.get("skeletons"), list):
        for i, item in enumerate(data["skeletons"]):
            with contextlib.suppress(ValidationError):
                skeletons.append((i, S.SkeletonSpec.model_validate(item)))
    render, _ = field("render", S.RenderSpec.model_validate({}))
    description, _ = field("description", None)
    return fps, frame_range, not fr_ok, camera, objects, skeletons, render, description


def build(
    data: Any,
    name: str,
    base_dir: Path,
    path: Path | None,
    line_of: Callable[[DataPath], int | None] | None,
    text_problems: Sequence[TextProblem],
    allow_outside: bool,
) -> Scene:
    """Validate scene data and build the :class:`Scene`, or raise one :class:`SceneError`."""
    b = _Builder(name, base_dir, allow_outside)
    for tp in text_problems:
        b.add(tp.path, tp.message, tp.line)
    if not isinstance(data, dict):
        b.add(
            (),
            "expected a mapping of scene fields (fps, frame_range, objects, ...), found "
            f"{_found(data)}",
            1,
        )
        _raise(b, name, line_of)
    # the validator's parse of the mutable document must not be altered later
    try:
        spec = S.SceneSpec.model_validate(data)
        parts: tuple[Any, ...] = (
            spec.fps,
            spec.frame_range,
            False,
            spec.camera,
            list(enumerate(spec.objects)),
            list(enumerate(spec.skeletons)),
            spec.render,
            spec.description,
        )
    except ValidationError as exc:
        for err in exc.errors():
            b.add(_clean(err["loc"]), _error_message(err))
        parts = _salvage(b, data)
    (
        fps,
        frame_range,
        fr_failed,
        camera_spec,
        object_specs,
        skeleton_specs,
        render_spec,
        description,
    ) = parts
    b.fps = float(fps)
    camera = b.camera(camera_spec) if camera_spec is not None else None
    seen: dict[str, int] = {}
    objects = {}
    for i, o in object_specs:
        so = b.scene_object(i, o, seen)
        if so is not None:
            objects[so.name] = so
    seen = {}
    skeletons = {}
    for i, s in skeleton_specs:
        ss = b.skeleton(i, s, seen)
        if ss is not None:
            skeletons[ss.name] = ss
    render = b.render(render_spec)
    first = last = 0
    if frame_range is None:
        if not fr_failed:
            if b.last_time is None:
                b.add(
                    ("frame_range",),
                    "missing: give [first, last] frames (nothing in the scene has keys or a "
                    "file's motion to take the range from)",
                )
            else:
                last = max(0, math.ceil(b.last_time * b.fps - 1e-6))
    else:
        first, last = frame_range
        if first > last:
            b.add(
                ("frame_range",),
                f"the first frame {first} is after the last frame {last}: expected "
                "[first, last] with first <= last",
            )
        elif last - first + 1 > MAX_FRAMES:
            b.add(("frame_range",), f"{last - first + 1} frames: at most {MAX_FRAMES}")
    if b.problems:
        _raise(b, name, line_of)
    try:
        clip = Clip(b.bindings)
    except InputError as exc:
        b.add((), str(exc))
        _raise(b, name, line_of)
    times = frame_times(first, last, b.fps)
    b.sample_check(times, first)
    if b.problems:
        _raise(b, name, line_of)
    return Scene(
        path=path,
        base_dir=base_dir,
        fps=b.fps,
        frame_range=(first, last),
        camera=camera,
        objects=objects,
        skeletons=skeletons,
        render=render,
        clip=clip,
        curves=b.curves,
        document=plain(data),
        description=description,
    )


def _raise(b: _Builder, name: str, line_of: Callable[[DataPath], int | None] | None) -> None:
    seen: set[tuple[DataPath, str]] = set()
    problems: list[tuple[int, int, Problem]] = []
    for order, (p, message, line) in enumerate(b.problems):
        if (p, message) in seen:
            continue
        seen.add((p, message))
        if line is None and line_of is not None:
            line = line_of(p)
        problems.append(
            (line if line is not None else 0, order, Problem(name, line, format_path(p), message))
        )
    problems.sort(key=lambda x: (x[0], x[1]))
    raise SceneError([p for _, _, p in problems])


# ================================================================================ saving
def plain(value: Any, depth: int = 0) -> Any:
    """A copy of ``value`` as plain JSON data (numpy arrays and numbers, tuples converted).

    Raises:
        InputError: on a value that has no JSON form, or nesting deeper than the limit.
    """
    if depth == 0:
        try:  # plain data already: json's C code copies it fastest
            return json.loads(json.dumps(value, allow_nan=False))
        except (TypeError, ValueError, RecursionError):
            pass
    if depth > MAX_DEPTH:
        raise InputError(f"scene: nested more than {MAX_DEPTH} levels deep (a cycle?)")
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise InputError(f"scene: mapping keys must be strings, found {k!r}")
            out[k] = plain(v, depth + 1)
        return out
    if isinstance(value, list | tuple):
        return [plain(v, depth + 1) for v in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist(), depth)
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, os.PathLike):
        return Path(value).as_posix()
    if value is None or isinstance(value, str | bool | int | float):
        return value
    raise InputError(f"scene: cannot write a {type(value).__name__} value ({value!r:.60})")


def rebase(data: dict[str, Any], old: Path, new: Path) -> None:
    """Rewrite the relative input file references of ``data`` (``bvh``, ``urdf``) from
    folder ``old`` to folder ``new`` (``render.output`` stays relative to the scene file)."""

    def move(ref: object) -> object:
        if not isinstance(ref, str) or Path(ref).is_absolute():
            return ref
        target = (old / ref).resolve()
        try:
            return Path(os.path.relpath(target, new.resolve())).as_posix()
        except ValueError:  # another drive
            return target.as_posix()

    for sk in data.get("skeletons") or []:
        if isinstance(sk, dict):
            for key in ("bvh", "urdf"):
                if key in sk:
                    sk[key] = move(sk[key])
