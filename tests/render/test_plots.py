"""Graph-editor, timing-chart and IK-convergence plots."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import animkit as ak
from animkit.render.plots import handles, ik_convergence, save_ik_convergence_plot, save_scene_plot

SCENES = Path(__file__).resolve().parents[2] / "examples" / "scenes"


def arm_problem():
    scene = ak.io.load_scene(SCENES / "reach.json")
    sk = scene.skeletons["arm"].skeleton
    return sk, scene.ik_constraints("arm", scene.times[10]), sk.clip(np.zeros(sk.dof))


def test_ik_convergence_shows_the_course_s_ranking():
    sk, constraints, p0 = arm_problem()
    conv = ik_convergence(sk, constraints, p0, iterations=20)
    assert set(conv) == {
        "penalty, steepest descent",
        "penalty, Gauss-Newton",
        "penalty, BFGS",
        "Lagrange multipliers (SQP)",
        "differential (least norm)",
    }
    start = {float(v[0]) for v in conv.values()}
    assert len(start) == 1 and start.pop() > 0.1  # every method starts from the same f
    gradient = conv["penalty, steepest descent"]
    assert np.all(np.diff(gradient) <= 0)  # the line search guarantees decrease
    newton = conv["penalty, Gauss-Newton"]
    assert newton[10] < 1e-8 < gradient[10]  # Newton is far ahead of steepest descent
    assert conv["differential (least norm)"][-1] < 1e-10
    assert conv["Lagrange multipliers (SQP)"][-1] < 1e-10


def test_plots_are_written(tmp_path):
    sk, constraints, p0 = arm_problem()
    save_ik_convergence_plot(ik_convergence(sk, constraints, p0, 10), tmp_path / "ik.png")
    save_scene_plot(ak.io.load_scene(SCENES / "reach.json"), tmp_path / "reach.png")
    save_scene_plot(ak.io.load_scene(SCENES / "clock.yaml"), tmp_path / "clock.png")
    for name in ("ik.png", "reach.png", "clock.png"):
        with Image.open(tmp_path / name) as img:
            assert img.format == "PNG"
            pixels = np.asarray(img.convert("RGB"))
            assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 50
    with pytest.raises(ak.InputError, match=r"expected a \.png output file"):
        save_ik_convergence_plot({}, tmp_path / "ik.jpg")


def test_handles_are_the_bezier_equivalent_of_hermite_tangents():
    c = ak.curves.hermite([0.0, 3.0, 6.0], [0.0, 1.0, 0.0], [3.0, 0.0, -3.0])
    left, right = handles(c)
    # one third of the segment along the slope, as a graph editor draws a tangent
    np.testing.assert_allclose(right[0], [1.0, 3.0])
    np.testing.assert_allclose(left[2], [5.0, 3.0])
    # and the cubic Bézier through those handles is the Hermite segment
    s = np.linspace(0, 1, 9)[:, None]
    p0, p1, p2, p3 = np.array([0.0, 0.0]), right[0], left[1], np.array([3.0, 1.0])
    bez = (1 - s) ** 3 * p0 + 3 * (1 - s) ** 2 * s * p1 + 3 * (1 - s) * s**2 * p2 + s**3 * p3
    np.testing.assert_allclose(c(bez[:, 0]), bez[:, 1], atol=1e-12)
