"""Camera math: look-at orientation and projection, against closed forms and Blender."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from animkit.errors import InputError
from animkit.render import Camera
from tests.reference.blender import run_blender

SIZE = (640, 480)
coords = st.floats(-50.0, 50.0, allow_nan=False)
vec3 = st.tuples(coords, coords, coords)


def _camera(position, target, fov=0.7, projection="perspective", up=(0.0, 1.0, 0.0)):
    p, t = np.array(position), np.array(target)
    forward = t - p
    n = np.linalg.norm(forward)
    if n < 1e-3:
        return None
    side = np.linalg.norm(np.cross(forward / n, up))
    if side < 1e-3:
        return None
    return Camera(p, t, up, fov, projection)


@given(vec3, vec3, st.floats(0.1, 2.5), st.sampled_from(["perspective", "orthographic"]))
def test_points_on_the_optical_axis_land_on_the_image_centre(position, target, fov, projection):
    cam = _camera(position, target, fov, projection)
    if cam is None:
        return
    axis = np.array(target) - np.array(position)
    points = np.array(position) + np.outer([0.25, 1.0, 3.0], axis)
    uv, depth = cam.project(points, SIZE)
    np.testing.assert_allclose(uv, [[320.0, 240.0]] * 3, atol=1e-6 * max(1, np.abs(uv).max()))
    np.testing.assert_allclose(depth, np.array([0.25, 1.0, 3.0]) * np.linalg.norm(axis), rtol=1e-9)


@given(vec3, vec3)
def test_look_at_basis_is_a_right_handed_rotation_facing_the_target(position, target):
    cam = _camera(position, target)
    if cam is None:
        return
    right, up, forward = cam.basis()
    r = np.stack([right, up, -forward], axis=1)  # camera axes as columns
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    expected_forward = np.array(target) - np.array(position)
    np.testing.assert_allclose(forward, expected_forward / np.linalg.norm(expected_forward))
    assert abs(right[1]) < 1e-12  # right is horizontal (perpendicular to world up)
    assert up[1] > 0.0  # world up points up in the image
    c2w = cam.camera_to_world()
    np.testing.assert_allclose(c2w @ cam.world_to_camera(), np.eye(4), atol=1e-9)
    np.testing.assert_allclose(c2w[:3, 3], position)


def test_the_standard_camera_is_the_identity_and_projects_by_the_pinhole_formula():
    # Camera at +5 z looking at the origin: camera axes are the world axes.
    fov = math.radians(60.0)
    cam = Camera((0, 0, 5), (0, 0, 0), fov=fov)
    np.testing.assert_allclose(cam.camera_to_world()[:3, :3], np.eye(3), atol=1e-15)
    f = 240.0 / math.tan(fov / 2)
    assert cam.focal_pixels(SIZE) == pytest.approx(f)
    uv, depth = cam.project([[1.0, 0.0, 0.0], [0.0, 1.0, 2.0], [-2.0, -1.0, -5.0]], SIZE)
    np.testing.assert_allclose(depth, [5.0, 3.0, 10.0])
    np.testing.assert_allclose(
        uv, [[320 + f / 5, 240], [320, 240 - f / 3], [320 - 2 * f / 10, 240 + f / 10]]
    )
    # The top edge of the field of view is the top edge of the image.
    top = [0.0, 5.0 * math.tan(fov / 2), 0.0]
    np.testing.assert_allclose(cam.project(top, SIZE)[0], [320.0, 0.0], atol=1e-9)


def test_orthographic_scale_ignores_depth_and_matches_perspective_at_the_target():
    fov = math.radians(40.0)
    persp = Camera((0, 0, 10), (0, 0, 0), fov=fov)
    ortho = Camera((0, 0, 10), (0, 0, 0), fov=fov, projection="orthographic")
    assert float(ortho.view_height()) == pytest.approx(2 * 10 * math.tan(fov / 2))
    near_far = np.array([[1.0, 0.5, 0.0], [1.0, 0.5, 5.0], [1.0, 0.5, -20.0]])
    uv_o, _ = ortho.project(near_far, SIZE)
    k = 480.0 / (2 * 10 * math.tan(fov / 2))
    np.testing.assert_allclose(uv_o, [[320 + k, 240 - 0.5 * k]] * 3)
    # On the target's plane both cameras agree; nearer points grow only in perspective.
    uv_p, _ = persp.project(near_far, SIZE)
    np.testing.assert_allclose(uv_p[0], uv_o[0])
    assert uv_p[1, 0] > uv_o[1, 0] > uv_p[2, 0]
    explicit = Camera((0, 0, 10), (0, 0, 0), projection="orthographic", height=4.0)
    np.testing.assert_allclose(explicit.project([0.0, 2.0, 3.0], SIZE)[0], [320.0, 0.0])


def test_an_animated_camera_gives_each_frame_its_own_camera():
    positions = np.array([[0.0, 1.0, 5.0], [5.0, 1.0, 0.0], [0.0, 1.0, -5.0]])
    cam = Camera(positions, (0.0, 1.0, 0.0), fov=[0.5, 0.6, 0.7])
    assert cam.animated and cam.num_frames == 3
    for i in range(3):
        one = cam.at(i)
        assert not one.animated
        np.testing.assert_allclose(one.position, positions[i])
        assert float(one.fov) == pytest.approx([0.5, 0.6, 0.7][i])
    with pytest.raises(InputError, match="frame 3 requested"):
        cam.at(3)
    still = Camera((0, 0, 5))
    assert still.at(17) is still


def test_fit_keeps_every_point_inside_the_image(rng):
    points = rng.normal(size=(200, 3)) * [3.0, 1.0, 0.5] + [10.0, 2.0, -4.0]
    for projection in ("perspective", "orthographic"):
        cam = Camera.fit(points, SIZE, projection=projection, margin=1.05)
        uv, depth = cam.project(points, SIZE)
        assert (depth > 0).all()
        assert (uv >= 0).all() and (uv[:, 0] <= 640).all() and (uv[:, 1] <= 480).all()
        # ... and tightly: some point reaches the shrunk frame's edge.
        edge = np.maximum(np.abs(uv[:, 0] - 320) / 320, np.abs(uv[:, 1] - 240) / 240)
        assert edge.max() == pytest.approx(1 / 1.05, rel=1e-6)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"position": (0, 0, 0), "target": (0, 0, 0)}, "coincide"),
        ({"position": (0, 5, 0), "target": (0, 0, 0)}, "camera.up"),
        ({"position": (0, 0, 5), "fov": 0.0}, "camera.fov"),
        ({"position": (0, 0, 5), "fov": math.pi}, "camera.fov"),
        ({"position": (0, 0, 5), "projection": "fisheye"}, "camera.projection"),
        ({"position": (0, 0)}, "camera.position: expected shape"),
        ({"position": (0, 0, math.nan)}, "finite"),
        ({"position": np.zeros((3, 3)) + np.array([0, 0, 5]), "fov": [0.5, 0.6]}, "frame count"),
        ({"position": (0, 0, 5), "projection": "orthographic", "height": -1.0}, "camera.height"),
        ({"position": (0, 0, 5), "near": 0.0}, "camera.near"),
    ],
)
def test_bad_cameras_are_refused(kwargs, message):
    with pytest.raises(InputError, match=message):
        Camera(**kwargs)


@pytest.mark.parametrize("size", [(0, 480), (640,), (640.5, 480), ("640", 480), 640, (True, 2)])
def test_bad_sizes_are_refused(size):
    with pytest.raises(InputError, match="size: expected"):
        Camera((0, 0, 5)).project([0, 0, 0], size)


def test_projection_matches_blender(rng):
    """Blender's camera, placed by its own look-at, projects the same points to the same
    pixels (world up is Blender's +Z here)."""
    size = (320, 200)
    specs = []
    cams = []
    for i in range(6):
        position = rng.uniform(-8, 8, 3) + np.array([0, 0, 3])
        target = rng.uniform(-2, 2, 3)
        fov = float(rng.uniform(0.3, 1.6))
        projection = "orthographic" if i % 2 else "perspective"
        height = float(rng.uniform(1.0, 6.0))
        cam = Camera(position, target, (0, 0, 1), fov, projection, height if i % 2 else None)
        points = target + rng.uniform(-2, 2, (12, 3))
        cams.append((cam, points))
        specs.append(
            {
                "position": position.tolist(),
                "target": target.tolist(),
                "fov": fov,
                "projection": projection,
                "height": height,
                "points": points.tolist(),
            }
        )
    answer = run_blender("blender_camera.py", {"size": list(size), "cameras": specs})
    for (cam, points), got in zip(cams, answer["cameras"], strict=True):
        uv, depth = cam.project(points, size)
        np.testing.assert_allclose(uv, got["uv"], atol=2e-3)
        np.testing.assert_allclose(depth, got["depth"], rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(cam.camera_to_world(), got["camera_to_world"], atol=1e-5)
