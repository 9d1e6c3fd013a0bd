"""Scene files: a whole animation described in YAML or JSON (one schema).

    scene = ak.io.load_scene("bounce.yaml")
    poses = scene.sample_frames()                  # every frame of frame_range
    poses["objects/ball/position"]                 # (F, 3)
    scene.object_to_world("ball", poses)           # (F, 4, 4)
    ak.io.save_scene(scene, "copy.json")           # validated, written atomically

A scene file says (names fixed by the design; see :func:`scene_json_schema` for all)::

    fps: 24
    frame_range: [0, 48]                  # first and last frame, inclusive
    camera: {position: [4, 2, 6], look_at: [0, 1, 0], fov: 40}      # fov in degrees
    objects:
      - name: ball
        shape: sphere                     # sphere | box | cylinder | capsule | plane | lamp
        size: 0.5
        channels:
          position: {interpolation: hermite, keys: [{time: 0, value: [0, 1, 0]}, ...]}
          position.y: {expression: "abs(sin(omega*t + theta0)) * exp(-k*t)", params: {omega: 6}}
        modifiers: [{squash_stretch: {strength: 0.6}}]
    skeletons:
      - {name: walker, bvh: walk.bvh, channels: {"LeftKnee.x": {keys: [...]}},
         ik: [{position: {joint: LeftHand, target: {keys: [...]}}}]}
    render: {size: [640, 480], onion_skin: {before: 2}, output: bounce.mp4}

Channels
    A channel is keys (``{keys: [...], interpolation: ..., extrapolation: ...}``), an
    expression of ``t`` (``{expression: "...", params: {...}}``; parameters may be
    channels themselves), a constant (``{value: ...}``), a built-in
    (``{bouncing_ball: {omega, theta0, k, height}}``, ``{clock: {hand: minute}}``), or,
    for rotations, ``{axis: [x, y, z], angle: <number or channel>}``. Keys give ``time``
    (seconds) or ``frame``; ``value``; optionally their own ``interpolation`` (of the
    segment that starts there), ``tangent`` or ``in_tangent``/``out_tangent`` (slopes
    per second, for hermite and bezier keys), and Blender's ``easing``, ``handle_left``/
    ``handle_right`` (with ``*_type``), ``back``, ``amplitude``, ``period``. A channel
    whose keys all share one kind is that library curve (:func:`animkit.curves.hermite`,
    ``cubic_spline``, ``catmull_rom`` ...); one that mixes kinds or uses Blender's key
    fields is an :func:`animkit.curves.fcurve`, hermite segments becoming Bézier segments
    with handles at a third of the segment (the same cubic). The default interpolation is
    ``bezier`` (Blender's auto-clamped keys), ``step`` for visibility and ``slerp`` for
    rotations. Hermite keys without tangents take Catmull-Rom slopes; a key with only one
    of ``in_tangent``/``out_tangent`` uses it on both sides.

Units
    Seconds; radians for angles (a scalar channel may say ``unit: degrees``); the camera's
    ``fov`` (and its channel) in degrees; lengths in the scene's unit; rotations as
    quaternions ``(w, x, y, z)``; colours ``(r, g, b)`` in [0, 1], ``"#rrggbb"`` or a name.

Files
    ``bvh:``, ``urdf:`` and ``render.output`` are relative to the scene file's folder (or
    absolute). A reference is resolved without ``~`` or variable expansion, symlinks
    followed, and must be a regular file of at most :data:`MAX_FILE_BYTES`; files outside
    the scene's folder are allowed unless ``allow_outside=False``.

Errors
    A bad scene raises one :class:`SceneError` listing every problem found, one per line,
    as ``file:line: field.path: what is wrong`` (e.g. ``ball.yaml:12:
    objects[2].channels.position.keys[3].time: must be greater than 1.5 ...``): wrong
    types, missing and unknown fields (with a did-you-mean), names outside the fixed lists
    (listing the known ones), keys out of order or too few for their interpolation,
    unknown channel, parameter and joint names, expressions outside the safe whitelist
    (with the column), missing or unreadable files, a bad frame range, and channels whose
    values are not finite over the frame range. Nothing is built or written then.

Safety
    YAML is read with safe-load semantics (plain data only: no Python or custom tags),
    files are refused above :data:`MAX_FILE_BYTES`, documents nested deeper than
    :data:`~animkit.io._scene_text.MAX_DEPTH` levels or larger than
    :data:`~animkit.io._scene_text.MAX_NODES` values (aliases expanded). Expressions go
    through :func:`animkit.channels.expression`'s whitelist, never ``eval``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.channels import Channel, Clip, Poses, frame_times
from animkit.errors import FileFormatError, InputError, UnknownNameError
from animkit.rotations import matrix_from_quat
from animkit.skeleton import Motion, Skeleton

if TYPE_CHECKING:
    from animkit.curves import Curve
    from animkit.ik import Constraint

__all__ = [
    "FORMATS",
    "MAX_FILE_BYTES",
    "CameraFrames",
    "CameraSettings",
    "GroundSettings",
    "IKConstraintSpec",
    "OnionSkinSettings",
    "Problem",
    "RenderSettings",
    "Scene",
    "SceneError",
    "SceneObject",
    "SceneSkeleton",
    "load_scene",
    "parse_scene",
    "save_scene",
    "scene_json_schema",
]

#: Largest scene file (and file it references) read, in bytes.
MAX_FILE_BYTES = 50 * 1024 * 1024
#: Most samples a frame of the renderer (width x height x supersample squared).
MAX_RENDER_SAMPLES = 64_000_000
#: Scene file formats by file suffix.
FORMATS = {".yaml": "yaml", ".yml": "yaml", ".json": "json"}

FloatArray = NDArray[np.float64]
RGB = tuple[float, float, float]


# ================================================================================ errors
@dataclass(frozen=True)
class Problem:
    """One thing wrong with a scene.

    Attributes:
        file: the scene file (as given), or a name for text and dicts.
        line: 1-based line in the file, or None when not known.
        path: the field path, e.g. ``objects[2].channels.position.keys[3].time``
            ("" for the whole file).
        message: what is wrong: what was expected and what was found.
    """

    file: str
    line: int | None
    path: str
    message: str

    def __str__(self) -> str:
        where = f"{self.file}:{self.line}" if self.line is not None else self.file
        return f"{where}: {self.path}: {self.message}" if self.path else f"{where}: {self.message}"


class SceneError(FileFormatError):
    """A scene that cannot be loaded or saved: every problem found, one per line.

    Attributes:
        problems: the :class:`Problem` s, in the order of their lines.
    """

    def __init__(self, problems: Sequence[Problem]) -> None:
        self.problems = tuple(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


# =========================================================================== plain data
@dataclass(frozen=True)
class CameraSettings:
    """The camera as the file gives it (animated values live in the clip).

    Attributes:
        position, look_at, up: (3,) world positions / direction, length unit.
        fov: vertical field of view, radians (the file gives degrees).
        projection: ``"perspective"`` or ``"orthographic"``.
        height: orthographic view height (length unit) or None.
        near: near clipping distance (length unit).
        animated: the properties driven by channels (``"position"``, ``"fov"``, ...).
    """

    position: FloatArray
    look_at: FloatArray
    up: FloatArray
    fov: float
    projection: str
    height: float | None
    near: float
    animated: tuple[str, ...] = ()


@dataclass(frozen=True)
class CameraFrames:
    """The camera at sampled times: what :class:`animkit.render.Camera` takes.

    ``Camera(position, target=look_at, up=up, fov=fov, projection=projection,
    height=height, near=near)``.

    Attributes:
        position, look_at: ``times.shape + (3,)``; up: (3,).
        fov: ``times.shape``, radians.
    """

    position: FloatArray
    look_at: FloatArray
    up: FloatArray
    fov: FloatArray
    projection: str
    height: float | None
    near: float


@dataclass(frozen=True)
class SceneObject:
    """A primitive shape of the scene.

    Attributes:
        name: unique among the objects.
        shape: ``"sphere"``, ``"box"``, ``"cylinder"``, ``"capsule"``, ``"plane"`` or
            ``"lamp"``.
        dimensions: keyword arguments of the shape's builder in :mod:`animkit.render`
            (``{"radius": 0.5}``, ``{"size": (1, 2, 1)}``, ``{"radius": r, "height": h}``,
            ``{"radius": r, "length": l}``, ``{"scale": s}``), length unit.
        color: (r, g, b) in [0, 1] (None: the renderer's default).
        position: (3,) rest position; rotation: (4,) unit quaternion (w, x, y, z);
            scale: (3,); visible, shadow: booleans -- the values when not animated.
        offset: (3,) the shape's centre in the object's own frame (it turns and scales
            about the object's origin).
        paths: property -> clip path (``"position"`` -> ``"objects/ball/position"``),
            for every property in the clip (``"stretch"`` when squash and stretch acts).
    """

    name: str
    shape: str
    dimensions: dict[str, Any]
    color: RGB | None
    position: FloatArray
    rotation: FloatArray
    scale: FloatArray
    visible: bool
    shadow: bool
    paths: dict[str, str]
    offset: FloatArray = field(default_factory=lambda: np.zeros(3))


@dataclass(frozen=True)
class IKConstraintSpec:
    """An IK constraint over time, as plain data (see :meth:`Scene.ik_constraints`).

    Attributes:
        kind: ``"position"``, ``"orientation"`` or ``"pose"``.
        joint: the constrained joint's name.
        point: (3,) point in the joint's frame (length unit).
        weight: > 0.
        position_path: clip path of the position target (3,), or None.
        orientation_path: clip path of the orientation target (4,) (w, x, y, z), or None.
    """

    kind: str
    joint: str
    point: FloatArray
    weight: float
    position_path: str | None
    orientation_path: str | None


@dataclass(frozen=True)
class SceneSkeleton:
    """A skeleton of the scene.

    Attributes:
        name: unique among the skeletons.
        skeleton: the :class:`~animkit.Skeleton`.
        source: ``"bvh"``, ``"urdf"`` or ``"joints"``.
        file: the resolved BVH or URDF file, or None.
        file_motion: the BVH file's own motion (its channels are bound to the clip when
            ``motion: true``), or None.
        ik: the IK constraints over time.
        ik_method: ``"differential"``, ``"penalty"`` or ``"sqp"``.
        paths: parameter name -> clip path, for the parameters the clip drives.
    """

    name: str
    skeleton: Skeleton
    source: str
    file: Path | None
    file_motion: Motion | None
    ik: tuple[IKConstraintSpec, ...]
    ik_method: str
    paths: dict[str, str]


@dataclass(frozen=True)
class GroundSettings:
    """The ground plane (see :class:`animkit.render.Ground`): offset along +y, kind,
    tile size (length unit), two colours or None (default), contact-shadow darkness."""

    height: float = 0.0
    kind: str = "checker"
    tile: float = 1.0
    colors: tuple[RGB, RGB] | None = None
    shadow: float = 0.55


@dataclass(frozen=True)
class OnionSkinSettings:
    """Ghosts of neighbouring frames (see :class:`animkit.render.OnionSkin`)."""

    before: int = 2
    after: int = 0
    step: int = 1
    opacity: float = 0.45
    tint_before: RGB | None = None
    tint_after: RGB | None = None


@dataclass(frozen=True)
class RenderSettings:
    """How to render the scene.

    Attributes:
        size: (width, height) in pixels.
        fps: the rate to render at, or None for the scene's fps.
        background: (top, horizon) colours of the sky gradient, or None (the default).
        ground: the ground, or None for none.
        onion_skin: ghosts of neighbouring frames, or None.
        output: where to write (resolved against the scene's folder), or None.
        supersample: antialiasing samples per pixel along each axis.
    """

    size: tuple[int, int] = (640, 480)
    fps: float | None = None
    background: tuple[RGB, RGB] | None = None
    ground: GroundSettings | None = field(default_factory=GroundSettings)
    onion_skin: OnionSkinSettings | None = None
    output: Path | None = None
    supersample: int = 2


# ================================================================================ scene
class Scene:
    """A loaded scene: settings, objects, skeletons and the clip that animates them.

    Attributes:
        path: the scene file, or None.
        fps: frames per second (> 0).
        frame_range: (first, last) frames, inclusive; frame f is at f / fps seconds.
        camera: :class:`CameraSettings`, or None when the file gives no camera.
        objects: name -> :class:`SceneObject`, in file order.
        skeletons: name -> :class:`SceneSkeleton`, in file order.
        render: :class:`RenderSettings`.
        clip: the :class:`~animkit.channels.Clip` binding every channel: object
            properties (``objects/<name>/position`` ...; constants where not animated),
            ``camera/position``, ``camera/look_at``, ``camera/fov`` (radians),
            ``skeletons/<name>/<parameter>`` and IK targets
            ``skeletons/<name>/ik/<joint>/position|orientation``.
        curves: clip path -> the :class:`~animkit.curves.Curve` built from the keys of
            that channel (before modifiers; angles in radians): what a graph editor draws.
        document: the validated document as plain data (what :func:`save_scene` writes).
        description: the file's description, or None.
    """

    def __init__(
        self,
        *,
        path: Path | None,
        base_dir: Path,
        fps: float,
        frame_range: tuple[int, int],
        camera: CameraSettings | None,
        objects: dict[str, SceneObject],
        skeletons: dict[str, SceneSkeleton],
        render: RenderSettings,
        clip: Clip,
        curves: dict[str, Curve],
        document: dict[str, Any],
        description: str | None,
    ) -> None:
        self.path = path
        self.base_dir = base_dir
        self.fps = fps
        self.frame_range = frame_range
        self.camera = camera
        self.objects = objects
        self.skeletons = skeletons
        self.render = render
        self.clip = clip
        self.curves = curves
        self.document = document
        self.description = description

    def __repr__(self) -> str:
        first, last = self.frame_range
        return (
            f"Scene({str(self.path) if self.path else '<text>'!r}, fps={self.fps:g}, "
            f"frames={first}..{last}, objects={list(self.objects)}, "
            f"skeletons={list(self.skeletons)})"
        )

    # --------------------------------------------------------------------- time
    @property
    def times(self) -> FloatArray:
        """Times (F,) in seconds of every frame of :attr:`frame_range`."""
        return frame_times(self.frame_range[0], self.frame_range[1], self.fps)

    @property
    def num_frames(self) -> int:
        """F, the number of frames in :attr:`frame_range`."""
        return self.frame_range[1] - self.frame_range[0] + 1

    def render_times(self) -> FloatArray:
        """Times (N,) in seconds to render: every frame, or at ``render.fps`` when set,
        over the same span (first / fps .. last / fps)."""
        rate = self.render.fps
        if rate is None or rate == self.fps:
            return self.times
        first, last = self.frame_range
        span = (last - first) / self.fps
        n = math.floor(span * rate + 1e-9) + 1
        return first / self.fps + np.arange(n, dtype=np.float64) / rate

    @property
    def channels(self) -> dict[str, Channel]:
        """Clip path -> the channel bound there (after modifiers)."""
        return {path: ch for path, (_, ch) in self.clip.bindings.items()}

    # ----------------------------------------------------------------- sampling
    def sample(self, t: ArrayLike) -> Poses:
        """Every bound property at times ``t`` (seconds, any shape) -> :class:`Poses`."""
        return self.clip.sample(t)

    def sample_frames(self, frames: ArrayLike | None = None) -> Poses:
        """Every bound property at frame numbers ``frames`` (any shape, may be fractional;
        default every frame of :attr:`frame_range`) -> :class:`Poses`."""
        if frames is None:
            return self.clip.sample(self.times)
        return self.clip.sample(np.asarray(frames, dtype=np.float64) / self.fps)

    def object_to_world(self, name: str, poses: Poses) -> FloatArray:
        """Placement of object ``name`` in ``poses``: ``times.shape + (4, 4)``.

        ``T @ M @ R @ S @ O``: the translation, the squash-and-stretch matrix (when a
        modifier drives it), the rotation, the scale and the shape's offset. Apply it to
        the shape built around its own origin (``animkit.render.sphere(**dimensions)``).
        """
        obj = self._object(name)
        pos = poses[obj.paths["position"]]
        rot = matrix_from_quat(poses[obj.paths["rotation"]])
        scale = poses[obj.paths["scale"]]
        linear = rot * scale[..., None, :]
        if "stretch" in obj.paths:
            linear = poses[obj.paths["stretch"]] @ linear
        out = np.zeros((*pos.shape[:-1], 4, 4))
        out[..., :3, :3] = linear
        out[..., :3, 3] = pos + linear @ obj.offset
        out[..., 3, 3] = 1.0
        return out

    def camera_frames(self, poses: Poses) -> CameraFrames:
        """The camera in ``poses`` (its position, look_at and fov may be animated)."""
        cam = self.camera
        if cam is None:
            raise InputError("camera: this scene gives no camera")
        return CameraFrames(
            poses["camera/position"],
            poses["camera/look_at"],
            cam.up,
            poses["camera/fov"],
            cam.projection,
            cam.height,
            cam.near,
        )

    # --------------------------------------------------------------- skeletons
    def _object(self, name: str) -> SceneObject:
        if name not in self.objects:
            raise UnknownNameError(f"object {name!r}: known: {', '.join(self.objects) or 'none'}")
        return self.objects[name]

    def _skeleton(self, name: str) -> SceneSkeleton:
        if name not in self.skeletons:
            raise UnknownNameError(
                f"skeleton {name!r}: known: {', '.join(self.skeletons) or 'none'}"
            )
        return self.skeletons[name]

    def skeleton_params(self, name: str, poses: Poses) -> FloatArray:
        """Pose vectors of skeleton ``name`` in ``poses``: ``times.shape + (P,)``
        (parameters no channel drives are at the skeleton's rest pose)."""
        sk = self._skeleton(name).skeleton
        return poses.skeleton_params(name, sk.param_names, sk.rest)

    def motion(self, name: str) -> Motion:
        """Skeleton ``name`` over every frame, driven by its channels (forward kinematics;
        IK is :meth:`solve_ik`): a :class:`~animkit.Motion` of :attr:`num_frames` frames."""
        entry = self._skeleton(name)
        params = self.skeleton_params(name, self.sample_frames())
        first = self.frame_range[0]
        return Motion(entry.skeleton, params, 1.0 / self.fps, start_time=first / self.fps)

    def ik_constraints(self, name: str, t: ArrayLike | None = None) -> list[Constraint]:
        """The IK constraints of skeleton ``name`` as :mod:`animkit.ik` objects.

        Their targets are the scene's channels (time-varying); with ``t`` (seconds, any
        shape) they are sampled there (:meth:`animkit.ik.Constraint.at`).
        """
        from animkit.ik import Orientation, Pose, Position
        from animkit.io._scene_build import PoseTarget

        entry = self._skeleton(name)
        out: list[Constraint] = []
        for spec in entry.ik:
            c: Constraint
            if spec.kind == "position":
                assert spec.position_path is not None
                target = self.clip[spec.position_path]
                c = Position(spec.joint, target, spec.point, weight=spec.weight)
            elif spec.kind == "orientation":
                assert spec.orientation_path is not None
                c = Orientation(spec.joint, self.clip[spec.orientation_path], weight=spec.weight)
            else:
                assert spec.position_path is not None and spec.orientation_path is not None
                target = PoseTarget(self.clip[spec.position_path], self.clip[spec.orientation_path])
                c = Pose(spec.joint, target, spec.point, weight=spec.weight)
            out.append(c if t is None else c.at(t))
        return out

    def solve_ik(self, name: str, **options: Any) -> Motion:
        """Skeleton ``name`` over every frame with its IK constraints solved.

        Each frame is solved from the previous one (:func:`animkit.ik.solve_motion`),
        the first from the channel-driven pose (:meth:`motion`), with the skeleton's
        ``ik_method``; ``options`` go to :func:`animkit.ik.solve_motion`.
        """
        from animkit.ik import solve_motion

        entry = self._skeleton(name)
        if not entry.ik:
            raise InputError(f"skeleton {name!r}: has no ik constraints to solve")
        if self.num_frames < 2:
            raise InputError("frame_range: solving IK over time needs 2 frames or more")
        start = self.motion(name)
        options.setdefault("method", entry.ik_method)
        result: Motion = solve_motion(
            entry.skeleton, self.ik_constraints(name), self.times, p0=start.params[0], **options
        )
        return result

    # ------------------------------------------------------------------- saving
    def to_dict(self, folder: str | os.PathLike[str] | None = None) -> dict[str, Any]:
        """The document as plain data; with ``folder``, the relative references to input
        files (``bvh``, ``urdf``) rewritten to be relative to it (``render.output`` stays
        relative to wherever the scene is saved)."""
        from animkit.io._scene_build import plain, rebase

        data = plain(self.document)
        if folder is not None:
            rebase(data, self.base_dir, Path(folder))
        return data


# ============================================================================ functions
def _format_of(path: Path, given: str | None) -> str:
    if given is not None:
        if given not in ("yaml", "json"):
            raise InputError(f"format: expected 'yaml' or 'json', found {given!r}")
        return given
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise InputError(
            f"{path}: expected a scene file ending in {', '.join(FORMATS)}, found {path.suffix!r}"
        )
    return fmt


def load_scene(
    path: str | os.PathLike[str], *, format: str | None = None, allow_outside: bool = True
) -> Scene:
    """Read, validate and build a scene file (YAML or JSON).

    Args:
        path: the ``.yaml``, ``.yml`` or ``.json`` file.
        format: ``"yaml"`` or ``"json"``, to override the suffix.
        allow_outside: whether files it references may lie outside its folder.

    Returns:
        The :class:`Scene`.

    Raises:
        SceneError: listing every problem (``file:line: field.path: message``), for a
            missing, unreadable, too large or invalid file.
    """
    p = Path(path)
    fmt = _format_of(p, format)
    name = str(path)
    try:
        info = p.stat()
    except OSError as exc:
        problem = Problem(name, None, "", f"cannot read the scene file: {exc.strerror}")
        raise SceneError([problem]) from None
    import stat

    if not stat.S_ISREG(info.st_mode):
        raise SceneError([Problem(name, None, "", "not a regular file")])
    if info.st_size > MAX_FILE_BYTES:
        raise SceneError(
            [
                Problem(
                    name,
                    None,
                    "",
                    f"too large: {info.st_size} bytes, at most {MAX_FILE_BYTES} bytes",
                )
            ]
        )
    try:
        raw = p.read_bytes()
    except OSError as exc:
        problem = Problem(name, None, "", f"cannot read the scene file: {exc.strerror}")
        raise SceneError([problem]) from None
    return _parse(raw, name, p.parent, fmt, allow_outside, p)


def parse_scene(
    text: str | bytes,
    *,
    format: str = "yaml",
    name: str = "<scene>",
    base_dir: str | os.PathLike[str] = ".",
    allow_outside: bool = True,
) -> Scene:
    """Validate and build a scene from its text (see :func:`load_scene`).

    Args:
        text: the YAML or JSON text.
        format: ``"yaml"`` or ``"json"``.
        name: the name used in error messages.
        base_dir: the folder that file references are relative to.
        allow_outside: whether referenced files may lie outside ``base_dir``.
    """
    if format not in ("yaml", "json"):
        raise InputError(f"format: expected 'yaml' or 'json', found {format!r}")
    raw = text.encode("utf-8") if isinstance(text, str) else text
    if len(raw) > MAX_FILE_BYTES:
        raise SceneError(
            [Problem(name, None, "", f"too large: {len(raw)} bytes, at most {MAX_FILE_BYTES}")]
        )
    return _parse(raw, name, Path(base_dir), format, allow_outside, None)


def _parse(
    raw: bytes, name: str, base_dir: Path, fmt: str, allow_outside: bool, path: Path | None
) -> Scene:
    from animkit.io import _scene_build, _scene_text

    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise SceneError([Problem(name, line, "", "not UTF-8 text")]) from None
    try:
        doc = _scene_text.read_yaml(text) if fmt == "yaml" else _scene_text.read_json(text)
    except _scene_text.TextError as exc:
        raise SceneError([_scene_build.text_problem(name, exc.problem)]) from None
    scene = _scene_build.build(
        doc.data, name, base_dir, path, doc.line_of, doc.problems, allow_outside
    )
    (w, h), s = scene.render.size, scene.render.supersample
    if w * h * s * s > MAX_RENDER_SAMPLES:
        message = (
            f"{w}x{h} pixels at supersample {s} is {w * h * s * s} samples a frame: at most "
            f"{MAX_RENDER_SAMPLES} (lower render.size or render.supersample)"
        )
        raise SceneError([Problem(name, doc.line_of(("render", "size")), "render.size", message)])
    return scene


def save_scene(
    scene: Scene | Mapping[str, Any],
    path: str | os.PathLike[str],
    *,
    format: str | None = None,
) -> Path:
    """Validate a scene and write it to ``path`` (YAML or JSON by suffix), atomically.

    Args:
        scene: a :class:`Scene` (its :attr:`Scene.document`, references to BVH and URDF
            files rewritten relative to the new folder) or a scene document as a mapping (file
            references relative to ``path``'s folder; numpy values are converted).
        path: the ``.yaml``, ``.yml`` or ``.json`` file to write.
        format: ``"yaml"`` or ``"json"``, to override the suffix.

    Returns:
        The path written.

    Raises:
        SceneError: the document is not a valid scene (every problem listed); nothing is
            written.
    """
    import json

    import yaml

    from animkit._files import atomic_path
    from animkit.io import _scene_build

    target = Path(path)
    fmt = _format_of(target, format)
    folder = target.parent if str(target.parent) else Path(".")
    if isinstance(scene, Scene):
        data = scene.to_dict(folder)
    elif isinstance(scene, Mapping):
        data = _scene_build.plain(dict(scene))
    else:
        raise InputError(
            f"scene: expected a Scene or a mapping (a scene document), found {type(scene).__name__}"
        )
    _scene_build.build(data, str(path), folder, target, None, [], True)
    if fmt == "json":
        text = json.dumps(data, indent=2, ensure_ascii=False) + "\n"
    else:
        text = yaml.safe_dump(
            data, sort_keys=False, allow_unicode=True, default_flow_style=None, width=100
        )
    with atomic_path(target) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return target


def scene_json_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of scene files, for editors (``animkit schema``).

    It checks structure (types, required and unknown fields, ranges, names from fixed
    lists); :func:`load_scene` checks more (key order, joint and channel names, files).
    """
    from animkit.io._scene_schema import SceneSpec

    schema = SceneSpec.model_json_schema(by_alias=True)
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", **schema}
