"""The file a viewer session edits: what is drawn, what is keyed, how it is saved.

A :class:`Document` is read once from one file and holds

- ``figures``: the skeletons, each with its parameters at every frame (``params``, (F, P),
  radians and the file's length unit) — the poses that the timeline plays and that keys
  change;
- ``objects``: the scene's shapes, placed at every frame (drawn, not edited);
- ``fps`` and the frame count F;
- ``original``: the file's bytes as they were read, written to the backup on the first save.

Kinds, by the file's suffix:

- ``.bvh``: one figure, the file's motion; a key replaces the frame's pose; saved with
  :func:`animkit.io.save_bvh` (at the file's own precision).
- ``.gltf`` / ``.glb``: the first animation (:func:`animkit.io.load_gltf`) sampled at its
  frame rate; a key replaces the frame's pose; saved with :func:`animkit.io.save_gltf` as
  the skeleton, its bone mesh and the sampled motion (other content of the original file
  is not carried over; it stays in the backup).
- ``.yaml`` / ``.yml`` / ``.json``: a scene (:func:`animkit.io.load_scene`): every skeleton
  as its channels drive it (the scene's IK over time is not solved here) and every object.
  A key is written into the scene's channels: for each parameter that the edit changed, a
  key at the frame's time goes into its keyed channel (made when the parameter has none);
  a parameter that an expression, a constant or a BVH file's own motion drives cannot be
  keyed. The scene is rebuilt from its document after a key, and saved with
  :func:`animkit.io.save_scene` (YAML comments are not kept; the original stays in the
  backup).
- ``.urdf``: one figure at its rest pose clipped into the limits, one frame; a URDF stores
  no animation, so it cannot be saved.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from animkit._files import atomic_path
from animkit.errors import InputError
from animkit.skeleton import Motion, Skeleton
from animkit.typing import FloatArray

__all__ = ["KIND_BY_SUFFIX", "Document", "Figure", "SceneItem", "load_document"]


#: The kind of file (``bvh``, ``gltf``, ``scene``, ``urdf``) each suffix opens as.
KIND_BY_SUFFIX = {
    ".bvh": "bvh",
    ".glb": "gltf",
    ".gltf": "gltf",
    ".json": "scene",
    ".urdf": "urdf",
    ".yaml": "scene",
    ".yml": "scene",
}

_URDF_FPS = 24.0
_KEY_CHANGE = 1e-9  # a parameter that moved less than this (radians or length) is not keyed


@dataclass(eq=False)
class Figure:
    """One skeleton of a document and its poses.

    Attributes:
        name: shown in the viewer.
        skeleton: the articulated figure.
        params: (F, P) parameters at every frame (a writable copy).
        placement: (F, 4, 4) where the skeleton stands at every frame (a scene's skeleton:
            its transform, following its ``parent``), or None (the file's own frame).
    """

    name: str
    skeleton: Skeleton
    params: FloatArray
    placement: FloatArray | None = None


@dataclass(eq=False)
class SceneItem:
    """A shape of a scene, placed at every frame (drawn, never edited).

    Attributes:
        name: the object's name.
        vertices: (V, 3) in the object's frame; faces: (T, 3) vertex indices.
        color: (3,) RGB in [0, 1].
        object_to_world: (F, 4, 4) placement at every frame.
        visible: (F,) whether it shows at each frame.
        image: an image object's (``shape: image``) file, drawn as a texture of
            ``image_size`` (width, height) in the x-y plane of ``image_to_world``
            (F, 4, 4), facing +z; else None.
        alpha: the image's overall opacity.
    """

    name: str
    vertices: FloatArray
    faces: NDArray[np.int64]
    color: FloatArray
    object_to_world: FloatArray
    visible: NDArray[np.bool_]
    image: Path | None = None
    image_size: tuple[float, float] | None = None
    alpha: float = 1.0
    image_to_world: FloatArray | None = None


@dataclass(eq=False)
class Document:
    """An opened file: its figures and objects, frame rate and original bytes.

    Attributes:
        path: the file (absolute).
        kind: ``"bvh"``, ``"gltf"``, ``"scene"`` or ``"urdf"``.
        figures: the skeletons and their poses (a scene may have none).
        fps: frames per second (> 0).
        start_time: time of frame 0, seconds.
        up: the file's up axis, ``"+y"`` or ``"+z"`` (URDF).
        original: the file's bytes as read.
        save_refusal: None when the document can be saved, else why not.
        objects: the scene's shapes (empty for other kinds).
        frames: F, the number of frames.
    """

    path: Path
    kind: str
    figures: list[Figure]
    fps: float
    start_time: float = 0.0
    up: str = "+y"
    original: bytes = b""
    save_refusal: str | None = None
    objects: list[SceneItem] = field(default_factory=list)
    frames: int = 0
    _extras: dict[str, Any] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        if self.figures and not self.frames:
            self.frames = int(self.figures[0].params.shape[0])

    @property
    def num_frames(self) -> int:
        """F, the number of frames (the same for every figure)."""
        return self.frames

    @property
    def backup_path(self) -> Path:
        """Where the original is kept on the first save: ``FILE.bak`` beside the file."""
        return self.path.with_name(self.path.name + ".bak")

    # --- keys -------------------------------------------------------------------------------

    def key(self, frame: int, poses: Sequence[tuple[int, FloatArray]]) -> None:
        """Key poses at a frame: ``poses`` lists (figure index, (P,) pose).

        For a scene the keys go into its channels and every figure's ``params`` are
        sampled again from the rebuilt scene; otherwise the frame's parameters are replaced.

        Raises:
            InputError: a scene parameter that cannot be keyed (nothing changes then).
        """
        if not poses:
            return
        if self.kind == "scene":
            self._key_scene(frame, poses)
            return
        for index, pose in poses:
            self.figures[index].params[frame] = pose

    def _key_scene(self, frame: int, poses: Sequence[tuple[int, FloatArray]]) -> None:
        from animkit.io.scene import parse_scene

        scene = self._extras["scene"]
        data = scene.to_dict()
        first = scene.frame_range[0]
        absolute = first + frame
        t = absolute / scene.fps
        specs = data.setdefault("skeletons", [])
        for index, pose in poses:
            figure = self.figures[index]
            entry = scene.skeletons[figure.name]
            spec = next(s for s in specs if s.get("name") == figure.name)
            channels = spec.setdefault("channels", {})
            current = figure.params[frame]
            sk = figure.skeleton
            # a channel the file gives by an alias (a URDF joint's name) takes the key
            given = {sk.param_name(c): c for c in channels if sk.has_param(c)}
            for k in np.flatnonzero(np.abs(pose - current) > _KEY_CHANGE):
                pn = given.get(sk.param_names[int(k)], sk.param_names[int(k)])
                channel = channels.get(pn)
                where = f"skeletons[{specs.index(spec)}].channels.{pn}"
                if channel is None:
                    if entry.file_motion is not None and pn in entry.paths:
                        raise InputError(
                            f"{self.path.name}: {where}: {pn} is driven by the motion of "
                            f"{Path(str(entry.file)).name}; key it in that file or give it "
                            "a keyed channel in the scene"
                        )
                    channel = channels[pn] = {"keys": []}
                if "keys" not in channel:
                    raise InputError(
                        f"{self.path.name}: {where}: the channel is not keyed "
                        f"({', '.join(sorted(channel))}); only keyed channels take keys"
                    )
                value = float(pose[k])  # the figure's own frame and unit: the file's
                if channel.get("unit") == "degrees":
                    value = math.degrees(value)
                _insert_key(channel["keys"], t, absolute, scene.fps, value)
        text = json.dumps(data)
        rebuilt = parse_scene(text, format="json", name=str(self.path), base_dir=scene.base_dir)
        fresh = _scene_params(rebuilt)
        for index, pose in poses:
            got = fresh[index][frame]
            if np.abs(got - pose).max() > 1e-6:
                worst = int(np.abs(got - pose).argmax())
                raise InputError(
                    f"{self.path.name}: the scene does not play the key back (its modifiers "
                    f"change {self.figures[index].skeleton.param_names[worst]}); not keyed"
                )
        self._extras["scene"] = rebuilt
        for figure, params in zip(self.figures, fresh, strict=True):
            figure.params = params
        self.objects = _scene_objects(rebuilt)

    # --- saving -----------------------------------------------------------------------------

    def write(self, path: Path) -> None:
        """Write the document's current animation to ``path`` (atomically: a temporary
        file beside it, renamed when complete, with the old file's mode and owner; a
        symlink is followed and kept).

        Raises:
            InputError: the document cannot be saved (``save_refusal``) or its motion
                cannot be written in the file's format.
        """
        if self.save_refusal is not None:
            raise InputError(f"{self.path}: cannot save: {self.save_refusal}")
        if self.kind == "scene":
            from animkit.io import save_scene

            save_scene(self._extras["scene"], path)
            return
        figure = self.figures[0]
        motion = Motion(figure.skeleton, figure.params.copy(), 1.0 / self.fps, self.start_time)
        if self.kind == "bvh":
            from animkit.io import save_bvh

            # through atomic_path: the file keeps its mode and owner, a symlink its target
            with atomic_path(path) as tmp:
                save_bvh(tmp, motion, precision=int(self._extras.get("precision", 6)))
            return
        from animkit.io import save_gltf

        save_gltf(path, motion, animation=self._extras.get("animation"))


def _insert_key(keys: list[dict[str, Any]], t: float, frame: int, fps: float, value: float) -> None:
    """Put a key {time|frame, value} into a channel's sorted keys, replacing one at t."""
    by_frame = bool(keys) and "frame" in keys[0]
    for i, key in enumerate(keys):
        kt = float(key["frame"]) / fps if "frame" in key else float(key["time"])
        if abs(kt - t) <= 1e-9:
            key["value"] = value
            return
        if kt > t:
            keys.insert(
                i, {"frame": frame, "value": value} if by_frame else {"time": t, "value": value}
            )
            return
    keys.append({"frame": frame, "value": value} if by_frame else {"time": t, "value": value})


