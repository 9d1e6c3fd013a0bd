"""Golden images: whole frames compared with reviewed pictures in tests/render/golden/.

The comparison allows what differs between machines (rounding in the last bit of a few
edge samples) but not a change of picture: the mean absolute difference over all channels
must stay under 1.0 (of 255), and fewer than 0.5 % of the pixels may differ by more than 24
in some channel. Regenerate after an intended change with

    ANIMKIT_UPDATE_GOLDEN=1 .venv/bin/python -m pytest tests/render/test_golden.py

and look at every picture before committing it.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import animkit as ak
from animkit.render import (
    Camera,
    Ground,
    OnionSkin,
    SkeletonStyle,
    box,
    capsule,
    cylinder,
    lamp,
    motion_style,
    plane,
    render_frames,
    sphere,
)
from animkit.rotations import quat_from_axis_angle

GOLDEN = Path(__file__).resolve().parent / "golden"
SIZE = (192, 144)


def compare(name: str, image: np.ndarray, want: np.ndarray) -> None:
    """Assert that ``image`` shows the same picture as ``want`` (see the module notes)."""
    assert image.shape == want.shape, f"{name}: shape {image.shape}, expected {want.shape}"
    diff = np.abs(image.astype(np.int16) - want.astype(np.int16))
    assert diff.mean() < 1.0, f"{name}: mean absolute difference {diff.mean():.3f}"
    bad = (diff.max(axis=2) > 24).mean()
    assert bad < 0.005, f"{name}: {100 * bad:.2f} % of the pixels differ by more than 24"


def check_golden(name: str, image: np.ndarray) -> None:
    path = GOLDEN / f"{name}.png"
    if os.environ.get("ANIMKIT_UPDATE_GOLDEN"):
        GOLDEN.mkdir(exist_ok=True)
        Image.fromarray(image).save(path, optimize=True)
    with Image.open(path) as im:
        want = np.asarray(im.convert("RGB"))
    compare(name, image, want)


def test_golden_skeleton_pose(data_dir):
    """Frame 300 of the CMU capture, left bones blue and right bones red, checker floor."""
    motion = ak.io.load_bvh(data_dir / "bvh" / "cmu_05_20_mb.bvh")
    positions = motion.positions()[300:301]
    parents = motion.skeleton.parents
    cam = Camera.fit(positions, SIZE, direction=(0.8, 0.4, 1.0))
    ground = Ground(height=float(motion.positions()[..., 1].min()), tile=5.0)
    style = motion_style(motion.skeleton.joint_names)
    (image,) = render_frames(positions, cam, SIZE, parents=parents, style=style, ground=ground)
    check_golden("skeleton_pose", image)


def test_golden_primitives():
    """Sphere, box, cylinder, cone, capsule, a plane and the lamp on a checker floor."""
    spin = quat_from_axis_angle([0.0, 1.0, 0.0], 0.6)
    scene = [
        sphere(0.5, "#d04040").placed((-1.6, 0.5, 0.3)),
        box((0.8, 0.8, 0.8), "#4070d0").placed((-0.4, 0.4, -0.2), spin),
        cylinder(0.35, 1.0, "#40a050").placed((0.7, 0.5, 0.4)),
        cylinder(0.4, 0.9, "#d0a030", top_radius=0.0).placed((1.7, 0.45, -0.5)),
        capsule(0.22, 0.7, "#9050c0").placed((-0.2, 1.6, -1.2)),
        plane((1.0, 0.7), "#e8e8e8").placed((0.2, 0.002, 1.4)),
        lamp(scale=0.7).placed((2.6, 0.0, -1.8)),
    ]
    cam = Camera((2.5, 2.8, 6.0), (0.3, 0.6, -0.3))
    (image,) = render_frames([scene], cam, SIZE, ground=Ground(tile=0.5))
    check_golden("primitives", image)


def test_golden_onion_skin():
    """An arm swinging over five frames; frame 3 with two red ghosts before, one blue after."""
    angles = np.linspace(-1.2, 1.2, 5)
    frames = []
    for a in angles:
        shoulder = np.array([0.0, 1.6, 0.0])
        elbow = shoulder + 0.6 * np.array([np.sin(a), -np.cos(a), 0.0])
        hand = elbow + 0.5 * np.array([np.sin(1.6 * a), -np.cos(1.6 * a), 0.0])
        frames.append([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], shoulder, elbow, hand])
    positions = np.array(frames)
    parents = np.array([-1, 0, 1, 2, 3])
    cam = Camera((0.4, 1.3, 3.2), (0.0, 1.0, 0.0))
    onion = OnionSkin(before=2, after=1, opacity=0.55)
    images = list(
        render_frames(
            positions,
            cam,
            SIZE,
            parents=parents,
            style=SkeletonStyle(joint_radius=0.05),
            ground=Ground(tile=0.25),
            onion=onion,
        )
    )
    check_golden("onion_skin", images[3])


def test_the_comparison_notices_a_changed_picture():
    cam = Camera((0.0, 1.0, 4.0), (0.0, 0.5, 0.0))

    def ball(color: str, x: float = 0.0) -> np.ndarray:
        (image,) = render_frames([[sphere(0.5, color).placed((x, 0.5, 0.0))]], cam, SIZE)
        return image

    red = ball("#d04040")
    compare("same", ball("#d04040"), red)
    with pytest.raises(AssertionError, match=r"mean absolute difference|differ by more than 24"):
        compare("recoloured", ball("#4040d0"), red)
    with pytest.raises(AssertionError, match=r"mean absolute difference|differ by more than 24"):
        compare("moved", ball("#d04040", 0.15), red)
