"""Plain numpy forward kinematics and Jacobians: the reference the compiled kernels are
tested against.

Written independently of :mod:`animkit.skeleton._kernels`: it works from the joint types'
own primitives (not the flattened tables), multiplies full 4x4 matrices, takes the exp map
from SciPy, and differentiates the product of transforms by the product rule (the exp map
through Gallego & Yezzi's formula for dR/dr, not the left Jacobian). Slow; for tests.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.transform import Rotation

from animkit.rotations import skew
from animkit.skeleton.joints import Mimic, Primitive
from animkit.skeleton.skeleton import Skeleton
from animkit.typing import FloatArray

__all__ = ["fk_reference", "jacobian_reference"]


def _homogeneous(rot: FloatArray, trans: FloatArray) -> FloatArray:
    """(N, 3, 3) rotations and (N, 3) translations -> (N, 4, 4)."""
    out = np.zeros((rot.shape[0], 4, 4))
    out[:, :3, :3] = rot
    out[:, :3, 3] = trans
    out[:, 3, 3] = 1.0
    return out


def _derivative(rot: FloatArray | None, trans: FloatArray | None, n: int) -> FloatArray:
    """A derivative of a rigid transform: (N, 4, 4) with a zero last row."""
    out = np.zeros((n, 4, 4))
    if rot is not None:
        out[:, :3, :3] = rot
    if trans is not None:
        out[:, :3, 3] = trans
    return out


def _factors(
    sk: Skeleton, p: FloatArray, j: int
) -> list[tuple[FloatArray, list[tuple[int, float, FloatArray]]]]:
    """Joint j's local transform as factors: [(F (N,4,4), [(param, scale, dF/dparam)])]."""
    n = p.shape[0]
    jt = sk.joints[j]
    start = sk.param_slice(j).start
    out: list[tuple[FloatArray, list[tuple[int, float, FloatArray]]]] = [
        (np.broadcast_to(sk.offsets[j], (n, 4, 4)), [])
    ]
    prim: Primitive
    for prim in jt.primitives:
        if prim.kind == "exp":
            r = p[:, start : start + 3]
            rot = Rotation.from_rotvec(r).as_matrix()
            theta2 = np.sum(r * r, axis=-1)
            derivs = []
            for i in range(3):
                e = np.zeros(3)
                e[i] = 1.0
                cross = np.cross(r, e - np.einsum("nab,b->na", rot, e))
                with np.errstate(invalid="ignore", divide="ignore"):
                    omega_hat = (r[:, i, None, None] * skew(r) + skew(cross)) / theta2[
                        :, None, None
                    ]
                omega_hat[theta2 < 1e-20] = skew(e)
                derivs.append((start + i, 1.0, _derivative(omega_hat @ rot, None, n)))
            out.append((_homogeneous(rot, np.zeros((n, 3))), derivs))
            continue
        if isinstance(jt, Mimic):
            index = sk.param_index(jt.master[prim.param])
            scale, bias = jt.multiplier[prim.param], jt.offset[prim.param]
        else:
            index, scale, bias = start + prim.param, 1.0, 0.0
        q = scale * p[:, index] + bias
        axis = np.asarray(prim.axis)
        if prim.kind == "rotate":
            rot = Rotation.from_rotvec(q[:, None] * axis).as_matrix()
            d = _derivative(skew(axis) @ rot, None, n)
            out.append((_homogeneous(rot, np.zeros((n, 3))), [(index, scale, d)]))
        else:
            d = _derivative(None, np.broadcast_to(axis, (n, 3)), n)
            trans = q[:, None] * axis
            out.append(
                (_homogeneous(np.broadcast_to(np.eye(3), (n, 3, 3)), trans), [(index, scale, d)])
            )
    return out


def fk_reference(sk: Skeleton, p: ArrayLike) -> FloatArray:
    """joint_to_world (..., J, 4, 4) for p (..., P), by 4x4 matrix products."""
    a = np.asarray(p, dtype=np.float64)
    flat = a.reshape(-1, sk.dof)
    n = flat.shape[0]
    world = np.empty((n, sk.num_joints, 4, 4))
    for j in range(sk.num_joints):
        local = np.broadcast_to(np.eye(4), (n, 4, 4))
        for f, _ in _factors(sk, flat, j):
            local = local @ f
        par = int(sk.parents[j])
        world[:, j] = local if par < 0 else world[:, par] @ local
    return world.reshape(*a.shape[:-1], sk.num_joints, 4, 4)


def jacobian_reference(
    sk: Skeleton, p: ArrayLike, joint: str | int, point: ArrayLike = (0.0, 0.0, 0.0)
) -> FloatArray:
    """(..., 6, P) Jacobian of a point of a joint, by the product rule over 4x4 factors."""
    a = np.asarray(p, dtype=np.float64)
    flat = a.reshape(-1, sk.dof)
    n = flat.shape[0]
    pt = np.append(np.asarray(point, dtype=np.float64), 1.0)
    factors = [f for j in sk.ancestors(joint) for f in _factors(sk, flat, j)]
    mats = [f for f, _ in factors]
    prefix = [np.broadcast_to(np.eye(4), (n, 4, 4))]
    for f in mats:
        prefix.append(prefix[-1] @ f)
    suffix = [np.broadcast_to(np.eye(4), (n, 4, 4))]
    for f in reversed(mats):
        suffix.append(f @ suffix[-1])
    suffix.reverse()  # suffix[i] = product of mats[i:]
    total = prefix[-1]
    jac = np.zeros((n, 6, sk.dof))
    for i, (_, derivs) in enumerate(factors):
        for index, scale, d in derivs:
            dt = prefix[i] @ d @ suffix[i + 1]
            jac[:, :3, index] += scale * (dt @ pt)[:, :3]
            w_hat = dt[:, :3, :3] @ np.swapaxes(total[:, :3, :3], -1, -2)
            jac[:, 3:, index] += scale * np.stack(
                [w_hat[:, 2, 1], w_hat[:, 0, 2], w_hat[:, 1, 0]], axis=-1
            )
    return jac.reshape(*a.shape[:-1], 6, sk.dof)
