"""Curve plots drawn as an animator's graph editor draws them: curve, keys, tangent handles.

Plots use matplotlib's object API with the Agg canvas (no display, no global pyplot
state), and are written through :func:`animkit._files.atomic_path`.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit._files import atomic_path
from animkit.curves.base import Curve
from animkit.errors import InputError

if TYPE_CHECKING:  # matplotlib is imported when a plot is drawn (it costs a second)
    from matplotlib.axes import Axes

__all__ = [
    "IK_METHODS",
    "CurvePanel",
    "PlottedCurve",
    "add_legend",
    "add_notes",
    "draw_curve",
    "handles",
    "ik_convergence",
    "save_curve_plot",
    "save_ik_convergence_plot",
    "save_motion_plot",
    "save_scene_plot",
    "style_axes",
    "timing_chart",
]

KEY_COLOR = "#f2f2f2"
HANDLE_COLOR = "#e0a030"
BACKGROUND = "#303030"
GRID = "#444444"
TEXT = "#dddddd"


@dataclass
class PlottedCurve:
    """One curve in a panel: its label, colour and what to draw with it."""

    curve: Curve
    label: str
    color: str = "#5fb3f9"
    keys: bool = True
    handles: bool = False
    overshoot: bool = False
    width: float = 1.8
    style: str = "-"
    component: int = 0
    overshoot_min: float = 5e-3


@dataclass
class CurvePanel:
    """One graph-editor panel: a title, the time range and the curves drawn in it."""

    title: str
    curves: Sequence[PlottedCurve]
    time_range: tuple[float, float] | None = None
    value_range: tuple[float, float] | None = None
    xlabel: str = "time (s)"
    ylabel: str = "value"
    notes: list[str] = field(default_factory=list)


def handles(curve: Curve, component: int = 0) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Left and right tangent handles of every key as (time, value) points, (K, 2) each.

    A curve that keeps Bézier handles (an F-curve) gives its own. For a piecewise cubic,
    the handle is the Bézier control point equivalent to the key's tangent: one third of
    the neighbouring segment along the slope, as graph editors draw Hermite tangents.
    """
    own = getattr(curve, "handle_left", None), getattr(curve, "handle_right", None)
    if own[0] is not None and own[1] is not None:
        left = np.asarray(own[0], dtype=np.float64)
        right = np.asarray(own[1], dtype=np.float64)
        if left.ndim == 3:  # (K, D, 2): one (time, value) handle per component
            left, right = left[:, component], right[:, component]
        return left, right
    t = curve.times
    v = curve.values.reshape(t.shape[0], -1)[:, component]
    m_in = np.asarray(getattr(curve, "in_tangents", np.zeros_like(v))).reshape(t.shape[0], -1)
    m_out = np.asarray(getattr(curve, "out_tangents", np.zeros_like(v))).reshape(t.shape[0], -1)
    h = np.diff(t)
    h_before = np.concatenate([h[:1], h]) / 3.0
    h_after = np.concatenate([h, h[-1:]]) / 3.0
    left = np.stack([t - h_before, v - h_before * m_in[:, component]], axis=1)
    right = np.stack([t + h_after, v + h_after * m_out[:, component]], axis=1)
    return left, right


