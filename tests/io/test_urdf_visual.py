"""URDF visual meshes (STL, OBJ, DAE through trimesh): read inside the model's folder only,
drawn by the renderer, written into glTF on the link nodes (Khronos validator, three.js)."""

from __future__ import annotations

import os
import struct
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from animkit.errors import FileFormatError
from animkit.io.gltf import save_gltf
from animkit.io.scene import parse_scene
from animkit.io.urdf_visual import load_urdf_visuals
from animkit.render.renderer import render_frames
from animkit.render.scene import scene_frames
from animkit.render.shapes import SkeletonPose
from animkit.skeleton import Motion
from tests.io.test_gltf import read_json, robots_dir
from tests.web.harness import ThreeSampler, three_sampler, validate

PANDA = "panda_description/urdf/panda.urdf"
UR5 = "ur_description/urdf/ur5_robot.urdf"

_OPENED: list[str] | None = None


def _audit(event: str, args: tuple[Any, ...]) -> None:
    if _OPENED is not None and event == "open" and isinstance(args[0], str | bytes | os.PathLike):
        _OPENED.append(os.fsdecode(args[0]))


sys.addaudithook(_audit)


def _stl(path: Path, size: float = 0.1) -> None:
    """A binary STL tetrahedron (four outward triangles) of edge ``size``."""
    v = np.array([[0, 0, 0], [size, 0, 0], [0, size, 0], [0, 0, size]], dtype=np.float32)
    tris = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
    data = b"\0" * 80 + struct.pack("<I", len(tris))
    for a, b, c in tris:
        data += struct.pack("<3f", 0, 0, 0) + v[a].tobytes() + v[b].tobytes() + v[c].tobytes()
        data += b"\0\0"
    path.write_bytes(data)


def _obj(path: Path) -> None:
    path.write_text(
        "v 0 0 0\nv 0.2 0 0\nv 0 0.2 0\nv 0 0 0.2\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    )


def _urdf(folder: Path, meshes: dict[str, str]) -> Path:
    links = "".join(
        f'<link name="{link}"><visual><origin xyz="0 0 0.1" rpy="0 0 1.5707963267948966"/>'
        f'<geometry><mesh filename="{name}"/></geometry></visual></link>'
        for link, name in meshes.items()
    )
    joints = "".join(
        f'<joint name="j{k}" type="revolute"><parent link="base"/><child link="{link}"/>'
        f'<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        for k, link in enumerate(meshes)
    )
    path = folder / "robot.urdf"
    path.write_text(f'<robot name="r"><link name="base"/>{links}{joints}</robot>')
    return path


def test_stl_obj_and_relative_paths_are_read_in_the_link_frame(tmp_path: Path) -> None:
    (tmp_path / "meshes").mkdir()
    _stl(tmp_path / "meshes" / "a.stl")
    _obj(tmp_path / "b.obj")
    path = _urdf(tmp_path, {"a": "meshes/a.stl", "b": "b.obj", "c": "missing.stl"})
    visuals = {v.link: v for v in load_urdf_visuals(path)}
    assert set(visuals) == {"a", "b"}  # a missing file: no visual (a stick there)
    a = visuals["a"]
    assert a.faces.shape == (4, 3)
    # the origin turns the tetrahedron a quarter turn about z and lifts it by 0.1
    expected = {(0.0, 0.0, 0.1), (0.0, 0.1, 0.1), (-0.1, 0.0, 0.1), (0.0, 0.0, 0.2)}
    got = {tuple(np.round(p, 6) + 0.0) for p in a.vertices}  # STL stores float32
    assert got == expected
    np.testing.assert_allclose(np.linalg.norm(a.normals, axis=1), 1.0)
    # faces wind outwards: the signed volume is positive
    v, f = a.vertices, a.faces
    volume = np.einsum("ij,ij->i", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])).sum() / 6
    assert volume == pytest.approx(0.1**3 / 6, rel=1e-6)
    assert visuals["b"].faces.shape == (4, 3)


