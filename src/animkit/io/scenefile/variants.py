"""A scene with a chosen set of its layers playing: for exporting one clip per layer.

:func:`with_layers` rebuilds a loaded scene from its document with every layer muted but
the named ones (solo cleared), so that its clip is the scene's own channels with just
those layers over them, parents and constraints evaluated as usual.
:func:`save_layer_clips` writes them as further animations of the blended scene's glTF.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from animkit.errors import UnknownNameError
from animkit.io.scenefile.model import Scene

__all__ = ["layer_keys", "save_layer_clips", "with_layers"]


def _layer_lists(data: dict[str, Any]) -> list[tuple[str, list[dict[str, Any]]]]:
    out = [("scene", data.get("layers") or [])]
    for sk in data.get("skeletons") or []:
        out.append((f"skeletons/{sk.get('name')}", sk.get("layers") or []))
    return out


def with_layers(scene: Scene, names: Iterable[str]) -> Scene:
    """``scene`` with only the layers ``names`` playing (``"wave"`` for a scene layer,
    ``"skeletons/walker/wave"`` or ``"wave"`` for a skeleton's); the others muted."""
    from animkit.io.scenefile.build import build

    wanted = set(names)
    known = [layer.name for layer in scene.layers]
    known += [f"{layer.scope}/{layer.name}" for layer in scene.layers if layer.scope != "scene"]
    unknown = sorted(wanted - set(known))
    if unknown:
        raise UnknownNameError(f"layers: unknown {', '.join(unknown)}; known: {', '.join(known)}")
    data = scene.to_dict()
    for scope, layers in _layer_lists(data):
        for layer in layers:
            name = layer.get("name")
            on = name in wanted or f"{scope}/{name}" in wanted
            layer["mute"] = not on
            layer["solo"] = False
    name = str(scene.path) if scene.path is not None else "<scene>"
    return build(data, name, scene.base_dir, scene.path, None, (), True)


def layer_keys(scene: Scene) -> list[str]:
    """The scene's layers as :func:`with_layers` names them (``"wave"``, a skeleton's
    ``"skeletons/arm/wave"``), in order."""
    return [
        layer.name if layer.scope == "scene" else f"{layer.scope}/{layer.name}"
        for layer in scene.layers
    ]


def save_layer_clips(scene: Scene, out: str | os.PathLike[str], **options: Any) -> list[str]:
    """One glTF file ``out`` whose first animation is the blended scene (named after the
    file's stem), then one animation per layer, named after it (a skeleton's
    ``arm/wave``): the scene's own channels with that layer alone over them, at its
    weight, over the same nodes. ``options`` go to ``save_gltf``. Returns the animation
    names in order."""
    from animkit.io.gltf import save_gltf

    clips = [
        (key.removeprefix("skeletons/"), with_layers(scene, [key])) for key in layer_keys(scene)
    ]
    save_gltf(out, scene, clips=clips, **options)
    return [Path(os.fspath(out)).stem or "animation", *(name for name, _ in clips)]
