"""animkit.rotations against scipy.spatial.transform (SciPy stores (x, y, z, w) by default:
every call here passes scalar_first=True)."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy import stats
from scipy.linalg import expm
from scipy.spatial.transform import RigidTransform, Rotation, Slerp

import animkit.rotations as rot
from animkit.errors import InputError, UnknownNameError

TAIT_BRYAN = [o for o in rot.EULER_ORDERS if o[0] != o[2]]
PROPER = [o for o in rot.EULER_ORDERS if o[0] == o[2]]


def sp(q: np.ndarray) -> Rotation:
    return Rotation.from_quat(q, scalar_first=True)


def sp_quat(r: Rotation) -> np.ndarray:
    return r.as_quat(canonical=True, scalar_first=True)


def same_rotation(a: np.ndarray, b: np.ndarray, atol: float = 1e-12) -> None:
    """Quaternions a, b (..., 4) are the same rotations (q and -q equal)."""
    d = np.minimum(np.abs(a - b).max(axis=-1), np.abs(a + b).max(axis=-1))
    assert d.max() <= atol, d.max()


def wrapped(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


finite = st.floats(-10, 10, allow_nan=False)
quats = arrays(np.float64, 4, elements=finite).filter(lambda q: np.linalg.norm(q) > 1e-3)


# ------------------------------------------------------------------------ algebra
def test_multiply_matches_scipy_composition(rng):
    a, b = rot.random_quat(rng, 100), rot.random_quat(rng, 100)
    np.testing.assert_allclose(
        rot.quat_canonical(rot.quat_multiply(a, b)), sp_quat(sp(a) * sp(b)), atol=1e-15
    )


def test_multiply_broadcasts_and_batch_equals_single(rng):
    a = rot.random_quat(rng, (2, 1))
    b = rot.random_quat(rng, 3)
    ab = rot.quat_multiply(a, b)
    assert ab.shape == (2, 3, 4)
    for i in range(2):
        for j in range(3):
            np.testing.assert_array_equal(ab[i, j], rot.quat_multiply(a[i, 0], b[j]))


def test_conjugate_and_inverse(rng):
    q = rot.random_quat(rng, 20)
    ident = np.array([1.0, 0, 0, 0])
    np.testing.assert_allclose(
        rot.quat_multiply(q, rot.quat_conjugate(q)), ident + 0 * q, atol=1e-15
    )
    big = 3.0 * q
    np.testing.assert_allclose(
        rot.quat_multiply(big, rot.quat_inverse(big)), ident + 0 * q, atol=1e-15
    )
    np.testing.assert_allclose(
        rot.quat_canonical(rot.quat_inverse(big)), sp_quat(sp(q).inv()), atol=1e-15
    )


def test_normalize_and_canonical_match_scipy(rng):
    raw = rng.normal(size=(50, 4)) * 7.0
    unit = rot.quat_normalize(raw)
    np.testing.assert_allclose(np.linalg.norm(unit, axis=-1), 1.0, atol=1e-15)
    np.testing.assert_allclose(rot.quat_canonical(raw), sp_quat(sp(raw)), atol=1e-15)
    # ties: w == 0, the first non-zero of x, y, z decides
    half_turns = np.array([[0.0, -1, 0, 0], [0, 0, -1, 1], [0, 0, 0, -1], [-0.0, 0.6, -0.8, 0]])
    got = rot.quat_canonical(half_turns)
    np.testing.assert_allclose(got, sp_quat(sp(half_turns)), atol=1e-15)
    np.testing.assert_array_equal(rot.quat_canonical(-half_turns), got)


def test_normalize_extreme_magnitudes():
    tiny = np.array([1e-200, 0, 0, 1e-200])
    huge = np.array([3e200, 4e200, 0, 0])
    np.testing.assert_allclose(rot.quat_normalize(tiny), [2**-0.5, 0, 0, 2**-0.5], atol=1e-15)
    np.testing.assert_allclose(rot.quat_normalize(huge), [0.6, 0.8, 0, 0], atol=1e-15)


@given(quats)
def test_unit_length_and_sign_invariance(q):
    u = rot.quat_normalize(q)
    assert abs(np.linalg.norm(u) - 1.0) < 1e-15
    np.testing.assert_allclose(rot.matrix_from_quat(q), rot.matrix_from_quat(-q), atol=1e-15)
    np.testing.assert_array_equal(rot.quat_canonical(q), rot.quat_canonical(-q))
    np.testing.assert_allclose(rot.rotvec_from_quat(q), rot.rotvec_from_quat(-q), atol=1e-15)


# ----------------------------------------------------------------------- matrices
def test_matrix_from_quat_matches_scipy(rng):
    q = rot.random_quat(rng, (4, 25))
    np.testing.assert_allclose(
        rot.matrix_from_quat(q), sp(q.reshape(-1, 4)).as_matrix().reshape(4, 25, 3, 3), atol=1e-15
    )
    # non-unit input is normalized
    np.testing.assert_allclose(rot.matrix_from_quat(5 * q), rot.matrix_from_quat(q), atol=1e-15)


def test_quat_from_matrix_matches_scipy_and_round_trips(rng):
    q = rot.random_quat(rng, 200)
    m = sp(q).as_matrix()
    got = rot.quat_from_matrix(m)
    assert np.all(got[:, 0] >= 0)
    np.testing.assert_allclose(got, sp_quat(Rotation.from_matrix(m)), atol=1e-15)
    np.testing.assert_allclose(rot.matrix_from_quat(got), m, atol=1e-15)


@pytest.mark.parametrize("axis", [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [1, -2, 3]])
@pytest.mark.parametrize("angle", [0.0, 1e-12, 1e-6, np.pi - 1e-9, np.pi])
def test_quat_from_matrix_edge_angles(axis, angle):
    """Identity, tiny angles, near and exactly half turns: every Shepperd branch."""
    rv = np.asarray(axis, float) / np.linalg.norm(axis) * angle
    m = Rotation.from_rotvec(rv).as_matrix()
    got = rot.quat_from_matrix(m)
    same_rotation(got, Rotation.from_matrix(m).as_quat(scalar_first=True), atol=2e-16)
    np.testing.assert_allclose(rot.matrix_from_quat(got), m, atol=1e-15)


def test_quat_from_matrix_orthonormalizes_like_scipy(rng):
    m = sp(rot.random_quat(rng, 30)).as_matrix() + rng.normal(scale=1e-4, size=(30, 3, 3))
    np.testing.assert_allclose(
        rot.quat_from_matrix(m), sp_quat(Rotation.from_matrix(m)), atol=1e-12
    )


def test_quat_from_matrix_refuses_reflections():
    m = np.stack([np.eye(3), np.diag([1.0, 1.0, -1.0])])
    with pytest.raises(
        InputError,
        match=r"matrix\[1\]: expected a rotation matrix \(determinant \+1\), found determinant -1",
    ):
        rot.quat_from_matrix(m)
    with pytest.raises(InputError, match=r"matrix: expected finite numbers"):
        rot.quat_from_matrix(np.full((3, 3), np.nan))


# -------------------------------------------------------------- axis-angle, exp, log
def test_axis_angle_matches_scipy(rng):
    axis = rng.normal(size=(40, 3))
    angle = rng.uniform(-4, 4, 40)
    q = rot.quat_from_axis_angle(axis, angle)
    unit = axis / np.linalg.norm(axis, axis=1, keepdims=True)
    same_rotation(q, Rotation.from_rotvec(unit * angle[:, None]).as_quat(scalar_first=True), 1e-15)
    ax, ang = rot.axis_angle_from_quat(q)
    np.testing.assert_allclose(ang, sp(q).magnitude(), atol=1e-14)
    np.testing.assert_allclose(ax * ang[:, None], sp(q).as_rotvec(), atol=1e-14)
    # broadcasting: one axis, many angles; many axes, one angle
    assert rot.quat_from_axis_angle([0, 0, 2], angle).shape == (40, 4)
    assert rot.quat_from_axis_angle(axis, 0.3).shape == (40, 4)


def test_axis_angle_identity_convention():
    ax, ang = rot.axis_angle_from_quat([1.0, 0, 0, 0])
    np.testing.assert_array_equal(ax, [1.0, 0, 0])
    assert ang == 0.0
    with pytest.raises(InputError, match=r"axis: expected a non-zero, finite axis"):
        rot.quat_from_axis_angle([0, 0, 0], 1.0)


def test_rotvec_maps_match_scipy(rng):
    rv = rng.normal(size=(300, 3)) * rng.uniform(0, 3, (300, 1))
    np.testing.assert_allclose(
        rot.quat_from_rotvec(rv), Rotation.from_rotvec(rv).as_quat(scalar_first=True), atol=1e-15
    )
    q = rot.random_quat(rng, 300)
    np.testing.assert_allclose(rot.rotvec_from_quat(q), sp(q).as_rotvec(), atol=1e-14)


@pytest.mark.parametrize("angle", [1e-300, 1e-100, 1e-20, 1e-9, 1e-5])
def test_rotvec_tiny_angles_keep_relative_precision(angle):
    direction = np.array([0.48, -0.6, 0.64])
    rv = angle * direction
    q = rot.quat_from_rotvec(rv)
    ref = Rotation.from_rotvec(rv).as_quat(scalar_first=True)
    np.testing.assert_allclose(q, ref, rtol=1e-15, atol=0)  # x, y, z to full precision
    back = rot.rotvec_from_quat(q)
    np.testing.assert_allclose(back, rv, rtol=1e-14, atol=0)
    np.testing.assert_allclose(back, Rotation.from_rotvec(rv).as_rotvec(), rtol=1e-14, atol=0)


@pytest.mark.parametrize("gap", [0.0, 1e-12, 1e-8, 1e-4])
def test_rotvec_near_half_turn(gap):
    direction = np.array([2.0, -1.0, 2.0]) / 3.0
    rv = (np.pi - gap) * direction
    back = rot.rotvec_from_quat(rot.quat_from_rotvec(rv))
    np.testing.assert_allclose(back, rv, rtol=1e-14, atol=1e-15)


@given(quats)
def test_matrix_round_trip_property(q):
    back = rot.quat_from_matrix(rot.matrix_from_quat(q))
    expected = rot.quat_canonical(q)
    # with w within rounding of 0, q and -q are both canonical up to that rounding
    if abs(expected[0]) < 1e-15:
        expected = expected * np.sign(np.dot(back, expected))
    np.testing.assert_allclose(back, expected, atol=1e-15)


@given(quats, st.sampled_from(rot.EULER_ORDERS), st.booleans())
def test_euler_round_trip_property(q, order, extrinsic):
    """Exact except inside the 1e-7 rad gimbal-lock band, where the last angle is zeroed."""
    angles = rot.euler_from_quat(q, order, extrinsic=extrinsic)
    back = rot.quat_from_euler(angles, order, extrinsic=extrinsic)
    assert rot.angular_distance(back, q) < 1e-6


@given(arrays(np.float64, 3, elements=st.floats(-1.8, 1.8)))
def test_rotvec_round_trip(rv):
    """Inside the ball of radius pi the logarithm inverts the exponential."""
    back = rot.rotvec_from_quat(rot.quat_from_rotvec(rv))
    np.testing.assert_allclose(back, rv, atol=1e-14)


def test_rotate_matches_scipy_apply(rng):
    q = rot.random_quat(rng, (10, 1))
    v = rng.normal(size=(7, 3))
    got = rot.quat_rotate(q, v)
    assert got.shape == (10, 7, 3)
    ref = np.stack([sp(q[i, 0]).apply(v) for i in range(10)])
    np.testing.assert_allclose(got, ref, atol=1e-14)
    np.testing.assert_allclose(rot.quat_rotate(2 * q, v), got, atol=1e-15)


def test_skew_is_the_cross_product_and_exponentiates_to_the_rotation(rng):
    v = rng.normal(size=(4, 5, 3))
    w = rng.normal(size=(5, 3))
    k = rot.skew(v)
    assert k.shape == (4, 5, 3, 3)
    np.testing.assert_allclose((k @ w[..., None])[..., 0], np.cross(v, w), atol=1e-14)
    np.testing.assert_array_equal(k, -np.swapaxes(k, -1, -2))
    np.testing.assert_allclose(expm(k[1, 2]), Rotation.from_rotvec(v[1, 2]).as_matrix(), atol=1e-13)
    with pytest.raises(InputError, match=re.escape("v: expected shape (..., 3)")):
        rot.skew(np.zeros(4))


# -------------------------------------------------------------------------- Euler
def random_angles(rng: np.random.Generator, order: str, n: int) -> np.ndarray:
    a = rng.uniform(-np.pi, np.pi, (n, 3))
    if order[0] == order[2]:
        a[:, 1] = rng.uniform(0.01, np.pi - 0.01, n)
    else:
        a[:, 1] = rng.uniform(-np.pi / 2 + 0.01, np.pi / 2 - 0.01, n)
    return a


@pytest.mark.parametrize("extrinsic", [False, True])
@pytest.mark.parametrize("order", rot.EULER_ORDERS)
def test_euler_matches_scipy(rng, order, extrinsic):
    seq = order.lower() if extrinsic else order  # SciPy: lower case = extrinsic
    angles = random_angles(rng, order, 100)
    ref = Rotation.from_euler(seq, angles)
    q = rot.quat_from_euler(angles, order, extrinsic=extrinsic)
    same_rotation(q, ref.as_quat(scalar_first=True), 1e-15)
    np.testing.assert_allclose(
        rot.matrix_from_euler(angles, order, extrinsic=extrinsic), ref.as_matrix(), atol=1e-15
    )
    # back: from random rotations, compared with SciPy modulo 2 pi
    qr = rot.random_quat(rng, 100)
    got = rot.euler_from_quat(qr, order, extrinsic=extrinsic)
    np.testing.assert_allclose(wrapped(got - sp(qr).as_euler(seq)), 0.0, atol=1e-13)
    np.testing.assert_allclose(
        wrapped(rot.euler_from_matrix(sp(qr).as_matrix(), order, extrinsic=extrinsic) - got),
        0.0,
        atol=1e-13,
    )
    # round trip from angles in the principal ranges gives the same angles
    np.testing.assert_allclose(
        rot.euler_from_quat(q, order, extrinsic=extrinsic), angles, atol=1e-13
    )


@pytest.mark.parametrize("order", TAIT_BRYAN + PROPER)
def test_euler_ranges(rng, order):
    a = rot.euler_from_quat(rot.random_quat(rng, 500), order)
    assert np.all(np.abs(a[:, [0, 2]]) <= np.pi)
    if order[0] == order[2]:
        assert np.all((a[:, 1] >= 0) & (a[:, 1] <= np.pi))
    else:
        assert np.all(np.abs(a[:, 1]) <= np.pi / 2)


def test_bvh_channel_order_is_intrinsic():
    """BVH's "ZXY": R = R_Z(a) R_X(b) R_Y(c), built from SciPy's single-axis rotations."""
    a, b, c = 0.3, -1.1, 2.2
    ref = (
        Rotation.from_euler("z", a).as_matrix()
        @ Rotation.from_euler("x", b).as_matrix()
        @ Rotation.from_euler("y", c).as_matrix()
    )
    np.testing.assert_allclose(rot.matrix_from_euler([a, b, c], "ZXY"), ref, atol=1e-15)
    np.testing.assert_allclose(rot.matrix_from_euler([a, b, c], "zxy"), ref, atol=1e-15)
    # about the fixed axes, the same matrix is Y first, then X, then Z
    np.testing.assert_allclose(
        rot.matrix_from_euler([c, b, a], "YXZ", extrinsic=True), ref, atol=1e-15
    )


@pytest.mark.parametrize("extrinsic", [False, True])
@pytest.mark.parametrize("order", ["XYZ", "ZXY", "ZYX", "ZXZ", "YXY"])
def test_euler_gimbal_lock_like_scipy(order, extrinsic):
    seq = order.lower() if extrinsic else order
    middles = [0.0, np.pi] if order[0] == order[2] else [np.pi / 2, -np.pi / 2]
    angles = np.array([[0.4, m, -0.9] for m in middles] + [[-2.0, m, 2.5] for m in middles])
    q = rot.quat_from_euler(angles, order, extrinsic=extrinsic)
    got = rot.euler_from_quat(q, order, extrinsic=extrinsic)
    np.testing.assert_array_equal(got[:, 2], 0.0)  # the last angle is set to zero
    same_rotation(rot.quat_from_euler(got, order, extrinsic=extrinsic), q, atol=1e-15)
    with pytest.warns(UserWarning, match="Gimbal lock"):
        ref = sp(q).as_euler(seq)
    np.testing.assert_allclose(wrapped(got - ref), 0.0, atol=1e-12)


def test_euler_batch_equals_single(rng):
    q = rot.random_quat(rng, (3, 4))
    batch = rot.euler_from_quat(q, "YZX")
    for idx in np.ndindex(3, 4):
        np.testing.assert_array_equal(batch[idx], rot.euler_from_quat(q[idx], "YZX"))


# ------------------------------------------------------- distance, random, slerp
def test_angular_distance_matches_scipy(rng):
    a, b = rot.random_quat(rng, 100), rot.random_quat(rng, 100)
    np.testing.assert_allclose(
        rot.angular_distance(a, b), (sp(a).inv() * sp(b)).magnitude(), atol=1e-14
    )
    np.testing.assert_allclose(rot.angular_distance(a, -a), 0.0, atol=1e-15)


def test_angular_distance_tiny():
    q0 = rot.quat_from_rotvec([0.3, -0.2, 1.0])
    dq = rot.quat_from_rotvec([1e-10, 0, 0])
    d = rot.angular_distance(q0, rot.quat_multiply(q0, dq))
    np.testing.assert_allclose(d, 1e-10, rtol=1e-5)


def test_random_quat_uniform(rng):
    q = rot.random_quat(rng, 20000)
    assert q.shape == (20000, 4)
    assert np.all(q[:, 0] >= 0)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-15)
    # Haar measure: the rotation angle has density (1 - cos x) / pi on [0, pi] ...
    angle = sp(q).magnitude()
    p_angle = stats.kstest(angle, lambda x: (x - np.sin(x)) / np.pi).pvalue
    # ... and a rotated axis is uniform on the sphere: its z is uniform on [-1, 1].
    z = sp(q).apply([1.0, 0, 0])[:, 2]
    p_z = stats.kstest(z, stats.uniform(-1, 2).cdf).pvalue
    assert p_angle > 1e-3 and p_z > 1e-3, (p_angle, p_z)
    again = rot.random_quat(np.random.default_rng(20261212), 20000)
    np.testing.assert_array_equal(again, q)


def test_random_quat_needs_a_generator():
    with pytest.raises(InputError, match=r"rng: expected a numpy.random.Generator.*found int"):
        rot.random_quat(7, 3)  # type: ignore[arg-type]


def test_slerp_matches_scipy(rng):
    q0, q1 = rot.random_quat(rng, 2)
    s = np.linspace(0, 1, 33)
    ref = Slerp([0.0, 1.0], sp(np.stack([q0, q1])))(s).as_quat(scalar_first=True)
    same_rotation(rot.slerp(q0, q1, s), ref, atol=1e-15)
    # the sign of q1 does not change the shorter-arc path
    np.testing.assert_allclose(rot.slerp(q0, -q1, s), rot.slerp(q0, q1, s), atol=1e-15)
    # constant rate: the distance from q0 grows linearly
    np.testing.assert_allclose(
        rot.angular_distance(q0, rot.slerp(q0, q1, s)), s * rot.angular_distance(q0, q1), atol=1e-14
    )


def test_slerp_broadcasts_and_close_keys(rng):
    q0 = rot.random_quat(rng, (5, 1))
    q1 = rot.random_quat(rng, 3)
    assert rot.slerp(q0, q1, np.full((5, 3), 0.25)).shape == (5, 3, 4)
    a = rot.quat_from_rotvec([0.1, 0.2, 0.3])
    b = rot.quat_multiply(a, rot.quat_from_rotvec([1e-12, 0, 0]))
    mid = rot.slerp(a, b, 0.5)
    expected = rot.quat_multiply(a, rot.quat_from_rotvec([0.5e-12, 0, 0]))
    np.testing.assert_allclose(mid, expected, atol=1e-16)


def test_slerp_longer_arc_when_asked():
    q0 = np.array([1.0, 0, 0, 0])
    q1 = -rot.quat_from_rotvec([0, 0, 0.5])  # the same rotation, the other sign
    short = rot.slerp(q0, q1, 0.5)
    long = rot.slerp(q0, q1, 0.5, shortest=False)
    np.testing.assert_allclose(rot.rotvec_from_quat(short), [0, 0, 0.25], atol=1e-15)
    assert rot.angular_distance(long, q0) > 2.0


def test_squad_helpers_match_numpy_quaternion(rng):
    """Shoemake's squad with uniform times against the numpy-quaternion package."""
    import quaternion  # numpy-quaternion, the independent squad reference (test dependency)

    # Moderate turns between keys: numpy-quaternion takes the shorter arc for the inner
    # slerps too, and so jumps inside a segment once an inner arc passes a quarter turn.
    keys = rot.continuous_signs(rot.quat_from_rotvec(0.5 * rng.normal(size=(6, 3))))
    after, before = rot.squad_controls(keys)
    s = np.linspace(0, 1, 11)[:, None]
    ours = rot.squad(keys[:-1], after[:-1], before[1:], keys[1:], s)  # (11, 5, 4)
    times = np.arange(6.0)
    t_out = np.arange(5.0)[None, :] + s
    t_out[-1] -= 1e-12  # numpy-quaternion reads t = t_last with an extrapolated key
    ref = quaternion.as_float_array(
        quaternion.squad(quaternion.as_quat_array(keys), times, t_out.ravel())
    ).reshape(11, 5, 4)
    np.testing.assert_allclose(ours, ref, atol=1e-11)


