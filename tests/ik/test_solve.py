"""``animkit.ik.solve``: every method on the Panda, the human model and a BVH skeleton;
answers checked with Pinocchio; batches, restarts, limits, unreachable and singular
targets, the compiled path against the numpy reference, bad input."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given
from hypothesis import strategies as st

import animkit as ak
from animkit.errors import InputError
from animkit.ik import _kernel
from animkit.skeleton import Revolute, SkeletonBuilder
from tests.ik.helpers import inside_limits, random_inside


def _pinocchio_tcp(panda_path, panda, params):
    """World transforms (N, 4, 4) of panda_hand_tcp by Pinocchio (an independent FK)."""
    model = pin.buildModelFromUrdf(str(panda_path))
    data = model.createData()
    frame = model.getFrameId("panda_hand_tcp")
    out = []
    for p in np.atleast_2d(params):
        q = np.zeros(model.nq)
        for j in range(1, model.njoints):
            name = model.names[j]
            source = name if panda.has_param(name) else "panda_finger_joint1"  # the mimic
            q[model.joints[j].idx_q] = p[panda.param_index(source)]
        pin.framesForwardKinematics(model, data, q)
        out.append(data.oMf[frame].homogeneous.copy())
    return np.array(out)


def _angle(r):
    return np.arccos(np.clip((np.trace(r, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0))


def _check_pose(panda_path, panda, params, targets, pos_tol=1e-5, ori_tol=1e-5):
    got = _pinocchio_tcp(panda_path, panda, params)
    pos = np.linalg.norm(got[:, :3, 3] - targets[:, :3, 3], axis=-1)
    ori = _angle(got[:, :3, :3] @ np.swapaxes(targets[:, :3, :3], -1, -2))
    assert np.all(pos < pos_tol), pos.max()
    assert np.all(ori < ori_tol), ori.max()


def test_differential_solves_panda_full_pose_from_the_stretched_arm(panda, panda_path, rng):
    q = random_inside(panda, rng, 40)
    t = panda.joint_to_world(q, "panda_hand_tcp")
    res = ak.ik.solve(panda, [ak.ik.Pose("panda_hand_tcp", t)], restarts=30)
    assert res.converged.all()
    assert inside_limits(panda, res.params)
    assert np.all(res.position_error < 1e-6) and np.all(res.orientation_error < 1e-6)
    _check_pose(panda_path, panda, res.params, t)
    assert res.iterations.shape == (40,) and np.all(res.attempts >= 1)


@pytest.mark.parametrize("method", ["differential", "penalty", "sqp"])
def test_every_method_on_the_panda_two_effectors(method, panda, panda_path, rng):
    q = np.clip(random_inside(panda, rng, 3), panda.lower + 0.1, panda.upper - 0.1)
    t = panda.joint_to_world(q, "panda_hand_tcp")
    cons = [
        ak.ik.Pose("panda_hand_tcp", t),
        ak.ik.Position("panda_link4", panda.points(q, "panda_link4"), point=(0.0, 0.0, 0.0)),
    ]
    start = panda.clamp_to_limits(q + rng.uniform(-0.3, 0.3, q.shape))
    res = ak.ik.solve(panda, cons, start, method=method, restarts=5)
    assert res.converged.all()
    assert inside_limits(panda, res.params)
    _check_pose(panda_path, panda, res.params, t)
    np.testing.assert_allclose(res.params @ np.eye(panda.dof), res.params)
    np.testing.assert_allclose(
        panda.points(res.params, "panda_link4"), panda.points(q, "panda_link4"), atol=1e-5
    )


@pytest.mark.parametrize("method", ["differential", "penalty", "sqp"])
def test_every_method_on_the_bvh_skeleton(method, bvh, bvh_motion):
    """Hands and a foot of a CMU skeleton to where another frame had them, root fixed."""
    goal = bvh_motion.params[[150, 700]]
    start = bvh_motion.params[[170, 730]]
    cons = [
        ak.ik.Pose("LeftHand", bvh.joint_to_world(goal, "LeftHand")),
        ak.ik.Position("RightHand", bvh.points(goal, "RightHand")),
        ak.ik.Position("RightFoot", bvh.points(goal, "RightFoot"), point=(0.0, -1.0, 0.0)),
    ]
    res = ak.ik.solve(
        bvh, cons, start, method=method, locked="Hips", position_tolerance=1e-5,
        orientation_tolerance=1e-5,
    )  # fmt: skip
    assert res.converged.all()
    np.testing.assert_array_equal(res.params[:, :6], start[:, :6])
    for c in cons:
        pos, ori = c.errors(c.value(bvh, res.params))
        assert np.all(pos < 1e-5) and np.all(ori < 1e-5)


def test_human_left_hand_with_the_pelvis_fixed(human, rng):
    q = random_inside(human, rng, 20)
    t = human.joint_to_world(q, "left_hand")
    res = ak.ik.solve(human, [ak.ik.Pose("left_hand", t)], restarts=20)
    assert res.converged.all()
    assert inside_limits(human, res.params)
    np.testing.assert_allclose(human.joint_to_world(res.params, "left_hand"), t, atol=1e-5)
    legs = [human.param_index(n) for n in ("left_knee_Z", "right_hip_X")]
    np.testing.assert_array_equal(
        res.params[:, legs],
        np.broadcast_to(human.clamp_to_limits(np.zeros(human.dof))[legs], (20, 2)),
    )


@pytest.mark.parametrize("method", ["differential", "penalty", "sqp"])
def test_batch_agrees_with_single_solves(method, panda, rng):
    q = np.clip(random_inside(panda, rng, 4), panda.lower + 0.1, panda.upper - 0.1)
    t = panda.joint_to_world(q, "panda_hand_tcp")
    start = panda.clamp_to_limits(q + 0.2)
    kw = {"method": method, "restarts": 2}
    batch = ak.ik.solve(panda, [ak.ik.Pose("panda_hand_tcp", t)], start, **kw)
    for i in range(4):
        one = ak.ik.solve(panda, [ak.ik.Pose("panda_hand_tcp", t[i])], start[i], **kw)
        np.testing.assert_allclose(one.params, batch.params[i], atol=1e-9)
        assert one.iterations == batch.iterations[i]
        assert one.converged == batch.converged[i]


def test_leading_batch_shapes_broadcast(panda, rng):
    q = random_inside(panda, rng, 6).reshape(2, 3, panda.dof)
    t = panda.joint_to_world(q, "panda_hand_tcp")
    res = ak.ik.solve(
        panda,
        [ak.ik.Pose("panda_hand_tcp", t), ak.ik.Position("panda_link2", [0.0, 0.0, 0.333])],
        restarts=10,
    )
    assert res.params.shape == (2, 3, panda.dof)
    for name in ("converged", "position_error", "orientation_error", "iterations", "attempts"):
        assert getattr(res, name).shape == (2, 3)


def test_compiled_solver_matches_the_numpy_reference(panda, bvh, bvh_motion, rng):
    q = random_inside(panda, rng, 12)
    t = panda.joint_to_world(q, "panda_hand_tcp")
    kw = {"restarts": 6, "objective": ak.ik.NaturalPose(np.zeros(panda.dof), np.linspace(1, 2, 8))}
    fast = ak.ik.solve(panda, [ak.ik.Pose("panda_hand_tcp", t)], backend="numba", **kw)
    ref = ak.ik.solve(panda, [ak.ik.Pose("panda_hand_tcp", t)], backend="numpy", **kw)
    np.testing.assert_array_equal(fast.converged, ref.converged)
    np.testing.assert_allclose(fast.params, ref.params, atol=1e-8)
    assert np.mean(fast.iterations == ref.iterations) >= 0.9
    # a BVH skeleton, two effectors, a diagonal metric
    goal = bvh_motion.params[[300]]
    cons = [
        ak.ik.Position("LeftHand", bvh.points(goal, "LeftHand")),
        ak.ik.Orientation("RightHand", bvh.joint_to_world(goal, "RightHand")[:, :3, :3]),
    ]
    m = np.linspace(1.0, 3.0, bvh.dof)
    start = bvh_motion.params[[320]]
    fast = ak.ik.solve(bvh, cons, start, M=m, locked="Hips", backend="numba")
    ref = ak.ik.solve(bvh, cons, start, M=m, locked="Hips", backend="numpy")
    assert fast.converged.all() and ref.converged.all()
    np.testing.assert_allclose(fast.params, ref.params, atol=1e-8)


def test_parallel_batches_equal_serial_ones(panda, rng, monkeypatch):
    q = random_inside(panda, rng, _kernel.PARALLEL_FROM)
    con = ak.ik.Position("panda_hand_tcp", panda.points(q, "panda_hand_tcp"))
    parallel = ak.ik.solve(panda, [con], restarts=5)
    monkeypatch.setattr(_kernel, "PARALLEL_FROM", 10**9)
    serial = ak.ik.solve(panda, [con], restarts=5)
    # the same iterations and attempts; the answers to the last bits, except that kernels
    # compiled afresh in one process may contract multiply-adds differently (FMA)
    np.testing.assert_array_equal(parallel.iterations, serial.iterations)
    np.testing.assert_array_equal(parallel.attempts, serial.attempts)
    np.testing.assert_allclose(parallel.params, serial.params, rtol=0, atol=1e-12)
    assert parallel.converged.all()


def test_restarts_are_seeded_and_independent_of_batch_order(panda, rng):
    q = random_inside(panda, rng, 8)
    t = panda.joint_to_world(q, "panda_hand_tcp")
    a = ak.ik.solve(panda, [ak.ik.Pose("panda_hand_tcp", t)], restarts=20)
    b = ak.ik.solve(panda, [ak.ik.Pose("panda_hand_tcp", t[::-1])], restarts=20)
    np.testing.assert_array_equal(a.params, b.params[::-1])
    assert a.attempts.max() > 1  # the restarts were used
    ref = ak.ik.solve(panda, [ak.ik.Pose("panda_hand_tcp", t)], restarts=20, backend="numpy")
    np.testing.assert_array_equal(a.attempts, ref.attempts)


def test_restarts_rescue_what_a_single_attempt_misses(panda, rng):
    q = random_inside(panda, rng, 30)
    t = panda.joint_to_world(q, "panda_hand_tcp")
    once = ak.ik.solve(panda, [ak.ik.Pose("panda_hand_tcp", t)], restarts=0)
    many = ak.ik.solve(panda, [ak.ik.Pose("panda_hand_tcp", t)], restarts=30)
    assert not once.converged.all()
    assert many.converged.all()
    # with restarts to follow, an attempt stops early at a stall (E down by less than
    # STALL_RATIO over STALL_WINDOW iterations): most problems that converge alone still
    # converge at the first attempt, a few slow ones are cut short for a restart
    assert (many.attempts[once.converged] == 1).mean() >= 0.85


@pytest.mark.parametrize("method", ["differential", "penalty", "sqp"])
def test_unreachable_target_gives_the_closest_pose(method, panda, rng):
    target = np.array([1.5, 0.4, 0.9])  # beyond the arm's reach
    res = ak.ik.solve(panda, [ak.ik.Position("panda_hand_tcp", target)], method=method, restarts=3)
    assert not res.converged
    assert np.isfinite(res.params).all() and inside_limits(panda, res.params)
    assert np.isfinite(res.position_error)
    reach = panda.points(random_inside(panda, rng, 4000), "panda_hand_tcp")
    best = np.linalg.norm(reach - target, axis=-1).min()
    assert res.position_error <= best + 1e-3
    assert res.position_error == pytest.approx(
        np.linalg.norm(panda.points(res.params, "panda_hand_tcp") - target)
    )


def _stretched_arm():
    b = SkeletonBuilder().add("j0", Revolute((0.0, 0.0, 1.0)))
    b = b.add("j1", Revolute((0.0, 0.0, 1.0)), parent="j0", offset=(1.0, 0.0, 0.0))
    b = b.add("j2", Revolute((0.0, 0.0, 1.0)), parent="j1", offset=(1.0, 0.0, 0.0))
    return b.add("tip", parent="j2", offset=(1.0, 0.0, 0.0)).build()


@pytest.mark.parametrize("method", ["differential", "penalty", "sqp"])
def test_singular_start_and_singular_target(method):
    sk = _stretched_arm()
    # from the singular straight arm to a reachable point
    res = ak.ik.solve(sk, [ak.ik.Position("tip", [1.2, 1.5, 0.0])], np.zeros(3), method=method)
    assert res.converged and np.isfinite(res.params).all()
    # a target on the boundary of the workspace (the arm must end straight): finite,
    # and close
    res = ak.ik.solve(sk, [ak.ik.Position("tip", [0.0, 3.0, 0.0])], [0.3, -0.2, 0.4], method=method)
    assert np.isfinite(res.params).all()
    assert res.position_error < 1e-3


def test_objective_pulls_the_redundant_joints(panda, rng):
    q = np.clip(random_inside(panda, rng, 1), panda.lower + 0.3, panda.upper - 0.3)
    con = ak.ik.Position("panda_hand_tcp", panda.points(q, "panda_hand_tcp"))
    natural = ak.ik.NaturalPose(q[0])
    start = panda.clamp_to_limits(q + 0.3)
    plain = ak.ik.solve(panda, [con], start, nullspace_gain=0.0)
    pulled = ak.ik.solve(panda, [con], start, objective=natural, nullspace_gain=0.5)
    assert plain.converged.all() and pulled.converged.all()
    assert natural.value(pulled.params) < natural.value(plain.params)


def test_locked_parameters_keep_their_values(panda, rng):
    q = random_inside(panda, rng, 1)[0]
    con = ak.ik.Position("panda_hand_tcp", panda.points(q, "panda_hand_tcp"))
    res = ak.ik.solve(panda, [con], q + 0.1, locked=["panda_joint1", 6])
    assert res.params[0] == pytest.approx(q[0] + 0.1) and res.params[6] == pytest.approx(q[6] + 0.1)


@given(seed=st.integers(0, 2**31 - 1))
def test_reachable_position_targets_are_reached(panda, seed):
    rng = np.random.default_rng(seed)
    q = random_inside(panda, rng, 1)[0]
    target = panda.points(q, "panda_hand_tcp")
    res = ak.ik.solve(panda, [ak.ik.Position("panda_hand_tcp", target)], restarts=20, seed=seed)
    assert res.converged
    # the default tolerance: 1e-7 characteristic lengths
    error = np.linalg.norm(panda.points(res.params, "panda_hand_tcp") - target)
    assert error < 1e-7 * panda.characteristic_length
    assert inside_limits(panda, res.params)


# --------------------------------------------------------------------------- bad input


def test_bad_input_is_refused(panda):
    con = ak.ik.Position("panda_hand", [0.3, 0.0, 0.5])
    with pytest.raises(InputError, match=r"target: expected finite numbers, found nan"):
        ak.ik.solve(panda, [ak.ik.Position("panda_hand", [0.3, np.nan, 0.5])])
    with pytest.raises(InputError, match=r"p0: expected finite numbers"):
        ak.ik.solve(panda, [con], np.full(panda.dof, np.nan))
    with pytest.raises(InputError, match=r"p0: expected shape \(\.\.\., 8\)"):
        ak.ik.solve(panda, [con], np.zeros(3))
    with pytest.raises(InputError, match="method"):
        ak.ik.solve(panda, [con], method="magic")
    with pytest.raises(InputError, match="optimizer"):
        ak.ik.solve(panda, [con], method="penalty", optimizer="adam")
    with pytest.raises(InputError, match="backend"):
        ak.ik.solve(panda, [con], backend="gpu")
    with pytest.raises(InputError, match="restarts"):
        ak.ik.solve(panda, [con], restarts=-1)
    with pytest.raises(InputError, match="at least one constraint"):
        ak.ik.solve(panda, [])
    with pytest.raises(InputError, match="do not broadcast"):
        ak.ik.solve(
            panda,
            [
                ak.ik.Position("panda_hand", np.zeros((2, 3))),
                ak.ik.Position("panda_link3", np.zeros((3, 3))),
            ],
        )
    with pytest.raises(InputError, match="varies in time"):
        ak.ik.solve(
            panda, [ak.ik.Position("panda_hand", ak.curves.linear([0, 1], [[0, 0, 0], [1, 1, 1]]))]
        )
    with pytest.raises(InputError, match="compiled solver"):
        ak.ik.solve(
            panda,
            [con],
            backend="numba",
            objective=ak.ik.FunctionObjective(
                lambda p: p[..., 0],
                lambda p: np.ones_like(p),
                lambda p: np.zeros((*p.shape, p.shape[-1])),
            ),
        )
    with pytest.raises(ak.errors.UnknownNameError, match="unknown joint or parameter"):
        ak.ik.solve(panda, [con], locked=["elbow"])
