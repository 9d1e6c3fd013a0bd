"""Aim / look-at, follow-path (constant speed by SciPy's quadrature, banking against the
coordinated-turn angle) and the pole of a two-joint chain."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import quad

import animkit as ak
from animkit.errors import InputError
from animkit.scenegraph import (
    Aim,
    ArcLength,
    FollowPath,
    LookAt,
    Node,
    Pole,
    SceneGraph,
    two_bone_ik,
)

coords = st.lists(st.floats(-5, 5), min_size=3, max_size=3)


def translate(p) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = p
    return m


def unit(v):
    return np.asarray(v, float) / np.linalg.norm(v)


@given(coords, coords, st.sampled_from([(0, 0, 1), (1, 0, 0), (0, -1, 0), (1, 1, 0)]))
def test_aimed_axis_points_at_the_target(own, target, axis):
    d = np.subtract(target, own)
    if np.linalg.norm(d) < 1e-3:
        return
    up = (0, 1, 0) if abs(unit(axis)[1]) < 0.9 else (1, 0, 0)
    g = SceneGraph(
        [
            Node("o", translate(own), constraints=[Aim("t", axis=axis, up=up)]),
            Node("t", translate(target)),
        ]
    )
    x = g.evaluate(0.0)["o"]
    r = x[:3, :3]
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-12)
    aimed = r @ unit(axis)
    assert np.linalg.norm(aimed - unit(d)) < 1e-9
    np.testing.assert_array_equal(x[:3, 3], own)
    # the up axis (its part across the aimed axis) lies in the plane of the aim
    # and world +Y, on the +Y side
    up_perp = unit(unit(up) - np.dot(unit(up), unit(axis)) * unit(axis))
    ups = r @ up_perp
    if np.linalg.norm(np.cross(unit(d), [0, 1, 0])) > 1e-6:
        assert abs(np.dot(ups, np.cross(unit(d), [0, 1, 0]))) < 1e-9
        assert ups[1] >= -1e-12


def test_look_at_matches_the_cameras_own_basis(rng):
    t = np.linspace(0, 1, 5)
    eye = rng.normal(size=(5, 3)) * 4
    tgt = rng.normal(size=(5, 3))
    locals_ = np.broadcast_to(np.eye(4), (5, 4, 4)).copy()
    locals_[:, :3, 3] = eye
    targets = np.broadcast_to(np.eye(4), (5, 4, 4)).copy()
    targets[:, :3, 3] = tgt
    g = SceneGraph([Node("cam", locals_, constraints=[LookAt("t")]), Node("t", targets)])
    x = g.evaluate(t)["cam"]
    cam = ak.render.Camera(eye, tgt, up=(0, 1, 0))
    np.testing.assert_allclose(x, cam.camera_to_world(), atol=1e-12)


def path_curve():
    return ak.curves.catmull_rom(
        [0.0, 1.0, 2.0, 3.0, 4.0],
        [[0, 0, 0], [2, 1, 0], [3, 0, 2], [5, 2, 2], [6, 0, 0]],
    )


def test_follow_path_moves_at_constant_speed():
    c = path_curve()
    fp = FollowPath(c, start=0.5, duration=2.0)
    t = 0.5 + np.arange(49) / 24.0
    g = SceneGraph([Node("car", constraints=[fp])])
    pos = g.evaluate(t)["car"][:, :3, 3]
    table = ArcLength(c)
    u = table.parameter(np.linspace(0, 1, 49) * table.length)
    np.testing.assert_allclose(c(u), pos, atol=1e-12)
    speed = lambda x: np.linalg.norm(c.derivative(x))  # noqa: E731
    steps = [quad(speed, a, b, epsabs=1e-13, epsrel=1e-13)[0] for a, b in itertools.pairwise(u)]
    total = quad(speed, 0.0, 4.0, limit=200, epsabs=1e-13)[0]
    np.testing.assert_allclose(steps, total / 48, atol=1e-6 * total / 48)
    assert max(abs(np.diff(steps))) < 1e-9
    np.testing.assert_allclose(pos[[0, -1]], [[0, 0, 0], [6, 0, 0]], atol=1e-12)


def test_follow_path_orients_along_the_tangent_and_banks_into_turns():
    # a circle of radius R in the ground plane, travelled at speed v
    radius, v = 3.0, 6.0
    ang = np.linspace(0, 2 * np.pi, 257)
    pts = np.stack([radius * np.cos(ang), np.zeros_like(ang), radius * np.sin(ang)], -1)
    pts[-1] = pts[0]
    circle = ak.curves.cubic_spline(ang, pts, bc="periodic")
    length = ArcLength(circle).length
    fp = FollowPath(circle, duration=length / v, banking=True, gravity=9.81)
    t = np.linspace(0.2, 0.8, 7) * length / v
    x = SceneGraph([Node("plane", constraints=[fp])]).evaluate(t)["plane"]
    tangent = x[:, :3, :3] @ [0, 0, 1]
    deriv = circle.derivative(ArcLength(circle).parameter(v * t))
    np.testing.assert_allclose(tangent, deriv / np.linalg.norm(deriv, axis=-1)[:, None], atol=1e-12)
    up = x[:, :3, :3] @ [0, 1, 0]
    bank = np.arccos(np.clip(up[:, 1], -1, 1))
    np.testing.assert_allclose(bank, np.arctan(v**2 / (9.81 * radius)), atol=1e-4)
    inward = -x[:, :3, 3] / np.linalg.norm(x[:, :3, 3], axis=-1)[:, None]
    assert np.all(np.sum(up * inward, axis=-1) > 0)  # tilted towards the centre
    flat = FollowPath(circle, duration=length / v)
    y = SceneGraph([Node("p", constraints=[flat])]).evaluate(t)["p"]
    np.testing.assert_allclose(y[:, :3, :3] @ [0, 1, 0], np.tile([0, 1, 0], (7, 1)), atol=1e-12)


def test_follow_path_refuses_a_scalar_curve():
    with pytest.raises(InputError, match="3 components"):
        FollowPath(ak.curves.linear([0, 1], [0, 1]))


def test_pole_puts_the_middle_joint_in_the_plane_of_root_effector_and_pole(rng):
    t = np.zeros(40)
    root = rng.normal(size=(40, 3))
    effector = root + rng.normal(size=(40, 3))
    mid = root + rng.normal(size=(40, 3))
    pole = rng.normal(size=(40, 3)) * 3

    def at(p):
        m = np.broadcast_to(np.eye(4), (len(p), 4, 4)).copy()
        m[:, :3, 3] = p
        return m

    g = SceneGraph(
        [
            Node("elbow", at(mid), constraints=[Pole("shoulder", "hand", "pole")]),
            Node("shoulder", at(root)),
            Node("hand", at(effector)),
            Node("pole", at(pole)),
        ]
    )
    m = g.evaluate(t)["elbow"][:, :3, 3]
    a, b, p = m - root, effector - root, pole - root
    normal = np.cross(b, p)
    normal /= np.linalg.norm(normal, axis=-1)[:, None]
    assert np.max(np.abs(np.sum(a * normal, axis=-1))) < 1e-12
    k = b / np.linalg.norm(b, axis=-1)[:, None]
    side = lambda v: v - np.sum(v * k, -1)[:, None] * k  # noqa: E731
    assert np.all(np.sum(side(a) * side(p), axis=-1) > 0)  # on the pole's side
    np.testing.assert_allclose(np.linalg.norm(a, axis=-1), np.linalg.norm(mid - root, axis=-1))
    np.testing.assert_allclose(
        np.linalg.norm(m - effector, axis=-1), np.linalg.norm(mid - effector, axis=-1)
    )


def test_two_bone_ik_reaches_and_bends_towards_the_pole(rng):
    root = rng.normal(size=(30, 3))
    target = root + unit(rng.normal(size=3)) * rng.uniform(0.5, 1.6, size=(30, 1))
    pole = rng.normal(size=(30, 3)) * 2
    mid, end = two_bone_ik(root, target, pole, 1.0, 0.7)
    np.testing.assert_allclose(np.linalg.norm(mid - root, axis=-1), 1.0)
    np.testing.assert_allclose(np.linalg.norm(end - mid, axis=-1), 0.7)
    np.testing.assert_allclose(end, target, atol=1e-12)
    normal = np.cross(target - root, pole - root)
    assert np.max(np.abs(np.sum((mid - root) * normal, axis=-1))) < 1e-12


def test_an_animated_fraction_places_the_owner_by_arc_length():
    c = path_curve()
    ease = ak.curves.cubic_spline([0.0, 2.0], [0.0, 1.0], bc="clamped")  # slow in and out
    fp = FollowPath(c, fraction=ease, follow=False)
    t = np.linspace(0.0, 2.0, 11)
    pos = SceneGraph([Node("o", constraints=[fp])]).evaluate(t)["o"][:, :3, 3]
    table = ArcLength(c)
    np.testing.assert_allclose(pos, table.point(ease(t) * table.length), atol=1e-12)
    s, rate = fp.travelled(t)
    np.testing.assert_allclose(s, ease(t) * table.length)
    np.testing.assert_allclose(rate, ease.derivative(t) * table.length, atol=1e-6)
