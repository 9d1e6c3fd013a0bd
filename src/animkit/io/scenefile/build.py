"""Building a :class:`~animkit.io.scene.Scene` from scene data, one section at a time.

:func:`build` validates the data with the schema (:mod:`animkit.io._scene_schema`),
checks what a schema cannot (key order and counts, value sizes, names of channels,
parameters and joints, expressions, files, the frame range), turns every part into
library objects (curves, channels, modifiers, skeletons, a clip) and samples every
channel over the frame range once, so that a scene that loads also plays. Every problem
found is collected; if there is any, one :class:`SceneError` lists them all and nothing
is returned.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
from pydantic import ValidationError

import animkit.io.scenefile.paths  # noqa: F401  (registers the clip paths)
from animkit.channels import Clip, Constant, frame_times
from animkit.errors import InputError
from animkit.io._scene_text import TextProblem
from animkit.io.scenefile import schema as S
from animkit.io.scenefile.camera import CameraSection
from animkit.io.scenefile.channels import ChannelSection
from animkit.io.scenefile.context import CAMERA_SLOTS, OBJECT_SLOTS, Context, Section
from animkit.io.scenefile.document import plain
from animkit.io.scenefile.graph import GraphSection, rebind_ik_targets
from animkit.io.scenefile.layers import LayerSection
from animkit.io.scenefile.messages import (
    DataPath,
    clean_loc,
    error_message,
    format_path,
    found,
)
from animkit.io.scenefile.model import Scene
from animkit.io.scenefile.modifiers import ModifierSection
from animkit.io.scenefile.objects import ObjectSection
from animkit.io.scenefile.physics import PhysicsSection
from animkit.io.scenefile.settings import SceneError, SceneProblem, SceneWarning
from animkit.io.scenefile.skeletons import SkeletonSection
from animkit.io.scenefile.spacetime import SpacetimeSection

__all__ = ["MAX_FRAMES", "MAX_PROBLEMS", "build"]

#: Most frames in a frame range.
MAX_FRAMES = 1_000_000
#: Problems after which the objects and skeletons are no longer built (as a compiler stops
#: after its first errors): a file of N broken copies costs the first ones, not N builds.
MAX_PROBLEMS = 100


class _Sections(Section):
    """The section builders of one build, sharing its context."""

    def __init__(self, ctx: Context) -> None:
        super().__init__(ctx)
        self.channels = ChannelSection(ctx)
        modifiers = ModifierSection(ctx)
        self.camera = CameraSection(ctx, self.channels)
        self.objects = ObjectSection(ctx, self.channels, modifiers)
        self.skeletons = SkeletonSection(ctx, self.channels, modifiers)
        self.objects.file_ref = self.skeletons.file_ref
        self.graph = GraphSection(ctx, self.channels)
        self.layers = LayerSection(ctx, self.channels)


#: Fields that a part can do without, at their defaults, so that the rest of it is still
#: checked when one of them is wrong (dropping any other field could cause false errors).
_SPARE = {
    "camera": ("fov", "up", "near", "projection", "height", "look_at", "parent", "constraints"),
    "objects": (
        "color",
        "size",
        "transform",
        "visible",
        "shadow",
        "parent",
        "constraints",
        "alpha",
    ),
    "skeletons": (
        "ik_method",
        "up_axis",
        "transform",
        "position_channels",
        "motion",
        "parent",
        "layers",
    ),
}


def _validate_part(model: Any, item: object, part: str) -> Any | None:
    """``item`` validated as ``model``; when it fails only in fields of :data:`_SPARE`,
    validated without them (they were reported); else None."""
    try:
        return model.model_validate(item)
    except ValidationError as exc:
        if not isinstance(item, dict):
            return None
        bad = {err["loc"][0] for err in exc.errors() if err["loc"]}
        if not bad or not bad <= set(_SPARE[part]):
            return None
    try:
        return model.model_validate({k: v for k, v in item.items() if k not in bad})
    except ValidationError:
        return None


def _salvage(b: _Sections, data: dict[str, Any]) -> tuple[Any, ...]:
    """The parts of a document that validate on their own (the rest was reported)."""

    def field(key: str, default: Any) -> tuple[Any, bool]:
        if key not in data:
            return default, True
        try:
            return getattr(S.SceneSpec.model_validate({key: data[key]}), key), True
        except ValidationError:
            return default, False

    fps, _ = field("fps", 24.0)
    frame_range, fr_ok = field("frame_range", None)
    camera = None
    if isinstance(data.get("camera"), dict):
        camera = _validate_part(S.CameraSpec, data["camera"], "camera")
        if camera is None:
            b.channels.salvage(data["camera"], ("camera",), CAMERA_SLOTS, "camera property")

    def entries(key: str, model: Any) -> list[tuple[int, Any]]:
        """(index, entry) of the list ``key``'s entries that validate as ``model``; the
        others leave the key times unknown (their channels salvaged for objects)."""
        out: list[tuple[int, Any]] = []
        for i, item in enumerate(data[key] if isinstance(data.get(key), list) else []):
            entry = _validate_part(model, item, key)
            if entry is not None:
                out.append((i, entry))
                continue
            b.ctx.times_unknown = True
            if key == "objects":
                b.channels.salvage(item, (key, i), OBJECT_SLOTS, "object property")
        return out

    objects: list[tuple[int, S.ObjectSpec]] = entries("objects", S.ObjectSpec)
    skeletons: list[tuple[int, S.SkeletonSpec]] = entries("skeletons", S.SkeletonSpec)
    render, _ = field("render", S.RenderSpec.model_validate({}))
    description, _ = field("description", None)
    layers: list[tuple[int, S.LayerSpec]] = []
    if isinstance(data.get("layers"), list):
        for i, item in enumerate(data["layers"]):
            try:
                layers.append((i, S.LayerSpec.model_validate(item)))
            except ValidationError:
                b.ctx.times_unknown = True
    return fps, frame_range, not fr_ok, camera, objects, skeletons, render, description, layers


def build(
    data: Any,
    name: str,
    base_dir: Path,
    path: Path | None,
    line_of: Callable[[DataPath], int | None] | None,
    text_problems: Sequence[TextProblem],
    allow_outside: bool,
) -> Scene:
    """Validate scene data and build the :class:`Scene`, or raise one :class:`SceneError`."""
    b = _Sections(Context(name, base_dir, allow_outside))
    for tp in text_problems:
        b.add(tp.path, tp.message, tp.line)
    if not isinstance(data, dict):
        b.add(
            (),
            "expected a mapping of scene fields (fps, frame_range, objects, ...), found "
            f"{found(data)}",
            1,
        )
        _raise(b, name, line_of)
    # the validator's parse of the mutable document must not be altered later
    try:
        spec = S.SceneSpec.model_validate(data)
        spec_physics, spec_spacetime = spec.physics, spec.spacetime
        parts: tuple[Any, ...] = (
            spec.fps,
            spec.frame_range,
            False,
            spec.camera,
            list(enumerate(spec.objects)),
            list(enumerate(spec.skeletons)),
            spec.render,
            spec.description,
            list(enumerate(spec.layers)),
        )
    except ValidationError as exc:
        for err in exc.errors():
            b.add(clean_loc(err["loc"]), error_message(err))
        parts = _salvage(b, data)
        spec_physics = spec_spacetime = None
    (
        fps,
        frame_range,
        fr_failed,
        camera_spec,
        object_specs,
        skeleton_specs,
        render_spec,
        description,
        layer_specs,
    ) = parts
    b.ctx.fps = float(fps)
    if frame_range is not None and frame_range[0] <= frame_range[1]:
        b.ctx.frame_range = (int(frame_range[0]), int(frame_range[1]))
    camera = b.camera.camera(camera_spec) if camera_spec is not None else None
    seen: dict[str, int] = {}
    objects = {}
    for i, o in object_specs:
        if len(b.ctx.problems) >= MAX_PROBLEMS:
            _raise(b, name, line_of)
        so = b.objects.scene_object(i, o, seen)
        if so is not None:
            objects[so.name] = so
            b.graph.collect(f"objects/{so.name}", o, ("objects", i))
    if camera_spec is not None:
        b.graph.collect("camera", camera_spec, ("camera",))
    seen = {}
    skeletons = {}
    for i, s in skeleton_specs:
        if len(b.ctx.problems) >= MAX_PROBLEMS:
            _raise(b, name, line_of)
        ss = b.skeletons.skeleton(i, s, seen)
        if ss is not None:
            skeletons[ss.name] = ss
            if s.parent is not None:
                b.graph.collect(f"skeletons/{ss.name}", s, ("skeletons", i))
    layers = b.layers.layers(layer_specs, skeleton_specs, objects, skeletons, camera is not None)
    for sk_name, param in b.layers.unbound:  # driven by a layer only: the rest pose below
        entry = skeletons[sk_name]
        rest = entry.skeleton.rest[list(entry.skeleton.param_names).index(param)]
        cp = f"skeletons/{sk_name}/{param}"
        b.bind(cp, Constant(np.array(float(rest))), ("skeletons",))
        skeletons[sk_name] = dataclasses.replace(entry, paths={**entry.paths, param: cp})
    render = b.camera.render(render_spec)
    if spec_spacetime is not None:  # the solved motion's span (spacetime.py)
        b.note_time(spec_spacetime.duration)
    first = last = 0
    if frame_range is None:
        if not fr_failed:
            if b.ctx.last_time is not None:
                implied = b.ctx.last_time * b.ctx.fps  # the last key, or a file's motion
                if not implied + 1 <= MAX_FRAMES:
                    b.add(
                        ("frame_range",),
                        f"the scene's keys and motions reach {b.ctx.last_time:g} s, "
                        f"{implied + 1:.0f} frames at {b.ctx.fps:g} fps: at most {MAX_FRAMES} "
                        "(give frame_range to render part of it)",
                    )
                else:
                    last = max(0, math.ceil(implied - 1e-6))
            elif not b.ctx.times_unknown:
                b.add(
                    ("frame_range",),
                    "missing: give [first, last] frames (nothing in the scene has keys or a "
                    "file's motion to take the range from)",
                )
    else:
        first, last = frame_range
        if first > last:
            b.add(
                ("frame_range",),
                f"the first frame {first} is after the last frame {last}: expected "
                "[first, last] with first <= last",
            )
        elif last - first + 1 > MAX_FRAMES:
            b.add(("frame_range",), f"{last - first + 1} frames: at most {MAX_FRAMES}")
    made = b.graph.evaluation(layers, objects, skeletons, camera.up if camera is not None else None)
    if b.ctx.problems:
        _raise(b, name, line_of)
    physics = PhysicsSection(b.ctx)  # physics.py: bodies, secondary motion, simulation
    physics.apply(spec_physics, skeleton_specs, skeletons, objects, first, last)
    spacetime = SpacetimeSection(b.ctx).build(spec_spacetime, skeletons)  # spacetime.py
    if b.ctx.problems:
        _raise(b, name, line_of)
    try:
        clip = Clip(b.ctx.bindings)
    except InputError as exc:
        b.add((), str(exc))
        _raise(b, name, line_of)
    assert made is not None
    evaluation, graph = made
    if b.layers.rotations:  # layers.py: 3-DOF joints blend as rotations
        evaluation.joint_blend = b.layers.rotations
        evaluation.joint_paths = b.layers.rotations.paths
    evaluation.attach(clip)
    times = frame_times(first, last, b.ctx.fps)
    if evaluation.active:
        clip = rebind_ik_targets(evaluation.clip(), evaluation, b.skeletons.ik_targets)
        try:
            evaluation.evaluate(times)
        except InputError as exc:
            b.add(("layers",) if evaluation.graph is None else (), str(exc))
            _raise(b, name, line_of)
    b.camera.sample_check(times, first)
    if b.ctx.problems:
        _raise(b, name, line_of)
    for p, message in b.ctx.warnings:
        line = line_of(p) if line_of is not None else None
        warnings.warn(
            SceneWarning(str(SceneProblem(name, line, format_path(p), message))), stacklevel=4
        )
    return Scene(
        path=path,
        base_dir=base_dir,
        fps=b.ctx.fps,
        frame_range=(first, last),
        camera=camera,
        objects=objects,
        skeletons=skeletons,
        render=render,
        clip=clip,
        layers=tuple(layers),
        graph=graph,
        evaluation=evaluation,
        curves=b.ctx.curves,
        document=plain(data),
        description=description,
        spacetime=spacetime,
    )


def _raise(b: _Sections, name: str, line_of: Callable[[DataPath], int | None] | None) -> NoReturn:
    seen: set[tuple[DataPath, str]] = set()
    problems: list[tuple[int, int, SceneProblem]] = []
    for order, (p, message, line) in enumerate(b.ctx.problems):
        if (p, message) in seen:
            continue
        seen.add((p, message))
        if line is None and line_of is not None:
            line = line_of(p)
        problems.append(
            (
                line if line is not None else 0,
                order,
                SceneProblem(name, line, format_path(p), message),
            )
        )
    problems.sort(key=lambda x: (x[0], x[1]))
    found = [p for _, _, p in problems]
    if len(b.ctx.problems) >= MAX_PROBLEMS:
        found.append(
            SceneProblem(
                name,
                None,
                "",
                f"stopped after {len(b.ctx.problems)} problems: the rest of the file is "
                "checked once these are mended",
            )
        )
    raise SceneError(found)
