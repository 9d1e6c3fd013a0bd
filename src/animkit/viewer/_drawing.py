"""Geometry for drawing a skeleton: unit meshes and per-bone instance transforms."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["bone_instances", "unit_cylinder", "unit_sphere"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


def unit_sphere(rings: int = 8, segments: int = 12) -> tuple[FloatArray, IntArray]:
    """A UV sphere of radius 1: vertices (V, 3) and counter-clockwise faces (F, 3)."""
    theta = np.linspace(0.0, np.pi, rings + 1)[1:-1]
    phi = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    ring = np.stack(
        (
            np.sin(theta)[:, None] * np.cos(phi)[None, :],
            np.sin(theta)[:, None] * np.sin(phi)[None, :],
            np.broadcast_to(np.cos(theta)[:, None], (theta.size, segments)),
        ),
        axis=-1,
    ).reshape(-1, 3)
    vertices = np.concatenate(([[0.0, 0.0, 1.0]], ring, [[0.0, 0.0, -1.0]]))
    top, bottom = 0, vertices.shape[0] - 1
    faces: list[tuple[int, int, int]] = []
    s = np.arange(segments)
    nxt = (s + 1) % segments
    for k in range(segments):
        faces.append((top, 1 + k, 1 + int(nxt[k])))
    for r in range(rings - 2):
        a, b = 1 + r * segments, 1 + (r + 1) * segments
        for k in range(segments):
            i, j = int(s[k]), int(nxt[k])
            faces.append((a + i, b + i, b + j))
            faces.append((a + i, b + j, a + j))
    last = 1 + (rings - 2) * segments
    for k in range(segments):
        faces.append((last + k, bottom, last + int(nxt[k])))
    return vertices, np.array(faces, dtype=np.int64)


def unit_cylinder(segments: int = 10) -> tuple[FloatArray, IntArray]:
    """A cylinder of radius 1 from z = 0 to z = 1 (closed): vertices and faces."""
    phi = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    circle = np.stack((np.cos(phi), np.sin(phi)), axis=-1)
    bottom = np.concatenate((circle, np.zeros((segments, 1))), axis=1)
    top = np.concatenate((circle, np.ones((segments, 1))), axis=1)
    vertices = np.concatenate((bottom, top, [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]))
    cb, ct = 2 * segments, 2 * segments + 1
    faces: list[tuple[int, int, int]] = []
    for k in range(segments):
        j = (k + 1) % segments
        faces.append((k, j, segments + j))
        faces.append((k, segments + j, segments + k))
        faces.append((cb, j, k))
        faces.append((ct, segments + k, segments + j))
    return vertices, np.array(faces, dtype=np.int64)


def bone_instances(
    start: FloatArray, end: FloatArray, radius: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Instance transforms that carry the unit cylinder onto bones.

    Args:
        start, end: (B, 3) world positions of each bone's ends.
        radius: bone radius, length unit.

    Returns:
        wxyz (B, 4) rotations taking +z to the bone's direction, positions (B, 3) (the
        start points) and per-axis scales (B, 3) = (radius, radius, length); a bone of zero
        length gets scale 0.
    """
    d = end - start
    length = np.linalg.norm(d, axis=-1)
    safe = np.where(length > 0.0, length, 1.0)
    u = d / safe[:, None]
    # q = (1 + z.u, z x u), normalized; z x u = (-u_y, u_x, 0).
    q = np.stack((1.0 + u[:, 2], -u[:, 1], u[:, 0], np.zeros_like(length)), axis=-1)
    norm = np.linalg.norm(q, axis=-1)
    flip = norm < 1e-9  # u = -z: a half turn about x
    q[flip] = (0.0, 1.0, 0.0, 0.0)
    norm[flip] = 1.0
    q /= norm[:, None]
    scales = np.stack((np.full_like(length, radius), np.full_like(length, radius), length), -1)
    scales[length <= 0.0] = 0.0
    return q, start.copy(), scales
