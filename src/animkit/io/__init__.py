"""Files in and out: BVH motion capture, URDF robot models, glTF 2.0, scene files.

Loaders return library objects (:class:`animkit.Skeleton`, :class:`animkit.Motion`) and
refuse bad files with a :class:`animkit.FileFormatError` that names ``file:line``.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from animkit.io.bvh import load_bvh, save_bvh
    from animkit.io.conversion import convert
    from animkit.io.gltf import GLTFAnimation, SkeletonAnimation, load_gltf, save_gltf
    from animkit.io.scene import (
        Scene,
        SceneError,
        SceneProblem,
        SceneWarning,
        load_scene,
        parse_scene,
        save_scene,
        scene_json_schema,
    )
    from animkit.io.urdf import load_urdf
    from animkit.io.urdf_visual import load_urdf_visuals

__all__ = [
    "GLTFAnimation",
    "Scene",
    "SceneError",
    "SceneProblem",
    "SceneWarning",
    "SkeletonAnimation",
    "convert",
    "load_bvh",
    "load_gltf",
    "load_scene",
    "load_urdf",
    "load_urdf_visuals",
    "parse_scene",
    "save_bvh",
    "save_gltf",
    "save_scene",
    "scene_json_schema",
]

_WHERE = {
    "load_bvh": "bvh",
    "save_bvh": "bvh",
    "load_urdf": "urdf",
    "load_urdf_visuals": "urdf_visual",
    "save_gltf": "gltf",
    "load_gltf": "gltf",
    "SkeletonAnimation": "gltf",
    "GLTFAnimation": "gltf",
    "convert": "conversion",
    "load_scene": "scene",
    "save_scene": "scene",
    "parse_scene": "scene",
    "scene_json_schema": "scene",
    "Scene": "scene",
    "SceneError": "scene",
    "SceneProblem": "scene",
    "SceneWarning": "scene",
}


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        return getattr(importlib.import_module(f"animkit.io.{_WHERE[name]}"), name)
    raise AttributeError(f"module 'animkit.io' has no attribute {name!r}")
