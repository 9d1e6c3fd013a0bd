"""A scene's graph as glTF: parented objects, the camera, IK target empties (export), and
the cameras of a file (import).

- A parented object is a child node of its parent's node (an object, or a skeleton joint
  ``walker/LeftHand``), its local transform ``parent_to_world⁻¹ · object_to_world``
  sampled at every frame, so animated parents carry their children in any viewer. A local
  transform that is a rotation times a scale is one node (translation, rotation, scale);
  one that shears (a parent that scales unevenly under a turning child, or squash and
  stretch) is two, ``(translation, rotation U, scale Σ) -> (rotation Vᵀ)`` from its
  singular value decomposition, exact at every frame.
- The scene camera is a node with a glTF camera: perspective (``yfov`` the scene's fov at
  the first frame, ``aspectRatio`` the render size's, ``znear`` the camera's near
  distance, ``zfar`` a thousand times its farthest look-at distance) or orthographic
  (``ymag`` half the view height). Its position and orientation (it looks along its -Z,
  +Y up, as animkit's camera) are sampled at every frame; an animated fov, which core
  glTF cannot animate, is kept in the camera's ``extras.animkit.yfov`` (times, values).
- An IK target is an empty node ``<skeleton>_<joint>_target``: a child of the object it
  follows (so it keeps that object's parent), else a root node moving with its channel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from animkit.errors import InputError
from animkit.io._gltf_tracks import TimeRange, Track, export_grid
from animkit.rotations import continuous_signs, quat_from_matrix
from animkit.typing import FloatArray

__all__ = [
    "CameraItem",
    "IKTargetItem",
    "add_sampled",
    "parent_of",
    "read_cameras",
    "rigid_inverse",
]


def rigid_inverse(m: FloatArray) -> FloatArray:
    """Inverse of transforms (..., 4, 4) whose linear part is invertible."""
    return np.asarray(np.linalg.inv(m), dtype=np.float64)


def _trs(linear: FloatArray) -> tuple[FloatArray, FloatArray] | None:
    """(rotations (F, 3, 3), scales (F, 3)) when every ``linear`` (F, 3, 3) is R·diag(s)
    with s > 0, else None."""
    s = np.linalg.norm(linear, axis=-2)  # column norms
    if (s <= 1e-12).any():
        return None
    r = linear / s[:, None, :]
    err = np.abs(np.einsum("fki,fkj->fij", r, r) - np.eye(3)).max()
    if err > 1e-9 or (np.linalg.det(r) <= 0).any():
        return None
    return r, s


def add_sampled(
    ex: Any,
    name: str,
    parent: int,
    local: FloatArray,
    grid: FloatArray,
    extras: Any = None,
    suffix: str = "_shear",
) -> int:
    """Nodes for the transforms ``local`` (F, 4, 4) (node_to_parent at the times ``grid``)
    under node ``parent`` (-1: a root): one node, or two when they shear. Returns the node
    whose world transform is ``parent_to_world @ local`` (children attach there)."""
    linear = local[:, :3, :3]
    translation = local[:, :3, 3]
    trs = _trs(linear)
    moving = local.shape[0] > 1 and np.abs(local - local[:1]).max() > 0.0
    if trs is not None:
        rot, scale = trs
        first = np.eye(4)
        first[:3, :3] = rot[0]
        first[:3, 3] = translation[0]
        node = int(ex.add_node(name, parent, first, scale=scale[0], extras=extras))
        if moving:
            quats = continuous_signs(quat_from_matrix(rot))
            ex.tracks.append(Track(node, "translation", "LINEAR", grid, translation))
            ex.tracks.append(Track(node, "rotation", "LINEAR", grid, quats))
            ex.tracks.append(Track(node, "scale", "LINEAR", grid, scale))
        return node
    u, sigma, vt = np.linalg.svd(linear)
    fix = np.linalg.det(u) < 0  # proper rotations: flip one pair of columns and rows
    u[fix, :, -1] *= -1.0
    vt[fix, -1, :] *= -1.0
    first = np.eye(4)
    first[:3, :3] = u[0]
    first[:3, 3] = translation[0]
    node = int(ex.add_node(name, parent, first, scale=sigma[0], extras=extras))
    inner = np.eye(4)
    inner[:3, :3] = vt[0]
    mid = int(ex.add_node(f"{name}{suffix}", node, inner))
    if moving:
        ex.tracks.append(Track(node, "translation", "LINEAR", grid, translation))
        ex.tracks.append(
            Track(node, "rotation", "LINEAR", grid, continuous_signs(quat_from_matrix(u)))
        )
        ex.tracks.append(Track(node, "scale", "LINEAR", grid, sigma))
        ex.tracks.append(
            Track(mid, "rotation", "LINEAR", grid, continuous_signs(quat_from_matrix(vt)))
        )
    return mid


@dataclass
class CameraItem:
    """The scene's camera (see the module docstring)."""

    scene: Any

    def add_to(self, ex: Any, fps: float, time_range: TimeRange, place: Any = None) -> None:
        from animkit.render.camera import Camera

        cam = self.scene.camera
        if cam is None:
            return
        grid = export_grid(fps, time_range)
        frames = self.scene.camera_frames(self.scene.clip.sample(grid))
        f = float(ex.scale)
        position = np.asarray(frames.position, dtype=np.float64) * f
        look_at = np.asarray(frames.look_at, dtype=np.float64) * f
        fov = np.broadcast_to(np.asarray(frames.fov, dtype=np.float64), grid.shape)
        height = None if frames.height is None else np.asarray(frames.height) * f
        view = Camera(
            position,
            target=look_at,
            up=frames.up,
            fov=fov,
            projection=frames.projection,
            height=height,
            near=frames.near * f,
        )
        c2w = np.broadcast_to(view.camera_to_world(), (grid.shape[0], 4, 4))
        w, h = (int(v) for v in self.scene.render.size)
        reach = float(np.linalg.norm(look_at - position, axis=-1).max())
        gltf: dict[str, Any] = {"name": "camera"}
        if frames.projection == "orthographic":
            height = np.broadcast_to(np.asarray(view.view_height()), grid.shape)
            ymag = 0.5 * float(height[0])
            gltf["type"] = "orthographic"
            gltf["orthographic"] = {
                "xmag": ymag * w / h,
                "ymag": ymag,
                "znear": 0.0,
                "zfar": max(1000.0 * reach, 1.0),
            }
        else:
            gltf["type"] = "perspective"
            gltf["perspective"] = {
                "yfov": float(fov[0]),
                "aspectRatio": w / h,
                "znear": float(frames.near) * f,
                "zfar": max(1000.0 * reach, 1e4 * float(frames.near) * f),
            }
            if np.ptp(fov) > 0.0:
                gltf["extras"] = {
                    "animkit": {"yfov": {"times": grid.tolist(), "values": fov.tolist()}}
                }
        parent_name = graph_parent(self.scene, "camera", cam)
        parent, local = under_parent(ex, parent_name, "camera.parent", grid, np.array(c2w))
        ex.cameras.append(gltf)
        node = add_sampled(
            ex, "camera", parent, local, grid, extras={"animkit": {"camera": "camera"}}
        )
        ex.nodes[node].camera = len(ex.cameras) - 1


