"""The maths of one joint primitive, once, as inlined compiled functions.

Every kernel that walks the skeleton's tables (forward kinematics and Jacobians in
:mod:`animkit.skeleton._kernels`, inverse kinematics in :mod:`animkit.ik._kernel`, the
dynamics) builds a primitive's rotation and the exp map's derivative from these, and the
orientation residual's rotation log and its inverse left Jacobian:

- :func:`axis_angle`: the rotation about a unit axis (Rodrigues' formula);
- :func:`exp_coefficients` and :func:`skew_series`: I + a [r]x + b [r]x^2, which is the exp
  map's rotation R(r) with (a, b) = (sin t / t, (1 - cos t) / t^2) and its left Jacobian
  J_l(r) with ((1 - cos t) / t^2, (t - sin t) / t^3), t = |r|;
- :func:`rotation_log`: log R by Shepperd's quaternion (angle in [0, pi]);
- :func:`left_jacobian_inverse`: J_l(e)^-1 = I - [e]x / 2 + c [e]x^2.

Matrices are returned as nine scalars, row-major (the kernels keep them in registers).
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = [
    "axis_angle",
    "exp_coefficients",
    "left_jacobian_inverse",
    "rotation_log",
    "skew_series",
]

SMALL = 1e-2  # below this angle (radians) the exp-map coefficients use their series
SERIES = 1e-3  # J_l^-1 series below this angle (as animkit.ik._rotation)

Nine = tuple[float, float, float, float, float, float, float, float, float]


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def exp_coefficients(theta2: float) -> tuple[float, float, float]:
    """sin(t)/t, (1 - cos t)/t**2, (t - sin t)/t**3 for t = sqrt(theta2), series near 0."""
    if theta2 < SMALL * SMALL:
        a = 1.0 - theta2 / 6.0 * (1.0 - theta2 / 20.0 * (1.0 - theta2 / 42.0))
        b = 0.5 - theta2 / 24.0 * (1.0 - theta2 / 30.0 * (1.0 - theta2 / 56.0))
        c = 1.0 / 6.0 - theta2 / 120.0 * (1.0 - theta2 / 42.0 * (1.0 - theta2 / 72.0))
        return a, b, c
    t = math.sqrt(theta2)
    s = math.sin(t)
    h = math.sin(0.5 * t)
    return s / t, 2.0 * h * h / theta2, (t - s) / (theta2 * t)


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def skew_series(rx: float, ry: float, rz: float, b1: float, b2: float) -> Nine:
    """I + b1 [r]x + b2 [r]x^2, row-major."""
    return (
        1.0 - b2 * (ry * ry + rz * rz),
        b2 * rx * ry - b1 * rz,
        b2 * rx * rz + b1 * ry,
        b2 * rx * ry + b1 * rz,
        1.0 - b2 * (rx * rx + rz * rz),
        b2 * ry * rz - b1 * rx,
        b2 * rx * rz - b1 * ry,
        b2 * ry * rz + b1 * rx,
        1.0 - b2 * (rx * rx + ry * ry),
    )


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def axis_angle(x: float, y: float, z: float, c: float, s: float) -> Nine:
    """The rotation by the angle with cosine c and sine s about the unit axis (x, y, z)."""
    t = 1.0 - c
    return (
        c + t * x * x,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        c + t * y * y,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        c + t * z * z,
    )


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def rotation_log(r: np.ndarray, out: np.ndarray) -> float:
    """out = log(r) (rotation vector, angle in [0, pi]) by Shepperd's quaternion; returns
    the angle (NaN for a matrix that is not finite)."""
    m00 = r[0, 0]
    m11 = r[1, 1]
    m22 = r[2, 2]
    trace = m00 + m11 + m22
    d21 = r[2, 1] - r[1, 2]
    d02 = r[0, 2] - r[2, 0]
    d10 = r[1, 0] - r[0, 1]
    s01 = r[0, 1] + r[1, 0]
    s02 = r[0, 2] + r[2, 0]
    s12 = r[1, 2] + r[2, 1]
    if trace >= m00 and trace >= m11 and trace >= m22:
        w, x, y, z = 1.0 + trace, d21, d02, d10
    elif m00 >= m11 and m00 >= m22:
        w, x, y, z = d21, 1.0 + m00 - m11 - m22, s01, s02
    elif m11 >= m22:
        w, x, y, z = d02, s01, 1.0 - m00 + m11 - m22, s12
    else:
        w, x, y, z = d10, s02, s12, 1.0 - m00 - m11 + m22
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    if w < 0.0:
        norm = -norm
    w /= norm
    x /= norm
    y /= norm
    z /= norm
    s = math.sqrt(x * x + y * y + z * z)
    angle = 2.0 * math.atan2(s, w)
    f = angle / s if s > 0.0 else 2.0
    out[0] = f * x
    out[1] = f * y
    out[2] = f * z
    return angle


@numba.njit(cache=True, fastmath={"contract"}, inline="always")
def left_jacobian_inverse(e: np.ndarray, out: np.ndarray) -> None:
    """out = J_l(e)^-1 = I - [e]x/2 + c [e]x^2."""
    theta2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2]
    theta = math.sqrt(theta2)
    if theta < SERIES:
        c = 1.0 / 12.0 + theta2 / 720.0 + theta2 * theta2 / 30240.0
    else:
        h = 0.5 * theta
        c = (1.0 - h * math.cos(h) / math.sin(h)) / theta2
    x = e[0]
    y = e[1]
    z = e[2]
    out[0, 0] = 1.0 - c * (y * y + z * z)
    out[1, 1] = 1.0 - c * (x * x + z * z)
    out[2, 2] = 1.0 - c * (x * x + y * y)
    out[0, 1] = 0.5 * z + c * x * y
    out[1, 0] = -0.5 * z + c * x * y
    out[0, 2] = -0.5 * y + c * x * z
    out[2, 0] = 0.5 * y + c * x * z
    out[1, 2] = 0.5 * x + c * y * z
    out[2, 1] = -0.5 * x + c * y * z
