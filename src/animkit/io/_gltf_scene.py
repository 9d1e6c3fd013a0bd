"""A scene (:func:`animkit.io.load_scene`) as glTF: objects as mesh nodes, skeletons.

Each object is a node carrying its animated translation, rotation and scale (curves kept
exactly where glTF can, as for skeleton parameters) with a child node holding its mesh
(placed at the shape's offset). An object under squash and stretch (a symmetric matrix
between its translation and its rotation) is sampled at the frame rate and written as
``node (translation, rotation U V, scale Λ) -> child (rotation Vᵀ) -> mesh`` from the polar
decomposition ``M R S = U V Λ Vᵀ``, which is exact at every frame. Colour and visibility
channels are not written (core glTF cannot animate them); the static colour is the
material's; an image object (``shape: image``) is a textured quad in its x-y plane
(:mod:`animkit.io._gltf_image`). Skeletons with IK constraints are solved
(:meth:`Scene.solve_ik`) and written as motions; the others as
:class:`~animkit.io.gltf.SkeletonAnimation`. A skeleton with a ``parent`` is placed by a
sampled node under its parent's (``scene.joint_to_world(name, params, times)``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from animkit.io._gltf_export import Exporter
from animkit.io._gltf_graph import graph_parent
from animkit.io._gltf_tracks import (
    TimeRange,
    Track,
    classify,
    distinct_f32,
    export_grid,
    motion_tracks,
    one_sided,
    source_keys,
)
from animkit.rotations import continuous_signs, matrix_from_quat
from animkit.typing import FloatArray

__all__ = ["scene_items", "scene_visuals"]

_WIDTH = {"position": 3, "rotation": 4, "scale": 3}
_GLTF_PATH = {"position": "translation", "rotation": "rotation", "scale": "scale"}


def _shape_size(shape: str, dims: dict[str, Any]) -> object:
    if shape == "box":
        return dims.get("size")
    if shape == "plane":
        return dims.get("size")
    if shape == "cylinder" and "radius" in dims:
        return [dims["radius"], dims.get("height", 2.0 * float(dims["radius"]))]
    if shape == "capsule" and "radius" in dims:
        return [dims["radius"], dims.get("length", 4.0 * float(dims["radius"]))]
    if shape == "lamp":
        return dims.get("scale")
    if shape == "image":
        return dims.get("size")
    return dims.get("radius")


@dataclass
class _ObjectItem:
    scene: Any
    name: str

    def _sources(self, prop: str) -> list[tuple[int | None, Any]]:
        whole = f"objects/{self.name}/{prop}"
        out = []
        for target, channel in self.scene.clip.bindings.values():
            if target.property_path == whole:
                out.append((target.component, channel))
        return out

    def _track(
        self, node: int, prop: str, time_range: tuple[float, float], grid: FloatArray
    ) -> Track | None:
        sources = self._sources(prop)
        classes = [(comp, classify(ch, time_range)) for comp, ch in sources]
        moving = [(comp, s) for comp, s in classes if s.kind != "const"]
        if not moving:
            return None
        kinds = {s.kind for _, s in moving}
        path: Any = _GLTF_PATH[prop]
        plan = "sampled"
        times = grid
        if "other" not in kinds:
            times = np.unique(np.concatenate([source_keys(s) for _, s in moving]))
            if kinds == {"step"}:
                plan = "STEP"
            elif prop != "rotation" and kinds <= {"linear", "cubic"}:
                plan = "LINEAR" if kinds == {"linear"} else "CUBICSPLINE"
            elif prop == "rotation" and kinds == {"cubic"}:
                plan = "CUBICSPLINE"
            if plan != "sampled" and (times[0] < 0.0 or not distinct_f32(times)):
                plan = "sampled"
        if prop == "rotation" and plan == "sampled":
            from animkit.curves import QuaternionCurve

            (_, only), *rest = moving
            ch = only.channel
            if not rest and isinstance(ch, QuaternionCurve) and ch.kind == "slerp":
                plan, times = "LINEAR", ch.times
                if ch.extrapolation != ("constant", "constant") or times[0] < 0.0:
                    plan, times = "sampled", grid
        if plan == "sampled":
            times = grid
        values = np.asarray(self.scene.clip.sample(times)[f"objects/{self.name}/{prop}"])
        interp = "LINEAR" if plan == "sampled" else plan
        if prop == "rotation" and plan != "CUBICSPLINE":
            return Track(node, "rotation", interp, times, continuous_signs(values))  # type: ignore[arg-type]
        if plan != "CUBICSPLINE":
            return Track(node, path, interp, times, values)  # type: ignore[arg-type]
        width = _WIDTH[prop]
        t_in = np.zeros((times.shape[0], width))
        t_out = np.zeros((times.shape[0], width))
        for comp, s in sorted(moving, key=lambda cs: cs[0] is not None):
            left, right = one_sided(s, times)
            if comp is None:
                t_in[:], t_out[:] = left.reshape(-1, width), right.reshape(-1, width)
            else:
                t_in[:, comp], t_out[:, comp] = left.reshape(-1), right.reshape(-1)
        if prop == "rotation":
            # the raw (unnormalized) cubic: glTF normalizes after interpolating, as the clip does
            (_, only), *_ = moving
            values = np.asarray(only.channel(times))
        return Track(node, path, "CUBICSPLINE", times, values, (t_in, t_out))

    def node_world(self, grid: FloatArray, factor: float) -> FloatArray:
        """World transforms (F, 4, 4) of the object's node at ``grid`` (the object's
        placement without its shape's offset), lengths times ``factor``."""
        obj = self.scene.objects[self.name]
        world = np.array(self.scene.object_to_world(self.name, self.scene.clip.sample(grid)))
        world[..., :3, 3] -= world[..., :3, :3] @ np.asarray(obj.offset, dtype=np.float64)
        world[..., :3, :] *= factor
        return world

    def _channels_place(self, grid: FloatArray) -> bool:
        """Whether the object's own position, rotation and scale channels place it where the
        scene does at every frame (no constraint or layer rewrites its placement), so that
        they can be written as its node's curves."""
        obj = self.scene.objects[self.name]
        poses = self.scene.clip.sample(grid)
        own = np.zeros((grid.shape[0], 4, 4))
        linear = (
            matrix_from_quat(poses[obj.paths["rotation"]])
            * np.asarray(poses[obj.paths["scale"]])[..., None, :]
        )
        own[:, :3, :3] = linear
        own[:, :3, 3] = poses[obj.paths["position"]] + linear @ np.asarray(obj.offset)
        own[:, 3, 3] = 1.0
        world = np.asarray(self.scene.object_to_world(self.name, poses))
        scale = max(1.0, float(np.abs(world[:, :3, 3]).max(initial=0.0)))
        return bool(np.abs(world - own).max(initial=0.0) <= 1e-9 * scale)

    def add_to(self, ex: Exporter, fps: float, time_range: TimeRange, place: Any = None) -> None:
        obj = self.scene.objects[self.name]
        grid = export_grid(fps, time_range)
        color = tuple(float(c) for c in obj.color) if obj.color is not None else (0.7, 0.7, 0.72)
        size = _shape_size(obj.shape, dict(obj.dimensions))
        offset = np.asarray(obj.offset, dtype=np.float64)
        factor = float(ex.scale)
        parent_name = graph_parent(self.scene, f"objects/{self.name}", obj)
        extras = {"animkit": {"object": self.name}}
        ex.worlds[self.name] = lambda t: self.node_world(t, factor)
        if "stretch" in obj.paths or parent_name is not None or not self._channels_place(grid):
            from animkit.io._gltf_graph import add_sampled, under_parent

            where = f"objects[{self.name!r}].parent"
            parent, local = under_parent(
                ex, parent_name, where, grid, self.node_world(grid, factor)
            )
            node = add_sampled(ex, self.name, parent, local, grid, extras, suffix="_stretch")
            ex.attach[self.name] = node
            self._add_shape(ex, node, np.eye(3), offset, obj.shape, size, color)
            return
        local = np.eye(4)
        local[:3, :3] = matrix_from_quat(obj.rotation)
        local[:3, 3] = np.asarray(obj.position) * factor
        node = ex.add_node(
            self.name, -1, local, scale=np.asarray(obj.scale) * factor, extras=extras
        )
        ex.attach[self.name] = node
        self._add_shape(ex, node, np.eye(3), offset, obj.shape, size, color)
        for prop in ("position", "rotation", "scale"):
            track = self._track(node, prop, time_range or (0.0, 0.0), grid)
            if track is not None:
                if prop != "rotation" and factor != 1.0:
                    track = track.scaled(factor)
                ex.tracks.append(track)

    def _add_shape(
        self,
        ex: Exporter,
        parent: int,
        rotation: FloatArray,
        offset: FloatArray,
        shape: str,
        size: object,
        color: tuple[float, ...],
    ) -> int:
        local = np.eye(4)
        local[:3, :3] = rotation
        local[:3, 3] = rotation @ offset
        holder = ex.add_mesh_node(
            f"{self.name}_shape",
            local,
            np.ones(3),
            shape,
            size,
            color,  # type: ignore[arg-type]
        )
        ex.nodes[holder].parent = parent
        dims = self.scene.objects[self.name].dimensions
        index = ex.nodes[holder].mesh
        if shape == "image" and dims.get("image") is not None and index is not None:
            from animkit.io._gltf_image import image_source, texcoords

            mesh = ex.meshes[index]
            mesh.texcoords = texcoords()
            mesh.image = image_source(dims["image"], float(dims.get("alpha", 1.0)))
        return holder


