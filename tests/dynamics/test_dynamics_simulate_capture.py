"""Simulation of a real capture figure on the ground (96 parameters, light fingers and
toes touching it), and the refusal of a diverged step."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import animkit as ak
import animkit.dynamics as dyn
from animkit.errors import InputError
from animkit.skeleton import Prismatic, SkeletonBuilder
from animkit.skeleton.frames import with_frame

_SCENE = Path(__file__).resolve().parents[2] / "examples" / "scenes" / "mocap.bvh"


def _capture():
    motion = ak.io.load_bvh(str(_SCENE), scale=0.056, unit="m")
    sk = motion.skeleton.with_bodies(dyn.anthropometric(motion.skeleton, total_mass=70.0))
    pd = np.gradient(motion.params, motion.frame_time, axis=0)
    return sk, motion.params[0], pd[0]


def test_a_capture_figure_falls_onto_the_ground_at_one_step_per_frame() -> None:
    """Every joint a contact point, its lowest 5 mm above the ground at the start: at one
    step per 1/240 s the fall stays bounded and out of the ground, and agrees with the
    same fall at 16 steps per frame."""
    sk, p0, pd0 = _capture()
    floor = dyn.Ground(friction=0.8)
    one = dyn.simulate(sk, p0, pd0, 0.25, contacts=floor, damping=0.1)
    fine = dyn.simulate(sk, p0, pd0, 0.25, contacts=floor, damping=0.1, substeps=16)
    assert np.isfinite(one.params).all() and np.isfinite(one.velocities).all()
    travel = np.linalg.norm(one.params[:, :3] - p0[:3], axis=1)  # Hips.tx, ty, tz
    assert travel.max() < 2 * sk.characteristic_length
    heights = one.positions()[..., 1]
    assert heights.min() > -5e-3
    assert one.params[-1, 1] < p0[1] - 0.1  # it falls
    np.testing.assert_allclose(one.params[-1, :3], fine.params[-1, :3], atol=0.02)


def _block():
    sk = (
        SkeletonBuilder()
        .add("x", Prismatic((1, 0, 0)))
        .add("y", Prismatic((0, 1, 0)), parent="x")
        .add("block", Prismatic((0, 0, 1)), parent="y")
        .build()
    )
    sk = with_frame(sk, up_axis="z")
    return sk.with_bodies(dyn.Bodies({"block": dyn.Body(2.0, (0, 0, 0), (0.1, 0.1, 0.1))}))


def test_a_step_that_moves_more_than_the_figure_s_size_is_refused() -> None:
    sk = _block()
    # one step of 1 s falls 4.9 m, five times the figure's size (1 m for a point mass)
    with pytest.raises(InputError, match=r"step 1 .*'block\.tz'.*substeps"):
        dyn.simulate(sk, [0, 0, 0], [0, 0, 0], 3.0, dt=1.0)
    fine = dyn.simulate(sk, [0, 0, 0], [0, 0, 0], 3.0, dt=1.0, substeps=64)
    assert abs(fine.params[-1, 2] + 0.5 * 9.81 * 9.0) < 0.5
