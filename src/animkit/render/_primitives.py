"""The primitive shapes: sphere, box, cylinder, capsule, plane and a desk lamp.

Each is built around its local origin with ``+y`` as its axis (cylinders, capsules, the
lamp) and placed with :meth:`Mesh.placed` or :meth:`Mesh.transformed`. Curved primitives
are smooth-shaded and, unless their tessellation is given, rebuilt by the renderer at the
detail their size on screen needs (see :func:`animkit.render._mesh.segments_for`).
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import InputError
from animkit.render._mesh import (
    Color,
    Geometry,
    Mesh,
    as_color,
    check_positive,
    merge,
    segments_for,
)
from animkit.typing import FloatArray

__all__ = ["box", "capsule", "cylinder", "lamp", "plane", "sphere"]


@functools.lru_cache(maxsize=8)
def icosphere(subdivisions: int) -> tuple[FloatArray, NDArray[np.int64]]:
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


def _subdivisions_for(radius: float) -> int:
    """Icosphere level whose edges turn no more than a polygon of ``segments_for(radius)``
    sides (an icosahedron's edges span 63.4 degrees, about 5.7 of them around)."""
    n = segments_for(radius)
    return int(min(5, max(1, math.ceil(math.log2(n / 5.67)))))


@functools.lru_cache(maxsize=64)
def _sphere_geometry(radius: float, subdivisions: int) -> Geometry:
    v, f = icosphere(subdivisions)
    return Geometry(v * radius, f, v, None)


def sphere(
    radius: float = 0.5, color: Color = "#c8c8c8", *, subdivisions: int | None = None
) -> Mesh:
    """An icosphere of ``radius`` around the origin, smooth-shaded.

    ``subdivisions`` fixes the tessellation (0..5; 2 gives 320 faces); by default the
    renderer picks it from the sphere's size on screen (the mesh as built has 2).
    """
    r = check_positive(radius, "sphere.radius")
    if subdivisions is not None and not 0 <= int(subdivisions) <= 5:
        raise InputError(f"sphere.subdivisions: expected 0..5, found {subdivisions!r}")
    g = _sphere_geometry(r, 2 if subdivisions is None else int(subdivisions))
    detail = None
    if subdivisions is None:
        detail = functools.partial(_sphere_at, r)
    return Mesh(g.vertices, g.faces, color, closed=True, name="sphere", normals=g.normals,
                detail=detail)  # fmt: skip


def _sphere_at(radius: float, screen: float) -> Geometry:
    return _sphere_geometry(radius, _subdivisions_for(screen))


def box(size: ArrayLike = 1.0, color: Color = "#c8c8c8") -> Mesh:
    """An axis-aligned box centred on the origin; ``size`` is the edge length(s), () or (3,)."""
    s = np.broadcast_to(np.asarray(size, dtype=np.float64), (3,))
    for i, n in enumerate("xyz"):
        check_positive(float(s[i]), f"box.size.{n}")
    corners = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    faces = [(a, b, c) for a, b, c, _ in quads] + [(a, c, d) for a, _, c, d in quads]
    return Mesh(corners * s, faces, color, closed=True, name="box")


@functools.lru_cache(maxsize=64)
def _cylinder_geometry(r0: float, r1: float, h: float, n: int) -> Geometry:
    """Side rings (smooth normals along the frustum's slant) and separate flat caps."""
    a = 2.0 * np.pi * np.arange(n) / n
    ring = np.stack([np.cos(a), np.zeros(n), -np.sin(a)], axis=1)
    bottom = ring * r0 + [0.0, -0.5 * h, 0.0]
    top = ring * r1 + [0.0, 0.5 * h, 0.0]
    slant = ring * h + [0.0, r0 - r1, 0.0]  # outward normal of the side
    down, up = np.tile([0.0, -1.0, 0.0], (n, 1)), np.tile([0.0, 1.0, 0.0], (n, 1))
    centres = [[0.0, -0.5 * h, 0.0], [0.0, 0.5 * h, 0.0]]
    verts = np.concatenate([bottom, top, bottom, top, centres])
    normals = np.concatenate([slant, slant, down, up, [[0.0, -1.0, 0.0], [0.0, 1.0, 0.0]]])
    i = np.arange(n)
    j = (i + 1) % n
    side = np.concatenate([np.stack([i, j, n + j], 1), np.stack([i, n + j, n + i], 1)])
    cap_bottom = np.stack([np.full(n, 4 * n), 2 * n + j, 2 * n + i], 1)
    cap_top = np.stack([np.full(n, 4 * n + 1), 3 * n + i, 3 * n + j], 1)
    faces = np.concatenate([side, cap_bottom, cap_top])
    return Geometry(verts, faces, normals / np.linalg.norm(normals, axis=1)[:, None], None)


def cylinder(
    radius: float = 0.5,
    height: float = 1.0,
    color: Color = "#c8c8c8",
    *,
    top_radius: float | None = None,
    segments: int | None = None,
) -> Mesh:
    """A capped cylinder along ``y`` from ``-height/2`` to ``height/2``, smooth-sided.

    ``top_radius`` makes a frustum (0 gives a cone); ``segments`` fixes the sides around
    the axis (3..256); by default the renderer picks them from the size on screen (the
    mesh as built has 24).
    """
    r0 = check_positive(radius, "cylinder.radius")
    h = check_positive(height, "cylinder.height")
    r1 = r0 if top_radius is None else float(top_radius)
    if not (r1 >= 0.0 and math.isfinite(r1)):
        raise InputError(f"cylinder.top_radius: expected a length >= 0, found {top_radius!r}")
    if segments is not None and not 3 <= int(segments) <= 256:
        raise InputError(f"cylinder.segments: expected 3..256, found {segments!r}")
    g = _cylinder_geometry(r0, r1, h, 24 if segments is None else int(segments))
    detail = None
    if segments is None:
        detail = functools.partial(_cylinder_at, r0, r1, h)
    return Mesh(g.vertices, g.faces, color, closed=True, name="cylinder", normals=g.normals,
                detail=detail)  # fmt: skip


def _cylinder_at(r0: float, r1: float, h: float, screen: float) -> Geometry:
    # the rim's share of the bounding sphere's radius on screen
    rim = max(r0, r1) / math.hypot(max(r0, r1), 0.5 * h)
    return _cylinder_geometry(r0, r1, h, segments_for(screen * rim))


@functools.lru_cache(maxsize=64)
def _capsule_geometry(r: float, half: float, n: int, m: int) -> Geometry:
    a = 2.0 * np.pi * np.arange(n) / n
    # Latitudes from the bottom pole to the top pole; the equator appears twice (the two
    # hemispheres' rims), which gives the straight middle.
    lat = np.concatenate(
        [np.linspace(-np.pi / 2, 0.0, m + 1)[1:], np.linspace(0.0, np.pi / 2, m + 1)[:-1]]
    )
    offs = np.concatenate([np.full(m, -half), np.full(m, half)])
    dirs = [
        np.stack([np.cos(la) * np.cos(a), np.full(n, np.sin(la)), -np.cos(la) * np.sin(a)], 1)
        for la in lat
    ]
    rows = [r * d + [0.0, o, 0.0] for d, o in zip(dirs, offs, strict=True)]
    verts = np.concatenate([*rows, [[0.0, -half - r, 0.0], [0.0, half + r, 0.0]]])
    normals = np.concatenate([*dirs, [[0.0, -1.0, 0.0], [0.0, 1.0, 0.0]]])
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
    return Geometry(verts, np.concatenate(faces), normals, None)


def capsule(
    radius: float = 0.25,
    length: float = 1.0,
    color: Color = "#c8c8c8",
    *,
    segments: int | None = None,
    rings: int | None = None,
) -> Mesh:
    """A capsule along ``y``: hemispheres of ``radius`` centred at ``y = +-length/2``.

    The whole capsule spans ``length + 2 radius``; ``length`` may be 0 (a sphere).
    ``segments`` (3..256) around and ``rings`` (1..64) per hemisphere fix the
    tessellation; by default the renderer picks it from the size on screen (the mesh as
    built has 16 and 4).
    """
    r = check_positive(radius, "capsule.radius")
    half = float(length) / 2.0
    if not (half >= 0.0 and math.isfinite(half)):
        raise InputError(f"capsule.length: expected a length >= 0, found {length!r}")
    n, m = 16 if segments is None else int(segments), 4 if rings is None else int(rings)
    if not (3 <= n <= 256 and 1 <= m <= 64):
        raise InputError(
            f"capsule: expected segments in 3..256 and rings in 1..64, found {segments}, {rings}"
        )
    g = _capsule_geometry(r, half, n, m)
    detail = None
    if segments is None and rings is None:
        detail = functools.partial(_capsule_at, r, half)
    return Mesh(g.vertices, g.faces, color, closed=True, name="capsule", normals=g.normals,
                detail=detail)  # fmt: skip


def _capsule_at(r: float, half: float, screen: float) -> Geometry:
    n = segments_for(screen * r / (r + half))
    return _capsule_geometry(r, half, n, max(2, n // 4))


def plane(size: ArrayLike = 1.0, color: Color = "#c8c8c8", *, shadow: bool = False) -> Mesh:
    """A flat rectangle in the ``xz`` plane (normal ``+y``); ``size`` is () or (2,) (x, z).

    Drawn from both sides. It casts no shadow unless ``shadow`` (a mat lying on the floor
    should not darken the floor around it).
    """
    s = np.broadcast_to(np.asarray(size, dtype=np.float64), (2,))
    check_positive(float(s[0]), "plane.size.x")
    check_positive(float(s[1]), "plane.size.z")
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
) -> Mesh:
    """A Luxo-style desk lamp composed of primitives, standing on the ``xz`` plane.

    Args:
        base: tilt of the lower arm from vertical, radians (positive towards ``+x``).
        elbow: bend of the upper arm relative to the lower arm, radians.
        head: bend of the shade's axis relative to the upper arm, radians; the shade opens
            along that axis.
        scale: overall size; at 1 the arms are 1 unit long each.
        color, shade_color, bulb_color: the body's, the shade's and the bulb's colours.

    Returns one mesh (base disc, joints, arms, shade, bulb) with a colour per face.
    """
    s = check_positive(scale, "lamp.scale")
    colors = tuple(
        tuple(float(v) for v in as_color(c, f"lamp.{name}"))
        for c, name in ((color, "color"), (shade_color, "shade_color"), (bulb_color, "bulb_color"))
    )
    angles = (float(base), float(elbow), float(head))
    if not all(math.isfinite(v) for v in angles):
        raise InputError(f"lamp: expected finite angles, found {angles}")
    g = _lamp_geometry(angles, s, colors, 2)
    detail = functools.partial(_lamp_at, angles, s, colors)
    return Mesh(g.vertices, g.faces, color, closed=True, name="lamp", normals=g.normals,
                face_colors=g.face_colors, detail=detail)  # fmt: skip


def _lamp_at(
    angles: tuple[float, float, float], s: float, colors: object, screen: float
) -> Geometry:
    # the arms' share of the lamp's size on screen decides the detail of every part
    return _lamp_geometry(angles, s, colors, min(4, max(1, segments_for(screen * 0.08) // 12)))


@functools.lru_cache(maxsize=32)
def _lamp_geometry(
    angles: tuple[float, float, float],
    s: float,
    colors: tuple[tuple[float, float, float], ...],
    level: int,
) -> Geometry:
    base, elbow, head = angles
    body, shade, bulb_c = colors
    arm, rad = 1.0 * s, 0.05 * s
    n = 8 * level + 8

    def direction(angle: float) -> FloatArray:
        return np.array([math.sin(angle), math.cos(angle), 0.0])

    def joint(at: FloatArray) -> Mesh:
        return sphere(1.6 * rad, body, subdivisions=level).placed(position=at)

    foot = np.array([0.0, 0.08 * s, 0.0])
    knee = foot + arm * direction(base)
    wrist = knee + arm * direction(base + elbow)
    shade_dir = direction(base + elbow + head)
    rod = capsule(rad, arm, body, segments=n, rings=max(2, level))
    parts = [
        cylinder(0.45 * s, 0.08 * s, body, segments=4 * n).placed(position=(0.0, 0.04 * s, 0.0)),
        joint(foot),
        _aim(rod, foot, knee),
        joint(knee),
        _aim(rod, knee, wrist),
        joint(wrist),
    ]
    shade_end = wrist + 0.45 * s * shade_dir
    cone = cylinder(0.12 * s, 0.45 * s, shade, top_radius=0.32 * s, segments=2 * n)
    parts.append(_aim(cone, wrist, shade_end))
    bulb = shade_end - 0.12 * s * shade_dir
    parts.append(sphere(0.12 * s, bulb_c, subdivisions=level).placed(position=bulb))
    return merge(parts, "lamp")