def test_squad_helper_ends_and_two_keys(rng):
    keys = rot.continuous_signs(rot.random_quat(rng, 4))
    after, before = rot.squad_controls(keys, [0.0, 0.5, 2.0, 2.1])
    np.testing.assert_array_equal(after[0], keys[0])
    np.testing.assert_array_equal(before[-1], keys[-1])
    s = np.linspace(0, 1, 7)
    np.testing.assert_allclose(
        rot.squad(keys[1], after[1], before[2], keys[2], 0.0), keys[1], atol=1e-15
    )
    np.testing.assert_allclose(
        rot.squad(keys[1], after[1], before[2], keys[2], 1.0), keys[2], atol=1e-15
    )
    a2, b2 = rot.squad_controls(keys[:2])
    np.testing.assert_allclose(
        rot.squad(keys[0], a2[0], b2[1], keys[1], s), rot.slerp(keys[0], keys[1], s), atol=1e-15
    )


def test_continuous_signs(rng):
    q = rot.random_quat(rng, (2, 9))
    signs = rng.choice([-1.0, 1.0], size=(2, 9, 1))
    out = rot.continuous_signs(q * signs)
    np.testing.assert_allclose(out[:, 0], (q * signs)[:, 0], atol=1e-15)
    assert np.all(np.einsum("...i,...i->...", out[:, 1:], out[:, :-1]) >= 0)
    same_rotation(out, q, atol=1e-15)


