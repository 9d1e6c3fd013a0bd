"""Writing glTF: skeletons as skinned node hierarchies, objects as meshes, TRS animation.

An :class:`Exporter` collects nodes (with their rest TRS), skins, meshes and animation
tracks, then writes them with :class:`~animkit.io._gltf_doc.Builder`. The planning of the
tracks (which node properties keep their curves exactly and which are sampled at the frame
rate) lives in :mod:`animkit.io._gltf_tracks`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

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
from animkit.io._gltf_image import textured_material
from animkit.io._gltf_tracks import Track, decompose
from animkit.skeleton import BVHChannels, Skeleton
from animkit.typing import FloatArray

__all__ = ["GENERATOR", "Exporter", "check_start"]

GENERATOR = "animkit glTF exporter"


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
    camera: int | None = None


@dataclass
class _Mesh:
    name: str
    positions: FloatArray
    normals: FloatArray
    indices: NDArray[np.int64]
    color: tuple[float, float, float]
    joints: NDArray[np.int64] | None = None  # (V,) one joint (skin-local index) per vertex
    skin: int | None = None
    texcoords: FloatArray | None = None  # (V, 2) with ``image``: a textured image plane
    image: Any = None  # an animkit.io._gltf_image.ImageSource


@dataclass
class _Skin:
    name: str
    joints: list[int]
    inverse_bind: FloatArray  # (J, 4, 4)
    root: int | None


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
        self.clips: list[tuple[str, list[Track]]] = []  # further animations (add_clip)
        self.cameras: list[dict[str, Any]] = []  # glTF camera objects, as written
        self.scene_extras: dict[str, Any] = {}
        self.scale = 1.0  # multiplies the lengths of scene objects and cameras (save_gltf)
        self.attach: dict[str, int] = {}  # "object" or "skeleton/joint" -> its node index
        # the same names -> world transforms (F, 4, 4) at times (F,), for parented children
        self.worlds: dict[str, Callable[[FloatArray], FloatArray]] = {}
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
        t, q = decompose(local)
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
        visuals: Any = (),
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
            if isinstance(jt, BVHChannels):
                extras["channels"] = list(jt.channels)
            nodes.append(
                self.add_node(
                    sk.names[j],
                    nodes[parent] if parent >= 0 else frame,
                    local[j],
                    extras={"animkit": extras},
                )
            )
            self.attach[f"{name}/{sk.names[j]}"] = nodes[-1]
        drawn = self._add_visuals(name, sk, nodes, visuals or ())
        if not bones or sk.num_joints == 0 or drawn:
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

    def _add_visuals(self, name: str, sk: Skeleton, nodes: list[int], visuals: Any) -> int:
        """Meshes of URDF visuals (:class:`~animkit.io.urdf_visual.LinkVisual`) on the nodes
        of their links (joints of ``sk``); returns how many were added."""
        index = {n: j for j, n in enumerate(sk.names)}
        count = 0
        for k, v in enumerate(visuals):
            j = index.get(v.link)
            if j is None:
                continue
            self.meshes.append(
                _Mesh(
                    f"{name}_{v.link}_visual_{k}", v.vertices, v.normals, v.faces.ravel(), v.color
                )
            )
            node = self.add_node(f"{v.link}_visual", nodes[j], np.eye(4))
            self.nodes[node].mesh = len(self.meshes) - 1
            count += 1
        return count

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
    def add_clip(self, name: str, other: Exporter) -> None:
        """``other``'s tracks as a further animation ``name`` of these nodes (``other``
        holds the same nodes); a property that ``other`` holds still is a constant track
        of its value there when it moves in another animation or rests elsewhere here."""
        tracks = list(other.tracks)
        spans = [(tr.times[0], tr.times[-1]) for tr in [*self.tracks, *tracks] if tr.times.size]
        if spans:
            times = np.array([min(a for a, _ in spans), max(b for _, b in spans)])
            moved = {(tr.node, tr.path) for tr in self.tracks}
            moved |= {(tr.node, tr.path) for _, clip in self.clips for tr in clip}
            own = {(tr.node, tr.path) for tr in tracks}
            for i, (mine, theirs) in enumerate(zip(self.nodes, other.nodes, strict=True)):
                for path, here, there in _rest_values(mine, theirs):
                    if (i, path) not in own and (
                        (i, path) in moved or not np.array_equal(here, there)
                    ):
                        tracks.append(Track(i, path, "LINEAR", times, np.stack([there, there])))
        self.clips.append((name, tracks))

    def encode(self, binary: bool, animation: str, extras: dict[str, Any] | None = None) -> bytes:
        b = Builder(GENERATOR)
        children: dict[int, list[int]] = {}
        for i, n in enumerate(self.nodes):
            children.setdefault(n.parent, []).append(i)
        materials: dict[tuple[float, float, float], int] = {}
        mesh_index: list[int] = []
        for m in self.meshes:
            textured = m.image is not None and m.texcoords is not None
            if m.color not in materials and not textured:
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
            if m.image is not None and m.texcoords is not None:
                material = textured_material(b, m.name, m.image)
                attributes["TEXCOORD_0"] = b.accessor(m.texcoords, FLOAT, target=ARRAY_BUFFER)
            else:
                material = materials[m.color]
            index_kind = UNSIGNED_SHORT if m.positions.shape[0] < 65535 else UNSIGNED_INT
            prim = {
                "attributes": attributes,
                "indices": b.accessor(m.indices, index_kind, target=ELEMENT_ARRAY_BUFFER),
                "material": material,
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
            if n.camera is not None:
                node["camera"] = n.camera
            if n.extras:
                node["extras"] = n.extras
            b.add("nodes", node)
        for cam in self.cameras:
            b.add("cameras", cam)
        scene_json: dict[str, Any] = {"name": "Scene", "nodes": children.get(-1, [])}
        if self.scene_extras:
            scene_json["extras"] = self.scene_extras
        b.add("scenes", scene_json)
        b.json["scene"] = 0
        if self.tracks:
            names = [n.name for n in self.nodes]
            b.add("animations", animation_json(b, names, self.tracks, animation, extras))
        for clip_name, tracks in self.clips:
            names = [n.name for n in self.nodes]
            b.add("animations", animation_json(b, names, tracks, clip_name, extras))
        doc, data = b.finish()
        return encode(doc, data, binary)


def _rest_values(mine: _Node, theirs: _Node) -> list[tuple[Any, FloatArray, FloatArray]]:
    """(path, this node's rest value, the other's) for translation, rotation, scale."""
    one = np.ones(3)
    return [
        ("translation", mine.translation, theirs.translation),
        ("rotation", mine.rotation, theirs.rotation / np.linalg.norm(theirs.rotation)),
        (
            "scale",
            one if mine.scale is None else mine.scale,
            one if theirs.scale is None else theirs.scale,
        ),
    ]


def check_start(time: float, what: str) -> None:
    """glTF key times are >= 0: refuse an animation that starts before 0 s."""
    if time < 0.0:
        raise InputError(
            f"{what}: starts at {time:g} s; glTF key times must be >= 0 (shift the animation, "
            "or give a time_range that starts at 0 or later)"
        )
