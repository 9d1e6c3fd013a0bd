"""The rigid bodies of a scene's simulated objects: mass, inertia, contact points on the
ground and the bounding sphere by which they touch each other."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from animkit import dynamics as dyn
from animkit.io.scenefile.settings import SceneObject
from animkit.typing import FloatArray

__all__ = ["collision_shape", "rigid_body"]


def rigid_body(
    obj: SceneObject, scale: FloatArray, entry: Any
) -> tuple[dyn.Body, list[tuple[float, float, float]], float]:
    """(body, contact points in the object's frame, lift of the ground for them) of a
    simulated object's shape, scaled by ``scale`` (3,)."""
    d = obj.dimensions
    centre = scale * obj.offset
    corners: list[tuple[float, float, float]] = []
    lift = 0.0
    if obj.shape == "box":
        size = np.broadcast_to(np.asarray(d["size"], dtype=np.float64), (3,)) * scale
        volume = float(np.prod(size))
        a, b, c = size
        moments = np.array([b * b + c * c, a * a + c * c, a * a + b * b]) / 12.0
        corners = [
            tuple(centre + 0.5 * size * (x, y, z))
            for x in (-1, 1)
            for y in (-1, 1)
            for z in (-1, 1)
        ]
    elif obj.shape == "sphere":
        r = d["radius"] * scale
        volume = 4.0 / 3.0 * math.pi * float(np.prod(r))
        a, b, c = r
        moments = np.array([b * b + c * c, a * a + c * c, a * a + b * b]) / 5.0
        corners, lift = [tuple(centre)], float(r[1])
    else:
        r = d["radius"] * float(max(scale[0], scale[2]))
        length = (d["height"] if obj.shape == "cylinder" else d["length"]) * float(scale[1])
        if obj.shape == "cylinder":
            volume = math.pi * r * r * length
            moments = np.array(
                [(3 * r * r + length**2) / 12, r * r / 2, (3 * r * r + length**2) / 12]
            )
            ring = [(r * math.cos(a), r * math.sin(a)) for a in np.linspace(0, 2 * math.pi, 9)[:-1]]
            corners = [
                tuple(centre + np.array([x, y, z]))
                for x, z in ring
                for y in (-length / 2, length / 2)
            ]
        else:  # a capsule: a cylinder and two half balls, touching with the balls
            cyl, ball = math.pi * r * r * length, 4.0 / 3.0 * math.pi * r**3
            volume = cyl + ball
            axial = (cyl * r * r / 2 + ball * 2 * r * r / 5) / volume
            across = (
                cyl * (length**2 / 12 + r * r / 4)
                + ball * (2 * r * r / 5 + length**2 / 4 + 3 * length * r / 8)
            ) / volume
            moments = np.array([across, axial, across])
            corners = [tuple(centre + np.array([0.0, y, 0.0])) for y in (-length / 2, length / 2)]
            lift = r
    mass = entry.mass if entry.mass is not None else entry.density * volume
    return dyn.Body(mass, centre, mass * moments), corners, lift


def collision_shape(
    obj: SceneObject, scale: FloatArray
) -> tuple[float, tuple[float, ...], tuple[float, ...]]:
    """(radius, segment start, segment end) in the object's frame, scaled by ``scale``
    (3,): the capsule (a sphere where the ends agree) by which a simulated object touches
    another. A capsule is itself; a sphere, box or cylinder the smallest sphere about its
    centre that holds it."""
    d = obj.dimensions
    centre = scale * obj.offset
    if obj.shape == "box":
        size = np.broadcast_to(np.asarray(d["size"], dtype=np.float64), (3,)) * scale
        radius = 0.5 * float(np.linalg.norm(size))
    elif obj.shape == "sphere":
        radius = float(d["radius"] * np.max(np.abs(scale)))
    else:
        r = d["radius"] * float(max(scale[0], scale[2]))
        length = (d["height"] if obj.shape == "cylinder" else d["length"]) * float(scale[1])
        if obj.shape == "capsule":
            half = np.array([0.0, length / 2, 0.0])
            return float(r), tuple(centre - half), tuple(centre + half)
        radius = math.hypot(r, length / 2)
    return radius, tuple(centre), tuple(centre)
