"""glTF 2.0 export and import: the Khronos validator, round trips, exact samplers, errors."""

from __future__ import annotations

import base64
import importlib.metadata
import json
import struct
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import animkit as ak
from animkit.errors import FileFormatError, InputError, UnknownNameError
from animkit.io import _gltf_mesh
from animkit.io.bvh import load_bvh, save_bvh
from animkit.io.conversion import convert
from animkit.io.gltf import SkeletonAnimation, load_gltf, save_gltf
from animkit.io.urdf import load_urdf
from animkit.rotations import matrix_from_quat, quat_from_axis_angle
from animkit.skeleton import Ball, Fixed, Free, Motion, Prismatic, Revolute, SkeletonBuilder
from tests.web.harness import validate

ROOT = Path(__file__).resolve().parents[2]
C = ak.curves


def read_json(path: Path) -> dict[str, Any]:
    raw = path.read_bytes()
    if raw[:4] == b"glTF":
        (length,) = struct.unpack_from("<I", raw, 12)
        data: dict[str, Any] = json.loads(raw[20 : 20 + length])
        return data
    out: dict[str, Any] = json.loads(raw)
    return out


def channel_kinds(doc: dict[str, Any]) -> dict[tuple[str, str], tuple[str, int]]:
    """(node name, path) -> (interpolation, number of keys)."""
    anim = doc["animations"][0]
    out = {}
    for c in anim["channels"]:
        s = anim["samplers"][c["sampler"]]
        name = doc["nodes"][c["target"]["node"]]["name"]
        out[name, c["target"]["path"]] = (s["interpolation"], doc["accessors"][s["input"]]["count"])
    return out


def rig() -> tuple[SkeletonAnimation, dict[str, Any]]:
    """A figure whose properties are moved by step, linear and Hermite-family curves."""
    rot = np.eye(4)
    rot[:3, :3] = matrix_from_quat(quat_from_axis_angle([0.3, 1.0, 0.2], 0.7))
    rot[:3, 3] = [0.0, 0.5, 0.1]
    sk = (
        SkeletonBuilder()
        .add("base", Free("ZYX"), offset=(0.1, 0.2, 0.3))
        .add("slider", Prismatic((1, 2, 0.5)), parent="base", offset=rot)
        .add("arm", Revolute((1, 1, 0)), parent="slider", offset=(0, 0.4, 0))
        .add("wrist", Ball("ZXY"), parent="arm", offset=(0.3, 0, 0))
        .add("hand", Fixed(), parent="wrist", offset=(0, 0.2, 0.1))
        .build()
    )
    channels = {
        "base.tx": C.hermite(
            [0, 0.5, 1.25, 2],
            [0, 1, 0.5, 0.2],
            in_tangents=[0, 2, -1, 0.5],
            out_tangents=[1, -3, 0.25, 0],
        ),
        "base.ty": C.cubic_spline([0.25, 1, 1.75], [0, 0.3, -0.2]),
        "base.tz": C.catmull_rom([0, 0.75, 1.5, 2], [0, 0.2, 0.1, 0.4]),
        "slider.offset": C.linear([0, 0.5, 1.5, 2], [0, 0.3, -0.2, 0.1]),
        "arm.angle": C.linear([0, 1, 2], [0, 3.5, -1.0]),  # steps of 3.5 rad: keys added
        "wrist.z": C.step([0, 0.5, 1.5], [0, 0.8, -0.4]),
        "wrist.x": C.step([0.25, 1.0], [0.3, -0.6]),
    }
    return SkeletonAnimation(sk, channels, "rig"), channels


def rig_positions(anim: SkeletonAnimation, t: np.ndarray) -> np.ndarray:
    sk = anim.skeleton
    p = np.tile(sk.rest, (t.shape[0], 1))
    for name, curve in anim.channels.items():
        p[:, sk.param_index(name)] = curve(t)
    return sk.fk(p)[..., :3, 3]


def robots_dir() -> Path:
    dist = importlib.metadata.distribution("example-robot-data")
    return Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))


