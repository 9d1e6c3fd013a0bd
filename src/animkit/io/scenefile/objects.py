"""The objects of a scene: shapes, their transforms, channels and modifiers."""

from __future__ import annotations

from typing import Any

import numpy as np

from animkit.channels import Constant
from animkit.io.scenefile import schema as S
from animkit.io.scenefile.channels import ChannelSection
from animkit.io.scenefile.context import COMPONENTS, OBJECT_SLOTS, Context, Section
from animkit.io.scenefile.messages import DataPath, found
from animkit.io.scenefile.modifiers import ModifierSection
from animkit.io.scenefile.settings import RGB, SceneObject

__all__ = ["ObjectSection"]

_DEFAULT_COLOR: RGB = (200 / 255, 200 / 255, 200 / 255)  # the renderer's default grey


class ObjectSection(Section):
    """Builds the scene's objects and binds their properties."""

    def __init__(self, ctx: Context, channels: ChannelSection, modifiers: ModifierSection) -> None:
        super().__init__(ctx)
        self.channels = channels
        self.modifiers = modifiers

    def dimensions(
        self, shape: str, size: float | list[float] | None, path: DataPath
    ) -> dict[str, Any]:
        p = (*path, "size")
        if shape == "image":
            return self.image_size(size, p)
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
            self.add(p, f"a {shape}'s size is {words}; found {found(size)}")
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

    #: resolves a referenced file safely (value, path, suffixes, kind) -> Path | None
    file_ref: Any = None

    def image_size(self, size: float | list[float] | None, p: DataPath) -> dict[str, Any]:
        """An image's size: a width (the height from its aspect) or [width, height]."""
        values = [1.0] if size is None else size if isinstance(size, list) else [size]
        if len(values) not in (1, 2) or (isinstance(size, list) and len(values) == 1):
            self.add(p, f"an image's size is a width or [width, height]; found {found(size)}")
            return {"size": 1.0}
        for j, x in enumerate(values):
            if not x > 0.0:
                self.add(
                    p if len(values) == 1 else (*p, j), f"expected a positive length, found {x:g}"
                )
                return {"size": 1.0}
        return {"size": values[0] if len(values) == 1 else (values[0], values[1])}

    def image(self, spec: S.ObjectSpec, path: DataPath, dims: dict[str, Any]) -> None:
        """The image file of a ``shape: image`` object (read once here to check it)."""
        if spec.shape != "image":
            if spec.image is not None:
                self.add((*path, "image"), f"an image file needs shape: image; found {spec.shape}")
            return
        if spec.image is None:
            self.add(path, "shape: image needs image: a PNG or JPEG file")
            return
        file = self.file_ref(spec.image, (*path, "image"), (".png", ".jpg", ".jpeg"), "image")
        if file is None:
            return
        from animkit.errors import InputError
        from animkit.render.image import load_texture

        try:
            tex = load_texture(file, spec.image)
        except InputError as exc:
            self.add((*path, "image"), str(exc))
            return
        dims["image"] = file
        dims["alpha"] = float(spec.alpha)
        if not isinstance(dims["size"], tuple):
            width = float(dims["size"])
            dims["size"] = (width, width * tex.shape[0] / tex.shape[1])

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
        curves_before = dict(self.ctx.curves)
        dims = self.dimensions(spec.shape, spec.size, path)
        self.image(spec, path, dims)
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
        chans, slots, origins = self.channels.table(
            spec.channels, (*path, "channels"), OBJECT_SLOTS, f"objects/{name}", "object property"
        )
        self.modifiers.apply(
            spec.modifiers, (*path, "modifiers"), chans, slots, "object", base, spec.channels
        )
        for j, m in enumerate(spec.modifiers):
            for kind, sub in m.given():
                target = getattr(sub, "channel", None) or kind
                origins.setdefault(
                    "stretch" if kind == "squash_stretch" else target, (*path, "modifiers", j)
                )
        if duplicate:  # checked, not bound
            self.ctx.curves = curves_before
            return None
        paths: dict[str, str] = {}
        for prop in ("position", "rotation", "scale", "color", "visibility"):
            cp = f"objects/{name}/{prop}"
            self.bind(cp, chans.get(prop) or Constant(base[prop]), origins.get(prop, path))
            paths[prop] = cp
            for c in COMPONENTS.get(prop, ""):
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
