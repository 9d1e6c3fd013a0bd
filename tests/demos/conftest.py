"""Shared helpers of the demo tests: reading videos back, an independent FK, mesh volumes."""

from __future__ import annotations

import gc
import warnings
from collections.abc import Callable
from pathlib import Path

import imageio.v3 as iio
import imageio_ffmpeg
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from animkit.render import Mesh
from animkit.skeleton import Skeleton


def _read_video(path: Path) -> tuple[list[np.ndarray], int]:
    """Every frame of an MP4 (imageio's ffmpeg reader) and ffmpeg's own frame count."""
    with warnings.catch_warnings():
        # imageio's ffmpeg reader leaves pipes for the garbage collector to close
        warnings.simplefilter("ignore", ResourceWarning)
        frames = list(iio.imiter(path, plugin="FFMPEG"))
        gc.collect()
    count, _ = imageio_ffmpeg.count_frames_and_secs(str(path))
    return frames, count


@pytest.fixture(scope="session")
def read_video() -> Callable[[Path], tuple[list[np.ndarray], int]]:
    return _read_video


def _fk(sk: Skeleton, params: np.ndarray) -> np.ndarray:
    """joint_to_world (F, J, 4, 4) composed with SciPy rotations from the skeleton's joint
    primitives (independent of animkit's compiled FK)."""
    params = np.atleast_2d(params)
    n = params.shape[0]
    out = np.zeros((n, sk.num_joints, 4, 4))
    for j in range(sk.num_joints):
        local = np.broadcast_to(sk.offsets[j], (n, 4, 4)).copy()
        p = params[:, sk.param_slice(j)]
        for prim in sk.joints[j].primitives:
            step = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
            axis = np.asarray(prim.axis, dtype=np.float64)
            value = p[:, prim.param]
            if prim.kind == "rotate":
                step[:, :3, :3] = Rotation.from_rotvec(value[:, None] * axis).as_matrix()
            elif prim.kind == "translate":
                step[:, :3, 3] = value[:, None] * axis
            else:  # pragma: no cover - the demos use no other kind
                raise AssertionError(prim.kind)
            local = local @ step
        parent = sk.parents[j]
        out[:, j] = local if parent < 0 else out[:, parent] @ local
    return out


@pytest.fixture(scope="session")
def reference_fk() -> Callable[[Skeleton, np.ndarray], np.ndarray]:
    return _fk


def _volume(meshes: Mesh | list[Mesh]) -> float:
    """Enclosed volume of closed, outward-wound meshes (world space), by the divergence
    theorem: the sum of the signed volumes of the tetrahedra (origin, triangle)."""
    total = 0.0
    for m in [meshes] if isinstance(meshes, Mesh) else meshes:
        tri = m.world_vertices()[m.faces]
        total += float(np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum())
    return total / 6.0


@pytest.fixture(scope="session")
def volume() -> Callable[[Mesh | list[Mesh]], float]:
    return _volume
