"""The multiplane camera: background layers as image planes at depths, seen by a camera
that pans across them, so each layer moves with the parallax of its depth.

The stage: the camera sits on the plane z = 0 looking down -z (+y up); layer i is an image
plane facing the camera at ``z = -depth_i``. A pan of the camera by Δx moves layer i's
image by ``-f Δx / depth_i`` pixels, with ``f`` the camera's focal length in pixels
(:meth:`Camera.focal_pixels`): far layers crawl, near ones race past.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import InputError
from animkit.render.camera import Camera
from animkit.render.image import ImagePlane, image_plane, load_texture

__all__ = ["Layer", "layer_planes", "pan_camera", "parallax_shift"]


@dataclass(frozen=True)
class Layer:
    """One layer of a multiplane stack.

    Attributes:
        image: a PNG/JPEG path or an (h, w, 3|4) array (the painted cel).
        depth: distance in front of the camera's plane, scene units (> 0).
        height: the layer's height in scene units, or None to fill the view's height at its
            depth (``2 depth tan(fov / 2)``); the width follows the image's aspect ratio.
        offset: (x, y) of the layer's centre, scene units.
        alpha: overall opacity.
    """

    image: str | Path | ArrayLike
    depth: float
    height: float | None = None
    offset: tuple[float, float] = (0.0, 0.0)
    alpha: float = 1.0


def layer_planes(layers: Sequence[Layer], fov: float = math.radians(40.0)) -> list[ImagePlane]:
    """The image planes (far first) of a multiplane stack seen with vertical ``fov``
    (radians)."""
    planes = []
    for i, layer in enumerate(sorted(layers, key=lambda la: -float(la.depth))):
        depth = float(layer.depth)
        if not (depth > 0.0 and math.isfinite(depth)):
            raise InputError(f"layers[{i}].depth: expected a distance > 0, found {layer.depth!r}")
        tex = load_texture(layer.image, f"layers[{i}].image")
        height = 2.0 * depth * math.tan(0.5 * fov) if layer.height is None else layer.height
        width = float(height) * tex.shape[1] / tex.shape[0]
        m = np.eye(4)
        m[:3, 3] = (layer.offset[0], layer.offset[1], -depth)
        planes.append(image_plane(tex, (width, height), m, alpha=layer.alpha, _tex=True))
    return planes


def pan_camera(x: ArrayLike, y: ArrayLike = 0.0, fov: float = math.radians(40.0)) -> Camera:
    """A camera at (x, y, 0) (each () or (F,), scene units) looking down -z, +y up."""
    xs, ys = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
    pos = np.stack([xs, ys, np.zeros(xs.shape)], axis=-1)
    return Camera(pos, pos - [0.0, 0.0, 1.0], up=(0.0, 1.0, 0.0), fov=fov)


def parallax_shift(focal_pixels: float, dx: ArrayLike, depth: ArrayLike) -> NDArray[np.float64]:
    """Screen shift (pixels, +x right) of a layer at ``depth`` for a pan by ``dx``: -f dx / z."""
    return -focal_pixels * np.asarray(dx, float) / np.asarray(depth, float)
