"""animkit's glTF in a real client: three.js (GLTFLoader, AnimationMixer) in headless Chromium.

One Chromium and one localhost server serve the whole module. three.js samples node world
positions at times between and at keys; animkit's own evaluation of the source animation
(the curves, forward kinematics) must agree to 1e-5.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from animkit.io.bvh import load_bvh
from animkit.io.gltf import save_gltf
from tests.io.test_gltf import ROOT, channel_kinds, read_json, rig, rig_positions
from tests.web.harness import ThreeSampler, three_sampler


@pytest.fixture(scope="module")
def three() -> Iterator[ThreeSampler]:
    with three_sampler() as sampler:
        yield sampler


def _node_indices(path: Path, names: tuple[str, ...]) -> list[int]:
    nodes = [n["name"] for n in read_json(path)["nodes"]]
    return [nodes.index(name) for name in names]


def test_step_linear_and_cubicspline_channels_match_three_js(three: ThreeSampler) -> None:
    anim, _ = rig()
    path = three.files / "rig.glb"
    save_gltf(path, anim, fps=24)
    kinds = {interp for interp, _ in channel_kinds(read_json(path)).values()}
    assert kinds == {"STEP", "LINEAR", "CUBICSPLINE"}
    rng = np.random.default_rng(11)
    # between keys, at exactly representable keys, before the first and after the last
    times = np.concatenate([rng.uniform(0.0, 2.0, 60), [0.0, 0.5, 1.0, 1.25, 2.0, 2.75]])
    names = anim.skeleton.names
    result = three.sample(path, _node_indices(path, names), times.tolist())
    got = np.array(result["positions"])  # (T, J, 3)
    expected = rig_positions(anim, times)
    assert np.abs(got - expected).max() < 1e-5
    assert result["duration"] == pytest.approx(2.0)
    assert result["skinnedMeshes"] == 1
    interps = {name.split(".")[0]: interp for name, interp, _ in result["tracks"]}
    # three.js's interpolation modes: 2300 discrete, 2301 linear, custom cubic for CUBICSPLINE
    assert interps["wrist"] == 2300 and interps["slider"] == 2301


def test_bvh_motion_matches_three_js(three: ThreeSampler, data_dir: Path) -> None:
    motion = load_bvh(data_dir / "bvh" / "cmu_05_20_mb.bvh")
    path = three.files / "walk.glb"
    save_gltf(path, motion)
    frames = np.array([0, 1, 250, 733, motion.num_frames - 1])
    times = motion.times[frames]
    result = three.sample(path, _node_indices(path, motion.skeleton.names), times.tolist())
    got = np.array(result["positions"])
    expected = motion.positions()[frames]
    extent = float(np.ptp(expected.reshape(-1, 3), axis=0).max())  # about 60 file units
    assert np.abs(got - expected).max() < 1e-5 * max(extent, 1.0)
    # halfway between frames three.js slerps the local rotations: within a frame's motion
    mid = times[:-1] + 0.5 * motion.frame_time
    half = np.array(
        three.sample(path, _node_indices(path, motion.skeleton.names), mid.tolist())["positions"]
    )
    step = np.abs(motion.positions()[frames[:-1] + 1] - expected[:-1]).max()
    assert np.abs(half - 0.5 * (expected[:-1] + motion.positions()[frames[:-1] + 1])).max() <= step


def test_scene_objects_match_three_js(three: ThreeSampler) -> None:
    from animkit.io.scene import load_scene

    scene = load_scene(ROOT / "examples" / "scenes" / "bounce.yaml")
    path = three.files / "bounce.glb"
    save_gltf(path, scene)
    names = tuple(f"{name}_shape" for name in scene.objects)
    times = scene.times[::7]
    got = np.array(three.sample(path, _node_indices(path, names), times.tolist())["positions"])
    poses = scene.sample(times)
    expected = np.stack(
        [scene.object_to_world(name, poses)[:, :3, 3] for name in scene.objects], axis=1
    )
    assert np.abs(got - expected).max() < 1e-5


def test_a_panda_stands_up_in_three_js(three: ThreeSampler, tmp_path: Path) -> None:
    """The Z-up robot, from a scene and from its URDF alone, stands in the Y-up glTF: its
    hand is more than half a metre above three.js's ground, where animkit's scene has it."""
    from animkit.io.scene import parse_scene
    from animkit.io.urdf import load_urdf
    from animkit.skeleton import Motion
    from tests.io.test_gltf import robots_dir

    urdf = robots_dir() / "panda_description/urdf/panda.urdf"
    scene = parse_scene(
        f"fps: 10\nframe_range: [0, 10]\nskeletons: [{{name: robot, urdf: {urdf}, "
        "transform: {position: [0.5, 0, 0]}, channels: {panda_joint2: {interpolation: "
        "linear, keys: [{time: 0, value: 0}, {time: 1, value: 0.6}]}}}]\n"
    )
    path = three.files / "panda_scene.glb"
    save_gltf(path, scene)
    times = scene.times[::5]
    (hand,) = _node_indices(path, ("panda_hand",))
    got = np.array(three.sample(path, [hand], times.tolist())["positions"])[:, 0]
    sk = scene.skeletons["robot"].skeleton
    params = scene.skeleton_params("robot", scene.sample(times))
    expected = scene.joint_to_world("robot", params)[:, sk.joint_index("panda_hand"), :3, 3]
    assert np.abs(got - expected).max() < 1e-5
    assert (got[:, 1] > 0.5).all()
    sk = load_urdf(urdf)
    path = three.files / "panda_rest.glb"
    save_gltf(path, Motion(sk, np.stack([sk.rest, sk.rest]), 0.5))
    (hand,) = _node_indices(path, ("panda_hand",))
    rest = np.array(three.sample(path, [hand], [0.0, 0.5])["positions"])[:, 0]
    assert (rest[:, 1] > 0.5).all()