def draw_curve(ax: Axes, item: PlottedCurve, time_range: tuple[float, float]) -> None:
    """Draw one curve with its keys, handles and overshoot marks on ``ax``."""
    curve = item.curve
    t = np.linspace(time_range[0], time_range[1], 1200)
    t = np.union1d(t, curve.times[(curve.times >= t[0]) & (curve.times <= t[-1])])
    v = curve(t).reshape(t.shape[0], -1)[:, item.component]
    ax.plot(t, v, item.style, color=item.color, lw=item.width, label=item.label, zorder=3)
    keys = curve.values.reshape(curve.times.shape[0], -1)[:, item.component]
    if item.handles:
        left, right = handles(curve, item.component)
        for k in range(curve.times.shape[0]):
            xs = [left[k, 0], curve.times[k], right[k, 0]]
            ys = [left[k, 1], keys[k], right[k, 1]]
            ax.plot(xs, ys, "-", color=HANDLE_COLOR, lw=1.0, zorder=4)
            ax.plot(xs[::2], ys[::2], "o", ms=4, mfc=BACKGROUND, mec=HANDLE_COLOR, zorder=5)
    if item.keys:
        ax.plot(curve.times, keys, "D", ms=6, color=KEY_COLOR, mec="black", mew=0.6, zorder=6)
    if item.overshoot:
        for r in curve.overshoot(tolerance=item.overshoot_min):
            if r.component != item.component:
                continue
            above = r.value > max(keys[r.segment], keys[r.segment + 1])
            ax.plot([r.time], [r.value], "^" if above else "v", color="#ff5a5a", zorder=7)
            ax.annotate(
                f"{'+' if above else '-'}{r.amount:.2f}",
                (r.time, r.value),
                textcoords="offset points",
                xytext=(4, 4),
                color="#ff8080",
                fontsize=7,
            )


def save_curve_plot(
    panels: Sequence[CurvePanel],
    path: str | os.PathLike[str],
    *,
    title: str | None = None,
    size: tuple[float, float] = (11.0, 3.6),
    dpi: int = 110,
) -> None:
    """Draw ``panels`` one above the other and write them as a PNG at ``path``.

    Args:
        panels: the panels, top to bottom.
        path: the output file (``.png``); written under a temporary name, then renamed.
        title: a title over the whole figure.
        size: (width, height per panel) in inches.
        dpi: pixels per inch.
    """
    if not str(path).lower().endswith(".png"):
        raise InputError(f"{path}: expected a .png output file")
    if not panels:
        raise InputError("save_curve_plot: expected at least one panel")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(size[0], size[1] * len(panels)), facecolor=BACKGROUND)
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(panels), 1, squeeze=False)[:, 0]
    for ax, panel in zip(axes, panels, strict=True):
        style_axes(ax, panel.title, panel.xlabel, panel.ylabel)
        lo = min(float(p.curve.times[0]) for p in panel.curves)
        hi = max(float(p.curve.times[-1]) for p in panel.curves)
        time_range = panel.time_range or (lo, hi)
        for item in panel.curves:
            draw_curve(ax, item, time_range)
        ax.set_xlim(*time_range)
        if panel.value_range is not None:
            ax.set_ylim(*panel.value_range)
        add_notes(ax, panel.notes)
        add_legend(ax, "upper left")
    if title:
        fig.suptitle(title, color=TEXT, fontsize=12)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi, facecolor=BACKGROUND)


_PALETTE = ("#5fb3f9", "#ff6f6f", "#9be07a", "#f0d060", "#c58af9", "#60d0d0")


def timing_chart(ax: Axes, curve: Curve, times: NDArray[np.float64], component: int = 0) -> None:
    """Draw a timing chart of ``curve`` on ``ax``: for every segment between two keys, the
    fraction of the way from one key's value to the next at each frame (the spacing of the
    inbetweens, as animators draw it beside a key)."""
    keys_t = curve.times
    keys_v = curve.values.reshape(keys_t.shape[0], -1)[:, component]
    v = curve(times).reshape(times.shape[0], -1)[:, component]
    for k in range(keys_t.shape[0] - 1):
        inside = (times >= keys_t[k]) & (times <= keys_t[k + 1])
        span = keys_v[k + 1] - keys_v[k]
        if not inside.any():
            continue
        frac = (v[inside] - keys_v[k]) / span if span != 0 else np.zeros(int(inside.sum()))
        y = np.full(frac.shape, float(k))
        ax.plot([0, 1], [k, k], "-", color=GRID, lw=6, solid_capstyle="butt", zorder=2)
        ax.plot(frac, y, "|", color=HANDLE_COLOR, ms=14, mew=1.5, zorder=3)
        ax.plot([0, 1], [k, k], "D", color=KEY_COLOR, mec="black", ms=6, zorder=4)
    ax.set_xlim(-0.05, 1.05)
    ax.set_ylim(keys_t.shape[0] - 1.5, -0.5)
    ax.set_yticks(range(keys_t.shape[0] - 1))
    ax.set_yticklabels([f"key {k} → {k + 1}" for k in range(keys_t.shape[0] - 1)])


