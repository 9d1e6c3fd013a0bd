"""What the video demos share: checked render options, small channel adapters, writing.

Every video demo takes the same options (:class:`VideoOptions`): the image ``size``
``(W, H)`` in pixels, the frame rate ``fps``, an optional cap ``frames`` on the number of
frames (the first ones), the antialiasing ``supersample`` and the ``progress`` bar of
:func:`animkit.render.write_video`. They are checked once here, before anything is built.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TypeAlias, TypedDict

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.channels import ChannelBase, ChannelLike, as_channel, channel_shape
from animkit.channels.protocol import ChannelError, check_order, derivative_of
from animkit.errors import InputError
from animkit.render import Camera, Ground, OnionSkin, render_frames, write_video
from animkit.render.shapes import Drawable
from animkit.render.writers import output_kind
from animkit.rotations import (
    matrix_from_quat,
    quat_from_axis_angle,
    quat_from_euler,
    transform_from_matrix,
)

__all__ = [
    "Euler",
    "OutPath",
    "Stack",
    "VideoKeywords",
    "VideoOptions",
    "about",
    "render_to",
    "rotation_about",
    "transforms",
    "video_frames",
    "video_options",
]

FloatArray: TypeAlias = NDArray[np.float64]
#: Where a demo writes: an ``.mp4`` or ``.gif`` file or a folder (PNG frames).
OutPath: TypeAlias = str | os.PathLike[str]
Frame: TypeAlias = Sequence[Drawable]


class VideoKeywords(TypedDict, total=False):
    """The keyword options of every ``write_<demo>`` (``**options: Unpack[VideoKeywords]``),
    checked by :func:`video_options`: ``size`` ``(W, H)`` pixels (even numbers for MP4),
    ``fps``, ``frames`` (render only the first ones), ``supersample`` and ``progress`` (see
    :func:`animkit.render.render_frames` and :func:`animkit.render.write_video`)."""

    size: tuple[int, int]
    fps: float
    frames: int | None
    supersample: int
    progress: bool | None


@dataclass(frozen=True)
class VideoOptions:
    """Checked options of a video demo.

    Attributes:
        size: the image ``(W, H)`` in pixels.
        fps: frames per second of the animation and of the video.
        frames: render only the first ``frames`` frames (None: the whole animation).
        supersample: antialiasing samples per pixel along each axis.
        progress: the progress bar (see :func:`animkit.render.write_video`).
    """

    size: tuple[int, int] = (640, 480)
    fps: float = 24.0
    frames: int | None = None
    supersample: int = 2
    progress: bool | None = None

    def count(self, duration: float) -> int:
        """Frames of an animation ``duration`` seconds long (both ends), capped by ``frames``."""
        n = math.floor(duration * self.fps + 1e-9) + 1
        return n if self.frames is None else min(n, self.frames)

    def times(self, duration: float) -> FloatArray:
        """(F,) frame times, seconds: frame ``i`` at ``i / fps``."""
        return np.arange(self.count(duration), dtype=np.float64) / self.fps


def video_options(
    size: object = (640, 480),
    fps: object = 24.0,
    frames: object = None,
    supersample: object = 2,
    progress: bool | None = None,
) -> VideoOptions:
    """:class:`VideoOptions` from user values; InputError naming the bad one."""
    if not isinstance(size, tuple | list) or len(size) != 2:
        raise InputError(f"size: expected (width, height) in pixels, found {size!r}")
    w, h = size
    for name, v in (("width", w), ("height", h)):
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or not 2 <= v <= 8192:
            raise InputError(
                f"size: {name}: expected a whole number of pixels in 2..8192, found {v!r}"
            )
    if (
        isinstance(fps, bool)
        or not isinstance(fps, int | float | np.number)
        or not (math.isfinite(float(fps)) and 1.0 <= float(fps) <= 240.0)
    ):
        raise InputError(f"fps: expected frames per second in 1..240, found {fps!r}")
    if frames is not None and (
        isinstance(frames, bool) or not isinstance(frames, int | np.integer) or frames < 1
    ):
        raise InputError(f"frames: expected a whole number >= 1 or None, found {frames!r}")
    if isinstance(supersample, bool) or not isinstance(supersample, int | np.integer):
        raise InputError(f"supersample: expected a whole number in 1..8, found {supersample!r}")
    return VideoOptions(
        (int(w), int(h)),
        float(fps),
        None if frames is None else int(frames),
        int(supersample),
        progress,
    )


def video_frames(options: VideoKeywords, duration: float) -> tuple[VideoOptions, int]:
    """(the checked ``options`` of a ``write_<demo>``, its frame count) for an animation
    ``duration`` seconds long (:meth:`VideoOptions.count`)."""
    opts = video_options(**options)
    return opts, opts.count(duration)


def render_to(
    out: str | os.PathLike[str],
    frames: Iterable[Frame],
    camera: Camera,
    options: VideoOptions,
    total: int,
    *,
    ground: Ground | None = None,
    onion: OnionSkin | None = None,
) -> Path:
    """Render ``frames`` (each a sequence of drawables) seen by ``camera`` to ``out``.

    ``out`` is an ``.mp4`` or ``.gif`` file or a folder for PNG frames; its kind is checked
    before any frame is drawn. Returns the path written (nothing is left on failure).
    """
    output_kind(out)
    images = render_frames(
        frames,
        camera,
        options.size,
        supersample=options.supersample,
        ground=ground if ground is not None else Ground(),
        onion=onion,
    )
    return write_video(out, images, options.fps, total=total, progress=options.progress)


# ---------------------------------------------------------------- channel adapters
class Stack(ChannelBase):
    """A vector channel made of scalar channels: ``sample(t)`` -> ``t.shape + (D,)``.

    Derivatives stack the components' derivatives (each must have one).
    """

    def __init__(self, components: Sequence[ChannelLike], name: str = "stack") -> None:
        self.components = [as_channel(c, f"{name}[{i}]") for i, c in enumerate(components)]
        for i, c in enumerate(self.components):
            if channel_shape(c) != ():
                raise ChannelError(
                    f"{name}[{i}]: expected a scalar channel, found shape {channel_shape(c)}"
                )
        self.shape = (len(self.components),)

    def sample(self, t: ArrayLike) -> FloatArray:
        """Components at ``t`` (seconds, any shape) -> ``t.shape + (D,)``."""
        return np.stack([np.asarray(c.sample(t), dtype=np.float64) for c in self.components], -1)

    def derivative(self, t: ArrayLike, order: int = 1) -> FloatArray:
        """Components' derivatives -> ``t.shape + (D,)`` per second**order."""
        k = check_order(order, who="Stack.derivative")
        if k == 0:
            return self.sample(t)
        return np.stack([derivative_of(c, t, k) for c in self.components], -1)


