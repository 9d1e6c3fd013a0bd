"""Image planes: textured rectangles (cels, painted backgrounds) that the renderer draws.

An :class:`ImagePlane` is a rectangle of ``size = (width, height)`` scene units centred on
its local origin in the local x-y plane (facing +z, visible from both sides), placed by
``object_to_world`` (4, 4). Its texture is an RGBA image (a PNG or JPEG file read with
Pillow, or an (h, w, 3|4) array, uint8 or floats in [0, 1]) with row 0 at the top of the
plane; it is drawn unlit, sampled bilinearly and perspective-correctly, blended by its
alpha times ``alpha``. Image planes are drawn after the opaque objects, far ones first.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import FileFormatError, InputError
from animkit.render._texture import draw_image

__all__ = ["ImagePlane", "image_plane", "load_texture"]

FloatArray: TypeAlias = NDArray[np.float64]


def load_texture(source: str | Path | ArrayLike, name: str = "image") -> NDArray[np.float32]:
    """A premultiplied RGBA texture (h, w, 4) float32 in [0, 1] from a file or an array."""
    if isinstance(source, str | Path):
        from PIL import Image, UnidentifiedImageError

        try:
            with Image.open(source) as im:
                arr = np.asarray(im.convert("RGBA"))
        except (OSError, UnidentifiedImageError) as exc:
            raise FileFormatError(f"{source}:1: expected a PNG or JPEG image ({exc})") from exc
    else:
        arr = np.asarray(source)
    if arr.ndim != 3 or arr.shape[2] not in (3, 4) or arr.shape[0] < 1 or arr.shape[1] < 1:
        raise InputError(f"{name}: expected an (h, w, 3) or (h, w, 4) image, found {arr.shape}")
    rgba = arr.astype(np.float32)
    if np.issubdtype(arr.dtype, np.integer):
        rgba /= 255.0
    if not (np.all(np.isfinite(rgba)) and rgba.min() >= 0.0 and rgba.max() <= 1.0):
        raise InputError(f"{name}: expected colour values in [0, 1] (or uint8)")
    if rgba.shape[2] == 3:
        rgba = np.concatenate([rgba, np.ones((*rgba.shape[:2], 1), np.float32)], axis=2)
    rgba[..., :3] *= rgba[..., 3:]
    return np.ascontiguousarray(rgba)


@dataclass(frozen=True, eq=False)
class ImagePlane:
    """A textured rectangle. Make one with :func:`image_plane`.

    Attributes:
        texture: (h, w, 4) float32 premultiplied RGBA, row 0 at the top.
        size: (width, height) in scene units.
        object_to_world: (4, 4) placement.
        alpha: overall opacity in [0, 1].
    """

    texture: NDArray[np.float32]
    size: tuple[float, float]
    object_to_world: FloatArray
    alpha: float = 1.0

    def placed(self, object_to_world: ArrayLike) -> ImagePlane:
        """The same plane at another placement (4, 4)."""
        return image_plane(self.texture, self.size, object_to_world, alpha=self.alpha, _tex=True)

    def camera_corners(self, world_to_camera: FloatArray) -> FloatArray:
        """(4, 3) camera-space corners: bottom-left, bottom-right, top-right, top-left."""
        w, h = self.size
        local = np.array([[-w, -h, 0], [w, -h, 0], [w, h, 0], [-w, h, 0]]) * 0.5
        m = world_to_camera @ self.object_to_world
        return local @ m[:3, :3].T + m[:3, 3]

    def camera_triangles(self, world_to_camera: FloatArray) -> FloatArray:
        """(2, 3, 3) camera-space triangles covering the plane (for tile marking)."""
        c = self.camera_corners(world_to_camera)
        return np.stack([c[[0, 1, 2]], c[[0, 2, 3]]])


def image_plane(
    image: str | Path | ArrayLike,
    size: float | Sequence[float],
    object_to_world: ArrayLike | None = None,
    *,
    alpha: float = 1.0,
    _tex: bool = False,
) -> ImagePlane:
    """An :class:`ImagePlane` from a PNG/JPEG path or an image array.

    Args:
        image: a file path, or an (h, w, 3|4) array (uint8, or floats in [0, 1]).
        size: (width, height) in scene units, or one number for the width (the height
            then follows the image's aspect ratio).
        object_to_world: (4, 4) placement; identity by default.
        alpha: overall opacity in [0, 1].
    """
    tex = np.asarray(image, np.float32) if _tex else load_texture(image)
    sz = np.atleast_1d(np.asarray(size, dtype=np.float64))
    if sz.shape == (1,):
        sz = np.array([sz[0], sz[0] * tex.shape[0] / tex.shape[1]])
    if sz.shape != (2,) or not (np.all(np.isfinite(sz)) and np.all(sz > 0)):
        raise InputError(f"image.size: expected (width, height) > 0, found {size!r}")
    m = np.eye(4) if object_to_world is None else np.asarray(object_to_world, dtype=np.float64)
    if m.shape != (4, 4) or not np.all(np.isfinite(m)):
        raise InputError(f"image.object_to_world: expected a finite (4, 4), found {m.shape}")
    a = float(alpha)
    if not 0.0 <= a <= 1.0:
        raise InputError(f"image.alpha: expected a number in [0, 1], found {alpha!r}")
    return ImagePlane(tex, (float(sz[0]), float(sz[1])), m, a)


def split_images(drawables: object) -> tuple[object, list[ImagePlane]]:
    """(the other drawables, the image planes) of one drawable or a sequence of them."""
    if isinstance(drawables, ImagePlane):
        return (), [drawables]
    if isinstance(drawables, Sequence) and not isinstance(drawables, str):
        images = [d for d in drawables if isinstance(d, ImagePlane)]
        if images:
            return [d for d in drawables if not isinstance(d, ImagePlane)], images
    return drawables, []


def image_boxes(
    images: Sequence[ImagePlane], world_to_camera: FloatArray, proj: FloatArray, shape: tuple
) -> list[tuple[ImagePlane, FloatArray, NDArray[np.int64], float]]:
    """Per visible plane: (plane, camera corners, sample box x0 x1 y0 y1, depth), far first."""
    hs, ws = shape
    out = []
    for im in images:
        c = world_to_camera @ im.object_to_world
        corners = im.camera_corners(world_to_camera)
        depth = -corners[:, 2]
        if np.all(depth < proj[4]):
            continue
        if np.any(depth < proj[4]):
            box = np.array([0, ws, 0, hs], np.int64)
        else:
            scale = np.ones(4) if proj[3] > 0.5 else depth
            x = proj[1] + proj[0] * corners[:, 0] / scale
            y = proj[2] - proj[0] * corners[:, 1] / scale
            box = np.array(
                [np.floor(x.min()), np.ceil(x.max()) + 1, np.floor(y.min()), np.ceil(y.max()) + 1]
            )
            box = np.clip(box, 0, [ws, ws, hs, hs]).astype(np.int64)
        if box[1] > box[0] and box[3] > box[2]:
            out.append((im, corners, box, float(-c[2, 3])))
    out.sort(key=lambda e: -e[3])
    return out


def draw_images(
    boxes: Sequence[tuple[ImagePlane, FloatArray, NDArray[np.int64], float]],
    proj: FloatArray,
    cbuf: NDArray[np.float32],
    kbuf: NDArray[np.float32],
) -> None:
    """Blend the planes of :func:`image_boxes` into the buffers, far ones first."""
    for im, corners, box, _ in boxes:
        o = np.ascontiguousarray(corners[0])
        ex = np.ascontiguousarray(corners[1] - corners[0])
        ey = np.ascontiguousarray(corners[3] - corners[0])
        draw_image(o, ex, ey, im.texture, im.alpha, proj, box, cbuf, kbuf)
