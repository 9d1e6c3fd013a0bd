"""The whole scene in glTF: the camera and its animation, parenting as a node hierarchy,
IK target empties, the frame range; read back by animkit and by three.js (in Chromium),
checked by the Khronos validator."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from animkit.io.gltf import load_gltf, save_gltf
from animkit.io.scene import Scene, parse_scene
from animkit.render.camera import Camera
from tests.io.test_gltf import read_json
from tests.web.harness import ThreeSampler, three_sampler, validate

SCENE = """
fps: 12
frame_range: [0, 24]
camera:
  position: [4, 2, 6]
  look_at: [0, 1, 0]
  fov: 40
  channels:
    position: {interpolation: catmull_rom, keys: [{time: 0, value: [4, 2, 6]},
               {time: 1, value: [-3, 3, 5]}, {time: 2, value: [1, 1.5, 7]}]}
    look_at: {interpolation: linear, keys: [{time: 0, value: [0, 1, 0]},
              {time: 2, value: [0.5, 0.2, -0.4]}]}
    fov: {interpolation: linear, keys: [{time: 0, value: 40}, {time: 2, value: 25}]}
objects:
  - name: base
    shape: box
    size: [1, 0.2, 1]
    channels:
      position: {interpolation: hermite, keys: [{time: 0, value: [0, 0, 0]},
                 {time: 2, value: [2, 0.5, -1]}]}
      rotation: {axis: [0, 1, 0], angle: {interpolation: linear,
                 keys: [{time: 0, value: 0}, {time: 2, value: 3.0}]}}
      scale: {interpolation: linear, keys: [{time: 0, value: [1, 1, 1]},
              {time: 2, value: [1.5, 0.5, 2]}]}
  - name: moon
    shape: sphere
    size: 0.2
    channels:
      position: {interpolation: linear, keys: [{time: 0, value: [1, 0.5, 0]},
                 {time: 2, value: [0, 1, 1]}]}
      rotation: {axis: [1, 0, 0], angle: {interpolation: linear,
                 keys: [{time: 0, value: 0}, {time: 2, value: -2.0}]}}
  - {name: pebble, shape: sphere, size: 0.05, transform: {position: [0.3, 0, 0]}}
  - {name: hat, shape: box, size: 0.1, transform: {position: [0, 0.1, 0]}}
skeletons:
  - name: arm
    joints:
      - {name: pivot, type: revolute, axis: [0, 1, 0]}
      - {name: elbow, parent: pivot, type: revolute, axis: [0, 0, 1], offset: [0, 0.5, 0]}
      - {name: hand, parent: elbow, offset: [0, 0.4, 0]}
    transform: {position: [-1, 0, 0]}
    channels:
      pivot.angle: {interpolation: linear, keys: [{time: 0, value: 0}, {time: 2, value: 1.5}]}
      elbow.angle: {interpolation: linear, keys: [{time: 0, value: 0.2}, {time: 2, value: 1.1}]}
render: {size: [320, 180]}
"""
PARENTS = {"moon": "base", "pebble": "moon", "hat": "arm/hand"}


class _Parented:
    """An object of the scene with a ``parent``."""

    def __init__(self, obj: Any, parent: str | None) -> None:
        self._obj = obj
        self.parent = parent

    def __getattr__(self, name: str) -> Any:
        return getattr(self._obj, name)


class ParentedScene:
    """A scene whose objects have parents: ``object_to_world = parent_node_to_world @
    own placement`` (the parent's placement without its shape offset, or a joint's)."""

    def __init__(self, scene: Scene, parents: dict[str, str]) -> None:
        self._scene = scene
        self.parents = parents
        self.objects = {n: _Parented(o, parents.get(n)) for n, o in scene.objects.items()}

    def __getattr__(self, name: str) -> Any:
        return getattr(self._scene, name)

    def joint_to_world(self, name: str, params: Any, t: Any = None) -> np.ndarray:
        out: np.ndarray = self._scene.joint_to_world(name, params, t)
        return out

    def node_to_world(self, name: str, poses: Any) -> np.ndarray:
        world = self.object_to_world(name, poses)
        world[..., :3, 3] -= world[..., :3, :3] @ self.objects[name].offset
        return world

    def object_to_world(self, name: str, poses: Any) -> np.ndarray:
        own = self._scene.object_to_world(name, poses)
        parent = self.parents.get(name)
        if parent is None:
            return own
        if "/" in parent:
            skel, joint = parent.split("/")
            sk = self._scene.skeletons[skel].skeleton
            params = self._scene.skeleton_params(skel, poses)
            frame = self.joint_to_world(skel, params)[..., sk.joint_index(joint), :, :]
        else:
            frame = self.node_to_world(parent, poses)
        out: np.ndarray = frame @ own
        return out


def scene() -> ParentedScene:
    return ParentedScene(parse_scene(SCENE), PARENTS)


def camera_reference(sc: Any, times: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """animkit's camera_to_world (T, 4, 4) at ``times``, lengths times ``scale``."""
    fr = sc.camera_frames(sc.sample(times))
    cam = Camera(fr.position * scale, target=fr.look_at * scale, up=fr.up, fov=fr.fov)
    out: np.ndarray = cam.camera_to_world()
    return out


