"""Force arrows at the contacts of a spacetime solve (``animkit demo jump --forces``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from animkit.render import Mesh, cylinder
from animkit.typing import FloatArray

__all__ = ["contact_forces", "force_arrows"]

#: Metres of arrow per newton.
SCALE = 0.012
_SHOWN = 0.3  # newtons: lighter forces are not drawn
_COLOR = "#e0453a"


def contact_forces(prob: Any, res: Any, t: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(points, forces) at times ``t`` (F,): every contact point's position and the force
    on it, (F, K, 3) each, in the drawing's frame (x forward, y up, z 0)."""
    joints, offsets = [], []
    for c in prob.contacts:
        for pt in np.asarray(c.points).reshape(-1, 3):
            joints.append(c.joint)
            offsets.append((float(pt[0]), float(pt[2])))
    sample = res.sample(t)
    xz = prob.model.point_set(joints, offsets).positions(sample.p)
    f = np.asarray(sample.forces)
    zero = np.zeros(xz.shape[:-1])
    points = np.stack([xz[..., 0], xz[..., 1], zero], axis=-1)
    forces = np.stack([f[..., 0], f[..., 1], zero], axis=-1)
    return points, forces


def _arrow(origin: FloatArray, force: FloatArray) -> list[Mesh]:
    """A shaft and a head from ``origin`` along ``force`` (3,), :data:`SCALE` m per N."""
    length = float(np.linalg.norm(force)) * SCALE
    d = force / np.linalg.norm(force)
    axis = np.cross((0.0, 1.0, 0.0), d)
    s = float(np.linalg.norm(axis))
    angle = math.atan2(s, float(d[1]))
    axis = axis / s if s > 1e-12 else np.array([1.0, 0.0, 0.0])
    q = (math.cos(angle / 2), *(math.sin(angle / 2) * axis))
    head = min(0.04, 0.4 * length)
    shaft = cylinder(0.006, length - head, _COLOR, segments=8)
    tip = cylinder(0.016, head, _COLOR, top_radius=0.0, segments=10)
    return [
        shaft.placed(position=origin + d * 0.5 * (length - head), rotation=q),
        tip.placed(position=origin + d * (length - 0.5 * head), rotation=q),
    ]


def force_arrows(points: FloatArray, forces: FloatArray) -> list[list[Mesh]]:
    """Per frame, the arrows of the forces (F, K, 3) on the points (F, K, 3)."""
    out = []
    for frame_points, frame_forces in zip(points, forces, strict=True):
        meshes: list[Mesh] = []
        for p, f in zip(frame_points, frame_forces, strict=True):
            if np.linalg.norm(f) > _SHOWN:
                meshes += _arrow(p, f)
        out.append(meshes)
    return out
