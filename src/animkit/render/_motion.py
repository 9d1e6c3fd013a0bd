"""Rendering motion-capture clips: the left/right style and :func:`render_motion`."""

from __future__ import annotations

import dataclasses
import math
import os
import re
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np

from animkit.errors import InputError
from animkit.render._settings import Ground, OnionSkin
from animkit.render.camera import Camera, check_size
from animkit.render.renderer import render_frames
from animkit.render.shapes import Mesh, SkeletonStyle, check_parents
from animkit.render.writers import output_kind, write_video

__all__ = ["motion_style", "render_motion"]


def _side(name: str) -> int:
    """-1 for a left-side joint name, +1 for right, 0 for the middle (by name)."""
    low = name.lower()
    if "left" in low or re.match(r"^L[A-Z_]", name) or low.startswith("l_"):
        return -1
    if "right" in low or re.match(r"^R[A-Z_]", name) or low.startswith("r_"):
        return 1
    return 0


def motion_style(joint_names: Sequence[str], base: SkeletonStyle | None = None) -> SkeletonStyle:
    """A style that tells the sides apart: bones of left joints blue, right ones red.

    A joint is on the left when its name contains "left" or starts with ``L`` followed by
    a capital or an underscore (``LHipJoint``, ``l_knee``); likewise for the right.
    """
    st = base or SkeletonStyle()
    palette = {-1: "#5b9bd5", 0: st.color, 1: "#e06c5a"}
    colors = [palette[_side(n)] for n in joint_names]
    return dataclasses.replace(st, bone_colors=colors)


def _nice(x: float) -> float:
    """The nearest of 1, 2, 5 times a power of ten below ``x`` (a tidy tile size)."""
    if not x > 0.0:
        return 1.0
    e = math.floor(math.log10(x))
    m = x / 10.0**e
    return (5.0 if m >= 5 else 2.0 if m >= 2 else 1.0) * 10.0**e


def render_motion(
    motion: Any,
    path: str | os.PathLike[str],
    *,
    size: tuple[int, int] = (640, 480),
    fps: float | None = None,
    frames: slice = slice(None),
    camera: Camera | None = None,
    style: SkeletonStyle | None = None,
    ground: Ground | Literal["auto"] | None = "auto",
    onion: OnionSkin | None = None,
    supersample: int = 2,
    progress: bool | None = None,
    meshes: Sequence[tuple[int, Mesh]] = (),
    **writer_options: Any,
) -> Path:
    """Render a :class:`~animkit.Motion` to ``path`` (.mp4, .gif, or a folder of PNGs).

    Args:
        motion: a Motion (``.skeleton`` with ``fk``, ``parents`` and ``joint_names``,
            ``.params`` (F, P), ``.frame_time`` seconds).
        path: the output; its suffix chooses the writer.
        size: ``(W, H)`` pixels.
        fps: the output's frame rate. None: the motion's own, at most 30. Frames are
            taken from the motion at the nearest time (no interpolation).
        frames: which of the motion's frames to render (a slice of frame indices).
        camera: None frames every selected frame from the front-right, slightly above
            (see :meth:`Camera.fit`), with ``+y`` up as in BVH files.
        style: how the skeleton looks; None colours left and right bones apart.
        ground: "auto" puts a checker floor under the lowest joint with tiles of about a
            quarter of the figure's height; None draws no ground.
        onion, supersample: see :func:`render_frames`.
        progress: see :func:`~animkit.render.writers.write_video`.
        meshes: (joint index, :class:`Mesh` in that joint's frame) pairs, such as a URDF's
            visual meshes (:func:`animkit.io.load_urdf_visuals`); when given, they are drawn
            instead of the stick figure, and the camera and ground frame them.
        writer_options: passed to the writer (``quality``, ``loop``, ``compress_level``).

    Returns the path written; nothing is left under ``path`` if rendering fails.
    """
    output_kind(path)  # refuse a bad path before any work
    size = check_size(size)
    if not isinstance(frames, slice):
        raise InputError(f"frames: expected a slice of frame indices, found {frames!r}")
    try:
        sk = motion.skeleton
        params = np.asarray(motion.params, dtype=np.float64)
        frame_time = float(motion.frame_time)
    except AttributeError as exc:
        raise InputError(
            f"motion: expected a Motion with skeleton, params and frame_time ({exc})"
        ) from None
    chosen = np.arange(params.shape[0])[frames]
    if chosen.size == 0:
        raise InputError(
            f"frames: {frames} selects no frame of a motion with {params.shape[0]} frames"
        )
    source_fps = 1.0 / frame_time / abs(frames.step or 1)
    out_fps = min(source_fps, 30.0) if fps is None else float(fps)
    if not (out_fps > 0.0 and math.isfinite(out_fps)):
        raise InputError(f"fps: expected a positive frame rate, found {fps!r}")
    count = math.floor((chosen.size - 1) * out_fps / source_fps + 1e-9) + 1
    picks = np.minimum(
        np.rint(np.arange(count) * source_fps / out_fps).astype(np.int64), chosen.size - 1
    )
    if meshes:
        return _render_meshes(
            motion, path, list(meshes), params[chosen[picks]], size, out_fps, camera, ground,
            onion, supersample, progress, writer_options,
        )  # fmt: skip
    positions = np.asarray(sk.fk(params[chosen[picks]])[..., :3, 3], dtype=np.float64)
    if positions.shape[1] == 0:
        raise InputError("motion: nothing to render (the skeleton has no joints)")
    parents = check_parents(sk.parents, positions.shape[1])
    names = list(getattr(sk, "joint_names", getattr(sk, "names", ())))
    st = (
        style
        if style is not None
        else (motion_style(names) if len(names) == positions.shape[1] else SkeletonStyle())
    )
    if camera is None:
        camera = Camera.fit(positions, size)
    if ground == "auto":
        first = positions[0]
        height_of_figure = float(first[:, 1].max() - first[:, 1].min())
        ground = Ground(height=float(positions[..., 1].min()), tile=_nice(height_of_figure / 4.0))
    images = render_frames(
        positions,
        camera,
        size,
        parents=parents,
        style=st,
        supersample=supersample,
        ground=ground,
        onion=onion,
    )
    return write_video(path, images, out_fps, total=count, progress=progress, **writer_options)


