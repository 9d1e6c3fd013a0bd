"""A spacetime solve drawn: joint torques, contact forces and the convergence history.

Three panels in the graph-editor style of :mod:`animkit.render.plots`, from a
:class:`animkit.spacetime.Result`: the actuated joints' torques over time (at the
collocation times), the normal and tangential force on every contact point (zero in
flight), and the objective and constraint violation of every iteration (log scale).
The phase boundaries (take-off, landing) are dotted in the first two.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from animkit._files import atomic_path
from animkit.render.plots import BACKGROUND, TEXT, add_legend, style_axes

__all__ = ["save_spacetime_plot", "spacetime_figure"]

_COLORS = ("#5fb3f9", "#e0a030", "#8bd17c", "#e06c5a", "#c38ef0", "#f2d35b", "#6fd6d0")


def _contact_labels(result: Any) -> list[str]:
    """One label per contact point, in the order of the result's forces."""
    labels = []
    for c in result.problem.contacts:
        for k, pt in enumerate(np.asarray(c.points).reshape(-1, 3)):
            labels.append(f"{c.joint} point {k} ({pt[0]:+.2g}) from {c.during[0]:.2g} s")
    return labels


def spacetime_figure(result: Any) -> Figure:
    """The three panels of ``result`` (a :class:`animkit.spacetime.Result`) as a Figure."""
    prob = result.problem
    sk = prob.skeleton
    times = np.asarray(result.times)
    order = np.argsort(times, kind="stable")
    t = times[order]
    fig = Figure(figsize=(8, 8.5), facecolor=BACKGROUND)
    FigureCanvasAgg(fig)
    torques, forces, history = fig.subplots(3, 1)
    actuated = np.flatnonzero(np.asarray(prob.model.actuated) > 0)
    for n, i in enumerate(actuated):
        torques.plot(t, result.torques[order, i], color=_COLORS[n % len(_COLORS)], lw=1.5,
                     label=sk.param_names[i])  # fmt: skip
    f = np.asarray(result.contact_forces)[order]
    labels = _contact_labels(result)
    for k in range(f.shape[1]):
        color = _COLORS[k % len(_COLORS)]
        label = labels[k] if k < len(labels) else f"point {k}"
        forces.plot(t, f[:, k, 1], color=color, lw=1.6, label=f"{label}: normal")
        forces.plot(t, f[:, k, 0], color=color, lw=1.0, ls="--", label=f"{label}: tangential")
    for ax in (torques, forces):
        for boundary in np.asarray(result.phase_times)[1:-1]:
            ax.axvline(float(boundary), color=TEXT, lw=0.8, ls=":")
    steps = np.arange(len(result.history))
    objective = np.array([h.get("objective", np.nan) for h in result.history], dtype=float)
    violation = np.array([h.get("violation", np.nan) for h in result.history], dtype=float)
    kkt = np.array([h.get("kkt", np.nan) for h in result.history], dtype=float)
    floor = 1e-16
    history.semilogy(steps, np.maximum(np.abs(objective), floor), color=_COLORS[0], lw=1.5,
                     label="objective")  # fmt: skip
    history.semilogy(steps, np.maximum(violation, floor), color=_COLORS[3], lw=1.5,
                     label="constraint violation")  # fmt: skip
    history.semilogy(steps, np.maximum(kkt, floor), color=_COLORS[2], lw=1.2, ls="--",
                     label="KKT residual")  # fmt: skip
    state = "converged" if result.converged else "not converged"
    style_axes(torques, "joint torques", "time (s)", "torque (N m)")
    style_axes(forces, "contact forces", "time (s)", "force (N)")
    style_axes(history, f"convergence ({state}, {result.iterations} iterations)",
               "iteration", "value")  # fmt: skip
    for ax in (torques, forces, history):
        add_legend(ax, "upper right")
    fig.tight_layout()
    return fig


def save_spacetime_plot(result: Any, path: str | os.PathLike[str], *, dpi: int = 100) -> None:
    """Draw :func:`spacetime_figure` of ``result`` to a PNG at ``path``, atomically."""
    fig = spacetime_figure(result)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png", facecolor=fig.get_facecolor())