def save_scene_plot(
    scene: object, path: str | os.PathLike[str], *, quaternions: bool = False, dpi: int = 100
) -> None:
    """The graph editor of a scene, as it plays: every animated property after its
    modifiers over the frame range (:func:`animkit.render.graph.scene_panels`: keys
    marked, handles where the curve has tangents, rotations in Euler degrees or, with
    ``quaternions``, as components), the IK convergence of every skeleton with IK at the
    first frame, and the timing chart of the first keyed channel at the scene's frame rate.
    Written as a PNG at ``path``."""
    from animkit.render.graph import draw_panel, scene_panels

    if not str(path).lower().endswith(".png"):
        raise InputError(f"{path}: expected a .png output file")
    panels = scene_panels(scene, quaternions=quaternions)
    curves = dict(getattr(scene, "curves", {}))
    times = np.asarray(getattr(scene, "times", np.zeros(0)), dtype=np.float64)
    fps = float(getattr(scene, "fps", 24.0))
    convergence: list[tuple[str, dict[str, NDArray[np.float64]]]] = []
    for name, entry in dict(getattr(scene, "skeletons", {})).items():
        if entry.ik and times.size:
            sk = entry.skeleton
            constraints = scene.ik_constraints(name, times[0])  # type: ignore[attr-defined]
            start = scene.skeleton_params(name, scene.sample(times[0]))  # type: ignore[attr-defined]
            convergence.append((name, ik_convergence(sk, constraints, start)))
    from animkit.render.layer_plot import draw_layer_row, layer_rows

    stack = layer_rows(scene)
    rows = len(stack) + len(panels) + len(convergence) + (1 if curves else 0)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11.0, 2.8 * rows), facecolor=BACKGROUND)
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, 1, squeeze=False)[:, 0]
    for ax, row in zip(axes, stack, strict=False):
        draw_layer_row(ax, row)
    axes = axes[len(stack) :]
    for ax, panel in zip(axes, panels, strict=False):
        draw_panel(ax, panel)
    for ax, (name, conv) in zip(axes[len(panels) :], convergence, strict=False):
        _draw_convergence(ax, conv, f"IK convergence: skeleton {name}, first frame")
    if curves:
        first_name, first = next(iter(curves.items()))
        frames = np.arange(first.times[0], first.times[-1] + 0.5 / fps, 1.0 / fps)
        style_axes(
            axes[-1], f"timing chart: {first_name} at {fps:g} fps", "fraction of the way", ""
        )
        timing_chart(axes[-1], first, frames)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi, facecolor=BACKGROUND)


def save_motion_plot(
    motion: object, path: str | os.PathLike[str], *, quaternions: bool = False, dpi: int = 100
) -> None:
    """A motion's parameters over its frames, one panel per joint (angles in degrees),
    as a PNG at ``path`` (:func:`animkit.render.graph.motion_panels`)."""
    from animkit.render.graph import motion_panels, save_panels

    save_panels(motion_panels(motion, quaternions=quaternions), path, dpi=dpi)


def add_notes(ax: Axes, notes: Sequence[str]) -> None:
    """Small notes in the top right corner of ``ax``, one per line."""
    for i, note in enumerate(notes):
        ax.text(
            0.995,
            0.95 - 0.07 * i,
            note,
            transform=ax.transAxes,
            ha="right",
            va="top",
            color=TEXT,
            fontsize=7,
        )


def add_legend(ax: Axes, loc: Literal["upper left", "upper right"]) -> None:
    """The legend in the plots' style."""
    legend = ax.legend(loc=loc, fontsize=7, facecolor="#2a2a2a", edgecolor=GRID)
    for text in legend.get_texts():
        text.set_color(TEXT)


