"""animkit: computer animation in Python.

Keyframe curves (:mod:`animkit.curves`, :mod:`animkit.easing`), rotations
(:mod:`animkit.rotations`), articulated figures and kinematics (:mod:`animkit.skeleton`),
and files (:mod:`animkit.io`). Submodules load on first use, so ``import animkit`` stays
cheap.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from animkit.errors import AnimkitError, CurveError, FileFormatError, InputError

if TYPE_CHECKING:
    from animkit import curves, easing, io, rotations, skeleton
    from animkit.skeleton import Motion, Skeleton

__version__ = "0.1.0"

__all__ = [
    "AnimkitError",
    "CurveError",
    "FileFormatError",
    "InputError",
    "Motion",
    "Skeleton",
    "__version__",
    "curves",
    "easing",
    "io",
    "rotations",
    "skeleton",
]

_SUBMODULES = {
    "curves", "easing", "io", "rotations", "skeleton", "render", "ik", "channels", "dynamics",
    "spacetime", "mocap", "batch", "scenegraph",
}  # fmt: skip
_FROM_SKELETON = {"Skeleton", "Motion"}


def __getattr__(name: str) -> Any:
    if name in _SUBMODULES:
        return importlib.import_module(f"animkit.{name}")
    if name in _FROM_SKELETON:
        return getattr(importlib.import_module("animkit.skeleton"), name)
    raise AttributeError(f"module 'animkit' has no attribute {name!r}")
