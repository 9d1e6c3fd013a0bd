"""What ``animkit plot`` draws: every animated channel as it plays, in labelled lines.

A scene's channels are drawn after their modifiers (anticipation, follow-through, holds,
squash and stretch), over the scene's frame range, sampled densely enough to show what a
procedural channel does between frames (its contacts); the keys of keyed channels are
marked on the curve that holds them, with tangent handles only where the curve has
tangents (Hermite, Bézier, splines; not Lagrange, linear, step or quaternion keys).
Rotations are drawn as Euler angles in degrees (XYZ, intrinsic), labelled so, or as
quaternion components on request; angles of skeleton parameters in degrees too.

:func:`scene_panels` and :func:`motion_panels` say what is drawn (tests read them);
:func:`save_panels` draws them.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from animkit._files import atomic_path
from animkit.errors import InputError
from animkit.typing import FloatArray

__all__ = [
    "EULER_ORDER",
    "Line",
    "Panel",
    "draw_panel",
    "motion_panels",
    "save_panels",
    "scene_panels",
]

#: The Euler order rotations are drawn in (intrinsic).
EULER_ORDER = "XYZ"
#: Samples per frame for lines (at least ``MIN_SAMPLES`` over the range).
SAMPLES_PER_FRAME = 16
MIN_SAMPLES = 1200
#: Most lines in one panel, and most panels of a motion.
MAX_LINES = 12
MAX_PANELS = 16
_PALETTE = ("#5fb3f9", "#ff6f6f", "#9be07a", "#f0d060", "#c58af9", "#60d0d0")


@dataclass
class Line:
    """One labelled line: ``values`` (N,) at ``times`` (N,) seconds; ``keys`` (K, 2)
    (time, value) marks, and ``handles`` (K, 2, 2) left/right handle points or None."""

    label: str
    times: FloatArray
    values: FloatArray
    keys: FloatArray | None = None
    handles: FloatArray | None = None
    style: str = "-"


@dataclass
class Panel:
    """One panel: a title, the value axis label, the time range (seconds), its lines."""

    title: str
    ylabel: str
    time_range: tuple[float, float]
    lines: list[Line] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def _dense(t0: float, t1: float, fps: float, frames: FloatArray) -> FloatArray:
    n = max(MIN_SAMPLES, math.ceil((t1 - t0) * fps * SAMPLES_PER_FRAME) + 1)
    return np.union1d(np.linspace(t0, t1, n), frames)


def _near_extrema(t: FloatArray, values: FloatArray) -> FloatArray:
    """Times near the sampled local extrema of ``values`` (N, C) at ``t`` (N,), where a
    contact or a turn falls between samples: two more levels of samples around each."""
    flat = values.reshape(values.shape[0], -1)
    mid = flat[1:-1]
    turn = ((mid < flat[:-2]) & (mid < flat[2:])) | ((mid > flat[:-2]) & (mid > flat[2:]))
    at = np.flatnonzero(turn.any(axis=1)) + 1
    if at.size == 0 or at.size > 2000:
        return np.zeros(0)
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    offsets = np.concatenate([np.linspace(-dt, dt, 17), np.linspace(-dt / 8, dt / 8, 17)])
    return (t[at][:, None] + offsets).ravel()


def _components(kind: str, value: FloatArray, quaternions: bool) -> tuple[FloatArray, list[str]]:
    """(N, C) values to draw and their suffixes for a property of ``kind``."""
    from animkit.rotations import euler_from_quat

    if kind == "rotation" and value.shape[-1:] == (4,):
        if quaternions:
            return value, [" w", " x", " y", " z"]
        angles = np.degrees(euler_from_quat(value, EULER_ORDER))
        return angles, [f" {a} (deg, {EULER_ORDER} Euler)" for a in EULER_ORDER]
    flat = value.reshape(value.shape[0], -1)
    if flat.shape[1] == 1:
        return flat, [""]
    letters = "rgb" if flat.shape[1] == 3 and kind == "color" else "xyzw"
    return flat, [f".{letters[i]}" if i < len(letters) else f"[{i}]" for i in range(flat.shape[1])]


def _key_marks(curve: Any, component: int, to_plot: Any) -> tuple[FloatArray, FloatArray | None]:
    """(K, 2) key marks of ``curve`` and (K, 2, 2) handles, or None when it has none."""
    from animkit.curves import FCurve, PiecewiseCubic
    from animkit.render.plots import handles

    t = np.asarray(curve.times, dtype=np.float64)
    values = to_plot(np.asarray(curve.values, dtype=np.float64).reshape(t.shape[0], -1))
    keys = np.stack([t, values[:, component]], axis=-1)
    if isinstance(curve, FCurve | PiecewiseCubic) and t.shape[0] <= 60:
        left, right = handles(curve, component)
        scale = to_plot(np.ones((1, 1)))[0, 0]  # degrees or 1
        left, right = left * [1.0, scale], right * [1.0, scale]
        return keys, np.stack([left, right], axis=1)
    return keys, None


def scene_panels(scene: Any, *, quaternions: bool = False) -> list[Panel]:
    """The panels of a scene's graph: one per animated property (object, camera, IK
    target) and one per skeleton, over its frame range, as rendered."""
    from animkit.channels import Constant, SquashStretch
    from animkit.skeleton.frames import translation_params

    frames = np.asarray(scene.times, dtype=np.float64)
    t0, t1 = float(frames[0]), float(frames[-1])
    if t1 <= t0:
        t1 = t0 + 1.0 / scene.fps
    t = _dense(t0, t1, scene.fps, frames)
    poses = scene.sample(t)
    extra = [
        _near_extrema(t, np.asarray(poses[prop], dtype=np.float64))
        for prop, target in scene.clip.targets.items()
        if target.kind in ("vector", "scale")
    ]
    if extra:
        more = np.concatenate(extra)
        t = np.union1d(t, more[(more >= t0) & (more <= t1)])
        poses = scene.sample(t)
    curves = dict(scene.curves)
    by_property: dict[str, list[tuple[str, Any]]] = {}
    for path, (target, channel) in scene.clip.bindings.items():
        by_property.setdefault(target.property_path, []).append((path, channel))
    panels: list[Panel] = []
    skeleton_lines: dict[str, list[Line]] = {}
    for prop, bound in by_property.items():
        if all(isinstance(ch, Constant) for _, ch in bound):
            continue
        target = scene.clip.targets[prop]
        parts = prop.split("/")
        if parts[0] == "skeletons" and len(parts) == 3:
            sk = scene.skeletons[parts[1]].skeleton
            i = sk.param_index(parts[2])
            length = bool(translation_params(sk)[i])
            v = np.asarray(poses[prop], dtype=np.float64)
            line = Line(
                f"{parts[2]} ({'length' if length else 'deg'})", t, v if length else np.degrees(v)
            )
            curve = curves.get(prop)
            if curve is not None:
                line.keys, line.handles = _key_marks(
                    curve, 0, (lambda a: a) if length else np.degrees
                )
            skeleton_lines.setdefault(parts[1], []).append(line)
            continue
        channel = (
            next(ch for p, ch in bound if p == prop) if any(p == prop for p, _ in bound) else None
        )
        if isinstance(channel, SquashStretch):
            scales = channel.scales(t)
            panel = Panel(f"{prop} (squash and stretch)", "scale", (t0, t1))
            panel.lines.append(Line("scale along the motion", t, scales[:, 0]))
            panel.lines.append(Line("scale across", t, scales[:, 1], style="--"))
            panels.append(panel)
            continue
        if target.kind == "matrix":
            continue
        value = np.asarray(poses[prop], dtype=np.float64)
        unit = "value"
        if prop == "camera/fov":
            value, unit = np.degrees(value), "degrees"
        drawn, suffixes = _components(target.kind, value.reshape(t.shape[0], -1), quaternions)
        if target.kind == "rotation" and not quaternions:
            unit = "degrees"
        panel = Panel(f"{prop} (as rendered)", unit, (t0, t1))
        for c, suffix in enumerate(suffixes):
            panel.lines.append(Line(f"{prop.split('/')[-1]}{suffix}", t, drawn[:, c]))
        _mark_keys(panel, prop, curves, target.kind, quaternions, suffixes)
        panels.append(panel)
    for name, lines in skeleton_lines.items():
        panel = Panel(f"skeletons/{name} (parameters as rendered)", "degrees / length", (t0, t1))
        panel.lines = lines[:MAX_LINES]
        if len(lines) > MAX_LINES:
            panel.notes.append(f"{len(lines) - MAX_LINES} more parameters not drawn")
        panels.append(panel)
    if not panels:
        raise InputError("plot: the scene has no animated channels to plot")
    return panels


def _mark_keys(
    panel: Panel,
    prop: str,
    curves: dict[str, Any],
    kind: str,
    quaternions: bool,
    suffixes: Sequence[str],
) -> None:
    """Key marks on the panel's lines, from the whole property's keys or a component's."""
    whole = curves.get(prop)
    if whole is not None:
        if kind == "rotation" and not quaternions:
            from animkit.rotations import euler_from_quat

            q = np.asarray(whole.values, dtype=np.float64)
            angles = np.degrees(euler_from_quat(q, EULER_ORDER))
            for c, line in enumerate(panel.lines):
                line.keys = np.stack([np.asarray(whole.times), angles[:, c]], axis=-1)
            return
        for c, line in enumerate(panel.lines):
            line.keys, line.handles = _key_marks(whole, c, lambda a: a)
        return
    for c, suffix in enumerate(suffixes):
        part = curves.get(f"{prop}{suffix}") if suffix.startswith(".") else None
        if part is not None:
            panel.lines[c].keys, panel.lines[c].handles = _key_marks(part, 0, lambda a: a)