def panda_animation() -> SkeletonAnimation:
    sk = load_urdf(robots_dir() / "panda_description/urdf/panda.urdf")
    channels = {
        "panda_joint1": C.linear([0, 1, 2], [0, 1.2, -0.4]),
        "panda_joint2": C.hermite([0, 1, 2], [0, 0.5, 0.1], [0, 0.2, 0]),  # sampled
        "panda_joint4": C.step([0, 0.5, 1.5], [-1.0, -1.5, -2.0]),
        "panda_joint6": ak.channels.expression("1 + 0.3*sin(3*t)"),  # sampled
        "panda_finger_joint1": C.linear([0, 2], [0.0, 0.04]),  # mimicked by the right finger
    }
    return SkeletonAnimation(sk, channels, "panda")


# ---------------------------------------------------------------------------- validator
@pytest.fixture(scope="module")
def exports(tmp_path_factory: pytest.TempPathFactory, data_dir: Path) -> dict[str, Path]:
    from animkit.io.scene import load_scene

    out = tmp_path_factory.mktemp("gltf")
    motion = load_bvh(data_dir / "bvh" / "cmu_05_20_mb.bvh")
    files = {}
    for suffix in ("glb", "gltf"):
        files[f"bvh.{suffix}"] = out / f"bvh.{suffix}"
        save_gltf(files[f"bvh.{suffix}"], motion)
        files[f"urdf.{suffix}"] = out / f"urdf.{suffix}"
        save_gltf(files[f"urdf.{suffix}"], panda_animation(), fps=30)
        files[f"rig.{suffix}"] = out / f"rig.{suffix}"
        save_gltf(files[f"rig.{suffix}"], rig()[0], fps=24)
        for scene in ("bounce.yaml", "clock.yaml", "reach.json", "mocap.yaml"):
            stem = scene.split(".")[0]
            files[f"{stem}.{suffix}"] = out / f"{stem}.{suffix}"
            convert(ROOT / "examples" / "scenes" / scene, files[f"{stem}.{suffix}"])
        kinds = load_scene(ROOT / "tests" / "io" / "scenes" / "kinds.yaml")
        files[f"kinds.{suffix}"] = out / f"kinds.{suffix}"
        save_gltf(files[f"kinds.{suffix}"], kinds, time_range=(0.0, 75 / kinds.fps))
    return files


def test_khronos_validator_reports_nothing_on_every_kind_of_export(
    exports: dict[str, Path],
) -> None:
    names = sorted(exports)
    reports = validate([exports[n] for n in names])
    for name, report in zip(names, reports, strict=True):
        issues = report["issues"]
        counts = {k: issues[k] for k in ("numErrors", "numWarnings", "numInfos", "numHints")}
        assert counts == {"numErrors": 0, "numWarnings": 0, "numInfos": 0, "numHints": 0}, (
            name,
            issues["messages"][:5],
        )
        assert report["info"]["animationCount"] == 1, name
        assert report["info"]["hasSkins"] or name.startswith(("bounce", "clock", "kinds")), name


def test_validator_catches_a_broken_file(tmp_path: Path, exports: dict[str, Path]) -> None:
    """The validator run is real: a file with a corrupted accessor index fails it."""
    doc = read_json(exports["rig.gltf"])
    doc["animations"][0]["samplers"][0]["output"] = len(doc["accessors"]) + 5
    bad = tmp_path / "bad.gltf"
    bad.write_text(json.dumps(doc))
    (report,) = validate([bad])
    assert report["issues"]["numErrors"] >= 1


