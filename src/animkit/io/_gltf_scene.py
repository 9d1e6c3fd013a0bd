"""A scene (:func:`animkit.io.load_scene`) as glTF: objects as mesh nodes, skeletons.

Each object is a node carrying its animated translation, rotation and scale (curves kept
exactly where glTF can, as for skeleton parameters) with a child node holding its mesh
(placed at the shape's offset). An object under squash and stretch (a symmetric matrix
between its translation and its rotation) is sampled at the frame rate and written as
``node (translation, rotation U V, scale Λ) -> child (rotation Vᵀ) -> mesh`` from the polar
decomposition ``M R S = U V Λ Vᵀ``, which is exact at every frame. Colour and visibility
channels are not written (core glTF cannot animate them); the static colour is the
material's. Skeletons with IK constraints are solved (:meth:`Scene.solve_ik`) and written
as motions; the others as :class:`~animkit.io.gltf.SkeletonAnimation`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from animkit.io._gltf_export import Exporter
from animkit.io._gltf_tracks import (
    Track,
    classify,
    distinct_f32,
    frame_grid,
    motion_tracks,
    one_sided,
    source_keys,
)
from animkit.rotations import continuous_signs, matrix_from_quat, quat_from_matrix

__all__ = ["scene_items"]

FloatArray = NDArray[np.float64]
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
        return Track(node, path, "CUBICSPLINE", times, values, t_in, t_out)

    def add_to(
        self,
        ex: Exporter,
        fps: float,
        time_range: tuple[float, float] | None,
        place: Any = None,
    ) -> None:
        obj = self.scene.objects[self.name]
        start, end = time_range if time_range is not None else (0.0, 0.0)
        grid = frame_grid(start, end, fps)
        color = tuple(float(c) for c in obj.color) if obj.color is not None else (0.7, 0.7, 0.72)
        size = _shape_size(obj.shape, dict(obj.dimensions))
        offset = np.asarray(obj.offset, dtype=np.float64)
        if "stretch" in obj.paths:
            self._add_stretched(ex, grid, color, size, offset)
            return
        local = np.eye(4)
        local[:3, :3] = matrix_from_quat(obj.rotation)
        local[:3, 3] = obj.position
        node = ex.add_node(
            self.name,
            -1,
            local,
            scale=np.asarray(obj.scale),
            extras={"animkit": {"object": self.name}},
        )
        self._add_shape(ex, node, np.eye(3), offset, obj.shape, size, color)
        for prop in ("position", "rotation", "scale"):
            track = self._track(node, prop, (start, end), grid)
            if track is not None:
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
        return holder

    def _add_stretched(
        self,
        ex: Exporter,
        grid: FloatArray,
        color: tuple[float, ...],
        size: object,
        offset: FloatArray,
    ) -> None:
        obj = self.scene.objects[self.name]
        poses = self.scene.clip.sample(grid)
        world = self.scene.object_to_world(self.name, poses)  # (F, 4, 4), offset included
        linear = world[:, :3, :3]
        u, sigma, vt = np.linalg.svd(linear)
        fix = np.linalg.det(u) < 0  # make U and Vᵀ proper rotations (flip one pair)
        u[fix, :, -1] *= -1.0
        vt[fix, -1, :] *= -1.0
        # linear = U diag(s) Vᵀ: the outer node turns by U and scales by s, the inner by Vᵀ
        outer_rot = u
        inner_rot = vt
        first = np.eye(4)
        first[:3, :3] = outer_rot[0]
        first[:3, 3] = world[0, :3, 3] - linear[0] @ offset
        node = ex.add_node(
            self.name, -1, first, scale=sigma[0], extras={"animkit": {"object": self.name}}
        )
        inner = np.eye(4)
        inner[:3, :3] = inner_rot[0]
        mid = ex.add_node(f"{self.name}_stretch", node, inner)
        self._add_shape(ex, mid, np.eye(3), offset, obj.shape, size, color)
        translation = world[:, :3, 3] - np.einsum("fij,j->fi", linear, offset)
        ex.tracks.append(Track(node, "translation", "LINEAR", grid, translation))
        ex.tracks.append(
            Track(node, "rotation", "LINEAR", grid, continuous_signs(quat_from_matrix(outer_rot)))
        )
        ex.tracks.append(Track(node, "scale", "LINEAR", grid, sigma))
        ex.tracks.append(
            Track(mid, "rotation", "LINEAR", grid, continuous_signs(quat_from_matrix(inner_rot)))
        )


@dataclass
class _MotionItem:
    name: str
    motion: Any
    to_world: Any = None

    def add_to(
        self,
        ex: Exporter,
        fps: float,
        time_range: tuple[float, float] | None,
        place: Any = None,
    ) -> None:
        from animkit.io._gltf_export import check_start

        sk = self.motion.skeleton
        check_start(float(self.motion.start_time), f"{self.name}: the motion")
        to_world = self.to_world if place is None else place(sk, self.to_world)
        rest = np.asarray(sk.rest)
        nodes = ex.add_skeleton(self.name, sk, rest, rest, to_world=to_world)
        ex.tracks.extend(motion_tracks(sk, self.motion.params, self.motion.times, nodes))


def scene_items(scene: Any) -> tuple[list[Any], float, tuple[float, float] | None]:
    """(items for :func:`~animkit.io.gltf.save_gltf`, the scene's fps, its time range)."""
    from animkit.errors import InputError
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
    items: list[Any] = [_ObjectItem(scene, name) for name in scene.objects]
    for name, entry in scene.skeletons.items():
        if entry.ik:
            items.append(_MotionItem(name, scene.solve_ik(name), entry.to_world))
        else:
            channels = {param: scene.clip[path] for param, path in entry.paths.items()}
            items.append(SkeletonAnimation(entry.skeleton, channels, name, entry.to_world))
    return items, fps, time_range
