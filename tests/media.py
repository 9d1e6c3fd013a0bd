"""Reading written media back in tests."""

from __future__ import annotations

import gc
import warnings
from pathlib import Path

import imageio.v3 as iio
import numpy as np


def read_mp4(path: Path) -> list[np.ndarray]:
    """Every frame of an MP4 file as (H, W, 3) uint8 arrays.

    imageio's ffmpeg reader leaves its pipes for the garbage collector to close; its
    ResourceWarnings are kept from turning into errors here.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ResourceWarning)
        frames = list(iio.imiter(path, plugin="FFMPEG"))
        gc.collect()
    return frames