# ---------------------------------------------------------------------------- round trips
@pytest.mark.parametrize(
    "name", ["cmu_05_20_mb.bvh", "cmu_94_01.bvh", "freemocap_lafan1skel_bvhtools_test.bvh"]
)
def test_bvh_round_trip_keeps_world_positions(tmp_path: Path, data_dir: Path, name: str) -> None:
    motion = load_bvh(data_dir / "bvh" / name)
    save_gltf(tmp_path / "m.glb", motion)
    back = load_gltf(tmp_path / "m.glb")
    again = back.motion()
    assert again.skeleton.names == motion.skeleton.names
    assert again.num_frames == motion.num_frames
    assert again.frame_time == motion.frame_time
    p, q = motion.positions(), again.positions()
    extent = float(np.ptp(p.reshape(-1, 3), axis=0).max())
    # glTF stores float32: positions keep ~1e-8 of the figure's extent (CMU: inches, ~60)
    assert np.abs(p - q).max() <= 1e-6 * extent
    # the BVH channel layout comes back (animkit stores it in the node extras)
    for j, jt in enumerate(motion.skeleton.joints):
        assert type(again.skeleton.joints[j]) is type(jt)
        if hasattr(jt, "channels"):
            assert again.skeleton.joints[j].channels == jt.channels  # type: ignore[attr-defined]


def test_round_trip_of_a_meter_scale_motion_to_1e_6(tmp_path: Path) -> None:
    rng = np.random.default_rng(7)
    sk = (
        SkeletonBuilder()
        .add("root", Free("ZYX"), offset=(0, 0.9, 0))
        .add("a", Ball("ZXY"), parent="root", offset=(0.1, 0.3, 0))
        .add("b", Revolute((0, 0, 1)), parent="a", offset=(0, 0.45, 0))
        .add("c", Ball("XYZ"), parent="b", offset=(0, 0.4, 0.05))
        .add("tip", Fixed(), parent="c", offset=(0, 0.1, 0))
        .build()
    )
    frames = 200
    params = np.cumsum(rng.normal(0, 0.05, (frames, sk.dof)), axis=0)  # crosses +-pi freely
    motion = Motion(sk, params, 1 / 60)
    save_gltf(tmp_path / "m.gltf", motion)
    again = load_gltf(tmp_path / "m.gltf").motion()
    assert np.abs(motion.positions() - again.positions()).max() < 1e-6


def test_convert_bvh_to_glb_and_back(tmp_path: Path, data_dir: Path) -> None:
    src = data_dir / "bvh" / "cmu_05_20_mb.bvh"
    convert(src, tmp_path / "walk.glb")
    convert(tmp_path / "walk.glb", tmp_path / "walk.bvh")
    a, b = load_bvh(src), load_bvh(tmp_path / "walk.bvh")
    assert b.skeleton.names == a.skeleton.names
    assert b.frame_time == a.frame_time
    # float32 in glTF, then 6 decimals in the BVH file
    assert np.abs(a.positions() - b.positions()).max() < 1e-4
    assert not list(tmp_path.glob(".*"))  # no temporary file left behind


def test_convert_refuses_unsupported_pairs(tmp_path: Path, data_dir: Path) -> None:
    with pytest.raises(InputError, match=r"cannot convert \.bvh to \.png"):
        convert(data_dir / "bvh" / "cmu_05_20_mb.bvh", tmp_path / "x.png")
    with pytest.raises(InputError, match=r"\.glb or \.gltf"):
        save_gltf(tmp_path / "x.obj", load_bvh(data_dir / "bvh" / "cmu_05_20_mb.bvh"))


def test_a_failed_write_leaves_the_old_file(tmp_path: Path) -> None:
    target = tmp_path / "keep.glb"
    target.write_bytes(b"old")
    anim = SkeletonAnimation(rig()[0].skeleton, {"base.tx": ak.channels.expression("t")}, "r")
    with pytest.raises(InputError, match="time_range"):
        save_gltf(target, anim)  # no keys to take a time range from
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["keep.glb"]


