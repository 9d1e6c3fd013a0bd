"""Rotations: unit quaternions (w, x, y, z), rotation matrices, Euler angles, exp/log maps.

Every function takes batches: the element dimensions come last ((..., 4) for a quaternion,
(..., 3, 3) for a matrix, (..., 3) for a vector, a rotation vector or Euler angles) and any
leading shape is allowed; leading shapes broadcast against each other with numpy's rules.
Angles are in radians.

Conventions
-----------
- A quaternion is ``(w, x, y, z)``, scalar first (SciPy's ``Rotation`` stores
  ``(x, y, z, w)`` unless ``scalar_first=True``). ``q`` and ``-q`` are the same rotation.
- Rotations are active: ``rotate(q, v)`` is ``q v q*``, and ``matrix_from_quat(q) @ v`` is
  the same vector. ``quat_multiply(a, b)`` applies ``b`` first, then ``a`` (like ``A @ B``).
- Functions that read a quaternion as a rotation normalize it first; a zero (or non-finite)
  quaternion is refused with an :class:`~animkit.errors.InputError` that names its index.
  The algebra (``quat_multiply``, ``quat_conjugate``) works on any quaternion.
- A rotation vector (the exponential coordinates, SciPy's "rotvec") is ``angle * axis``.
- Euler angles: ``order`` is three letters from ``XYZ`` (any case), one of
  :data:`EULER_ORDERS`; ``angles[..., i]`` turns about the axis ``order[i]``. By default
  the rotations are *intrinsic* (about the moving axes), so ``"ZXY"`` means
  ``R = R_Z(a) R_X(b) R_Y(c)``, which is how BVH channel orders read. With
  ``extrinsic=True`` they turn about the fixed axes, in the order given:
  ``R = R_Y(c) R_X(b) R_Z(a)``. (Unlike SciPy, the letter case carries no meaning.)
- Homogeneous transforms are (..., 4, 4) with the rotation in the upper-left block and the
  translation in the last column; ``T @ [p, 1]`` maps a point.
"""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit._quat import (
    HUGE,
    TINY,
    as_floats,
    as_quat,
    as_unit,
    as_vector,
    check_tail,
    place,
    qcanonical,
    qconj,
    qexp,
    qlog,
    qmul,
    qrotate,
)
from animkit.errors import InputError, UnknownNameError

__all__ = [
    "EULER_ORDERS",
    "angular_distance",
    "axis_angle_from_quat",
    "continuous_signs",
    "euler_from_matrix",
    "euler_from_quat",
    "matrix_from_euler",
    "matrix_from_quat",
    "quat_canonical",
    "quat_conjugate",
    "quat_from_axis_angle",
    "quat_from_euler",
    "quat_from_matrix",
    "quat_from_rotvec",
    "quat_inverse",
    "quat_multiply",
    "quat_normalize",
    "quat_rotate",
    "random_quat",
    "rotvec_from_quat",
    "skew",
    "slerp",
    "squad",
    "squad_controls",
    "transform_from_matrix",
    "transform_from_quat",
    "transform_inverse",
]

FloatArray: TypeAlias = NDArray[np.float64]

#: The twelve Euler orders: six Tait–Bryan (three different axes) and six proper Euler
#: (first axis repeated last).
EULER_ORDERS = (
    "XYZ",
    "XZY",
    "YXZ",
    "YZX",
    "ZXY",
    "ZYX",
    "XYX",
    "XZX",
    "YXY",
    "YZY",
    "ZXZ",
    "ZYZ",
)

# Below this middle angle (and this close to pi) an Euler decomposition is in gimbal lock.
_GIMBAL_EPS = 1e-7


# ------------------------------------------------------------------------------ checks
def _parse_order(order: object) -> str:
    if isinstance(order, str) and order.upper() in EULER_ORDERS:
        return order.upper()
    raise UnknownNameError(
        f"order: expected an Euler order, one of {', '.join(EULER_ORDERS)} (any case; "
        f"intrinsic unless extrinsic=True), found {order!r}"
    )


