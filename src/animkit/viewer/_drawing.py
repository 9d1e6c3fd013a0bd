"""Geometry for drawing a skeleton: unit meshes and per-bone instance transforms; image
objects as viser images.

viser draws an image as a plane of (render_width, render_height) turned by pi about its
x axis (row 0 of the image towards -y, facing -z, the camera convention of computer
vision); :func:`image_pose` turns it back so that the image lies in the object's x-y plane
facing +z with row 0 at +y, as the renderer and the glTF export have it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from animkit._geometry import sphere_rings
from animkit.typing import FloatArray, IntArray

__all__ = [
    "add_image",
    "bone_instances",
    "image_pose",
    "place_image",
    "unit_cylinder",
    "unit_sphere",
]


def unit_sphere(rings: int = 8, segments: int = 12) -> tuple[FloatArray, IntArray]:
    """A UV sphere of radius 1: vertices (V, 3) and counter-clockwise faces (F, 3)."""
    ring = sphere_rings(rings, segments)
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


def image_pose(object_to_world: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(wxyz (4,), position (3,), scale (3,)) of a viser image for an image object placed
    by ``object_to_world`` (4, 4; rotation times per-axis scale)."""
    from animkit.rotations import quat_from_matrix

    m = np.asarray(object_to_world, dtype=np.float64)
    scale = np.linalg.norm(m[:3, :3], axis=0)
    rotation = m[:3, :3] / np.where(scale > 1e-12, scale, 1.0)
    turn = np.diag([1.0, -1.0, -1.0])  # undoes viser's own turn by pi about x
    wxyz = np.asarray(quat_from_matrix(rotation @ turn), dtype=np.float64)
    return wxyz, m[:3, 3].copy(), scale * np.array([1.0, 1.0, 1.0])


def add_image(scene: Any, name: str, item: Any) -> Any:
    """Add a document's image object (:class:`~animkit.viewer.document.SceneItem` with an
    ``image``) to a viser scene as a textured plane; returns its handle."""
    from animkit.render.image import load_texture

    tex = load_texture(item.image, str(item.image))  # premultiplied: undone for the PNG
    alpha = tex[..., 3:] * float(item.alpha)
    rgb = np.where(tex[..., 3:] > 0.0, tex[..., :3] / np.maximum(tex[..., 3:], 1e-12), 0.0)
    rgba = np.round(255.0 * np.clip(np.concatenate([rgb, alpha], axis=-1), 0.0, 1.0))
    w, h = item.image_size
    handle = scene.add_image(name, rgba.astype(np.uint8), float(w), float(h), format="png")
    place_image(handle, item.image_to_world[0])
    return handle


def place_image(handle: Any, object_to_world: FloatArray) -> None:
    """Move a viser image handle to an image object's placement (4, 4)."""
    wxyz, position, scale = image_pose(object_to_world)
    handle.wxyz = tuple(float(v) for v in wxyz)
    handle.position = tuple(float(v) for v in position)
    handle.scale = tuple(float(v) for v in scale)