def node_indices(path: Path, names: tuple[str, ...]) -> list[int]:
    nodes = [n["name"] for n in read_json(path)["nodes"]]
    return [nodes.index(name) for name in names]


@pytest.fixture(scope="module")
def exports(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("graph")
    out = {}
    for suffix in (".glb", ".gltf"):
        out[suffix] = folder / f"graph{suffix}"
        save_gltf(out[suffix], scene())
    return out


def test_the_validator_reports_nothing(exports: dict[str, Path]) -> None:
    for report in validate(list(exports.values())):
        issues = report["issues"]
        assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, issues["messages"]
        assert report["info"]["animationCount"] == 1


def test_the_camera_and_its_animation_read_back(exports: dict[str, Path]) -> None:
    sc = scene()
    times = sc.times
    fov = sc.sample(times)["camera/fov"]
    for path in exports.values():
        back = load_gltf(path)
        (cam,) = back.cameras
        assert cam.projection == "perspective"
        assert cam.aspect == pytest.approx(320 / 180)
        assert cam.yfov == pytest.approx(fov[0])
        assert cam.znear == pytest.approx(1e-3) and cam.zfar is not None and cam.zfar > 100
        assert cam.yfov_times is not None and cam.yfov_values is not None
        np.testing.assert_allclose(cam.yfov_values, fov, atol=1e-12)
        got = back.camera_to_world(times)
        np.testing.assert_allclose(got, camera_reference(sc, times), atol=2e-6)
        assert back.frame_range == (0, 24)


def test_parenting_is_a_node_hierarchy_that_reads_back(exports: dict[str, Path]) -> None:
    sc = scene()
    doc = read_json(exports[".glb"])
    names = [n["name"] for n in doc["nodes"]]
    parent_of = {c: names[i] for i, n in enumerate(doc["nodes"]) for c in n.get("children", [])}
    assert parent_of[names.index("moon")] == "base"
    assert parent_of[names.index("pebble")] == "moon"
    assert parent_of[names.index("hat")] == "hand"
    assert doc["scenes"][0]["extras"]["animkit"]["frame_range"] == [0, 24]
    times = sc.times
    poses = sc.sample(times)
    back = load_gltf(exports[".glb"])
    world = back.node_to_world(times)
    for name in sc.objects:
        shape = back.node_names.index(f"{name}_shape")
        np.testing.assert_allclose(world[:, shape], sc.object_to_world(name, poses), atol=5e-6)


@pytest.fixture(scope="module")
def three() -> Iterator[ThreeSampler]:
    with three_sampler() as sampler:
        yield sampler


def test_three_js_places_the_camera_and_the_parented_objects(three: ThreeSampler) -> None:
    """Camera world position and orientation, and every object's world placement, in
    three.js equal animkit's to 1e-5 at every frame."""
    sc = scene()
    path = three.files / "graph.glb"
    save_gltf(path, sc)
    times = sc.times
    names = ("camera", *(f"{n}_shape" for n in sc.objects))
    result = three.world(path, node_indices(path, names), times.tolist())
    got = result["matrices"]  # (T, N, 4, 4)
    np.testing.assert_allclose(got[:, 0], camera_reference(sc, times), atol=1e-5)
    poses = sc.sample(times)
    for k, name in enumerate(sc.objects, start=1):
        np.testing.assert_allclose(got[:, k], sc.object_to_world(name, poses), atol=1e-5)
    (cam,) = result["cameras"]
    assert cam["type"] == "PerspectiveCamera"
    assert cam["fov"] == pytest.approx(40.0)
    assert cam["aspect"] == pytest.approx(320 / 180)
    assert result["parents"][names.index("moon_shape")] == "moon"


@pytest.mark.parametrize("scale", [0.01, 1.0, 100.0])
def test_scale_multiplies_objects_and_the_camera(three: ThreeSampler, scale: float) -> None:
    sc = scene()
    path = three.files / f"scaled_{scale:g}.glb"
    save_gltf(path, sc, scale=scale)
    times = sc.times[::4]
    names = ("camera", *(f"{n}_shape" for n in sc.objects))
    got = three.world(path, node_indices(path, names), times.tolist())["matrices"]
    tol = 1e-5 * max(scale, 1.0)
    np.testing.assert_allclose(got[:, 0], camera_reference(sc, times, scale), atol=tol)
    poses = sc.sample(times)
    s = np.diag([scale, scale, scale, 1.0])
    for k, name in enumerate(sc.objects, start=1):
        np.testing.assert_allclose(got[:, k], s @ sc.object_to_world(name, poses), atol=tol)
    (cam,) = read_json(path)["cameras"]
    assert cam["perspective"]["znear"] == pytest.approx(1e-3 * scale)


def test_an_ik_target_empty_keeps_its_parent(tmp_path: Path) -> None:
    """A skeleton reaching for a parented object: its target empty is a child of that
    object's node, so it moves with the object's parent."""
    text = """
fps: 12
frame_range: [0, 12]
objects:
  - {name: table, shape: box, size: [1, 0.1, 1],
     channels: {position: {interpolation: linear, keys: [{time: 0, value: [0.3, 0, 0]},
                {time: 1, value: [0.1, 0.2, 0.2]}]}}}
  - {name: ball, shape: sphere, size: 0.03, transform: {position: [0.2, 0.6, 0.1]}}
skeletons:
  - name: arm
    joints:
      - {name: base, type: revolute, axis: [0, 1, 0]}
      - {name: shoulder, parent: base, type: revolute, axis: [0, 0, 1], offset: [0, 0.2, 0]}
      - {name: elbow, parent: shoulder, type: revolute, axis: [0, 0, 1], offset: [0, 0.5, 0]}
      - {name: hand, parent: elbow, offset: [0, 0.4, 0]}
    channels: {shoulder.angle: {value: -0.3}, elbow.angle: {value: -0.6}}
    ik: [{position: {joint: hand, target: objects/ball}}]
"""
    sc = ParentedScene(parse_scene(text), {"ball": "table"})
    path = tmp_path / "ik.gltf"
    save_gltf(path, sc)
    doc = read_json(path)
    names = [n["name"] for n in doc["nodes"]]
    target = names.index("arm_hand_target")
    parent = next(i for i, n in enumerate(doc["nodes"]) if target in n.get("children", []))
    assert names[parent] == "ball"
    ball = next(i for i, n in enumerate(doc["nodes"]) if parent in n.get("children", []))
    assert names[ball] == "table"
    back = load_gltf(path)
    times = sc.times
    world = back.node_to_world(times)[:, back.node_names.index("arm_hand_target")]
    np.testing.assert_allclose(
        world[:, :3, 3], sc.object_to_world("ball", sc.sample(times))[:, :3, 3], atol=5e-6
    )
    (report,) = validate([path])
    assert report["issues"]["numErrors"] == 0 and report["issues"]["numWarnings"] == 0


def test_blender_imports_the_camera_and_the_parented_objects(tmp_path: Path) -> None:
    """Blender's importer (Z-up: x, -z, y) puts the camera, and the objects under animated
    parents (an object, a skeleton joint that becomes a bone), where animkit has them.

    Blender keeps no file frame rate (it places key times at its own 24 fps) and drops
    CUBICSPLINE tangents (AUTO handles instead), so the parent here moves on LINEAR keys
    and the comparison is at the keys: the camera and the parented objects are sampled at
    every frame of the file, the parent has keys at 0, 1 and 2 s. The scene's extras become
    custom properties of Blender's scene; its frame_start/frame_end stay Blender's own."""
    from tests.reference.blender import run_blender

    text = SCENE.replace("interpolation: hermite", "interpolation: linear")
    sc = ParentedScene(parse_scene(text), PARENTS)
    path = tmp_path / "graph.glb"
    save_gltf(path, sc)
    objects = ["camera", "moon", "pebble", "hat", *(f"{n}_shape" for n in sc.objects)]
    file_times = sc.times  # 12 fps
    keys = np.array([0.0, 1.0, 2.0])
    frames = (file_times * 24.0).tolist()
    out = run_blender(
        "blender_gltf_scene.py", {"file": str(path), "objects": objects, "frames": frames}
    )
    assert out["types"]["camera"] == "CAMERA"
    assert out["parents"]["moon"] == "base" and out["parents"]["pebble"] == "moon"
    assert out["parent_bones"]["hat"] == "hand"
    assert out["props"]["animkit"]["frame_range"] == [0, 24]
    assert out["props"]["frame_start"] == 0 and out["props"]["frame_end"] == 24
    angle_y = out["lens"]["camera"][0]
    assert angle_y == pytest.approx(np.radians(40.0), abs=1e-6)
    z_up = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])
    cams = camera_reference(sc, file_times)
    poses = sc.sample(file_times)
    for k, t in enumerate(file_times):
        got = {n: np.array(m) for n, m in out["matrices"][k].items()}
        # a Blender camera looks along its -Z with +Y up, as glTF's: only the world turns
        np.testing.assert_allclose(got["camera"], z_up @ cams[k], atol=1e-5)
        if not np.isclose(keys, t).any():
            continue
        for name in sc.objects:
            expected = z_up @ sc.object_to_world(name, poses)[k] @ z_up.T
            np.testing.assert_allclose(got[f"{name}_shape"], expected, atol=1e-5)