# ------------------------------------------------------------------------- exact samplers
def test_each_curve_kind_gets_its_sampler(tmp_path: Path) -> None:
    anim, _ = rig()
    save_gltf(tmp_path / "rig.glb", anim, fps=24)
    kinds = channel_kinds(read_json(tmp_path / "rig.glb"))
    assert kinds == {
        ("base", "translation"): ("CUBICSPLINE", 9),  # union of the three curves' keys
        ("slider", "translation"): ("LINEAR", 4),
        ("arm", "rotation"): ("LINEAR", 7),  # 2 segments of 3.5 and 4.5 rad: 3 + 3 pieces
        ("wrist", "rotation"): ("STEP", 5),  # union of two step curves' keys
    }
    save_gltf(tmp_path / "panda.glb", panda_animation(), fps=30)
    kinds = channel_kinds(read_json(tmp_path / "panda.glb"))
    assert kinds[("panda_link1", "rotation")] == ("LINEAR", 4)  # 1.6 rad step: split
    assert kinds[("panda_link2", "rotation")] == ("LINEAR", 61)  # hermite: sampled, 2 s at 30
    assert kinds[("panda_link4", "rotation")] == ("STEP", 3)
    assert kinds[("panda_link6", "rotation")] == ("LINEAR", 61)  # expression: sampled
    assert kinds[("panda_leftfinger", "translation")] == ("LINEAR", 2)
    assert kinds[("panda_rightfinger", "translation")] == ("LINEAR", 2)  # the mimic joint


def test_cubicspline_stores_per_second_tangents(tmp_path: Path) -> None:
    """in-tangent, value, out-tangent per key, unscaled (glTF scales them by the interval)."""
    sk = SkeletonBuilder().add("slide", Prismatic((1, 0, 0)), offset=(0, 1, 0)).build()
    curve = C.hermite([0, 0.5, 2], [0, 1, -1], in_tangents=[9, 4, -2], out_tangents=[3, -5, 9])
    save_gltf(tmp_path / "h.gltf", SkeletonAnimation(sk, {"slide.offset": curve}))
    doc = read_json(tmp_path / "h.gltf")
    data = base64.b64decode(doc["buffers"][0]["uri"].split(",", 1)[1])
    sampler = doc["animations"][0]["samplers"][0]
    assert sampler["interpolation"] == "CUBICSPLINE"

    def floats(i: int) -> np.ndarray:
        acc = doc["accessors"][i]
        view = doc["bufferViews"][acc["bufferView"]]
        n = acc["count"] * {"SCALAR": 1, "VEC3": 3}[acc["type"]]
        return np.frombuffer(data, "<f4", n, view["byteOffset"] + acc.get("byteOffset", 0))

    np.testing.assert_array_equal(floats(sampler["input"]), [0, 0.5, 2])
    out = floats(sampler["output"]).reshape(3, 3, 3)  # key, (in, value, out), xyz
    np.testing.assert_allclose(out[:, 1, 0], [0, 1, -1], atol=1e-7)
    np.testing.assert_array_equal(out[:, 1, 1:], [[1, 0]] * 3)  # the offset's y and z
    np.testing.assert_allclose(out[1:, 0, 0], [4, -2])  # in-tangents (the first is unused)
    np.testing.assert_allclose(out[:-1, 2, 0], [3, -5])  # out-tangents (the last is unused)
    assert np.all(out[:, [0, 2], 1:] == 0)


def test_quaternions_are_xyzw_and_never_flip_between_keys(tmp_path: Path) -> None:
    sk = SkeletonBuilder().add("spin", Revolute((0, 0, 1))).build()
    t = np.arange(120) / 30
    motion = Motion(sk, (2.1 * t)[:, None], 1 / 30)  # more than a full turn: q crosses w = 0
    save_gltf(tmp_path / "s.gltf", motion)
    doc = read_json(tmp_path / "s.gltf")
    data = base64.b64decode(doc["buffers"][0]["uri"].split(",", 1)[1])
    acc = doc["accessors"][doc["animations"][0]["samplers"][0]["output"]]
    view = doc["bufferViews"][acc["bufferView"]]
    q = np.frombuffer(data, "<f4", 4 * acc["count"], view["byteOffset"]).reshape(-1, 4)
    half = 0.5 * 2.1 * t
    expected = np.stack([0 * half, 0 * half, np.sin(half), np.cos(half)], axis=1)  # x y z w
    np.testing.assert_allclose(q, expected, atol=1e-6)
    assert np.all(np.einsum("ij,ij->i", q[1:], q[:-1]) > 0)
    assert (q[:, 3] < 0).any()  # it did pass the half turn without flipping


