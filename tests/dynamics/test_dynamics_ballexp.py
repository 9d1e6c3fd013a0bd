"""Exp-map ball joints (BallExp) in the dynamics: the generalized velocity is ṙ, the rate of
the rotation vector, and τ is conjugate to it. Checked against finite differences of the
kinematics (the centre of mass), Lagrange's equations built from finite differences of the
energy and the mass matrix, the energy balance of a passive figure, ABA(RNEA) = p̈, and
Pinocchio's spherical (quaternion) joint through the body angular velocity ω = J_r(r) ṙ."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import animkit.dynamics as dyn
from animkit.errors import InputError
from animkit.skeleton import BallExp, Free, Revolute, SkeletonBuilder


def _body(rng: np.random.Generator) -> dyn.Body:
    a = rng.uniform(0.5, 1.5, 3)
    r, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return dyn.Body(rng.uniform(0.5, 3.0), rng.normal(scale=0.2, size=3), r @ np.diag(a) @ r.T)


def _figure():
    rng = np.random.default_rng(3)
    sk = (
        SkeletonBuilder()
        .add("root", Free("XZY"), offset=(0.1, 0.2, 0.9))
        .add("shoulder", BallExp(), parent="root", offset=(0.2, 0.1, 0.3))
        .add("elbow", Revolute((0.3, -0.5, 0.8)), parent="shoulder", offset=(0.3, 0, 0))
        .add("wrist", BallExp(), parent="elbow", offset=(0.0, 0.2, 0.1))
        .build()
    )
    return sk.with_bodies(dyn.Bodies({name: _body(rng) for name in sk.names}))


FIGURE = _figure()
EYE = np.eye(FIGURE.dof)
EPS = 1e-6


def _states():
    rng = np.random.default_rng(4)
    n = 4
    p = rng.uniform(-1.2, 1.2, (n, FIGURE.dof))
    p[0, 6:9] = (1e-3, -2e-3, 5e-4)  # the series branch of the exp-map coefficients
    p[1, 10:13] = (2.0, -1.5, 1.0)  # a turn of over 150 degrees
    return p, rng.normal(size=(n, FIGURE.dof)), rng.normal(size=(n, FIGURE.dof))


def _partials(f, p):
    return np.stack([(f(p + EPS * e) - f(p - EPS * e)) / (2 * EPS) for e in EYE], axis=-1)


def test_the_motion_subspaces_are_the_kinematics_derivatives() -> None:
    p, _, _ = _states()
    fd = _partials(lambda x: dyn.center_of_mass(FIGURE, x), p)
    np.testing.assert_allclose(dyn.com_jacobian(FIGURE, p), fd, atol=1e-8)


def test_inverse_dynamics_satisfy_lagranges_equations() -> None:
    """τ = d/dt (M ṗ) - ∂T/∂p + ∂V/∂p along p + ṗ t + p̈ t²/2."""
    p, pd, pdd = _states()

    def momentum(t: float):
        m = dyn.mass_matrix(FIGURE, p + pd * t + 0.5 * pdd * t * t)
        return np.einsum("nab,nb->na", m, pd + pdd * t)

    h = 1e-5
    rate = (momentum(h) - momentum(-h)) / (2 * h)
    d_kinetic = _partials(lambda x: dyn.energy(FIGURE, x, pd)[0], p)
    d_potential = _partials(lambda x: dyn.energy(FIGURE, x, np.zeros_like(x))[1], p)
    tau = dyn.inverse_dynamics(FIGURE, p, pd, pdd)
    np.testing.assert_allclose(tau, rate - d_kinetic + d_potential, atol=1e-7 * np.abs(tau).max())


def test_a_passive_figure_keeps_its_energy_and_aba_inverts_rnea() -> None:
    p, pd, pdd = _states()
    free = dyn.forward_dynamics(FIGURE, p, pd, np.zeros_like(p))
    np.testing.assert_allclose(dyn.inverse_dynamics(FIGURE, p, pd, free), 0.0, atol=1e-10)

    def total(t: float):
        kinetic, potential = dyn.energy(FIGURE, p + pd * t + 0.5 * free * t * t, pd + free * t)
        return kinetic + potential

    h = 1e-5
    power = (total(h) - total(-h)) / (2 * h)
    scale = np.abs(dyn.energy(FIGURE, p, pd)[0]).max()
    np.testing.assert_allclose(power, 0.0, atol=1e-7 * scale)
    tau = dyn.inverse_dynamics(FIGURE, p, pd, pdd)
    for method in ("aba", "crba"):
        back = dyn.forward_dynamics(FIGURE, p, pd, tau, method=method)
        np.testing.assert_allclose(back, pdd, atol=1e-10)


def _right_jacobian(r):
    t = np.linalg.norm(r)
    k = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    b = (1 - np.cos(t)) / t**2
    c = (t - np.sin(t)) / t**3
    return np.eye(3) - b * k + c * k @ k


def test_against_pinocchios_spherical_joint() -> None:
    """A pendulum on a BallExp joint and a hinge: M_animkit = Gᵀ M_pin G and τ_animkit =
    Gᵀ τ_pin(q, G ṙ, G r̈ + Ġ ṙ) with G = diag(J_r(r), 1), ω_body = J_r(r) ṙ."""
    rng = np.random.default_rng(8)
    bodies = [_body(rng), _body(rng)]
    sk = (
        SkeletonBuilder()
        .add("ball", BallExp(), offset=(0.1, 0.0, 0.5))
        .add("hinge", Revolute((0, 0, 1)), parent="ball", offset=(0.4, 0.1, 0))
        .build()
    )
    sk = sk.with_bodies(dyn.Bodies({"ball": bodies[0], "hinge": bodies[1]}))
    model = pin.Model()
    ball = model.addJoint(
        0, pin.JointModelSpherical(), pin.SE3(np.eye(3), np.array([0.1, 0.0, 0.5])), "ball"
    )
    hinge = model.addJoint(
        ball, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([0.4, 0.1, 0.0])), "hinge"
    )
    for jid, body in ((ball, bodies[0]), (hinge, bodies[1])):
        model.appendBodyToJoint(
            jid, pin.Inertia(body.mass, body.com, body.inertia), pin.SE3.Identity()
        )
    model.gravity.linear = dyn.gravity_vector(sk)
    data = model.createData()
    for _ in range(3):
        p, pd, pdd = rng.uniform(-1.5, 1.5, 4), rng.normal(size=4), rng.normal(size=4)
        r = p[:3]
        x, y, z, w = _xyzw(r)
        q = np.array([x, y, z, w, p[3]])
        g = np.eye(4)
        g[:3, :3] = _right_jacobian(r)
        h = 1e-6
        g_dot = np.zeros((4, 4))
        g_dot[:3, :3] = (_right_jacobian(r + h * pd[:3]) - _right_jacobian(r - h * pd[:3])) / (
            2 * h
        )
        m_pin = pin.crba(model, data, q)
        m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
        np.testing.assert_allclose(dyn.mass_matrix(sk, p), g.T @ m_pin @ g, atol=1e-12)
        tau_pin = pin.rnea(model, data, q, g @ pd, g @ pdd + g_dot @ pd)
        np.testing.assert_allclose(dyn.inverse_dynamics(sk, p, pd, pdd), g.T @ tau_pin, atol=1e-8)


def _xyzw(r):
    t = np.linalg.norm(r)
    return (*(np.sin(t / 2) * r / t), np.cos(t / 2))


def test_derivatives_and_simulation_refuse_a_ballexp_joint() -> None:
    p = np.zeros(FIGURE.dof)
    with pytest.raises(InputError, match="joint 'shoulder' is an exp-map"):
        dyn.inverse_dynamics_derivatives(FIGURE, p, p, p)
    with pytest.raises(InputError, match="joint 'shoulder' is an exp-map"):
        dyn.simulate(FIGURE, p, p, 0.1)