class _Constrained(ParentedScene):
    """A scene whose evaluation moves an object past its channels (as a constraint does):
    ``base`` is lifted by a sine of time."""

    def object_to_world(self, name: str, poses: Any) -> np.ndarray:
        out = np.array(super().object_to_world(name, poses))
        if name == "base":
            out[..., 1, 3] += 0.3 * np.sin(3.0 * poses.times)
        return out


def test_what_the_scene_evaluates_is_exported_not_only_the_channels(tmp_path: Path) -> None:
    """An object whose placement the scene rewrites (constraints, layers) is sampled from
    the scene's evaluation: the file follows it, and its parented children with it."""
    sc = _Constrained(parse_scene(SCENE), {})
    path = tmp_path / "constrained.glb"
    save_gltf(path, sc)
    back = load_gltf(path)
    times = sc.times
    world = back.node_to_world(times)
    poses = sc.sample(times)
    for name in sc.objects:
        shape = back.node_names.index(f"{name}_shape")
        np.testing.assert_allclose(world[:, shape], sc.object_to_world(name, poses), atol=5e-6)


class _SkeletonOnObject(ParentedScene):
    """A scene whose skeleton ``arm`` stands on the animated object ``moon`` (it turns and
    moves; animkit skeletons are rigid, so the parent does not scale)."""

    def __init__(self, scene: Scene, parents: dict[str, str]) -> None:
        super().__init__(scene, parents)
        self.skeletons = {
            n: _Parented(e, "moon" if n == "arm" else None) for n, e in scene.skeletons.items()
        }

    def joint_to_world(self, name: str, params: Any, t: Any = None) -> np.ndarray:
        own = self._scene.joint_to_world(name, params)
        if name != "arm":
            return own
        t = self._times_of(params)
        moon = self.node_to_world("moon", self._scene.sample(t))
        out: np.ndarray = moon[:, None] @ own
        return out

    def _times_of(self, params: Any) -> np.ndarray:
        return self._scene.times[: np.asarray(params).shape[0]]


