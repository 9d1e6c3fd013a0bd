"""Meshes written into glTF files: bone shapes for skeletons, primitives for scene objects.

Every function returns ``(positions (V, 3), normals (V, 3), indices (3 T,))`` with
counter-clockwise triangles seen from outside and unit normals (flat for the bones and
boxes, smooth for the round shapes), in the length unit of the input.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from animkit.typing import FloatArray

__all__ = ["bones", "markers", "shape"]

Mesh = tuple[FloatArray, FloatArray, NDArray[np.int64]]


def _perpendiculars(d: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Two unit vectors (N, 3) perpendicular to unit ``d`` (N, 3) and to each other."""
    helper = np.where(
        (np.abs(d[:, 1]) < 0.9)[:, None], np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])
    )
    u = np.cross(d, helper)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(d, u)
    return u, v


def _flat(corners: FloatArray, centers: FloatArray) -> Mesh:
    """Triangles (N, T, 3, 3) with flat normals, wound outward from ``centers`` (N, 3)."""
    n, t = corners.shape[:2]
    e1 = corners[:, :, 1] - corners[:, :, 0]
    e2 = corners[:, :, 2] - corners[:, :, 0]
    normal = np.cross(e1, e2)
    outward = np.einsum("ntk,ntk->nt", normal, corners.mean(axis=2) - centers[:, None])
    flip = outward < 0
    corners = corners.copy()
    corners[flip] = corners[flip][:, [0, 2, 1]]
    normal[flip] *= -1.0
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    positions = corners.reshape(-1, 3)
    normals = np.repeat(normal.reshape(-1, 3), 3, axis=0)
    indices = np.arange(n * t * 3, dtype=np.int64)
    return positions, normals, indices


def _octahedra(heads: FloatArray, tips: FloatArray, width: FloatArray, at: float) -> Mesh:
    """One octahedron per row: from ``heads`` (N, 3) to ``tips`` (N, 3), its square waist
    of half-diagonal ``width`` (N,) at fraction ``at`` of the way."""
    axis = tips - heads
    length = np.linalg.norm(axis, axis=1)
    d = axis / length[:, None]
    u, v = _perpendiculars(d)
    waist_center = heads + at * axis
    ring = np.stack(
        [waist_center + width[:, None] * s for s in (u, v, -u, -v)], axis=1
    )  # (N, 4, 3)
    faces = []
    for k in range(4):
        a, b = ring[:, k], ring[:, (k + 1) % 4]
        faces.append(np.stack([heads, a, b], axis=1))
        faces.append(np.stack([tips, b, a], axis=1))
    corners = np.stack(faces, axis=1)  # (N, 8, 3, 3)
    return _flat(corners, waist_center)


def bones(heads: FloatArray, tips: FloatArray) -> Mesh:
    """Blender-like octahedral bones from each head (N, 3) to its tip (N, 3): 24 vertices
    (8 flat triangles) per bone, the waist at 20 % of the length, 10 % as wide."""
    length = np.linalg.norm(tips - heads, axis=1)
    return _octahedra(heads, tips, 0.1 * length, 0.2)


def markers(points: FloatArray, size: float) -> Mesh:
    """A small octahedron (diameter ``size``) around each point (N, 3), 24 vertices each."""
    up = np.array([0.0, 0.5 * size, 0.0])
    return _octahedra(points - up, points + up, np.full(points.shape[0], 0.5 * size), 0.5)


# -------------------------------------------------------------------- scene shapes
def _sphere(radius: float, rings: int = 12, segments: int = 24) -> Mesh:
    theta = np.linspace(0.0, np.pi, rings + 1)
    phi = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    n = np.stack([np.sin(th) * np.cos(ph), np.cos(th), -np.sin(th) * np.sin(ph)], -1)
    normals = n.reshape(-1, 3)
    positions = radius * normals
    cols = segments + 1
    tris = []
    for i in range(rings):
        for j in range(segments):
            a, b, c, d = i * cols + j, (i + 1) * cols + j, (i + 1) * cols + j + 1, i * cols + j + 1
            if i != 0:
                tris.append((a, b, d))
            if i != rings - 1:
                tris.append((b, c, d))
    return positions, normals, np.array(tris, dtype=np.int64).ravel()


def _box(size: FloatArray) -> Mesh:
    half = 0.5 * np.asarray(size, dtype=np.float64)
    quads = []
    normals = []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            n = np.zeros(3)
            n[axis] = sign
            u = np.zeros(3)
            v = np.zeros(3)
            u[(axis + 1) % 3] = 1.0
            v[(axis + 2) % 3] = 1.0
            c = n * half
            pu, pv = u * half, v * half
            quad = np.array([c - pu - pv, c + pu - pv, c + pu + pv, c - pu + pv])
            if sign < 0:
                quad = quad[::-1]
            quads.append(quad)
            normals.append(np.repeat(n[None], 4, axis=0))
    positions = np.concatenate(quads)
    idx = [(4 * f, 4 * f + 1, 4 * f + 2, 4 * f, 4 * f + 2, 4 * f + 3) for f in range(6)]
    return positions, np.concatenate(normals), np.array(idx, dtype=np.int64).ravel()


