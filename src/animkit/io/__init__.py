"""Files in and out: BVH motion capture, URDF robot models.

Loaders return library objects (:class:`animkit.Skeleton`, :class:`animkit.Motion`) and
refuse bad files with a :class:`animkit.FileFormatError` that names ``file:line``.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from animkit.io.bvh import load_bvh, save_bvh
    from animkit.io.urdf import load_urdf

__all__ = ["load_bvh", "load_urdf", "save_bvh"]

_WHERE = {"load_bvh": "bvh", "save_bvh": "bvh", "load_urdf": "urdf"}


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        return getattr(importlib.import_module(f"animkit.io.{_WHERE[name]}"), name)
    raise AttributeError(f"module 'animkit.io' has no attribute {name!r}")
