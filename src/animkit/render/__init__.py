"""Pictures of animation: software-rendered frames and videos, and curve plots.

Rendering needs no GPU and no display. :func:`render_frames` turns frames (skeleton
poses, meshes, or a Motion) seen by a :class:`Camera` into (H, W, 3) uint8 images;
:func:`write_video` streams images to ``.mp4``, ``.gif`` or a folder of PNG files;
:func:`render_motion` does both for a motion-capture clip. Curve plots are drawn as a
graph editor draws them (:func:`save_curve_plot`).
"""

from __future__ import annotations

from animkit.render._motion import motion_style, render_motion
from animkit.render.camera import Camera
from animkit.render.image import ImagePlane, image_plane
from animkit.render.plots import CurvePanel, PlottedCurve, handles, save_curve_plot
from animkit.render.renderer import (
    Ground,
    Lighting,
    OnionSkin,
    Renderer,
    Sky,
    render_frames,
)
from animkit.render.shapes import (
    Mesh,
    SkeletonPose,
    SkeletonStyle,
    box,
    capsule,
    cylinder,
    lamp,
    plane,
    sphere,
)
from animkit.render.writers import encode_png, open_writer, write_video

__all__ = [
    "Camera",
    "CurvePanel",
    "Ground",
    "ImagePlane",
    "Lighting",
    "Mesh",
    "OnionSkin",
    "PlottedCurve",
    "Renderer",
    "SkeletonPose",
    "SkeletonStyle",
    "Sky",
    "box",
    "capsule",
    "cylinder",
    "encode_png",
    "handles",
    "image_plane",
    "lamp",
    "motion_style",
    "open_writer",
    "plane",
    "render_frames",
    "render_motion",
    "save_curve_plot",
    "sphere",
    "write_video",
]
