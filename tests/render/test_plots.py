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
    return sk, scene.ik_constraints("arm", scene.times[10]), sk.clamp_to_limits(np.zeros(sk.dof))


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


def _scene(text: str) -> ak.io.Scene:
    import textwrap

    return ak.io.parse_scene(textwrap.dedent(text))


def test_the_scene_graph_is_what_is_rendered():
    from animkit.render.graph import SAMPLES_PER_FRAME, scene_panels
    from animkit.rotations import euler_from_quat

    scene = _scene(
        """\
        fps: 24
        frame_range: [6, 30]
        objects:
          - name: box
            shape: box
            channels:
              position.x:
                interpolation: hermite
                keys: [{time: 0, value: 0}, {time: 0.75, value: 2}, {time: 1.5, value: 1}]
              position.y:
                interpolation: lagrange
                keys: [{time: 0, value: 0}, {time: 0.6, value: 1}, {time: 1.2, value: 0}]
              rotation: {axis: [0, 1, 0], angle: {expression: "2*t"}}
            modifiers: [{anticipation: {channel: position.x, start: 0.5, end: 0.75}}]
        """
    )
    panels = {p.title: p for p in scene_panels(scene)}
    position = panels["objects/box/position (as rendered)"]
    assert position.time_range == (0.25, 1.25)  # the frame range, not the keys' span
    lines = {line.label: line for line in position.lines}
    assert set(lines) == {"position.x", "position.y", "position.z"}
    x = lines["position.x"]
    assert x.times.size >= SAMPLES_PER_FRAME * 24
    rendered = scene.sample(x.times)["objects/box/position"]
    np.testing.assert_allclose(x.values, rendered[:, 0])  # the anticipation is in it
    keyed = scene.curves["objects/box/position.x"](x.times)
    assert np.abs(x.values - keyed).max() > 0.05
    assert x.handles is not None and x.keys is not None  # Hermite keys have tangents
    assert lines["position.y"].handles is None  # Lagrange keys have none
    assert lines["position.y"].keys is not None
    rotation = panels["objects/box/rotation (as rendered)"]
    labels = [line.label for line in rotation.lines]
    assert labels == [f"rotation {a} (deg, XYZ Euler)" for a in "XYZ"]
    q = scene.sample(rotation.lines[0].times)["objects/box/rotation"]
    np.testing.assert_allclose(
        rotation.lines[1].values, np.degrees(euler_from_quat(q, "XYZ"))[:, 1]
    )
    quats = {p.title: p for p in scene_panels(scene, quaternions=True)}
    assert [line.label for line in quats["objects/box/rotation (as rendered)"].lines] == [
        "rotation w",
        "rotation x",
        "rotation y",
        "rotation z",
    ]


def test_the_bounce_graph_shows_its_contacts_and_squash():
    from animkit.render.graph import scene_panels

    scene = ak.io.load_scene(SCENES / "bounce.yaml")
    panels = {p.title: p for p in scene_panels(scene)}
    stretch = panels["objects/ball/stretch (squash and stretch)"]
    along = next(line for line in stretch.lines if line.label == "scale along the motion")
    assert along.values.min() < 0.9 < 1.1 < along.values.max()
    y = next(
        line
        for line in panels["objects/ball/position (as rendered)"].lines
        if line.label == "position.y"
    )
    # dense enough to reach the contacts of |sin|: within a millimetre of the radius
    assert y.values.min() < 0.25 + 1e-3


def test_a_motion_graph_draws_angles_in_degrees(tmp_path, data_dir):
    from animkit.render.graph import motion_panels
    from animkit.render.plots import save_motion_plot

    motion = ak.io.load_bvh(data_dir / "bvh" / "cmu_05_20_mb.bvh")
    panels = motion_panels(motion)
    hips = panels[0]
    assert hips.title == "Hips" and hips.lines[0].label == "Hips.tx (length)"
    z = next(line for line in hips.lines if line.label == "Hips.rz (deg)")
    i = motion.skeleton.param_index("Hips.z")  # the former name, an alias
    np.testing.assert_allclose(z.values, np.degrees(motion.params[:, i]))
    assert all(line.label for p in panels for line in p.lines)
    save_motion_plot(motion, tmp_path / "m.png")
    with Image.open(tmp_path / "m.png") as img:
        assert img.format == "PNG"
