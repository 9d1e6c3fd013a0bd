"""A :class:`Motion`: a skeleton and its parameters at every frame of a clip."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import InputError

if TYPE_CHECKING:
    from animkit.skeleton.skeleton import Skeleton

__all__ = ["Motion"]


@dataclass(frozen=True, eq=False)
class Motion:
    """A skeleton animated over frames sampled at a fixed rate.

    Attributes:
        skeleton: the articulated figure.
        params: joint parameters, shape (F, P), radians and the skeleton's length unit.
        frame_time: seconds between frames (> 0).
        start_time: time of frame 0, seconds.
    """

    skeleton: Skeleton
    params: NDArray[np.float64]
    frame_time: float
    start_time: float = 0.0

    @property
    def num_frames(self) -> int:
        """F, the number of frames."""
        return int(self.params.shape[0])

    @property
    def fps(self) -> float:
        """Frames per second (1 / frame_time)."""
        return 1.0 / self.frame_time

    @property
    def times(self) -> NDArray[np.float64]:
        """Time of every frame, shape (F,), seconds."""
        times: NDArray[np.float64] = self.start_time + self.frame_time * np.arange(
            self.num_frames, dtype=np.float64
        )
        return times

    @property
    def end_time(self) -> float:
        """Time of the last frame, seconds."""
        return float(self.start_time + self.frame_time * max(self.num_frames - 1, 0))

    def sample(self, t: ArrayLike) -> NDArray[np.float64]:
        """Parameters at times ``t`` (seconds, any shape): ``t.shape + (P,)``.

        Linear between neighbouring frames (per parameter, as BVH players do), the first or
        last frame outside the clip.
        """
        tt = np.asarray(t, dtype=np.float64)
        if not np.isfinite(tt).all():
            raise InputError("t: expected finite times in seconds")
        p = np.asarray(self.params, dtype=np.float64)
        if self.num_frames == 0:
            raise InputError("motion: has no frames to sample")
        if self.num_frames == 1:
            return np.broadcast_to(p[0], (*tt.shape, p.shape[1])).copy()
        x = np.clip((tt - self.start_time) / self.frame_time, 0.0, self.num_frames - 1.0)
        i = np.minimum(np.floor(x).astype(np.int64), self.num_frames - 2)
        w = (x - i)[..., None]
        out: NDArray[np.float64] = (1.0 - w) * p[i] + w * p[i + 1]
        return out

    def resample(self, fps: float) -> Motion:
        """The motion at ``fps`` frames per second over the same span (first frame to
        the last frame that fits), by :meth:`sample`."""
        rate = float(fps)
        if not (math.isfinite(rate) and rate > 0.0):
            raise InputError(f"fps: expected a positive number, found {fps!r}")
        span = self.end_time - self.start_time
        # a frame that falls within a millionth of a frame of the end counts (rounded rates)
        n = math.floor(span * rate + 1e-6) + 1
        times = self.start_time + np.arange(n, dtype=np.float64) / rate
        return Motion(self.skeleton, self.sample(times), 1.0 / rate, self.start_time)

    def trim(self, start: float, end: float) -> Motion:
        """The frames from ``start`` to ``end`` seconds, both inclusive (a frame within a
        thousandth of a frame of either end counts, so rounded frame times do not lose
        the last frame). Times are the clip's own (:attr:`times`)."""
        a, b = float(start), float(end)
        if not (math.isfinite(a) and math.isfinite(b) and b >= a):
            raise InputError(f"trim: expected start <= end seconds, found {start!r}, {end!r}")
        eps = 1e-3 * self.frame_time
        t = self.times
        keep = np.flatnonzero((t >= a - eps) & (t <= b + eps))
        if keep.size == 0:
            raise InputError(
                f"trim: no frame between {a:g} s and {b:g} s; the motion spans "
                f"{self.start_time:g} s to {self.end_time:g} s"
            )
        params = np.array(self.params[keep[0] : keep[-1] + 1], dtype=np.float64)
        return Motion(self.skeleton, params, self.frame_time, float(t[keep[0]]))

    def frames(self, first: int, last: int) -> Motion:
        """Frames ``first`` to ``last`` (indices from 0, both inclusive)."""
        n = self.num_frames
        if not (0 <= first <= last < n):
            raise InputError(
                f"frames: expected 0 <= first <= last <= {n - 1}, found {first}:{last}"
            )
        params = np.array(self.params[first : last + 1], dtype=np.float64)
        return Motion(self.skeleton, params, self.frame_time, float(self.times[first]))

    def scaled(self, factor: float, unit: str | None = None) -> Motion:
        """The motion with every length multiplied by ``factor`` (the skeleton by
        :func:`animkit.skeleton.frames.scaled`, translation parameters likewise)."""
        from animkit.skeleton.frames import scaled, translation_params

        if factor == 1.0 and unit is None:
            return self
        sk = scaled(self.skeleton, factor, unit)
        params = np.array(self.params, dtype=np.float64)
        params[:, translation_params(sk)] *= float(factor)
        return Motion(sk, params, self.frame_time, self.start_time)

    def joint_to_world(self) -> NDArray[np.float64]:
        """joint_to_world transforms of every joint at every frame, shape (F, J, 4, 4)."""
        return self.skeleton.fk(self.params)

    def positions(self) -> NDArray[np.float64]:
        """World position of every joint at every frame, shape (F, J, 3)."""
        return self.joint_to_world()[..., :3, 3]