def quat_multiply(q1: ArrayLike, q2: ArrayLike) -> FloatArray:
    """Hamilton product ``q1 q2`` of (..., 4) quaternions; broadcasts; returns (..., 4).

    As rotations, ``q2`` is applied first, then ``q1``. Not normalized: the product of
    unit quaternions is a unit quaternion up to rounding.
    """
    return qmul(as_quat(q1, "q1"), as_quat(q2, "q2"))


def quat_conjugate(q: ArrayLike) -> FloatArray:
    """Conjugate ``(w, -x, -y, -z)`` of (..., 4) quaternions; the inverse of a unit one."""
    return qconj(as_quat(q))


def quat_inverse(q: ArrayLike) -> FloatArray:
    """Inverse ``q* / |q|**2`` of non-zero (..., 4) quaternions; zero is refused."""
    a = as_quat(q)
    unit = as_unit(a)  # refuses zero and non-finite input
    norm = np.sqrt(np.einsum("...i,...i->...", a, a))
    return qconj(unit) / norm[..., None]


def quat_normalize(q: ArrayLike) -> FloatArray:
    """Unit quaternions (..., 4) from any non-zero, finite (..., 4); zero is refused."""
    return as_unit(q)


def quat_canonical(q: ArrayLike) -> FloatArray:
    """Normalized quaternions with the sign chosen so that ``w >= 0`` (..., 4).

    When ``w == 0`` (a half turn) the first non-zero of ``x, y, z`` is made positive, so
    that ``q`` and ``-q`` always give the same result (SciPy's ``canonical=True`` rule).
    """
    return qcanonical(as_unit(q))


# --------------------------------------------------------------------------- matrices
def _matrix(q: FloatArray) -> FloatArray:
    # Component-major work arrays are contiguous, which is faster than strided views.
    w, x, y, z = np.ascontiguousarray(np.moveaxis(q, -1, 0))
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    r = np.empty((3, 3, *q.shape[:-1]))
    r[0, 0] = 1.0 - 2.0 * (yy + zz)
    r[0, 1] = 2.0 * (xy - wz)
    r[0, 2] = 2.0 * (xz + wy)
    r[1, 0] = 2.0 * (xy + wz)
    r[1, 1] = 1.0 - 2.0 * (xx + zz)
    r[1, 2] = 2.0 * (yz - wx)
    r[2, 0] = 2.0 * (xz - wy)
    r[2, 1] = 2.0 * (yz + wx)
    r[2, 2] = 1.0 - 2.0 * (xx + yy)
    return np.ascontiguousarray(np.moveaxis(r, (0, 1), (-2, -1)))


def matrix_from_quat(q: ArrayLike) -> FloatArray:
    """Rotation matrices (..., 3, 3) from quaternions (..., 4) (normalized first)."""
    return _matrix(as_unit(q))


def quat_from_matrix(matrix: ArrayLike) -> FloatArray:
    """Unit quaternions (..., 4), ``w >= 0``, from rotation matrices (..., 3, 3).

    Shepperd's method: of the four ways to read a quaternion from a matrix, the one with
    the largest component (from the trace or the largest diagonal entry) is used, so that
    there is no loss of precision at any angle, half turns included. A matrix that is not
    orthonormal to 1e-12 (drift from accumulated products) is first replaced by the
    nearest rotation (polar decomposition by SVD). Matrices with a determinant <= 0
    (reflections, singular matrices) and non-finite ones are refused.
    """
    r = as_floats(matrix, "matrix")
    check_tail(r, (3, 3), "matrix", "(a rotation matrix)")
    finite = np.isfinite(r).all(axis=(-2, -1))
    if not finite.all():
        idx = tuple(np.argwhere(~finite)[0]) if finite.ndim else ()
        raise InputError(f"{place(idx, 'matrix')}: expected finite numbers, found {r[idx]}")
    det = _det3(r)
    bad = ~(det > 0)
    if bad.any():
        idx = tuple(np.argwhere(bad)[0]) if bad.ndim else ()
        raise InputError(
            f"{place(idx, 'matrix')}: expected a rotation matrix (determinant +1), found "
            f"determinant {float(det[idx]):.6g} (a reflection or a singular matrix)"
        )
    gram = r @ np.swapaxes(r, -1, -2)
    off = np.abs(gram - np.eye(3)).max(axis=(-2, -1)) > 1e-12
    if off.any():
        u, _, vt = np.linalg.svd(r[off])
        r = r.copy()
        r[off] = u @ vt
    return qcanonical(_quat_from_orthonormal(r))


