"""The explicit Solver: reusable state, options dataclasses that name the method, typed
dispatch, the caller's objects left alone."""

from __future__ import annotations

import numpy as np
import pytest

import animkit as ak
from animkit.errors import InputError
from tests.ik.helpers import random_inside


def _targets(sk, rng, n):
    return sk.joint_to_world(random_inside(sk, rng, n), "panda_hand_tcp")


def test_a_held_solver_gives_what_the_one_call_face_gives(panda, rng):
    t = _targets(panda, rng, 4)
    p0 = panda.clamp_to_limits(np.zeros(panda.dof))
    solver = ak.ik.Solver(panda, ak.ik.Pose("panda_hand_tcp", t[0]))
    for target in t:
        held = solver.solve(p0, ak.ik.Pose("panda_hand_tcp", target))
        once = ak.ik.solve(panda, ak.ik.Pose("panda_hand_tcp", target), p0)
        np.testing.assert_array_equal(held.params, once.params)
        assert held.converged == once.converged
    batch = solver.solve(p0, ak.ik.Pose("panda_hand_tcp", t))
    assert batch.params.shape == (4, panda.dof) and batch.converged.all()


def test_new_targets_must_keep_the_solver_s_layout(panda, rng):
    t = _targets(panda, rng, 1)[0]
    solver = ak.ik.Solver(panda, ak.ik.Pose("panda_hand_tcp", t))
    with pytest.raises(InputError, match="same joints"):
        solver.solve(None, ak.ik.Position("panda_hand_tcp", t[:3, 3]))
    with pytest.raises(InputError, match="same joints"):
        solver.solve(None, ak.ik.Pose("panda_hand_tcp", t, weight=2.0))


def test_the_options_class_names_the_method(panda, rng):
    t = _targets(panda, rng, 1)[0]
    con = ak.ik.Position("panda_hand_tcp", t[:3, 3])
    for options, method in (
        (ak.ik.DifferentialOptions(), "differential"),
        (ak.ik.PenaltyOptions(optimizer="bfgs"), "penalty"),
        (ak.ik.SQPOptions(kkt_tolerance=1e-5), "sqp"),
    ):
        res = ak.ik.solve(panda, con, options=options, restarts=0)
        assert res.method == method == type(options).method
    with pytest.raises(InputError, match="kkt_tolerance"):
        ak.ik.solve(panda, con, method="penalty", kkt_tolerance=1e-3)
    with pytest.raises(InputError, match="alpha"):
        ak.ik.DifferentialOptions(alpha=2.0)
    with pytest.raises(InputError, match="optimizer"):
        ak.ik.PenaltyOptions(optimizer="adam")
    with pytest.raises(InputError, match="options"):
        ak.ik.Solver(panda, con, options="sqp")  # type: ignore[arg-type]


def test_damping_factor_and_its_former_name(panda, rng):
    t = _targets(panda, rng, 3)
    con = ak.ik.Pose("panda_hand_tcp", t)
    a = ak.ik.solve(panda, con, restarts=0, damping_factor=0.3)
    b = ak.ik.solve(panda, con, restarts=0, damping=0.3)
    c = ak.ik.solve(panda, con, restarts=0)
    np.testing.assert_array_equal(a.params, b.params)
    assert not np.array_equal(a.params, c.params)  # the factor is used


def test_the_caller_s_objective_is_left_alone(panda, rng):
    t = _targets(panda, rng, 1)[0]
    g = ak.ik.NaturalPose()
    res = ak.ik.solve(panda, ak.ik.Position("panda_hand_tcp", t[:3, 3]), method="sqp", objective=g)
    assert res.converged
    assert g.p_bar is None and g.M is None


def test_differential_step_is_the_solver_s_step(panda, rng):
    p = random_inside(panda, rng, 1)[0]
    x = panda.points(p, "panda_hand_tcp") + np.array([0.01, 0.0, -0.01])
    con = ak.ik.Position("panda_hand_tcp", x)
    solver = ak.ik.Solver(panda, con, restarts=0)
    step = solver.step(p, options=ak.ik.StepOptions(alpha=0.5))
    np.testing.assert_array_equal(step, ak.ik.differential_step(panda, p, con, alpha=0.5))


def test_dispatch_is_by_class_attribute(panda, rng):
    t = _targets(panda, rng, 1)[0]

    class Renamed(ak.ik.Pose):  # a subclass keeps its kind whatever its name
        pass

    res = ak.ik.solve(panda, Renamed("panda_hand_tcp", t), backend="numba")
    assert res.converged
