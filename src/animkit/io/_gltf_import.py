"""Reading glTF: the node hierarchy, skins and one TRS animation, checked at the edge.

:func:`read` turns a file into :class:`Scene` (nodes with their rest TRS and parents, the
skins' joints) and the :class:`Track` list of one animation, refusing what animkit cannot
use with a :class:`~animkit.errors.FileFormatError` that names the file and the JSON path.
:func:`sample` evaluates tracks exactly as glTF defines them (STEP, LINEAR with slerp for
rotations, CUBICSPLINE with tangents scaled by the key interval, rotations normalized).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from animkit.curves import KEY_GAP, first_close_step
from animkit.errors import UnknownNameError
from animkit.io._gltf_doc import FLOAT32_MAX, Document, is_rigid
from animkit.io._gltf_graph import read_cameras
from animkit.rotations import quat_from_matrix, slerp
from animkit.typing import FloatArray

__all__ = ["Node", "Scene", "Track", "read", "sample", "scaled"]

_WIDTH = {"translation": 3, "rotation": 4, "scale": 3}
_INTERPOLATIONS = ("LINEAR", "STEP", "CUBICSPLINE")


@dataclass(frozen=True)
class Node:
    """One node: unique name, parent index (-1 for a root), rest TRS, and what it holds."""

    name: str
    parent: int
    translation: FloatArray  # (3,)
    rotation: FloatArray  # (4,) w, x, y, z
    scale: FloatArray  # (3,)
    has_matrix: bool
    mesh: int | None
    skin: int | None
    extras: dict[str, Any]
    camera: int | None = None


@dataclass(frozen=True)
class Track:
    """One animation channel: node, property, interpolation and keys (see glTF)."""

    node: int
    path: str
    interpolation: str
    times: FloatArray  # (K,)
    values: FloatArray  # (K, D); rotations (w, x, y, z)
    in_tangents: FloatArray | None  # (K, D) per second (CUBICSPLINE)
    out_tangents: FloatArray | None
    where: str  # JSON path of the channel, for messages


@dataclass(frozen=True)
class Scene:
    """What :func:`read` found: nodes (in file order), the nodes in topological order, the
    joints of every skin, and the chosen animation's name, tracks and animkit extras."""

    nodes: tuple[Node, ...]
    order: tuple[int, ...]
    skins: tuple[tuple[int, ...], ...]
    animation: str
    tracks: tuple[Track, ...]
    extras: dict[str, Any]
    cameras: tuple[dict[str, Any], ...] = ()
    scene_extras: dict[str, Any] | None = None


def _unique_names(raw: list[str]) -> list[str]:
    """``raw`` with repeats renamed ``name.001``, ``name.002``... (linear time: each base
    name remembers the last suffix it tried)."""
    taken = set(raw)
    seen: set[str] = set()
    tried: dict[str, int] = {}
    out = []
    for name in raw:
        if name not in seen:
            seen.add(name)
            out.append(name)
            continue
        k = tried.get(name, 0)
        n = name
        while n in taken:
            k += 1
            n = f"{name}.{k:03d}"
        tried[name] = k
        taken.add(n)
        out.append(n)
    return out


def _read_nodes(doc: Document) -> tuple[list[Node], list[int]]:
    raw = doc.items("nodes")
    count = len(raw)
    parents = [-1] * count
    names: list[str] = []
    for i, node in enumerate(raw):
        if type(node) is not dict:
            doc.item("nodes", i)  # raises, located
        children = node.get("children", [])
        if type(children) is not list:
            children = doc.array(f"nodes[{i}].children", children)
        for c, child in enumerate(children):
            k = child if type(child) is int and 0 <= child < count else -1
            if k < 0:
                k = doc.index(f"nodes[{i}].children[{c}]", child, "nodes")
            if k == i:
                raise doc.error(f"nodes[{i}].children[{c}]", "a node cannot be its own child")
            if parents[k] >= 0:
                raise doc.error(
                    f"nodes[{i}].children[{c}]",
                    f"node {k} is already a child of node {parents[k]} (a node has one parent)",
                )
            parents[k] = i
        name = node.get("name")
        base = name.strip().replace("/", "_") if isinstance(name, str) and name.strip() else ""
        names.append(base or f"node_{i}")
    # topological order (parents first), refusing cycles
    order: list[int] = []
    state = [0] * len(raw)
    for start in range(len(raw)):
        path: list[int] = []
        k = start
        while k >= 0 and state[k] == 0:
            state[k] = 1
            path.append(k)
            k = parents[k]
        if k >= 0 and state[k] == 1:
            raise doc.error(f"nodes[{k}].children", "the node hierarchy has a cycle")
        for n in reversed(path):
            state[n] = 2
            order.append(n)
    unique = _unique_names(names)
    trs = _node_trs(doc, raw)
    nodes: list[Node] = []
    translations, rotations, scales = (list(a) for a in trs)  # row views, made at once
    for i, node in enumerate(raw):
        has_matrix = "matrix" in node
        if has_matrix:
            t, q, scale = _matrix_trs(doc, f"nodes[{i}]", node["matrix"])
        else:
            t, q, scale = translations[i], rotations[i], scales[i]
        mesh = skin = camera = None
        if "mesh" in node:
            mesh = doc.index(f"nodes[{i}].mesh", node["mesh"], "meshes")
        if "skin" in node:
            skin = doc.index(f"nodes[{i}].skin", node["skin"], "skins")
        if "camera" in node:
            camera = doc.index(f"nodes[{i}].camera", node["camera"], "cameras")
        extras = node.get("extras")
        animkit = extras.get("animkit") if isinstance(extras, dict) else None
        nodes.append(
            Node(
                unique[i],
                parents[i],
                t,
                q,
                scale,
                has_matrix,
                mesh,
                skin,
                animkit if isinstance(animkit, dict) else {},
                camera,
            )
        )
    return nodes, order