def _render_meshes(
    motion: Any,
    path: str | os.PathLike[str],
    meshes: list[tuple[int, Mesh]],
    params: np.ndarray,
    size: tuple[int, int],
    fps: float,
    camera: Camera | None,
    ground: Ground | Literal["auto"] | None,
    onion: OnionSkin | None,
    supersample: int,
    progress: bool | None,
    writer_options: dict[str, Any],
) -> Path:
    """:func:`render_motion` of meshes carried by joints, at the chosen ``params`` (N, P)."""
    num_joints = len(motion.skeleton.parents)
    for j, mesh in meshes:
        if not (isinstance(mesh, Mesh) and 0 <= j < num_joints):
            raise InputError(
                f"meshes: expected (joint index in [0, {num_joints}), Mesh) pairs, "
                f"found ({j!r}, {type(mesh).__name__})"
            )
    world = np.asarray(motion.skeleton.fk(params), dtype=np.float64)  # (N, J, 4, 4)
    # each mesh's bounding-box corners, carried by its joint: what the camera must see
    corners = []
    for j, mesh in meshes:
        lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
        box = np.stack(np.meshgrid(*zip(lo, hi, strict=True), indexing="ij"), -1).reshape(-1, 3)
        m = world[:, j] @ mesh.object_to_world  # (N, 4, 4): the mesh's frame in the world
        corners.append(box @ m[:, :3, :3].transpose(0, 2, 1) + m[:, None, :3, 3])
    points = np.concatenate(corners, axis=1)  # (N, 8 M, 3)
    if camera is None:
        camera = Camera.fit(points, size)
    if ground == "auto":
        height_of_figure = float(np.ptp(points[0, :, 1]))
        ground = Ground(height=float(points[..., 1].min()), tile=_nice(height_of_figure / 4.0))

    def frames() -> Iterator[list[object]]:
        for i in range(world.shape[0]):
            yield [mesh.transformed(world[i, j]) for j, mesh in meshes]

    images = render_frames(
        frames(), camera, size, supersample=supersample, ground=ground, onion=onion
    )
    count = int(world.shape[0])
    return write_video(path, images, fps, total=count, progress=progress, **writer_options)
