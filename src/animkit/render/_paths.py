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

from collections.abc import Callable
from typing import Any

import numpy as np

from animkit.render import _raster_np as npk
from animkit.render import raster
from animkit.skeleton.compiling import first_call, use_compiled

# every kernel of the numpy reference, and the onion skins' compiled one
__all__ = [*npk.__all__, "composite_ghost"]

composite_ghost = raster.composite_ghost  # onion skins only: compiled when used


def _kernel_path(
    name: str, work: Callable[..., int], small: int, budget: int
) -> Callable[..., None]:
    """``raster.<name>`` where :func:`use_compiled` says a call of ``work(*args)`` units
    pays for it (``small`` and ``budget`` as it takes them), else ``_raster_np.<name>``."""
    kernel, reference = getattr(raster, name), getattr(npk, name)

    def run(*args: Any) -> None:
        if use_compiled(kernel, work(*args), small, budget):
            first_call(kernel, *args)
        else:
            reference(*args)

    run.__name__ = run.__qualname__ = name
    run.__doc__ = f"``{name}`` of :mod:`animkit.render.raster`, in numpy while it is cold."
    return run


def _marked(tiles: Any, tile: int, *rest: Any) -> int:
    """Samples in the marked tiles."""
    return int(np.count_nonzero(tiles)) * tile * tile


def _blob_pixels(blobs: Any, boxes: Any, s: int, *rest: Any) -> int:
    """Pixels in the shadow blobs' boxes."""
    b = np.asarray(boxes)
    return int(((b[:, 1] - b[:, 0]) * (b[:, 3] - b[:, 2])).sum()) // (s * s) if b.size else 0


# (name, work units of a call, small, budget): one row per kernel
ground_and_sky = _kernel_path("ground_and_sky", lambda *a: a[5].size, 1 << 22, 1 << 22)
downsample = _kernel_path("downsample", lambda c, *a: c.shape[0] * c.shape[1], 1 << 23, 1 << 25)
downsample_tiles = _kernel_path("downsample_tiles", _marked, 1 << 23, 1 << 26)
mark_triangles = _kernel_path("mark_triangles", lambda tris, *a: tris.shape[0], 1 << 16, 1 << 21)
mark_boxes = _kernel_path("mark_boxes", lambda boxes, *a: boxes.shape[0], 1 << 12, 1 << 20)
shadow_blobs = _kernel_path("shadow_blobs", _blob_pixels, 1 << 22, 1 << 25)
# apply_darkness: its numpy path touches only the darkened pixels, some 4 ns a marked
# sample on the lamp's frames, so a budget of some 0.4 s (its compilation costs 0.45 s)
apply_darkness = _kernel_path("apply_darkness", _marked, 1 << 24, 1 << 27)
