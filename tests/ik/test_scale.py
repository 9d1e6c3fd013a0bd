"""IK does not depend on the unit of length: a figure and its targets scaled by s behave alike.

For s in {0.001, 0.01, 1, 100, 1000} every method reaches the same verdict in the same
number of iterations (+-1), with errors that scale with s; an explicit position tolerance
stays in the file's unit.
"""

from __future__ import annotations

import numpy as np
import pytest

import animkit as ak
from animkit.skeleton import Free, Prismatic, Revolute, SkeletonBuilder

SCALES = (0.001, 0.01, 1.0, 100.0, 1000.0)
CASES = [
    ("differential", "numba"),
    ("differential", "numpy"),
    ("penalty", "numpy"),
    ("sqp", "numpy"),
]


def free_arm(s: float) -> ak.Skeleton:
    """The issue's figure: a free root and two links (lengths 2 s)."""
    return (
        SkeletonBuilder()
        .add("root", Free("XYZ"))
        .add("a", Revolute((0.0, 0.0, 1.0)), parent="root")
        .add("b", Revolute((0.0, 1.0, 0.0)), parent="a", offset=(2.0 * s, 0.0, 0.0))
        .add("tip", parent="b", offset=(2.0 * s, 0.0, 0.0))
        .build()
    )


def slider_arm(s: float) -> ak.Skeleton:
    """A fixed base, revolute joints and a limited prismatic joint (lengths and angles)."""
    return (
        SkeletonBuilder()
        .add("base", Revolute((0.0, 0.0, 1.0)))
        .add("shoulder", Revolute((0.0, 1.0, 0.0)), parent="base", offset=(0.0, 0.0, 1.0 * s))
        .add(
            "slide",
            Prismatic((1.0, 0.0, 0.0)),
            parent="shoulder",
            offset=(1.0 * s, 0.0, 0.0),
            lower=-0.5 * s,
            upper=0.8 * s,
        )
        .add("wrist", Revolute((1.0, 0.0, 0.0)), parent="slide", offset=(0.5 * s, 0.0, 0.0))
        .add("hand", Revolute((0.0, 0.0, 1.0)), parent="wrist", offset=(0.3 * s, 0.0, 0.0))
        .add("tip", parent="hand", offset=(0.2 * s, 0.1 * s, 0.0))
        .build()
    )


def _run(method, backend, sk, cons, **kw):
    return ak.ik.solve(sk, cons, method=method, backend=backend, restarts=0, **kw)


def _check_alike(results, scales, what):
    base = results[scales.index(1.0)]
    for s, r in zip(scales, results, strict=True):
        assert np.array_equal(r.converged, base.converged), (what, s)
        assert np.abs(r.iterations - base.iterations).max() <= 1, (what, s)
        np.testing.assert_allclose(
            r.position_error / s, base.position_error, rtol=1e-2, atol=1e-10, err_msg=what
        )
        np.testing.assert_allclose(
            r.orientation_error, base.orientation_error, rtol=1e-2, atol=1e-10, err_msg=what
        )


@pytest.mark.parametrize(("method", "backend"), CASES)
def test_free_root_and_two_links_at_any_unit(method, backend):
    results = []
    for s in SCALES:
        sk = free_arm(s)
        res = _run(method, backend, sk, [ak.ik.Position("tip", np.array([3.0, 2.0, 1.0]) * s)])
        assert res.converged, (method, s, res.position_error)
        assert res.iterations <= 20
        p = res.params
        assert np.linalg.norm(sk.points(p, "tip") - np.array([3.0, 2.0, 1.0]) * s) <= 1e-6 * 4 * s
        results.append(res)
    _check_alike(results, list(SCALES), method)


@pytest.mark.parametrize(("method", "backend"), CASES)
def test_pose_targets_with_a_slider_at_any_unit(method, backend):
    rng = np.random.default_rng(3)
    sk1 = slider_arm(1.0)
    q = np.clip(rng.uniform(-1.0, 1.0, (6, sk1.dof)), sk1.lower, sk1.upper)
    t1 = sk1.joint_to_world(q, "tip")
    t1[-1, :3, 3] += (4.0, 0.0, 0.0)  # one unreachable target
    results = []
    for s in SCALES:
        sk = slider_arm(s)
        t = t1.copy()
        t[:, :3, 3] *= s
        results.append(_run(method, backend, sk, [ak.ik.Pose("tip", t)]))
    _check_alike(results, list(SCALES), method)
    assert not results[0].converged[-1]
    assert results[0].converged[:-1].sum() >= 3


def test_solve_motion_at_any_unit():
    times = np.linspace(0.0, 1.0, 11)
    keys = np.linspace(0.0, 1.0, 5)
    sk1 = slider_arm(1.0)
    # reachable targets: the hand's pose along a smooth joint-space path
    q = 0.4 * np.sin(np.outer(keys + 0.5, np.arange(1, sk1.dof + 1)))
    q = np.clip(q, sk1.lower + 0.01, sk1.upper - 0.01)
    results = []
    for s in SCALES:
        sk = slider_arm(s)
        scale = np.where(sk.length_params, s, 1.0)
        hand = sk.joint_to_world(q * scale, "tip")
        curve = ak.curves.cubic_spline(keys, hand[:, :3, 3])
        cons = [ak.ik.Position("tip", curve)]
        _, res = ak.ik.solve_motion(sk, cons, times, return_result=True)
        assert res.converged.sum() >= 9, (s, res.position_error / s)
        results.append(res)
    _check_alike(results, list(SCALES), "solve_motion")


def test_an_explicit_position_tolerance_stays_in_the_file_unit():
    sk = free_arm(100.0)  # centimetres
    target = np.array([300.0, 200.0, 100.0])
    loose = _run("differential", "numba", sk, [ak.ik.Position("tip", target)],
                 position_tolerance=50.0)  # fmt: skip
    assert loose.converged and loose.iterations <= 2
    assert loose.position_error <= 50.0
    tight = _run("differential", "numba", sk, [ak.ik.Position("tip", target)],
                 position_tolerance=1e-9)  # fmt: skip
    assert tight.position_error <= 1e-9


def test_sqp_that_reaches_the_target_in_centimetres_says_so():
    sk = free_arm(100.0)
    res = _run("sqp", "numpy", sk, [ak.ik.Position("tip", np.array([300.0, 200.0, 100.0]))])
    assert res.converged and res.position_error < 1e-7 * sk.characteristic_length
    assert res.kkt_residual is not None and res.kkt_residual < 1e-6


def test_characteristic_length_scales_with_the_figure():
    assert slider_arm(1.0).characteristic_length == pytest.approx(
        1.0 + 1.0 + 0.5 + 0.3 + np.hypot(0.2, 0.1)
    )
    assert slider_arm(250.0).characteristic_length == pytest.approx(
        250.0 * slider_arm(1.0).characteristic_length
    )
    sk = slider_arm(1.0)
    assert sk.length_params.tolist() == [False, False, True, False, False]
