"""Scene documents as plain data: copying them for saving, and moving their file references."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from animkit.errors import InputError
from animkit.io._scene_text import MAX_DEPTH

__all__ = ["plain", "rebase"]


def plain(value: Any, depth: int = 0) -> Any:
    """A copy of ``value`` as plain JSON data (numpy arrays and numbers, tuples converted).

    Raises:
        InputError: on a value that has no JSON form, or nesting deeper than the limit.
    """
    if depth == 0:
        try:  # plain data already: json's C code copies it fastest
            return json.loads(json.dumps(value, allow_nan=False))
        except (TypeError, ValueError, RecursionError):
            pass
    if depth > MAX_DEPTH:
        raise InputError(f"scene: nested more than {MAX_DEPTH} levels deep (a cycle?)")
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise InputError(f"scene: mapping keys must be strings, found {k!r}")
            out[k] = plain(v, depth + 1)
        return out
    if isinstance(value, list | tuple):
        return [plain(v, depth + 1) for v in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist(), depth)
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, os.PathLike):
        return Path(value).as_posix()
    if value is None or isinstance(value, str | bool | int | float):
        return value
    raise InputError(f"scene: cannot write a {type(value).__name__} value ({value!r:.60})")


def rebase(data: dict[str, Any], old: Path, new: Path) -> None:
    """Rewrite the relative input file references of ``data`` (``bvh``, ``urdf``, an
    object's ``image``) from folder ``old`` to folder ``new`` (``render.output`` stays
    relative to the scene file)."""

    def move(ref: object) -> object:
        if not isinstance(ref, str) or Path(ref).is_absolute():
            return ref
        target = (old / ref).resolve()
        try:
            return Path(os.path.relpath(target, new.resolve())).as_posix()
        except ValueError:  # another drive
            return target.as_posix()

    for sk in data.get("skeletons") or []:
        if isinstance(sk, dict):
            for key in ("bvh", "urdf"):
                if key in sk:
                    sk[key] = move(sk[key])
    for obj in data.get("objects") or []:
        if isinstance(obj, dict) and "image" in obj:
            obj["image"] = move(obj["image"])
