"""Constraints and objectives: residuals against independent references, Jacobians,
gradients and Hessians against finite differences (tests/fd.py), bad input."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import animkit as ak
from animkit.errors import InputError, UnknownNameError
from animkit.ik import _kernel
from animkit.ik.problem import skeleton_problem
from tests.fd import assert_derivative
from tests.ik.helpers import random_inside


def _targets(sk, rng, joint, n=4):
    return sk.joint_to_world(random_inside(sk, rng, n), joint)


@pytest.mark.parametrize("which", ["panda", "every_joint", "bvh"])
def test_constraint_jacobians_match_finite_differences(which, request, rng):
    sk = request.getfixturevalue(which)
    joint = {"panda": "panda_hand_tcp", "every_joint": "g", "bvh": "LeftHand"}[which]
    other = {"panda": "panda_link4", "every_joint": "d", "bvh": "RightFoot"}[which]
    targets = _targets(sk, rng, joint)
    # angles a little away from the extreme ends of the limits (central differences)
    p = random_inside(sk, rng, 4, spread=1.0)
    p = np.clip(p, sk.lower + 1e-4, sk.upper - 1e-4)
    for con in (
        ak.ik.Position(other, targets[:, :3, 3], point=(0.05, -0.02, 0.1)),
        ak.ik.Orientation(joint, targets[:, :3, :3]),
        ak.ik.Pose(joint, targets, point=(0.01, 0.03, -0.02), weight=3.0),
    ):
        assert_derivative(
            lambda x, c=con: c.value(sk, x),
            lambda x, c=con: c.jacobian(sk, x),
            p,
            h=1e-6,
            rtol=1e-5,
            atol=1e-6,
        )


def test_position_residual_is_the_world_offset(panda, rng):
    p = random_inside(panda, rng, 3)
    target = rng.normal(size=(3, 3))
    con = ak.ik.Position("panda_hand_tcp", target, point=(0.0, 0.0, 0.1))
    frame = panda.fk(p)[:, panda.joint_index("panda_hand_tcp")]
    x = frame[:, :3, :3] @ np.array([0.0, 0.0, 0.1]) + frame[:, :3, 3]
    np.testing.assert_allclose(con.value(panda, p), x - target, atol=1e-12)


def test_orientation_residual_is_scipys_rotation_vector(panda, rng):
    p = random_inside(panda, rng, 6)
    rt = Rotation.random(6, random_state=7)
    con = ak.ik.Orientation("panda_link7", rt.as_matrix())
    rot = panda.fk(p)[:, panda.joint_index("panda_link7"), :3, :3]
    expected = (Rotation.from_matrix(rot) * rt.inv()).as_rotvec()
    np.testing.assert_allclose(con.value(panda, p), expected, atol=1e-12)
    # quaternions (w, x, y, z) give the same constraint
    q = rt.as_quat(scalar_first=True)
    np.testing.assert_allclose(
        ak.ik.Orientation("panda_link7", q).value(panda, p), expected, atol=1e-12
    )


def test_orientation_residual_near_a_half_turn(panda, rng):
    p = random_inside(panda, rng, 1)[0]
    rot = panda.fk(p)[panda.joint_index("panda_link7"), :3, :3]
    half = Rotation.from_rotvec([np.pi - 1e-7, 0.0, 0.0]).as_matrix()
    con = ak.ik.Orientation("panda_link7", half.T @ rot)  # R Rt^T = half
    np.testing.assert_allclose(np.linalg.norm(con.value(panda, p)), np.pi - 1e-7, atol=1e-9)


def test_pose_target_round_trips(panda, rng):
    t = _targets(panda, rng, "panda_hand", 2)
    con = ak.ik.Pose("panda_hand", t, point=(0.1, 0.0, 0.0))
    np.testing.assert_allclose(con.target, t, atol=1e-14)
    assert con.batch_shape == (2,)


@pytest.mark.parametrize("which", ["panda", "every_joint", "bvh"])
def test_compiled_residuals_equal_the_numpy_constraints(which, request, rng):
    sk = request.getfixturevalue(which)
    joint = {"panda": "panda_hand_tcp", "every_joint": "g", "bvh": "LeftHand"}[which]
    other = {"panda": "panda_link4", "every_joint": "d", "bvh": "RightFoot"}[which]
    t = _targets(sk, rng, joint, 5)
    cons = [
        ak.ik.Pose(joint, t, point=(0.1, 0.0, 0.2), weight=2.0),
        ak.ik.Position(other, t[:, :3, 3], point=(0.0, 0.1, 0.0)),
        ak.ik.Orientation(joint, t[:, :3, :3], weight=0.5),
    ]
    p = random_inside(sk, rng, 5)
    solver = ak.ik.Solver(sk, cons)
    batch = solver._batch(None, p)
    lay = solver.compiled_layout
    r, jac, errs = _kernel.evaluate(
        solver.chains, lay, batch.base, np.concatenate(batch.targets, axis=1)
    )
    _, model = skeleton_problem(sk, cons, batch.targets, batch.base, solver.free, None)
    c, jc = model.value_and_jacobian(batch.base[:, solver.free])
    # the compiled rows are dimensionless: position rows divided by the characteristic length
    sw = np.sqrt(model.weights) * solver.rows
    np.testing.assert_allclose(r, c * sw, atol=1e-10)
    np.testing.assert_allclose(jac, jc * sw[:, None], atol=1e-10)
    pos, ori = model.errors(c)
    np.testing.assert_allclose(errs[:, 0], pos, atol=1e-10)
    np.testing.assert_allclose(errs[:, 1], ori, atol=1e-10)


def test_parameters_outside_the_chains_are_not_variables(panda):
    t = panda.joint_to_world(np.zeros(panda.dof), "panda_hand_tcp")
    solver = ak.ik.Solver(panda, [ak.ik.Pose("panda_hand_tcp", t)])
    assert solver.free[-1] == panda.param_index("panda_joint7")  # no finger
    solver = ak.ik.Solver(
        panda, [ak.ik.Pose("panda_hand_tcp", t)], locked=["panda_joint2", "panda_link4"]
    )
    assert [panda.param_names[i] for i in solver.free] == [
        "panda_link1.rz",
        "panda_link3.rz",
        "panda_link5.rz",
        "panda_link6.rz",
        "panda_link7.rz",
    ]


# --------------------------------------------------------------------------- objectives


@pytest.mark.parametrize("kind", ["identity", "diagonal", "full"])
def test_natural_pose_gradient_and_hessian(kind, rng):
    n = 5
    p_bar = rng.normal(size=n)
    if kind == "identity":
        m = None
        dense = np.eye(n)
    elif kind == "diagonal":
        m = rng.uniform(0.1, 3.0, n)
        dense = np.diag(m)
    else:
        a = rng.normal(size=(n, n))
        m = a @ a.T + 0.1 * np.eye(n)
        dense = m
    g = ak.ik.NaturalPose(p_bar, m, weight=0.7)
    p = rng.normal(size=(3, n))
    d = p - p_bar
    np.testing.assert_allclose(g.value(p), 0.7 * np.einsum("ni,ij,nj->n", d, dense, d), rtol=1e-12)
    assert_derivative(g.value, g.gradient, p, rtol=1e-7, atol=1e-7)
    assert_derivative(g.gradient, g.hessian, p, rtol=1e-7, atol=1e-7)
    gm, h, k = g.quadratic()
    np.testing.assert_allclose(
        np.einsum("ni,ij,nj->n", p, gm, p) - 2 * p @ h + k, g.value(p), rtol=1e-10
    )


def test_sums_of_objectives(rng):
    n = 4
    a = ak.ik.NaturalPose(rng.normal(size=n))
    b = ak.ik.NaturalPose(rng.normal(size=n), rng.uniform(0.5, 2.0, n))
    total = a + 0.25 * b
    p = rng.normal(size=(2, n))
    np.testing.assert_allclose(total.value(p), a.value(p) + 0.25 * b.value(p), rtol=1e-12)
    assert_derivative(total.value, total.gradient, p, rtol=1e-7, atol=1e-7)
    assert_derivative(total.gradient, total.hessian, p, rtol=1e-7, atol=1e-7)
    assert sum([a, b]).value(p) == pytest.approx(a.value(p) + b.value(p))
    gm, h, k = total.quadratic()
    np.testing.assert_allclose(
        np.einsum("ni,ij,nj->n", p, gm, p) - 2 * p @ h + k, total.value(p), rtol=1e-10
    )


def test_natural_pose_binds_the_rest_pose(every_joint):
    g = ak.ik.NaturalPose().bind(every_joint)
    np.testing.assert_array_equal(g.p_bar, every_joint.rest)
    with pytest.raises(InputError, match="expected 16 values"):
        ak.ik.NaturalPose(np.zeros(5)).bind(every_joint)


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (
            lambda: ak.ik.Position("a", [0.0, np.nan, 0.0]),
            r"finite numbers, found nan at index \[1\]",
        ),
        (lambda: ak.ik.Position("a", [[0.0, 1.0, 2.0], [0.0, np.inf, 0.0]]), r"index \[1, 1\]"),
        (lambda: ak.ik.Position("a", [0.0, 1.0]), r"shape \(\.\.\., 3\)"),
        (lambda: ak.ik.Orientation("a", np.eye(3) * 2.0), "rotation"),
        (lambda: ak.ik.Orientation("a", np.diag([1.0, 1.0, -1.0])), "determinant"),
        (lambda: ak.ik.Orientation("a", np.zeros(4)), "non-zero quaternion"),
        (lambda: ak.ik.Orientation("a", np.zeros((2, 2))), "rotation matrices"),
        (lambda: ak.ik.Pose("a", np.ones((4, 4))), "last row"),
        (lambda: ak.ik.Pose("a", np.full((4, 4), np.nan)), "finite"),
        (lambda: ak.ik.Position("a", [0.0, 0.0, 0.0], weight=0.0), "weight"),
        (lambda: ak.ik.Position(None, [0.0, 0.0, 0.0]), "joint name"),
        (lambda: ak.ik.NaturalPose(M=[[1.0, 2.0], [0.0, 1.0]]), "symmetric"),
        (lambda: ak.ik.NaturalPose(M=[1.0, -1.0]), "stiffness"),
        (lambda: ak.ik.NaturalPose(p_bar=[0.0, np.nan]), "finite"),
    ],
)
def test_bad_constraints_are_refused(make, match):
    with pytest.raises(InputError, match=match):
        make()


def test_nearly_orthonormal_rotations_are_cleaned(rng):
    r = Rotation.random(random_state=3).as_matrix()
    noisy = r + 1e-8 * rng.normal(size=(3, 3))
    packed = ak.ik.Orientation("a", noisy).rotation
    np.testing.assert_allclose(packed @ packed.T, np.eye(3), atol=1e-14)
    np.testing.assert_allclose(packed, r, atol=1e-7)


def test_unknown_joint_lists_the_known_ones(panda):
    with pytest.raises(UnknownNameError, match=r"constraints\[1\].*panda_link0"):
        ak.ik.solve(
            panda, [ak.ik.Position("panda_hand", [0.3, 0, 0.5]), ak.ik.Position("hand", [0, 0, 0])]
        )
