"""Batched helpers of the scene graph: influences, rigid blending, aiming rotations.

Transforms are (..., 4, 4) homogeneous rigid transforms (rotation block, translation
column); vectors (..., 3). Every function takes any leading shape.
"""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from animkit.errors import InputError
from animkit.rotations import matrix_from_quat, quat_from_matrix, slerp

FloatArray: TypeAlias = NDArray[np.float64]


def sample_animatable(value: object, t: FloatArray, name: str) -> FloatArray:
    """``value`` at times ``t`` (any shape, seconds) -> ``t.shape``.

    ``value`` is a number, a channel with ``.sample(t)``, or a callable of ``t``.
    """
    sampler = getattr(value, "sample", None)
    if callable(sampler):
        raw = sampler(t)
    elif callable(value):
        raw = value(t)
    else:
        raw = value
    try:
        out = np.broadcast_to(np.asarray(raw, dtype=np.float64), t.shape)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"{name}: expected a number, a function of time or a channel giving shape "
            f"{t.shape}, found {np.shape(raw)}"
        ) from exc
    if not np.all(np.isfinite(out)):
        raise InputError(f"{name}: expected finite values, found {out[~np.isfinite(out)][0]}")
    return out


def check_influence(value: object, name: str) -> object:
    """Refuse a constant influence outside [0, 1]; animated ones are clipped when sampled."""
    if isinstance(value, (int, float, np.floating, np.integer)) and not 0.0 <= value <= 1.0:
        raise InputError(f"{name}.influence: expected a number in [0, 1], found {value}")
    return value


def as_vec3(value: ArrayLike, name: str) -> FloatArray:
    """A finite 3-vector (or (..., 3) batch)."""
    v = np.asarray(value, dtype=np.float64)
    if v.shape[-1:] != (3,) or not np.all(np.isfinite(v)):
        raise InputError(f"{name}: expected finite (..., 3) values, found shape {v.shape}")
    return v


def as_unit3(value: ArrayLike, name: str) -> FloatArray:
    """A unit 3-vector from a non-zero one."""
    v = as_vec3(value, name)
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    if np.any(n < 1e-12):
        raise InputError(f"{name}: expected a non-zero axis, found {v.tolist()}")
    return v / n


def blend_rigid(a: FloatArray, b: FloatArray, w: FloatArray) -> FloatArray:
    """Blend rigid transforms ``a`` -> ``b`` (..., 4, 4) by ``w`` (...): positions lerp,
    rotations slerp; ``w == 0`` gives ``a`` and ``w == 1`` gives ``b`` exactly."""
    w = np.clip(w, 0.0, 1.0)
    qa = quat_from_matrix(a[..., :3, :3])
    qb = quat_from_matrix(b[..., :3, :3])
    out = np.zeros(np.broadcast_shapes(a.shape, b.shape))
    out[..., :3, :3] = matrix_from_quat(slerp(qa, qb, w))
    out[..., :3, 3] = (1.0 - w[..., None]) * a[..., :3, 3] + w[..., None] * b[..., :3, 3]
    out[..., 3, 3] = 1.0
    out = np.where((w == 0.0)[..., None, None], a, out)
    return np.where((w == 1.0)[..., None, None], b, out)


def _basis(first: FloatArray, second: FloatArray) -> FloatArray:
    """Right-handed orthonormal frames (..., 3, 3) whose columns are ``first`` (unit), the
    part of ``second`` orthogonal to it (unit), and their cross product."""
    third = np.cross(first, second)
    third = third / np.linalg.norm(third, axis=-1, keepdims=True)
    return np.stack([first, np.cross(third, first), third], axis=-1)


def _fallback_up(direction: FloatArray, up: FloatArray) -> FloatArray:
    """``up``, replaced where it is (nearly) parallel to ``direction`` by the world axis
    least aligned with ``direction``."""
    cross = np.linalg.norm(np.cross(direction, up), axis=-1)
    least = np.argmin(np.abs(direction), axis=-1)
    other = np.eye(3)[least]
    return np.where((cross < 1e-9)[..., None], other, up)


def aim_rotation(
    direction: FloatArray, axis: FloatArray, up_axis: FloatArray, world_up: FloatArray
) -> FloatArray:
    """Rotations R (..., 3, 3) with ``R @ axis`` along ``direction`` exactly and ``R @
    up_axis`` as close to ``world_up`` as that allows.

    ``direction`` (..., 3) non-zero; ``axis`` and ``up_axis`` (3,) unit, not parallel;
    ``world_up`` (..., 3) unit. Where ``world_up`` is parallel to ``direction`` another world
    axis serves as the up reference.
    """
    d = direction / np.linalg.norm(direction, axis=-1, keepdims=True)
    wu = _fallback_up(d, np.broadcast_to(world_up, d.shape))
    world = _basis(d, wu)
    local = _basis(np.broadcast_to(axis, d.shape), np.broadcast_to(up_axis, d.shape))
    return world @ np.swapaxes(local, -1, -2)


def axis_rotation(axis: FloatArray, angle: FloatArray) -> FloatArray:
    """Rotation matrices (..., 3, 3) by ``angle`` (..., radians) about unit ``axis`` (..., 3)
    (Rodrigues)."""
    k = axis
    kx = np.zeros((*k.shape[:-1], 3, 3))
    kx[..., 0, 1], kx[..., 0, 2] = -k[..., 2], k[..., 1]
    kx[..., 1, 0], kx[..., 1, 2] = k[..., 2], -k[..., 0]
    kx[..., 2, 0], kx[..., 2, 1] = -k[..., 1], k[..., 0]
    s = np.sin(angle)[..., None, None]
    c = np.cos(angle)[..., None, None]
    return np.eye(3) + s * kx + (1.0 - c) * (kx @ kx)


def with_rotation(transform: FloatArray, rotation: FloatArray) -> FloatArray:
    """``transform`` (..., 4, 4) with its rotation block replaced by ``rotation``."""
    shape = np.broadcast_shapes(transform.shape[:-2], rotation.shape[:-2])
    out = np.array(np.broadcast_to(transform, (*shape, 4, 4)))
    out[..., :3, :3] = rotation
    return out


def with_position(transform: FloatArray, position: FloatArray) -> FloatArray:
    """``transform`` (..., 4, 4) with its translation replaced by ``position`` (..., 3)."""
    shape = np.broadcast_shapes(transform.shape[:-2], position.shape[:-1])
    out = np.array(np.broadcast_to(transform, (*shape, 4, 4)))
    out[..., :3, 3] = position
    return out
