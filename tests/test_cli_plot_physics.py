"""``animkit plot --dynamics`` (torques, energies) and ``--spacetime`` (torques, contact
forces, convergence): the drawn lines checked through matplotlib's objects."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path
from typing import Any

import imageio.v3 as iio
import numpy as np
import pytest

from animkit.cli import main
from animkit.render import spacetime_plot

PENDULUM = """\
fps: 60
frame_range: [0, 90]
skeletons:
  - name: pendulum
    up_axis: z
    joints:
      - {name: pivot, type: revolute, axis: [1, 0, 0], rest: 1.2}
      - {name: bob, parent: pivot, offset: [0, 0, -1.5]}
physics:
  ground: false
  dt: 0.0005
  skeletons:
    - name: pendulum
      bodies: {pivot: {mass: 2, com: [0, 0, -1.5], inertia: [0, 0, 0]}}
"""

JUMP = """\
fps: 30
spacetime: {character: luxo, duration: 1.0, samples: 16, jump: {distance: 0.4}}
"""


def run(*args: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(args))
    return code, out.getvalue(), err.getvalue()


def lines_of(ax: Any) -> dict[str, Any]:
    return {
        line.get_label(): line for line in ax.get_lines() if not line.get_label().startswith("_")
    }


@pytest.fixture
def figures(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    """Every Figure the dynamics plot makes."""
    made: list[Any] = []

    import matplotlib.figure  # the report imports it when it draws

    class Recorded(matplotlib.figure.Figure):  # type: ignore[misc]
        def __init__(self, *a: Any, **k: Any) -> None:
            super().__init__(*a, **k)
            made.append(self)

    monkeypatch.setattr(matplotlib.figure, "Figure", Recorded)
    return made


@pytest.mark.parametrize("flag", ["--dynamics", "--torques", "--energy"])
def test_a_passive_pendulum_needs_no_torque_and_keeps_its_energy(
    tmp_path: Path, figures: list[Any], flag: str
) -> None:
    scene = tmp_path / "pendulum.yaml"
    scene.write_text(PENDULUM)
    out = tmp_path / "dyn.png"
    code, _, stderr = run("plot", str(scene), "-o", str(out), flag)
    assert code == 0, stderr
    assert out.exists() and iio.imread(out).shape[:2] == (600, 800)
    (fig,) = figures
    top, bottom = fig.axes
    assert top.get_title(loc="left") == "joint torques" and bottom.get_title(loc="left") == "energy"
    torque = lines_of(top)["pivot.rx"].get_ydata()
    weight = 2 * 9.81 * 1.5
    assert np.abs(torque[5:-5]).max() < 0.02 * weight  # the simulated swing is passive
    energies = lines_of(bottom)
    assert {"kinetic", "total"} <= set(energies)
    total = energies["total"].get_ydata()[5:-5]
    assert np.ptp(total) < 0.01 * weight * 1.5
    assert np.ptp(energies["kinetic"].get_ydata()) > 0.5 * weight * 1.5 * (1 - np.cos(1.2))


def test_a_capture_gets_anthropometric_masses(
    tmp_path: Path, data_dir: Path, figures: list[Any]
) -> None:
    out = tmp_path / "walk.png"
    code, _, stderr = run(
        "plot", str(data_dir / "bvh" / "cmu_05_20_mb.bvh"), "-o", str(out), "--energy"
    )
    assert code == 0, stderr
    (fig,) = figures
    assert len(lines_of(fig.axes[0])) == 6  # the six largest torques
    assert np.isfinite(lines_of(fig.axes[1])["total"].get_ydata()).all()


def test_spacetime_plot_draws_torques_forces_and_history(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    made: list[tuple[Any, Any]] = []
    original = spacetime_plot.spacetime_figure

    def recorded(result: Any) -> Any:
        fig = original(result)
        made.append((fig, result))
        return fig

    monkeypatch.setattr(spacetime_plot, "spacetime_figure", recorded)
    scene = tmp_path / "jump.yaml"
    scene.write_text(JUMP)
    out = tmp_path / "jump.png"
    code, _, stderr = run("plot", str(scene), "-o", str(out), "--spacetime")
    assert code == 0, stderr
    assert out.exists() and "solve: iteration" in stderr
    ((fig, res),) = made
    torques, forces, history = fig.axes
    assert set(lines_of(torques)) == {"lower.ry", "upper.ry", "head.ry"}
    force_lines = lines_of(forces)
    assert len(force_lines) == 2 * res.contact_forces.shape[1]
    takeoff, landing = res.phase_times[1], res.phase_times[2]
    for label, line in force_lines.items():
        t, f = line.get_xdata(), line.get_ydata()
        flight = (t > takeoff + 1e-9) & (t < landing - 1e-9)
        assert np.abs(f[flight]).max() < 1e-6, label  # no force in flight
        if label.endswith("normal"):
            assert f.min() > -1e-6, label
    assert f"{res.iterations} iterations" in history.get_title(loc="left")
    assert len(lines_of(history)["constraint violation"].get_ydata()) == len(res.history)


@pytest.mark.parametrize(
    ("text", "args", "message"),
    [
        (PENDULUM.split("physics:")[0], ("--dynamics",), "no skeleton has bodies"),
        (PENDULUM, ("--dynamics", "--skeleton", "arm"), "--skeleton: unknown skeleton 'arm'"),
        (PENDULUM, ("--spacetime",), "no spacetime section"),
        (PENDULUM, ("--spacetime", "--dynamics"), "give one of them"),
        (PENDULUM, ("--skeleton", "pendulum"), "--skeleton: goes with --dynamics"),
    ],
)
def test_bad_physics_plots_exit_2_with_one_line(
    tmp_path: Path, text: str, args: tuple[str, ...], message: str
) -> None:
    scene = tmp_path / "scene.yaml"
    scene.write_text(text)
    out = tmp_path / "out.png"
    code, _, stderr = run("plot", str(scene), "-o", str(out), *args)
    assert code == 2 and message in stderr and stderr.count("\n") == 1, stderr
    assert not out.exists()
