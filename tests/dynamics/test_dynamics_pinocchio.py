"""RNEA, CRBA, ABA and the RNEA derivatives against Pinocchio on the fixed-base robots of
example-robot-data, at random states; parameters matched to Pinocchio's joints by name."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import animkit.dynamics as dyn
from animkit.errors import InputError
from tests.dynamics.pinocchio_map import ROBOTS, PinocchioTwin, random_states, robot_path

RTOL = 1e-10


def _rel(got: np.ndarray, expected: np.ndarray) -> float:
    return float(np.abs(got - expected).max() / max(np.abs(expected).max(), 1e-300))


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def robot(request: pytest.FixtureRequest):
    path = robot_path(request.param)
    sk = dyn.load_urdf_with_bodies(path)
    return request.param, sk, PinocchioTwin(sk, path)


def test_inverse_dynamics_agrees_with_pinocchio(robot) -> None:
    name, sk, twin = robot
    p, pd, pdd = random_states(sk, 12, seed=len(name))
    tau = dyn.inverse_dynamics(sk, p, pd, pdd)  # one batched call
    expected = np.array([twin.rnea(*s) for s in zip(p, pd, pdd, strict=True)])
    assert tau.shape == (12, sk.dof)
    assert _rel(tau, expected) < RTOL
    # gravity alone, and an explicit gravity vector equal to the default
    zero = np.zeros(sk.dof)
    np.testing.assert_allclose(
        dyn.inverse_dynamics(sk, p[0], zero, zero, gravity=(0, 0, -9.81)),
        twin.rnea(p[0], zero, zero),
        rtol=0,
        atol=RTOL * np.abs(expected).max(),
    )


def test_mass_matrix_agrees_with_pinocchio_and_is_spd(robot) -> None:
    name, sk, twin = robot
    p, _, _ = random_states(sk, 8, seed=len(name) + 1)
    m = dyn.mass_matrix(sk, p)
    expected = np.array([twin.crba(q) for q in p])
    assert _rel(m, expected) < RTOL
    np.testing.assert_array_equal(m, np.swapaxes(m, -1, -2))
    assert np.linalg.eigvalsh(m).min() > 0.0


def test_forward_dynamics_agrees_with_pinocchio_and_inverts_rnea(robot) -> None:
    name, sk, twin = robot
    p, pd, pdd = random_states(sk, 8, seed=len(name) + 2)
    tau = dyn.inverse_dynamics(sk, p, pd, pdd)
    got = dyn.forward_dynamics(sk, p, pd, tau)
    assert _rel(got, pdd) < RTOL
    if twin.model.nv == sk.dof:  # no mimic joints: Pinocchio's ABA on the same system
        expected = np.array([twin.aba(*s) for s in zip(p, pd, tau, strict=True)])
        assert _rel(got, expected) < RTOL
    if not dyn.algorithms.compiled(sk).one_node_per_param:
        with pytest.raises(InputError, match="mimic"):
            dyn.forward_dynamics(sk, p, pd, tau, method="aba")
    np.testing.assert_allclose(dyn.forward_dynamics(sk, p, pd, tau, method="crba"), got, atol=1e-9)


def test_rnea_derivatives_agree_with_pinocchio(robot) -> None:
    name, sk, twin = robot
    p, pd, pdd = random_states(sk, 4, seed=len(name) + 3)
    dp, dpd = dyn.inverse_dynamics_derivatives(sk, p, pd, pdd)
    for n in range(4):
        exp_p, exp_pd = twin.rnea_derivatives(p[n], pd[n], pdd[n])
        assert _rel(dp[n], exp_p) < RTOL
        assert _rel(dpd[n], exp_pd) < RTOL


def test_whole_figure_quantities_agree_with_pinocchio(robot) -> None:
    """Pinocchio leaves out the base link (its universe body), which animkit counts: its
    figures are compared after adding that body back."""
    name, sk, twin = robot
    base = twin.model.inertias[0]
    m0, c0 = base.mass, np.array(base.lever)
    total = dyn.total_mass(sk)
    moving = total - m0
    np.testing.assert_allclose(moving, sum(i.mass for i in twin.model.inertias[1:]), rtol=1e-14)
    p, pd, _ = random_states(sk, 4, seed=len(name) + 4)
    com = dyn.center_of_mass(sk, p)
    jc = dyn.com_jacobian(sk, p)
    h = dyn.centroidal_momentum(sk, p, pd)
    kinetic, potential = dyn.energy(sk, p, pd)
    for n in range(4):
        q, v = twin.q(p[n]), twin.g @ pd[n]
        c_pin = pin.centerOfMass(twin.model, twin.data, q).copy()
        np.testing.assert_allclose(com[n], (moving * c_pin + m0 * c0) / total, atol=1e-12)
        jc_pin = pin.jacobianCenterOfMass(twin.model, twin.data, q) @ twin.g
        np.testing.assert_allclose(jc[n], moving / total * jc_pin, atol=1e-12)
        hg = pin.computeCentroidalMomentum(twin.model, twin.data, q, v)
        linear = np.array(hg.linear)
        angular = np.array(hg.angular) + np.cross(c_pin - com[n], linear)
        np.testing.assert_allclose(h[n], np.r_[linear, angular], atol=1e-11)
        np.testing.assert_allclose(
            kinetic[n], pin.computeKineticEnergy(twin.model, twin.data, q, v), rtol=1e-12
        )
        pin_potential = pin.computePotentialEnergy(twin.model, twin.data, q)
        np.testing.assert_allclose(potential[n], pin_potential + m0 * 9.81 * c0[2], atol=1e-10)