def test_imported_clip_is_the_files_curves(tmp_path: Path) -> None:
    anim, _ = rig()
    save_gltf(tmp_path / "rig.glb", anim, fps=24)
    back = load_gltf(tmp_path / "rig.glb")
    t = np.random.default_rng(3).uniform(-0.2, 2.3, 300)
    local = back.node_local(t)
    poses = back.clip.sample(t)
    for name in ("base", "slider"):
        n = back.node_names.index(name)
        np.testing.assert_allclose(
            poses[f"objects/{name}/position"], local[:, n, :3, 3], atol=1e-12
        )
    for name in ("arm", "wrist"):
        n = back.node_names.index(name)
        r = matrix_from_quat(poses[f"objects/{name}/rotation"])
        np.testing.assert_allclose(r, local[:, n, :3, :3], atol=1e-12)
    # and the file's curves are the source curves (float32 apart)
    world = back.node_to_world(t)[:, list(back.joint_nodes)][..., :3, 3]
    np.testing.assert_allclose(world, rig_positions(anim, t), atol=2e-7)


def test_scene_objects_keep_their_placement(tmp_path: Path) -> None:
    from animkit.io.scene import load_scene

    scene = load_scene(ROOT / "examples" / "scenes" / "bounce.yaml")  # squash and stretch
    save_gltf(tmp_path / "b.glb", scene)
    back = load_gltf(tmp_path / "b.glb")
    times = scene.times
    world = back.node_to_world(times)
    poses = scene.sample(times)
    for name in scene.objects:
        shape_node = back.node_names.index(f"{name}_shape")
        expected = scene.object_to_world(name, poses)
        np.testing.assert_allclose(world[:, shape_node], expected, atol=2e-6)


def test_mesh_shapes_face_outward() -> None:
    for kind in ("sphere", "box", "cylinder", "capsule", "lamp"):
        pos, nrm, idx = _gltf_mesh.shape(kind, None)
        tri = pos[idx.reshape(-1, 3)]
        normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        assert np.all(np.einsum("ij,ij->i", normal, tri.mean(axis=1)) > 0), kind
        np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0)
        vertex_normals = nrm[idx.reshape(-1, 3)].mean(axis=1)
        assert np.all(np.einsum("ij,ij->i", vertex_normals, normal) > 0), kind


# ---------------------------------------------------------------------------------- errors
def _write_glb(path: Path, doc: dict[str, Any], data: bytes) -> None:
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    data += b"\0" * (-len(data) % 4)
    body = struct.pack("<II", len(text), 0x4E4F534A) + text
    body += struct.pack("<II", len(data), 0x004E4942) + data
    path.write_bytes(struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body)


