"""Gathering drawables into the triangle arrays that the raster loops draw."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np
from numpy.typing import NDArray

from animkit.errors import InputError
from animkit.render._scan import draw_triangles
from animkit.render.shapes import Drawable, Mesh, SkeletonPose

__all__ = ["Triangles", "as_items", "gather", "spans_of", "to_screen"]

FloatArray: TypeAlias = NDArray[np.float64]


def as_items(drawables: object, name: str) -> Sequence[Drawable]:
    if isinstance(drawables, Mesh | SkeletonPose):
        return (drawables,)
    if isinstance(drawables, Sequence) and not isinstance(drawables, str):
        for i, d in enumerate(drawables):
            if not isinstance(d, Mesh | SkeletonPose):
                raise InputError(
                    f"{name}[{i}]: expected a Mesh or a SkeletonPose, found {type(d).__name__}"
                )
        return drawables
    raise InputError(
        f"{name}: expected a Mesh, a SkeletonPose or a sequence of them, "
        f"found {type(drawables).__name__}"
    )


@dataclass
class Triangles:
    """What :func:`animkit.render._scan.draw_triangles` draws: camera-space triangles
    (T, 3, 3), corner normals (T, 3, 3) (or (0, 3, 3) when every face is flat), colours
    and roughness (T, 4) float32, flags (T,) uint8 (1: smooth), and the count of closed
    ones first."""

    tris: FloatArray
    normals: FloatArray
    colors: NDArray[np.float32]
    flags: NDArray[np.uint8]
    n_closed: int

    @classmethod
    def flat(cls, tris: FloatArray) -> Triangles:
        t = tris.shape[0]
        colors = np.zeros((t, 4), np.float32)
        colors[:, 3] = 1.0
        return cls(tris, np.zeros((0, 3, 3)), colors, np.zeros(t, np.uint8), 0)

    def draw(
        self,
        light: FloatArray,
        proj: FloatArray,
        cbuf: NDArray[np.float32],
        kbuf: NDArray[np.float32],
        shade: bool = True,
    ) -> None:
        """Shade and z-buffer the triangles into the buffers (see :func:`draw_triangles`;
        ``shade`` False: the depth keys only, the colour 0)."""
        t = self
        draw_triangles(
            t.tris, t.normals, t.colors, t.flags, t.n_closed, light, proj, cbuf, kbuf, shade
        )


def gather(
    items: Sequence[Drawable], world_to_camera: FloatArray, proj: FloatArray | None = None
) -> Triangles:
    """The triangles of ``items`` in camera space, closed meshes first, each mesh at the
    detail that ``proj`` (the projection) needs."""
    order = sorted(items, key=lambda it: not it.closed)
    parts = [it.camera_mesh(world_to_camera, proj) for it in order]
    if not parts:
        return Triangles.flat(np.zeros((0, 3, 3)))
    counts = [p[0].shape[0] for p in parts]
    n_closed = sum(c for c, it in zip(counts, order, strict=True) if it.closed)
    tris = np.concatenate([p[0] for p in parts]) if len(parts) > 1 else parts[0][0]
    total = tris.shape[0]
    colors = np.empty((total, 4), np.float32)
    flags = np.zeros(total, np.uint8)
    smooth = any(p[1] is not None for p in parts)
    normals = np.zeros((total if smooth else 0, 3, 3))
    start = 0
    for (_, n, c), count, it in zip(parts, counts, order, strict=True):
        colors[start : start + count, :3] = c
        colors[start : start + count, 3] = it.roughness
        if n is not None:
            normals[start : start + count] = n
            flags[start : start + count] = 1
        start += count
    return Triangles(np.ascontiguousarray(tris, dtype=np.float64), normals, colors, flags, n_closed)


def spans_of(tiles: NDArray[np.uint8], tile: int, s: int) -> list[tuple[int, int, int, int]]:
    """The marked tiles as rectangles ``(y0, y1, x0, x1)`` in samples: runs along each row
    of tiles, merged with the run below when it spans the same columns."""
    nty, ntx = tiles.shape
    padded = np.zeros((nty, ntx + 2), np.int8)
    padded[:, 1:-1] = tiles != 0
    d = np.diff(padded, axis=1)
    rows_s, cols_s = np.nonzero(d == 1)
    _, cols_e = np.nonzero(d == -1)
    rects: list[list[int]] = []
    open_: dict[tuple[int, int], list[int]] = {}
    for ty, a, b in zip(rows_s.tolist(), cols_s.tolist(), cols_e.tolist(), strict=True):
        r = open_.get((a, b))
        if r is not None and r[1] == ty:
            r[1] = ty + 1
        else:
            r = [ty, ty + 1, a, b]
            rects.append(r)
            open_[(a, b)] = r
    return [(r[0] * tile, r[1] * tile, r[2] * tile, r[3] * tile) for r in rects]


def to_screen(pc: FloatArray, proj: FloatArray) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Camera-space points (..., 3) to supersampled screen (..., 2); and which are too near."""
    depth = -pc[..., 2]
    behind = depth < proj[4]
    f = proj[0]
    if proj[3] > 0.5:
        x, y = pc[..., 0], pc[..., 1]
    else:
        safe = np.where(behind, 1.0, depth)
        x, y = pc[..., 0] / safe, pc[..., 1] / safe
    return np.stack([proj[1] + f * x, proj[2] - f * y], axis=-1), behind


# --------------------------------------------------------------------- frame sources
