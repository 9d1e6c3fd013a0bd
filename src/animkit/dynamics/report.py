"""Joint torques and energies of a motion over time, as numbers and as a plot.

:func:`motion_dynamics` runs the inverse dynamics along a :class:`~animkit.skeleton.Motion`
(rates from the simulation when it has them, else from a cubic spline through the frames);
:func:`save_dynamics_plot` draws the largest joint torques and the kinetic, potential and
total energy, in the graph-editor style of :mod:`animkit.render.plots`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from animkit._files import atomic_path
from animkit.curves import cubic_spline
from animkit.dynamics.algorithms import inverse_dynamics
from animkit.dynamics.quantities import energy
from animkit.errors import InputError
from animkit.skeleton import Motion
from animkit.typing import FloatArray

__all__ = ["MotionDynamics", "motion_dynamics", "save_dynamics_plot"]


_COLORS = ("#5fb3f9", "#e0a030", "#8bd17c", "#e06c5a", "#c38ef0", "#f2d35b", "#6fd6d0")


@dataclass(frozen=True)
class MotionDynamics:
    """Per frame: ``times`` (F,) s, ``torques`` (F, P) generalized forces, ``kinetic`` and
    ``potential`` (F,) energies (mass x length² / s²)."""

    times: FloatArray
    torques: FloatArray
    kinetic: FloatArray
    potential: FloatArray


def motion_dynamics(motion: Motion, gravity: ArrayLike | None = None) -> MotionDynamics:
    """The generalized forces that produce ``motion`` and its energies, frame by frame.

    Raises:
        InputError: for a motion of fewer than two frames, or a figure without bodies.
    """
    if motion.num_frames < 2:
        raise InputError("motion: expected at least two frames to differentiate")
    sk = motion.skeleton
    spline = cubic_spline(motion.times, motion.params)
    velocities = getattr(motion, "velocities", None)
    if not (isinstance(velocities, np.ndarray) and velocities.shape == motion.params.shape):
        velocities = spline.derivative(motion.times, 1)
    accelerations = spline.derivative(motion.times, 2)
    tau = inverse_dynamics(sk, motion.params, velocities, accelerations, gravity)
    kinetic, potential = energy(sk, motion.params, velocities, gravity)
    return MotionDynamics(motion.times, tau, kinetic, potential)


def save_dynamics_plot(
    motion: Motion,
    path: str | os.PathLike[str],
    *,
    params: int | list[str] = 6,
    gravity: ArrayLike | None = None,
    dpi: int = 100,
) -> None:
    """Plot the joint torques (top) and energies (bottom) of ``motion`` to a PNG.

    Args:
        params: the parameters to draw: their names, or how many of the largest (by peak
            torque).
    """
    sk = motion.skeleton
    dyn = motion_dynamics(motion, gravity)
    if isinstance(params, int):
        peak = np.abs(dyn.torques).max(axis=0)
        chosen = [int(i) for i in np.argsort(-peak)[: max(params, 1)]]
    else:
        chosen = [sk.param_index(name) for name in params]
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # only when drawing
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 6), facecolor="#303030")
    FigureCanvasAgg(fig)
    top, bottom = fig.subplots(2, 1, sharex=True)
    for n, i in enumerate(chosen):
        top.plot(dyn.times, dyn.torques[:, i], color=_COLORS[n % len(_COLORS)], lw=1.5,
                 label=sk.param_names[i])  # fmt: skip
    total = dyn.kinetic + dyn.potential
    bottom.plot(dyn.times, dyn.kinetic, color=_COLORS[0], lw=1.5, label="kinetic")
    bottom.plot(dyn.times, dyn.potential - dyn.potential.min(), color=_COLORS[1], lw=1.5,
                label="potential (above its lowest)")  # fmt: skip
    bottom.plot(dyn.times, total - dyn.potential.min(), color=_COLORS[2], lw=1.8, label="total")
    for ax, title, ylabel in (
        (top, "joint torques", "generalized force"),
        (bottom, "energy", "energy"),
    ):
        ax.set_facecolor("#3a3a3a")
        ax.grid(True, color="#444444", lw=0.6)
        for spine in ax.spines.values():
            spine.set_color("#444444")
        ax.tick_params(colors="#dddddd", labelsize=8)
        ax.set_title(title, color="#dddddd", fontsize=10, loc="left")
        ax.set_ylabel(ylabel, color="#dddddd", fontsize=8)
        legend = ax.legend(loc="upper right", fontsize=7, facecolor="#2a2a2a", edgecolor="#444444")
        for text in legend.get_texts():
            text.set_color("#dddddd")
    bottom.set_xlabel("time (s)", color="#dddddd", fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png", facecolor=fig.get_facecolor())