@dataclass
class _MotionItem:
    name: str
    motion: Any
    to_world: Any = None
    visuals: Any = None

    def add_to(self, ex: Exporter, fps: float, time_range: TimeRange, place: Any = None) -> None:
        from animkit.io._gltf_export import check_start

        sk = self.motion.skeleton
        check_start(float(self.motion.start_time), f"{self.name}: the motion")
        to_world = self.to_world if place is None else place(sk, self.to_world)
        rest = np.asarray(sk.rest)
        nodes = ex.add_skeleton(
            self.name, sk, rest, rest, to_world=to_world, visuals=self.visuals or ()
        )
        ex.tracks.extend(motion_tracks(sk, self.motion.params, self.motion.times, nodes))


@dataclass
class _JointWorlds:
    """Registers the world transforms of a scene skeleton's joints, for objects parented
    to them (``parent: walker/LeftHand``)."""

    scene: Any
    name: str
    motion: Any = None

    def params_at(self, t: FloatArray) -> FloatArray:
        """The skeleton's parameters (F, P) at times ``t`` (F,): the IK motion's or the
        channels'."""
        if self.motion is not None:
            times = np.asarray(self.motion.times)
            if times.shape == t.shape and np.abs(times - t).max(initial=0.0) < 1e-9:
                return np.asarray(self.motion.params)
            cols = [np.interp(t, times, col) for col in np.asarray(self.motion.params).T]
            return np.stack(cols, axis=-1) if cols else np.zeros((t.shape[0], 0))
        return np.asarray(self.scene.skeleton_params(self.name, self.scene.clip.sample(t)))

    def add_to(self, ex: Exporter, fps: float, time_range: TimeRange, place: Any = None) -> None:
        sk = self.scene.skeletons[self.name].skeleton
        factor = np.diag([ex.scale, ex.scale, ex.scale, 1.0])
        params_at = self.params_at
        cache: dict[bytes, FloatArray] = {}

        def joint_world(j: int, t: FloatArray) -> FloatArray:
            key = t.tobytes()
            if key not in cache:  # the scene's own evaluation (placement, parents included)
                world = self.scene.joint_to_world(self.name, params_at(t), t)
                cache[key] = factor @ np.asarray(world)
            return cache[key][:, j]

        for j, joint in enumerate(sk.names):
            ex.worlds[f"{self.name}/{joint}"] = functools.partial(joint_world, j)