def _node_trs(doc: Document, raw: list[Any]) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Every node's translation (N, 3), rotation (N, 4) (w, x, y, z, unit) and scale (N, 3),
    read at once (a node given by a matrix gets the defaults here); a bad value is located
    by the per-node check."""
    fields = {
        "translation": (3, (0.0, 0.0, 0.0)),
        "rotation": (4, (0.0, 0.0, 0.0, 1.0)),
        "scale": (3, (1.0, 1.0, 1.0)),
    }
    out = {}
    numbers = {int, float}
    for key, (width, default) in fields.items():
        rows = [node.get(key, default) for node in raw]  # the nodes are objects (checked)
        # the checks run in C (map, set); the Python loop only locates a bad value
        good = set(map(type, rows)) <= {list, tuple} and set(map(len, rows)) <= {width}
        good = good and set(map(type, itertools.chain.from_iterable(rows))) <= numbers
        if not good:
            for i, value in enumerate(rows):
                ok = isinstance(value, list | tuple) and len(value) == width
                if not (ok and all(type(v) in numbers for v in value)):
                    doc.numbers(f"nodes[{i}].{key}", value, width)  # raises, located
        a = np.array(rows, dtype=np.float64).reshape(-1, width)
        bad = ~(np.abs(a) <= FLOAT32_MAX).all(axis=1)
        if bad.any():
            i = int(bad.argmax())
            doc.numbers(f"nodes[{i}].{key}", raw[i][key], width)  # raises, located
        out[key] = a
    xyzw = out["rotation"]
    norm = np.linalg.norm(xyzw, axis=1)
    bad = np.abs(norm - 1.0) > 1e-3
    if bad.any():
        i = int(bad.argmax())
        raise doc.error(
            f"nodes[{i}].rotation", f"expected a unit quaternion, found norm {norm[i]:.6g}"
        )
    q = xyzw[:, [3, 0, 1, 2]] / norm[:, None]
    return out["translation"], q, out["scale"]


def _matrix_trs(
    doc: Document, at: str, matrix: object
) -> tuple[FloatArray, FloatArray, FloatArray]:
    m = doc.numbers(f"{at}.matrix", matrix, 16).reshape(4, 4).T
    scale = np.linalg.norm(m[:3, :3], axis=0)
    if (scale <= 1e-12).any():
        raise doc.error(f"{at}.matrix", "the matrix is singular (a zero scale)")
    unscaled = m.copy()
    unscaled[:3, :3] /= scale
    if not is_rigid(unscaled):
        raise doc.error(
            f"{at}.matrix",
            "expected a translation, rotation and scale; the matrix shears or mirrors",
        )
    return m[:3, 3].copy(), quat_from_matrix(unscaled[:3, :3]), scale


def _read_skins(doc: Document) -> list[tuple[int, ...]]:
    skins = []
    for s, _ in enumerate(doc.items("skins")):
        skin = doc.item("skins", s)
        joints = doc.array(f"skins[{s}].joints", skin.get("joints"))
        if not joints:
            raise doc.error(f"skins[{s}].joints", "expected at least one joint")
        skins.append(
            tuple(doc.index(f"skins[{s}].joints[{k}]", j, "nodes") for k, j in enumerate(joints))
        )
    return skins


def _choose_animation(doc: Document, animation: int | str | None) -> int:
    anims = doc.items("animations")
    if animation is None:
        return 0 if anims else -1  # -1: no animation, the nodes at rest (a static file)
    if isinstance(animation, str):
        names = [doc.item("animations", a).get("name", f"#{a}") for a in range(len(anims))]
        if animation not in names:
            raise UnknownNameError(
                f"{doc.name}: unknown animation {animation!r}; known: "
                + ", ".join(str(n) for n in names)
            )
        return names.index(animation)
    if isinstance(animation, bool) or not isinstance(animation, int):
        raise UnknownNameError(f"animation: expected an index or a name, found {animation!r}")
    if not 0 <= animation < len(anims):
        raise UnknownNameError(
            f"{doc.name}: animation index {animation} out of range ({len(anims)} animations)"
        )
    return animation


def _read_tracks(doc: Document, a: int, nodes: list[Node]) -> list[Track]:
    at = f"animations[{a}]"
    anim = doc.item("animations", a)
    samplers = doc.array(f"{at}.samplers", anim.get("samplers"))
    channels = doc.array(f"{at}.channels", anim.get("channels"))
    if not channels:
        raise doc.error(f"{at}.channels", "the animation has no channels")
    seen: dict[tuple[int, str], int] = {}
    tracks = []
    for c, _ in enumerate(channels):
        cat = f"{at}.channels[{c}]"
        channel = doc.obj(cat, channels[c])
        si = channel.get("sampler")
        if isinstance(si, bool) or not isinstance(si, int):
            raise doc.error(f"{cat}.sampler", f"expected a sampler index, found {si!r}")
        if not 0 <= si < len(samplers):
            raise doc.error(f"{cat}.sampler", f"index {si} out of range ({len(samplers)} samplers)")
        target = doc.obj(f"{cat}.target", channel.get("target"))
        path = target.get("path")
        if path == "weights":
            raise doc.error(
                f"{cat}.target.path",
                "morph target weights are not supported (animkit reads translation, rotation "
                "and scale channels)",
            )
        if not isinstance(path, str) or path not in _WIDTH:
            raise doc.error(
                f"{cat}.target.path",
                f"expected translation, rotation or scale, found {path!r}"
                + (" (an extension's target is not supported)" if "extensions" in target else ""),
            )
        if "node" not in target:
            raise doc.error(f"{cat}.target.node", "missing: the channel targets no node")
        node = doc.index(f"{cat}.target.node", target["node"], "nodes")
        if nodes[node].has_matrix:
            raise doc.error(
                f"{cat}.target.node",
                f"node {node} ({nodes[node].name!r}) is animated but has a matrix; glTF "
                "animates only nodes given by translation, rotation and scale",
            )
        if (node, path) in seen:
            raise doc.error(
                cat, f"node {node} {path} is already animated by channel {seen[node, path]}"
            )
        seen[node, path] = c
        sat = f"{at}.samplers[{si}]"
        sampler = doc.obj(sat, samplers[si])
        interp = sampler.get("interpolation", "LINEAR")
        if interp not in _INTERPOLATIONS:
            raise doc.error(
                f"{sat}.interpolation", f"expected LINEAR, STEP or CUBICSPLINE, found {interp!r}"
            )
        ii = doc.index(f"{sat}.input", sampler.get("input"), "accessors")
        oi = doc.index(f"{sat}.output", sampler.get("output"), "accessors")
        kind, comp = doc.accessor_type(ii)
        if (kind, comp) != ("SCALAR", "FLOAT"):
            raise doc.error(
                f"{sat}.input", f"expected a SCALAR FLOAT accessor, found {kind} {comp}"
            )
        times = doc.accessor(ii, f"{sat}.input")[:, 0]
        k = first_close_step(times)  # the curves' rule: each key a key gap after the last
        if k > 0:
            raise doc.error(
                f"{sat}.input",
                f"key times must increase strictly: key {k} at {times[k]:g} s follows "
                f"{times[k - 1]:g} s (accessor {ii}; expected at least {KEY_GAP:g} x "
                "max(1, |t|) s later)",
            )
        width = _WIDTH[path]
        okind, ocomp = doc.accessor_type(oi)
        if okind != f"VEC{width}":
            raise doc.error(
                f"{sat}.output", f"expected a VEC{width} accessor for {path}, found {okind}"
            )
        if ocomp != "FLOAT" and not (
            path == "rotation" and doc.item("accessors", oi).get("normalized") is True
        ):
            raise doc.error(f"{sat}.output", f"expected FLOAT components for {path}, found {ocomp}")
        out = doc.accessor(oi, f"{sat}.output")
        k = times.shape[0]
        need = 3 * k if interp == "CUBICSPLINE" else k
        if out.shape[0] != need:
            raise doc.error(
                f"{sat}.output",
                f"{interp} with {k} key times needs {need} output values, found {out.shape[0]}",
            )
        if path == "rotation":
            out = out[:, [3, 0, 1, 2]]
        a_in = b_out = None
        if interp == "CUBICSPLINE":
            triples = out.reshape(k, 3, width)
            a_in, values, b_out = triples[:, 0], triples[:, 1], triples[:, 2]
        else:
            values = out
        if path == "rotation":
            norms = np.linalg.norm(values, axis=1)
            if (norms < 1e-6).any():
                raise doc.error(f"{sat}.output", "a rotation key is a zero quaternion")
            if interp != "CUBICSPLINE":
                values = values / norms[:, None]
        tracks.append(Track(node, path, interp, times, values, a_in, b_out, cat))
    return tracks


def read(path: str | Path, animation: int | str | None = None) -> Scene:
    """Read the nodes, skins and one animation (index, name, or None for the first; a
    file without animations gives no tracks and the animation name ``"static"``)."""
    doc = Document(path)
    doc.check_images()
    nodes, order = _read_nodes(doc)
    skins = _read_skins(doc)
    a = _choose_animation(doc, animation)
    tracks = _read_tracks(doc, a, nodes) if a >= 0 else []
    anim = doc.item("animations", a) if a >= 0 else {"name": "static"}
    cameras = read_cameras(doc)
    scene_extras: dict[str, Any] | None = None
    scenes = doc.items("scenes")
    if scenes:
        first = doc.item("scenes", 0).get("extras")
        scene_extras = first.get("animkit") if isinstance(first, dict) else None
    name = anim.get("name")
    extras = anim.get("extras")
    animkit = extras.get("animkit") if isinstance(extras, dict) else None
    return Scene(
        tuple(nodes),
        tuple(order),
        tuple(skins),
        name if isinstance(name, str) and name else f"animation_{a}",
        tuple(tracks),
        animkit if isinstance(animkit, dict) else {},
        tuple(cameras),
        scene_extras if isinstance(scene_extras, dict) else None,
    )


# ----------------------------------------------------------------------------- sampling
def _normalize(q: FloatArray) -> FloatArray:
    out: FloatArray = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return out


def sample(track: Track, t: FloatArray, snap: float = 0.0) -> FloatArray:
    """Values (N, D) of ``track`` at times ``t`` (N,), as glTF defines them: held before
    the first key and after the last; rotations unit (w, x, y, z). Times within ``snap``
    seconds of a key take that key's value."""
    times = track.times
    k = times.shape[0]
    if k == 1:
        v = track.values[0]
        if track.path == "rotation":
            v = _normalize(v)
        return np.broadcast_to(v, (t.shape[0], v.shape[0])).copy()
    if track.interpolation == "STEP":
        i = np.clip(np.searchsorted(times, t + snap, side="right") - 1, 0, k - 1)
        return track.values[i].copy()
    i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, k - 2)
    t0, t1 = times[i], times[i + 1]
    td = t1 - t0
    s = np.clip((t - t0) / td, 0.0, 1.0)
    if snap > 0.0:
        s = np.where(np.abs(t - t0) <= snap, 0.0, np.where(np.abs(t - t1) <= snap, 1.0, s))
    if track.interpolation == "LINEAR":
        v0, v1 = track.values[i], track.values[i + 1]
        if track.path == "rotation":
            return slerp(v0, v1, s)
        out: FloatArray = v0 + s[:, None] * (v1 - v0)
        return out
    assert track.in_tangents is not None and track.out_tangents is not None
    s2, s3 = s * s, s * s * s
    h00 = 2 * s3 - 3 * s2 + 1
    h10 = s3 - 2 * s2 + s
    h01 = -2 * s3 + 3 * s2
    h11 = s3 - s2
    v = (
        h00[:, None] * track.values[i]
        + (td * h10)[:, None] * track.out_tangents[i]
        + h01[:, None] * track.values[i + 1]
        + (td * h11)[:, None] * track.in_tangents[i + 1]
    )
    if track.path != "rotation":
        return v
    # a spline through q and -q passes through zero: there, the nearer key's rotation
    nearer = track.values[np.where(s < 0.5, i, i + 1)]
    degenerate = np.linalg.norm(v, axis=-1) < 1e-12 * np.linalg.norm(nearer, axis=-1)
    return _normalize(np.where(degenerate[:, None], nearer, v))


def scaled(scene: Scene, factor: float) -> Scene:
    """``scene`` with every length times ``factor``: node translations, translation keys
    and tangents, the cameras' clipping distances and orthographic sizes."""
    from dataclasses import replace

    nodes = tuple(replace(n, translation=n.translation * factor) for n in scene.nodes)
    tracks = tuple(
        replace(
            tr,
            values=tr.values * factor,
            in_tangents=None if tr.in_tangents is None else tr.in_tangents * factor,
            out_tangents=None if tr.out_tangents is None else tr.out_tangents * factor,
        )
        if tr.path == "translation"
        else tr
        for tr in scene.tracks
    )
    lengths = ("znear", "zfar", "xmag", "ymag")
    cameras = tuple(
        {k: (v * factor if k in lengths and v is not None else v) for k, v in c.items()}
        for c in scene.cameras
    )
    return replace(scene, nodes=nodes, tracks=tracks, cameras=cameras)
