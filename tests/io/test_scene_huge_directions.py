"""Directions given with huge components (seed 47 scene #79387: an IK orientation target's
quaternion of 1e200s made numpy warn of an overflow in its norm): a quaternion, an axis and a
camera's up and view are scaled before they are normalised, and load as the same direction
given small."""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from animkit.errors import AnimkitError
from animkit.io import load_scene


def _scene(tmp_path: Path, big: float) -> Any:
    doc = {
        "fps": 24,
        "frame_range": [0, 2],
        "camera": {
            "position": [0, 0, 5 * max(big, 1.0)],
            "look_at": [0, 0, 0],
            "up": [0, big, 0],
        },
        "objects": [
            {
                "name": "a",
                "shape": "box",
                "transform": {"rotation": {"axis": [big, 0, big], "angle": 90}},
                "channels": {"rotation": {"value": [big, big, 0, 0]}},
            },
            {
                "name": "b",
                "shape": "box",
                "channels": {"rotation": {"axis": [0, big, big], "angle": 0.5}},
            },
        ],
    }
    path = tmp_path / f"huge{big:g}.json"
    path.write_text(json.dumps(doc))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        scene = load_scene(path)
        poses = scene.sample_frames(np.arange(3))
        return {k: scene.object_to_world(k, poses) for k in scene.objects}, scene


@pytest.mark.parametrize("big", [1e200, 1e300, 1e-200])
def test_huge_or_tiny_directions_load_as_the_same_direction(tmp_path: Path, big: float) -> None:
    got, scene = _scene(tmp_path, big)
    want, _ = _scene(tmp_path, 1.0)
    for key in want:
        assert np.isfinite(got[key]).all()
        np.testing.assert_allclose(got[key], want[key], atol=1e-12)
    assert scene.camera is not None and np.isfinite(scene.camera.up).all()


@pytest.mark.parametrize("fps", [1e-299, 5e-324, 0.0009])
def test_a_frame_rate_below_a_frame_per_thousand_seconds_is_refused(
    tmp_path: Path, fps: float
) -> None:
    """seed 47 scene #55943: `fps: 1.0e-299` put frame 20 at 2e300 s, which overflowed the
    float32 times of a Blender-precision F-curve."""
    path = tmp_path / "slow.json"
    path.write_text(json.dumps({"fps": fps, "frame_range": [0, 20], "objects": []}))
    with pytest.raises(AnimkitError, match=r"slow\.json:1: fps: .*0\.001"):
        load_scene(path)