def graph_parent(scene: Any, owner: str, item: Any) -> str | None:
    """The export name of ``owner``'s parent (``objects/<name>``, ``camera`` or
    ``skeletons/<name>``): an object's name or ``skeleton/joint``, from the scene graph
    (``scene.graph``) or else ``item.parent``; None for a root."""
    for entry in getattr(scene, "graph", ()) or ():
        if entry.owner == owner and entry.parent is not None:
            parent = str(entry.parent)
            for prefix in ("objects/", "skeletons/"):
                if parent.startswith(prefix):
                    return parent[len(prefix) :]
            return parent
    found = getattr(item, "parent", None)
    return None if found is None else str(found)


def under_parent(
    ex: Any, name: str | None, where: str, grid: FloatArray, world: FloatArray
) -> tuple[int, FloatArray]:
    """(the parent's node index, -1 for none; ``world`` (F, 4, 4) at ``grid`` made local to
    parent ``name``'s node: ``parent_to_world⁻¹ · world``)."""
    if name is None:
        return -1, world
    parent, parent_world = parent_of(ex, name, where, grid)
    return parent, rigid_inverse(parent_world) @ world


def parent_of(ex: Any, name: str, where: str, grid: FloatArray) -> tuple[int, FloatArray]:
    """The node index and world transforms (F, 4, 4) at ``grid`` of parent ``name``."""
    if name not in ex.attach or name not in ex.worlds:
        known = ", ".join(sorted(ex.attach)) or "none"
        raise InputError(f"{where}: unknown parent {name!r} in the exported scene; known: {known}")
    world = np.broadcast_to(ex.worlds[name](grid), (grid.shape[0], 4, 4))
    return int(ex.attach[name]), world


