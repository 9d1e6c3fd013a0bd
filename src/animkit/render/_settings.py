"""The renderer's settings: the ground, the sky, the lights and onion skins."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import InputError
from animkit.render._mesh import Color

__all__ = ["Ground", "Lighting", "OnionSkin", "Sky", "direction", "unit_interval"]

FloatArray: TypeAlias = NDArray[np.float64]


@dataclass(frozen=True)
class Ground:
    """An infinite (or square) ground plane ``up . x = height`` with a contact shadow.

    Attributes:
        height: the plane's offset along ``up``, world length unit.
        up: the plane's normal (any length), world space.
        kind: ``"checker"`` or ``"grid"``.
        tile: edge of one checker square or grid cell, world length unit.
        colors: the two checker colours (``grid``: the floor and the line colour).
        line_width: grid lines' width as a fraction of a cell.
        extent: half the side of the square of ground drawn around the origin, or None for
            a plane to the horizon.
        shadow: darkness of the contact shadow right under an object touching the ground,
            in [0, 1] (0 draws none).
    """

    height: float = 0.0
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    kind: str = "checker"
    tile: float = 1.0
    colors: tuple[Color, Color] = ("#8f949b", "#7b8088")
    line_width: float = 0.04
    extent: float | None = None
    shadow: float = 0.55


@dataclass(frozen=True)
class Sky:
    """The background: a vertical gradient from ``top`` to ``horizon`` (the image's bottom)."""

    top: Color = "#39404a"
    horizon: Color = "#9aa3ad"


@dataclass(frozen=True)
class Lighting:
    """One key light and an ambient term (and, if asked for, a fill light).

    Attributes:
        key: direction from the surface towards the key light, in world space (the sun
            over the scene: it casts the shadows on the ground), or in camera space when
            ``key_space`` is "camera" (``+x`` right, ``+y`` up, ``+z`` towards the viewer).
        key_intensity: the key light's diffuse strength (Lambert's ``max(0, n.l)``).
        ambient: light from everywhere, added to every surface.
        specular: strength of the key light's highlight on materials of roughness < 1.
        shadow: darkness in [0, 1] of the shadow that the key light casts on the ground
            (0 casts none); the contact shadow right under an object is ``Ground.shadow``.
        fill, fill_intensity: a second light, fixed to the camera (camera space); off (0)
            by default.
        key_space: "world" or "camera".

    Intensities multiply the base colour; the highlight adds white.
    """

    key: tuple[float, float, float] = (-0.5, 1.0, 0.6)
    key_intensity: float = 0.68
    fill: tuple[float, float, float] = (0.7, -0.2, 0.7)
    fill_intensity: float = 0.0
    ambient: float = 0.4
    specular: float = 0.5
    shadow: float = 0.35
    key_space: Literal["world", "camera"] = "world"


@dataclass(frozen=True)
class OnionSkin:
    """Ghosts of neighbouring frames, fainter and tinted.

    Attributes:
        before, after: how many ghosts of earlier and of later frames.
        step: frames between ghosts (1: the adjacent frames).
        opacity: opacity of the nearest ghost in [0, 1]; farther ghosts fade linearly.
        tint_before, tint_after: the colours that earlier and later ghosts lean towards.
        tint: how far a ghost's colour leans towards its tint, in [0, 1].
    """

    before: int = 2
    after: int = 0
    step: int = 1
    opacity: float = 0.45
    tint_before: Color = "#ff7050"
    tint_after: Color = "#50a0ff"
    tint: float = 0.6


def direction(v: ArrayLike, name: str) -> FloatArray:
    a = np.asarray(v, dtype=np.float64)
    n = float(np.linalg.norm(a)) if a.shape == (3,) else 0.0
    if not (n > 0.0 and math.isfinite(n)):
        raise InputError(f"{name}: expected a non-zero direction (x, y, z), found {v!r}")
    return a / n


def unit_interval(v: float, name: str) -> float:
    x = float(v)
    if not 0.0 <= x <= 1.0:
        raise InputError(f"{name}: expected a number in [0, 1], found {v!r}")
    return x