@dataclass
class _Placement(_JointWorlds):
    """A skeleton that the scene places by more than its static ``to_world`` (a parent,
    a constraint): its frame node follows the scene's evaluation, sampled at every frame,
    under its parent's node when it has one (after the objects are written)."""

    def add_to(self, ex: Exporter, fps: float, time_range: TimeRange, place: Any = None) -> None:
        from animkit.io._gltf_graph import add_sampled, rigid_inverse, under_parent

        entry = self.scene.skeletons[self.name]
        sk = entry.skeleton
        if not sk.roots:
            return
        grid = export_grid(fps, time_range)
        params = self.params_at(grid)
        fk = sk.fk(params)
        world = np.asarray(self.scene.joint_to_world(self.name, params, grid))
        static = np.asarray(entry.to_world) @ fk
        if np.abs(world - static).max(initial=0.0) <= 1e-9 * max(1.0, float(np.abs(world).max())):
            return  # placed by its static transform: the frame node written with it is right
        root = int(sk.roots[0])
        placement = world[:, root] @ rigid_inverse(fk[:, root])
        placement[:, :3, :] *= ex.scale
        name = graph_parent(self.scene, f"skeletons/{self.name}", entry)
        where = f"skeletons[{self.name!r}]"
        exported = name if name in ex.attach else None  # a parent not written: at the root
        parent, placement = under_parent(ex, exported, where, grid, placement)
        node = add_sampled(ex, f"{self.name}_placement", parent, placement, grid)
        for r in sk.roots:
            k = ex.attach[f"{self.name}/{sk.names[int(r)]}"]
            above = ex.nodes[k].parent
            if above >= 0:  # the static frame node: now inside the sampled placement
                ex.nodes[above].parent = node
                ex.nodes[above].translation = np.zeros(3)
                ex.nodes[above].rotation = np.array([1.0, 0.0, 0.0, 0.0])
                ex.nodes[above].scale = None
            else:
                ex.nodes[k].parent = node


