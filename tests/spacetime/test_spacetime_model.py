"""The planar dynamics against Pinocchio and finite differences."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from animkit.spacetime.luxo import luxo_bodies, luxo_skeleton
from animkit.spacetime.model import PlanarModel
from tests.fd import central_difference


def _pinocchio_luxo(bodies):
    model = pin.Model()
    root = 0
    for j, joint in enumerate([pin.JointModelPX(), pin.JointModelPZ(), pin.JointModelRY()]):
        root = model.addJoint(root, joint, pin.SE3.Identity(), f"root{j}")
    offsets = {"lower": 0.04, "upper": 0.25, "head": 0.25}
    ids = {"base": root}
    parent = root
    for name, dz in offsets.items():
        place = pin.SE3(np.eye(3), np.array([0.0, 0.0, dz]))
        parent = model.addJoint(parent, pin.JointModelRY(), place, name)
        ids[name] = parent
    for name, b in bodies.items():
        inertia = np.diag([1e-3, b.inertia, 1e-3])
        body = pin.Inertia(b.mass, np.array(b.com), inertia)
        model.appendBodyToJoint(ids[name], body, pin.SE3.Identity())
    return model


@pytest.fixture(scope="module")
def luxo():
    bodies = luxo_bodies(1.3)
    return PlanarModel(luxo_skeleton(), bodies), _pinocchio_luxo(bodies)


def _states(n=5, seed=3):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, 6)), rng.normal(size=(n, 6)), rng.normal(size=(n, 6))


def test_inverse_dynamics_and_derivatives_match_pinocchio(luxo):
    model, pm = luxo
    data = pm.createData()
    p, v, a = _states()
    tau, d_p, d_v, mass = model.inverse_dynamics_derivatives(p, v, a)
    for i in range(len(p)):
        np.testing.assert_allclose(tau[i], pin.rnea(pm, data, p[i], v[i], a[i]), atol=1e-12)
        dq, dv, da = pin.computeRNEADerivatives(pm, data, p[i], v[i], a[i])
        np.testing.assert_allclose(d_p[i], dq, atol=1e-11)
        np.testing.assert_allclose(d_v[i], dv, atol=1e-11)
        np.testing.assert_allclose(mass[i], np.triu(da) + np.triu(da, 1).T, atol=1e-12)


def test_energy_and_momentum_match_pinocchio(luxo):
    model, pm = luxo
    data = pm.createData()
    p, v, _ = _states(seed=5)
    for i in range(len(p)):
        ke = pin.computeKineticEnergy(pm, data, p[i], v[i])
        np.testing.assert_allclose(model.kinetic_energy(p[i], v[i]), ke, rtol=1e-12)
        com = pin.centerOfMass(pm, data, p[i], v[i])
        np.testing.assert_allclose(model.center_of_mass(p[i]), com[[0, 2]], atol=1e-13)
        np.testing.assert_allclose(model.com_velocity(p[i], v[i]), data.vcom[0][[0, 2]], atol=1e-12)
        hg = pin.computeCentroidalMomentum(pm, data, p[i], v[i])
        np.testing.assert_allclose(model.angular_momentum(p[i], v[i]), hg.angular[1], atol=1e-12)


def test_points_follow_the_skeleton(luxo):
    model, _ = luxo
    sk = model.skeleton
    p, _, _ = _states(seed=7)
    pts = model.point_set(["base", "lower", "upper", "head"], np.zeros((4, 2)))
    np.testing.assert_allclose(pts.positions(p), sk.fk(p)[..., :3, 3][..., [0, 2]], atol=1e-14)
    off = np.array([[0.1, 0.0, 0.02], [0.0, 0.0, 0.1], [0.03, 0.0, 0.0], [0.12, 0.0, -0.06]])
    world = np.einsum("...jab,jb->...ja", sk.fk(p), np.c_[off, np.ones(4)])[..., [0, 2]]
    np.testing.assert_allclose(model.point_set(sk.joint_names, off).positions(p), world, atol=1e-14)


def test_point_derivatives_by_differences(luxo):
    model, _ = luxo
    pts = model.point_set(["head", "base"], [(0.12, 0.0, -0.06), (0.1, 0.0, 0.0)])
    p, v, a = _states(n=3, seed=11)
    _, jac = pts.jacobians(p)
    np.testing.assert_allclose(jac, central_difference(pts.positions, p), atol=1e-8)
    vel, vel_p, vel_v = pts.velocity_jacobians(p, v)
    np.testing.assert_allclose(vel, pts.velocities(p, v), atol=1e-14)
    np.testing.assert_allclose(
        vel_p, central_difference(lambda q: pts.velocities(q, v), p), atol=1e-8
    )
    np.testing.assert_allclose(vel_v, jac, atol=1e-14)
    f = np.random.default_rng(2).normal(size=(3, 2, 2))
    gen, g_p, g_f = pts.force_terms(p, f)
    np.testing.assert_allclose(g_f, np.moveaxis(jac, -1, -3), atol=1e-14)
    np.testing.assert_allclose(gen, np.einsum("nqdp,nqd->np", jac, f), atol=1e-14)
    np.testing.assert_allclose(
        g_p, central_difference(lambda q: pts.force_terms(q, f)[0], p), atol=1e-8
    )
    acc = pts.accelerations(p, v, a)
    h = 1e-5
    num = (
        pts.velocities(p + h * v + 0.5 * h * h * a, v + h * a)
        - pts.velocities(p - h * v + 0.5 * h * h * a, v - h * a)
    ) / (2 * h)
    np.testing.assert_allclose(acc, num, atol=1e-7)


def test_agrees_with_animkit_dynamics_on_the_same_skeleton():
    import animkit.dynamics as dyn
    import animkit.spacetime as st

    planar = luxo_bodies(1.3)
    bodies = dyn.Bodies({k: dyn.Body(b.mass, b.com, [b.inertia] * 3) for k, b in planar.items()})
    sk = luxo_skeleton().with_bodies(bodies)
    model = st.Problem(sk, 1.0, 5).model  # bodies read from the skeleton
    p, v, a = _states(seed=13)
    tau, d_p, d_v, _ = model.inverse_dynamics_derivatives(p, v, a)
    g = (0.0, 0.0, -9.81)
    np.testing.assert_allclose(tau, dyn.inverse_dynamics(sk, p, v, a, gravity=g), atol=1e-10)
    ref_p, ref_v = dyn.inverse_dynamics_derivatives(sk, p, v, a, gravity=g)
    np.testing.assert_allclose(d_p, ref_p, atol=1e-9)
    np.testing.assert_allclose(d_v, ref_v, atol=1e-9)


def test_centre_of_mass_coordinates_describe_the_same_figure(luxo):
    model, _ = luxo
    com_model = model.with_com_root()
    p, v, _ = _states(seed=17)
    q = com_model.problem_params(p)
    np.testing.assert_allclose(com_model.skeleton_params(q), p, atol=1e-14)
    np.testing.assert_allclose(com_model.center_of_mass(q), q[:, :2], atol=1e-14)  # linear
    offsets = [(0.1, 0.0), (0.0, 0.0), (0.12, -0.06)]
    joints = ["base", "upper", "head"]
    np.testing.assert_allclose(
        com_model.point_set(joints, offsets).positions(q),
        model.point_set(joints, offsets).positions(p),
        atol=1e-14,
    )
    h = 1e-6
    qd = (com_model.problem_params(p + h * v) - com_model.problem_params(p - h * v)) / (2 * h)
    np.testing.assert_allclose(
        com_model.kinetic_energy(q, qd), model.kinetic_energy(p, v), rtol=1e-8
    )
