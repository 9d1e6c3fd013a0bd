"""What the renderer draws: flat-shaded meshes, primitive shapes and skeleton poses.

Every drawable is immutable and knows how to turn itself into camera-space triangles
with a base colour each. Lengths are in the world's length unit; primitives are built
around their local origin with ``+y`` as their axis (cylinders, capsules, the lamp) and
placed with an ``object_to_world`` (4, 4) transform. Colours are RGB triples in [0, 1] or
any colour string matplotlib knows (``"#e0a030"``, ``"tab:blue"``, ``"white"``).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import InputError

__all__ = [
    "Color",
    "Drawable",
    "Mesh",
    "SkeletonPose",
    "SkeletonStyle",
    "as_color",
    "box",
    "capsule",
    "cylinder",
    "lamp",
    "plane",
    "sphere",
]

FloatArray: TypeAlias = NDArray[np.float64]
Color: TypeAlias = str | Sequence[float] | NDArray[np.floating]


def as_color(value: object, name: str = "color") -> NDArray[np.float32]:
    """An RGB colour (3,) float32 in [0, 1] from a triple or a matplotlib colour string."""
    if isinstance(value, str):
        from matplotlib.colors import to_rgb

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


def _matrix4(value: ArrayLike, name: str) -> FloatArray:
    m = np.array(value, dtype=np.float64)
    if m.shape != (4, 4) or not np.isfinite(m).all():
        raise InputError(f"{name}: expected a finite (4, 4) transform, found shape {m.shape}")
    return m


# --------------------------------------------------------------------------- meshes
@dataclass(frozen=True, eq=False, init=False)
class Mesh:
    """A triangle mesh with one colour, drawn flat-shaded.

    Attributes:
        vertices: (V, 3) float64 in the mesh's own frame, world length unit.
        faces: (T, 3) int64 vertex indices of each triangle.
        color: (3,) float32 RGB in [0, 1].
        object_to_world: (4, 4) placement of the mesh's frame in the world.
        shadow: whether it casts a contact shadow on the ground.
        closed: True for a closed surface whose faces all wind counter-clockwise seen from
            outside (every primitive but ``plane``): its faces turned away from the camera
            are skipped. False (the default) draws every face from both sides.
        name: a label (for messages).
    """

    vertices: FloatArray
    faces: NDArray[np.int64]
    color: NDArray[np.float32]
    object_to_world: FloatArray
    shadow: bool
    closed: bool
    name: str
    _local: FloatArray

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
    ) -> None:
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
        m = np.eye(4) if object_to_world is None else _matrix4(object_to_world, name)
        local = v[f]
        for a in (v, f, m, local):
            a.setflags(write=False)
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "faces", f)
        object.__setattr__(self, "color", as_color(color, f"{name}.color"))
        object.__setattr__(self, "object_to_world", m)
        object.__setattr__(self, "shadow", bool(shadow))
        object.__setattr__(self, "closed", bool(closed))
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "_local", local)

    def transformed(self, matrix: ArrayLike) -> Mesh:
        """The same mesh moved by ``matrix`` (4, 4): ``object_to_world = matrix @ current``.

        A mirroring matrix (negative determinant) turns the faces inside out, so the result
        is no longer ``closed`` (it is drawn two-sided).
        """
        m = _matrix4(matrix, self.name)
        closed = self.closed and bool(np.linalg.det(m[:3, :3]) > 0.0)
        return self._copy(object_to_world=m @ self.object_to_world, closed=closed)

    def _copy(self, **changes: object) -> Mesh:
        new = object.__new__(Mesh)
        for name in ("vertices", "faces", "color", "object_to_world", "shadow", "closed"):
            object.__setattr__(new, name, changes.get(name, getattr(self, name)))
        object.__setattr__(new, "name", self.name)
        object.__setattr__(new, "_local", self._local)
        return new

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
        """The same mesh in another colour."""
        return self._copy(color=as_color(color, f"{self.name}.color"))

    def world_vertices(self) -> FloatArray:
        """(V, 3) vertices in world space."""
        m = self.object_to_world
        return self.vertices @ m[:3, :3].T + m[:3, 3]

    # Renderer protocol ----------------------------------------------------------
    def camera_triangles(
        self, world_to_camera: FloatArray
    ) -> tuple[FloatArray, NDArray[np.float32]]:
        """(T, 3, 3) camera-space triangles and their (T, 3) base colours."""
        m = world_to_camera @ self.object_to_world
        tris = self._local @ m[:3, :3].T + m[:3, 3]
        return tris, np.broadcast_to(self.color, (tris.shape[0], 3))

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


def _check_positive(value: float, name: str) -> float:
    v = float(value)
    if not (v > 0.0 and math.isfinite(v)):
        raise InputError(f"{name}: expected a positive length, found {value!r}")
    return v


@functools.lru_cache(maxsize=8)
def _icosphere(subdivisions: int) -> tuple[FloatArray, NDArray[np.int64]]:
    """Unit icosphere: (V, 3) vertices on the unit sphere and (T, 3) outward faces."""
    p = (1.0 + math.sqrt(5.0)) / 2.0
    verts = [
        (-1, p, 0), (1, p, 0), (-1, -p, 0), (1, -p, 0),
        (0, -1, p), (0, 1, p), (0, -1, -p), (0, 1, -p),
        (p, 0, -1), (p, 0, 1), (-p, 0, -1), (-p, 0, 1),
    ]  # fmt: skip
    faces = [
        (0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11),
        (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6), (7, 1, 8),
        (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9),
        (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1),
    ]  # fmt: skip
    vs = [np.array(v, dtype=np.float64) / np.linalg.norm(v) for v in verts]
    for _ in range(subdivisions):
        cache: dict[tuple[int, int], int] = {}

        def mid(a: int, b: int, cache: dict[tuple[int, int], int] = cache) -> int:
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = vs[a] + vs[b]
                vs.append(m / np.linalg.norm(m))
                cache[key] = len(vs) - 1
            return cache[key]

        new = []
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new
    v_arr = np.array(vs)
    f_arr = np.array(faces, dtype=np.int64)
    v_arr.setflags(write=False)
    f_arr.setflags(write=False)
    return v_arr, f_arr


def sphere(radius: float = 0.5, color: Color = "#c8c8c8", *, subdivisions: int = 2) -> Mesh:
    """An icosphere of ``radius`` around the origin (``subdivisions`` 2: 320 faces)."""
    r = _check_positive(radius, "sphere.radius")
    if not 0 <= int(subdivisions) <= 5:
        raise InputError(f"sphere.subdivisions: expected 0..5, found {subdivisions!r}")
    v, f = _icosphere(int(subdivisions))
    return Mesh(v * r, f, color, closed=True, name="sphere")


def box(size: ArrayLike = 1.0, color: Color = "#c8c8c8") -> Mesh:
    """An axis-aligned box centred on the origin; ``size`` is the edge length(s), () or (3,)."""
    s = np.broadcast_to(np.asarray(size, dtype=np.float64), (3,))
    for i, n in enumerate("xyz"):
        _check_positive(float(s[i]), f"box.size.{n}")
    corners = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    faces = [(a, b, c) for a, b, c, _ in quads] + [(a, c, d) for a, _, c, d in quads]
    return Mesh(corners * s, faces, color, closed=True, name="box")


def cylinder(
    radius: float = 0.5,
    height: float = 1.0,
    color: Color = "#c8c8c8",
    *,
    top_radius: float | None = None,
    segments: int = 24,
) -> Mesh:
    """A capped cylinder along ``y`` from ``-height/2`` to ``height/2``.

    ``top_radius`` makes a frustum (0 gives a cone); ``segments`` sides around the axis.
    """
    r0 = _check_positive(radius, "cylinder.radius")
    h = _check_positive(height, "cylinder.height")
    r1 = r0 if top_radius is None else float(top_radius)
    if not (r1 >= 0.0 and math.isfinite(r1)):
        raise InputError(f"cylinder.top_radius: expected a length >= 0, found {top_radius!r}")
    n = int(segments)
    if not 3 <= n <= 256:
        raise InputError(f"cylinder.segments: expected 3..256, found {segments!r}")
    a = 2.0 * np.pi * np.arange(n) / n
    ring = np.stack([np.cos(a), np.zeros(n), -np.sin(a)], axis=1)
    bottom = ring * r0 + [0.0, -0.5 * h, 0.0]
    top = ring * r1 + [0.0, 0.5 * h, 0.0]
    verts = np.concatenate([bottom, top, [[0.0, -0.5 * h, 0.0], [0.0, 0.5 * h, 0.0]]])
    i = np.arange(n)
    j = (i + 1) % n
    side = np.concatenate([np.stack([i, j, n + j], 1), np.stack([i, n + j, n + i], 1)])
    caps = np.concatenate([np.stack([np.full(n, 2 * n), j, i], 1)])
    caps_top = np.stack([np.full(n, 2 * n + 1), n + i, n + j], 1)
    return Mesh(verts, np.concatenate([side, caps, caps_top]), color, closed=True, name="cylinder")


def capsule(
    radius: float = 0.25,
    length: float = 1.0,
    color: Color = "#c8c8c8",
    *,
    segments: int = 16,
    rings: int = 4,
) -> Mesh:
    """A capsule along ``y``: hemispheres of ``radius`` centred at ``y = +-length/2``.

    The whole capsule spans ``length + 2 radius``; ``length`` may be 0 (a sphere).
    """
    r = _check_positive(radius, "capsule.radius")
    half = float(length) / 2.0
    if not (half >= 0.0 and math.isfinite(half)):
        raise InputError(f"capsule.length: expected a length >= 0, found {length!r}")
    n, m = int(segments), int(rings)
    if not (3 <= n <= 256 and 1 <= m <= 64):
        raise InputError(
            f"capsule: expected segments in 3..256 and rings in 1..64, found {segments}, {rings}"
        )
    a = 2.0 * np.pi * np.arange(n) / n
    # Latitudes from the bottom pole to the top pole; the equator appears twice (the two
    # hemispheres' rims), which gives the straight middle.
    lat = np.concatenate(
        [np.linspace(-np.pi / 2, 0.0, m + 1)[1:], np.linspace(0.0, np.pi / 2, m + 1)[:-1]]
    )
    offs = np.concatenate([np.full(m, -half), np.full(m, half)])
    rows = [
        np.stack(
            [
                r * np.cos(la) * np.cos(a),
                np.full(n, r * np.sin(la) + o),
                -r * np.cos(la) * np.sin(a),
            ],
            axis=1,
        )
        for la, o in zip(lat, offs, strict=True)
    ]
    verts = np.concatenate([*rows, [[0.0, -half - r, 0.0], [0.0, half + r, 0.0]]])
    faces = []
    i = np.arange(n)
    j = (i + 1) % n
    nrows = len(rows)
    for k in range(nrows - 1):
        lo, hi = k * n, (k + 1) * n
        faces.append(np.stack([lo + i, lo + j, hi + j], 1))
        faces.append(np.stack([lo + i, hi + j, hi + i], 1))
    bottom, top = nrows * n, nrows * n + 1
    faces.append(np.stack([np.full(n, bottom), j, i], 1))
    faces.append(np.stack([np.full(n, top), (nrows - 1) * n + i, (nrows - 1) * n + j], 1))
    return Mesh(verts, np.concatenate(faces), color, closed=True, name="capsule")


def plane(size: ArrayLike = 1.0, color: Color = "#c8c8c8", *, shadow: bool = False) -> Mesh:
    """A flat rectangle in the ``xz`` plane (normal ``+y``); ``size`` is () or (2,) (x, z).

    Drawn from both sides. It casts no contact shadow unless ``shadow`` (a mat lying on the
    floor should not darken the floor around it).
    """
    s = np.broadcast_to(np.asarray(size, dtype=np.float64), (2,))
    _check_positive(float(s[0]), "plane.size.x")
    _check_positive(float(s[1]), "plane.size.z")
    x, z = 0.5 * s
    verts = [(-x, 0.0, -z), (x, 0.0, -z), (x, 0.0, z), (-x, 0.0, z)]
    return Mesh(verts, [(0, 2, 1), (0, 3, 2)], color, shadow=shadow, name="plane")


def _aim(mesh: Mesh, start: FloatArray, end: FloatArray) -> Mesh:
    """A ``+y``-axis mesh centred on the origin, turned and moved to span start..end."""
    axis = end - start
    length = float(np.linalg.norm(axis))
    y = axis / length
    ref = np.array([0.0, 0.0, 1.0]) if abs(y[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.cross(y, ref)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    t = np.eye(4)
    t[:3, 0], t[:3, 1], t[:3, 2] = x, y, z
    t[:3, 3] = 0.5 * (start + end)
    return mesh.transformed(t)


def lamp(
    base: float = 0.5,
    elbow: float = -1.0,
    head: float = 2.6,
    *,
    scale: float = 1.0,
    color: Color = "#d9d9dc",
    shade_color: Color = "#e0a030",
    bulb_color: Color = "#fff6c0",
) -> list[Mesh]:
    """A Luxo-style desk lamp composed of primitives, standing on the ``xz`` plane.

    Args:
        base: tilt of the lower arm from vertical, radians (positive towards ``+x``).
        elbow: bend of the upper arm relative to the lower arm, radians.
        head: bend of the shade's axis relative to the upper arm, radians; the shade opens
            along that axis.
        scale: overall size; at 1 the arms are 1 unit long each.

    Returns the meshes (base disc, joints, arms, shade, bulb) in world space.
    """
    s = _check_positive(scale, "lamp.scale")
    arm, rad = 1.0 * s, 0.05 * s

    def direction(angle: float) -> FloatArray:
        return np.array([math.sin(angle), math.cos(angle), 0.0])

    foot = np.array([0.0, 0.08 * s, 0.0])
    knee = foot + arm * direction(base)
    wrist = knee + arm * direction(base + elbow)
    shade_dir = direction(base + elbow + head)
    parts = [
        cylinder(0.45 * s, 0.08 * s, color).placed(position=(0.0, 0.04 * s, 0.0)),
        sphere(1.6 * rad, color, subdivisions=1).placed(position=foot),
        _aim(capsule(rad, arm, color), foot, knee),
        sphere(1.6 * rad, color, subdivisions=1).placed(position=knee),
        _aim(capsule(rad, arm, color), knee, wrist),
        sphere(1.6 * rad, color, subdivisions=1).placed(position=wrist),
    ]
    shade_start = wrist
    shade_end = wrist + 0.45 * s * shade_dir
    parts.append(
        _aim(
            cylinder(0.12 * s, 0.45 * s, shade_color, top_radius=0.32 * s, segments=24),
            shade_start,
            shade_end,
        )
    )
    bulb = shade_end - 0.12 * s * shade_dir
    parts.append(sphere(0.12 * s, bulb_color, subdivisions=1).placed(position=bulb))
    return parts


# ------------------------------------------------------------------------ skeletons
@dataclass(frozen=True)
class SkeletonStyle:
    """How a skeleton is drawn.

    Attributes:
        color: bones' colour. joint_color: joints' colour.
        joint_radius: radius of the joint spheres, world length unit; None chooses one
            from the pose's size (1.2 % of its bounding-box diagonal, at least 6 % of the
            median bone).
        bone_width: the octahedral bone's half-width as a fraction of its length (0.1
            as Blender draws them), capped at ``max_bone_width`` times the joint radius.
        max_bone_width: see ``bone_width``.
        bone_colors: optional (J, 3) colours, one per bone, indexed by the bone's child
            joint. joint_colors: optional (J, 3) colours per joint.
        shadow: whether the skeleton casts a contact shadow.
    """

    color: Color = "#e0a030"
    joint_color: Color = "#f2f2f2"
    joint_radius: float | None = None
    bone_width: float = 0.1
    max_bone_width: float = 1.6
    bone_colors: Sequence[Color] | NDArray[np.floating] | None = None
    joint_colors: Sequence[Color] | NDArray[np.floating] | None = None
    shadow: bool = True


def auto_joint_radius(positions: FloatArray, parents: NDArray[np.int64]) -> float:
    """The default joint radius of a pose (see :class:`SkeletonStyle`), world length unit."""
    diag = float(np.linalg.norm(positions.max(axis=0) - positions.min(axis=0)))
    child = np.nonzero(parents >= 0)[0]
    lengths = np.linalg.norm(positions[child] - positions[parents[child]], axis=1)
    lengths = lengths[lengths > 1e-12 * max(diag, 1e-300)]
    median = float(np.median(lengths)) if lengths.size else 0.0
    r = max(0.012 * diag, 0.06 * median)
    return r if r > 0.0 else 1.0


@functools.lru_cache(maxsize=4)
def _unit_sphere_triangles(subdivisions: int) -> FloatArray:
    v, f = _icosphere(subdivisions)
    t = v[f]
    t.setflags(write=False)
    return t


_BONE_FACES = np.array(
    [(0, 1 + (k + 1) % 4, 1 + k) for k in range(4)]
    + [(5, 1 + k, 1 + (k + 1) % 4) for k in range(4)]
)


@dataclass(frozen=True, eq=False, init=False)
class SkeletonPose:
    """One frame of a skeleton: joint world positions and the parent of each joint.

    Drawn as octahedral bones from each parent to its child and a sphere at each joint.

    Attributes:
        positions: (J, 3) joint positions in world space, world length unit.
        parents: (J,) int64 parent index of each joint, -1 for a root.
        joint_radius: the joint spheres' radius (resolved from the style).
        bone_rgb: (J, 3) float32 colour of the bone ending at each joint.
        joint_rgb: (J, 3) float32 colour of each joint.
        style: the style it was made with.
    """

    positions: FloatArray
    parents: NDArray[np.int64]
    joint_radius: float
    bone_rgb: NDArray[np.float32]
    joint_rgb: NDArray[np.float32]
    style: SkeletonStyle

    def __init__(
        self, positions: ArrayLike, parents: ArrayLike, style: SkeletonStyle | None = None
    ) -> None:
        pos = np.array(positions, dtype=np.float64)
        if pos.ndim == 3 and pos.shape[1:] == (4, 4):
            pos = pos[:, :3, 3].copy()
        if pos.ndim != 2 or pos.shape[1] != 3 or pos.shape[0] == 0:
            raise InputError(
                "skeleton.positions: expected (J, 3) joint positions or (J, 4, 4) "
                f"joint_to_world transforms, found shape {np.shape(positions)}"
            )
        if not np.isfinite(pos).all():
            j = int(np.argwhere(~np.isfinite(pos))[0, 0])
            raise InputError(f"skeleton.positions[{j}]: expected finite numbers, found {pos[j]}")
        par = check_parents(parents, pos.shape[0])
        st = style if style is not None else SkeletonStyle()
        self._init(pos, par, st, *resolve_style(st, pos, par))

    def _init(
        self,
        pos: FloatArray,
        par: NDArray[np.int64],
        style: SkeletonStyle,
        radius: float,
        bone_rgb: NDArray[np.float32],
        joint_rgb: NDArray[np.float32],
    ) -> None:
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "parents", par)
        object.__setattr__(self, "joint_radius", radius)
        object.__setattr__(self, "bone_rgb", bone_rgb)
        object.__setattr__(self, "joint_rgb", joint_rgb)
        object.__setattr__(self, "style", style)

    @classmethod
    def _trusted(
        cls,
        pos: FloatArray,
        par: NDArray[np.int64],
        style: SkeletonStyle,
        resolved: tuple[float, NDArray[np.float32], NDArray[np.float32]],
    ) -> SkeletonPose:
        """A pose from inputs validated once by the caller (no checks: hot path)."""
        self = object.__new__(cls)
        self._init(pos, par, style, *resolved)
        return self

    # Renderer protocol ----------------------------------------------------------
    closed = True  # bones and joints are closed, outward-wound surfaces

    def camera_triangles(
        self, world_to_camera: FloatArray
    ) -> tuple[FloatArray, NDArray[np.float32]]:
        """(T, 3, 3) camera-space triangles (bones, then joints) and (T, 3) base colours."""
        rot, off = world_to_camera[:3, :3], world_to_camera[:3, 3]
        pc = self.positions @ rot.T + off
        r = self.joint_radius
        unit = _unit_sphere_triangles(1)
        joints = (pc[:, None, None, :] + r * unit[None]).reshape(-1, 3, 3)
        joint_cols = np.repeat(self.joint_rgb, unit.shape[0], axis=0)
        child = np.nonzero(self.parents >= 0)[0]
        head = pc[self.parents[child]]
        axis = pc[child] - head
        length = np.linalg.norm(axis, axis=1)
        keep = length > 1e-9 * r
        if not keep.any():
            return joints, joint_cols
        child, head, axis, length = child[keep], head[keep], axis[keep], length[keep]
        along = axis / length[:, None]
        ref = rot[:, 1]  # world up seen from the camera
        a = np.cross(along, ref)
        an = np.linalg.norm(a, axis=1)
        bad = an < 1e-6
        if bad.any():
            a[bad] = np.cross(along[bad], [1.0, 0.0, 0.0])
            an[bad] = np.linalg.norm(a[bad], axis=1)
            bad2 = an < 1e-6
            a[bad2] = np.cross(along[bad2], [0.0, 0.0, 1.0])
            an[bad2] = np.linalg.norm(a[bad2], axis=1)
        a /= an[:, None]
        b = np.cross(along, a)
        width = np.minimum(self.style.bone_width * length, self.style.max_bone_width * r)
        centre = head + 0.1 * axis
        wa = a * width[:, None]
        wb = b * width[:, None]
        verts = np.stack(
            [head, centre + wa, centre + wb, centre - wa, centre - wb, head + axis], axis=1
        )
        bones = verts[:, _BONE_FACES].reshape(-1, 3, 3)
        bone_cols = np.repeat(self.bone_rgb[child], 8, axis=0)
        return np.concatenate([bones, joints]), np.concatenate([bone_cols, joint_cols])

    def shadow_casters(
        self, normal: FloatArray, height: float
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Contact-shadow blobs at the joints and the bones' midpoints.

        Returns centres (B, 3), radii (B,), clearances above the ground (B,) and the
        reach (B,), the clearance at which a blob has faded out; world length unit.
        """
        if not self.style.shadow:
            empty = np.zeros(0)
            return np.zeros((0, 3)), empty, empty, empty
        r = self.joint_radius
        child = np.nonzero(self.parents >= 0)[0]
        mids = 0.5 * (self.positions[child] + self.positions[self.parents[child]])
        pts = np.concatenate([self.positions, mids])
        clearance = pts @ normal - height - r
        n = pts.shape[0]
        return pts, np.full(n, 3.0 * r), clearance, np.full(n, 30.0 * r)


