"""Triangle meshes for the renderer: geometry, material and level of detail.

A :class:`Mesh` holds triangles in its own frame, an ``object_to_world`` placement and a
material (a base colour, per face if it has several parts, and a roughness). Smooth
surfaces carry a normal per vertex and are Gouraud-shaded; the others are flat-shaded.
A primitive (sphere, cylinder ...) also knows how to rebuild itself finer or coarser:
the renderer asks for the detail that the mesh's size on screen needs, so an outline
stays within a fraction of a sample of the true curve however close the camera comes.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import InputError

__all__ = ["Color", "Geometry", "Mesh", "as_color", "check_positive", "segments_for"]

FloatArray: TypeAlias = NDArray[np.float64]
Color: TypeAlias = str | Sequence[float] | NDArray[np.floating]

#: Largest distance (samples) between a curved outline and its polygon.
OUTLINE_TOLERANCE = 0.3
_HEX = frozenset("0123456789abcdefABCDEF")


def as_color(value: object, name: str = "color") -> NDArray[np.float32]:
    """An RGB colour (3,) float32 in [0, 1] from a triple or a matplotlib colour string."""
    if isinstance(value, str):
        if len(value) == 7 and value[0] == "#" and all(ch in _HEX for ch in value[1:]):
            return np.array([int(value[i : i + 2], 16) / 255 for i in (1, 3, 5)], np.float32)
        from matplotlib.colors import to_rgb  # names: matplotlib's table (its import is slow)

        try:
            return np.array(to_rgb(value), dtype=np.float32)
        except ValueError:
            raise InputError(
                f"{name}: expected a colour such as '#e0a030', 'white' or (r, g, b) in [0, 1], "
                f"found {value!r}"
            ) from None
    try:
        c = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        c = np.zeros(0)
    if c.shape != (3,) or not np.isfinite(c).all() or c.min() < 0.0 or c.max() > 1.0:
        raise InputError(
            f"{name}: expected a colour such as '#e0a030', 'white' or (r, g, b) in [0, 1], "
            f"found {value!r}"
        )
    return c.astype(np.float32)


def check_positive(value: float, name: str) -> float:
    """A positive, finite length, else an :class:`InputError` naming ``name``."""
    v = float(value)
    if not (v > 0.0 and math.isfinite(v)):
        raise InputError(f"{name}: expected a positive length, found {value!r}")
    return v


def segments_for(radius: float) -> int:
    """Sides of a polygon that stays within :data:`OUTLINE_TOLERANCE` samples of a circle
    of ``radius`` samples: the sagitta ``r (1 - cos(pi / n))`` ~ ``r pi^2 / (2 n^2)``; a
    multiple of 8 in 12..256."""
    n = math.pi * math.sqrt(max(radius, 0.0) / (2.0 * OUTLINE_TOLERANCE))
    return int(min(256, max(12, 8 * math.ceil(n / 8.0))))


def _matrix4(value: ArrayLike, name: str) -> FloatArray:
    m = np.array(value, dtype=np.float64)
    if m.shape != (4, 4) or not np.isfinite(m).all():
        raise InputError(f"{name}: expected a finite (4, 4) transform, found shape {m.shape}")
    return m


@dataclass(frozen=True)
class Geometry:
    """Triangles in a mesh's own frame, validated: vertices (V, 3), faces (T, 3), vertex
    normals (V, 3) or None (flat), face colours (T, 3) float32 or None (the mesh colour)."""

    vertices: FloatArray
    faces: NDArray[np.int64]
    normals: FloatArray | None = None
    face_colors: NDArray[np.float32] | None = None


#: Geometry at a level of detail: from the mesh's radius on screen in samples.
Detail: TypeAlias = Callable[[float], Geometry]


def _geometry(
    name: str,
    vertices: ArrayLike,
    faces: ArrayLike,
    normals: ArrayLike | None,
    face_colors: ArrayLike | None,
) -> Geometry:
    v = np.array(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 3 or v.shape[0] == 0 or not np.isfinite(v).all():
        raise InputError(
            f"{name}.vertices: expected finite (V, 3) positions, V >= 1, found shape {v.shape}"
        )
    f_in = np.asarray(faces)
    if f_in.ndim != 2 or f_in.shape[1] != 3 or f_in.shape[0] == 0:
        raise InputError(
            f"{name}.faces: expected (T, 3) vertex indices, T >= 1, found shape {f_in.shape}"
        )
    if not np.issubdtype(f_in.dtype, np.integer):
        raise InputError(f"{name}.faces: expected integer indices, found {f_in.dtype}")
    f = f_in.astype(np.int64)
    if f.min() < 0 or f.max() >= v.shape[0]:
        raise InputError(
            f"{name}.faces: expected indices in 0..{v.shape[0] - 1}, "
            f"found {int(f.min())}..{int(f.max())}"
        )
    n = None
    if normals is not None:
        n = np.array(normals, dtype=np.float64)
        length = np.linalg.norm(n, axis=-1) if n.shape == v.shape else np.zeros(0)
        if n.shape != v.shape or not (np.isfinite(length).all() and (length > 0).all()):
            raise InputError(
                f"{name}.normals: expected non-zero (V, 3) normals like the vertices "
                f"{v.shape}, found shape {n.shape}"
            )
        n = n / length[:, None]
    fc = None
    if face_colors is not None:
        fc = np.array(face_colors, dtype=np.float32)
        if fc.shape != (f.shape[0], 3) or not (np.isfinite(fc).all() and fc.min() >= 0):
            raise InputError(
                f"{name}.face_colors: expected ({f.shape[0]}, 3) colours in [0, 1], "
                f"found shape {fc.shape}"
            )
        if fc.max() > 1.0:
            raise InputError(f"{name}.face_colors: expected colours in [0, 1]")
    for a in (v, f, n, fc):
        if a is not None:
            a.setflags(write=False)
    return Geometry(v, f, n, fc)


@dataclass(frozen=True, eq=False, init=False)
class Mesh:
    """A triangle mesh with a material, drawn flat- or (with normals) smooth-shaded.

    Attributes:
        vertices: (V, 3) float64 in the mesh's own frame, world length unit.
        faces: (T, 3) int64 vertex indices of each triangle.
        color: (3,) float32 RGB in [0, 1]: the material's base colour.
        face_colors: (T, 3) float32 per-face colours of a mesh of several parts, or None
            (every face in ``color``).
        normals: (V, 3) unit vertex normals of a smooth surface, or None (flat faces).
        roughness: the material's roughness in [0, 1]: 1 is matte (no highlight), lower
            values give a smaller and brighter highlight of the key light.
        object_to_world: (4, 4) placement of the mesh's frame in the world.
        shadow: whether it casts shadows on the ground.
        closed: True for a closed surface whose faces all wind counter-clockwise seen from
            outside (every primitive but ``plane``): its faces turned away from the camera
            are skipped. False (the default) draws every face from both sides.
        name: a label (for messages).
    """

    vertices: FloatArray
    faces: NDArray[np.int64]
    color: NDArray[np.float32]
    face_colors: NDArray[np.float32] | None
    normals: FloatArray | None
    roughness: float
    object_to_world: FloatArray
    shadow: bool
    closed: bool
    name: str
    _geometry: Geometry
    _detail: Detail | None
    _bounds: tuple[FloatArray, float]

    def __init__(
        self,
        vertices: ArrayLike,
        faces: ArrayLike,
        color: Color = "#c8c8c8",
        object_to_world: ArrayLike | None = None,
        *,
        shadow: bool = True,
        closed: bool = False,
        name: str = "mesh",
        face_colors: ArrayLike | None = None,
        normals: ArrayLike | None = None,
        roughness: float = 1.0,
        detail: Detail | None = None,
    ) -> None:
        g = _geometry(name, vertices, faces, normals, face_colors)
        m = np.eye(4) if object_to_world is None else _matrix4(object_to_world, name)
        m.setflags(write=False)
        r = float(roughness)
        if not 0.0 <= r <= 1.0:
            raise InputError(f"{name}.roughness: expected a number in [0, 1], found {roughness!r}")
        lo, hi = g.vertices.min(axis=0), g.vertices.max(axis=0)
        centre = 0.5 * (lo + hi)
        bounds = (centre, float(np.linalg.norm(g.vertices - centre, axis=1).max()))
        for key, value in (
            ("vertices", g.vertices),
            ("faces", g.faces),
            ("color", as_color(color, f"{name}.color")),
            ("face_colors", g.face_colors),
            ("normals", g.normals),
            ("roughness", r),
            ("object_to_world", m),
            ("shadow", bool(shadow)),
            ("closed", bool(closed)),
            ("name", name),
            ("_geometry", g),
            ("_detail", detail),
            ("_bounds", bounds),
        ):
            object.__setattr__(self, key, value)

    # ------------------------------------------------------------------ new meshes
    def _copy(self, **changes: object) -> Mesh:
        new = object.__new__(Mesh)
        for key in self.__dataclass_fields__:
            object.__setattr__(new, key, changes.get(key, getattr(self, key)))
        return new

    def transformed(self, matrix: ArrayLike) -> Mesh:
        """The same mesh moved by ``matrix`` (4, 4): ``object_to_world = matrix @ current``.

        A mirroring matrix (negative determinant) turns the faces inside out, so the result
        is no longer ``closed`` (it is drawn two-sided).
        """
        m = _matrix4(matrix, self.name)
        closed = self.closed and bool(np.linalg.det(m[:3, :3]) > 0.0)
        placed = m @ self.object_to_world
        placed.setflags(write=False)
        return self._copy(object_to_world=placed, closed=closed)

    def placed(
        self,
        position: ArrayLike = (0.0, 0.0, 0.0),
        rotation: ArrayLike = (1.0, 0.0, 0.0, 0.0),
        scale: ArrayLike = 1.0,
    ) -> Mesh:
        """Scaled (scalar or (3,)), then rotated (unit quaternion w, x, y, z), then moved."""
        from animkit.rotations import matrix_from_quat

        s = np.broadcast_to(np.asarray(scale, dtype=np.float64), (3,))
        t = np.eye(4)
        t[:3, :3] = matrix_from_quat(rotation) * s[None, :]
        t[:3, 3] = np.asarray(position, dtype=np.float64)
        return self.transformed(t)

    def with_color(self, color: Color) -> Mesh:
        """The same mesh in one other colour (every face)."""
        return self._copy(color=as_color(color, f"{self.name}.color"), face_colors=None)

    def with_material(self, color: Color | None = None, roughness: float | None = None) -> Mesh:
        """The same mesh with another base colour (every face) and/or roughness."""
        out = self if color is None else self.with_color(color)
        if roughness is None:
            return out
        r = float(roughness)
        if not 0.0 <= r <= 1.0:
            raise InputError(f"{self.name}.roughness: expected a number in [0, 1], found {r!r}")
        return out._copy(roughness=r)

    def world_vertices(self) -> FloatArray:
        """(V, 3) vertices in world space."""
        m = self.object_to_world
        return self.vertices @ m[:3, :3].T + m[:3, 3]

    # ------------------------------------------------------------ renderer protocol
    def camera_triangles(
        self, world_to_camera: FloatArray
    ) -> tuple[FloatArray, NDArray[np.float32]]:
        """(T, 3, 3) camera-space triangles and their (T, 3) base colours (as built)."""
        tris, _, cols = self._camera(self._geometry, world_to_camera)
        return tris, cols

    def camera_mesh(
        self, world_to_camera: FloatArray, proj: FloatArray | None = None
    ) -> tuple[FloatArray, FloatArray | None, NDArray[np.float32]]:
        """Camera-space triangles (T, 3, 3), their corner normals (T, 3, 3) or None (flat),
        and (T, 3) base colours, at the detail the mesh's size on screen needs.

        ``proj`` is the renderer's projection ``[f, cx, cy, ortho, near]`` (f in samples):
        without it, or for a mesh of fixed detail, the mesh as built.
        """
        g = self._geometry
        if self._detail is not None and proj is not None:
            g = self._detail(self.screen_radius(world_to_camera, proj))
        return self._camera(g, world_to_camera)

    def screen_radius(self, world_to_camera: FloatArray, proj: FloatArray) -> float:
        """The radius of the mesh's bounding sphere on screen, in samples."""
        centre, radius = self._bounds
        m = world_to_camera @ self.object_to_world
        c = m[:3, :3] @ centre + m[:3, 3]
        r = radius * float(np.linalg.norm(m[:3, :3], ord=2))
        if proj[3] > 0.5:
            return float(proj[0]) * r
        return float(proj[0]) * r / max(-float(c[2]) - r, float(proj[4]))

    def _camera(
        self, g: Geometry, world_to_camera: FloatArray
    ) -> tuple[FloatArray, FloatArray | None, NDArray[np.float32]]:
        m = world_to_camera @ self.object_to_world
        lin = m[:3, :3]
        tris = g.vertices[g.faces] @ lin.T + m[:3, 3]
        cols = (
            g.face_colors
            if g.face_colors is not None
            else np.broadcast_to(self.color, (g.faces.shape[0], 3))
        )
        if g.normals is None:
            return tris, None, cols
        normal_matrix = np.linalg.inv(lin).T
        n = g.normals[g.faces] @ normal_matrix.T
        n /= np.linalg.norm(n, axis=-1, keepdims=True)
        return tris, n, cols

    def shadow_triangles(self, world_to_camera: FloatArray) -> FloatArray:
        """(T, 3, 3) camera-space triangles that cast the mesh's shadow (none if it casts
        none): the mesh as built, whatever its detail on screen."""
        if not self.shadow:
            return np.zeros((0, 3, 3))
        m = world_to_camera @ self.object_to_world
        g = self._geometry
        out: FloatArray = g.vertices[g.faces] @ m[:3, :3].T + m[:3, 3]
        return out

    def shadow_casters(
        self, normal: FloatArray, height: float
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """One contact-shadow blob: centre (1, 3), radius (1,), clearance (1,), reach (1,).

        The centre is the middle of the world bounding box, the radius its half-width
        across the ground, the clearance the lowest vertex's height above the ground and
        the reach the height at which the shadow has faded out.
        """
        if not self.shadow:
            empty = np.zeros(0)
            return np.zeros((0, 3)), empty, empty, empty
        w = self.world_vertices()
        lo, hi = w.min(axis=0), w.max(axis=0)
        centre = 0.5 * (lo + hi)
        across = hi - lo - np.abs(normal) * (hi - lo)
        radius = max(0.8 * float(np.linalg.norm(across)), 1e-9)
        clearance = float((w @ normal).min()) - height
        size = float(np.linalg.norm(hi - lo))
        return (
            centre[None, :],
            np.array([radius]),
            np.array([clearance]),
            np.array([max(1.5 * size, 1e-9)]),
        )


def merge(parts: Sequence[Mesh], name: str, *, closed: bool = True) -> Geometry:
    """The parts' world-space triangles as one geometry with per-face colours (and vertex
    normals where every part has them; flat parts get their face normals)."""
    verts, faces, normals, cols = [], [], [], []
    base = 0
    smooth = any(p.normals is not None for p in parts)
    for p in parts:
        m = p.object_to_world
        g = p._geometry
        if smooth and g.normals is None:  # flat faces: one vertex per corner, face normals
            v = g.vertices[g.faces].reshape(-1, 3)
            t = v.reshape(-1, 3, 3)
            fn = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
            n = np.repeat(fn, 3, axis=0)
            f = np.arange(v.shape[0]).reshape(-1, 3)
        else:
            v, f = g.vertices, g.faces
            n = g.normals if g.normals is not None else np.zeros_like(v)
        verts.append(v @ m[:3, :3].T + m[:3, 3])
        if smooth:
            assert n is not None
            nn = n @ np.linalg.inv(m[:3, :3])
            normals.append(nn / np.linalg.norm(nn, axis=1, keepdims=True))
        faces.append(f + base)
        base += v.shape[0]
        c = g.face_colors if g.face_colors is not None else np.tile(p.color, (f.shape[0], 1))
        cols.append(c)
    return _geometry(
        name,
        np.concatenate(verts),
        np.concatenate(faces),
        np.concatenate(normals) if smooth else None,
        np.concatenate(cols),
    )