# -------------------------------------------------------------------- transforms
def test_transforms_match_scipy_rigid_transform(rng):
    q = rot.random_quat(rng, 20)
    p = rng.normal(size=(20, 3))
    ref = RigidTransform.from_components(p, sp(q))
    t = rot.transform_from_quat(q, p)
    np.testing.assert_allclose(t, ref.as_matrix(), atol=1e-15)
    np.testing.assert_allclose(rot.transform_from_matrix(sp(q).as_matrix(), p), t, atol=1e-15)
    inv = rot.transform_inverse(t)
    np.testing.assert_allclose(inv, ref.inv().as_matrix(), atol=1e-14)
    np.testing.assert_allclose(inv @ t, np.broadcast_to(np.eye(4), t.shape), atol=1e-14)
    assert rot.transform_from_quat(q[0], p).shape == (20, 4, 4)


# --------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    ("call", "pattern"),
    [
        (
            lambda: rot.matrix_from_quat([1.0, 0, 0]),
            r"q: expected shape \(\.\.\., 4\) \(w, x, y, z\), found shape \(3,\)",
        ),
        (
            lambda: rot.quat_from_matrix(np.eye(4)),
            r"matrix: expected shape \(\.\.\., 3, 3\).*found shape \(4, 4\)",
        ),
        (
            lambda: rot.quat_from_rotvec(np.zeros((2, 4))),
            r"rotvec: expected shape \(\.\.\., 3\).*found shape \(2, 4\)",
        ),
        (
            lambda: rot.quat_rotate([1.0, 0, 0, 0], [1.0, 2.0]),
            r"v: expected shape \(\.\.\., 3\).*found shape \(2,\)",
        ),
        (
            lambda: rot.quat_from_euler([1.0, 2.0], "XYZ"),
            r"angles: expected shape \(\.\.\., 3\).*found shape \(2,\)",
        ),
        (
            lambda: rot.transform_inverse(np.eye(3)),
            r"transform: expected shape \(\.\.\., 4, 4\).*found shape \(3, 3\)",
        ),
        (lambda: rot.quat_multiply("abc", [1.0, 0, 0, 0]), r"q1: expected numbers"),
    ],
)
def test_wrong_shapes_say_expected_and_found(call, pattern):
    with pytest.raises(InputError, match=pattern):
        call()


