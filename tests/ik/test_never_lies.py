"""IK never lies: what solve validates, differential_step validates; the compiled solver and
the numpy reference agree on the verdict and the errors, also where forward kinematics
overflows or the target is out of reach; degenerate inputs give an AnimkitError."""

from __future__ import annotations

import numpy as np
import pytest

import animkit as ak
from animkit.errors import AnimkitError, InputError
from animkit.skeleton import Revolute, SkeletonBuilder
from tests.ik.helpers import inside_limits


def _overflowing_arm() -> ak.Skeleton:
    """Offsets near the float limit: the tip's position overflows to inf (and the numpy
    forward kinematics gives NaN in its rotation)."""
    return (
        SkeletonBuilder()
        .add("a", Revolute((0.0, 0.0, 1.0)))
        .add("b", Revolute((0.0, 1.0, 0.0)), parent="a", offset=(1e308, 0.0, 0.0))
        .add("c", Revolute((0.0, 0.0, 1.0)), parent="b", offset=(1e308, 0.0, 0.0))
        .add("tip", parent="c", offset=(1.0, 0.0, 0.0))
        .build()
    )


def _zero_chain() -> ak.Skeleton:
    return (
        SkeletonBuilder()
        .add("a", Revolute((0.0, 0.0, 1.0)))
        .add("b", Revolute((0.0, 1.0, 0.0)), parent="a")
        .add("tip", parent="b")
        .build()
    )


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"alpha": 0.0}, "alpha"),
        ({"alpha": 1.5}, "alpha"),
        ({"alpha": float("nan")}, "alpha"),
        ({"nullspace_gain": float("inf")}, "nullspace_gain"),
        ({"nullspace_gain": -1.0}, "nullspace_gain"),
        ({"damping": float("nan")}, "damping"),
        ({"singular_threshold": 1e300}, "singular_threshold"),
        ({"singular_threshold": 0.0}, "singular_threshold"),
        ({"gain": 1.0}, "gain"),
    ],
)
def test_differential_step_refuses_what_solve_refuses(panda, options, match):
    con = ak.ik.Position("panda_hand", [0.3, 0.0, 0.5])
    with pytest.raises(InputError, match=match):
        ak.ik.differential_step(panda, np.zeros(panda.dof), [con], **options)


@pytest.mark.parametrize("face", ["solve", "step"])
def test_targets_and_starts_of_insane_magnitude_are_refused(panda, face):
    def run(con, p):
        if face == "solve":
            return ak.ik.solve(panda, con, p)
        return ak.ik.differential_step(panda, p, con)

    with pytest.raises(InputError, match="sane magnitude"):
        run(ak.ik.Position("panda_hand", [1e200, 0.0, 0.0]), np.zeros(panda.dof))
    far = np.eye(4)
    far[1, 3] = -1e20
    with pytest.raises(InputError, match="sane magnitude"):
        run(ak.ik.Pose("panda_hand", far), np.zeros(panda.dof))
    with pytest.raises(InputError, match="p0"):
        run(ak.ik.Position("panda_hand", [0.3, 0.0, 0.5]), np.full(panda.dof, 1e300))


def test_a_step_never_returns_nan():
    sk = _overflowing_arm()
    p = np.array([0.1, 0.2, 0.3])
    out = ak.ik.differential_step(sk, p, ak.ik.Position("tip", [1.0, 0.0, 0.0]))
    assert np.isfinite(out).all()
    np.testing.assert_array_equal(out, p)  # no finite step exists: the pose stays


@pytest.mark.parametrize("restarts", [0, 3])
@pytest.mark.parametrize("kind", ["position", "pose"])
def test_overflowing_kinematics_never_converge_and_both_backends_agree(kind, restarts):
    sk = _overflowing_arm()
    con = (
        ak.ik.Position("tip", [1.0, 0.0, 0.0])
        if kind == "position"
        else ak.ik.Pose("tip", np.eye(4))
    )
    got = {b: ak.ik.solve(sk, con, restarts=restarts, backend=b) for b in ("numba", "numpy")}
    for res in got.values():
        assert not res.converged
        assert res.position_error == np.inf  # not 0, not NaN
        assert np.isfinite(res.params).all() and inside_limits(sk, res.params)
    assert got["numba"].orientation_error == got["numpy"].orientation_error
    np.testing.assert_array_equal(got["numba"].attempts, got["numpy"].attempts)


@pytest.mark.parametrize("restarts", [0, 2])
def test_unreachable_targets_give_the_same_verdict_and_errors(panda, restarts):
    targets = np.array([[1.5, 0.4, 0.9], [0.0, 0.0, 2.0], [-1.2, 0.8, 0.3]])
    cons = [ak.ik.Position("panda_hand_tcp", targets)]
    a = ak.ik.solve(panda, cons, restarts=restarts, backend="numba")
    b = ak.ik.solve(panda, cons, restarts=restarts, backend="numpy")
    assert not a.converged.any() and not b.converged.any()
    np.testing.assert_allclose(a.position_error, b.position_error, rtol=1e-9)
    np.testing.assert_array_equal(a.attempts, b.attempts)
    # the reported error is the answer's
    reached = panda.points(a.params, "panda_hand_tcp")
    np.testing.assert_allclose(
        a.position_error, np.linalg.norm(reached - targets, axis=-1), rtol=1e-12
    )


def test_converged_means_within_tolerance(panda, rng):
    q = rng.uniform(panda.lower, panda.upper, (50, panda.dof))
    t = panda.joint_to_world(q, "panda_hand_tcp")
    for backend in ("numba", "numpy"):
        res = ak.ik.solve(panda, ak.ik.Pose("panda_hand_tcp", t), restarts=1, backend=backend)
        got = panda.joint_to_world(res.params, "panda_hand_tcp")
        pos = np.linalg.norm(got[:, :3, 3] - t[:, :3, 3], axis=-1)
        np.testing.assert_allclose(res.position_error, pos, rtol=1e-6, atol=1e-15)
        tol = 1e-7 * panda.characteristic_length
        assert np.all(pos[res.converged] <= tol * (1 + 1e-9))


@pytest.mark.parametrize("face", ["solve", "step"])
def test_a_zero_length_chain_is_refused(face):
    sk = _zero_chain()
    con = ak.ik.Position("tip", [1.0, 0.0, 0.0])
    with pytest.raises(AnimkitError, match="zero length"):
        if face == "solve":
            ak.ik.solve(sk, con)
        else:
            ak.ik.differential_step(sk, np.zeros(sk.dof), con)
    # an orientation on the same chain is a fine problem
    res = ak.ik.solve(sk, ak.ik.Orientation("tip", np.eye(3)))
    assert res.converged


def test_an_undamped_singular_step_is_an_error_not_a_linalg_error():
    sk = (
        SkeletonBuilder()
        .add("j0", Revolute((0.0, 0.0, 1.0)))
        .add("j1", Revolute((0.0, 0.0, 1.0)), parent="j0", offset=(1.0, 0.0, 0.0))
        .add("tip", parent="j1", offset=(1.0, 0.0, 0.0))
        .build()
    )
    con = ak.ik.Position("tip", [3.0, 0.5, 0.0])  # rows: x, y, z; z never moves
    with pytest.raises(InputError, match="singular"):
        ak.ik.differential_step(sk, np.zeros(2), con, damping=0.0)
    out = ak.ik.differential_step(sk, np.zeros(2), con)  # adaptive damping: finite
    assert np.isfinite(out).all()
