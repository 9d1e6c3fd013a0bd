"""Writing glTF: skeletons as skinned node hierarchies, objects as meshes, TRS animation.

An :class:`Exporter` collects nodes (with their rest TRS), skins, meshes and animation
tracks, then writes them with :class:`~animkit.io._gltf_doc.Builder`. The planning of the
tracks of a skeleton whose parameters follow channels lives in :func:`skeleton_tracks`:
which node properties can keep their curves exactly (STEP, LINEAR, CUBICSPLINE) and which
must be sampled at the frame rate.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from animkit.errors import InputError
from animkit.io import _gltf_mesh as meshes
from animkit.io._gltf_animation import animation_json
from animkit.io._gltf_doc import (
    ARRAY_BUFFER,
    ELEMENT_ARRAY_BUFFER,
    FLOAT,
    UNSIGNED_BYTE,
    UNSIGNED_INT,
    UNSIGNED_SHORT,
    Builder,
    check_float32,
    encode,
)
from animkit.io._gltf_files import MAX_FRAMES
from animkit.rotations import continuous_signs, quat_from_matrix
from animkit.skeleton import Channels, Mimic, Skeleton

__all__ = [
    "GENERATOR",
    "Exporter",
    "Track",
    "frame_grid",
    "joint_structure",
    "motion_tracks",
    "skeleton_tracks",
]

FloatArray = NDArray[np.float64]
Interpolation = Literal["STEP", "LINEAR", "CUBICSPLINE"]
Path_ = Literal["translation", "rotation", "scale"]

GENERATOR = "animkit glTF exporter"
_HERMITE_KINDS = frozenset(
    {"hermite", "cubic_spline", "catmull_rom", "cardinal", "kochanek_bartels", "monotone"}
)
_MAX_SLERP_STEP = 0.5 * math.pi  # radians: LINEAR rotation keys closer than this slerp right


@dataclass
class Track:
    """One animated property of one node.

    Attributes:
        node: node index.
        path: "translation", "rotation" (quaternions w, x, y, z) or "scale".
        interpolation: glTF sampler interpolation.
        times: key times (K,), seconds, strictly increasing, >= 0.
        values: (K, D) values at the keys.
        in_tangents, out_tangents: (K, D) slopes per second (CUBICSPLINE only).
    """

    node: int
    path: Path_
    interpolation: Interpolation
    times: FloatArray
    values: FloatArray
    in_tangents: FloatArray | None = None
    out_tangents: FloatArray | None = None


@dataclass
class _Node:
    name: str
    parent: int
    translation: FloatArray
    rotation: FloatArray  # (w, x, y, z)
    scale: FloatArray | None = None
    mesh: int | None = None
    skin: int | None = None
    extras: dict[str, Any] | None = None


@dataclass
class _Mesh:
    name: str
    positions: FloatArray
    normals: FloatArray
    indices: NDArray[np.int64]
    color: tuple[float, float, float]
    joints: NDArray[np.int64] | None = None  # (V,) one joint (skin-local index) per vertex
    skin: int | None = None


@dataclass
class _Skin:
    name: str
    joints: list[int]
    inverse_bind: FloatArray  # (J, 4, 4)
    root: int | None


def frame_grid(start: float, end: float, fps: float) -> FloatArray:
    """Times from ``start`` to ``end`` (seconds) at ``fps``; ``end`` is always included.
    More than :data:`MAX_FRAMES` frames are refused (InputError) before any is made."""
    if not (span := (end - start) * fps) < MAX_FRAMES:
        at = f"sampling {start:g}..{end:g} s at {fps:g} fps: {span + 1:.4g} frames"
        raise InputError(f"{at}, more than the limit of {MAX_FRAMES} frames")
    n = max(math.ceil(span - 1e-6), 0)
    times = start + np.arange(n + 1, dtype=np.float64) / fps
    times[-1] = max(end, start) if n > 0 else start
    return times


# ------------------------------------------------------------------ skeleton structure
@dataclass(frozen=True)
class JointStructure:
    """Which parameters move a joint's translation and rotation.

    Attributes:
        translation: parameter indices that move the joint's local translation (its
            translations, and rotations applied before a translation).
        rotation: parameter indices that move its local rotation.
        single_axis: parameter index -> |angle per unit of the parameter| when it drives
            exactly one "rotate" primitive of the joint (a rotation about a fixed axis,
            affine in the parameter).
    """

    translation: frozenset[int]
    rotation: frozenset[int]
    single_axis: Mapping[int, float] = field(default_factory=dict)


def joint_structure(sk: Skeleton, j: int) -> JointStructure:
    """The :class:`JointStructure` of joint ``j`` of ``sk``."""
    jt = sk.joints[j]
    start = sk.param_slice(j).start
    prims: list[tuple[str, list[int]]] = []
    gain: dict[int, float] = {}
    for prim in jt.primitives:
        if prim.kind == "exp":
            prims.append(("exp", [start + prim.param + k for k in range(3)]))
        elif isinstance(jt, Mimic):
            master = sk.param_index(jt.master[prim.param])
            prims.append((prim.kind, [master]))
            gain[master] = abs(jt.multiplier[prim.param])
        else:
            prims.append((prim.kind, [start + prim.param]))
    last_translate = max((i for i, (k, _) in enumerate(prims) if k == "translate"), default=-1)
    translation: set[int] = set()
    rotation: set[int] = set()
    count: dict[int, int] = {}
    for i, (kind, params) in enumerate(prims):
        if kind == "translate":
            translation.update(params)
            continue
        rotation.update(params)
        if i < last_translate:
            translation.update(params)
        for p in params:
            count[p] = count.get(p, 0) + (1 if kind == "rotate" else 100)
    single = {p: gain.get(p, 1.0) for p, c in count.items() if c == 1}
    return JointStructure(frozenset(translation), frozenset(rotation), single)


def _decompose(local: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Translations (..., 3) and unit quaternions (..., 4) of rigid transforms (..., 4, 4)."""
    return local[..., :3, 3].copy(), quat_from_matrix(local[..., :3, :3])


