"""The renderer's small kernels, run in numpy while their compiled versions are cold.

Each function takes the arguments of the :mod:`animkit.render.raster` kernel of the same
name and runs :mod:`animkit.render._raster_np` (equal bit for bit) until
:func:`animkit.skeleton.compiling.use_compiled` says the kernel pays: when it is loaded
or cached already, for a large call, or once the numpy calls have spent the budget. A
unit of work is one sample touched (a triangle or a box for the marks); the figures
below put a budget at about the kernel's compilation time (0.2 to 1 s of CPU), so that a
demo's first run renders in numpy and a long render compiles once.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from animkit.render import _raster_np as npk
from animkit.render import raster
from animkit.skeleton.compiling import first_call, use_compiled

__all__ = [
    "apply_darkness",
    "composite_ghost",
    "downsample",
    "downsample_tiles",
    "ground_and_sky",
    "mark_boxes",
    "mark_triangles",
    "shadow_blobs",
]

composite_ghost = raster.composite_ghost  # onion skins only: compiled when used


def _marked(tiles: Any, tile: int) -> int:
    return int(np.count_nonzero(tiles)) * tile * tile


def ground_and_sky(cam: Any, proj: Any, ground: Any, colors: Any, *bufs: Any) -> None:
    work = bufs[1].size
    if use_compiled(raster.ground_and_sky, work, 1 << 22, 1 << 22):
        first_call(raster.ground_and_sky, cam, proj, ground, colors, *bufs)
    else:
        npk.ground_and_sky(cam, proj, ground, colors, *bufs)


def downsample(cbuf: Any, s: int, out: Any) -> None:
    if use_compiled(raster.downsample, cbuf.shape[0] * cbuf.shape[1], 1 << 23, 1 << 25):
        first_call(raster.downsample, cbuf, s, out)
    else:
        npk.downsample(cbuf, s, out)


def downsample_tiles(tiles: Any, tile: int, cbuf: Any, s: int, out: Any) -> None:
    if use_compiled(raster.downsample_tiles, _marked(tiles, tile), 1 << 23, 1 << 26):
        first_call(raster.downsample_tiles, tiles, tile, cbuf, s, out)
    else:
        npk.downsample_tiles(tiles, tile, cbuf, s, out)


def mark_triangles(tris: Any, proj: Any, tiles: Any, tile: int) -> None:
    if use_compiled(raster.mark_triangles, tris.shape[0], 1 << 16, 1 << 21):
        first_call(raster.mark_triangles, tris, proj, tiles, tile)
    else:
        npk.mark_triangles(tris, proj, tiles, tile)


def mark_boxes(boxes: Any, tiles: Any, tile: int) -> None:
    if use_compiled(raster.mark_boxes, boxes.shape[0], 1 << 12, 1 << 20):
        first_call(raster.mark_boxes, boxes, tiles, tile)
    else:
        npk.mark_boxes(boxes, tiles, tile)


def shadow_blobs(blobs: Any, boxes: Any, s: int, uv: Any, mask: Any, dark: Any) -> None:
    b = np.asarray(boxes)
    work = int(((b[:, 1] - b[:, 0]) * (b[:, 3] - b[:, 2])).sum()) // (s * s) if b.size else 0
    if use_compiled(raster.shadow_blobs, work, 1 << 22, 1 << 25):
        first_call(raster.shadow_blobs, blobs, boxes, s, uv, mask, dark)
    else:
        npk.shadow_blobs(blobs, boxes, s, uv, mask, dark)


def apply_darkness(tiles: Any, tile: int, s: int, cbuf: Any, mask: Any, dark: Any) -> None:
    # about 26 ns a sample in numpy: the budget is some 0.2 s, under the 0.45 s compilation
    if use_compiled(raster.apply_darkness, _marked(tiles, tile), 1 << 23, 1 << 23):
        first_call(raster.apply_darkness, tiles, tile, s, cbuf, mask, dark)
    else:
        npk.apply_darkness(tiles, tile, s, cbuf, mask, dark)
