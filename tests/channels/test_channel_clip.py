"""Clips: sampling vs the channels they bind, paths, components, skeleton parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

import animkit as ak
import animkit.io.scenefile.paths
from animkit.channels import ChannelError, Clip, bouncing_ball, expression, frame_times, parse_path
from animkit.errors import UnknownNameError


def ball_clip():
    position = ak.curves.hermite(
        [0.0, 0.5, 1.0],
        [[0, 1, 0], [1, 0, 0], [2, 1, 0]],
        in_tangents=[[1, 0, 0], [1, -4, 0], [1, 0, 0]],
        out_tangents=[[1, 0, 0], [1, 4, 0], [1, 0, 0]],
    )
    quats = Rotation.from_rotvec([[0, 0, 0], [0, 0, 1.2], [0.5, 0.3, 2.0]]).as_quat(
        scalar_first=True
    )
    rotation = ak.curves.slerp([0.0, 0.5, 1.0], quats)
    visibility = ak.curves.step([0.0, 0.75], [1.0, 0.0])
    color = ak.curves.linear([0.0, 1.0], [[1, 0, 0], [0, 0, 1]])
    height = expression(
        "abs(sin(omega*t + theta0)) * exp(-k*t)", {"omega": 6.0, "theta0": 0.3, "k": 0.8}
    )
    bindings = {
        "objects/ball/position": position,
        "objects/ball/position.y": height,
        "objects/ball/rotation": rotation,
        "objects/ball/scale": [0.5, 0.5, 0.5],  # a constant
        "objects/ball/visibility": visibility,
        "objects/ball/color": color,
    }
    return Clip(bindings), position, height, rotation, visibility, color, quats


def test_clip_samples_every_frame_from_its_channels():
    clip, position, height, _rotation, _visibility, color, quats = ball_clip()
    poses = clip.sample_frames(0, 24, fps=24)
    t = np.arange(25) / 24
    np.testing.assert_array_equal(poses.times, t)
    assert set(poses) == {
        "objects/ball/position",
        "objects/ball/rotation",
        "objects/ball/scale",
        "objects/ball/visibility",
        "objects/ball/color",
    }
    pos = poses["objects/ball/position"]
    assert pos.shape == (25, 3)
    # x and z from the Hermite curve, y from the expression that overrides it
    np.testing.assert_array_equal(pos[:, [0, 2]], position(t)[:, [0, 2]])
    np.testing.assert_array_equal(pos[:, 1], height.sample(t))
    np.testing.assert_array_equal(poses["objects/ball/position.y"], height.sample(t))
    # orientation vs SciPy's Slerp through the same keys
    ref = Slerp([0.0, 0.5, 1.0], Rotation.from_quat(quats, scalar_first=True))(t)
    ours = Rotation.from_quat(poses["objects/ball/rotation"], scalar_first=True)
    np.testing.assert_allclose((ours * ref.inv()).magnitude(), 0.0, atol=1e-12)
    np.testing.assert_allclose(
        np.linalg.norm(poses["objects/ball/rotation"], axis=-1), 1.0, rtol=1e-15
    )
    np.testing.assert_array_equal(poses["objects/ball/visibility"], np.where(t < 0.75, 1.0, 0.0))
    np.testing.assert_array_equal(poses["objects/ball/color"], color(t))
    np.testing.assert_array_equal(poses["objects/ball/scale"], np.full((25, 3), 0.5))
    assert poses.bound["objects/ball/position"].all()


@pytest.mark.parametrize("shape", [(), (5,), (2, 3)])
def test_clip_samples_times_of_any_shape(shape):
    clip = ball_clip()[0]
    t = np.linspace(0, 1, int(np.prod(shape))).reshape(shape)
    poses = clip.sample(t)
    assert poses["objects/ball/position"].shape == (*shape, 3)
    assert poses["objects/ball/rotation"].shape == (*shape, 4)
    assert poses["objects/ball/visibility"].shape == shape
    flat = clip.sample(t.reshape(-1))
    for path in poses:
        np.testing.assert_array_equal(poses[path].reshape(flat[path].shape), flat[path])


def test_components_alone_fill_the_rest_with_defaults():
    clip = Clip(
        {
            "objects/box/position.z": expression("2*t"),
            "objects/box/scale.x": expression("1 + t"),
            "objects/box/color.g": 0.25,
        }
    )
    t = np.array([0.0, 0.5])
    poses = clip.sample(t)
    np.testing.assert_array_equal(poses["objects/box/position"], [[0, 0, 0], [0, 0, 1]])
    np.testing.assert_array_equal(poses["objects/box/scale"], [[1, 1, 1], [1.5, 1, 1]])
    np.testing.assert_array_equal(poses["objects/box/color"], [[1, 0.25, 1], [1, 0.25, 1]])
    np.testing.assert_array_equal(poses.bound["objects/box/position"], [False, False, True])


def test_skeleton_parameters_and_ik_targets():
    knee = ak.curves.cubic_spline([0.0, 0.5, 1.0], [0.0, 1.1, 0.2])
    hip = expression("0.3*sin(tau*t)")
    target = ak.curves.linear([0.0, 1.0], [[0.3, 1.0, 0.2], [0.5, 1.2, 0.0]])
    clip = Clip(
        {
            "skeletons/walker/LeftKnee.x": knee,
            "skeletons/walker/LeftHip.z": hip,
            "skeletons/walker/ik/LeftHand/position": target,
            "skeletons/walker/ik/LeftHand/position.y": 1.5,
            "camera/fov": math.radians(35.0),
        }
    )
    t = frame_times(0, 10, 10)
    poses = clip.sample(t)
    names = ["Hips.tx", "LeftHip.z", "LeftKnee.x", "RightKnee.x"]
    rest = np.array([0.0, 0.05, 0.1, -0.2])
    p = poses.skeleton_params("walker", names, rest)
    assert p.shape == (11, 4)
    np.testing.assert_array_equal(p[:, 0], 0.0)
    np.testing.assert_array_equal(p[:, 1], hip.sample(t))
    np.testing.assert_array_equal(p[:, 2], knee(t))
    np.testing.assert_array_equal(p[:, 3], -0.2)
    goal = poses["skeletons/walker/ik/LeftHand/position"]
    np.testing.assert_array_equal(goal[:, [0, 2]], target(t)[:, [0, 2]])
    np.testing.assert_array_equal(goal[:, 1], 1.5)
    np.testing.assert_allclose(poses["camera/fov"], math.radians(35.0))
    with pytest.raises(
        UnknownNameError,
        match=r"skeletons/walker/LeftKnee\.x: skeletons/walker has no parameter "
        r"'LeftKnee\.x'; known: Hips\.tx, LeftHip\.z",
    ):
        poses.skeleton_params("walker", ["Hips.tx", "LeftHip.z"])


def test_skeleton_params_drive_fk_like_a_motion(data_dir):
    """The clip's (F, P) parameters are exactly the channels: they feed FK unchanged."""
    motion = ak.io.load_bvh(
        data_dir / "bvh" / sorted(p.name for p in (data_dir / "bvh").glob("*.bvh"))[0]
    )
    sk = motion.skeleton
    frames = motion.params[:40]
    times = np.arange(40) * motion.frame_time
    bindings = {
        f"skeletons/walker/{name}": ak.curves.linear(times, frames[:, i])
        for i, name in enumerate(sk.param_names)
    }
    poses = Clip(bindings).sample(times)
    p = poses.skeleton_params("walker", sk.param_names, sk.rest)
    np.testing.assert_allclose(p, frames, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sk.fk(p), sk.fk(frames), atol=1e-9)


