"""The plain data of a loaded scene, and the problems that stop a scene from loading.

Every class here is frozen: a :class:`~animkit.io.scene.Scene` is built once from a
validated document and never changes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from animkit.errors import FileFormatError
from animkit.skeleton import Motion, Skeleton
from animkit.typing import FloatArray

if TYPE_CHECKING:
    from animkit.io.scenefile.physics import SecondaryChain

# What animkit.io.scene re-exports (RGB, a type alias, is imported from here by name).
__all__ = [
    "MAX_FILE_BYTES",
    "CameraFrames",
    "CameraSettings",
    "GroundSettings",
    "IKConstraintSpec",
    "OnionSkinSettings",
    "RenderSettings",
    "SceneError",
    "SceneObject",
    "SceneProblem",
    "SceneSkeleton",
    "SceneWarning",
]

#: Largest scene file (and file it references) read, in bytes.
MAX_FILE_BYTES = 50 * 1024 * 1024

RGB = tuple[float, float, float]


# ================================================================================ errors
@dataclass(frozen=True)
class SceneProblem:
    """One thing wrong with a scene.

    Attributes:
        file: the scene file (as given), or a name for text and dicts.
        line: 1-based line in the file, or None when not known.
        path: the field path, e.g. ``objects[2].channels.position.keys[3].time``
            ("" for the whole file).
        message: what is wrong: what was expected and what was found.
    """

    file: str
    line: int | None
    path: str
    message: str

    def __str__(self) -> str:
        where = f"{self.file}:{self.line}" if self.line is not None else self.file
        return f"{where}: {self.path}: {self.message}" if self.path else f"{where}: {self.message}"


class SceneWarning(UserWarning):
    """Something a scene says that loads but is likely not what was meant (e.g. a vector
    channel and one of its components bound together); the message names the place as a
    :class:`SceneProblem` does."""


class SceneError(FileFormatError):
    """A scene that cannot be loaded or saved: every problem found, one per line.

    Attributes:
        problems: the :class:`SceneProblem` s, in the order of their lines.
    """

    def __init__(self, problems: Sequence[SceneProblem]) -> None:
        self.problems = tuple(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


# =========================================================================== plain data
@dataclass(frozen=True)
class CameraSettings:
    """The camera as the file gives it (animated values live in the clip).

    Attributes:
        position, look_at, up: (3,) world positions / direction, length unit.
        fov: vertical field of view, radians (the file gives degrees).
        projection: ``"perspective"`` or ``"orthographic"``.
        height: orthographic view height (length unit) or None.
        near: near clipping distance (length unit).
        animated: the properties driven by channels (``"position"``, ``"fov"``, ...).
    """

    position: FloatArray
    look_at: FloatArray
    up: FloatArray
    fov: float
    projection: str
    height: float | None
    near: float
    animated: tuple[str, ...] = ()


@dataclass(frozen=True)
class CameraFrames:
    """The camera at sampled times: what :class:`animkit.render.Camera` takes.

    ``Camera(position, target=look_at, up=up, fov=fov, projection=projection,
    height=height, near=near)``.

    Attributes:
        position, look_at: ``times.shape + (3,)``; up: (3,), or ``times.shape + (3,)``
            for a camera with a parent or constraints.
        fov: ``times.shape``, radians.
    """

    position: FloatArray
    look_at: FloatArray
    up: FloatArray
    fov: FloatArray
    projection: str
    height: float | None
    near: float


@dataclass(frozen=True)
class SceneObject:
    """A primitive shape of the scene.

    Attributes:
        name: unique among the objects.
        shape: ``"sphere"``, ``"box"``, ``"cylinder"``, ``"capsule"``, ``"plane"`` or
            ``"lamp"``.
        dimensions: keyword arguments of the shape's builder in :mod:`animkit.render`
            (``{"radius": 0.5}``, ``{"size": (1, 2, 1)}``, ``{"radius": r, "height": h}``,
            ``{"radius": r, "length": l}``, ``{"scale": s}``), length unit.
        color: (r, g, b) in [0, 1] (None: the renderer's default).
        position: (3,) rest position; rotation: (4,) unit quaternion (w, x, y, z);
            scale: (3,); visible, shadow: booleans -- the values when not animated.
        offset: (3,) the shape's centre in the object's own frame (it turns and scales
            about the object's origin).
        paths: property -> clip path (``"position"`` -> ``"objects/ball/position"``),
            for every property in the clip (``"stretch"`` when squash and stretch acts).
    """

    name: str
    shape: str
    dimensions: dict[str, Any]
    color: RGB | None
    position: FloatArray
    rotation: FloatArray
    scale: FloatArray
    visible: bool
    shadow: bool
    paths: dict[str, str]
    offset: FloatArray = field(default_factory=lambda: np.zeros(3))


@dataclass(frozen=True)
class IKConstraintSpec:
    """An IK constraint over time, as plain data (see :meth:`Scene.ik_constraints`).

    Attributes:
        kind: ``"position"``, ``"orientation"``, ``"pose"`` or ``"pole"``.
        joint: the constrained joint's name.
        point: (3,) point in the joint's frame (length unit).
        weight: > 0.
        position_path: clip path of the position target (3,), or None.
        orientation_path: clip path of the orientation target (4,) (w, x, y, z), or None.
        root, effector: a ``"pole"``'s chain ends (its target at ``position_path``).
    """

    kind: str
    joint: str
    point: FloatArray
    weight: float
    position_path: str | None
    orientation_path: str | None
    root: str | None = None
    effector: str | None = None


@dataclass(frozen=True)
class SceneSkeleton:
    """A skeleton of the scene.

    Attributes:
        name: unique among the skeletons.
        skeleton: the :class:`~animkit.Skeleton`.
        source: ``"bvh"``, ``"urdf"`` or ``"joints"``.
        file: the resolved BVH or URDF file, or None.
        file_motion: the BVH file's own motion (its channels are bound to the clip when
            ``motion: true``), or None.
        ik: the IK constraints over time.
        ik_method: ``"differential"``, ``"penalty"`` or ``"sqp"``.
        paths: parameter name -> clip path, for the parameters the clip drives.
        to_world: (4, 4) where the figure stands: the scene's ``transform``
            (``T R s``) after its up axis is turned to +Y
            (:func:`animkit.skeleton.frames.up_to_y`); ``to_world @ skeleton.fk(p)`` are
            its joints in the scene. IK targets are given in the scene's frame and solved
            in the skeleton's own.
        secondary: for a skeleton with ``ik``, its ``secondary`` modifiers
            (:class:`~animkit.io.scenefile.physics.SecondaryChain`), applied to the solved
            motion by :meth:`Scene.solve_ik`; empty otherwise (the chains driven by the keys
            are bound to the clip).
    """

    name: str
    skeleton: Skeleton
    source: str
    file: Path | None
    file_motion: Motion | None
    ik: tuple[IKConstraintSpec, ...]
    ik_method: str
    paths: dict[str, str]
    to_world: FloatArray = field(default_factory=lambda: np.eye(4))
    secondary: tuple[SecondaryChain, ...] = ()


@dataclass(frozen=True)
class GroundSettings:
    """The ground plane (see :class:`animkit.render.Ground`): offset along +y, kind,
    tile size (length unit), two colours or None (default), contact-shadow darkness."""

    height: float = 0.0
    kind: str = "checker"
    tile: float = 1.0
    colors: tuple[RGB, RGB] | None = None
    shadow: float = 0.55


@dataclass(frozen=True)
class OnionSkinSettings:
    """Ghosts of neighbouring frames (see :class:`animkit.render.OnionSkin`)."""

    before: int = 2
    after: int = 0
    step: int = 1
    opacity: float = 0.45
    tint_before: RGB | None = None
    tint_after: RGB | None = None


@dataclass(frozen=True)
class RenderSettings:
    """How to render the scene.

    Attributes:
        size: (width, height) in pixels.
        fps: the rate to render at, or None for the scene's fps.
        background: (top, horizon) colours of the sky gradient, or None (the default).
        ground: the ground, or None for none.
        onion_skin: ghosts of neighbouring frames, or None.
        output: where to write (resolved against the scene's folder), or None.
        supersample: antialiasing samples per pixel along each axis.
    """

    size: tuple[int, int] = (640, 480)
    fps: float | None = None
    background: tuple[RGB, RGB] | None = None
    ground: GroundSettings | None = field(default_factory=GroundSettings)
    onion_skin: OnionSkinSettings | None = None
    output: Path | None = None
    supersample: int = 2
