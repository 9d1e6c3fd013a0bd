"""The multiplane camera: a pan across a three-layer landscape with a figure in front.

As in the cel tradition (the opening of *Pinocchio*), the background is painted on layers
held at different depths: a sky far away, hills in the middle, bushes close to the lens.
The camera pans along x; each layer slides by ``f Δx / z`` pixels, so the near bushes race
past while the sky barely moves. A figure walks in front of the hills: its body follows a
path at constant speed (:class:`~animkit.scenegraph.FollowPath`), its head and legs are
parented to it in a :class:`~animkit.scenegraph.SceneGraph`. The layers are painted here,
procedurally, as RGBA arrays: nothing is downloaded.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Unpack

import numpy as np

from animkit import curves
from animkit.demos._common import (
    FloatArray,
    VideoKeywords,
    rotation_about,
    transforms,
    video_options,
)
from animkit.render import Mesh, capsule, render_frames, sphere, write_video
from animkit.render.image import ImagePlane
from animkit.render.multiplane import Layer, layer_planes, pan_camera
from animkit.render.writers import output_kind
from animkit.scenegraph import FollowPath, Node, SceneGraph

__all__ = ["DEPTHS", "DURATION", "landscape_layers", "write_multiplane"]

#: Length of the pan, seconds, and how far the camera travels (scene units).
DURATION, PAN = 4.0, 3.0
#: Depths of the sky, the hills and the bushes (scene units in front of the camera).
DEPTHS = (60.0, 16.0, 3.6)
FOV = math.radians(40.0)
_FIGURE_DEPTH = 7.0


def _ridge(x: FloatArray, seed: int, base: float, amp: float) -> FloatArray:
    rng = np.random.default_rng(seed)
    y = np.full_like(x, base)
    for k in range(1, 6):
        y += amp / k * np.sin(2 * np.pi * k * x * rng.uniform(1.0, 2.0) + rng.uniform(0, 6.3))
    return y


def landscape_layers(height: int = 160) -> list[Layer]:
    """The three layers (sky, hills, bushes) as RGBA arrays three times wider than high."""
    h, w = height, 3 * height
    yy, xx = np.mgrid[0:h, 0:w] / h  # 0 at the top
    sky = np.zeros((h, w, 4))
    sky[..., :3] = (1 - yy)[..., None] * [0.35, 0.55, 0.9] + yy[..., None] * [0.95, 0.85, 0.7]
    sun = np.hypot(xx - 1.9, yy - 0.3) < 0.09
    sky[sun, :3] = [1.0, 0.93, 0.6]
    for cx, cy, r in ((0.3, 0.2, 0.09), (1.1, 0.14, 0.12), (2.5, 0.22, 0.1), (2.9, 0.1, 0.07)):
        for dx in (-r, 0.0, r):  # three puffs side by side
            puff = np.hypot((xx - cx - dx) / 1.6, yy - cy - 0.3 * abs(dx)) < r * (1 - abs(dx))
            sky[puff, :3] = 0.97
    sky[..., 3] = 1.0
    hills = np.zeros((h, w, 4))
    ridge = _ridge(xx[0] / 3, 3, 0.62, 0.05)
    below = yy > ridge[None, :]
    shade = 0.75 + 0.25 * np.sin(31 * xx + 4 * yy)
    hills[below, :3] = (shade[..., None] * [0.3, 0.55, 0.25])[below]
    hills[below, 3] = 1.0
    bushes = np.zeros((h, w, 4))
    tops = _ridge(xx[0] / 3, 8, 0.86, 0.06)
    clumps = (np.sin(40 * xx[0]) > 0.2)[None, :] & (yy > tops[None, :])
    ground = yy > 0.93
    leaf = 0.8 + 0.2 * np.sin(90 * xx) * np.sin(70 * yy)
    bushes[clumps | ground, :3] = (leaf[..., None] * [0.12, 0.3, 0.1])[clumps | ground]
    bushes[clumps | ground, 3] = 1.0
    images = [(sky * 255).astype(np.uint8), (hills * 255).astype(np.uint8)]
    images.append((bushes * 255).astype(np.uint8))
    return [Layer(img, d, offset=(0.5 * PAN, 0.0)) for img, d in zip(images, DEPTHS, strict=True)]


def _figure(times: FloatArray) -> dict[str, FloatArray]:
    """World transforms (F, 4, 4) of the walker's body, head and legs (a scene graph)."""
    y = -0.95
    path = curves.linear([0.0, 1.0], [[-1.0, y, -_FIGURE_DEPTH], [PAN + 0.5, y, -_FIGURE_DEPTH]])
    stride = 2 * np.pi * 1.6

    def leg(sign: float):  # type: ignore[no-untyped-def]
        def local(t: FloatArray) -> FloatArray:
            swing = rotation_about((0.0, 0.0, 1.0), sign * 0.45 * np.sin(stride * t))
            hip = transforms(swing, [0.0, -0.35, 0.0])
            return hip @ transforms(np.eye(3), [0.0, -0.3, 0.0])

        return local

    graph = SceneGraph(
        [
            Node("body", constraints=[FollowPath(path, duration=DURATION, follow=False)]),
            Node("head", transforms(np.eye(3), [0.0, 0.55, 0.0]), parent="body"),
            Node("leg_l", leg(1.0), parent="body"),
            Node("leg_r", leg(-1.0), parent="body"),
        ]
    )
    return graph.evaluate(times)


def _frames(times: FloatArray, planes: list[ImagePlane]) -> list[list[Mesh | ImagePlane]]:
    world = _figure(times)
    body = capsule(0.2, 0.5, "#d8503c")
    head = sphere(0.17, "#f1c9a0")
    leg = capsule(0.08, 0.5, "#34405a")
    out: list[list[Mesh | ImagePlane]] = []
    for i in range(times.size):
        meshes = [
            body.transformed(world["body"][i]),
            head.transformed(world["head"][i]),
            leg.transformed(world["leg_l"][i]),
            leg.transformed(world["leg_r"][i]),
        ]
        out.append([*planes, *meshes])
    return out


def write_multiplane(
    out: str | os.PathLike[str] = "multiplane.mp4",
    **options: Unpack[VideoKeywords],
) -> Path:
    """Render the multiplane pan to ``out`` (.mp4, .gif, or a folder of PNGs).

    Args:
        options: :class:`~animkit.demos._common.VideoKeywords`.
    """
    options.setdefault("size", (640, 360))
    opts = video_options(**options)
    output_kind(out)
    n = opts.count(DURATION)
    times = opts.times(DURATION)[:n]
    planes = layer_planes(landscape_layers(), FOV)
    camera = pan_camera(PAN * times / DURATION, 0.0, FOV)
    images = render_frames(
        _frames(times, planes), camera, opts.size, supersample=opts.supersample, ground=None
    )
    return write_video(out, images, opts.fps, total=n, progress=opts.progress)