def test_zero_and_nan_quaternions_refused():
    batch = np.array([[1.0, 0, 0, 0], [0.5, 0.5, 0.5, 0.5], [0.0, 0, 0, 0]])
    with pytest.raises(
        InputError,
        match=r"q\[2\]: expected a non-zero quaternion \(w, x, y, z\), found \(0, 0, 0, 0\)",
    ):
        rot.matrix_from_quat(batch)
    with pytest.raises(InputError, match=r"q: expected a non-zero quaternion"):
        rot.quat_normalize([0.0, 0, 0, 0])
    with pytest.raises(InputError, match=r"q1\[1, 0\]: expected finite numbers"):
        rot.angular_distance(np.array([[[1.0, 0, 0, 0]], [[np.nan, 0, 0, 1]]]), [1.0, 0, 0, 0])
    with pytest.raises(InputError, match=r"non-zero quaternion"):
        rot.quat_inverse([0.0, 0, 0, 0])


@pytest.mark.parametrize("order", ["XYY", "ABC", "xy", "", 3])
def test_unknown_euler_order(order):
    with pytest.raises(
        UnknownNameError, match=r"order: expected an Euler order, one of XYZ, XZY, .*found"
    ) as info:
        rot.quat_from_euler([0.1, 0.2, 0.3], order)
    assert repr(order) in str(info.value)
    with pytest.raises(UnknownNameError):
        rot.euler_from_matrix(np.eye(3), order)


def test_squad_controls_bad_times():
    keys = np.tile([1.0, 0, 0, 0], (3, 1))
    with pytest.raises(
        InputError, match=r"times: expected shape \(3,\) to match 3 keys, found \(2,\)"
    ):
        rot.squad_controls(keys, [0.0, 1.0])
    with pytest.raises(
        InputError,
        match=r"times\[2\]: expected strictly increasing times, found 0.5 after times\[1\] = 1",
    ):
        rot.squad_controls(keys, [0.0, 1.0, 0.5])
    with pytest.raises(InputError, match=r"quaternions: expected shape \(\.\.\., K, 4\)"):
        rot.squad_controls([1.0, 0, 0, 0])