Drawable: TypeAlias = Mesh | SkeletonPose


def check_parents(parents: ArrayLike, joints: int) -> NDArray[np.int64]:
    """Validated (J,) parent indices: -1 for a root, else another joint's index."""
    p_in = np.asarray(parents)
    if p_in.shape != (joints,) or (p_in.size and not np.issubdtype(p_in.dtype, np.integer)):
        raise InputError(
            f"skeleton.parents: expected ({joints},) integer parent indices (-1 for a root), "
            f"found shape {p_in.shape} of {p_in.dtype}"
        )
    p = p_in.astype(np.int64)
    bad = (p < -1) | (p >= joints) | (p == np.arange(joints))
    if bad.any():
        j = int(np.argmax(bad))
        raise InputError(
            f"skeleton.parents[{j}]: expected -1 or another joint in 0..{joints - 1}, "
            f"found {int(p[j])}"
        )
    p.setflags(write=False)
    return p


def resolve_style(
    style: SkeletonStyle, positions: FloatArray, parents: NDArray[np.int64]
) -> tuple[float, NDArray[np.float32], NDArray[np.float32]]:
    """The joint radius and the (J, 3) bone and joint colours that ``style`` asks for."""
    j = positions.shape[0]
    if style.joint_radius is None:
        radius = auto_joint_radius(positions, parents)
    else:
        radius = _check_positive(style.joint_radius, "style.joint_radius")
    for name in ("bone_width", "max_bone_width"):
        _check_positive(getattr(style, name), f"style.{name}")

    def per_joint(
        value: Sequence[Color] | NDArray[np.floating] | None, fallback: Color, name: str
    ) -> NDArray[np.float32]:
        if value is None:
            return np.tile(as_color(fallback, f"style.{name}"), (j, 1))
        if isinstance(value, str):
            return np.tile(as_color(value, f"style.{name}"), (j, 1))
        seq = list(value)
        if len(seq) != j:
            raise InputError(
                f"style.{name}: expected {j} colours (one per joint), found {len(seq)}"
            )
        return np.stack([as_color(c, f"style.{name}[{i}]") for i, c in enumerate(seq)])

    return (
        radius,
        per_joint(style.bone_colors, style.color, "bone_colors"),
        per_joint(style.joint_colors, style.joint_color, "joint_colors"),
    )
