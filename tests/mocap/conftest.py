"""Fixtures of the motion-capture tests: the shared captures (trimmed), the URDF humanoids."""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

import numpy as np
import pytest

import animkit as ak
from animkit.skeleton import Skeleton


def robots_dir() -> Path:
    """The robots folder of the example-robot-data package (fails, never skips)."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.fail("the example-robot-data package is missing (pip install example-robot-data)")
    return Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))


def trimmed(motion: ak.Motion, frames: slice) -> ak.Motion:
    return ak.Motion(motion.skeleton, np.array(motion.params[frames]), motion.frame_time)


@pytest.fixture(scope="session")
def cmu_full(data_dir: Path) -> ak.Motion:
    return ak.io.load_bvh(data_dir / "bvh" / "cmu_05_20_mb.bvh")


@pytest.fixture(scope="session")
def cmu(cmu_full: ak.Motion) -> ak.Motion:
    """CMU 31-joint (the CMU unit, 120 fps): 1.5 s, from 5 s."""
    return trimmed(cmu_full, slice(600, 780))


@pytest.fixture(scope="session")
def cmu_planted(cmu_full: ak.Motion) -> ak.Motion:
    """The same capture, 1.5 s from 0.83 s: both ankles planted in it (and in its first
    third), where the 1.5 s from 5 s turn on sliding feet."""
    return trimmed(cmu_full, slice(100, 280))


@pytest.fixture(scope="session")
def cmu_old(data_dir: Path) -> ak.Motion:
    return ak.io.load_bvh(data_dir / "bvh" / "cmu_94_01.bvh")


@pytest.fixture(scope="session")
def lafan_full(data_dir: Path) -> ak.Motion:
    return ak.io.load_bvh(data_dir / "bvh" / "freemocap_lafan1skel_bvhtools_test.bvh")


@pytest.fixture(scope="session")
def lafan(lafan_full: ak.Motion) -> ak.Motion:
    """LAFAN1 22-joint (centimetres, 30 fps): 4 s of walking, from 56 s."""
    return trimmed(lafan_full, slice(1680, 1800))


@pytest.fixture(scope="session")
def human() -> Skeleton:
    return ak.io.load_urdf(robots_dir() / "human_description" / "robots" / "human.urdf")


@pytest.fixture(scope="session")
def talos() -> Skeleton:
    return ak.io.load_urdf(robots_dir() / "talos_data" / "robots" / "talos_reduced.urdf")