def _quat_from_orthonormal(r: FloatArray) -> FloatArray:
    """Shepperd's method on orthonormal (..., 3, 3); returns unit (..., 4), no sign rule."""
    m00, m01, m02 = r[..., 0, 0], r[..., 0, 1], r[..., 0, 2]
    m10, m11, m12 = r[..., 1, 0], r[..., 1, 1], r[..., 1, 2]
    m20, m21, m22 = r[..., 2, 0], r[..., 2, 1], r[..., 2, 2]
    trace = m00 + m11 + m22
    choice = np.argmax(np.stack((trace, m00, m11, m22), -1), axis=-1)
    c0, c1, c2 = choice == 0, choice == 1, choice == 2
    d21, d02, d10 = m21 - m12, m02 - m20, m10 - m01
    s01, s02, s12 = m01 + m10, m02 + m20, m12 + m21
    # Row c of the candidates is 4 q_c q, read from the largest of w, x, y, z (by index c).
    q = np.empty((*r.shape[:-2], 4))
    q[..., 0] = np.where(c0, 1.0 + trace, np.where(c1, d21, np.where(c2, d02, d10)))
    q[..., 1] = np.where(c0, d21, np.where(c1, 1.0 + m00 - m11 - m22, np.where(c2, s01, s02)))
    q[..., 2] = np.where(c0, d02, np.where(c1, s01, np.where(c2, 1.0 - m00 + m11 - m22, s12)))
    q[..., 3] = np.where(c0, d10, np.where(c1, s02, np.where(c2, s12, 1.0 - m00 - m11 + m22)))
    return q / np.sqrt(np.einsum("...i,...i->...", q, q))[..., None]


def _det3(r: FloatArray) -> FloatArray:
    return (
        r[..., 0, 0] * (r[..., 1, 1] * r[..., 2, 2] - r[..., 1, 2] * r[..., 2, 1])
        - r[..., 0, 1] * (r[..., 1, 0] * r[..., 2, 2] - r[..., 1, 2] * r[..., 2, 0])
        + r[..., 0, 2] * (r[..., 1, 0] * r[..., 2, 1] - r[..., 1, 1] * r[..., 2, 0])
    )


# ------------------------------------------------------------- axis-angle, exp / log
def quat_from_axis_angle(axis: ArrayLike, angle: ArrayLike) -> FloatArray:
    """Quaternions (..., 4) turning by ``angle`` (..., radians) about ``axis`` (..., 3).

    The axis is normalized; a zero axis is refused. Shapes broadcast.
    """
    a = as_vector(axis, "axis", "(an axis x, y, z)")
    theta = as_floats(angle, "angle")
    n2 = np.einsum("...i,...i->...", a, a)
    bad = ~((n2 > TINY) & (n2 < HUGE))
    if bad.any():
        scale = np.abs(a).max(axis=-1)
        bad = ~((scale > 0) & np.isfinite(scale))
        if bad.any():
            idx = tuple(np.argwhere(bad)[0]) if bad.ndim else ()
            raise InputError(
                f"{place(idx, 'axis')}: expected a non-zero, finite axis, found {a[idx]}"
            )
        a = a / scale[..., None]
        n2 = np.einsum("...i,...i->...", a, a)
    unit = a / np.sqrt(n2)[..., None]
    half = 0.5 * theta[..., None]
    lead = np.broadcast_shapes(unit.shape[:-1], theta.shape)
    out = np.empty((*lead, 4))
    out[..., :1] = np.cos(half)
    out[..., 1:] = unit * np.sin(half)
    return out


