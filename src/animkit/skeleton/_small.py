"""Forward kinematics and chain Jacobians over the skeleton's tables in numpy, for small
workloads: the path :class:`~animkit.skeleton.Skeleton` takes while its compiled kernel
has not been needed (see :func:`animkit.skeleton.compiling.use_compiled`).

It walks the same :class:`~animkit.skeleton.tables.KinematicTables` as
:mod:`animkit.skeleton._kernels`, joint by joint, each step vectorized over the poses, and
builds every primitive from the same functions of :mod:`animkit.skeleton.primitives` (their
Python bodies, applied to arrays). Results equal the compiled kernels' to rounding (the
tests compare them); a call costs tens of microseconds per primitive, where compiling the
kernel costs seconds.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from animkit.skeleton.primitives import axis_angle, exp_coefficients, skew_series
from animkit.skeleton.tables import EXP, TRANS, TX, TY, TZ, KinematicTables
from animkit.typing import FloatArray

__all__ = ["chain_eval", "fk"]


_AXIS_ANGLE: Any = axis_angle.py_func  # the same formulas, elementwise on arrays
_SKEW_SERIES: Any = skew_series.py_func
_EXP_COEFFICIENTS: Any = exp_coefficients.py_func
_TRANSLATIONS = (TRANS, TX, TY, TZ)


def _nine(values: tuple[FloatArray, ...]) -> FloatArray:
    """Nine (N,) arrays, a row-major 3x3 matrix -> (N, 3, 3)."""
    return np.stack(np.broadcast_arrays(*values), axis=-1).reshape(-1, 3, 3)


def _exp_parts(r: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The exp map's coefficients (N, 3) of rotation vectors r (N, 3), point by point."""
    coef = np.array([_EXP_COEFFICIENTS(float(t)) for t in np.einsum("ni,ni->n", r, r)])
    coef = coef.reshape(-1, 3)
    return coef[:, 0], coef[:, 1], coef[:, 2]


def _apply(m: FloatArray, t: KinematicTables, k: int, p: FloatArray) -> None:
    """m (N, 3, 4) = m @ primitive k at poses p (N, P), in place."""
    kind = int(t.kinds[k])
    first = int(t.params[k])
    if kind == EXP:
        r = p[:, first : first + 3]
        a, b, _ = _exp_parts(r)
        rot = _nine(_SKEW_SERIES(r[:, 0], r[:, 1], r[:, 2], a, b))
        m[:, :, :3] = m[:, :, :3] @ rot
        return
    q = t.scales[k] * p[:, first] + t.biases[k]
    if kind in _TRANSLATIONS:
        m[:, :, 3] += q[:, None] * (m[:, :, :3] @ t.axes[k])
        return
    x, y, z = t.axes[k]
    rot = _nine(_AXIS_ANGLE(x, y, z, np.cos(q), np.sin(q)))
    m[:, :, :3] = m[:, :, :3] @ rot


def _compose(parent: FloatArray | None, offset: FloatArray, n: int) -> FloatArray:
    """parent (N, 3, 4) @ offset (4, 4) -> (N, 3, 4); the offset alone for a root."""
    if parent is None:
        return np.array(np.broadcast_to(offset[:3], (n, 3, 4)))
    out = parent[:, :, :3] @ offset[:3]
    out[:, :, 3] += parent[:, :, 3]
    return out


def _homogeneous(m: FloatArray) -> FloatArray:
    """(..., 3, 4) -> (..., 4, 4) with the row (0, 0, 0, 1)."""
    out = np.zeros((*m.shape[:-2], 4, 4))
    out[..., :3, :] = m
    out[..., 3, 3] = 1.0
    return out


def fk(t: KinematicTables, p: FloatArray, local: bool = False) -> FloatArray:
    """joint_to_world (N, J, 4, 4) of every joint at poses p (N, P) (``local``: the
    child_to_parent transforms), as :func:`animkit.skeleton._kernels.fk_kernel`."""
    n = p.shape[0]
    world = np.empty((n, t.num_joints, 3, 4))
    for j in range(t.num_joints):
        par = -1 if local else int(t.parents[j])
        m = _compose(None if par < 0 else world[:, par], t.offsets[j], n)
        for k in range(int(t.prim_start[j]), int(t.prim_start[j + 1])):
            _apply(m, t, k, p)
        world[:, j] = m
    return _homogeneous(world)


def chain_eval(
    t: KinematicTables, p: FloatArray, chain: NDArray[np.int64], point: FloatArray, want: bool
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Along ``chain`` (root to joint): joint_to_world (N, 4, 4), the world point (N, 3) of
    ``point`` (N, 3) and, when ``want``, the Jacobian (N, 6, P) (linear rows, then angular),
    as :func:`animkit.skeleton._kernels.chain_kernel`."""
    n = p.shape[0]
    m: FloatArray | None = None
    columns: list[tuple[int, float, bool, FloatArray, FloatArray]] = []
    for j in chain:
        m = _compose(m, t.offsets[j], n)
        for k in range(int(t.prim_start[j]), int(t.prim_start[j + 1])):
            kind = int(t.kinds[k])
            first = int(t.params[k])
            if want:
                origin = m[:, :, 3].copy()
                if kind == EXP:  # world axes R_frame @ J_l(r)[:, i]
                    r = p[:, first : first + 3]
                    _, b, c = _exp_parts(r)
                    jl = _nine(_SKEW_SERIES(r[:, 0], r[:, 1], r[:, 2], b, c))
                    axes = m[:, :, :3] @ jl
                    for i in range(3):
                        columns.append((first + i, 1.0, False, axes[:, :, i], origin))
                else:
                    axis = m[:, :, :3] @ t.axes[k]
                    slide = kind in _TRANSLATIONS
                    columns.append((first, float(t.scales[k]), slide, axis, origin))
            _apply(m, t, k, p)
    assert m is not None
    x = np.einsum("nij,nj->ni", m[:, :, :3], point) + m[:, :, 3]
    jac = np.zeros((n if want else 0, 6, p.shape[1]))
    for col, scale, slide, axis, origin in columns:
        if slide:
            jac[:, :3, col] += scale * axis
        else:
            jac[:, :3, col] += scale * np.cross(axis, x - origin)
            jac[:, 3:, col] += scale * axis
    return _homogeneous(m), x, jac