@pytest.mark.parametrize(
    ("filename", "message"),
    [
        ("/etc/passwd.stl", "an absolute path"),
        ("file:///etc/x.stl", "an absolute path"),
        ("../outside.stl", r"'\.\.' leads out of"),
        ("meshes/../../outside.stl", r"'\.\.' leads out of"),
        ("http://example.org/x.stl", r"only package:// and relative paths"),
        ("link.stl", r"leads out of .* \(a symlink\)"),
        ("fifo.stl", "is not a regular file"),
        ("folder.stl", "is not a regular file"),
        ("bad.stl", "cannot read the mesh"),
        ("mesh.ply", r"expected an \.stl, \.obj or \.dae mesh"),
    ],
)
def test_hostile_mesh_references_are_refused_with_the_line(
    tmp_path: Path, filename: str, message: str
) -> None:
    """Nothing outside the URDF's folder is opened: a decoy beside the folder that would
    load fine is never read."""
    global _OPENED
    inside = tmp_path / "robot"
    inside.mkdir()
    _stl(tmp_path / "outside.stl")  # the decoy
    (inside / "link.stl").symlink_to(tmp_path / "outside.stl")
    os.mkfifo(inside / "fifo.stl")
    (inside / "folder.stl").mkdir()
    (inside / "bad.stl").write_bytes(b"solid x\nfacet normal nonsense\n")
    (inside / "mesh.ply").write_bytes(b"ply\n")
    path = _urdf(inside, {"a": filename})
    _OPENED = []
    try:
        with pytest.raises(FileFormatError, match=message) as info:
            load_urdf_visuals(path)
        opened = list(_OPENED)
    finally:
        _OPENED = None
    assert str(info.value).startswith(f"{path.resolve()}:1: link 'a': visual mesh")
    assert not [p for p in opened if not Path(p).resolve().is_relative_to(inside.resolve())]


def test_package_uris_resolve_inside_the_package_that_holds_the_urdf() -> None:
    visuals = load_urdf_visuals(robots_dir() / PANDA)
    links = {f"panda_link{k}" for k in range(8)} | {"panda_hand", "panda_leftfinger"}
    assert {v.link for v in visuals} == links | {"panda_rightfinger"}
    assert all(v.source.endswith(".dae") for v in visuals)
    assert sum(v.faces.shape[0] for v in visuals) > 100_000
    # the meshes surround the joints: the hand's mesh lies within 12 cm of its frame
    hand = next(v for v in visuals if v.link == "panda_hand")
    assert np.linalg.norm(hand.vertices, axis=1).max() < 0.12
    assert {v.link for v in load_urdf_visuals(robots_dir() / UR5)} >= {"base_link", "wrist_3_link"}


def _panda_scene() -> Any:
    urdf = robots_dir() / PANDA
    return parse_scene(
        f"fps: 10\nframe_range: [0, 4]\ncamera: {{position: [1.6, 0.9, 1.6], look_at: "
        f"[0, 0.45, 0], fov: 40}}\nskeletons: [{{name: robot, urdf: {urdf}, channels: "
        "{panda_joint2: {interpolation: linear, keys: [{time: 0, value: 0}, "
        "{time: 0.4, value: 0.5}]}}}]\nrender: {size: [160, 120]}\n"
    )


