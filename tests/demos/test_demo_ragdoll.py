"""The ragdoll: it leaves the ledge, lands on the ground without sinking in, keeps its
joints inside their limits and settles."""

from __future__ import annotations

import numpy as np
import pytest

import animkit.dynamics as dyn
from animkit.demos.ragdoll import LEDGE_HEIGHT, Ragdoll, ragdoll


@pytest.fixture(scope="module")
def fallen() -> Ragdoll:
    return ragdoll(fps=24.0, duration=1.5)


def test_it_falls_off_the_ledge_and_lands(fallen: Ragdoll) -> None:
    heights = fallen.positions[..., 1]
    assert heights[0].min() == pytest.approx(LEDGE_HEIGHT, abs=1e-9)  # toes on the ledge
    assert heights.min() > -2e-3  # no point sinks into the ground beyond a tolerance
    hips = fallen.positions[:, fallen.skeleton.joint_index("Hips")]
    assert hips[-1, 0] > 1.0  # pushed forward off the edge
    assert hips[-1, 1] < 0.4  # lying on the ground
    assert heights[-1].min() < 1e-2


def test_joints_stay_inside_their_limits(fallen: Ragdoll) -> None:
    sk = fallen.skeleton
    p = fallen.motion.params
    assert np.isfinite(p).all()
    # one-sided limits, met to within 0.3 degrees through the hardest impact
    assert (p >= sk.lower - 5e-3).all() and (p <= sk.upper + 5e-3).all()


def test_it_comes_to_rest_and_loses_energy_on_landing(fallen: Ragdoll) -> None:
    sk = fallen.skeleton
    kinetic, potential = dyn.energy(sk, fallen.motion.params, fallen.motion.velocities,
                                    gravity=(0, -9.81, 0))  # fmt: skip
    total = kinetic + potential
    assert total[-1] < 0.1 * total[0]  # the landing (friction, no bounce) takes it
    assert kinetic[-1] < 0.05 * kinetic.max()
