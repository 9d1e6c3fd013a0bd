"""A skeleton with ``parent:`` in the scene file exports under its parent's node: its
joints, read back by animkit and by three.js, lie where the scene's own evaluation
(``scene.joint_to_world(name, params, times)``) has them at every frame."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from animkit.io.gltf import load_gltf, save_gltf
from animkit.io.scene import parse_scene
from tests.io.test_gltf import read_json
from tests.web.harness import ThreeSampler, three_sampler, validate

SCENE = """fps: 12
frame_range: [0, 24]
objects:
  - name: cart
    shape: box
    size: [1, 0.2, 0.6]
    channels:
      position: {interpolation: catmull_rom, keys: [{time: 0, value: [0, 0, 0]},
                 {time: 1, value: [2, 0.5, -1]}, {time: 2, value: [1, 0, 1]}]}
      rotation: {axis: [0, 1, 0], angle: {interpolation: linear,
                 keys: [{time: 0, value: 0}, {time: 2, value: 2.5}]}}
  - {name: flag, shape: box, size: 0.1, parent: rider/hand, transform: {position: [0, 0.1, 0]}}
skeletons:
  - name: rider
    parent: cart
    transform: {position: [0, 0.3, 0]}
    joints:
      - {name: hip, type: ball}
      - {name: shoulder, parent: hip, type: revolute, axis: [0, 0, 1], offset: [0, 0.5, 0]}
      - {name: hand, parent: shoulder, offset: [0.4, 0, 0]}
    channels:
      shoulder.angle: {interpolation: linear, keys: [{time: 0, value: 0}, {time: 2, value: 1.5}]}
  - name: pet
    parent: rider/hand
    joints:
      - {name: body, type: revolute, axis: [1, 0, 0]}
      - {name: tail, parent: body, offset: [0, 0, -0.3]}
    channels:
      body.angle: {interpolation: linear, keys: [{time: 0, value: 0}, {time: 2, value: -1}]}
"""


@pytest.fixture(scope="module")
def three() -> Iterator[ThreeSampler]:
    with three_sampler() as sampler:
        yield sampler


def _expected(sc: object, name: str) -> np.ndarray:
    times = sc.times  # type: ignore[attr-defined]
    params = sc.skeleton_params(name, sc.sample(times))  # type: ignore[attr-defined]
    out: np.ndarray = sc.joint_to_world(name, params, times)  # type: ignore[attr-defined]
    return out


def test_a_parented_skeleton_follows_its_parent_in_the_file(three: ThreeSampler) -> None:
    sc = parse_scene(SCENE)
    path = three.files / "rider.glb"
    save_gltf(path, sc)
    (report,) = validate([path])
    assert report["issues"]["numErrors"] == 0 and report["issues"]["numWarnings"] == 0
    nodes = read_json(path)["nodes"]
    names = [n["name"] for n in nodes]
    above = {c: n["name"] for n in nodes for c in n.get("children", [])}
    assert above[names.index("rider_placement")].startswith("cart")
    assert above[names.index("pet_placement")] == "hand"
    back = load_gltf(path)
    times = sc.times
    world = back.node_to_world(times)
    joints = [(sk, j) for sk in ("rider", "pet") for j in sc.skeletons[sk].skeleton.names]
    idx = [names.index(j) for _, j in joints]
    result = three.world(path, idx, times.tolist())
    moved = 0.0
    for k, (sk, joint) in enumerate(joints):
        want = _expected(sc, sk)[:, sc.skeletons[sk].skeleton.joint_index(joint)]
        np.testing.assert_allclose(world[:, idx[k]], want, atol=5e-6)
        np.testing.assert_allclose(result["matrices"][:, k], want, atol=1e-5)
        static = (
            sc.skeletons[sk].to_world
            @ sc.skeletons[sk].skeleton.fk(sc.skeleton_params(sk, sc.sample(times)))[
                :, sc.skeletons[sk].skeleton.joint_index(joint)
            ]
        )
        moved = max(moved, float(np.abs(want - static).max()))
    assert moved > 0.5  # the parents carry the skeletons far from their own placement
    flag = names.index("flag_shape")
    np.testing.assert_allclose(
        world[:, flag], sc.object_to_world("flag", sc.sample(times)), atol=5e-6
    )
