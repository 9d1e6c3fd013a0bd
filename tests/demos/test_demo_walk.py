"""The walk: the feet alternate, a planted foot does not slide, IK meets the targets."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from animkit.demos import walk as W
from animkit.demos.walk import ANKLE_HEIGHT, DURATION, SPEED, STANCE, walk, write_walk

FPS = 24.0


@pytest.fixture(scope="module")
def walked() -> W.Walk:
    return walk(FPS)


@pytest.fixture(scope="module")
def joints(walked, reference_fk) -> np.ndarray:
    return reference_fk(walked.skeleton, walked.motion.params)


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) frame of every run of True."""
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return list(zip(np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0] - 1, strict=True))


def ankle(walked: W.Walk, joints: np.ndarray, side: str) -> np.ndarray:
    return joints[:, walked.skeleton.joint_index(f"{side}Foot"), :3, 3]


def test_ik_meets_the_hips_and_feet_targets(walked, joints):
    assert walked.ik.converged.all()
    assert walked.ik.position_error.max() < 1e-6
    assert walked.ik.orientation_error.max() < 1e-6
    for name, target in walked.targets.items():
        np.testing.assert_allclose(joints[:, walked.skeleton.joint_index(name)], target, atol=1e-6)
    sk = walked.skeleton
    assert (walked.motion.params >= sk.lower - 1e-12).all()
    assert (walked.motion.params <= sk.upper + 1e-12).all()
    # the knees bend the natural way (negative about z), never straight through
    for side in ("Left", "Right"):
        assert (walked.motion.params[:, sk.param_index(f"{side}Leg.angle")] < 0).all()


def test_feet_alternate_and_a_planted_foot_stays_put(walked, joints):
    planted = {s: ankle(walked, joints, s)[:, 1] < ANKLE_HEIGHT + 1e-6 for s in ("Left", "Right")}
    assert (planted["Left"] | planted["Right"]).all()  # a walk: never both feet in the air
    swings = sorted((a, side) for side in planted for a, _ in runs(~planted[side]))
    sides = [side for _, side in swings]
    assert len(sides) >= 7  # four cycles: about eight steps
    assert all(a != b for a, b in itertools.pairwise(sides))  # left, right, left, right ...
    for side, mask in planted.items():
        p = ankle(walked, joints, side)
        for a, b in runs(mask):
            np.testing.assert_allclose(
                p[a : b + 1], np.broadcast_to(p[a], (b - a + 1, 3)), atol=1e-6
            )
        # on the ground for STANCE of the time, in the air for the rest
        assert mask.mean() == pytest.approx(STANCE, abs=0.05)
        assert (p[~mask, 1] > ANKLE_HEIGHT).all()


def test_the_figure_walks_on_at_its_speed(walked, joints):
    hips = joints[:, walked.skeleton.joint_index("Hips"), :3, 3]
    np.testing.assert_allclose(hips[:, 0], SPEED * walked.times, atol=1e-6)
    assert hips[:, 1].min() > 0.9 and hips[:, 1].max() < 1.1


def test_arms_swing_against_the_legs(walked, joints):
    sk = walked.skeleton
    hips = joints[:, sk.joint_index("Hips"), :3, 3]
    for side in ("Left", "Right"):
        hand = joints[:, sk.joint_index(f"{side}Hand"), 0, 3] - hips[:, 0]
        foot = ankle(walked, joints, side)[:, 0] - hips[:, 0]
        assert np.corrcoef(hand, foot)[0, 1] < -0.8


def test_mp4(tmp_path, read_video):
    frames, count = read_video(write_walk(tmp_path / "w.mp4", size=(64, 48), fps=6))
    assert count == len(frames) == int(DURATION * 6 + 1e-9) + 1
    assert frames[0].shape == (48, 64, 3)
    assert frames[0].astype(float).std() > 10
