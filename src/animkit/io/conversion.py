"""``animkit convert IN OUT``: BVH <-> glTF, scene -> glTF, as a library function."""

from __future__ import annotations

import os
from pathlib import Path

from animkit.errors import InputError

__all__ = ["CONVERSIONS", "convert"]

_BVH = (".bvh",)
_GLTF = (".glb", ".gltf")
_SCENE = (".yaml", ".yml", ".json")
_URDF = (".urdf",)

#: (input suffixes, output suffixes) pairs that :func:`convert` handles.
CONVERSIONS = ((_BVH, _GLTF), (_GLTF, _BVH), (_GLTF, _GLTF), (_SCENE, _GLTF), (_URDF, _GLTF))


def convert(
    in_path: str | os.PathLike[str],
    out_path: str | os.PathLike[str],
    *,
    fps: float | None = None,
    up_axis: str | None = None,
    scale: float = 1.0,
) -> None:
    """Convert a file by its suffixes; the output is written atomically (temporary file,
    then rename), so a failure never leaves a broken output.

    - ``.bvh`` -> ``.glb`` / ``.gltf``: the motion, LINEAR samples at the BVH frame rate.
    - ``.glb`` / ``.gltf`` -> ``.bvh``: the first animation sampled at ``fps`` (default the
      file's own rate); joints keep the BVH channel layout that animkit stored, others get
      Z, Y, X rotations and X, Y, Z positions.
    - ``.glb`` / ``.gltf`` -> ``.glb`` / ``.gltf``: the first animation as a motion.
    - ``.urdf`` -> ``.glb`` / ``.gltf``: the robot at rest, standing up (one frame), its
      visual meshes on its links where the mesh files are present.
    - scene (``.yaml``, ``.yml``, ``.json``) -> ``.glb`` / ``.gltf``: objects and skeletons,
      curves kept exactly where glTF can (see :func:`animkit.io.save_gltf`); ``fps`` overrides
      the scene's frame rate for what is sampled.

    glTF is Y-up: a figure that is not (a URDF's Z-up, recorded as ``sk.up_axis``) is
    turned up on the way out. ``up_axis`` overrides the figures' recorded up axis and
    ``scale`` multiplies their lengths (0.01: centimetres to metres), as in
    :func:`animkit.io.save_gltf`; into BVH, ``scale`` multiplies the motion's lengths.

    Raises:
        InputError: a pair of suffixes not in :data:`CONVERSIONS`, or the same file for
            input and output.
        FileFormatError: an input that cannot be read (the message names the place).
    """
    src, dst = Path(os.fspath(in_path)), Path(os.fspath(out_path))
    a, b = src.suffix.lower(), dst.suffix.lower()
    if src.exists() and dst.exists() and src.resolve() == dst.resolve():
        raise InputError(f"{dst}: the output would overwrite the input")
    if a in _BVH and b in _GLTF:
        from animkit.io.bvh import load_bvh
        from animkit.io.gltf import save_gltf

        save_gltf(dst, load_bvh(src), fps=fps, up_axis=up_axis, scale=scale)
    elif a in _GLTF and b in _BVH + _GLTF:
        from animkit.io.gltf import load_gltf

        motion = load_gltf(src).motion(fps)
        if b in _BVH:
            from animkit.io.bvh import save_bvh

            save_bvh(dst, motion.scaled(scale))
        else:
            from animkit.io.gltf import save_gltf

            save_gltf(dst, motion, up_axis=up_axis, scale=scale)
    elif a in _URDF and b in _GLTF:
        from animkit.io.gltf import save_gltf
        from animkit.io.urdf import load_urdf
        from animkit.io.urdf_visual import load_urdf_visuals
        from animkit.skeleton import Motion

        sk = load_urdf(src)
        rest = Motion(sk, sk.rest[None].copy(), 1.0 / 24.0)
        save_gltf(dst, rest, up_axis=up_axis, scale=scale, visuals=load_urdf_visuals(src))
    elif a in _SCENE and b in _GLTF:
        from animkit.io.gltf import save_gltf
        from animkit.io.scene import load_scene

        save_gltf(dst, load_scene(src), fps=fps, up_axis=up_axis, scale=scale)
    else:
        pairs = "; ".join(f"{'/'.join(i)} -> {'/'.join(o)}" for i, o in CONVERSIONS)
        raise InputError(
            f"convert {src.name} -> {dst.name}: cannot convert {a or 'no suffix'} to "
            f"{b or 'no suffix'}; supported: {pairs}"
        )
