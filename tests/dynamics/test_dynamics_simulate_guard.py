"""The step guard's energy test reuses what the steps computed: one centre of mass per
state and one force evaluation per step end, with the motion unchanged."""

from __future__ import annotations

import sys

import numpy as np

import animkit.dynamics as dyn
from tests.dynamics.simulate_figures import pendulum_chain

_SYSTEM = sys.modules["animkit.dynamics.simulate_system"]


def _run(monkeypatch, remember: bool) -> tuple[np.ndarray, int, int]:
    sk = pendulum_chain()
    coms, forces = [0], [0]
    plain_com = _SYSTEM.center_of_mass

    def com(sk_, p):
        coms[0] += 1
        return plain_com(sk_, p)

    def tau(t, p, pd):
        forces[0] += 1
        return 0.3 * np.sin(t) * np.ones(5)

    monkeypatch.setattr(_SYSTEM, "center_of_mass", com)
    if not remember:  # the guard as it was: every energy and force evaluated anew
        monkeypatch.setattr(_SYSTEM.System, "energy", lambda self, p, m, pd: float(
            0.5 * m @ pd - self.total_mass * (com(self.sk, p) @ self.gravity[0])))  # fmt: skip
        monkeypatch.setattr(_SYSTEM, "torque", _SYSTEM.torque_function)
        monkeypatch.setattr(
            sys.modules["animkit.dynamics.simulate"], "torque", _SYSTEM.torque_function
        )
    p0, pd0 = np.array([1.0, 0.3, -0.2, 0.4, 0.5]), np.array([0.0, 1.0, 0.0, -0.5, 1.0])
    motion = dyn.simulate(sk, p0, pd0, 0.25, dt=1e-2, tau=tau, damping=0.1)
    monkeypatch.undo()
    return motion.params, coms[0], forces[0]


def test_the_guard_reuses_the_energy_and_force_of_each_step(monkeypatch) -> None:
    fresh, coms_before, forces_before = _run(monkeypatch, remember=False)
    kept, coms, forces = _run(monkeypatch, remember=True)
    np.testing.assert_array_equal(kept, fresh)
    steps = fresh.shape[0] - 1
    assert coms_before == 2 * steps and coms == steps + 1
    assert forces_before == 3 * steps and forces == 2 * steps
