"""``animkit demo jump --forces``: the contact forces drawn as arrows, and what they say."""

from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from animkit.cli import main
from animkit.demos._forces import SCALE, contact_forces, force_arrows
from animkit.demos.jump import jump_solution, write_jump
from animkit.spacetime import luxo_bodies

SAMPLES = 30


@pytest.fixture(scope="module")
def solution():
    return jump_solution(SAMPLES)


def test_the_drawn_forces_push_inside_the_friction_cone(solution) -> None:
    prob, res = solution
    assert res.converged
    t = np.unique(np.round(res.times, 12))  # where the solver holds the constraints
    points, forces = contact_forces(prob, res, t)
    np.testing.assert_allclose(forces, np.concatenate(
        [res.sample(t).forces, np.zeros((*forces.shape[:2], 1))], axis=-1))  # fmt: skip
    normal, tangential = forces[..., 1], forces[..., 0]
    assert normal.min() > -1e-6  # the ground pushes, never pulls
    assert (np.abs(tangential) <= 0.8 * normal + 1e-6).all()  # friction 0.8
    flight = (t > res.phase_times[1] + 1e-6) & (t < res.phase_times[2] - 1e-6)
    assert np.abs(forces[flight]).max() < 1e-6
    assert normal[~flight].sum(axis=1).max() > 9.81 * sum(b.mass for b in luxo_bodies().values())
    # the points are where the base touches: on the ground while it pushes
    pushing = normal > 1e-3
    assert np.abs(points[..., 1][pushing]).max() < 1e-6


def test_arrows_only_in_stance_and_as_long_as_the_force(solution) -> None:
    prob, res = solution
    takeoff, landing = res.phase_times[1], res.phase_times[2]
    t = np.array([0.05, 0.5 * (takeoff + landing), landing + 0.05])
    points, forces = contact_forces(prob, res, t)
    arrows = force_arrows(points, forces)
    assert arrows[0] and arrows[2] and not arrows[1]
    shown = [k for k in range(points.shape[1]) if np.linalg.norm(forces[0, k]) > 0.3]
    tips = [m.world_vertices() for m in arrows[0][1::2]]
    for k, tip in zip(shown, tips, strict=True):
        far = tip[np.argmax(np.linalg.norm(tip - points[0, k], axis=1))]
        np.testing.assert_allclose(far, points[0, k] + forces[0, k] * SCALE, atol=1e-6)


def test_the_video_shows_red_arrows(tmp_path: Path) -> None:
    out = write_jump(tmp_path / "frames", size=(320, 240), frames=7, samples=SAMPLES, forces=True)
    image = iio.imread(sorted(Path(out).glob("*.png"))[-1]).astype(int)  # pushing off
    red = (image[..., 0] > 150) & (image[..., 1] < 110) & (image[..., 2] < 110)
    assert red.sum() > 20


def test_forces_is_refused_for_the_other_demos(tmp_path: Path, capsys) -> None:
    assert main(["demo", "luxo", "--forces", "-o", str(tmp_path / "x.mp4")]) == 2
    err = capsys.readouterr().err
    assert "--forces: only the jump demo draws forces" in err and err.count("\n") == 1
    assert not (tmp_path / "x.mp4").exists()