def scene_visuals(entry: Any) -> Any:
    """The link meshes of a scene skeleton loaded from a URDF whose mesh files are present
    (:func:`animkit.io.load_urdf_visuals`), else None."""
    if getattr(entry, "source", None) != "urdf" or getattr(entry, "file", None) is None:
        return None
    from animkit.io.urdf_visual import load_urdf_visuals

    return load_urdf_visuals(entry.file) or None


def _parents_first(scene: Any) -> list[str]:
    """Object names, each object's parent object before it (cycles refused by name)."""
    from animkit.errors import CycleError

    order: list[str] = []
    state: dict[str, int] = {}
    for start in scene.objects:
        path: list[str] = []
        name: str | None = start
        while name is not None and name in scene.objects and state.get(name, 0) == 0:
            state[name] = 1
            path.append(name)
            parent = graph_parent(scene, f"objects/{name}", scene.objects[name])
            name = str(parent) if parent is not None else None
        if name is not None and state.get(name) == 1:
            raise CycleError(f"objects[{name!r}].parent: the parents form a cycle through it")
        for n in reversed(path):
            state[n] = 2
            order.append(n)
    return order


def scene_items(scene: Any) -> tuple[list[Any], float, tuple[float, float] | None]:
    """(items for :func:`~animkit.io.gltf.save_gltf`, the scene's fps, its time range):
    skeletons first (objects may be parented to their joints), objects with their parents
    before them, IK target empties, the camera."""
    from animkit.errors import InputError
    from animkit.io._gltf_graph import CameraItem, IKTargetItem
    from animkit.io.gltf import SkeletonAnimation

    for attr in ("objects", "skeletons", "clip", "fps", "frame_range"):
        if not hasattr(scene, attr):
            raise InputError(
                "source: expected a Motion, a SkeletonAnimation, a sequence of them or a "
                f"scene from animkit.io.load_scene, found {type(scene).__name__}"
            )
    fps = float(scene.fps)
    first, last = scene.frame_range
    time_range = (first / fps, last / fps)
    items: list[Any] = []
    targets: list[Any] = []
    for name, entry in scene.skeletons.items():
        visuals = scene_visuals(entry)
        if entry.ik:
            motion = scene.solve_ik(name)
            items.append(_MotionItem(name, motion, entry.to_world, visuals))
            items.append(_JointWorlds(scene, name, motion))
            targets.append(IKTargetItem(scene, name))
        else:
            channels = {param: scene.clip[path] for param, path in entry.paths.items()}
            anim = SkeletonAnimation(entry.skeleton, channels, name, entry.to_world, visuals)
            items.append(anim)
            items.append(_JointWorlds(scene, name))
    items.extend(_ObjectItem(scene, name) for name in _parents_first(scene))
    placements = [
        _Placement(scene, item.name, item.motion)
        for item in items
        if isinstance(item, _JointWorlds)
    ]
    items.extend(placements)
    items.extend(targets)
    if getattr(scene, "camera", None) is not None:
        items.append(CameraItem(scene))
    return items, fps, time_range
