"""The pole constraint of a two-bone chain: its Jacobian by finite differences, and the
solvers putting the elbow in the plane of shoulder, hand and pole (numpy geometry), on
the pole's side, where the analytic two-bone solution puts it."""

from __future__ import annotations

import numpy as np
import pytest

import animkit as ak
from animkit.errors import InputError
from animkit.ik.pole import PolePlane
from animkit.scenegraph import two_bone_ik
from animkit.skeleton import Ball, Revolute, SkeletonBuilder
from tests.fd import assert_derivative


def arm() -> ak.Skeleton:
    return (
        SkeletonBuilder()
        .add("shoulder", Ball("ZXY"), offset=(0.0, 1.0, 0.0))
        .add("elbow", Revolute((0.0, 0.0, 1.0)), parent="shoulder", offset=(0.3, 0.0, 0.0))
        .add("hand", Ball("ZXY"), parent="elbow", offset=(0.25, 0.0, 0.0))
        .build()
    )


def plane_distance(sk: ak.Skeleton, p: np.ndarray, pole: np.ndarray) -> np.ndarray:
    r, m, e = (sk.points(p, j) for j in ("shoulder", "elbow", "hand"))
    n = np.cross(e - r, pole - r)
    return np.sum(n * (m - r), axis=-1) / np.linalg.norm(n, axis=-1)


def swing(sk: ak.Skeleton, p: np.ndarray, pole: np.ndarray) -> np.ndarray:
    """The elbow's distance from the shoulder-hand line times its angle from the pole's
    half-plane (SciPy's rotation about that line, by the angle, turns it into it)."""
    from scipy.spatial.transform import Rotation

    r, m, e = (sk.points(p, j) for j in ("shoulder", "elbow", "hand"))
    k = (e - r) / np.linalg.norm(e - r, axis=-1, keepdims=True)
    mp = (m - r) - np.sum((m - r) * k, axis=-1, keepdims=True) * k
    pp = (pole - r) - np.sum((pole - r) * k, axis=-1, keepdims=True) * k
    angle = np.arctan2(np.sum(k * np.cross(mp, pp), axis=-1), np.sum(mp * pp, axis=-1))
    turned = Rotation.from_rotvec(k * angle[:, None]).apply(mp)
    cross = np.cross(turned, pp)
    assert np.allclose(cross, 0.0, atol=1e-12) and np.all(np.sum(turned * pp, axis=-1) > 0)
    return np.linalg.norm(mp, axis=-1) * angle


def test_residual_is_the_swing_from_the_pole_and_its_jacobian_matches_fd() -> None:
    sk = arm()
    rng = np.random.default_rng(3)
    p = rng.uniform(-1.0, 1.0, (5, sk.dof))
    pole = np.array([0.2, 1.1, 0.8])
    c = PolePlane("elbow", "shoulder", "hand", pole)
    np.testing.assert_allclose(c.value(sk, p)[:, 0], swing(sk, p, pole), atol=1e-14)
    assert_derivative(lambda x: c.value(sk, x), lambda x: c.jacobian(sk, x), p, atol=1e-8)


@pytest.mark.parametrize("method", ["differential", "penalty", "sqp"])
def test_solvers_put_the_elbow_in_the_pole_plane(method: str) -> None:
    sk = arm()
    target = np.array([0.35, 0.8, 0.2])
    pole = np.array([0.1, 1.4, -0.6])
    p0 = np.zeros(sk.dof)
    p0[sk.param_index("elbow.angle")] = 0.6
    p0[sk.param_index("shoulder.x")] = -1.2  # the elbow starts on the far side
    cons = [ak.ik.Position("hand", target), PolePlane("elbow", "shoulder", "hand", pole)]
    res = ak.ik.solve(sk, cons, p0=p0, method=method, position_tolerance=1e-12)
    assert res.converged
    assert abs(plane_distance(sk, res.params, pole)) < 1e-9
    np.testing.assert_allclose(sk.points(res.params, "hand"), target, atol=1e-9)
    middle, _ = two_bone_ik(sk.points(res.params, "shoulder"), target, pole, 0.3, 0.25)
    np.testing.assert_allclose(sk.points(res.params, "elbow"), middle, atol=1e-6)


def test_time_varying_pole_and_bad_joints() -> None:
    c = PolePlane("elbow", "shoulder", "hand", lambda t: np.stack([t, t, t], axis=-1))
    assert c.time_varying
    np.testing.assert_allclose(c.at(np.array([0.5, 1.0])).target, [[0.5] * 3, [1.0] * 3])
    with pytest.raises(InputError, match="three different joints"):
        PolePlane("elbow", "elbow", "hand", [0, 0, 1])
