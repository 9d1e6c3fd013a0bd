"""Image objects (``shape: image``) in glTF: textured quads in the object's x-y plane with
the file embedded, checked by the Khronos validator, read by three.js (in Chromium) and
placed where the scene places them."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from animkit.io.gltf import load_gltf, save_gltf
from animkit.io.scene import load_scene
from tests.io.test_gltf import read_json
from tests.web.harness import ThreeSampler, three_sampler, validate

SCENE = """fps: 12
frame_range: [0, 12]
objects:
  - name: cel
    shape: image
    image: cel.png
    size: 2
    alpha: 0.75
    channels:
      position: {interpolation: linear, keys: [{time: 0, value: [0, 1, 0]},
                 {time: 1, value: [2, 1, -1]}]}
      rotation: {axis: [0, 1, 0], angle: {interpolation: linear,
                 keys: [{time: 0, value: 0}, {time: 1, value: 1.2}]}}
  - {name: stencil, shape: image, image: stencil.png, size: [1, 3],
     transform: {position: [-1, 0, 0]}}
  - {name: sky, shape: image, image: sky.jpg, size: 4, parent: cel,
     transform: {position: [0, 0, -2]}}
  - {name: ball, shape: sphere, size: 0.2}
"""


def _images(folder: Path) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(3)
    cel = rng.integers(0, 256, (4, 8, 4), dtype=np.uint8)  # partial alpha: BLEND
    cel[0, 0] = (255, 0, 0, 255)  # the top-left texel
    stencil = np.zeros((6, 2, 4), np.uint8)
    stencil[..., 1] = 200
    stencil[:3, :, 3] = 255  # alpha 0 or 1 only: MASK
    sky = np.zeros((8, 16, 3), np.uint8)
    sky[..., 2] = 230
    sky[:4, :, 0] = 40
    Image.fromarray(cel, "RGBA").save(folder / "cel.png")
    Image.fromarray(stencil, "RGBA").save(folder / "stencil.png")
    Image.fromarray(sky, "RGB").save(folder / "sky.jpg", quality=95)
    return {"cel": cel, "stencil": stencil, "sky": sky}


@pytest.fixture(scope="module")
def three() -> Iterator[ThreeSampler]:
    with three_sampler() as sampler:
        yield sampler


@pytest.fixture(scope="module")
def exported(three: ThreeSampler) -> tuple[Path, dict[str, np.ndarray]]:
    images = _images(three.files)
    (three.files / "cels.yaml").write_text(SCENE)
    sc = load_scene(three.files / "cels.yaml")
    path = three.files / "cels.glb"
    save_gltf(path, sc)
    save_gltf(three.files / "cels.gltf", sc)
    return path, images


def test_the_validator_reports_no_errors(exported: tuple[Path, dict[str, np.ndarray]]) -> None:
    path, _ = exported
    for report in validate([path, path.with_suffix(".gltf")]):
        issues = report["issues"]
        assert issues["numErrors"] == 0, json.dumps(issues["messages"][:5])
        assert issues["numWarnings"] == 0, json.dumps(issues["messages"][:5])


def test_images_are_embedded_with_their_alpha_modes(
    exported: tuple[Path, dict[str, np.ndarray]],
) -> None:
    path, _ = exported
    doc = read_json(path)
    assert [im["mimeType"] for im in doc["images"]] == ["image/png", "image/png", "image/jpeg"]
    by_name = {m["name"]: m for m in doc["materials"]}
    assert by_name["cel_shape"]["alphaMode"] == "BLEND"
    assert by_name["cel_shape"]["pbrMetallicRoughness"]["baseColorFactor"][3] == 0.75
    assert by_name["stencil_shape"]["alphaMode"] == "MASK"
    assert "alphaMode" not in by_name["sky_shape"]  # an opaque JPEG
    assert all(by_name[n]["doubleSided"] for n in ("cel_shape", "stencil_shape", "sky_shape"))
    meshes = {m["name"]: m for m in doc["meshes"]}
    assert "TEXCOORD_0" in meshes["cel_shape"]["primitives"][0]["attributes"]
    assert "TEXCOORD_0" not in meshes["ball_shape"]["primitives"][0]["attributes"]


def test_three_js_loads_the_textures_and_maps_the_top_row_up(
    exported: tuple[Path, dict[str, np.ndarray]], three: ThreeSampler
) -> None:
    path, images = exported
    url = f"http://127.0.0.1:{three.port}/files/{path.name}"
    got = {t["name"]: t for t in three.page.evaluate("(u) => window.sampleTextures(u)", url)}
    assert set(got) == {"cel_shape", "stencil_shape", "sky_shape"}
    assert got["cel_shape"]["transparent"] and got["cel_shape"]["opacity"] == 0.75
    assert got["stencil_shape"]["alphaTest"] == 0.5 and not got["stencil_shape"]["transparent"]
    assert all(t["basic"] for t in got.values())  # unlit, as the renderer draws cels
    for name, want in images.items():
        t = got[f"{name}_shape"]
        h, w = want.shape[:2]
        assert (t["height"], t["width"]) == (h, w)
        pixels = np.array(t["pixels"]).reshape(h, w, 4)
        if name == "sky":  # JPEG: lossy
            np.testing.assert_allclose(pixels[..., :3], want, atol=12)
        else:  # a canvas keeps colours exactly where alpha is 255
            opaque = want[..., 3] == 255
            np.testing.assert_array_equal(pixels[opaque], want[opaque])
            np.testing.assert_array_equal(pixels[..., 3], want[..., 3])
        pos = np.array(t["positions"]).reshape(-1, 3)
        uv = np.array(t["uvs"]).reshape(-1, 2)
        size = load_scene(path.with_name("cels.yaml")).objects[name].dimensions["size"]
        np.testing.assert_allclose(np.ptp(pos, axis=0), [*size, 0.0], atol=1e-6)
        top_left = (pos[:, 0] < 0) & (pos[:, 1] > 0)
        np.testing.assert_allclose(uv[top_left], [[0.0, 0.0]])  # row 0 of the image at +y


def test_image_quads_are_placed_where_the_scene_places_them(
    exported: tuple[Path, dict[str, np.ndarray]],
) -> None:
    """The quad's corners, read back by animkit, lie where the renderer's image plane has
    them (``ImagePlane.camera_corners`` with the identity camera) at every frame."""
    from animkit.render.image import image_plane

    path, _ = exported
    sc = load_scene(path.with_name("cels.yaml"))
    back = load_gltf(path)
    times = sc.times
    world = back.node_to_world(times)
    poses = sc.sample(times)
    doc = read_json(path)
    for name in ("cel", "stencil", "sky"):
        obj = sc.objects[name]
        node = back.node_names.index(f"{name}_shape")
        mesh = doc["nodes"][[n["name"] for n in doc["nodes"]].index(f"{name}_shape")]["mesh"]
        acc = doc["accessors"][doc["meshes"][mesh]["primitives"][0]["attributes"]["POSITION"]]
        lo, hi = np.array(acc["min"]), np.array(acc["max"])
        corners = np.array([[lo[0], lo[1], 0], [hi[0], lo[1], 0], [hi[0], hi[1], 0]])
        placed = (
            np.einsum("fij,kj->fki", world[:, node, :3, :3], corners) + world[:, node, None, :3, 3]
        )
        to_world = sc.object_to_world(name, poses)
        for f in range(times.shape[0]):
            plane = image_plane(obj.dimensions["image"], obj.dimensions["size"], to_world[f])
            np.testing.assert_allclose(placed[f], plane.camera_corners(np.eye(4))[:3], atol=5e-6)
