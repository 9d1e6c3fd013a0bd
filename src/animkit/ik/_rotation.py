"""Rotation helpers of the orientation constraints (numpy reference path).

The orientation residual of a joint frame R (world) against a target Rt is the world-frame
rotation vector e = log(R Rt^T) (radians, angle in [0, pi]). Since dR = [w]x R for the
joint's world angular velocity w, de = J_l(e)^-1 w: :func:`left_jacobian_inverse` gives
that matrix, so the Jacobian of the residual is J_l(e)^-1 times the angular rows of the
skeleton's Jacobian.
"""

from __future__ import annotations

import numpy as np

from animkit.rotations import quat_from_matrix, rotvec_from_quat, skew
from animkit.typing import FloatArray

_SERIES = 1e-3  # below this angle the coefficient of J_l^-1 uses its series


def rotation_log(r: FloatArray) -> FloatArray:
    """Rotation vectors (..., 3), angle in [0, pi], of rotation matrices (..., 3, 3); NaN
    for a matrix that is not finite (a pose whose forward kinematics overflowed)."""
    finite = np.isfinite(r).all(axis=(-2, -1))
    if finite.all():
        return rotvec_from_quat(quat_from_matrix(r))
    out = np.full(r.shape[:-1], np.nan)
    out[finite] = rotvec_from_quat(quat_from_matrix(r[finite]))
    return out


def left_jacobian_inverse(e: FloatArray) -> FloatArray:
    """J_l(e)^-1 = I - [e]x / 2 + c(theta) [e]x^2, (..., 3, 3), for rotation vectors (..., 3).

    c = (1 - (theta / 2) cot(theta / 2)) / theta^2, with its series 1/12 + theta^2/720 + ...
    near 0; finite for theta < 2 pi (the log map gives theta <= pi).
    """
    theta2 = np.einsum("...i,...i->...", e, e)
    theta = np.sqrt(theta2)
    small = theta < _SERIES
    safe = np.where(small, 1.0, theta)
    half = 0.5 * safe
    big = (1.0 - half * np.cos(half) / np.sin(half)) / (safe * safe)
    series = 1.0 / 12.0 + theta2 / 720.0 + theta2 * theta2 / 30240.0
    c = np.where(small, series, big)
    k = skew(e)
    return np.eye(3) - 0.5 * k + c[..., None, None] * (k @ k)