class Euler(ChannelBase):
    """Unit quaternions (w, x, y, z) from three scalar angle channels (radians):
    ``sample(t)`` -> ``t.shape + (4,)``, intrinsic rotations about the axes of ``order``."""

    shape = (4,)

    def __init__(self, angles: Sequence[ChannelLike], order: str, name: str = "euler") -> None:
        if len(angles) != 3:
            raise ChannelError(f"{name}: expected three angle channels, found {len(angles)}")
        self.angles = Stack(angles, name)
        self.order = order

    def sample(self, t: ArrayLike) -> FloatArray:
        """Quaternions at ``t`` -> ``t.shape + (4,)``."""
        return quat_from_euler(self.angles.sample(t), self.order)


# ---------------------------------------------------------------------- transforms
def rotation_about(axis: ArrayLike, angle: ArrayLike) -> FloatArray:
    """Rotation matrices (..., 3, 3) turning by ``angle`` (..., radians) about ``axis`` (3,)."""
    return matrix_from_quat(quat_from_axis_angle(axis, angle))


def transforms(rotation: ArrayLike, translation: ArrayLike) -> FloatArray:
    """(..., 4, 4) transforms from (..., 3, 3) matrices (any, not only rotations) and
    (..., 3) translations; leading shapes broadcast."""
    return transform_from_matrix(rotation, translation)


def about(matrix: ArrayLike, pivot: ArrayLike) -> FloatArray:
    """(..., 4, 4): apply the (..., 3, 3) ``matrix`` about the world point ``pivot`` (..., 3):
    ``x -> pivot + matrix (x - pivot)``."""
    m = np.asarray(matrix, dtype=np.float64)
    c = np.asarray(pivot, dtype=np.float64)
    return transforms(m, c - np.einsum("...ij,...j->...i", m, c))