def motion_panels(motion: Any, *, quaternions: bool = False) -> list[Panel]:
    """One panel per joint with parameters (at most :data:`MAX_PANELS`): its parameters
    over the motion's frames, angles in degrees, lengths in the file's unit."""
    from animkit.skeleton.frames import translation_params

    sk = motion.skeleton
    if motion.num_frames < 1 or sk.dof == 0:
        raise InputError("plot: the motion has no frames or no parameters to plot")
    t = np.asarray(motion.times, dtype=np.float64)
    t0, t1 = float(t[0]), float(t[-1]) if t[-1] > t[0] else float(t[0]) + motion.frame_time
    lengths = translation_params(sk)
    panels: list[Panel] = []
    moving = [j for j in range(sk.num_joints) if sk.param_slice(j).stop > sk.param_slice(j).start]
    for j in moving[:MAX_PANELS]:
        sl = sk.param_slice(j)
        panel = Panel(f"{sk.names[j]}", "degrees / length", (t0, t1))
        for i in range(sl.start, sl.stop):
            v = np.asarray(motion.params[:, i], dtype=np.float64)
            unit = "length" if lengths[i] else "deg"
            panel.lines.append(
                Line(f"{sk.param_names[i]} ({unit})", t, v if lengths[i] else np.degrees(v))
            )
        panels.append(panel)
    if len(moving) > MAX_PANELS:
        panels[-1].notes.append(f"{len(moving) - MAX_PANELS} more joints not drawn")
    return panels


