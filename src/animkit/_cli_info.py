"""``animkit info FILE``: what a scene, BVH, glTF or URDF file holds, as lines of text."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from animkit.errors import InputError

__all__ = ["describe"]

_SCENES = (".yaml", ".yml", ".json")


def describe(path_text: str) -> list[str]:
    """The lines ``animkit info`` prints for the file at ``path_text``."""
    from animkit import io

    path = Path(path_text)
    suffix = path.suffix.lower()
    if suffix in _SCENES:
        return _scene(io.load_scene(path), path)
    if suffix == ".bvh":
        motion = io.load_bvh(path)
        length = (motion.num_frames - 1) * motion.frame_time if motion.num_frames else 0.0
        head = [
            f"{path}: BVH motion",
            f"  frames: {motion.num_frames} at {motion.fps:g} fps ({length:g} s, frames "
            f"0..{motion.num_frames - 1})",
        ]
        return head + _skeleton(motion.skeleton)
    if suffix in (".glb", ".gltf"):
        anim = io.load_gltf(path)
        clip = anim.clip
        ends = [float(c.times[-1]) for c in _curves(clip)]
        head = [
            f"{path}: glTF animation {anim.name!r}",
            f"  length: {max(ends, default=0.0):g} s at {anim.fps:g} fps, "
            f"{len(clip.bindings)} channels",
        ]
        if not clip.bindings:  # a file without animation
            head = [f"{path}: glTF file without animation (static: one frame, nodes at rest)"]
        from animkit._cli_info_graph import gltf_lines  # cameras, node parents

        return head + _skeleton(anim.skeleton) + gltf_lines(anim)
    if suffix == ".urdf":
        return [f"{path}: URDF model", *_skeleton(io.load_urdf(path))]
    raise InputError(
        f"{path}: expected a scene (.yaml, .yml, .json), .bvh, .glb, .gltf or .urdf file, "
        f"found {suffix or 'no suffix'}"
    )


def _curves(clip: Any) -> list[Any]:
    return [ch for _, ch in clip.bindings.values() if hasattr(ch, "times")]


def _frame(sk: Any) -> str:
    unit = sk.unit or "the file's own unit"
    return f"  up axis: {sk.up_axis}, lengths in {unit}"


def _joint_kind(jt: Any) -> str:
    from animkit.skeleton import (
        Ball,
        BallExp,
        Fixed,
        Free,
        Mimic,
        Prismatic,
        Revolute,
        Universal,
    )

    if isinstance(jt, Mimic):
        return f"mimic of {', '.join(jt.master)}"
    table = (
        (Revolute, "revolute"),
        (Prismatic, "prismatic"),
        (Universal, "universal"),
        (Ball, "ball"),
        (BallExp, "ball (exponential map)"),
        (Free, "free"),
        (Fixed, "fixed"),
    )
    word = next((w for cls, w in table if isinstance(jt, cls)), "channels")
    axis = getattr(jt, "axis", None)
    if axis is not None:
        word += (
            f" {'about' if word == 'revolute' else 'along'} ({', '.join(f'{a:g}' for a in axis)})"
        )
    return word


def _limits(sk: Any, j: int) -> str:
    from animkit.skeleton import Prismatic
    from animkit.skeleton.frames import translation_params

    sl = sk.param_slice(j)
    if sl.stop <= sl.start:
        return ""
    lengths = translation_params(sk)
    if np.isinf(sk.lower[sl]).all() and np.isinf(sk.upper[sl]).all():
        return ""
    # a parameter the file names otherwise (a URDF joint) shows that name too
    own = {n: a for a, n in sk.param_aliases.items() if not a.startswith(f"{sk.names[j]}.")}
    label = {i: sk.param_names[i] for i in range(sl.start, sl.stop)}
    for i, name in label.items():
        if name in own:
            label[i] = f"{name} ({own[name]})"
    parts = []
    for i in range(sl.start, sl.stop):
        lo, hi = float(sk.lower[i]), float(sk.upper[i])
        if math.isinf(lo) and math.isinf(hi):
            if not isinstance(sk.joints[j], Prismatic) and not lengths[i]:
                parts.append(f"{label[i]}: unlimited (continuous)")
            else:
                parts.append(f"{label[i]}: unlimited")
            continue
        if lengths[i]:
            parts.append(f"{label[i]}: [{lo:g}, {hi:g}] {sk.unit or 'length units'}")
        else:
            parts.append(
                f"{label[i]}: [{lo:.4g}, {hi:.4g}] rad "
                f"([{math.degrees(lo):.1f}, {math.degrees(hi):.1f}] deg)"
            )
    return "; ".join(parts)


def _skeleton(sk: Any) -> list[str]:
    lines = [f"  joints: {sk.num_joints}, parameters: {sk.dof}", _frame(sk)]
    depths = [0] * sk.num_joints  # parents come first: one pass, whatever the depth
    for j, name in enumerate(sk.names):
        parent = int(sk.parents[j])
        depths[j] = depths[parent] + 1 if parent >= 0 else 0
        depth = min(depths[j], 32)
        kind = _joint_kind(sk.joints[j])
        limits = _limits(sk, j)
        sl = sk.param_slice(j)
        if kind.startswith("revolute") and np.isinf(sk.upper[sl]).all():
            kind = "continuous" + kind.removeprefix("revolute")
        params = sk.param_names[sk.param_slice(j)]
        detail = limits or (", ".join(params) if params else "")
        shown = "" if kind == "channels" else f" ({kind})"
        lines.append(f"  {'  ' * depth}{name}{shown}" + (f"  [{detail}]" if detail else ""))
    return lines


def _scene(scene: Any, path: Path) -> list[str]:
    from animkit.channels import Constant, Expression
    from animkit.curves import Curve

    first, last = scene.frame_range
    lines = [
        f"{path}: scene",
        f"  frames: {first}..{last} at {scene.fps:g} fps ({scene.num_frames} frames)",
    ]
    if scene.render.output is not None:
        lines.append(f"  render.output: {scene.render.output}")
    from animkit._cli_info_graph import scene_camera_lines

    lines += scene_camera_lines(scene.camera)
    for name, obj in scene.objects.items():
        lines.append(f"  object {name}: {obj.shape}")
    for name, entry in scene.skeletons.items():
        sk = entry.skeleton
        ik = (
            f", IK on {', '.join(c.joint for c in entry.ik)} ({entry.ik_method})"
            if entry.ik
            else ""
        )
        lines.append(
            f"  skeleton {name} ({entry.source}): {sk.num_joints} joints, {sk.dof} parameters, "
            f"{len(entry.paths)} driven{ik}; up axis {sk.up_axis}"
        )
    from animkit._cli_plot_physics import info_lines  # physics, spacetime

    lines += info_lines(scene)
    lines += _graph_and_layers(scene)
    lines.append(f"  keyed channels: {len(scene.curves)}")
    lines += [f"    {channel}" for channel in sorted(scene.curves)]
    procedural = []
    for cpath, channel in scene.channels.items():
        if cpath in scene.curves or isinstance(channel, Constant | Curve):
            continue
        if isinstance(channel, Expression):
            procedural.append(f"    {cpath} = {channel.source}")
        else:
            procedural.append(f"    {cpath}: {_procedural_kind(cpath, channel)}")
    lines.append(f"  procedural and modified channels: {len(procedural)}")
    return lines + procedural


def _graph_and_layers(scene: Any) -> list[str]:
    """Parents and constraints per owner, then the layers bottom first."""
    lines = []
    for entry in getattr(scene, "graph", ()):
        parts = [f"parent {entry.parent}"] if entry.parent else []
        parts += list(entry.constraints)
        lines.append(f"  graph {entry.owner}: {'; '.join(parts)}")
    for layer in getattr(scene, "layers", ()):
        weight = getattr(layer.weight, "value", None)
        w = f"weight {float(weight):g}" if weight is not None else "animated weight"
        state = "muted" if layer.mute else "solo" if layer.solo else "playing"
        if not layer.playing and not layer.mute:
            state = "silent (another layer is solo)"
        lines.append(
            f"  layer {layer.name} ({layer.scope}, {layer.mode}, {w}, {state}): "
            + ", ".join(layer.clip.paths)
        )
    return lines


def _procedural_kind(path: str, channel: Any) -> str:
    from animkit.channels import SquashStretch
    from animkit.io.scenefile.evaluate import EvaluatedChannel

    if isinstance(channel, EvaluatedChannel):
        return "evaluated: the layers blended, then parents and constraints (world values)"
    if isinstance(channel, SquashStretch):
        return (
            f"squash and stretch (strength {channel.strength:g}, reference speed "
            f"{channel.reference_speed:.3g}/s, ground {channel.ground:.3g}, contact "
            f"{channel.contact:.3g})"
        )
    source = getattr(channel, "source", None)
    if isinstance(source, str):
        return f"= {source}"
    return "procedural or modified (a principle of animation, an axis-angle or a built-in)"
