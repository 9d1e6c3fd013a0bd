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
      - {name: walker, bvh: walk.bvh, channels: {"LeftKnee.rx": {keys: [...]}},
         ik: [{position: {joint: LeftHand, target: {keys: [...]}}}]}
      - {name: robot, urdf: arm.urdf, ik: [{position: {joint: tool, target: objects/ball}}],
         transform: {position: [1, 0, 0], rotation: {euler: [0, 90, 0], degrees: true}}}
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
    ``handle_right`` (with ``*_type``), ``back`` (the overshoot, no unit),
    ``amplitude`` (value units), ``period`` (seconds; or ``period_frames``; default
    Blender's 4.1 frames at the scene's fps). A channel
    whose keys all share one kind is that library curve (:func:`animkit.curves.hermite`,
    ``cubic_spline``, ``catmull_rom`` ...); one that mixes kinds or uses Blender's key
    fields is an :func:`animkit.curves.fcurve`, hermite segments becoming Bézier segments
    with handles at a third of the segment (the same cubic). The default interpolation is
    ``bezier`` (Blender's auto-clamped keys), ``step`` for visibility and ``slerp`` for
    rotations. Hermite keys without tangents take Catmull-Rom slopes; a key with only one
    of ``in_tangent``/``out_tangent`` uses it on both sides.

Units and frames
    Seconds; radians for angles (a scalar channel may say ``unit: degrees``, an inline
    joint ``degrees: true`` for its limits and rest); the camera's ``fov`` (and its
    channel) in degrees, 1 to 179; lengths in the scene's unit; colours ``(r, g, b)`` in
    [0, 1], ``"#rrggbb"`` or a name. A static rotation (``transform.rotation``) is a
    quaternion ``[w, x, y, z]``, ``{quaternion: [...]}``, ``{euler: [a, b, c], order: XYZ,
    degrees: true, extrinsic: false}`` or ``{axis: [x, y, z], angle: a, degrees: true}``.
    The scene is Y-up. A skeleton keeps its file's frame (``sk.up_axis``: URDF ``z``,
    BVH ``y``; ``up_axis:`` overrides it) and stands in the scene at ``transform``
    (position, rotation, uniform scale) after its up axis is turned to +Y
    (:attr:`SceneSkeleton.to_world`, :meth:`Scene.joint_to_world`). IK targets are given
    in the scene's frame (a value, a channel, or ``objects/<name>``: that object's
    position or rotation) and solved in the skeleton's own.

Parameter names
    A skeleton's parameters are ``<joint>.<suffix>`` wherever animkit names them (inline
    joints, BVH, glTF): ``tx ty tz`` for translations, ``x y z`` for rotations about those
    axes (BVH and glTF channels, ball joints), ``angle`` and ``offset`` for one-axis
    revolute and prismatic joints; a URDF's are its moving joints' own names, as ROS tools
    name them. ``animkit info FILE`` lists them.

Defaults from the motion
    ``squash_stretch`` with only ``strength`` takes its ``reference_speed`` (the motion's
    top speed), ``ground`` (its lowest height) and ``contact`` (the height it covers in
    about one frame at its fastest vertical speed) from the motion over the frame range,
    so the frame nearest each contact squashes.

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
    values are not finite over the frame range. Nothing is built or written then. Parts
    with a mistake are still checked for the rest (a wrong ``ik_method`` does not hide a
    skeleton's joints), and a part that could not be read causes no further error (no
    "missing frame_range" for keys that were unreadable). What loads but is likely not
    meant (a vector channel and one of its components both bound) is a
    :class:`SceneWarning` naming the place.

Safety
    YAML is read with safe-load semantics (plain data only: no Python or custom tags),
    files are refused above :data:`MAX_FILE_BYTES`, documents nested deeper than
    :data:`~animkit.io._scene_text.MAX_DEPTH` levels or larger than
    :data:`~animkit.io._scene_text.MAX_NODES` values (aliases expanded). Expressions go
    through :func:`animkit.channels.expression`'s whitelist, never ``eval``.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from animkit.errors import InputError
from animkit.io.scenefile import settings as _settings
from animkit.io.scenefile.model import Scene
from animkit.io.scenefile.settings import *  # noqa: F403  (the scene's data classes)
from animkit.io.scenefile.settings import MAX_FILE_BYTES, SceneError, SceneProblem

__all__ = ["FORMATS", "Scene", "load_scene", "parse_scene", "save_scene", "scene_json_schema"]
__all__ += _settings.__all__

#: Most samples a frame of the renderer (width x height x supersample squared).
MAX_RENDER_SAMPLES = 64_000_000
#: Scene file formats by file suffix.
FORMATS = {".yaml": "yaml", ".yml": "yaml", ".json": "json"}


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
        problem = SceneProblem(name, None, "", f"cannot read the scene file: {exc.strerror}")
        raise SceneError([problem]) from None
    if not stat.S_ISREG(info.st_mode):
        raise SceneError([SceneProblem(name, None, "", "not a regular file")])
    if info.st_size > MAX_FILE_BYTES:
        raise SceneError(
            [
                SceneProblem(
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
        problem = SceneProblem(name, None, "", f"cannot read the scene file: {exc.strerror}")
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
            [SceneProblem(name, None, "", f"too large: {len(raw)} bytes, at most {MAX_FILE_BYTES}")]
        )
    return _parse(raw, name, Path(base_dir), format, allow_outside, None)


def _parse(
    raw: bytes, name: str, base_dir: Path, fmt: str, allow_outside: bool, path: Path | None
) -> Scene:
    from animkit.io import _scene_text
    from animkit.io.scenefile.build import build
    from animkit.io.scenefile.messages import text_problem

    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise SceneError([SceneProblem(name, line, "", "not UTF-8 text")]) from None
    try:
        doc = _scene_text.read_yaml(text) if fmt == "yaml" else _scene_text.read_json(text)
    except _scene_text.TextError as exc:
        raise SceneError([text_problem(name, exc.problem)]) from None
    scene = build(doc.data, name, base_dir, path, doc.line_of, doc.problems, allow_outside)
    (w, h), s = scene.render.size, scene.render.supersample
    if w * h * s * s > MAX_RENDER_SAMPLES:
        message = (
            f"{w}x{h} pixels at supersample {s} is {w * h * s * s} samples a frame: at most "
            f"{MAX_RENDER_SAMPLES} (lower render.size or render.supersample)"
        )
        raise SceneError(
            [SceneProblem(name, doc.line_of(("render", "size")), "render.size", message)]
        )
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
    from animkit.io.scenefile.build import build
    from animkit.io.scenefile.document import plain

    target = Path(path)
    fmt = _format_of(target, format)
    folder = target.parent if str(target.parent) else Path(".")
    if isinstance(scene, Scene):
        data = scene.to_dict(folder)
    elif isinstance(scene, Mapping):
        data = plain(dict(scene))
    else:
        raise InputError(
            f"scene: expected a Scene or a mapping (a scene document), found {type(scene).__name__}"
        )
    build(data, str(path), folder, target, None, [], True)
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
    from animkit.io.scenefile.schema import SceneSpec

    schema = SceneSpec.model_json_schema(by_alias=True)
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", **schema}
