"""The curves demo: one set of keys through every interpolation of :mod:`animkit.curves`.

Top: the polynomial of degree 8 through 9 keys wiggles between them while the splines
stay close (Runge's phenomenon; C. Runge, 1901), with the natural
spline's overshoot marked. Middle: the same keys as a Blender-style F-curve, with its
Bézier handles drawn as a graph editor draws them. Bottom: a bouncing ball whose
velocity jumps at each contact (broken Hermite tangents), next to a natural spline
through the same keys that goes below the floor.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from animkit import curves as C
from animkit.render.plots import CurvePanel, PlottedCurve, save_curve_plot

__all__ = ["DEMO_KEYS", "write_curves_demo"]

#: times (s) and values of the demo's keys
DEMO_KEYS = (
    np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]),
    np.array([0.5, 0.4, 3.2, 3.0, 2.9, 3.1, 1.0, 0.9, 0.8]),
)


def _bounce_keys() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Keys of a ball dropped from 2 m that keeps 60 % of its speed at each bounce."""
    g = 9.81
    v = np.sqrt(2 * g * 2.0)
    times, heights, v_in, v_out = [0.0], [2.0], [0.0], [0.0]
    t = np.sqrt(2 * 2.0 / g)
    for _ in range(4):
        times += [t]
        heights += [0.0]
        v_in += [-v]
        v *= 0.6
        v_out += [v]
        up = v / g
        times += [t + up]
        heights += [v * v / (2 * g)]
        v_in += [0.0]
        v_out += [0.0]
        t += 2 * up
    return np.array(times), np.array(heights), np.array(v_in), np.array(v_out)


def write_curves_demo(out: Path) -> Path:
    """Write the demo PNG to ``out`` and return it."""
    t, v = DEMO_KEYS
    lag = C.lagrange(t, v)
    natural = C.cubic_spline(t, v, bc="natural")
    grid = np.linspace(t[0], t[-1], 801)
    top = CurvePanel(
        title="9 keys: the polynomial of degree 8 wiggles, splines stay close",
        curves=[
            PlottedCurve(C.linear(t, v), "linear", "#8a8a8a", keys=False, width=1.0, style="--"),
            PlottedCurve(lag, "Lagrange (degree 8)", "#ff6f6f", keys=False),
            PlottedCurve(natural, "natural cubic spline", "#5fb3f9", keys=False, overshoot=True),
            PlottedCurve(C.catmull_rom(t, v), "Catmull-Rom", "#9be07a", keys=False),
            PlottedCurve(C.monotone(t, v), "monotone (PCHIP)", "#f0d060"),
        ],
        notes=[
            "red marks: the natural spline's overshoot, from Curve.overshoot()",
            f"max |Lagrange - natural spline| = {np.abs(lag(grid) - natural(grid)).max():.2f}",
        ],
    )
    keys = [C.Key(float(ti), float(vi)) for ti, vi in zip(t, v, strict=True)]
    keys[4] = C.Key(float(t[4]), float(v[4]), handle_left_type="vector", handle_right_type="vector")
    keys[6] = C.Key(float(t[6]), float(v[6]), interpolation="elastic", easing="out", period=0.25)
    middle = CurvePanel(
        title="graph editor: a Blender-style F-curve, auto-clamped Bézier handles, "
        "a vector key at 4 s, an elastic ease after 6 s",
        curves=[
            PlottedCurve(C.fcurve(keys), "F-curve (Blender's evaluation)", "#9be07a", handles=True),
            PlottedCurve(
                C.kochanek_bartels(t, v, tension=0.5, continuity=-0.5, bias=0.3),
                "Kochanek-Bartels: tension 0.5, continuity -0.5, bias 0.3",
                "#c58af9",
                keys=False,
            ),
        ],
    )
    bt, bh, b_in, b_out = _bounce_keys()
    ball = C.hermite(bt, bh, in_tangents=b_in, out_tangents=b_out)
    bottom = CurvePanel(
        title="bouncing ball: broken Hermite tangents, the velocity jumps at each contact",
        curves=[
            PlottedCurve(ball, "Hermite, in/out tangents", "#5fb3f9", handles=True),
            PlottedCurve(
                C.cubic_spline(bt, bh),
                "natural spline through the same keys (goes below the floor)",
                "#ff6f6f",
                keys=False,
                overshoot=True,
                width=1.0,
            ),
        ],
        ylabel="height (m)",
        value_range=(-0.6, 2.3),
    )
    save_curve_plot([top, middle, bottom], out, title="animkit: keyframe interpolation")
    return out
