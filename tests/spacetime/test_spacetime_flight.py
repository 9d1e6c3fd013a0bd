"""The flight's conservation laws (``Problem(flight_laws=True)``): the centroidal
quantities and their derivatives, the CasADi mirror, and the Luxo jump's flight."""

from __future__ import annotations

import numpy as np
import pytest
from fd import central_difference

import animkit.spacetime as st
from animkit.spacetime._flight import centroidal_laws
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


@pytest.fixture(scope="module")
def jump():
    prob = luxo_jump(0.6, samples=30)
    prob.flight_laws = True
    return prob, st.solve(prob)


def test_flight_laws_make_the_flight_a_parabola_with_constant_momentum(jump):
    prob, res = jump
    assert res.converged and res.kkt_residual <= 1e-6
    assert res.violation * res.transcription.L <= 1e-8
    model = prob.model
    rows = np.flatnonzero(res.transcription.row_phase == 1)
    t = res.times[rows]
    com = model.center_of_mass(res.params[rows])
    basis = np.c_[np.ones_like(t), t]
    for d, g in ((0, 0.0), (1, model.gravity)):
        target = com[:, d] + 0.5 * g * t**2
        coef, *_ = np.linalg.lstsq(basis, target, rcond=None)
        assert np.abs(basis @ coef - target).max() <= 1e-6  # metres
    ang = model.angular_momentum(res.params[rows], res.rates[rows])
    assert np.abs(ang).max() > 1e-3
    assert np.ptp(ang) <= 1e-8 * np.abs(ang).max()
    # the take-off row keeps the root's equations of motion
    assert np.abs(res.torques[rows[0], :3]).max() <= 1e-7
    np.testing.assert_allclose(res.phase_times[-1], 1.0, atol=1e-12)