def _scene_params(scene: Any) -> list[FloatArray]:
    return [np.array(scene.motion(name).params, dtype=np.float64) for name in scene.skeletons]


def _placement(scene: Any, name: str) -> FloatArray:
    """(F, 4, 4) skeleton ``name``'s placement at every frame (its parent followed)."""
    return np.array(scene.skeleton_to_world(name, scene.times), dtype=np.float64)


def _scene_objects(scene: Any) -> list[SceneItem]:
    from animkit.render import shapes

    poses = scene.sample_frames()
    out = []
    n = scene.num_frames
    for name, obj in scene.objects.items():
        kwargs = dict(obj.dimensions)
        if obj.color is not None:
            kwargs["color"] = tuple(obj.color)
        if obj.shape == "image":  # a cel: its rectangle (x-y, facing +z); the viewer textures it
            w, h = obj.dimensions["size"]
            turn = np.diag([1.0, 1.0, 1.0, 1.0])
            turn[1:3, 1:3] = [[0.0, -1.0], [1.0, 0.0]]
            mesh = shapes.plane(size=(w, h), color=kwargs.get("color", "#c8c8c8")).transformed(turn)
        else:
            mesh = getattr(shapes, obj.shape)(**kwargs)
        if "visibility" in obj.paths:
            visible = np.asarray(poses[obj.paths["visibility"]]).reshape(n) > 0.5
        else:
            visible = np.full(n, bool(obj.visible))
        local = mesh.object_to_world
        image = obj.dimensions.get("image") if obj.shape == "image" else None
        world = np.asarray(scene.object_to_world(name, poses), dtype=np.float64)
        out.append(
            SceneItem(
                name,
                np.asarray(mesh.vertices, dtype=np.float64),
                np.asarray(mesh.faces, dtype=np.int64),
                np.asarray(mesh.color, dtype=np.float64),
                world @ local,
                visible,
                None if image is None else Path(image),
                None if image is None else tuple(obj.dimensions["size"]),
                float(obj.dimensions.get("alpha", 1.0)),
                None if image is None else world,
            )
        )
    return out


