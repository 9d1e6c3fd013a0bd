"""The camera and the render settings of a scene, and the final check that every bound
channel is finite over the frame range."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from animkit._checks import direction
from animkit.channels import Constant, ExpressionError, channel_shape
from animkit.errors import InputError
from animkit.io.scenefile import schema as S
from animkit.io.scenefile.channels import ChannelSection
from animkit.io.scenefile.context import CAMERA_SLOTS, COMPONENTS, Context, Section
from animkit.io.scenefile.messages import DataPath, format_path, unusable_file_name
from animkit.io.scenefile.settings import (
    CameraSettings,
    FloatArray,
    GroundSettings,
    OnionSkinSettings,
    RenderSettings,
)

__all__ = ["CameraSection"]


class CameraSection(Section):
    """Builds the camera and the render settings; checks the sampled channels."""

    def __init__(self, ctx: Context, channels: ChannelSection) -> None:
        super().__init__(ctx)
        self.channels = channels

    def camera(self, spec: S.CameraSpec) -> CameraSettings:
        path: DataPath = ("camera",)
        pos = np.array(spec.position)
        look = np.array(spec.look_at)
        scaled = direction(spec.up)  # the basis built on it cannot overflow
        up = np.array(spec.up, dtype=np.float64) if scaled is None else scaled
        fov = math.radians(spec.fov)
        if scaled is None:
            self.add((*path, "up"), "expected a non-zero direction, found 0 0 0")
        chans, _, origins = self.channels.table(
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
            for c in COMPONENTS.get(prop, ""):
                key = f"{prop}.{c}"
                if key in chans:
                    self.bind(f"camera/{key}", chans[key], origins[key])
        return CameraSettings(
            pos, look, up, fov, spec.projection, spec.height, spec.near, tuple(chans)
        )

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
            if unusable_file_name(spec.output):
                self.add(
                    (*path, "output"), f"expected a file or folder name, found {spec.output!r}"
                )
            else:
                given = Path(spec.output)
                output = given if given.is_absolute() else self.ctx.base_dir / given
                if not self.ctx.allow_outside and not output.resolve().is_relative_to(
                    self.ctx.base_dir.resolve()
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
        for cpath, chan in self.ctx.bindings.items():
            origin = self.ctx.origins[cpath]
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
