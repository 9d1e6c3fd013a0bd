"""A scene with a chosen set of its layers playing: for exporting one clip per layer.

:func:`with_layers` rebuilds a loaded scene from its document with every layer muted but
the named ones (solo cleared), so that its clip is the scene's own channels with just
those layers over them, parents and constraints evaluated as usual.
:func:`save_layer_clips` writes one glTF file per layer beside the blended one.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from animkit.errors import UnknownNameError
from animkit.io.scenefile.model import Scene

__all__ = ["layer_clip_paths", "save_layer_clips", "with_layers"]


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


def layer_clip_paths(scene: Scene, out: str | os.PathLike[str]) -> dict[str, Path]:
    """Layer key -> the file its clip goes to: ``stage.glb`` -> ``stage.bounce.glb``
    (a skeleton's layer ``stage.arm.wave.glb``)."""
    target = Path(os.fspath(out))
    paths: dict[str, Path] = {}
    for layer in scene.layers:
        key = layer.name if layer.scope == "scene" else f"{layer.scope}/{layer.name}"
        label = key.removeprefix("skeletons/").replace("/", ".")
        paths[key] = target.with_name(f"{target.stem}.{label}{target.suffix}")
    return paths


def save_layer_clips(scene: Scene, out: str | os.PathLike[str], **options: Any) -> list[Path]:
    """One glTF file per layer (the scene's own channels with that layer alone over them,
    at its weight), named by :func:`layer_clip_paths`; ``options`` go to ``save_gltf``.
    Returns the paths written."""
    from animkit.io.gltf import save_gltf

    written = []
    for key, path in layer_clip_paths(scene, out).items():
        save_gltf(path, with_layers(scene, [key]), animation=path.stem, **options)
        written.append(path)
    return written
