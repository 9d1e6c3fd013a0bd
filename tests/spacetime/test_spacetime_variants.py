"""Variants of the Luxo jump that must converge: longer, onto a step, over a bar (by
continuation), and two hops in sequence."""

from __future__ import annotations

import numpy as np
import pytest

import animkit.spacetime as st
from animkit.spacetime.luxo import hop_sequence, luxo_jump

SAMPLES = 30


def _base(prob, res):
    return prob.model.point_set(["base"], [(0.0, 0.0)]).positions(res.params)[:, 0]


def _check(prob, res, end):
    assert res.converged
    assert res.kkt_residual <= 1e-6
    assert res.violation * res.transcription.L <= 1e-8
    np.testing.assert_allclose(_base(prob, res)[-1], end, atol=1e-6)


def test_longer_jump():
    prob = luxo_jump(0.9, samples=SAMPLES)
    _check(prob, st.solve(prob), [0.9, 0.0])


def test_jump_onto_a_step():
    prob = luxo_jump(0.6, height=0.1, samples=SAMPLES)
    res = st.solve(prob)
    _check(prob, res, [0.6, 0.1])
    # the step's vertical face at x = 0.45, by continuation from the jump onto its top
    prob = luxo_jump(0.6, height=0.1, samples=SAMPLES, face=0.45)
    res = st.solve(prob, initial=res)
    _check(prob, res, [0.6, 0.1])
    rows = res.transcription.row_phase == 2
    heel_toe = res.transcription.contact_points.positions(res.params[rows])
    np.testing.assert_allclose(heel_toe[..., 1], 0.1, atol=1e-9)
    # no point of the lamp inside the step, at the collocation times or between them
    tr = res.transcription
    for p in (res.params, res.sample(np.linspace(0.0, res.phase_times[-1], 2001)).p):
        pts = tr.points.positions(p)
        inside = (pts[..., 0] >= 0.45) & (pts[..., 1] < 0.1 - 1e-6)
        assert not inside.any()


def test_hurdle_by_continuation():
    prob = luxo_jump(0.6, samples=SAMPLES)
    res = st.solve(prob)
    for radius in (0.02, 0.035, 0.05):  # a bar lying across the path, up to 10 cm high
        prob = luxo_jump(0.6, samples=SAMPLES).obstacle((0.3, radius), radius)
        res = st.solve(prob, initial=res)
        _check(prob, res, [0.6, 0.0])
    tr = res.transcription
    rows = tr.points.positions(res.params)
    assert (np.linalg.norm(rows - [0.3, 0.05], axis=-1) >= 0.05 - 1e-9).all()
    dense = tr.points.positions(res.sample(np.linspace(0.0, 1.0, 2001)).p)
    assert (np.linalg.norm(dense - [0.3, 0.05], axis=-1) >= 0.05).all()


def test_two_hops():
    prob = hop_sequence([0.0, 0.4, 0.8], samples=2 * SAMPLES)
    res = st.solve(prob)
    _check(prob, res, [0.8, 0.0])
    # the middle stance stands on its mark
    mid = res.transcription.row_phase == 2
    np.testing.assert_allclose(_base(prob, res)[mid][:, 0], 0.4, atol=1e-6)
    assert len(res.phase_times) == 6


def test_a_face_needs_a_step_before_the_landing():
    from animkit.errors import InputError

    with pytest.raises(InputError, match="face"):
        luxo_jump(0.6, face=0.3)  # flat ground: no step
    with pytest.raises(InputError, match="face"):
        luxo_jump(0.6, height=0.1, face=0.55)  # behind the landing heel
