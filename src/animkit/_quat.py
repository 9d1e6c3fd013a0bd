"""Quaternion kernels and input checks that :mod:`animkit.rotations` is built on.

The unchecked kernels (``q...``) take (..., 4) float arrays, validate nothing and
broadcast; they serve animkit's own hot paths (the curves evaluate with them). Users call
the checked API of :mod:`animkit.rotations`, which re-exports them.
"""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import InputError

__all__ = [
    "HUGE",
    "TINY",
    "as_floats",
    "as_quat",
    "as_unit",
    "as_vector",
    "check_tail",
    "place",
    "qcanonical",
    "qconj",
    "qexp",
    "qlog",
    "qmul",
    "qrotate",
]

FloatArray: TypeAlias = NDArray[np.float64]

# Squared norms outside (TINY, HUGE) take the careful normalization path.
TINY = 1e-280
HUGE = 1e280


# ------------------------------------------------------------------------------ checks
def as_floats(x: ArrayLike, name: str) -> FloatArray:
    try:
        return np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected numbers, could not convert: {exc}") from None


def check_tail(x: FloatArray, tail: tuple[int, ...], name: str, what: str) -> None:
    n = len(tail)
    if x.ndim < n or x.shape[x.ndim - n :] != tail:
        want = ", ".join(["..."] + [str(d) for d in tail])
        raise InputError(f"{name}: expected shape ({want}) {what}, found shape {x.shape}")


def place(index: tuple[int, ...], name: str) -> str:
    return f"{name}[{', '.join(str(int(i)) for i in index)}]" if index else name


def as_vector(x: ArrayLike, name: str, what: str = "(x, y, z)") -> FloatArray:
    v = as_floats(x, name)
    check_tail(v, (3,), name, what)
    return v


def as_quat(q: ArrayLike, name: str = "q") -> FloatArray:
    """Shape-checked (..., 4) float array (not normalized)."""
    a = as_floats(q, name)
    check_tail(a, (4,), name, "(w, x, y, z)")
    return a


def as_unit(q: ArrayLike, name: str = "q") -> FloatArray:
    """Validated unit quaternions (..., 4): zero and non-finite quaternions are refused."""
    a = as_quat(q, name)
    n2 = np.einsum("...i,...i->...", a, a)
    ok = (n2 > TINY) & (n2 < HUGE)
    if ok.all():
        return a / np.sqrt(n2)[..., None]
    # The careful path: non-finite or zero input is refused; very small or very large
    # quaternions are rescaled before normalizing, so that their squares neither
    # underflow nor overflow.
    finite = np.isfinite(a).all(axis=-1)
    if not finite.all():
        idx = tuple(np.argwhere(~finite)[0]) if finite.ndim else ()
        bad = a[idx] if idx else a
        raise InputError(f"{place(idx, name)}: expected finite numbers (w, x, y, z), found {bad}")
    scale = np.abs(a).max(axis=-1)
    zero = scale == 0.0
    if zero.any():
        idx = tuple(np.argwhere(zero)[0]) if zero.ndim else ()
        raise InputError(
            f"{place(idx, name)}: expected a non-zero quaternion (w, x, y, z), "
            "found (0, 0, 0, 0), which is no rotation"
        )
    b = a / scale[..., None]
    return b / np.sqrt(np.einsum("...i,...i->...", b, b))[..., None]


# ---------------------------------------------------------------- quaternion algebra
def qmul(a: FloatArray, b: FloatArray) -> FloatArray:
    """Hamilton product of (..., 4) arrays, broadcasting, no checks."""
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack(
        (
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ),
        axis=-1,
    )


def qconj(q: FloatArray) -> FloatArray:
    """Conjugate (w, -x, -y, -z) of (..., 4) arrays, no checks."""
    out = -q
    out[..., 0] = q[..., 0]
    return out


def qcanonical(q: FloatArray) -> FloatArray:
    """Flip to w > 0; when w == 0, make the first non-zero of (x, y, z) positive."""
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    neg = (w < 0) | ((w == 0) & ((x < 0) | ((x == 0) & ((y < 0) | ((y == 0) & (z < 0))))))
    return np.where(neg[..., None], -q, q)


def qrotate(q: FloatArray, v: FloatArray) -> FloatArray:
    """Rotate vectors (..., 3) by unit quaternions (..., 4), broadcasting, no checks.

    ``v + w t + u x t`` with ``t = 2 u x v`` (u the vector part of q).
    """
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    vx, vy, vz = v[..., 0], v[..., 1], v[..., 2]
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    out = np.empty((*np.broadcast_shapes(q.shape[:-1], v.shape[:-1]), 3))
    out[..., 0] = vx + w * tx + (y * tz - z * ty)
    out[..., 1] = vy + w * ty + (z * tx - x * tz)
    out[..., 2] = vz + w * tz + (x * ty - y * tx)
    return out


def qexp(v: FloatArray) -> FloatArray:
    """Quaternion exponential of the pure quaternion (0, v): (cos|v|, sin|v| v/|v|)."""
    theta = np.sqrt(np.einsum("...i,...i->...", v, v))
    return np.concatenate((np.cos(theta)[..., None], v * np.sinc(theta / np.pi)[..., None]), -1)


def qlog(q: FloatArray) -> FloatArray:
    """Quaternion logarithm of unit quaternions: phi * axis with phi = atan2(|u|, w) in [0, pi].

    Half the rotation vector when ``w >= 0``. At ``q = -1`` the axis is undefined and the
    zero vector is returned.
    """
    u = q[..., 1:]
    s = np.sqrt(np.einsum("...i,...i->...", u, u))
    phi = np.arctan2(s, q[..., 0])
    scale = np.divide(phi, s, out=np.ones_like(s), where=s > 0)
    return u * scale[..., None]
