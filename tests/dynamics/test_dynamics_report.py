"""Torques and energies along a motion: a simulated motion's own torques come back."""

from __future__ import annotations

import numpy as np
from PIL import Image

import animkit.dynamics as dyn
from animkit.skeleton import Motion
from tests.dynamics.test_dynamics_simulate import _pendulum_chain


def test_the_torques_that_drove_a_simulation_come_back(tmp_path) -> None:
    sk = _pendulum_chain()
    p0, pd0 = np.array([1.0, 0.3, -0.2, 0.4, 0.5]), np.zeros(5)
    drive = np.array([2.0, -0.5, 0.3, 0.2, -0.1])
    motion = dyn.simulate(sk, p0, pd0, 1.0, dt=1e-3, tau=drive)
    report = dyn.motion_dynamics(motion)
    scale = np.abs(dyn.inverse_dynamics(sk, motion.params, 0 * pd0, 0 * pd0)).max()
    inner = slice(50, -50)  # away from the spline's natural ends
    np.testing.assert_allclose(report.torques[inner], np.broadcast_to(drive, (901, 5)),
                               atol=1e-4 * scale)  # fmt: skip
    # and a plain Motion (no velocities) differentiates its frames
    plain = dyn.motion_dynamics(Motion(sk, motion.params, motion.frame_time))
    np.testing.assert_allclose(plain.torques[inner], report.torques[inner], atol=1e-3 * scale)
    out = tmp_path / "torques.png"
    dyn.save_dynamics_plot(motion, out, params=3)
    with Image.open(out) as image:
        assert image.size == (800, 600)
        assert np.asarray(image.convert("L"), dtype=float).std() > 5
