"""A :class:`Motion`: a skeleton and its parameters at every frame of a clip."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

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

    def joint_to_world(self) -> NDArray[np.float64]:
        """joint_to_world transforms of every joint at every frame, shape (F, J, 4, 4)."""
        return self.skeleton.fk(self.params)

    def positions(self) -> NDArray[np.float64]:
        """World position of every joint at every frame, shape (F, J, 3)."""
        return self.joint_to_world()[..., :3, 3]
