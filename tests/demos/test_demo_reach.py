"""The reach: the gripper is on the moving target at every frame."""

from __future__ import annotations

import numpy as np
import pytest

from animkit.demos import reach as R
from animkit.demos.reach import DURATION, PERIOD, reach, target_path, write_reach

FPS = 24.0


@pytest.fixture(scope="module")
def solved() -> R.Reach:
    return reach(FPS)


def test_gripper_tip_is_on_the_target(solved, reference_fk):
    assert solved.ik.converged.all()
    assert solved.ik.position_error.max() < 1e-6
    x = reference_fk(solved.skeleton, solved.motion.params)
    tip = x[:, solved.skeleton.joint_index("tip"), :3, 3]
    np.testing.assert_allclose(tip, solved.target, atol=1e-6)
    sk = solved.skeleton
    assert (solved.motion.params >= sk.lower - 1e-12).all()
    assert (solved.motion.params <= sk.upper + 1e-12).all()


def test_target_moves_on_a_closed_loop(solved):
    path = target_path()
    t = np.linspace(0.0, PERIOD, 50)
    np.testing.assert_allclose(path(t + PERIOD), path(t), atol=1e-12)
    assert np.linalg.norm(np.ptp(solved.target, axis=0)) > 1.0  # it really moves
    # warm starts keep the arm on one branch: no jumps between frames
    assert np.abs(np.diff(solved.motion.params, axis=0)).max() < 0.25


def test_mp4(tmp_path, read_video):
    frames, count = read_video(write_reach(tmp_path / "r.mp4", size=(64, 48), fps=6))
    assert count == len(frames) == int(DURATION * 6) + 1
    assert frames[0].shape == (48, 64, 3)
    assert frames[0].astype(float).std() > 10
