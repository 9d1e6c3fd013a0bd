"""The channels of a scene: keys, expressions, constants and built-ins -> library channels.

A channel whose keys share one kind becomes that library curve; one that mixes kinds or
uses Blender's key fields becomes an F-curve, its Hermite-like segments written as Bézier
segments (:mod:`animkit.curves.hermite_bezier`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import TypeAdapter, ValidationError

from animkit import curves
from animkit._checks import direction
from animkit.channels import (
    Channel,
    Constant,
    ExpressionError,
    bouncing_ball,
    clock,
    expression,
)
from animkit.channels.adapters import AxisAngle, Scaled
from animkit.curves.hermite_bezier import bezier_handle, fill_tangents
from animkit.errors import InputError
from animkit.io.scenefile import schema as S
from animkit.io.scenefile.context import SCALAR, Section, Slot
from animkit.io.scenefile.messages import DataPath, format_path, known_list, suggest
from animkit.typing import FloatArray

__all__ = ["ChannelSection", "KeyArrays"]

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
    "period_frames",
)
#: Blender's default period of elastic easing, in frames (its time unit).
BLENDER_PERIOD_FRAMES = 4.1
_CHANNEL_ADAPTER: TypeAdapter[Any] = TypeAdapter(S.ChannelSpec)


@dataclass(frozen=True)
class KeyArrays:
    """A keyed channel's arrays: key times (K,) seconds, values (K,) or (K, D), in and out
    slopes per second (NaN where the file gives none) and which keys give them (K,) bool."""

    times: FloatArray
    values: FloatArray
    m_in: FloatArray
    m_out: FloatArray
    given: np.ndarray

    def filled(self) -> tuple[FloatArray, FloatArray]:
        """(in, out) slopes, the missing ones filled as :func:`fill_tangents` does."""
        return fill_tangents(self.times, self.values, self.m_in, self.m_out, self.given)


class ChannelSection(Section):
    """Builds channels for slots; every problem goes to the context."""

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
            axis = direction(spec.axis)  # its norm cannot overflow
            angle = self.param(spec.angle, (*path, "angle"))
            if axis is None:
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
                times.append(k.time if k.time is not None else float(k.frame or 0.0) / self.ctx.fps)
        known = [t for t in times if t is not None]
        if known:  # the frame range may come from these keys even if the channel fails
            self.note_time(max(known))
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
                    scale = 1.0 if field == "time" else self.ctx.fps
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
        arrays = KeyArrays(
            np.array(times, dtype=np.float64),
            np.stack([v for v in values if v is not None]) * factor,
            m_in * factor,
            m_out * factor,
            given,
        )
        extrap: Any = (
            spec.extrapolation if isinstance(spec.extrapolation, str) else tuple(spec.extrapolation)
        )
        self.note_time(float(arrays.times[-1]))
        curve: curves.Curve | None
        try:
            if not blender and len(set(kinds[:-1])) <= 1 and default not in _FCURVE_ONLY:
                curve = self.uniform(default, spec, arrays, extrap)
            else:
                curve = self.fcurve(spec, keys, kinds, arrays, extrap, kpath, factor)
        except InputError as exc:
            self.add(path, str(exc))
            return None
        if curve is None:
            return None
        if clip_path is not None:
            self.ctx.curves[clip_path] = curve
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
        self, kind: str, spec: S.KeyedChannel, arrays: KeyArrays, extrap: Any
    ) -> curves.Curve:
        """One library curve for the whole channel."""
        t, v = arrays.times, arrays.values
        if kind in ("step", "constant"):
            return curves.step(t, v, extrapolation=extrap)
        if kind == "linear":
            return curves.linear(t, v, extrapolation=extrap)
        if kind == "hermite":
            m_in, m_out = arrays.filled()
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
        arrays: KeyArrays,
        extrap: Any,
        kpath: Sequence[DataPath],
        factor: float,
    ) -> curves.Curve | None:
        """A Blender F-curve: per-key kinds; hermite-like segments become Bézier ones."""
        t, v = arrays.times, arrays.values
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
                fin, fout = arrays.filled()
                return fin[i], fout[i]
            if kind not in family:
                c = self.uniform(kind, spec, arrays, "constant")
                assert isinstance(c, curves.PiecewiseCubic)
                family[kind] = (np.asarray(c.in_tangents), np.asarray(c.out_tangents))
            fi, fo = family[kind]
            return fi[i], fo[i]

        start = self.count()
        out: list[dict[str, Any]] = []
        for i, k in enumerate(keys):
            kind = kinds[i]
            name = "constant" if kind == "step" else ("bezier" if kind in _FAMILY else kind)
            entry: dict[str, Any] = {"time": float(t[i]), "value": v[i], "interpolation": name}
            for f in ("easing", "back", "amplitude", "period"):
                if getattr(k, f) is not None:
                    entry[f] = getattr(k, f)
            if k.period is not None and k.period_frames is not None:
                self.add(kpath[i], "give period (seconds) or period_frames, not both")
            elif k.period_frames is not None:
                entry["period"] = k.period_frames / self.ctx.fps
            elif k.period is None and kind == "elastic":
                entry["period"] = BLENDER_PERIOD_FRAMES / self.ctx.fps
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
                elif seg == "bezier" and arrays.given[i]:
                    slope = arrays.m_out[i] if side == "right" else arrays.m_in[i]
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
                entry[f"handle_{side}"] = bezier_handle(float(t[i]), v[i], slope, sign * h)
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

    def table(
        self,
        specs: Mapping[str, Any],
        path: DataPath,
        table: Mapping[str, Slot],
        prefix: str,
        what: str,
        check_only: bool = False,
        aliases: Mapping[str, str] | None = None,
    ) -> tuple[dict[str, Channel], dict[str, Slot], dict[str, DataPath]]:
        """Channels by name (``what`` names the kind of name, e.g. "object property").

        ``aliases`` (alias -> name in ``table``): other names a channel may be given by (a
        skeleton's parameter aliases); the result is keyed by the names they stand for."""
        chans: dict[str, Channel] = {}
        slots: dict[str, Slot] = {}
        origins: dict[str, DataPath] = {}
        given: dict[str, str] = {}
        for given_key, cspec in specs.items():
            cp = (*path, given_key)
            key = given_key
            if aliases and key not in table:
                key = aliases.get(key, key)
            slot = table.get(key)
            if slot is None:
                known = list(table)
                named = what.format(repr(key)) if "{}" in what else f"{what} {key!r}"
                hint = suggest(key, [*known, *(aliases or ())])
                self.add(cp, f"unknown {named}{hint}; known: {known_list(known)}")
                continue
            if key in given:
                self.add(cp, f"binds {key!r}, which {given[key]!r} binds too: bind it once")
                continue
            given[key] = given_key
            if check_only:
                try:
                    cspec = _CHANNEL_ADAPTER.validate_python(cspec)
                except ValidationError:
                    continue  # reported with the rest of the document
            c = self.channel(cspec, cp, slot, None if check_only else f"{prefix}/{key}")
            if c is not None:
                chans[key], slots[key], origins[key] = c, slot, cp
        for key in specs:
            whole, dot, comp = key.partition(".")
            if dot and whole in specs and whole in table and table[whole].kind == "vector":
                self.ctx.warnings.append(
                    (
                        (*path, key),
                        f"overrides the {comp} of {whole}, which is bound too: the {comp} "
                        f"values of {whole} are not used (bind {whole} alone, or its "
                        "components one by one)",
                    )
                )
        return chans, slots, origins

    def salvage(self, item: object, path: DataPath, table: Mapping[str, Slot], what: str) -> None:
        """Check the channels of a part that failed validation, for their own problems."""
        if isinstance(item, dict) and isinstance(item.get("channels"), dict):
            self.table(item["channels"], (*path, "channels"), table, "", what, True)