def test_sample_frames_uses_the_frame_range():
    clip = Clip({"objects/a/position.x": expression("t")})
    poses = clip.sample_frames(12, 36, 24)
    np.testing.assert_allclose(poses["objects/a/position.x"], np.arange(12, 37) / 24, rtol=1e-15)
    with pytest.raises(ChannelError, match="frame range: expected last >= first"):
        clip.sample_frames(5, 4, 24)
    with pytest.raises(ChannelError, match="fps: expected a positive number"):
        clip.sample_frames(0, 4, 0)


# --------------------------------------------------------------------- paths
@pytest.mark.parametrize(
    ("path", "prop", "kind", "shape", "component"),
    [
        ("objects/ball/position", "objects/ball/position", "vector", (3,), None),
        ("objects/ball/position.y", "objects/ball/position", "vector", (3,), 1),
        ("objects/ball/rotation", "objects/ball/rotation", "rotation", (4,), None),
        ("objects/ball/scale.z", "objects/ball/scale", "scale", (3,), 2),
        ("objects/ball/color.b", "objects/ball/color", "vector", (3,), 2),
        ("objects/ball/visibility", "objects/ball/visibility", "visibility", (), None),
        ("objects/ball/stretch", "objects/ball/stretch", "matrix", (3, 3), None),
        ("camera/look_at.x", "camera/look_at", "vector", (3,), 0),
        ("skeletons/walker/LeftKnee.x", "skeletons/walker/LeftKnee.x", "vector", (), None),
        (
            "skeletons/arm/ik/hand/orientation",
            "skeletons/arm/ik/hand/orientation",
            "rotation",
            (4,),
            None,
        ),
    ],
)
def test_paths(path, prop, kind, shape, component):
    target = parse_path(path)
    assert (target.property_path, target.kind, target.shape, target.component) == (
        prop,
        kind,
        shape,
        component,
    )
    assert target.default.shape == shape