@dataclass
class IKTargetItem:
    """The IK targets of one skeleton as empties (see the module docstring)."""

    scene: Any
    skeleton: str

    def _object_targets(self) -> dict[str, str]:
        """joint -> the object a position target follows (``target: objects/<name>``)."""
        out: dict[str, str] = {}
        doc = getattr(self.scene, "document", None) or {}
        for spec in doc.get("skeletons", []) or []:
            if not isinstance(spec, dict) or spec.get("name") != self.skeleton:
                continue
            for entry in spec.get("ik", []) or []:
                if not isinstance(entry, dict):
                    continue
                for body in entry.values():
                    if isinstance(body, dict) and isinstance(body.get("target"), str):
                        ref = body["target"]
                        if ref.startswith("objects/") and isinstance(body.get("joint"), str):
                            out[body["joint"]] = ref.split("/", 1)[1]
        return out

    def add_to(self, ex: Any, fps: float, time_range: TimeRange, place: Any = None) -> None:
        entry = self.scene.skeletons[self.skeleton]
        follows = self._object_targets()
        grid = export_grid(fps, time_range)
        poses = None
        for spec in entry.ik:
            if spec.position_path is None:
                continue
            name = f"{self.skeleton}_{spec.joint}_target"
            extras = {"animkit": {"ik_target": f"{self.skeleton}/{spec.joint}"}}
            obj = follows.get(spec.joint)
            if obj is not None and obj in ex.attach:
                ex.add_node(name, int(ex.attach[obj]), np.eye(4), extras=extras)
                continue
            if poses is None:
                poses = self.scene.clip.sample(grid)
            local = np.tile(np.eye(4), (grid.shape[0], 1, 1))
            local[:, :3, 3] = np.asarray(poses[spec.position_path]) * float(ex.scale)
            add_sampled(ex, name, -1, local, grid, extras=extras)


# ------------------------------------------------------------------------------ import
def _number(doc: Any, where: str, value: object, positive: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise doc.error(where, f"expected a number, found {value!r}")
    v = float(value)
    if not math.isfinite(v) or (v <= 0.0 if positive else v < 0.0):
        raise doc.error(where, f"expected a {'positive' if positive else 'non-negative'} number")
    return v


def read_cameras(doc: Any) -> list[dict[str, Any]]:
    """The file's cameras, checked: ``{"name", "type", "yfov", "aspect", "znear", "zfar",
    "xmag", "ymag"}`` (absent values None)."""
    out = []
    for c, _ in enumerate(doc.items("cameras")):
        at = f"cameras[{c}]"
        cam = doc.item("cameras", c)
        kind = cam.get("type")
        item: dict[str, Any] = dict.fromkeys(("yfov", "aspect", "znear", "zfar", "xmag", "ymag"))
        name = cam.get("name")
        item["name"] = name if isinstance(name, str) and name else f"camera_{c}"
        item["type"] = kind
        if kind == "perspective":
            p = doc.obj(f"{at}.perspective", cam.get("perspective"))
            item["yfov"] = _number(doc, f"{at}.perspective.yfov", p.get("yfov"))
            item["znear"] = _number(doc, f"{at}.perspective.znear", p.get("znear"))
            if "aspectRatio" in p:
                item["aspect"] = _number(doc, f"{at}.perspective.aspectRatio", p["aspectRatio"])
            if "zfar" in p:
                item["zfar"] = _number(doc, f"{at}.perspective.zfar", p["zfar"])
        elif kind == "orthographic":
            o = doc.obj(f"{at}.orthographic", cam.get("orthographic"))
            for key in ("xmag", "ymag", "zfar"):
                item[key] = _number(doc, f"{at}.orthographic.{key}", o.get(key))
            item["znear"] = _number(doc, f"{at}.orthographic.znear", o.get("znear"), False)
        else:
            raise doc.error(f"{at}.type", f"expected perspective or orthographic, found {kind!r}")
        item["yfov_keys"] = _yfov_keys(doc, at, cam.get("extras"))
        out.append(item)
    return out


def _yfov_keys(doc: Any, at: str, extras: object) -> tuple[FloatArray, FloatArray] | None:
    """``extras.animkit.yfov`` {times, values} of a camera as animkit writes it, or None."""
    mine = extras.get("animkit") if isinstance(extras, dict) else None
    keys = mine.get("yfov") if isinstance(mine, dict) else None
    if not isinstance(keys, dict):
        return None
    where = f"{at}.extras.animkit.yfov"
    times, values = keys.get("times"), keys.get("values")
    if not (isinstance(times, list) and isinstance(values, list) and len(times) == len(values)):
        raise doc.error(where, "expected times and values, two arrays of one length")
    t = doc.numbers(f"{where}.times", times, len(times))
    v = doc.numbers(f"{where}.values", values, len(values))
    if t.size == 0 or (np.diff(t) <= 0).any() or not ((v > 0) & (v < math.pi)).all():
        raise doc.error(where, "expected increasing times and angles in (0, pi) radians")
    return t, v