def style_axes(ax: Axes, title: str, xlabel: str, ylabel: str) -> None:
    """Axes in the plots' dark graph-editor style."""
    ax.set_facecolor("#3a3a3a")
    ax.grid(True, color=GRID, lw=0.6)
    for spine in ax.spines.values():
        spine.set_color(GRID)
    ax.tick_params(colors=TEXT, labelsize=8)
    ax.set_title(title, color=TEXT, fontsize=10, loc="left")
    ax.set_xlabel(xlabel, color=TEXT, fontsize=8)
    ax.set_ylabel(ylabel, color=TEXT, fontsize=8)


#: the solver families and optimizers compared by :func:`ik_convergence`
IK_METHODS: tuple[tuple[str, str, str], ...] = (
    ("penalty, steepest descent", "penalty", "gradient"),
    ("penalty, Gauss-Newton", "penalty", "newton"),
    ("penalty, BFGS", "penalty", "bfgs"),
    ("Lagrange multipliers (SQP)", "sqp", "newton"),
    ("differential (least norm)", "differential", "newton"),
)


def ik_convergence(
    sk: Any, constraints: Sequence[Any], p0: ArrayLike | None = None, iterations: int = 40
) -> dict[str, NDArray[np.float64]]:
    """f = sum_i w_i |C_i(p)|^2 after each iteration, for every method of :data:`IK_METHODS`.

    Returns label -> (iterations + 1,) values, iteration 0 being the start. The penalty
    methods report their own history; the others are re-solved with 0, 1, 2, ...
    iterations (cheap for a plot), so every curve shows the same quantity.
    """
    from animkit.ik import solve

    def f(p: NDArray[np.float64]) -> float:
        total = 0.0
        for c in constraints:
            r = np.asarray(c.value(sk, p), dtype=np.float64)
            total += float(c.weight) * float(np.sum(r * r))
        return total

    out: dict[str, NDArray[np.float64]] = {}
    for label, method, optimizer in IK_METHODS:
        values: list[float]
        if method == "penalty":
            # with no objective the penalty function is f itself: its history is f
            res = solve(
                sk, constraints, p0, method=method, optimizer=optimizer, max_iterations=iterations
            )
            assert res.history is not None
            values = [float(v) for v in np.asarray(res.history).reshape(-1)]
            values += [values[-1]] * (iterations + 1 - len(values))
            values = values[: iterations + 1]
        else:
            start = sk.clamp_to_limits(sk.rest if p0 is None else np.asarray(p0, dtype=np.float64))
            values = [f(start)] + [
                f(solve(sk, constraints, p0, method=method, max_iterations=k).params)
                for k in range(1, iterations + 1)
            ]
        out[label] = np.asarray(values, dtype=np.float64)
    return out


def save_ik_convergence_plot(
    convergence: dict[str, NDArray[np.float64]],
    path: str | os.PathLike[str],
    *,
    title: str = "IK convergence",
    dpi: int = 100,
) -> None:
    """Plot f per iteration for each method (log scale) as a PNG at ``path``."""
    if not str(path).lower().endswith(".png"):
        raise InputError(f"{path}: expected a .png output file")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, 4.0), facecolor=BACKGROUND)
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    _draw_convergence(ax, convergence, title)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi, facecolor=BACKGROUND)


def _draw_convergence(ax: Axes, convergence: dict[str, NDArray[np.float64]], title: str) -> None:
    style_axes(ax, title, "iteration", "f = Σ w |C(p)|²")
    floor = 1e-16
    for i, (label, values) in enumerate(convergence.items()):
        ax.semilogy(
            np.arange(values.shape[0]),
            np.maximum(values, floor),
            "-o",
            ms=2.5,
            color=_PALETTE[i % len(_PALETTE)],
            label=label,
        )
    add_legend(ax, "upper right")
