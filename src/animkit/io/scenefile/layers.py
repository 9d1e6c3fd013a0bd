"""Building a scene's layers: ``layers:`` on the scene and on its skeletons.

A scene layer binds channels by clip path (``objects/ball/position.y``, ``camera/fov``,
``skeletons/walker/LeftKnee.x``); a skeleton's layer by parameter name. Each layer has a
``mode`` (override or additive), a ``weight`` (a number or a channel), ``mute`` and
``solo``: when a layer of a scope (the scene, or one skeleton) is solo, only the solo
layers of that scope play. The scene's own channels are always the bottom of the stack.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from animkit.channels import Channel, Clip, Constant
from animkit.curves import Curve
from animkit.errors import InputError
from animkit.io.scenefile import schema as S
from animkit.io.scenefile.channels import ChannelSection
from animkit.io.scenefile.context import (
    CAMERA_SLOTS,
    OBJECT_SLOTS,
    SCALAR,
    Context,
    Section,
    Slot,
)
from animkit.io.scenefile.evaluate import SceneLayer
from animkit.io.scenefile.messages import DataPath, known_list, suggest
from animkit.io.scenefile.settings import SceneObject, SceneSkeleton

__all__ = ["LayerSection"]


class LayerSection(Section):
    """Builds the layers; :meth:`layers` returns them bottom first."""

    def __init__(self, ctx: Context, channels: ChannelSection) -> None:
        super().__init__(ctx)
        self.channels = channels
        #: (skeleton, parameter) pairs a layer drives that the scene's own channels do not
        self.unbound: list[tuple[str, str]] = []

    def slot_of(
        self,
        key: str,
        path: DataPath,
        objects: Mapping[str, SceneObject],
        skeletons: Mapping[str, SceneSkeleton],
        camera: bool,
    ) -> Slot | None:
        """The slot a scene layer's clip path drives, or None (problem added)."""
        parts = key.split("/")
        root = parts[0]
        if root == "objects" and len(parts) == 3:
            name, prop = parts[1], parts[2]
            if name not in objects:
                known = list(objects)
                self.add(
                    path,
                    f"unknown object {name!r}{suggest(name, known)}; known objects: "
                    f"{known_list(known)}",
                )
                return None
            slot = OBJECT_SLOTS.get(prop)
            if slot is None:
                known = list(OBJECT_SLOTS)
                self.add(path, f"unknown object property {prop!r}; known: {known_list(known)}")
            return slot
        if root == "camera" and len(parts) == 2:
            if not camera:
                self.add(path, "the scene has no camera")
                return None
            slot = CAMERA_SLOTS.get(parts[1])
            if slot is None:
                known = list(CAMERA_SLOTS)
                self.add(path, f"unknown camera property {parts[1]!r}; known: {known_list(known)}")
            return slot
        if root == "skeletons" and len(parts) == 3:
            name, param = parts[1], parts[2]
            if name not in skeletons:
                known = list(skeletons)
                self.add(
                    path,
                    f"unknown skeleton {name!r}{suggest(name, known)}; known skeletons: "
                    f"{known_list(known)}",
                )
                return None
            return self.param_slot(param, path, skeletons[name])
        self.add(
            path,
            "expected a clip path: objects/<name>/<property>, camera/<property> or "
            f"skeletons/<name>/<parameter>; found {key!r}",
        )
        return None

    def param_slot(self, param: str, path: DataPath, entry: SceneSkeleton) -> Slot | None:
        names = list(entry.skeleton.param_names)
        if param not in names:
            self.add(
                path,
                f"unknown parameter {param!r} of skeleton {entry.name!r}{suggest(param, names)}; "
                f"known: {known_list(names)}",
            )
            return None
        return SCALAR

    def layer(
        self,
        spec: S.LayerSpec,
        path: DataPath,
        scope: str,
        keys: Sequence[tuple[str, str, Slot | None]],
    ) -> SceneLayer | None:
        """One layer: ``keys`` are (file key, clip path, slot) of its channels."""
        before = self.count()
        weight = self.channels.param(spec.weight, (*path, "weight"))
        if isinstance(weight, float) and spec.mode == "override" and not 0.0 <= weight <= 1.0:
            self.add((*path, "weight"), f"an override weight lies in [0, 1]; found {weight:g}")
        bindings: dict[str, Channel] = {}
        curves: dict[str, Curve] = {}
        for key, clip_path, slot in keys:
            cp = (*path, "channels", key)
            if slot is None:
                continue
            if spec.mode == "additive" and clip_path.endswith("/visibility"):
                self.add(cp, "visibility cannot be blended additively; use an override layer")
                continue
            c = self.channels.channel(spec.channels[key], cp, slot, None)
            if c is not None:
                bindings[clip_path] = c
                if isinstance(c, Curve):
                    curves[clip_path] = c
        if not spec.channels:
            self.add((*path, "channels"), "expected at least one channel")
        if self.count() > before or weight is None or not bindings:
            return None
        try:
            clip = Clip(bindings)
        except InputError as exc:
            self.add((*path, "channels"), str(exc))
            return None
        w: Channel = Constant(np.array(weight)) if isinstance(weight, float) else weight
        return SceneLayer(
            spec.name, scope, spec.mode, w, spec.mute, spec.solo, True, clip, curves, path
        )

    def layers(
        self,
        scene_layers: Sequence[tuple[int, S.LayerSpec]],
        skeleton_specs: Sequence[tuple[int, Any]],
        objects: Mapping[str, SceneObject],
        skeletons: Mapping[str, SceneSkeleton],
        camera: bool,
    ) -> list[SceneLayer]:
        """Every layer, bottom first: each skeleton's, then the scene's."""
        out: list[SceneLayer] = []
        group: list[tuple[S.LayerSpec, SceneLayer | None]] = []
        for i, sspec in skeleton_specs:
            entry = skeletons.get(sspec.name)
            if entry is None or not sspec.layers:
                continue
            group = []
            for j, spec in enumerate(sspec.layers):
                path: DataPath = ("skeletons", i, "layers", j)
                keys = [
                    (
                        k,
                        f"skeletons/{entry.name}/{k}",
                        self.param_slot(k, (*path, "channels", k), entry),
                    )
                    for k in spec.channels
                ]
                group.append((spec, self.layer(spec, path, f"skeletons/{entry.name}", keys)))
            out.extend(self._scope(group, ("skeletons", i, "layers")))
        group = []
        for i, spec in scene_layers:
            lpath: DataPath = ("layers", i)
            keys = [
                (k, k, self.slot_of(k, (*lpath, "channels", k), objects, skeletons, camera))
                for k in spec.channels
            ]
            group.append((spec, self.layer(spec, lpath, "scene", keys)))
        out.extend(self._scope(group, ("layers",)))
        for layer in out:
            for prop in layer.clip.targets:
                parts = prop.split("/")
                if parts[0] == "skeletons" and prop not in self.ctx.bindings:
                    self.unbound.append((parts[1], parts[2]))
        return out

    def _scope(
        self, group: Sequence[tuple[S.LayerSpec, SceneLayer | None]], path: DataPath
    ) -> list[SceneLayer]:
        seen: dict[str, int] = {}
        for j, (spec, _) in enumerate(group):
            if spec.name in seen:
                self.add(
                    (*path, j, "name"),
                    f"duplicate layer name {spec.name!r} (also {path[-1]}[{seen[spec.name]}])",
                )
            seen.setdefault(spec.name, j)
        solo = any(spec.solo for spec, _ in group)
        out = []
        for spec, layer in group:
            if layer is None:
                continue
            playing = not spec.mute and (spec.solo or not solo)
            out.append(
                SceneLayer(
                    layer.name,
                    layer.scope,
                    layer.mode,
                    layer.weight,
                    layer.mute,
                    layer.solo,
                    playing,
                    layer.clip,
                    layer.curves,
                    layer.origin,
                )
            )
        return out
