"""The differential step: the least-norm closed form, stiffness, damping, null space, limits."""

from __future__ import annotations

import numpy as np
import pytest

import animkit as ak
from animkit.errors import InputError
from animkit.skeleton import Revolute, SkeletonBuilder
from tests.ik.helpers import inside_limits, random_inside


def _near_target(sk, rng, joint, p, scale=0.02):
    """A pose target a small joint motion away from p (so that a full step stays inside
    the limits)."""
    q = np.clip(p + scale * rng.normal(size=p.shape), sk.lower, sk.upper)
    return sk.joint_to_world(q, joint)


def _interior(sk, rng, n=1, margin=0.3):
    """Poses inside the limits, away from them by margin (or a quarter of the range)."""
    p = random_inside(sk, rng, n)
    gap = np.minimum(margin, 0.25 * (sk.upper - sk.lower))
    return np.clip(p, sk.lower + gap, sk.upper - gap)


def _closed_form(jac, dv, m_inv):
    return m_inv @ jac.T @ np.linalg.solve(jac @ m_inv @ jac.T, dv)


@pytest.mark.parametrize("metric", ["identity", "diagonal"])
def test_step_is_the_closed_form_on_the_panda(metric, panda, rng):
    p = _interior(panda, rng)[0]
    target = _near_target(panda, rng, "panda_hand_tcp", p)
    con = ak.ik.Pose("panda_hand_tcp", target)
    m = None if metric == "identity" else rng.uniform(0.5, 5.0, panda.dof)
    new = ak.ik.differential_step(panda, p, [con], M=m, damping=0.0)
    jac = con.jacobian(panda, p)  # (6, P), full row rank
    assert np.linalg.matrix_rank(jac) == 6
    m_inv = np.eye(panda.dof) if m is None else np.diag(1.0 / m)
    expected = _closed_form(jac, -con.value(panda, p), m_inv)
    np.testing.assert_allclose(new - p, expected, atol=1e-10)
    assert expected[7] == 0.0  # the finger moves no constrained joint


def test_step_is_the_closed_form_with_a_full_metric(every_joint, rng):
    sk = every_joint
    p = _interior(sk, rng)[0]
    a = rng.normal(size=(sk.dof, sk.dof))
    m = a @ a.T + sk.dof * np.eye(sk.dof)
    t = _near_target(sk, rng, "g", p, 0.01)
    cons = [
        ak.ik.Pose("g", t),
        ak.ik.Position("c", sk.points(p, "c") + np.array([0.001, 0.0, -0.002])),
    ]
    new = ak.ik.differential_step(sk, p, cons, M=m, damping=0.0)
    jac = np.concatenate([c.jacobian(sk, p) for c in cons])  # (9, 16)
    assert np.linalg.matrix_rank(jac) == 9
    dv = -np.concatenate([c.value(sk, p) for c in cons])
    # M counts lengths in characteristic lengths: in the file's units it is D^-1 M D^-1
    d = np.where(sk.length_params, sk.characteristic_length, 1.0)
    m_inv = np.linalg.inv(m / np.outer(d, d))
    np.testing.assert_allclose(new - p, _closed_form(jac, dv, m_inv), atol=1e-10)


def test_stiff_joints_move_less(panda, rng):
    p = _interior(panda, rng)[0]
    con = ak.ik.Position(
        "panda_hand_tcp", panda.points(p, "panda_hand_tcp") + np.array([0.01, -0.01, 0.01])
    )
    free = ak.ik.differential_step(panda, p, [con], damping=0.0) - p
    stiff = np.ones(panda.dof)
    stiff[[0, 1]] = 100.0  # the shoulder
    stiffened = ak.ik.differential_step(panda, p, [con], M=stiff, damping=0.0) - p
    assert np.all(np.abs(stiffened[:2]) < 0.2 * np.abs(free[:2]))
    assert np.abs(stiffened[2:7]).sum() > np.abs(free[2:7]).sum()  # others take it up
    # both meet the linearized constraint
    jac = con.jacobian(panda, p)
    np.testing.assert_allclose(jac @ stiffened, -con.value(panda, p), atol=1e-12)