@pytest.mark.parametrize(
    ("path", "error", "message"),
    [
        (
            "object/ball/position",
            UnknownNameError,
            "unknown target 'object'; known: objects, camera, skeletons",
        ),
        (
            "objects/ball/positoin",
            UnknownNameError,
            "unknown property 'positoin'; known: position, rotation, scale",
        ),
        (
            "objects/ball/position.w",
            UnknownNameError,
            "unknown component 'w' of position; known: x, y, z",
        ),
        (
            "objects/ball/color.x",
            UnknownNameError,
            "unknown component 'x' of color; known: r, g, b",
        ),
        ("objects/ball/rotation.x", ChannelError, "rotation is bound whole"),
        ("objects/ball", ChannelError, "expected objects/<name>/<property>"),
        ("objects//position", ChannelError, "empty path segment"),
        ("skeletons/walker", ChannelError, "expected skeletons/<name>/<parameter>"),
        (
            "skeletons/walker/ik/hand/aim",
            UnknownNameError,
            "unknown property 'aim'; known: position, orientation",
        ),
        ("", ChannelError, "expected a non-empty string"),
    ],
)
def test_bad_paths_are_refused_by_name(path, error, message):
    with pytest.raises(error, match=message) as info:
        Clip({path: 1.0})
    if path:
        assert str(info.value).startswith(path)


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        (
            "objects/ball/position",
            1.0,
            r"objects/ball/position: expected a channel of shape \(3,\) \(vector\), "
            r"found shape \(\)",
        ),
        (
            "objects/ball/position.x",
            [1, 2, 3],
            r"objects/ball/position\.x: expected a channel of a scalar",
        ),
        ("objects/ball/rotation", [1, 0, 0], r"shape \(4,\) \(rotation\), found shape \(3,\)"),
        (
            "objects/ball/visibility",
            "yes",
            "objects/ball/visibility: expected a channel, a curve or a number",
        ),
        (
            "objects/ball/color",
            [1, float("inf"), 0],
            r"objects/ball/color\[1\]: expected a finite number",
        ),
    ],
)
def test_channels_of_the_wrong_shape_are_refused_naming_the_path(path, value, message):
    with pytest.raises(ChannelError, match=message):
        Clip({path: value})


def test_clip_lookup_and_squash_stretch_binding():
    y = bouncing_ball(6.0, 0.3, 0.8)
    stretch = ak.channels.squash_stretch(y, strength=0.6, reference_speed=3.0)
    clip = Clip({"objects/ball/position.y": y, "objects/ball/stretch": stretch})
    assert clip["objects/ball/stretch"] is stretch
    assert clip.paths == ("objects/ball/position.y", "objects/ball/stretch")
    poses = clip.sample_frames(0, 48, 24)
    np.testing.assert_allclose(np.linalg.det(poses["objects/ball/stretch"]), 1.0, atol=1e-12)
    with pytest.raises(
        UnknownNameError, match=r"objects/ball/scale: not bound; bound: objects/ball/position\.y"
    ):
        clip["objects/ball/scale"]
    with pytest.raises(UnknownNameError, match="objects/ball/scale: not in these poses"):
        poses["objects/ball/scale"]
