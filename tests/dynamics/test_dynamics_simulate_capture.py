"""Simulation of a real capture figure on the ground (96 parameters, light fingers and
toes touching it), its long fall to rest with armature, and the refusal of a diverged
step."""

from __future__ import annotations

import numpy as np
import pytest

import animkit.dynamics as dyn
from animkit.errors import InputError
from tests.dynamics.simulate_figures import block, capture


def test_a_capture_figure_falls_onto_the_ground_at_one_step_per_frame() -> None:
    """Every joint a contact point, its lowest 5 mm above the ground at the start: at one
    step per 1/240 s the fall stays bounded and out of the ground, and agrees with the
    same fall at 16 steps per frame. Without armature the light Euler-angle wrists spin up
    to a singular pose soon after (about 0.25 s at one step per frame: the mass matrix is
    then refused as singular); the long fall to rest is the armature test below."""
    sk, p0, pd0 = capture()
    floor = dyn.Ground(friction=0.8)
    one = dyn.simulate(sk, p0, pd0, 0.2, contacts=floor, damping=0.1)
    fine = dyn.simulate(sk, p0, pd0, 0.2, contacts=floor, damping=0.1, substeps=16)
    assert np.isfinite(one.params).all() and np.isfinite(one.velocities).all()
    travel = np.linalg.norm(one.params[:, :3] - p0[:3], axis=1)  # Hips.tx, ty, tz
    assert travel.max() < 2 * sk.characteristic_length
    heights = one.positions()[..., 1]
    assert heights.min() > -5e-3
    assert one.params[-1, 1] < p0[1] - 0.1  # it falls
    np.testing.assert_allclose(one.params[-1, :3], fine.params[-1, :3], atol=0.02)


def test_a_capture_ragdoll_falls_lands_and_comes_to_rest() -> None:
    """The capture figure's Euler-angle wrists and fingers (mass-matrix diagonals down to
    8e-5 kg m²) spin up to gimbal lock within 0.3 s of a fall without armature; with
    :func:`dyn.joint_armature` (a tenth of each segment's inertia at the start) it falls
    2 s onto the ground, every joint a contact point, and comes to rest: the kinetic energy
    below 2 % of its peak, no joint more than 5 mm in the ground, and the same end state at
    1, 2 and 4 steps per frame (the centre of mass and the hips within 10 cm: the tumble is
    chaotic, its rest pose close)."""
    sk, p0, pd0 = capture()
    armature = dyn.joint_armature(sk, pose=p0)
    floor = dyn.Ground(friction=0.8)
    ends = []
    for substeps in (1, 2, 4):
        motion = dyn.simulate(sk, p0, pd0, 2.0, contacts=floor, damping=0.1,
                              armature=armature, substeps=substeps)  # fmt: skip
        assert np.isfinite(motion.params).all()
        assert motion.positions()[..., 1].min() > -5e-3
        kinetic, _ = dyn.energy(sk, motion.params, motion.velocities)
        assert kinetic[-1] < 0.02 * kinetic.max()
        assert motion.params[-1, 1] < p0[1] - 0.5  # it fell (the hips lie on the ground)
        ends.append((dyn.center_of_mass(sk, motion.params[-1]), motion.params[-1, :3]))
    for com, hips in ends[1:]:
        np.testing.assert_allclose(com, ends[0][0], atol=0.1)
        np.testing.assert_allclose(hips, ends[0][1], atol=0.1)


def test_a_step_that_moves_more_than_the_figure_s_size_is_refused() -> None:
    sk = block()
    # one step of 1 s falls 4.9 m, five times the figure's size (1 m for a point mass)
    with pytest.raises(InputError, match=r"step 1 .*'block\.tz'.*substeps"):
        dyn.simulate(sk, [0, 0, 0], [0, 0, 0], 3.0, dt=1.0)
    fine = dyn.simulate(sk, [0, 0, 0], [0, 0, 0], 3.0, dt=1.0, substeps=64)
    assert abs(fine.params[-1, 2] + 0.5 * 9.81 * 9.0) < 0.5
