"""Fixtures of the IK tests: robot models from example-robot-data, a BVH skeleton, and a
small skeleton with every joint type."""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

import pytest

import animkit as ak
from animkit.skeleton import (
    Ball,
    BallExp,
    Fixed,
    Free,
    Mimic,
    Prismatic,
    Revolute,
    Skeleton,
    SkeletonBuilder,
    Universal,
)


def robots_dir() -> Path:
    """The robots folder of the example-robot-data package (fails, never skips)."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.fail("the example-robot-data package is missing (pip install example-robot-data)")
    path = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    if not path.is_dir():
        pytest.fail(f"example-robot-data has no robots folder at {path}")
    return path


@pytest.fixture(scope="session")
def panda_path() -> Path:
    return robots_dir() / "panda_description" / "urdf" / "panda.urdf"


@pytest.fixture(scope="session")
def panda(panda_path: Path) -> Skeleton:
    return ak.io.load_urdf(panda_path)


@pytest.fixture(scope="session")
def human() -> Skeleton:
    return ak.io.load_urdf(robots_dir() / "human_description" / "robots" / "human.urdf")


@pytest.fixture(scope="session")
def bvh_motion(data_dir: Path) -> ak.Motion:
    return ak.io.load_bvh(data_dir / "bvh" / "cmu_05_20_mb.bvh")


@pytest.fixture(scope="session")
def bvh(bvh_motion: ak.Motion) -> Skeleton:
    return bvh_motion.skeleton


@pytest.fixture(scope="session")
def every_joint() -> Skeleton:
    """A chain with every joint type: free root, exp-map ball, revolute about a skew axis,
    prismatic, universal, a mimic, an Euler ball and a fixed end; limits on some."""
    return (
        SkeletonBuilder()
        .add("root", Free("ZXY"), offset=(0.1, 0.2, 0.3))
        .add("a", BallExp(), parent="root", offset=(0.0, 1.0, 0.0))
        .add(
            "b",
            Revolute((1.0, 2.0, 3.0)),
            parent="a",
            offset=(0.0, 1.0, 0.2),
            lower=-2.0,
            upper=2.0,
        )
        .add(
            "c",
            Prismatic((0.3, -1.0, 0.5)),
            parent="b",
            offset=(0.5, 0.0, 0.0),
            lower=-0.5,
            upper=0.5,
        )
        .add("d", Universal((1.0, 0.0, 0.0), (0.0, 0.0, -1.0)), parent="c", offset=(0.0, 0.4, 0.0))
        .add(
            "e",
            Mimic(Revolute((0.0, 1.0, 0.0)), "b.angle", 0.5, 0.1),
            parent="d",
            offset=(0.0, 0.3, 0.0),
        )
        .add("f", Ball("XZY"), parent="e", offset=(0.2, 0.3, 0.0))
        .add("g", Fixed(), parent="f", offset=(0.0, 0.5, 0.0))
        .build()
    )


@pytest.fixture(autouse=True)
def _compiled_kernels(monkeypatch: pytest.MonkeyPatch) -> None:
    """Backend "auto" runs the compiled solver and kernels on every call, small ones too
    (the numpy path of small calls is tested against them in test_pack.py and
    tests/skeleton/test_small_path.py)."""
    from animkit.skeleton import compiling

    monkeypatch.setattr(compiling, "SMALL_WORK", -1)