def test_the_renderer_draws_the_panda_meshes() -> None:
    """The rendered Panda covers the pixels its meshes project to, and more than a stick
    figure would."""
    scene = _panda_scene()
    frames, camera, options = scene_frames(scene, scene.times[:1])
    items = next(frames)
    assert len(items) == 11 and not [i for i in items if isinstance(i, SkeletonPose)]
    options["ground"] = None
    (image,) = render_frames([items], camera, (160, 120), **options)
    (empty,) = render_frames([[]], camera, (160, 120), **options)
    drawn = np.abs(image.astype(int) - empty.astype(int)).sum(axis=2) > 6
    # the pixels the mesh vertices project to
    vis = load_urdf_visuals(robots_dir() / PANDA)
    sk = scene.skeletons["robot"].skeleton
    world = scene.joint_to_world("robot", scene.skeleton_params("robot", scene.sample(0.0)))
    points = np.concatenate(
        [
            v.vertices @ world[sk.joint_index(v.link), :3, :3].T
            + world[sk.joint_index(v.link), :3, 3]
            for v in vis
        ]
    )
    px, _ = camera.at(0).project(points, (160, 120))
    cols = np.clip(np.round(px[:, 0]).astype(int), 0, 159)
    rows = np.clip(np.round(px[:, 1]).astype(int), 0, 119)
    hit = np.zeros_like(drawn)
    hit[rows, cols] = True
    assert drawn.sum() > 600  # a robot about a metre tall in a 120-pixel-high frame
    assert (drawn & hit).sum() > 0.9 * hit.sum()
    assert (drawn & ~hit).sum() < 0.5 * drawn.sum()


@pytest.fixture(scope="module")
def three() -> Iterator[ThreeSampler]:
    with three_sampler() as sampler:
        yield sampler


def test_gltf_has_the_meshes_on_the_link_nodes(three: ThreeSampler) -> None:
    scene = _panda_scene()
    path = three.files / "panda_meshes.glb"
    save_gltf(path, scene)
    (report,) = validate([path])
    assert report["issues"]["numErrors"] == 0 and report["issues"]["numWarnings"] == 0
    doc = read_json(path)
    names = [n["name"] for n in doc["nodes"]]
    hand = names.index("panda_hand_visual")
    parent = next(i for i, n in enumerate(doc["nodes"]) if hand in n.get("children", []))
    assert names[parent] == "panda_hand"
    assert not any(n.endswith("_bones") for n in names)  # meshes instead of the sticks
    times = scene.times.tolist()
    result = three.world(path, [hand], times)
    vis = load_urdf_visuals(robots_dir() / PANDA)
    assert result["meshes"] == len(vis)
    assert result["vertices"] == sum(v.vertices.shape[0] for v in vis)
    sk = scene.skeletons["robot"].skeleton
    params = scene.skeleton_params("robot", scene.sample(scene.times))
    expected = scene.joint_to_world("robot", params)[:, sk.joint_index("panda_hand")]
    np.testing.assert_allclose(result["matrices"][:, 0], expected, atol=1e-5)
    # a URDF converted alone carries its meshes too
    rest = three.files / "panda_rest.gltf"
    save_gltf(rest, Motion(sk, sk.rest[None], 0.1), visuals=vis)
    (report,) = validate([rest])
    assert report["issues"]["numErrors"] == 0


def test_blender_imports_the_panda_meshes_standing_up(tmp_path: Path) -> None:
    """Blender's importer (Z-up) puts each link mesh on its link: the hand's mesh object
    is where animkit has the hand, more than half a metre above the ground."""
    from tests.reference.blender import run_blender

    scene = _panda_scene()
    path = tmp_path / "panda.glb"
    save_gltf(path, scene)
    links = ("panda_hand", "panda_link4")
    names = [f"{link}_visual" for link in links]
    frames = (scene.times * 24.0).tolist()  # Blender places key times at its 24 fps
    out = run_blender(
        "blender_gltf_scene.py", {"file": str(path), "objects": names, "frames": frames}
    )
    assert all(out["types"][n] == "MESH" for n in names)
    z_up = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])
    sk = scene.skeletons["robot"].skeleton
    world = scene.joint_to_world("robot", scene.skeleton_params("robot", scene.sample(scene.times)))
    for k in range(len(frames)):
        assert out["matrices"][k]["panda_hand_visual"][2][3] > 0.5
        if k not in (0, len(frames) - 1):
            continue  # Blender blends quaternion keys by component: compared at the keys
        for link, name in zip(links, names, strict=True):
            got = np.array(out["matrices"][k][name])
            expected = z_up @ world[k, sk.joint_index(link)] @ z_up.T
            np.testing.assert_allclose(got, expected, atol=1e-5)
