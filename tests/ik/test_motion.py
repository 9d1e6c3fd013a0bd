"""IK over time: curve targets -> a Motion, warm-started frame to frame."""

from __future__ import annotations

import numpy as np
import pytest

import animkit as ak
from animkit.errors import InputError
from animkit.rotations import quat_from_axis_angle


def _circle(center, radius, times):
    angle = 2.0 * np.pi * times / times[-1]
    return center + radius * np.stack([np.cos(angle), np.sin(angle), 0.0 * angle], axis=-1)


def test_panda_follows_a_keyframed_circle_without_flips(panda):
    keys = np.linspace(0.0, 2.0, 9)
    curve = ak.curves.cubic_spline(keys, _circle(np.array([0.45, 0.0, 0.45]), 0.12, keys))
    times = np.linspace(0.0, 2.0, 121)  # 60 fps
    down = np.diag([1.0, -1.0, -1.0])  # the gripper pointing down, held all along
    cons = [ak.ik.Position("panda_hand_tcp", curve), ak.ik.Orientation("panda_hand_tcp", down)]
    p0 = ak.ik.solve(panda, [c.at(times[:1]) for c in cons], restarts=20).params[0]
    motion, res = ak.ik.solve_motion(panda, cons, times, p0, return_result=True)
    assert isinstance(motion, ak.Motion)
    assert motion.params.shape == (121, panda.dof)
    assert motion.frame_time == pytest.approx(1.0 / 60.0) and motion.start_time == 0.0
    assert res.converged.all()
    np.testing.assert_allclose(
        panda.points(motion.params, "panda_hand_tcp"), curve(times), atol=1e-5
    )
    # continuity: no joint jumps between frames (a flip would move some joint by ~pi)
    jumps = np.abs(np.diff(motion.params, axis=0)).max()
    assert jumps < 0.1
    assert res.iterations[1:].max() <= 10  # the warm start is close


def test_motion_numba_equals_numpy(panda):
    times = np.linspace(0.0, 0.5, 11)
    target = ak.curves.linear([0.0, 0.5], [[0.4, -0.2, 0.5], [0.4, 0.2, 0.4]])
    con = ak.ik.Position("panda_hand_tcp", target)
    fast = ak.ik.solve_motion(panda, [con], times, backend="numba", restarts=5)
    ref = ak.ik.solve_motion(panda, [con], times, backend="numpy", restarts=5)
    np.testing.assert_allclose(fast.params, ref.params, atol=1e-8)


def test_motion_on_the_bvh_skeleton_follows_the_capture(bvh, bvh_motion):
    """Retarget the captured left hand and right foot paths onto the skeleton with its
    root fixed at frame 0, every frame warm-started."""
    frames = slice(0, 240, 4)
    params = bvh_motion.params[frames].copy()
    params[:, :6] = params[0, :6]  # the capture with its root held: reachable paths
    times = bvh_motion.times[frames]
    hand = ak.curves.linear(times, bvh.points(params, "LeftHand"))
    foot = ak.curves.linear(times, bvh.points(params, "RightFoot"))
    p0 = params[0].copy()
    cons = [ak.ik.Position("LeftHand", hand), ak.ik.Position("RightFoot", foot)]
    motion, res = ak.ik.solve_motion(
        bvh, cons, times, p0, locked="Hips", return_result=True, position_tolerance=1e-4
    )
    assert res.converged.all()
    np.testing.assert_array_equal(motion.params[:, :6], np.broadcast_to(p0[:6], (60, 6)))
    np.testing.assert_allclose(bvh.points(motion.params, "LeftHand"), hand(times), atol=1e-4)
    captured = np.abs(np.diff(params, axis=0)).max()
    assert np.abs(np.diff(motion.params, axis=0)).max() < 2.0 * captured


def test_orientation_from_a_quaternion_curve(panda):
    times = np.linspace(0.0, 1.0, 21)
    q = quat_from_axis_angle([[0.0, 0.0, 1.0]] * 2, [0.0, 0.8])
    base = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])  # (w, x, y, z)
    spin = ak.rotations.quat_multiply(q, base[1])
    curve = ak.curves.slerp([0.0, 1.0], spin)
    cons = [
        ak.ik.Orientation("panda_hand_tcp", curve),
        ak.ik.Position("panda_hand_tcp", [0.4, 0.0, 0.4]),
    ]
    p0 = ak.ik.solve(panda, [c.at(times[:1]) for c in cons], restarts=20).params[0]
    motion, res = ak.ik.solve_motion(panda, cons, times, p0, return_result=True)
    assert res.converged.all()
    assert np.abs(np.diff(motion.params, axis=0)).max() < 0.2


def test_bad_frame_times(panda):
    con = ak.ik.Position("panda_hand_tcp", [0.4, 0.0, 0.4])
    with pytest.raises(InputError, match="equally spaced"):
        ak.ik.solve_motion(panda, [con], [0.0, 0.1, 0.3])
    with pytest.raises(InputError, match="F >= 2"):
        ak.ik.solve_motion(panda, [con], [0.0])
    with pytest.raises(InputError, match="one value per frame"):
        ak.ik.solve_motion(panda, [ak.ik.Position("panda_hand_tcp", np.zeros((3, 3)))], [0.0, 0.1])
