"""The modifiers of a scene: the principles of animation and retiming, applied in order."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Collection, Mapping, Sequence
from typing import Any

import numpy as np

from animkit.channels import (
    Channel,
    Constant,
    SquashStretch,
    anticipation,
    ease_between,
    follow_through,
    hold,
    retime_keys,
    squash_stretch,
    timing_chart,
)
from animkit.channels.adapters import Assembled
from animkit.errors import InputError
from animkit.io.scenefile import schema as S
from animkit.io.scenefile.context import COMPONENTS, SCALAR, Context, Section, Slot
from animkit.io.scenefile.messages import DataPath, known_list, suggest
from animkit.typing import FloatArray

__all__ = ["ModifierSection", "MotionDefaults", "squash_defaults"]


class ModifierSection(Section):
    """Applies an owner's modifiers to its channels (property -> channel), in place."""

    def __init__(self, ctx: Context) -> None:
        super().__init__(ctx)
        self.declared: set[str] = set()  # the channels the owner's file gives
        self.aliases: dict[str, str] = {}

    def apply(
        self,
        mods: Sequence[Any],
        path: DataPath,
        chans: dict[str, Channel],
        slots: dict[str, Slot],
        owner: str,
        base: Mapping[str, FloatArray] | None = None,
        declared: Collection[str] = (),
        aliases: Mapping[str, str] | None = None,
    ) -> None:
        """Apply the modifiers, in order, to ``chans`` (property -> channel), in place.

        ``declared`` names the channels the file gives: one of them missing from ``chans``
        failed (its problem is reported), so a modifier of it is skipped without another.
        ``aliases`` (alias -> name) are other names a modifier may give a channel by (a
        skeleton's parameter aliases).
        """
        self.declared = set(declared)
        self.aliases = dict(aliases or {})
        for j, m in enumerate(mods):
            mp = (*path, j)
            problem = m.not_one("one modifier per entry, one of")
            if problem is not None:
                self.add(mp, problem)
                continue
            kind, spec = m.given()[0]
            if kind == "secondary":
                continue  # needs the whole primary motion: applied by physics.py
            kp = (*mp, kind)
            try:
                if kind == "squash_stretch":
                    self.squash(spec, kp, chans, base or {})
                elif kind in ("anticipation", "follow_through"):
                    target = self.aliases.get(spec.channel, spec.channel)
                    if target not in chans and target in self.declared:
                        continue  # the channel's own problem is reported
                    if target not in chans:
                        self.add(
                            (*kp, "channel"),
                            f"unknown channel {target!r}{suggest(target, list(chans))}; the "
                            f"{owner}'s channels: {known_list(list(chans))}",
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
                f"unknown motion {motion!r}{suggest(motion, allowed)}; known: {', '.join(allowed)}",
            )
            return
        if not any(k in chans for k in allowed) and self.declared & set(allowed):
            return  # the motion's channels failed: their problems are reported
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
        given = (spec.reference_speed, spec.ground, spec.contact)
        fallback = tuple(g if g is not None else f for g, f in zip(given, _FALLBACK, strict=True))
        made = squash_stretch(  # the given values checked now, whatever the motion
            driver,
            strength=spec.strength,
            reference_speed=fallback[0],
            up=spec.up,
            ground=fallback[1],
            contact=fallback[2],
        )
        if all(v is not None for v in given):
            chans["stretch"] = made
            return
        span = self.ctx.frame_range
        if span is None and self.ctx.last_time is not None:
            span = (0, max(1, math.ceil(self.ctx.last_time * self.ctx.fps)))
        fps = self.ctx.fps
        chans["stretch"] = MotionDefaults(
            made, lambda: squash_defaults(driver, spec, span, fps, made)
        )

    def assembled(self, chans: Mapping[str, Channel], prop: str, base: FloatArray) -> Channel:
        whole = chans.get(prop) or Constant(base)
        parts = {
            i: chans[f"{prop}.{c}"]
            for i, c in enumerate(COMPONENTS[prop])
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
        channel = self.aliases.get(spec.channel, spec.channel) if spec.channel else spec.channel
        if channel is not None and channel not in chans:
            if channel in self.declared:
                return  # the channel's own problem is reported
            self.add(
                (*path, "channel"),
                f"unknown channel {spec.channel!r}{suggest(spec.channel, list(chans))}; the "
                f"{owner}'s channels: {known_list(list(chans))}",
            )
            return
        targets = [channel] if channel is not None else list(chans)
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


#: The library's defaults of (reference_speed, ground, contact), when the motion cannot tell.
_FALLBACK = (1.0, 0.0, 0.05)


class MotionDefaults(SquashStretch):
    """Squash and stretch whose unset reference speed, ground and contact are found from
    its motion (:func:`squash_defaults`) when first needed, not when the scene loads: a
    scene of many objects samples no motion for the ones it never plays. ``made`` is the
    same modifier with the fallback values; ``find`` gives the three values."""

    def __init__(self, made: SquashStretch, find: Callable[[], tuple[float, float, float]]):
        super().__init__(
            made.motion,
            made.scalar_motion,
            made.strength,
            made.reference_speed,
            made.up,
            made.ground,
            made.contact,
            made.step,
        )
        self._find = find

    @functools.cached_property
    def levels(self) -> tuple[float, float, float]:
        """``(reference_speed, ground, contact)``, found when first read, then kept."""
        return self._find()


def squash_defaults(
    driver: Channel,
    spec: S.SquashStretchSpec,
    span: tuple[int, int] | None,
    fps: float,
    made: SquashStretch,
) -> tuple[float, float, float]:
    """(reference_speed, ground, contact) as given, or from the motion over the frame range
    ``span`` at ``fps``: its top speed, its lowest height, and half again the height it
    covers in one frame at its fastest vertical speed (so the frame nearest each contact
    lies in the contact zone, however the bounce falls between frames). A value the motion
    cannot tell (no range, a sample refused or not finite) is ``made``'s (the fallback)."""
    out = [made.reference_speed, made.ground, made.contact]
    if span is None or span[1] <= span[0]:
        return out[0], out[1], out[2]
    per_frame = 16
    t = np.arange(span[0] * per_frame, span[1] * per_frame + 1) / (fps * per_frame)
    up = made.up
    try:
        p = np.asarray(driver.sample(t), dtype=np.float64)
    except InputError:
        return out[0], out[1], out[2]  # the channel's own problem is reported later
    if not np.isfinite(p).all():
        return out[0], out[1], out[2]
    with np.errstate(all="ignore"):
        pos = p[..., None] * up if p.ndim == 1 else p
        vel = np.gradient(pos, t, axis=0)
        height = pos @ up
        speed = float(np.linalg.norm(vel, axis=-1).max())
        vertical = float(np.abs(vel @ up).max())
    if spec.reference_speed is None and 0.0 < speed < math.inf:
        out[0] = speed
    if spec.ground is None and np.isfinite(height).all():  # the lowest, refined between
        dt = float(t[1] - t[0])
        at = float(t[int(np.argmin(height))])
        low = float(height.min())
        for _ in range(3):
            tt = np.linspace(at - dt, at + dt, 65)
            try:
                hh = np.asarray(driver.sample(tt), dtype=np.float64)
            except InputError:
                break
            with np.errstate(all="ignore"):
                hh = hh if hh.ndim == 1 else hh @ up
            if not np.isfinite(hh).all():
                break
            k = int(np.argmin(hh))
            at, dt, low = float(tt[k]), dt / 32.0, min(low, float(hh[k]))
        out[1] = low
    if spec.contact is None and 0.0 < 1.5 * vertical / fps < math.inf:
        out[2] = 1.5 * vertical / fps
    return out[0], out[1], out[2]