def _read_bytes(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{path}: expected a file, found a folder") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from None


def _bvh_precision(original: bytes) -> int:
    """Digits after the point in the first MOTION data line (at least 6, at most 17), so
    that a save keeps the file's precision."""
    lines = original.splitlines()
    for i, line in enumerate(lines):
        if line.strip().lower().startswith(b"frame time"):
            data = lines[i + 1].split() if i + 1 < len(lines) else []
            decimals = [len(t.partition(b".")[2]) for t in data]
            return min(max([6, *decimals]), 17)
    return 6


def load_document(path: str | os.PathLike[str]) -> Document:
    """Read a file for the viewer.

    Args:
        path: a ``.bvh``, ``.gltf``/``.glb``, scene (``.yaml``/``.yml``/``.json``) or
            ``.urdf`` file.

    Returns:
        The document; its ``original`` holds the bytes read.

    Raises:
        InputError: an unknown suffix, a missing file, a file with no frames;
            FileFormatError (a SceneError for scenes): a file that does not parse (its
            message names ``file:line``).
    """
    p = Path(os.fspath(path)).absolute()
    kind = KIND_BY_SUFFIX.get(p.suffix.lower())
    if kind is None:
        raise InputError(
            f"{p}: expected a file ending in {', '.join(sorted(KIND_BY_SUFFIX))}, "
            f"found {p.suffix!r}"
        )
    original = _read_bytes(p)
    if kind == "bvh":
        from animkit.io import load_bvh

        motion = load_bvh(p)
        if motion.num_frames == 0:
            raise InputError(f"{p}: the file has no frames to show")
        figure = Figure(p.stem, motion.skeleton, np.array(motion.params, dtype=np.float64))
        doc = Document(p, kind, [figure], motion.fps, motion.start_time, "+y", original)
        doc._extras["precision"] = _bvh_precision(original)
        return doc
    if kind == "gltf":
        from animkit.io import load_gltf

        animation = load_gltf(p)
        motion = animation.motion()
        figure = Figure(p.stem, motion.skeleton, np.array(motion.params, dtype=np.float64))
        doc = Document(p, kind, [figure], motion.fps, motion.start_time, "+y", original)
        doc._extras["animation"] = animation.name
        return doc
    if kind == "scene":
        from animkit.io import load_scene

        scene = load_scene(p)
        params = _scene_params(scene)
        # each figure keeps its own frame and unit, drawn where the scene places it (its
        # transform, its up axis turned to +Y, its parent) at every frame
        figures = [
            Figure(name, entry.skeleton, par, _placement(scene, name))
            for (name, entry), par in zip(scene.skeletons.items(), params, strict=True)
        ]
        doc = Document(
            p,
            kind,
            figures,
            float(scene.fps),
            scene.frame_range[0] / scene.fps,
            "+y",
            original,
            objects=_scene_objects(scene),
            frames=scene.num_frames,
        )
        doc._extras["scene"] = scene
        return doc
    from animkit.io.urdf import parse_urdf

    sk = parse_urdf(original, str(p))
    rest = sk.clamp_to_limits(sk.rest)
    return Document(
        p,
        kind,
        [Figure(p.stem, sk, rest[None, :].copy())],
        _URDF_FPS,
        0.0,
        "+z",
        original,
        "a URDF file stores a robot model, not an animation",
    )
