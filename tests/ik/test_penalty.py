"""The penalty method: monotone decrease, Newton vs gradient, the three optimizers."""

from __future__ import annotations

import numpy as np
import pytest

import animkit as ak
from tests.ik.helpers import inside_limits, random_inside


def _panda_targets(panda, rng, n):
    q = random_inside(panda, rng, n)
    return q, panda.joint_to_world(q, "panda_hand_tcp")


def test_gradient_descent_decreases_f_monotonically(panda, rng):
    _, t = _panda_targets(panda, rng, 4)
    res = ak.ik.solve(
        panda, [ak.ik.Position("panda_hand_tcp", t[:, :3, 3])], method="penalty",
        optimizer="gradient", max_iterations=300,
    )  # fmt: skip
    h = res.history
    assert h.shape[0] == 4 and h.shape[1] > 50
    steps = np.diff(h, axis=-1)
    assert np.all(steps <= 0.0)
    for i in range(4):  # strictly decreasing over each problem's own iterations
        assert np.all(steps[i, : res.iterations[i]] < 0.0)
    assert np.all(h[:, -1] < 0.05 * h[:, 0])
    assert inside_limits(panda, res.params)


def test_newton_needs_far_fewer_iterations_than_gradient(panda, rng):
    q, t = _panda_targets(panda, rng, 3)
    con = ak.ik.Position("panda_hand_tcp", t[:, :3, 3])
    start = panda.clamp_to_limits(q + 0.4)  # the same start for both, some way off
    kw = {"method": "penalty", "position_tolerance": 1e-6, "max_iterations": 2000}
    newton = ak.ik.solve(panda, [con], start, optimizer="newton", **kw)
    gradient = ak.ik.solve(panda, [con], start, optimizer="gradient", **kw)
    assert newton.converged.all()
    assert np.all(np.diff(newton.history, axis=-1) <= 0.0)
    # gradient descent converges linearly: several times the iterations on every problem,
    # over ten times as many in all
    assert np.all(gradient.iterations >= 4 * newton.iterations)
    assert gradient.iterations.sum() >= 10 * newton.iterations.sum()


@pytest.mark.parametrize("optimizer", ["newton", "bfgs"])
def test_penalty_solves_the_panda(optimizer, panda, rng):
    """Two effectors; Newton from the stretched zero pose (with restarts), BFGS (slower to
    converge) from a start some way off."""
    q, t = _panda_targets(panda, rng, 6)
    cons = [
        ak.ik.Pose("panda_hand_tcp", t),
        ak.ik.Position("panda_link4", panda.points(q, "panda_link4")),
    ]
    if optimizer == "newton":
        res = ak.ik.solve(panda, cons, method="penalty", restarts=10)
    else:
        res = ak.ik.solve(
            panda, cons, panda.clamp_to_limits(q + 0.15), method="penalty", optimizer="bfgs",
            max_iterations=400,
        )  # fmt: skip
    assert res.converged.all()
    assert inside_limits(panda, res.params)
    np.testing.assert_allclose(panda.joint_to_world(res.params, "panda_hand_tcp"), t, atol=1e-5)
    assert np.all(np.diff(res.history, axis=-1) <= 0.0)


def test_penalty_on_the_bvh_skeleton(bvh, bvh_motion):
    frames = bvh_motion.params[[100, 400, 800]]
    start = bvh_motion.params[[110, 420, 790]]
    cons = [
        ak.ik.Position("LeftHand", bvh.points(frames, "LeftHand")),
        ak.ik.Position("RightFoot", bvh.points(frames, "RightFoot")),
    ]
    res = ak.ik.solve(bvh, cons, start, method="penalty", locked=["Hips"], position_tolerance=1e-4)
    assert res.converged.all()
    np.testing.assert_array_equal(res.params[:, :6], start[:, :6])  # the root stays
    assert np.isfinite(res.params).all()


def test_penalty_with_an_objective_trades_off(panda, rng):
    q, t = _panda_targets(panda, rng, 1)
    con = ak.ik.Position("panda_hand_tcp", t[:, :3, 3], weight=1e4)
    g = ak.ik.NaturalPose(q[0] + 0.3)
    res = ak.ik.solve(panda, [con], q + 0.1, method="penalty", objective=g)
    assert res.position_error[0] < 1e-3  # nearly met: the weight is large
    assert res.objective[0] > 0.0
