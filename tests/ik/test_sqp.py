"""Lagrange multipliers (SQP): Nocedal & Wright's Example 12.1, KKT on real skeletons."""

from __future__ import annotations

import numpy as np
import pytest

import animkit as ak
from animkit.ik import sqp
from tests.ik.helpers import inside_limits, random_inside


def _circle_example(exact: bool) -> ak.ik.Problem:
    """min p1 + p2 s.t. p1^2 + p2^2 = 2 (Nocedal & Wright, 2006, Example 12.1)."""
    obj = ak.ik.FunctionObjective(
        lambda p: p[:, 0] + p[:, 1], np.ones_like, lambda p: np.zeros((p.shape[0], 2, 2))
    )
    con = ak.ik.FunctionConstraint(
        lambda p: (p[:, 0] ** 2 + p[:, 1] ** 2 - 2.0)[:, None],
        lambda p: (2.0 * p)[:, None, :],
        1,
        (lambda p, lam: 2.0 * lam[:, 0, None, None] * np.eye(2)) if exact else None,
    )
    return ak.ik.Problem(con, obj, np.full(2, -np.inf), np.full(2, np.inf))


@pytest.mark.parametrize("exact", [True, False], ids=["newton-kkt", "quasi-newton"])
def test_nocedal_wright_example_12_1(exact):
    starts = np.array([[-0.5, -1.5], [0.3, -1.2], [-2.0, 0.5], [-1.2, -0.9]])
    run = sqp.minimize(
        _circle_example(exact),
        starts,
        sqp.SQPOptions(kkt_tolerance=1e-10, position_tolerance=1e-12),
    )
    assert run.converged.all()
    np.testing.assert_allclose(run.z, -1.0, atol=1e-8)
    np.testing.assert_allclose(run.multipliers[:, 0], 0.5, atol=1e-8)
    assert np.all(run.kkt < 1e-10)


def _kkt(sk, cons, res):
    """grad g + J^T lam at the answer, from the constraints' own Jacobians."""
    jac = np.concatenate([c.jacobian(sk, res.params) for c in cons], axis=-2)
    grad = 2.0 * (res.params - sk.rest)  # the default objective: NaturalPose(rest)
    return grad + np.einsum("...ij,...i->...j", jac, res.multipliers)


def test_sqp_on_the_panda_meets_kkt(panda, rng):
    q = np.clip(random_inside(panda, rng, 4), panda.lower + 0.2, panda.upper - 0.2)
    q[:, 7] = 0.02
    t = panda.joint_to_world(q, "panda_hand_tcp")
    cons = [ak.ik.Pose("panda_hand_tcp", t)]
    res = ak.ik.solve(panda, cons, q + 0.2, method="sqp", restarts=4)
    assert res.converged.all()
    assert np.all(res.position_error < 1e-6) and np.all(res.orientation_error < 1e-6)
    assert np.all(res.kkt_residual < 1e-6)
    assert res.multipliers.shape == (4, 6)
    assert inside_limits(panda, res.params)
    # where no joint sits at a limit, the KKT residual is the plain one on the chain joints
    free = ~np.isclose(res.params, panda.lower) & ~np.isclose(res.params, panda.upper)
    kkt = _kkt(panda, cons, res)[:, :7]
    interior = free[:, :7].all(axis=-1)
    assert interior.any()
    assert np.all(np.abs(kkt[interior]) < 1e-5)


def test_sqp_on_the_bvh_skeleton(bvh, bvh_motion):
    frames = bvh_motion.params[[200, 600]]
    cons = [
        ak.ik.Position("LeftHand", bvh.points(frames, "LeftHand")),
        ak.ik.Position("RightHand", bvh.points(frames, "RightHand")),
    ]
    start = bvh_motion.params[[230, 630]]
    res = ak.ik.solve(
        bvh,
        cons,
        start,
        method="sqp",
        locked=["Hips"],
        objective=ak.ik.NaturalPose(bvh.rest),
        position_tolerance=1e-5,
    )
    assert res.converged.all()
    assert np.all(res.kkt_residual < 1e-6)
    kkt = _kkt(bvh, cons, res)
    moving = np.zeros(bvh.dof, dtype=bool)
    for j in ("LeftHand", "RightHand"):
        for a in bvh.ancestors(j)[1:]:
            s = bvh.param_slice(a)
            moving[s] = True
    assert np.all(np.abs(kkt[:, moving]) < 1e-5)