def test_nullspace_pull_keeps_the_linearized_constraint(panda, rng):
    p = _interior(panda, rng)[0]
    con = ak.ik.Position(
        "panda_hand_tcp", panda.points(p, "panda_hand_tcp") + np.array([0.02, 0.0, 0.0])
    )
    g = ak.ik.NaturalPose(np.zeros(panda.dof))
    plain = ak.ik.differential_step(panda, p, [con], damping=0.0) - p
    pulled = (
        ak.ik.differential_step(panda, p, [con], damping=0.0, objective=g, nullspace_gain=0.5) - p
    )
    jac = con.jacobian(panda, p)
    np.testing.assert_allclose(jac @ pulled, jac @ plain, atol=1e-12)
    assert np.linalg.norm(pulled - plain) > 1e-3
    assert g.value(p + pulled) < g.value(p + plain)


def _stretched_arm():
    b = SkeletonBuilder().add("j0", Revolute((0.0, 0.0, 1.0)))
    b = b.add("j1", Revolute((0.0, 0.0, 1.0)), parent="j0", offset=(1.0, 0.0, 0.0))
    b = b.add("j2", Revolute((0.0, 0.0, 1.0)), parent="j1", offset=(1.0, 0.0, 0.0))
    return b.add("tip", parent="j2", offset=(1.0, 0.0, 0.0)).build()


def test_damping_keeps_a_singular_step_finite_and_small():
    sk = _stretched_arm()  # straight along x at p = 0: J loses rank
    p = np.zeros(3)
    con = ak.ik.Position("tip", [3.5, 0.2, 0.0])  # out of reach
    new = ak.ik.differential_step(sk, p, [con])
    assert np.isfinite(new).all()
    assert np.linalg.norm(new) < 1.0
    assert abs(sk.points(new, "tip")[1] - 0.2) < 0.2  # it still turns toward the target
    with pytest.raises(InputError, match="singular"):
        ak.ik.differential_step(sk, p, [con], damping=0.0)  # undamped: singular system


def test_step_fraction_and_limits(panda, rng):
    p = _interior(panda, rng)[0]
    con = ak.ik.Position(
        "panda_hand_tcp", panda.points(p, "panda_hand_tcp") + np.array([0.01, 0.0, 0.0])
    )
    full = ak.ik.differential_step(panda, p, [con], damping=0.0) - p
    half = ak.ik.differential_step(panda, p, [con], damping=0.0, alpha=0.5) - p
    np.testing.assert_allclose(half, 0.5 * full, atol=1e-12)
    # a far target from a pose at the limits: the step stays inside them
    p0 = panda.clamp_to_limits(np.zeros(panda.dof))
    far = ak.ik.Position("panda_hand_tcp", [0.0, 0.6, 0.2])
    new = ak.ik.differential_step(panda, p0, [far])
    assert inside_limits(panda, new)


def test_batched_steps(panda, rng):
    p = _interior(panda, rng, 3)
    t = np.stack([_near_target(panda, rng, "panda_hand", p[i]) for i in range(3)])
    con = ak.ik.Pose("panda_hand", t)
    batch = ak.ik.differential_step(panda, p, [con])
    for i in range(3):
        one = ak.ik.differential_step(panda, p[i], [ak.ik.Pose("panda_hand", t[i])])
        np.testing.assert_allclose(batch[i], one, atol=1e-12)


def test_step_refuses_bad_options(panda):
    con = ak.ik.Position("panda_hand", [0.3, 0.0, 0.5])
    with pytest.raises(InputError, match="damping"):
        ak.ik.differential_step(panda, np.zeros(panda.dof), [con], damping=-1.0)
    with pytest.raises(InputError, match="M"):
        ak.ik.differential_step(panda, np.zeros(panda.dof), [con], M=np.ones(3))
    with pytest.raises(InputError, match="stiffness"):
        ak.ik.differential_step(panda, np.zeros(panda.dof), [con], M=np.zeros(panda.dof))
