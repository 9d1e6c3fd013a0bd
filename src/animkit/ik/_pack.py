"""Compiled checks and packing of rotation and transform targets (one pass, any batch).

Building a constraint for a single target must cost little next to solving it, so the
checks of :mod:`animkit.ik.constraints` (orthonormality, determinant, last row) and the
packing into the solvers' layout run here in one compiled loop; :func:`pack_rotations_into`
and :func:`pack_poses_into` take the numpy reference instead while the compiled loop is
cold and the batch small (:func:`animkit.skeleton.compiling.use_compiled`).
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

from animkit.skeleton.compiling import use_compiled

__all__ = ["pack_poses", "pack_poses_into", "pack_rotations", "pack_rotations_into"]


@numba.njit(cache=True, inline="always")
def _check(r: np.ndarray, row: np.ndarray, off: int, out: np.ndarray, n: int) -> None:
    """Orthonormality error (max |R R^T - I|) and determinant of R = r[:3, :3]; also
    copies R row-major into row[off:off + 9]."""
    err = 0.0
    for i in range(3):
        for c in range(3):
            v = r[i, 0] * r[c, 0] + r[i, 1] * r[c, 1] + r[i, 2] * r[c, 2]
            if i == c:
                v -= 1.0
            err = max(err, abs(v))
            row[off + 3 * i + c] = r[i, c]
    det = (
        r[0, 0] * (r[1, 1] * r[2, 2] - r[1, 2] * r[2, 1])
        - r[0, 1] * (r[1, 0] * r[2, 2] - r[1, 2] * r[2, 0])
        + r[0, 2] * (r[1, 0] * r[2, 1] - r[1, 1] * r[2, 0])
    )
    out[n, 0] = err
    out[n, 1] = det


@numba.njit(cache=True)
def pack_rotations(r: np.ndarray, packed: np.ndarray, report: np.ndarray) -> None:
    """r (N, 3, 3) -> packed (N, 9) row-major; report (N, 2): orthonormality error,
    determinant. NaN shows in the report."""
    for n in range(r.shape[0]):
        _check(r[n], packed[n], 0, report, n)


@numba.njit(cache=True)
def pack_poses(t: np.ndarray, point: np.ndarray, packed: np.ndarray, report: np.ndarray) -> None:
    """t (N, 4, 4) -> packed (N, 12): position of ``point`` (3,) carried by t, then the
    rotation row-major; report (N, 3): orthonormality error, determinant, and the largest
    deviation of the last row from 0 0 0 1."""
    for n in range(t.shape[0]):
        m = t[n]
        _check(m, packed[n], 3, report, n)
        for i in range(3):
            packed[n, i] = m[i, 0] * point[0] + m[i, 1] * point[1] + m[i, 2] * point[2] + m[i, 3]
        last = max(abs(m[3, 0]), abs(m[3, 1]), abs(m[3, 2]), abs(m[3, 3] - 1.0))
        report[n, 2] = last


_PACK_ROTATIONS: Any = pack_rotations
_PACK_POSES: Any = pack_poses


def _check_numpy(r: np.ndarray, report: np.ndarray) -> None:
    """report[:, 0:2] = orthonormality error and determinant of r (N, 3, 3), in numpy."""
    with np.errstate(all="ignore"):  # NaN shows in the report
        gram = r @ np.swapaxes(r, -1, -2) - np.eye(3)
        report[:, 0] = np.abs(gram).max(axis=(-2, -1), initial=0.0)
        report[:, 1] = np.einsum("ni,ni->n", r[:, 0], np.cross(r[:, 1], r[:, 2]))


def pack_rotations_into(r: np.ndarray, packed: np.ndarray, report: np.ndarray) -> None:
    """:func:`pack_rotations`, compiled or in numpy."""
    if use_compiled(_PACK_ROTATIONS, r.shape[0]):
        _PACK_ROTATIONS(r, packed, report)
        return
    packed[:] = r.reshape(-1, 9)
    _check_numpy(r, report)


def pack_poses_into(
    t: np.ndarray, point: np.ndarray, packed: np.ndarray, report: np.ndarray
) -> None:
    """:func:`pack_poses`, compiled or in numpy."""
    if use_compiled(_PACK_POSES, t.shape[0]):
        _PACK_POSES(t, point, packed, report)
        return
    rot = t[:, :3, :3]
    packed[:, 3:] = rot.reshape(-1, 9)
    packed[:, :3] = rot @ point + t[:, :3, 3]
    _check_numpy(rot, report)
    report[:, 2] = np.abs(t[:, 3] - (0.0, 0.0, 0.0, 1.0)).max(axis=-1)