def test_a_skeleton_placed_by_the_scene_follows_it(tmp_path: Path) -> None:
    """A skeleton the scene places on a moving object: its frame node is a child of that
    object's node, its joints (and the objects parented to them) where the scene has them."""
    sc = _SkeletonOnObject(parse_scene(SCENE), {"hat": "arm/hand"})
    path = tmp_path / "standing.glb"
    save_gltf(path, sc)
    doc = read_json(path)
    names = [n["name"] for n in doc["nodes"]]
    placement = names.index("arm_placement")
    assert placement in doc["nodes"][names.index("moon")]["children"]
    back = load_gltf(path)
    times = sc.times
    world = back.node_to_world(times)
    sk = sc.skeletons["arm"].skeleton
    params = sc.skeleton_params("arm", sc.sample(times))
    expected = sc.joint_to_world("arm", params)
    for joint in sk.names:
        got = world[:, back.node_names.index(joint)]
        np.testing.assert_allclose(got, expected[:, sk.joint_index(joint)], atol=5e-6)
    hat = back.node_names.index("hat_shape")
    hand = expected[:, sk.joint_index("hand")]
    own = parse_scene(SCENE).object_to_world("hat", sc.sample(times))
    np.testing.assert_allclose(world[:, hat], hand @ own, atol=5e-6)
    (report,) = validate([path])
    assert report["issues"]["numErrors"] == 0 and report["issues"]["numWarnings"] == 0


