"""What the renderer draws: meshes, primitive shapes and skeleton poses.

Every drawable is immutable and knows how to turn itself into camera-space triangles
with a base colour each (smooth surfaces also with normals), and into the triangles of
the shadow it casts. Lengths are in the world's length unit; primitives are built
around their local origin with ``+y`` as their axis (cylinders, capsules, the lamp) and
placed with an ``object_to_world`` (4, 4) transform. Colours are RGB triples in [0, 1] or
any colour string matplotlib knows (``"#e0a030"``, ``"tab:blue"``, ``"white"``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import InputError
from animkit.render._mesh import Color, Mesh, as_color, check_positive
from animkit.render._primitives import box, capsule, cylinder, icosphere, lamp, plane, sphere

__all__ = [
    "PRIMITIVES",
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
        shadow: whether the skeleton casts a contact shadow (soft blobs under its joints).
        cast_shadow: whether it also casts the key light's shadow on the ground (off by
            default: drawing it costs a quarter of a skeleton frame's time).
    """

    color: Color = "#e0a030"
    joint_color: Color = "#f2f2f2"
    joint_radius: float | None = None
    bone_width: float = 0.1
    max_bone_width: float = 1.6
    bone_colors: Sequence[Color] | NDArray[np.floating] | None = None
    joint_colors: Sequence[Color] | NDArray[np.floating] | None = None
    shadow: bool = True
    cast_shadow: bool = False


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
    v, f = icosphere(subdivisions)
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
        fields = {"positions": pos, "parents": par, "joint_radius": radius, "style": style}
        fields.update(bone_rgb=bone_rgb, joint_rgb=joint_rgb)
        for name, value in fields.items():
            object.__setattr__(self, name, value)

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

    roughness = 1.0  # matte

    def camera_triangles(
        self, world_to_camera: FloatArray
    ) -> tuple[FloatArray, NDArray[np.float32]]:
        """(T, 3, 3) camera-space triangles (bones, then joints) and (T, 3) base colours."""
        return self._triangles(world_to_camera, 1)

    def camera_mesh(
        self, world_to_camera: FloatArray, proj: FloatArray | None = None
    ) -> tuple[FloatArray, None, NDArray[np.float32]]:
        """:meth:`camera_triangles` in the renderer's protocol: flat faces (no normals)."""
        tris, cols = self._triangles(world_to_camera, 1)
        return tris, None, cols

    def shadow_triangles(self, world_to_camera: FloatArray) -> FloatArray:
        """(T, 3, 3) camera-space triangles of the key light's shadow it casts: the bones
        and coarse joints (none unless the style's ``cast_shadow``)."""
        if not self.style.cast_shadow:
            return np.zeros((0, 3, 3))
        return self._triangles(world_to_camera, 0)[0]

    def _triangles(
        self, world_to_camera: FloatArray, subdivisions: int
    ) -> tuple[FloatArray, NDArray[np.float32]]:
        rot, off = world_to_camera[:3, :3], world_to_camera[:3, 3]
        pc = self.positions @ rot.T + off
        r = self.joint_radius
        unit = _unit_sphere_triangles(subdivisions)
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

#: The primitive builders by the names scene files use (``shape: sphere``).
PRIMITIVES: dict[str, Callable[..., Mesh]] = {
    "sphere": sphere,
    "box": box,
    "cylinder": cylinder,
    "capsule": capsule,
    "plane": plane,
    "lamp": lamp,
}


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
        radius = check_positive(style.joint_radius, "style.joint_radius")
    for name in ("bone_width", "max_bone_width"):
        check_positive(getattr(style, name), f"style.{name}")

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