@pytest.fixture
def good(tmp_path: Path) -> tuple[dict[str, Any], bytes]:
    save_gltf(tmp_path / "walk.glb", rig()[0], fps=24)
    raw = (tmp_path / "walk.glb").read_bytes()
    (length,) = struct.unpack_from("<I", raw, 12)
    doc = json.loads(raw[20 : 20 + length])
    return doc, raw[20 + length + 8 :]


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            lambda d: d["animations"][0]["channels"][3].update(sampler=9),
            r"walk\.glb: animations\[0\]\.channels\[3\]\.sampler: index 9 out of range "
            r"\(4 samplers\)",
        ),
        (
            lambda d: d["animations"][0]["channels"][0]["target"].update(path="weights"),
            r"channels\[0\]\.target\.path: morph target weights are not supported",
        ),
        (
            lambda d: d["nodes"][0].update(matrix=[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]),
            r"channels\[0\]\.target\.node: node 0 \('base'\) is animated but has a matrix",
        ),
        (
            lambda d: d["nodes"][1].update(matrix=[2, 0, 0, 0, 0, 1, 0, 0, 1, 0, 1, 0, 0, 0, 0, 1]),
            r"nodes\[1\]\.matrix: expected a translation, rotation and scale",
        ),
        (
            lambda d: d["accessors"][d["animations"][0]["samplers"][1]["input"]].update(
                bufferView=99
            ),
            r"accessors\[\d+\]\.bufferView: index 99 out of range \(\d+ bufferViews\)",
        ),
        (
            lambda d: d["accessors"][d["animations"][0]["samplers"][0]["output"]].update(count=1),
            r"animations\[0\]\.samplers\[0\]\.output: CUBICSPLINE with 9 key times needs 27",
        ),
        (lambda d: d["asset"].update(version="1.0"), r"asset\.version: expected a glTF 2\.x"),
        (
            lambda d: d.update(extensionsRequired=["KHR_draco_mesh_compression"]),
            r"extensionsRequired: .* KHR_draco_mesh_compression",
        ),
        (
            lambda d: d["nodes"][0].update(scale=[2, 1, 2]),
            r"nodes\[0\] \('base'\)\.scale: \[2\.0, 1\.0, 2\.0\]: a skeleton joint must not "
            "scale unevenly",
        ),
        (
            lambda d: d["nodes"][2].update(children=[0]),
            r"nodes\[\d\]\.children: the node hierarchy has a cycle",
        ),
    ],
)
def test_bad_files_name_the_file_and_json_path(
    tmp_path: Path, good: tuple[dict[str, Any], bytes], edit: Any, message: str
) -> None:
    doc, data = good
    edit(doc)
    _write_glb(tmp_path / "walk.glb", doc, data)
    with pytest.raises(InputError, match=message):
        load_gltf(tmp_path / "walk.glb")


def test_missing_buffers_and_garbage(tmp_path: Path, good: tuple[dict[str, Any], bytes]) -> None:
    doc, _ = good
    doc["buffers"][0]["uri"] = "walk.bin"
    (tmp_path / "walk.gltf").write_text(json.dumps(doc))
    with pytest.raises(FileFormatError, match=r"walk\.gltf: buffers\[0\]\.uri: buffer file "):
        load_gltf(tmp_path / "walk.gltf")
    del doc["buffers"][0]["uri"]
    (tmp_path / "walk.gltf").write_text(json.dumps(doc))
    with pytest.raises(FileFormatError, match=r"buffers\[0\]: the buffer has no uri"):
        load_gltf(tmp_path / "walk.gltf")
    (tmp_path / "junk.glb").write_bytes(b"not a gltf file at all")
    with pytest.raises(FileFormatError, match=r"junk\.glb: not valid JSON"):
        load_gltf(tmp_path / "junk.glb")
    doc["buffers"][0].pop("uri", None)
    _write_glb(tmp_path / "ok.glb", doc, good[1])
    with pytest.raises(UnknownNameError, match=r"ok\.glb: unknown animation 'run'; known: walk"):
        load_gltf(tmp_path / "ok.glb", animation="run")
    assert load_gltf(tmp_path / "ok.glb", animation="walk").name == "walk"


def test_round_trip_through_bvh_writer_is_possible_for_a_urdf(tmp_path: Path) -> None:
    """A glTF of a URDF robot reads back as a motion whose positions match the robot's."""
    anim = panda_animation()
    save_gltf(tmp_path / "p.glb", anim, fps=30)
    back = load_gltf(tmp_path / "p.glb")
    motion = back.motion()
    assert motion.frame_time == pytest.approx(1 / 30)
    t = motion.times
    names = anim.skeleton.names
    ours = motion.skeleton.fk(motion.params)[..., :3, 3]
    index = [motion.skeleton.joint_index(n) for n in names]
    # the Z-up robot stands up in the Y-up file: (x, y, z) -> (x, z, -y)
    ref = rig_positions(anim, t) @ np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0.0]])
    # exact channels agree at any time; sampled ones at the frames (which these are)
    np.testing.assert_allclose(ours[:, index], ref, atol=1e-6)
    assert anim.skeleton.up_axis == "z" and motion.skeleton.up_axis == "y"
    save_bvh(tmp_path / "p.bvh", motion)
    assert load_bvh(tmp_path / "p.bvh").num_frames == motion.num_frames