def test_an_orthographic_camera(tmp_path: Path, three: ThreeSampler) -> None:
    text = SCENE.replace("  fov: 40\n", "  fov: 40\n  projection: orthographic\n  height: 3\n")
    text = text.replace(
        "    fov: {interpolation: linear, keys: [{time: 0, value: 40}, {time: 2, value: 25}]}\n", ""
    )
    sc = ParentedScene(parse_scene(text), PARENTS)
    path = three.files / "ortho.glb"
    save_gltf(path, sc)
    (report,) = validate([path])
    assert report["issues"]["numErrors"] == 0 and report["issues"]["numWarnings"] == 0
    (cam,) = load_gltf(path).cameras
    assert cam.projection == "orthographic"
    assert cam.ymag == pytest.approx(1.5) and cam.xmag == pytest.approx(1.5 * 320 / 180)
    times = sc.times
    result = three.world(path, node_indices(path, ("camera",)), times.tolist())
    assert result["cameras"][0]["type"] == "OrthographicCamera"
    np.testing.assert_allclose(result["matrices"][:, 0], camera_reference(sc, times), atol=1e-5)


def test_three_js_places_the_parents_of_a_scene_file(three: ThreeSampler) -> None:
    """``parent:`` written in the scene file (an object, an animated object, a joint of an
    animated skeleton) exports as a node hierarchy that three.js places where the scene's
    own evaluation does, to 1e-5 at every frame."""
    moon = "  - name: moon\n    shape: sphere\n"
    text = SCENE.replace(moon, moon + "    parent: base\n")
    text = text.replace("size: 0.05, transform", "size: 0.05, parent: moon, transform")
    text = text.replace("size: 0.1, transform", "size: 0.1, parent: arm/hand, transform")
    sc = parse_scene(text)
    assert {g.owner: g.parent for g in sc.graph}["objects/hat"] == "skeletons/arm/hand"
    path = three.files / "file_parents.glb"
    save_gltf(path, sc)
    times = sc.times
    names = tuple(f"{n}_shape" for n in sc.objects)
    result = three.world(path, node_indices(path, names), times.tolist())
    poses = sc.sample(times)
    for k, name in enumerate(sc.objects):
        np.testing.assert_allclose(
            result["matrices"][:, k], sc.object_to_world(name, poses), atol=1e-5
        )
    parents = dict(zip(names, result["parents"], strict=True))
    assert parents["moon_shape"].startswith("moon")  # "moon_stretch" under a scaled parent
    nodes = read_json(path)["nodes"]
    by_name = {n["name"]: i for i, n in enumerate(nodes)}
    children = {c: n["name"] for n in nodes for c in n.get("children", [])}
    assert children[by_name["moon"]].startswith("base")
    assert children[by_name["pebble"]].startswith("moon")
    assert children[by_name["hat"]] == "hand"
