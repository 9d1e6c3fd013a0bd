"""The collocation NLP: derivatives by differences, small problems against closed forms and
against CasADi + IPOPT on the same transcription."""

from __future__ import annotations

import numpy as np
import pytest

import animkit.spacetime as st
from animkit.errors import InputError
from animkit.skeleton import Skeleton
from animkit.skeleton.joints import Fixed, Revolute
from animkit.spacetime.luxo import HEEL_TOE, luxo_bodies, luxo_jump, luxo_skeleton


def _pendulum(samples=25):
    sk = Skeleton(["pivot", "arm"], [-1, 0], np.zeros((2, 3)), [Fixed(), Revolute((0, 1, 0))])
    body = st.PlanarBody(1.5, (0.0, 0.0, -0.4), 0.02)
    prob = st.Problem(sk, duration=2.0, samples=samples, bodies={"arm": body})
    prob.pose(0.0, [0.0], velocity=[0.0]).pose(2.0, [np.pi], velocity=[0.0]).free((0.0, 2.0))
    return prob.clearance([]), body


@pytest.mark.parametrize(
    ("power", "flight_laws"), [(0.0, False), (0.5, False), (0.0, True), (0.5, True)]
)  # effort alone; effort and power; with the flight's conservation laws
def test_nlp_derivatives_by_differences(power, flight_laws):
    prob = luxo_jump(0.6, samples=6)
    prob.flight_laws = flight_laws
    prob.obstacle((0.3, 0.2), 0.05)
    prob.limit_torque(50.0)
    prob.objective(effort=1.0, power=power)
    tr = st.Transcription(prob)
    rng = np.random.default_rng(1)
    x = st.initial_guess(prob, tr) + 0.05 * rng.standard_normal(tr.n)
    grad, jc, jg = tr.derivatives(x)
    steps = np.eye(tr.n) * 1e-6
    plus = [tr.functions(x + e) for e in steps]
    minus = [tr.functions(x - e) for e in steps]
    cols = [np.r_[a[1], a[2]] - np.r_[b[1], b[2]] for a, b in zip(plus, minus, strict=True)]
    jac = np.array(cols).T / 2e-6
    np.testing.assert_allclose(np.vstack([jc.toarray(), jg.toarray()]), jac, atol=1e-7)
    num = np.array([a[0] - b[0] for a, b in zip(plus, minus, strict=True)]) / 2e-6
    np.testing.assert_allclose(grad, num, atol=1e-8)
    y, z = rng.standard_normal(tr.m_eq), rng.random(tr.m_in)

    def lagrangian_gradient(v):
        g, a, b = tr.derivatives(v)
        return g + a.T @ y - b.T @ z

    hess = tr.hessian(x, y, z).toarray()
    cols = [
        (lagrangian_gradient(x + e) - lagrangian_gradient(x - e)) / 2e-6
        for e in np.eye(tr.n) * 1e-6
    ]
    np.testing.assert_allclose(hess, np.array(cols).T, atol=1e-6)


def test_pendulum_swing_up_obeys_its_closed_form_dynamics():
    prob, body = _pendulum()
    res = st.solve(prob)
    assert res.converged and res.kkt_residual <= 1e-6
    th, thd = res.params[:, 0], res.accelerations[:, 0]
    m, arm = body.mass, 0.4
    # tau = (I + m l^2) theta'' + m g l sin(theta), theta measured from hanging straight down
    closed = (body.inertia + m * arm * arm) * thd + m * 9.81 * arm * np.sin(th)
    np.testing.assert_allclose(res.torques[:, 0], closed, atol=1e-10)
    np.testing.assert_allclose(res.params[[0, -1], 0], [0.0, np.pi], atol=1e-12)


def test_pendulum_matches_ipopt_on_the_same_transcription():
    pytest.importorskip("casadi")
    from animkit.spacetime.casadi_peer import solve_ipopt

    prob, _ = _pendulum()
    res = st.solve(prob)
    tr = res.transcription
    ip = solve_ipopt(tr, st.initial_guess(prob, tr))
    assert ip.success
    f_ip, _, _ = tr.functions(ip.x)
    f_ak, _, _ = tr.functions(res.x)
    np.testing.assert_allclose(f_ak, f_ip, rtol=1e-6)
    np.testing.assert_allclose(res.x, ip.x, atol=1e-4)


def test_standing_still_holds_the_weight():
    sk = luxo_skeleton()
    prob = st.Problem(sk, 0.5, 9, bodies=luxo_bodies())
    prob.contact("base", HEEL_TOE, during=(0.0, 0.5))
    hinges = ["lower.angle", "upper.angle", "head.angle"]
    prob.pose(0.0, sk.rest[3:], velocity=0.0, params=hinges)
    prob.pose(0.5, sk.rest[3:], velocity=0.0, params=hinges)
    prob.position("base", 0.0, (0.0, 0.0, 0.0), axes="x")
    res = st.solve(prob)
    assert res.converged
    model = prob.model
    base = model.point_set(["base"], [(0.0, 0.0)]).positions(res.params)[:, 0]
    np.testing.assert_allclose(base, 0.0, atol=1e-9)  # the base does not move
    # Newton: the ground pushes the mass centre, sum f = M (c'' + g)
    acc = np.einsum(
        "b,rbd->rd",
        model.masses,
        model.coms.accelerations(res.params, res.rates, res.accelerations),
    )
    np.testing.assert_allclose(
        res.contact_forces.sum(1), acc + np.array([0.0, model.total_mass * 9.81]), atol=1e-7
    )
    # the split of the tangential force between heel and toe is the equal one
    np.testing.assert_allclose(res.contact_forces[:, 0, 0], res.contact_forces[:, 1, 0], atol=1e-4)
    assert (res.contact_forces[..., 1] >= -1e-9).all()


def test_bad_problems_are_refused():
    prob, _ = _pendulum()
    with pytest.raises(InputError, match="pose time"):
        prob.pose(3.0, [0.0])
    with pytest.raises(InputError, match="start < end"):
        prob.free((0.5, 0.5))
    sk = luxo_skeleton()
    gap = st.Problem(sk, 1.0, 10, bodies=luxo_bodies())
    gap.contact("base", HEEL_TOE, during=(0.0, 0.4))
    with pytest.raises(InputError, match="neither a contact phase nor declared free"):
        gap.phases()
    with pytest.raises(InputError, match="bodies"):
        st.Problem(sk, 1.0, 10)
    assert luxo_jump().contacts[0].joint == "base"
