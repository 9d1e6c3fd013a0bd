"""Small mesh geometry shared by the renderer's demos and the browser viewer (numpy only,
so that neither pulls in the other)."""

from __future__ import annotations

import numpy as np

from animkit.typing import FloatArray

__all__ = ["sphere_rings"]

#: A mesh's vertices (V, 3) and points; its faces (F, 3) vertex indices.


def sphere_rings(rings: int, segments: int) -> FloatArray:
    """Points of the unit sphere on the ``rings - 1`` circles of latitude between its poles
    (+z, -z), ``segments`` evenly spaced on each from +x towards +y:
    (``(rings - 1) * segments``, 3), ring by ring from the +z pole."""
    lat = np.linspace(0.0, np.pi, rings + 1)[1:-1]
    lon = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    return np.stack(
        (
            np.sin(lat)[:, None] * np.cos(lon)[None, :],
            np.sin(lat)[:, None] * np.sin(lon)[None, :],
            np.broadcast_to(np.cos(lat)[:, None], (lat.size, segments)),
        ),
        axis=-1,
    ).reshape(-1, 3)
