"""Fixtures of the viewer tests: copies of real files to edit, a small URDF arm."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

ARM_URDF = """<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="upper"/>
  <link name="fore"/>
  <link name="hand"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.6" upper="0.6" effort="1" velocity="1"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="fore"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.3" upper="1.2" effort="1" velocity="1"/>
  </joint>
  <joint name="wrist" type="revolute">
    <parent link="fore"/><child link="hand"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="1" velocity="1"/>
  </joint>
</robot>
"""


@pytest.fixture
def walk_bvh(data_dir: Path, tmp_path: Path) -> Path:
    """A copy of the CMU 31-joint walk (CRLF, ZYX) in a fresh folder, free to edit."""
    folder = tmp_path / "scenes"
    folder.mkdir()
    path = folder / "walk.bvh"
    shutil.copyfile(data_dir / "bvh" / "cmu_05_20_mb.bvh", path)
    return path


@pytest.fixture
def arm_urdf(tmp_path: Path) -> Path:
    """A three-joint arm with tight limits."""
    path = tmp_path / "arm.urdf"
    path.write_text(ARM_URDF)
    return path