def motion_tracks(
    sk: Skeleton, params: FloatArray, times: FloatArray, nodes: Sequence[int]
) -> list[Track]:
    """LINEAR tracks of every moving joint's local translation and rotation, one key per
    frame (``params`` (F, P) at ``times`` (F,)); ``nodes[j]`` is joint j's node."""
    local = sk.local_transforms(params)  # (F, J, 4, 4)
    tracks: list[Track] = []
    for j in range(sk.num_joints):
        s = joint_structure(sk, j)
        if s.translation:
            tracks.append(Track(nodes[j], "translation", "LINEAR", times, local[:, j, :3, 3]))
        if s.rotation:
            q = continuous_signs(quat_from_matrix(local[:, j, :3, :3]))
            tracks.append(Track(nodes[j], "rotation", "LINEAR", times, q))
    return tracks


# ------------------------------------------------------------------ exact curve tracks
@dataclass(frozen=True)
class _Source:
    """How one parameter varies: its class and, for curves, key times and the curve."""

    kind: Literal["const", "step", "linear", "cubic", "other"]
    channel: Any
    times: FloatArray | None = None


def _classify(channel: Any, time_range: tuple[float, float]) -> _Source:
    from animkit.channels.protocol import Constant
    from animkit.curves import PiecewiseCubic

    if isinstance(channel, Constant):
        return _Source("const", channel)
    fcurve_cls: Any = None
    try:
        from animkit.curves.fcurve import FCurve

        fcurve_cls = FCurve
    except ImportError:  # pragma: no cover - the F-curve module is optional
        pass
    if isinstance(channel, PiecewiseCubic):
        kind = channel.kind
        times = channel.times
    elif fcurve_cls is not None and isinstance(channel, fcurve_cls) and channel.is_scalar:
        ipo = {k.interpolation for k in channel.keys[:-1]}
        kind = "step" if ipo <= {"constant"} else "linear" if ipo == {"linear"} else "other"
        times = channel.times
    else:
        return _Source("other", channel)
    if times.shape[0] == 1:
        return _Source("const", channel)
    covers = times[0] <= time_range[0] and times[-1] >= time_range[1]
    if channel.extrapolation != ("constant", "constant") and not covers:
        return _Source("other", channel)
    if kind == "step":
        return _Source("step", channel, times)
    if kind == "linear":
        return _Source("linear", channel, times)
    if kind in _HERMITE_KINDS and isinstance(channel, PiecewiseCubic):
        return _Source("cubic", channel, times)
    return _Source("other", channel, times)