def draw_panel(ax: Any, panel: Panel) -> None:
    """Draw one panel on matplotlib axes ``ax``: lines, keys, handles, legend, notes."""
    from animkit.render.plots import (
        BACKGROUND,
        HANDLE_COLOR,
        KEY_COLOR,
        add_legend,
        add_notes,
        style_axes,
    )

    style_axes(ax, panel.title, "time (s)", panel.ylabel)
    lo, hi = panel.time_range
    for k, line in enumerate(panel.lines):
        color = _PALETTE[k % len(_PALETTE)]
        ax.plot(line.times, line.values, line.style, color=color, lw=1.6, label=line.label)
        if line.keys is None:
            continue
        inside = (line.keys[:, 0] >= lo) & (line.keys[:, 0] <= hi)
        if line.handles is not None:
            for (left, right), key in zip(line.handles[inside], line.keys[inside], strict=True):
                xs, ys = [left[0], key[0], right[0]], [left[1], key[1], right[1]]
                ax.plot(xs, ys, "-", color=HANDLE_COLOR, lw=0.9, zorder=4)
                ax.plot(xs[::2], ys[::2], "o", ms=3, mfc=BACKGROUND, mec=HANDLE_COLOR, zorder=5)
        ax.plot(*line.keys[inside].T, "D", ms=5, color=KEY_COLOR, mec="black", zorder=6)
    ax.set_xlim(lo, hi)
    add_notes(ax, panel.notes)
    add_legend(ax, "upper left")


def save_panels(
    panels: Sequence[Panel],
    path: str | os.PathLike[str],
    *,
    title: str | None = None,
    dpi: int = 100,
) -> None:
    """Draw ``panels`` one above the other, every line in the legend, as a PNG."""
    from animkit.render.plots import BACKGROUND, TEXT

    if not str(path).lower().endswith(".png"):
        raise InputError(f"{path}: expected a .png output file")
    fig = Figure(figsize=(11.0, 2.8 * len(panels)), facecolor=BACKGROUND)
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(panels), 1, squeeze=False)[:, 0]
    for ax, panel in zip(axes, panels, strict=True):
        draw_panel(ax, panel)
    if title:
        fig.suptitle(title, color=TEXT, fontsize=12)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi, facecolor=BACKGROUND)