def _lathe(profile: FloatArray, profile_normals: FloatArray, segments: int = 24) -> Mesh:
    """A surface of revolution about +Y of a (radius, y) profile (M, 2), bottom to top."""
    phi = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    c, s = np.cos(phi), -np.sin(phi)
    r, y = profile[:, 0][:, None], profile[:, 1][:, None]
    nr, ny = profile_normals[:, 0][:, None], profile_normals[:, 1][:, None]
    positions = np.stack(
        [r * c, np.broadcast_to(y, r.shape * 0 + (len(profile), len(phi))), r * s], -1
    )
    normals = np.stack([nr * c, np.broadcast_to(ny, positions.shape[:2]), nr * s], -1)
    normals /= np.linalg.norm(normals, axis=-1, keepdims=True)
    cols = segments + 1
    tris = []
    for i in range(len(profile) - 1):
        if np.allclose(profile[i], profile[i + 1]):
            continue
        for j in range(segments):
            a, b, cc, d = i * cols + j, i * cols + j + 1, (i + 1) * cols + j + 1, (i + 1) * cols + j
            if profile[i, 0] > 1e-12:
                tris.append((a, b, cc))
            if profile[i + 1, 0] > 1e-12:
                tris.append((a, cc, d))
    return positions.reshape(-1, 3), normals.reshape(-1, 3), np.array(tris, dtype=np.int64).ravel()


def _cylinder(radius: float, height: float) -> Mesh:
    h = 0.5 * height
    profile = np.array([[0, -h], [radius, -h], [radius, -h], [radius, h], [radius, h], [0, h]])
    normals = np.array([[0, -1], [0, -1], [1, 0], [1, 0], [0, 1], [0, 1]], dtype=np.float64)
    return _lathe(profile.astype(np.float64), normals)


def _capsule(radius: float, length: float, rings: int = 6) -> Mesh:
    h = 0.5 * length
    a = np.linspace(-0.5 * np.pi, 0.0, rings + 1)
    bottom = np.stack([radius * np.cos(a), -h + radius * np.sin(a)], -1)
    bottom_n = np.stack([np.cos(a), np.sin(a)], -1)
    top = np.stack([radius * np.cos(-a[::-1]), h + radius * np.sin(-a[::-1])], -1)
    top_n = np.stack([np.cos(-a[::-1]), np.sin(-a[::-1])], -1)
    return _lathe(np.concatenate([bottom, top]), np.concatenate([bottom_n, top_n]))


def _plane(size: FloatArray) -> Mesh:
    hx, hz = 0.5 * float(size[0]), 0.5 * float(size[1])
    positions = np.array([[-hx, 0, -hz], [-hx, 0, hz], [hx, 0, hz], [hx, 0, -hz]], dtype=np.float64)
    normals = np.tile([0.0, 1.0, 0.0], (4, 1))
    return positions, normals, np.array([0, 1, 2, 0, 2, 3], dtype=np.int64)


def _quad(size: FloatArray) -> Mesh:
    """An image plane: (width, height) in the x-y plane facing +z, corners bottom-left,
    bottom-right, top-right, top-left (the order of ``_gltf_image.texcoords``)."""
    hx, hy = 0.5 * float(size[0]), 0.5 * float(size[1])
    positions = np.array([[-hx, -hy, 0], [hx, -hy, 0], [hx, hy, 0], [-hx, hy, 0]], dtype=np.float64)
    normals = np.tile([0.0, 0.0, 1.0], (4, 1))
    return positions, normals, np.array([0, 1, 2, 0, 2, 3], dtype=np.int64)


def _sizes(size: object, n: int, default: tuple[float, ...]) -> FloatArray:
    if size is None:
        return np.array(default, dtype=np.float64)
    a = np.atleast_1d(np.asarray(size, dtype=np.float64))
    if a.size == 1:
        return np.full(n, float(a[0])) if n > 1 else a
    return a


def shape(kind: str, size: object) -> Mesh:
    """The mesh of a scene object's ``shape`` and ``size`` (the scene file's meanings:
    sphere radius; box edge or [x, y, z]; cylinder radius or [radius, height]; capsule
    radius or [radius, length]; plane edge or [x, z]; lamp scale; image [width, height] in
    the x-y plane). Unknown shapes get a box."""
    if kind == "sphere":
        return _sphere(float(_sizes(size, 1, (0.5,))[0]))
    if kind == "cylinder":
        s = _sizes(size, 1, (0.5,))
        return _cylinder(float(s[0]), float(s[1]) if s.size > 1 else 2.0 * float(s[0]))
    if kind == "capsule":
        s = _sizes(size, 1, (0.25,))
        return _capsule(float(s[0]), float(s[1]) if s.size > 1 else 4.0 * float(s[0]))
    if kind == "plane":
        return _plane(_sizes(size, 2, (1.0, 1.0)))
    if kind == "image":
        return _quad(_sizes(size, 2, (1.0, 1.0)))
    if kind == "lamp":
        scale = float(_sizes(size, 1, (1.0,))[0])
        return _sphere(0.15 * scale)
    return _box(_sizes(size, 3, (1.0, 1.0, 1.0)))
