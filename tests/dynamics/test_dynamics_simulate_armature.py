"""Armature (rotor inertia on the mass matrix's diagonal) in simulation: against SciPy's
ODE solution of (M + diag a) p̈ = -b(p, ṗ), the energy it adds kept, its effect gone as it
goes to 0; the compiled solves against NumPy's."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import animkit.dynamics as dyn
from animkit.dynamics import simulate_linalg as la
from animkit.errors import InputError
from tests.dynamics.simulate_figures import floating_figure, pendulum_chain

P0 = np.array([1.0, 0.3, -0.2, 0.4, 0.5])
PD0 = np.array([0.0, 1.0, 0.0, -0.5, 1.0])
ARMATURE = np.array([0.05, 0.01, 0.02, 0.005, 0.01])


def _ode(sk, armature, duration, times):
    def rhs(t, y):
        p, pd = y[: sk.dof], y[sk.dof :]
        m = dyn.mass_matrix(sk, p) + np.diag(armature)
        return np.concatenate([pd, np.linalg.solve(m, -dyn.bias_forces(sk, p, pd))])

    y0 = np.concatenate([P0, PD0])
    sol = solve_ivp(rhs, (0, duration), y0, t_eval=times, rtol=1e-11, atol=1e-12, method="DOP853")
    return sol.y[: sk.dof].T


def test_a_chain_with_armature_follows_scipy_s_ode_solution() -> None:
    sk = pendulum_chain()
    motion = dyn.simulate(sk, P0, PD0, 0.5, dt=5e-4, armature=ARMATURE)
    expected = _ode(sk, ARMATURE, 0.5, motion.times)
    np.testing.assert_allclose(motion.params, expected, rtol=0, atol=2e-5)
    free = _ode(sk, np.zeros(5), 0.5, motion.times)
    assert np.abs(free - expected).max() > 0.01  # the armature matters at this size


def test_the_energy_with_the_rotors_is_kept() -> None:
    """½ Σ a ṗ² joins the kinetic energy; the sum is kept to 1e-6 at dt = 1e-4."""
    sk = pendulum_chain()
    motion = dyn.simulate(sk, P0, PD0, 1.0, dt=1e-4, armature=ARMATURE)
    kinetic, potential = dyn.energy(sk, motion.params, motion.velocities)
    kinetic = kinetic + 0.5 * (ARMATURE * motion.velocities**2).sum(axis=1)
    total = kinetic + potential
    assert np.abs(total - total[0]).max() < 1e-6 * kinetic.max()


def test_the_armature_s_effect_vanishes_as_it_goes_to_zero() -> None:
    sk = pendulum_chain()
    plain = dyn.simulate(sk, P0, PD0, 0.5, dt=1e-3).params
    gaps = []
    for scale in (1e-1, 1e-2, 1e-3):
        with_rotors = dyn.simulate(sk, P0, PD0, 0.5, dt=1e-3, armature=scale * ARMATURE)
        gaps.append(np.abs(with_rotors.params - plain).max())
    assert gaps[0] > 1e-3
    assert gaps[1] < 0.2 * gaps[0] and gaps[2] < 0.2 * gaps[1]  # linear in the armature
    zero = dyn.simulate(sk, P0, PD0, 0.5, dt=1e-3, armature=0.0).params
    np.testing.assert_array_equal(zero, plain)


def test_one_number_leaves_a_free_root_alone_and_momentum_is_kept() -> None:
    """A number is armature on the joints inside the figure, not on its free root: the
    figure's momentum in flight holds as without it."""
    sk = floating_figure()
    p0 = np.array([0, 0, 1.0, 0.1, 0.2, -0.1, 0.3, 0.2, -0.4, 0.1])
    pd0 = np.array([0.5, -0.2, 2.0, 3.0, -2.5, 4.0, 2.0, -1.0, 0.5, 1.5])
    motion = dyn.simulate(sk, p0, pd0, 0.3, dt=1e-3, gravity=(0, 0, 0), armature=0.02)
    h = dyn.centroidal_momentum(sk, motion.params, motion.velocities)
    np.testing.assert_allclose(h, np.broadcast_to(h[0], h.shape), rtol=0,
                               atol=1e-10 * np.abs(h).max())  # fmt: skip
    plain = dyn.simulate(sk, p0, pd0, 0.3, dt=1e-3, gravity=(0, 0, 0))
    assert np.abs(motion.params[:, 6:] - plain.params[:, 6:]).max() > 1e-3


def test_joint_armature_is_scaled_to_the_segments() -> None:
    sk = pendulum_chain()
    arm = dyn.joint_armature(sk, fraction=0.1)
    diag = np.diagonal(dyn.mass_matrix(sk, sk.rest))
    np.testing.assert_allclose(arm, 0.1 * diag)
    sk = floating_figure()
    arm = dyn.joint_armature(sk)
    assert (arm[:6] == 0).all() and (arm[6:] > 0).all()


def test_bad_armature_and_damping_are_refused() -> None:
    sk = pendulum_chain()
    with pytest.raises(InputError, match="armature: expected a number >= 0 or 5"):
        dyn.simulate(sk, P0, PD0, 0.1, armature=[0.1, 0.2])
    with pytest.raises(InputError, match="armature"):
        dyn.simulate(sk, P0, PD0, 0.1, armature=-1.0)
    with pytest.raises(InputError, match="damping"):
        dyn.simulate(sk, P0, PD0, 0.1, damping=[0, 0, 0, 0, np.nan])
    with pytest.raises(InputError, match="fraction"):
        dyn.joint_armature(sk, fraction=-1.0)


def test_the_compiled_solves_equal_numpy_s(rng: np.random.Generator) -> None:
    for n in (1, 5, 40):
        a = rng.normal(size=(n, n))
        spd = a @ a.T + n * np.eye(n)
        low = la.cholesky(spd)
        np.testing.assert_allclose(low, np.linalg.cholesky(spd), rtol=0, atol=1e-12 * n)
        b = rng.normal(size=(n, 3))
        np.testing.assert_allclose(la.cho_solve(low, b), np.linalg.solve(spd, b), atol=1e-12)
        np.testing.assert_allclose(la.cho_solve(low, b[:, 0]), np.linalg.solve(spd, b[:, 0]),
                                   atol=1e-12)  # fmt: skip
        g = rng.normal(size=(7, n))
        d, minv_gt = la.delassus(low, g)
        np.testing.assert_allclose(minv_gt, np.linalg.solve(spd, g.T), atol=1e-12)
        np.testing.assert_allclose(d, g @ np.linalg.solve(spd, g.T), atol=1e-11)
        np.testing.assert_allclose(la.lu_solve(a, b[:, 0]), np.linalg.solve(a, b[:, 0]),
                                   rtol=1e-9, atol=1e-9)  # fmt: skip
    with pytest.raises(np.linalg.LinAlgError):
        la.cholesky(np.diag([1.0, -1.0]))
    with pytest.raises(np.linalg.LinAlgError):
        la.lu_solve(np.zeros((2, 2)), np.ones(2))
