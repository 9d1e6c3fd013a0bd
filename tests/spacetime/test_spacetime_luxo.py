"""The Luxo jump: convergence and every physical check of the optimized motion."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import animkit.spacetime as st
from animkit.spacetime.luxo import luxo_jump

SAMPLES = 30


def _solve(**kw):
    prob = luxo_jump(samples=SAMPLES, **kw)
    return prob, st.solve(prob)


@pytest.fixture(scope="module")
def jump():
    return _solve(distance=0.6)


@pytest.fixture(scope="module")
def heavy():
    return _solve(distance=0.6, base_mass_scale=2.0)


def _phase_rows(res, ph):
    return np.flatnonzero(res.transcription.row_phase == ph)


def _flight(solved):
    """The problem, the result and the rows of the flight phase."""
    prob, res = solved
    return prob, res, _phase_rows(res, 1)


def _gauss(res, order=8):
    """Gauss-Legendre nodes and weights over every interval of the solved grid."""
    x, w = np.polynomial.legendre.leggauss(order)
    tr = res.transcription
    ts, ws = [], []
    for ph, n in enumerate(tr.nint):
        a, b = res.phase_times[ph], res.phase_times[ph + 1]
        edges = np.linspace(a, b, n + 1)
        for lo, hi in itertools.pairwise(edges):
            ts.append(0.5 * (hi - lo) * x + 0.5 * (hi + lo))
            ws.append(0.5 * (hi - lo) * w)
    return np.concatenate(ts), np.concatenate(ws)


def test_converges_to_tolerance(jump):
    _prob, res = jump
    assert res.converged
    assert res.kkt_residual <= 1e-6
    assert res.violation * res.transcription.L <= 1e-8  # metres
    assert np.isfinite(res.params).all()


def test_lands_on_the_mark(jump):
    prob, res = jump
    base = prob.model.point_set(["base"], [(0.0, 0.0)]).positions(res.params)[:, 0]
    np.testing.assert_allclose(base[-1], [0.6, 0.0], atol=1e-3)
    np.testing.assert_allclose(base[0], [0.0, 0.0], atol=1e-9)


def test_flight_accelerates_the_centre_of_mass_by_gravity(jump):
    prob, res = jump
    model = prob.model
    rows = _phase_rows(res, 1)
    acc = (
        np.einsum(
            "b,rbd->rd",
            model.masses,
            model.coms.accelerations(res.params[rows], res.rates[rows], res.accelerations[rows]),
        )
        / model.total_mass
    )
    np.testing.assert_allclose(acc, np.broadcast_to([0.0, -model.gravity], acc.shape), atol=1e-7)
    assert np.abs(res.torques[rows][:, :3]).max() <= 1e-7


def test_flight_is_a_parabola(jump):
    prob, res, rows = _flight(jump)
    t = res.times[rows]
    com = prob.model.center_of_mass(res.params[rows])
    basis = np.c_[np.ones_like(t), t]
    for d, g in ((0, 0.0), (1, prob.model.gravity)):
        target = com[:, d] + 0.5 * g * t**2
        coef, *_ = np.linalg.lstsq(basis, target, rcond=None)
        assert np.abs(basis @ coef - target).max() <= 1e-6


def _angular_momentum_rate(model, p, v, a):
    """d/dt of the angular momentum about the centre of mass, (R,), and a scale of its
    terms: sum of m r x (a - a_com) and I dw/dt over the bodies."""
    c, acc = model.coms.positions(p), model.coms.accelerations(p, v, a)
    r = c - model.center_of_mass(p)[:, None]
    ar = acc - (np.einsum("b,rbd->rd", model.masses, acc) / model.total_mass)[:, None]
    orbital = model.masses * (r[..., 1] * ar[..., 0] - r[..., 0] * ar[..., 1])
    spin = model.inertias * (a @ model.body_sel.T)
    return orbital.sum(-1) + spin.sum(-1), float(np.abs(orbital).sum(-1).max())


def test_flight_keeps_angular_momentum_where_the_dynamics_hold(jump):
    # at every collocation time of the flight, where the equations of motion are imposed,
    # the angular momentum about the centre of mass does not change; in stance the ground
    # turns the lamp, so the same check fails there
    prob, res = jump
    for ph, flying in ((1, True), (0, False)):
        rows = _phase_rows(res, ph)
        rate, scale = _angular_momentum_rate(
            prob.model, res.params[rows], res.rates[rows], res.accelerations[rows]
        )
        assert scale > 1.0
        if flying:
            assert np.abs(rate).max() <= 1e-9 * scale
        else:
            assert np.abs(rate).max() > 1e-2 * scale


def test_flight_keeps_angular_momentum(jump):
    prob, res, rows = _flight(jump)
    ang = prob.model.angular_momentum(res.params[rows], res.rates[rows])
    assert np.ptp(ang) <= 1e-6 * max(1.0, np.abs(ang).max())


def test_contact_forces_in_the_friction_cone(jump):
    prob, res = jump
    mu = prob.contacts[0].friction
    for ph in (0, 2):
        f = res.contact_forces[_phase_rows(res, ph)]
        assert (f[..., 1] >= -1e-9).all()
        assert (np.abs(f[..., 0]) <= mu * f[..., 1] + 1e-9).all()
    assert np.abs(res.contact_forces[_phase_rows(res, 1)]).max() == 0.0
    # and between the rows, by the collocation polynomials (f quadratic on each interval)
    t = np.linspace(0.0, res.phase_times[-1], 4001)
    f = res.sample(t).forces
    assert f[..., 1].min() >= -1e-9
    assert (np.abs(f[..., 0]) <= mu * f[..., 1] + 1e-9).all()
    assert f[..., 1].max() > prob.model.total_mass  # newtons: pushed, not merely touching
    # in stance the ground carries the weight on average
    assert res.contact_forces[_phase_rows(res, 0)][..., 1].sum(-1).max() > prob.model.total_mass


def test_work_equals_energy_change(jump):
    prob, res = jump
    model = prob.model
    t, w = _gauss(res)
    s = res.sample(t)
    power = (s.tau * s.pd).sum(-1)
    scale = float((w * np.abs(power)).sum())
    assert scale > 0.1
    tr = res.transcription
    energy = model.kinetic_energy(res.params, res.rates) + model.potential_energy(res.params)
    for ph in range(tr.nT):  # from the start to the end of every phase: take-off, landing
        end = res.phase_times[ph + 1]
        row = np.flatnonzero(tr.row_phase == ph)[-1]
        work = float((w * power)[t <= end].sum())
        assert abs(work - (energy[row] - energy[0])) <= 1e-6 * scale
    assert energy[np.flatnonzero(tr.row_phase == 0)[-1]] - energy[0] > 1.0  # take-off: joules


def test_nothing_below_the_ground(jump):
    _prob, res = jump
    tr = res.transcription
    pts = tr.points.positions(res.params)
    assert pts[..., 1].min() >= -1e-9
    dense = tr.points.positions(res.sample(np.linspace(0.0, 1.0, 1001)).p)
    assert dense[..., 1].min() >= -1e-4


def test_sample_reproduces_the_collocation_rows(jump):
    _, res = jump
    # rows inside a phase (at a phase change a and f jump; sample takes the later phase)
    tr = res.transcription
    last = np.r_[np.diff(tr.row_phase) != 0, False]
    keep = ~last
    keep[-1] = True
    s = res.sample(res.times[keep])
    np.testing.assert_allclose(s.p, res.params[keep], atol=1e-10)
    np.testing.assert_allclose(s.pd, res.rates[keep], atol=1e-9)
    np.testing.assert_allclose(s.pdd, res.accelerations[keep], atol=1e-7)
    np.testing.assert_allclose(s.tau, res.torques[keep], atol=1e-7)
    np.testing.assert_allclose(s.forces, res.contact_forces[keep], atol=1e-9)
    # pd and p are the integrals of pdd: check by differences between the rows
    t = np.linspace(0.05, 0.95, 7)
    h = 1e-6
    np.testing.assert_allclose(
        (res.sample(t + h).p - res.sample(t - h).p) / (2 * h), res.sample(t).pd, atol=1e-5
    )


def _crouch(prob, res):
    """How far the top of the arm (the head hinge) sinks in the first stance, metres."""
    rows = _phase_rows(res, 0)
    top = prob.model.point_set(["head"], [(0.0, 0.0)]).positions(res.params[rows])[:, 0, 1]
    return top[0] - top.min()


def _apex(prob, res):
    rows = _phase_rows(res, 1)
    return prob.model.center_of_mass(res.params[rows])[:, 1].max()


def test_anticipation_and_a_heavier_base(jump, heavy):
    (prob, res), (hprob, hres) = jump, heavy
    assert hres.converged
    crouch, heavy_crouch = _crouch(prob, res), _crouch(hprob, hres)
    assert crouch > 0.05  # the lamp crouches before it takes off
    assert heavy_crouch > crouch
    assert _apex(hprob, hres) < _apex(prob, res)
    # free timing: take-off and landing moved away from the given 0.35 s and 0.7 s
    assert abs(hres.phase_times[1] - res.phase_times[1]) > 1e-3


def test_the_readme_tour_runs(jump):
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    block = next(
        b for b in re.findall(r"```python\n(.*?)```", text, flags=re.S) if "luxo_jump" in b
    )
    namespace: dict[str, object] = {}
    exec(compile(block, "README.md (spacetime)", "exec"), namespace)
    res = namespace["res"]
    assert res.converged  # type: ignore[attr-defined]
    motion = namespace["jump"]
    assert motion.params.shape == (61, 6)  # type: ignore[attr-defined]