def axis_angle_from_quat(q: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Axis (..., 3), unit, and angle (...,) in [0, pi] radians of quaternions (..., 4).

    The identity has no axis: it gets ``(1, 0, 0)`` and angle 0.
    """
    qc = qcanonical(as_unit(q))
    u = qc[..., 1:]
    s = np.sqrt(np.einsum("...i,...i->...", u, u))
    angle = 2.0 * np.arctan2(s, qc[..., 0])
    axis = np.divide(u, s[..., None], out=np.zeros_like(u), where=s[..., None] > 0)
    axis[..., 0] = np.where(s > 0, axis[..., 0], 1.0)
    return axis, angle


def quat_from_rotvec(rotvec: ArrayLike) -> FloatArray:
    """The exponential map: unit quaternions (..., 4) from rotation vectors (..., 3).

    ``rotvec = angle * axis`` (radians). Accurate for tiny angles (no 0/0) and for any
    angle, including beyond pi.
    """
    v = as_vector(rotvec, "rotvec", "(a rotation vector angle * axis)")
    return qexp(0.5 * v)


def rotvec_from_quat(q: ArrayLike) -> FloatArray:
    """The logarithm map: rotation vectors (..., 3), angle in [0, pi], of quaternions (..., 4).

    ``q`` and ``-q`` give the same vector. The angle is ``2 atan2(|(x, y, z)|, |w|)``,
    accurate near zero and near a half turn (no ``arccos`` of a number close to 1).
    """
    return 2.0 * qlog(qcanonical(as_unit(q)))


def quat_rotate(q: ArrayLike, v: ArrayLike) -> FloatArray:
    """Rotate vectors ``v`` (..., 3) by quaternions ``q`` (..., 4): ``q v q*``; broadcasts."""
    return qrotate(as_unit(q), as_vector(v, "v"))


def skew(v: ArrayLike) -> FloatArray:
    """Cross-product matrices [v]x (..., 3, 3) of vectors ``v`` (..., 3): [v]x w = v x w."""
    a = as_vector(v, "v")
    out = np.zeros((*a.shape[:-1], 3, 3))
    out[..., 0, 1], out[..., 0, 2] = -a[..., 2], a[..., 1]
    out[..., 1, 0], out[..., 1, 2] = a[..., 2], -a[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -a[..., 1], a[..., 0]
    return out


def angular_distance(q1: ArrayLike, q2: ArrayLike) -> FloatArray:
    """Angle (...,) in [0, pi] radians of the rotation that takes ``q1`` to ``q2``.

    The geodesic distance on SO(3); ``q`` and ``-q`` are at distance 0. Computed as
    ``2 atan2(|vec(r)|, |w(r)|)`` with ``r = q1* q2``, exact for tiny angles.
    """
    r = qmul(qconj(as_unit(q1, "q1")), as_unit(q2, "q2"))
    s = np.sqrt(np.einsum("...i,...i->...", r[..., 1:], r[..., 1:]))
    return 2.0 * np.arctan2(s, np.abs(r[..., 0]))


def random_quat(rng: np.random.Generator, shape: int | tuple[int, ...] = ()) -> FloatArray:
    """Uniformly distributed random rotations (Haar measure), ``shape + (4,)``, ``w >= 0``.

    Drawn from ``rng`` (a :class:`numpy.random.Generator`) as normalized 4-D Gaussian
    vectors, which are uniform on the unit sphere of quaternions.
    """
    if not isinstance(rng, np.random.Generator):
        raise InputError(
            f"rng: expected a numpy.random.Generator (np.random.default_rng(seed)), "
            f"found {type(rng).__name__}"
        )
    dims = (shape,) if isinstance(shape, int | np.integer) else tuple(shape)
    g = rng.standard_normal((*dims, 4))
    return qcanonical(as_unit(g, "random draw"))


# ------------------------------------------------------------------------------ Euler
def _elementary(axis: int, angle: FloatArray) -> FloatArray:
    q = np.zeros((*angle.shape, 4))
    q[..., 0] = np.cos(0.5 * angle)
    q[..., 1 + axis] = np.sin(0.5 * angle)
    return q


def quat_from_euler(angles: ArrayLike, order: str, *, extrinsic: bool = False) -> FloatArray:
    """Unit quaternions (..., 4) from Euler angles (..., 3), radians.

    ``angles[..., i]`` turns about axis ``order[i]``. Intrinsic (default):
    ``q = q_A(a0) q_B(a1) q_C(a2)`` for ``order = "ABC"``; extrinsic:
    ``q = q_C(a2) q_B(a1) q_A(a0)``.
    """
    seq = _parse_order(order)
    a = as_vector(angles, "angles", f"(three angles for order {seq})")
    axes = ["XYZ".index(c) for c in seq]
    q0 = _elementary(axes[0], a[..., 0])
    q1 = _elementary(axes[1], a[..., 1])
    q2 = _elementary(axes[2], a[..., 2])
    if extrinsic:
        return qmul(q2, qmul(q1, q0))
    return qmul(q0, qmul(q1, q2))


def euler_from_quat(q: ArrayLike, order: str, *, extrinsic: bool = False) -> FloatArray:
    """Euler angles (..., 3), radians, of quaternions (..., 4); the inverse of quat_from_euler.

    The first and last angles are in [-pi, pi]; the middle one is in [-pi/2, pi/2] for
    Tait–Bryan orders and in [0, pi] for proper Euler orders. In gimbal lock (middle
    angle within 1e-7 rad of its end points) only the sum or difference of the outer
    angles is defined: the last angle, ``angles[..., 2]``, is set to 0 (as SciPy does,
    without its warning).

    The method is Bernardes and Viollet's (PLoS ONE 17(11), 2022): one quaternion
    reading for all twelve orders, with ``atan2`` throughout.
    """
    seq = _parse_order(order)
    qn = as_unit(q)
    # Work with the extrinsic sequence (i, j, k): q = q_k(t3) q_j(t2) q_i(t1).
    letters = seq if extrinsic else seq[::-1]
    i, j, k = (1 + "XYZ".index(c) for c in letters)
    proper = i == k
    if proper:
        k = 6 - i - j
    eps = 1.0 if (i, j, k) in ((1, 2, 3), (2, 3, 1), (3, 1, 2)) else -1.0
    w, qi, qj, qk = qn[..., 0], qn[..., i], qn[..., j], qn[..., k]
    if proper:
        a, b, c, d = w, qi, qj, eps * qk
    else:
        # Turn the Tait–Bryan sequence into a proper one by a quarter turn about axis j.
        a, b, c, d = w - qj, qi + eps * qk, qj + w, eps * qk - qi
    middle = 2.0 * np.arctan2(np.hypot(c, d), np.hypot(a, b))
    half_sum = np.arctan2(b, a)
    half_diff = np.arctan2(d, c)
    t1 = half_sum - half_diff
    t3 = half_sum + half_diff
    lock0 = middle <= _GIMBAL_EPS
    lock_pi = np.abs(middle - np.pi) <= _GIMBAL_EPS
    if extrinsic:  # the user's last angle is t3
        t1 = np.where(lock0, 2.0 * half_sum, np.where(lock_pi, -2.0 * half_diff, t1))
        t3 = np.where(lock0 | lock_pi, 0.0, t3)
    else:  # the user's last angle is t1
        t3 = np.where(lock0, 2.0 * half_sum, np.where(lock_pi, 2.0 * half_diff, t3))
        t1 = np.where(lock0 | lock_pi, 0.0, t1)
    if not proper:
        t3 = eps * t3
        middle = middle - 0.5 * np.pi
    t1 = _wrap(t1)
    t3 = _wrap(t3)
    out = np.stack((t1, middle, t3), -1) if extrinsic else np.stack((t3, middle, t1), -1)
    return out


def _wrap(a: FloatArray) -> FloatArray:
    """Angles into [-pi, pi] (inputs lie in [-2 pi, 2 pi])."""
    a = np.where(a > np.pi, a - 2.0 * np.pi, a)
    return np.where(a < -np.pi, a + 2.0 * np.pi, a)


def matrix_from_euler(angles: ArrayLike, order: str, *, extrinsic: bool = False) -> FloatArray:
    """Rotation matrices (..., 3, 3) from Euler angles (..., 3); see :func:`quat_from_euler`."""
    return _matrix(quat_from_euler(angles, order, extrinsic=extrinsic))


def euler_from_matrix(matrix: ArrayLike, order: str, *, extrinsic: bool = False) -> FloatArray:
    """Euler angles (..., 3) of rotation matrices (..., 3, 3); see :func:`euler_from_quat`."""
    seq = _parse_order(order)
    return euler_from_quat(quat_from_matrix(matrix), seq, extrinsic=extrinsic)


# ---------------------------------------------------------------------- slerp, squad
def slerp(q0: ArrayLike, q1: ArrayLike, s: ArrayLike, *, shortest: bool = True) -> FloatArray:
    """Spherical linear interpolation from ``q0`` (s = 0) to ``q1`` (s = 1).

    ``q0``, ``q1`` (..., 4) and ``s`` (...) broadcast; returns unit quaternions (..., 4)
    turning at a constant rate. With ``shortest=True`` the path takes the shorter arc (the
    sign of ``q1`` is ignored); with ``shortest=False`` it follows the quaternions as given
    (used inside :func:`squad`). Computed as ``q0 exp(s log(q0* q1))``, accurate when the
    two are close. Values of ``s`` outside [0, 1] extrapolate along the same great circle.
    """
    a = as_unit(q0, "q0")
    b = as_unit(q1, "q1")
    u = as_floats(s, "s")
    r = qmul(qconj(a), b)
    if shortest:
        r = np.where((r[..., :1] < 0), -r, r)
    return qmul(a, qexp(u[..., None] * qlog(r)))


def squad(q0: ArrayLike, a: ArrayLike, b: ArrayLike, q1: ArrayLike, s: ArrayLike) -> FloatArray:
    """Shoemake's spherical quadrangle interpolation on one segment (..., 4).

    ``slerp(slerp(q0, q1, s), slerp(a, b, s), 2 s (1 - s))`` between the keys ``q0``
    (s = 0) and ``q1`` (s = 1) with the inner control points ``a`` (after ``q0``) and
    ``b`` (before ``q1``), as :func:`squad_controls` makes them. No arc is flipped: pass
    keys whose neighbours are on the same side (:func:`continuous_signs`), as flipping
    an inner arc would break the join between segments. All arguments broadcast.
    """
    u = as_floats(s, "s")
    outer = slerp(q0, q1, u, shortest=False)
    inner = slerp(a, b, u, shortest=False)
    return slerp(outer, inner, 2.0 * u * (1.0 - u), shortest=False)


def continuous_signs(q: ArrayLike) -> FloatArray:
    """Flip signs along the key axis (-2) so that neighbours take the shorter arc.

    ``q`` is (..., K, 4); the result is normalized, keeps the sign of the first key and
    has ``dot(q[k - 1], q[k]) >= 0`` for every k (q and -q are the same rotation).
    """
    a = as_unit(q)
    if a.ndim < 2:
        raise InputError(f"q: expected shape (..., K, 4) (a sequence of keys), found {a.shape}")
    dots = np.einsum("...i,...i->...", a[..., 1:, :], a[..., :-1, :])
    flips = np.where(dots < 0, -1.0, 1.0)
    signs = np.concatenate((np.ones((*a.shape[:-2], 1)), np.cumprod(flips, axis=-1)), -1)
    return a * signs[..., None]


def squad_controls(
    quaternions: ArrayLike, times: ArrayLike | None = None
) -> tuple[FloatArray, FloatArray]:
    """Inner control points of a C1 squad through keys (..., K, 4) at ``times`` (K,).

    Returns ``(after, before)``, each (..., K, 4): segment k runs
    ``squad(q[k], after[k], before[k + 1], q[k + 1], s)``. The keys must already be
    sign-continuous (:func:`continuous_signs`).

    The tangent at an inner key is the quaternion-log displacement over the two
    neighbouring segments divided by their total time,
    ``w_k = (log(q[k-1]* q[k]) + log(q[k]* q[k+1])) / (t[k+1] - t[k-1])``
    (half the body angular velocity); with uniform times (``times=None``) this is exactly
    Shoemake's ``q[k] exp(-(log(q[k]* q[k+1]) + log(q[k]* q[k-1])) / 4)``. The inner
    points are ``after[k] = q[k] exp((w_k dt_k - L_k) / 2)`` and
    ``before[k] = q[k] exp((L_{k-1} - w_k dt_{k-1}) / 2)``, where ``L_k = log(q[k]* q[k+1])``
    and ``dt_k = t[k+1] - t[k]``, so that the angular velocity is the same on both sides
    of every key. At the ends the tangent is the chord's (``after[0] = q[0]``,
    ``before[-1] = q[-1]``); ``before[0]`` and ``after[-1]`` are unused and equal the keys.
    """
    q = as_unit(quaternions, "quaternions")
    if q.ndim < 2:
        raise InputError(
            f"quaternions: expected shape (..., K, 4) (a sequence of keys), found {q.shape}"
        )
    k = q.shape[-2]
    if times is None:
        t = np.arange(k, dtype=np.float64)
    else:
        t = as_floats(times, "times")
        if t.shape != (k,):
            raise InputError(f"times: expected shape ({k},) to match {k} keys, found {t.shape}")
        nonfinite = np.flatnonzero(~np.isfinite(t))
        if nonfinite.size:
            i = int(nonfinite[0])
            raise InputError(f"times[{i}]: expected a finite number, found {t[i]}")
        bad = np.flatnonzero(~(np.diff(t) > 0))
        if bad.size:
            i = int(bad[0]) + 1
            raise InputError(
                f"times[{i}]: expected strictly increasing times, found {t[i]:g} after "
                f"times[{i - 1}] = {t[i - 1]:g}"
            )
    after = q.copy()
    before = q.copy()
    if k < 3:
        return after, before
    logs = qlog(qmul(qconj(q[..., :-1, :]), q[..., 1:, :]))  # (..., K-1, 3)
    dt = np.diff(t)  # (K-1,)
    tangent = (logs[..., :-1, :] + logs[..., 1:, :]) / (dt[:-1] + dt[1:])[:, None]
    inner = q[..., 1:-1, :]
    after[..., 1:-1, :] = qmul(inner, qexp(0.5 * (tangent * dt[1:, None] - logs[..., 1:, :])))
    before[..., 1:-1, :] = qmul(inner, qexp(0.5 * (logs[..., :-1, :] - tangent * dt[:-1, None])))
    return after, before


# ----------------------------------------------------------------- rigid transforms
def transform_from_matrix(rotation: ArrayLike, translation: ArrayLike) -> FloatArray:
    """Homogeneous transforms (..., 4, 4) from rotation matrices (..., 3, 3) and
    translations (..., 3); the leading shapes broadcast. The matrices are used as given."""
    r = as_floats(rotation, "rotation")
    check_tail(r, (3, 3), "rotation", "(a rotation matrix)")
    p = as_vector(translation, "translation")
    lead = np.broadcast_shapes(r.shape[:-2], p.shape[:-1])
    out = np.zeros((*lead, 4, 4))
    out[..., :3, :3] = r
    out[..., :3, 3] = p
    out[..., 3, 3] = 1.0
    return out


def transform_from_quat(q: ArrayLike, translation: ArrayLike) -> FloatArray:
    """Homogeneous transforms (..., 4, 4) from quaternions (..., 4) (normalized) and
    translations (..., 3); the leading shapes broadcast."""
    return transform_from_matrix(matrix_from_quat(q), translation)


def transform_inverse(transform: ArrayLike) -> FloatArray:
    """Inverse (..., 4, 4) of rigid transforms (..., 4, 4): ``[R^T, -R^T p; 0, 1]``.

    Assumes the upper-left block is a rotation (use ``numpy.linalg.inv`` for transforms
    with scale or shear).
    """
    m = as_floats(transform, "transform")
    check_tail(m, (4, 4), "transform", "(a homogeneous rigid transform)")
    rt = np.swapaxes(m[..., :3, :3], -1, -2)
    out = np.zeros(m.shape)
    out[..., :3, :3] = rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", rt, m[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out
