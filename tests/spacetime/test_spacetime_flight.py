"""The flight's conservation laws (``Problem(flight_laws=True)``, the default): the
centroidal quantities and their derivatives, the root's acceleration bubbles, the CasADi
mirror, and the plain collocation's drift without them (the Luxo jump's flight with them
is checked in test_spacetime_luxo.py)."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from fd import central_difference

import animkit.spacetime as st
from animkit.spacetime._flight import bubbles, centroidal_laws
from animkit.spacetime.luxo import luxo_jump


def _model():
    return luxo_jump(0.6, samples=6).model


def test_centroidal_laws_match_the_model_and_differences():
    model = _model()
    rng = np.random.default_rng(3)
    P = model.dof
    x = rng.uniform(-1.0, 1.0, (4, 2 * P))
    vals, jac = centroidal_laws(model, x[:, :P], x[:, P:])
    p, v = x[:, :P], x[:, P:]
    np.testing.assert_allclose(vals[:, :2], model.center_of_mass(p), atol=1e-14)
    np.testing.assert_allclose(vals[:, 2:4], model.com_velocity(p, v), atol=1e-14)
    np.testing.assert_allclose(vals[:, 4], model.angular_momentum(p, v), atol=1e-14)
    num = central_difference(lambda y: centroidal_laws(model, y[..., :P], y[..., P:])[0], x)
    np.testing.assert_allclose(jac, num, atol=1e-8)
    # the Hessian blocks of the transcription come from a complex step through it
    h = 1e-30
    step = centroidal_laws(model, p + 1j * h * np.eye(P)[0], v.astype(complex))[0].imag / h
    np.testing.assert_allclose(step, jac[..., 0], atol=1e-12)


def test_casadi_mirror_of_the_laws():
    ca = pytest.importorskip("casadi")
    from animkit.spacetime.casadi_peer import _flight_residuals

    prob = luxo_jump(0.6, samples=8)
    prob.flight_laws = True
    tr = st.Transcription(prob)
    rng = np.random.default_rng(2)
    x = st.initial_guess(prob, tr) + 0.05 * rng.standard_normal(tr.n)
    Z, T = tr.unscale(x)
    xu = x * tr.D
    out = _flight_residuals(ca, tr, ca.DM(Z.T), ca.DM(xu), ca.DM(T))
    np.testing.assert_allclose(
        np.asarray(ca.DM(out)).reshape(-1), tr.flight.values(Z, T, xu), atol=1e-12
    )


def test_bubbles_vanish_at_the_rows_and_integrate_exactly():
    s = np.linspace(0.0, 1.0, 9)
    w, w1, w2 = bubbles(s)
    np.testing.assert_allclose(bubbles(np.array([0.0, 0.5, 1.0]))[0], 0.0, atol=1e-15)
    np.testing.assert_allclose(w1[0], 0.0, atol=1e-15)
    np.testing.assert_allclose(w2[0], 0.0, atol=1e-15)
    # the integrals by differences of themselves
    for k, below in ((1, w), (2, w1)):
        num = central_difference(lambda u, k=k: bubbles(u[..., 0])[k], s[:, None])
        np.testing.assert_allclose(num[..., 0], below, atol=1e-9)
    # the systems the laws solve for the bubbles are regular: rates (for L) and poses (for C)
    # at the midpoint and the far knot
    _, v, p = bubbles(np.array([0.5, 1.0]))
    assert abs(np.linalg.det(v)) > 1e-4 and abs(np.linalg.det(p)) > 1e-6


def test_without_the_laws_the_flight_drifts_off_the_parabola():
    # the plain collocation holds the root's equations of motion only at the rows: the
    # centre of mass there leaves the parabola by the collocation error (compare the
    # 1e-6 m of test_spacetime_luxo.py, with the laws)
    prob = luxo_jump(0.6, samples=30)
    prob.flight_laws = False
    res = st.solve(prob)
    assert res.converged
    tr = res.transcription
    assert tr.flight.nvar == 0 and tr.flight.m == 0
    rows = np.flatnonzero(tr.row_phase == 1)
    t = res.times[rows]
    com = prob.model.center_of_mass(res.params[rows])
    target = com[:, 1] + 0.5 * prob.model.gravity * t**2
    basis = np.c_[np.ones_like(t), t]
    coef, *_ = np.linalg.lstsq(basis, target, rcond=None)
    assert np.abs(basis @ coef - target).max() > 1e-4
    assert np.abs(res.torques[rows][:, :3]).max() <= 1e-7


def test_ipopt_reaches_the_same_minimum_with_the_laws():
    # one NLP (the laws, bubbles and all, mirrored on CasADi's graph) from one start (the
    # plain collocation's answer), the same first barrier parameter: the same minimum
    pytest.importorskip("casadi")
    from animkit.spacetime.casadi_peer import solve_ipopt

    prob = luxo_jump(0.6, samples=16)
    plain = copy.copy(prob)
    plain.flight_laws = False
    first = st.solve(plain)
    tr = st.Transcription(prob)
    x0 = tr.scale(*first.transcription.unscale(first.x))
    res = st.solve(prob, initial=x0)
    ip = solve_ipopt(tr, x0, mu_init=1e-4)
    assert res.converged and ip.success
    np.testing.assert_allclose(tr.functions(res.x)[0], tr.functions(ip.x)[0], rtol=1e-6)
    np.testing.assert_allclose(res.x, ip.x, atol=1e-3)
    assert tr.flight.m and np.abs(tr.functions(ip.x)[1]).max() <= 1e-8