def _keys(source: _Source) -> FloatArray:
    assert source.times is not None
    return source.times


def _one_sided(source: _Source, t: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Left and right slopes (per second) of a curve at times ``t`` (K,)."""
    c = source.channel
    keys = source.times
    assert keys is not None
    right = np.asarray(c.derivative(t, 1), dtype=np.float64)
    left = right.copy()
    at_key = np.isin(t, keys)
    if at_key.any():
        index = np.searchsorted(keys, t[at_key])
        left[at_key] = np.asarray(c.in_tangents)[index]
        right[at_key] = np.asarray(c.out_tangents)[index]
    outside_left = t < keys[0]
    outside_right = t > keys[-1]
    left[outside_left | outside_right] = 0.0
    right[outside_left | outside_right] = 0.0
    left[t == keys[0]] = 0.0
    right[t == keys[-1]] = 0.0
    return left, right


def _subdivide_linear(times: FloatArray, angles: FloatArray) -> FloatArray:
    """Times with extra keys wherever a segment turns by more than a quarter turn."""
    steps = np.ceil(np.abs(np.diff(angles)) / _MAX_SLERP_STEP).astype(np.int64)
    if not (steps > 1).any():
        return times
    pieces = [times[:1]]
    for k, n in enumerate(steps):
        n = max(int(n), 1)
        pieces.append(times[k] + (times[k + 1] - times[k]) * np.arange(1, n + 1) / n)
    out = np.concatenate(pieces)
    out[-1] = times[-1]
    return out


def _distinct_f32(times: FloatArray) -> bool:
    t32 = times.astype(np.float32)
    return bool(np.all(np.diff(t32) > 0))


def skeleton_tracks(
    sk: Skeleton,
    channels: Mapping[int, Any],
    base: FloatArray,
    nodes: Sequence[int],
    time_range: tuple[float, float],
    fps: float,
) -> tuple[list[Track], dict[str, int]]:
    """Tracks of a skeleton whose parameters follow channels.

    Args:
        sk: the skeleton.
        channels: parameter index -> channel (curves, expressions, anything with ``sample``).
        base: (P,) value of every parameter without a channel.
        nodes: node index of each joint.
        time_range: (start, end) seconds of the animation; start >= 0.
        fps: frame rate of the properties that must be sampled.

    Returns:
        The tracks and a count of tracks per interpolation kind ("STEP", "LINEAR",
        "CUBICSPLINE", "sampled").
    """
    sources = {p: _classify(ch, time_range) for p, ch in channels.items()}
    varying = {p for p, s in sources.items() if s.kind != "const"}
    grid = frame_grid(time_range[0], time_range[1], fps)

    def params_at(t: FloatArray) -> FloatArray:
        out = np.broadcast_to(base, (t.shape[0], base.shape[0])).copy()
        for p, ch in channels.items():
            out[:, p] = np.asarray(ch.sample(t), dtype=np.float64).reshape(t.shape[0])
        return out

    def rates_at(t: FloatArray, params: Sequence[int]) -> tuple[FloatArray, FloatArray]:
        left = np.zeros((t.shape[0], base.shape[0]))
        right = np.zeros((t.shape[0], base.shape[0]))
        for p in params:
            left[:, p], right[:, p] = _one_sided(sources[p], t)
        return left, right

    tracks: list[Track] = []
    counts = {"STEP": 0, "LINEAR": 0, "CUBICSPLINE": 0, "sampled": 0}
    sampled_local: FloatArray | None = None

    def sampled(j: int) -> FloatArray:
        nonlocal sampled_local
        if sampled_local is None:
            sampled_local = sk.local_transforms(params_at(grid))
        return sampled_local[:, j]

    for j in range(sk.num_joints):
        s = joint_structure(sk, j)
        for path in ("translation", "rotation"):
            affecting = s.translation if path == "translation" else s.rotation
            moving = sorted(affecting & varying)
            if not moving:
                continue
            kinds = {sources[p].kind for p in moving}
            plan: str = "sampled"
            if "other" not in kinds:
                key_times = np.unique(np.concatenate([_keys(sources[p]) for p in moving]))
                rotating = bool(s.rotation & set(moving)) if path == "translation" else True
                if kinds == {"step"}:
                    plan = "STEP"
                elif path == "translation" and not rotating and kinds <= {"linear", "cubic"}:
                    plan = "LINEAR" if kinds == {"linear"} else "CUBICSPLINE"
                elif (
                    path == "rotation"
                    and kinds == {"linear"}
                    and len(moving) == 1
                    and moving[0] in s.single_axis
                ):
                    plan = "LINEAR"
                    angle = params_at(key_times)[:, moving[0]] * s.single_axis[moving[0]]
                    key_times = _subdivide_linear(key_times, angle)
                if plan != "sampled" and (key_times[0] < 0.0 or not _distinct_f32(key_times)):
                    plan = "sampled"
            if plan == "sampled":
                local = sampled(j)
                times = grid
            else:
                local = sk.local_transforms(params_at(key_times))[:, j]
                times = key_times
            counts[plan] += 1
            interp: Interpolation = "LINEAR" if plan == "sampled" else plan  # type: ignore[assignment]
            if path == "rotation":
                q = continuous_signs(quat_from_matrix(local[:, :3, :3]))
                tracks.append(Track(nodes[j], "rotation", interp, times, q))
                continue
            translation = local[:, :3, 3].copy()
            if interp != "CUBICSPLINE":
                tracks.append(Track(nodes[j], "translation", interp, times, translation))
                continue
            # translation is affine in the moving parameters: slope = M @ dp/dt, with M read
            # from unit steps of each parameter about the pose at the keys
            p_keys = params_at(times)
            left, right = rates_at(times, moving)
            m = np.empty((times.shape[0], 3, len(moving)))
            for i, p in enumerate(moving):
                bumped = p_keys.copy()
                bumped[:, p] += 1.0
                m[:, :, i] = sk.local_transforms(bumped)[:, j, :3, 3] - translation
            cols = np.array(moving)
            t_in = np.einsum("kdi,ki->kd", m, left[:, cols])
            t_out = np.einsum("kdi,ki->kd", m, right[:, cols])
            tracks.append(
                Track(nodes[j], "translation", "CUBICSPLINE", times, translation, t_in, t_out)
            )
    return tracks, counts


# ------------------------------------------------------------------------ exporter
def _unique(name: str, taken: set[str], tried: dict[str, int]) -> str:
    """``name``, or ``name.NNN`` with the first free suffix after those tried before."""
    if name not in taken:
        taken.add(name)
        return name
    k = tried.get(name, 0) + 1
    while f"{name}.{k:03d}" in taken:
        k += 1
    tried[name] = k
    out = f"{name}.{k:03d}"
    taken.add(out)
    return out


class Exporter:
    """Collects a glTF scene: nodes, skins, meshes and tracks; :meth:`encode` writes it."""

    def __init__(self) -> None:
        self.nodes: list[_Node] = []
        self.meshes: list[_Mesh] = []
        self.skins: list[_Skin] = []
        self.tracks: list[Track] = []
        self._names: set[str] = set()
        self._tried: dict[str, int] = {}

    def add_node(
        self,
        name: str,
        parent: int,
        local: FloatArray,
        *,
        scale: FloatArray | None = None,
        extras: dict[str, Any] | None = None,
    ) -> int:
        t, q = _decompose(local)
        self.nodes.append(
            _Node(_unique(name, self._names, self._tried), parent, t, q, scale=scale, extras=extras)
        )
        return len(self.nodes) - 1

    def add_skeleton(
        self,
        name: str,
        sk: Skeleton,
        pose: FloatArray,
        bind: FloatArray,
        bones: bool = True,
        to_world: FloatArray | None = None,
    ) -> list[int]:
        """Nodes for the joints of ``sk`` (default TRS at ``pose`` (P,)), a skin bound at the
        ``bind`` pose (P,), and a skinned bone mesh. Returns the joints' node indices.

        ``to_world`` (4, 4), a rigid transform times a uniform scale, places the figure's
        own frame in the file's world (its up axis turned to +Y): a node
        ``<name>_frame`` above its roots; None or the identity adds none."""
        local = sk.local_transforms(pose)
        nodes: list[int] = []
        frame = -1
        if to_world is not None and not np.allclose(to_world, np.eye(4), rtol=0, atol=1e-15):
            m = np.asarray(to_world, dtype=np.float64)
            s = float(np.cbrt(np.linalg.det(m[:3, :3])))
            rigid = m.copy()
            rigid[:3, :3] /= s
            frame = self.add_node(
                f"{name}_frame", -1, rigid, scale=None if abs(s - 1.0) < 1e-15 else np.full(3, s)
            )
        for j in range(sk.num_joints):
            parent = int(sk.parents[j])
            extras: dict[str, Any] = {"skeleton": name, "joint": sk.names[j]}
            jt = sk.joints[j]
            if isinstance(jt, Channels):
                extras["channels"] = list(jt.channels)
            nodes.append(
                self.add_node(
                    sk.names[j],
                    nodes[parent] if parent >= 0 else frame,
                    local[j],
                    extras={"animkit": extras},
                )
            )
        if not bones or sk.num_joints == 0:
            return nodes
        world = sk.fk(bind)  # (J, 4, 4) joint_to_world at the bind pose
        points = world[:, :3, 3]
        parents = np.asarray(sk.parents)
        child = np.flatnonzero(parents >= 0)
        span = float(np.ptp(points, axis=0).max()) if sk.num_joints > 1 else 0.0
        if child.size:
            length = np.linalg.norm(points[child] - points[parents[child]], axis=1)
            keep = length > 1e-6 * max(span, 1e-12)
            child = child[keep]
        if child.size:
            pos, nrm, idx = meshes.bones(points[parents[child]], points[child])
            owner = np.repeat(parents[child], 24)
        else:
            pos, nrm, idx = meshes.markers(points, 0.05 * span if span > 0 else 0.05)
            owner = np.repeat(np.arange(sk.num_joints), 24)
        mesh = len(self.meshes)
        self.meshes.append(
            _Mesh(f"{name}_bones", pos, nrm, idx, (0.85, 0.78, 0.62), owner, len(self.skins))
        )
        inverse = np.asarray(np.linalg.inv(world), dtype=np.float64)
        roots = [nodes[r] for r in sk.roots]
        self.skins.append(_Skin(name, nodes, inverse, roots[0] if len(roots) == 1 else None))
        holder = self.add_node(f"{name}_bones", -1, np.eye(4))
        self.nodes[holder].mesh = mesh
        self.nodes[holder].skin = len(self.skins) - 1
        return nodes

    def add_mesh_node(
        self,
        name: str,
        local: FloatArray,
        scale: FloatArray,
        shape: str,
        size: object,
        color: tuple[float, float, float],
    ) -> int:
        pos, nrm, idx = meshes.shape(shape, size)
        self.meshes.append(_Mesh(name, pos, nrm, idx, color))
        node = self.add_node(name, -1, local, scale=scale, extras={"animkit": {"object": name}})
        self.nodes[node].mesh = len(self.meshes) - 1
        return node

    # ---------------------------------------------------------------------- writing
    def encode(self, binary: bool, animation: str, extras: dict[str, Any] | None = None) -> bytes:
        b = Builder(GENERATOR)
        children: dict[int, list[int]] = {}
        for i, n in enumerate(self.nodes):
            children.setdefault(n.parent, []).append(i)
        materials: dict[tuple[float, float, float], int] = {}
        mesh_index: list[int] = []
        for m in self.meshes:
            if m.color not in materials:
                materials[m.color] = b.add(
                    "materials",
                    {
                        "name": f"animkit_{len(materials)}",
                        "pbrMetallicRoughness": {
                            "baseColorFactor": [*m.color, 1.0],
                            "metallicFactor": 0.0,
                            "roughnessFactor": 0.8,
                        },
                    },
                )
            attributes = {
                "POSITION": b.accessor(
                    m.positions, FLOAT, target=ARRAY_BUFFER, min_max=True, where=f"mesh {m.name!r}"
                ),
                "NORMAL": b.accessor(
                    m.normals, FLOAT, target=ARRAY_BUFFER, where=f"mesh {m.name!r} normals"
                ),
            }
            if m.joints is not None and m.skin is not None:
                skin = self.skins[m.skin]
                joints = np.zeros((m.joints.shape[0], 4), dtype=np.int64)
                joints[:, 0] = m.joints
                kind = UNSIGNED_BYTE if len(skin.joints) <= 256 else UNSIGNED_SHORT
                weights = np.zeros((m.joints.shape[0], 4))
                weights[:, 0] = 1.0
                attributes["JOINTS_0"] = b.accessor(joints, kind, target=ARRAY_BUFFER)
                attributes["WEIGHTS_0"] = b.accessor(weights, FLOAT, target=ARRAY_BUFFER)
            index_kind = UNSIGNED_SHORT if m.positions.shape[0] < 65535 else UNSIGNED_INT
            prim = {
                "attributes": attributes,
                "indices": b.accessor(m.indices, index_kind, target=ELEMENT_ARRAY_BUFFER),
                "material": materials[m.color],
                "mode": 4,
            }
            mesh_index.append(b.add("meshes", {"name": m.name, "primitives": [prim]}))
        for s in self.skins:
            ibm = np.ascontiguousarray(np.swapaxes(s.inverse_bind, -1, -2)).reshape(-1, 16)
            skin_json: dict[str, Any] = {
                "name": s.name,
                "inverseBindMatrices": b.accessor(
                    ibm, FLOAT, where=f"skin {s.name!r}: the inverse bind matrix of joint"
                ),
                "joints": s.joints,
            }
            if s.root is not None:
                skin_json["skeleton"] = s.root
            b.add("skins", skin_json)
        for i, n in enumerate(self.nodes):
            node: dict[str, Any] = {"name": n.name}
            if i in children:
                node["children"] = children[i]
            for what, v in (("translation", n.translation), ("rotation", n.rotation)):
                check_float32(v, f"nodes[{i}] ({n.name!r}).{what}")
            if n.scale is not None:
                check_float32(n.scale, f"nodes[{i}] ({n.name!r}).scale")
            if np.abs(n.translation).max() > 0.0:
                node["translation"] = [float(v) for v in n.translation]
            q = n.rotation / np.linalg.norm(n.rotation)
            if abs(q[0]) < 1.0:
                node["rotation"] = [float(q[1]), float(q[2]), float(q[3]), float(q[0])]
            if n.scale is not None and np.abs(n.scale - 1.0).max() > 0.0:
                node["scale"] = [float(v) for v in n.scale]
            if n.mesh is not None:
                node["mesh"] = mesh_index[n.mesh]
            if n.skin is not None:
                node["skin"] = n.skin
            if n.extras:
                node["extras"] = n.extras
            b.add("nodes", node)
        b.add("scenes", {"name": "Scene", "nodes": children.get(-1, [])})
        b.json["scene"] = 0
        if self.tracks:
            names = [n.name for n in self.nodes]
            b.add("animations", animation_json(b, names, self.tracks, animation, extras))
        doc, data = b.finish()
        return encode(doc, data, binary)


def check_start(time: float, what: str) -> None:
    """glTF key times are >= 0: refuse an animation that starts before 0 s."""
    if time < 0.0:
        raise InputError(
            f"{what}: starts at {time:g} s; glTF key times must be >= 0 (shift the animation, "
            "or give a time_range that starts at 0 or later)"
        )
