"""Looks: every scene shape renders, smooth outlines, materials, the key light, shadows.

Quantities are checked against closed forms: a disc's outline against the circle, a
sphere's brightest colour against Lambert's law, a shadow's place against the ray from
the light through the caster.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import animkit as ak
from animkit.render import (
    Camera,
    Ground,
    Lighting,
    Mesh,
    Renderer,
    SkeletonPose,
    SkeletonStyle,
    Sky,
    box,
    cylinder,
    lamp,
    sphere,
)
from animkit.render.scene import scene_frames

BLACK = Sky("#000000", "#000000")
FLAT = Lighting(key_intensity=0.0, fill_intensity=0.0, ambient=1.0, shadow=0.0)


def schema_shapes() -> list[str]:
    schema = ak.io.scene_json_schema()
    return list(schema["$defs"]["ObjectSpec"]["properties"]["shape"]["enum"])


@pytest.mark.parametrize("shape", schema_shapes())
def test_every_shape_the_scene_schema_lists_renders(shape, tmp_path):
    """A red object of each shape, alone in a scene: drawn red where it stands, and the
    ground around it keeps the background's colour."""
    extra = ""
    if shape == "image":  # a red cel
        from PIL import Image

        Image.new("RGB", (8, 8), (230, 25, 25)).save(tmp_path / "red.png")
        extra = ", image: red.png, size: 0.8"
    text = f"""
fps: 24
frame_range: [0, 0]
camera: {{position: [0, 1.2, 5], look_at: [0, 0.4, 0], fov: 40}}
objects:
  - {{name: thing, shape: {shape}, color: [0.9, 0.1, 0.1]{extra},
      transform: {{position: [0, {0.0 if shape in ("lamp", "plane") else 0.5}, 0]}}}}
"""
    (tmp_path / "scene.yaml").write_text(text)
    scene = ak.io.load_scene(tmp_path / "scene.yaml")
    frames, camera, _ = scene_frames(scene, np.array([0.0]))
    items = next(frames)
    size = (96, 72)
    r = Renderer(size, 2, None, BLACK, Lighting(shadow=0.0))
    image = r.render(items, camera.at(0))
    red = (image[..., 0] > 80) & (image[..., 0] > 2 * image[..., 1].astype(int) + 10)
    assert red.sum() > 30, f"{shape}: {red.sum()} red pixels"
    u, v = camera.at(0).project([0.0, 0.3 if shape != "plane" else 0.0, 0.0], size)[0]
    ys, xs = np.nonzero(red)
    assert abs(xs.mean() - u) < 20 and abs(ys.mean() - v) < 30
    assert (image[:4, :4] == 0).all()  # the background stays black
    if shape == "lamp":  # the shade keeps its own colour on a coloured lamp
        orange = (image[..., 0] > 100) & (image[..., 1] > 60) & (image[..., 2] < 60)
        assert orange.sum() > 3


def _outline_radius(image: np.ndarray, centre: tuple[float, float], angles: np.ndarray):
    """The radius (pixels) where the coverage of a white shape on black falls through 0.5,
    along rays from ``centre`` at ``angles``, interpolated between pixel centres."""
    cov = image[..., 0].astype(np.float64) / 255.0
    out = []
    for a in angles:
        rs = np.arange(0.0, min(image.shape[:2]) / 2 - 1, 0.05)
        xs = centre[0] + rs * math.cos(a) - 0.5
        ys = centre[1] - rs * math.sin(a) - 0.5
        x0, y0 = np.floor(xs).astype(int), np.floor(ys).astype(int)
        fx, fy = xs - x0, ys - y0
        c = (
            cov[y0, x0] * (1 - fx) * (1 - fy)
            + cov[y0, x0 + 1] * fx * (1 - fy)
            + cov[y0 + 1, x0] * (1 - fx) * fy
            + cov[y0 + 1, x0 + 1] * fx * fy
        )
        out.append(rs[np.argmax(c < 0.5)])
    return np.array(out)


def test_a_round_face_seen_close_is_a_circle_not_a_polygon():
    """A clock face (a flat cylinder facing the camera, orthographic, 100 pixels across
    its radius): the outline stays within a third of a pixel of the analytic circle at
    every angle. With its 24 sides as built it would be off by 0.85 pixel between them."""
    size = (240, 240)
    cam = Camera((0.0, 0.0, 10.0), (0.0, 0.0, 0.0), projection="orthographic", height=2.4)
    face = cylinder(1.0, 0.05, "white").placed(rotation=(math.sqrt(0.5), math.sqrt(0.5), 0, 0))
    r = Renderer(size, 4, None, BLACK, FLAT)
    image = r.render(face, cam)
    px = cam.focal_pixels(size) * 1.0
    assert px == pytest.approx(100.0)
    angles = np.linspace(0.0, 2.0 * math.pi, 360, endpoint=False)
    radius = _outline_radius(image, (120.0, 120.0), angles)
    assert np.abs(radius - px).max() < 0.35
    fixed = cylinder(1.0, 0.05, "white", segments=24).placed(
        rotation=(math.sqrt(0.5), math.sqrt(0.5), 0, 0)
    )
    coarse = _outline_radius(r.render(fixed, cam), (120.0, 120.0), angles)
    assert np.abs(coarse - px).max() > 0.6  # the check sees a polygon when there is one


def test_primitives_gain_detail_with_their_size_on_screen():
    cam_far = Camera((0.0, 0.0, 60.0), (0.0, 0.0, 0.0))
    cam_near = Camera((0.0, 0.0, 2.5), (0.0, 0.0, 0.0))
    proj = np.array([600.0, 320.0, 240.0, 0.0, 0.01])
    for make in (lambda: sphere(1.0), lambda: cylinder(1.0, 1.0), lambda: ak.render.capsule(0.5)):
        m = make()
        far = m.camera_mesh(cam_far.world_to_camera(), proj)[0].shape[0]
        near = m.camera_mesh(cam_near.world_to_camera(), proj)[0].shape[0]
        assert near > 2 * far
    fixed = sphere(1.0, subdivisions=1)
    assert fixed.camera_mesh(cam_near.world_to_camera(), proj)[0].shape[0] == 80


def test_the_key_light_shades_by_lamberts_law_with_the_ambient_term():
    """A sphere under a key light from the camera's direction: its centre (normal facing
    the light) is base * (ambient + key); a sphere lit from behind shows ambient only."""
    size = (80, 80)
    cam = Camera((0.0, 0.0, 8.0), (0.0, 0.0, 0.0), projection="orthographic", height=3.0)
    base = np.array([0.8, 0.5, 0.2])
    front = Lighting(key=(0.0, 0.0, 1.0), key_intensity=0.5, ambient=0.3, specular=0.0)
    back = Lighting(key=(0.0, 0.0, -1.0), key_intensity=0.5, ambient=0.3, specular=0.0)
    ball = sphere(1.0, tuple(base))
    lit = Renderer(size, 2, None, BLACK, front).render(ball, cam)
    dark = Renderer(size, 2, None, BLACK, back).render(ball, cam)
    np.testing.assert_allclose(lit[40, 40] / 255.0, base * 0.8, atol=2.5 / 255)
    np.testing.assert_allclose(dark[40, 40] / 255.0, base * 0.3, atol=2.5 / 255)
    # off the centre the cosine falls: at 60 % of the radius n.l = 0.8
    x = 40 + round(0.6 * cam.focal_pixels(size))
    expected = base * (0.3 + 0.5 * math.sqrt(1 - ((x + 0.5 - 40) / cam.focal_pixels(size)) ** 2))
    np.testing.assert_allclose(lit[40, x] / 255.0, expected, atol=4 / 255)


def test_roughness_sets_the_highlight_and_colours_are_per_object():
    size = (80, 80)
    cam = Camera((0.0, 0.0, 8.0), (0.0, 0.0, 0.0), projection="orthographic", height=3.0)
    light = Lighting(key=(0.3, 0.4, 1.0), key_intensity=0.5, ambient=0.3, specular=0.8)
    r = Renderer(size, 2, None, BLACK, light)
    matte = r.render(sphere(1.0, "#3050c0"), cam).astype(int)
    shiny = r.render(sphere(1.0, "#3050c0").with_material(roughness=0.4), cam).astype(int)
    # matte: never brighter than the diffuse bound; shiny: a highlight well above it
    bound = np.array([0x30, 0x50, 0xC0]) * 0.8 + 2
    assert (matte <= bound).all()
    assert shiny.sum(axis=2).max() > bound.sum() + 100
    assert (shiny.sum(axis=2) > matte.sum(axis=2) + 30).mean() < 0.15  # a small highlight
    pair = [
        sphere(0.6, "#e02020").placed((-1.0, 0.0, 0.0)),
        box(1.0, "#20c020").placed((1.0, 0.0, 0.0)),
    ]
    two = Renderer(size, 2, None, BLACK, FLAT).render(pair, cam)
    left, right = two[40, 40 - 27], two[40, 40 + 27]
    assert tuple(left) == (0xE0, 0x20, 0x20) and tuple(right) == (0x20, 0xC0, 0x20)
    with pytest.raises(ak.InputError, match="roughness"):
        sphere(1.0).with_material(roughness=1.5)


@pytest.mark.parametrize("caster", ["box", "sphere", "lamp", "skeleton"])
def test_every_object_casts_the_key_lights_shadow_on_the_ground(caster):
    """A caster held above a plain floor: the floor where the light's ray through the
    caster's centre meets it darkens by the shadow's darkness; the floor on the far side
    of the caster, towards the light, stays lit."""
    size = (120, 90)
    cam = Camera((0.0, 6.0, 7.0), (0.0, 0.0, 0.0))
    key = np.array([-0.4, 1.0, 0.3])
    centre = np.array([0.0, 1.5, 0.0])
    if caster == "skeleton":  # a joint of radius 0.3 at the centre
        pos = centre + np.array([[0, 0, 0], [0, 0.9, 0], [0.6, 0.9, 0], [-0.6, 0.9, 0]])
        item: object = SkeletonPose(
            pos, [-1, 0, 1, 1], SkeletonStyle(joint_radius=0.3, cast_shadow=True)
        )
    else:
        item = {
            "box": lambda: box(0.8),
            "sphere": lambda: sphere(0.5),
            "lamp": lambda: lamp(scale=0.5).placed((0.0, -0.02, 0.0)),  # the base disc
        }[caster]().transformed(np.block([[np.eye(3), centre[:, None]], [0, 0, 0, 1]]))
    floor = Ground(colors=("#a0a0a0", "#a0a0a0"), shadow=0.0)

    def render(darkness):
        light = Lighting(key=tuple(key), shadow=darkness)
        return Renderer(size, 2, floor, BLACK, light).render(item, cam).astype(int)

    img, ref = render(0.5), render(0.0)
    k = key / np.linalg.norm(key)
    hit = centre - (centre[1] / k[1]) * k  # where the ray towards the light leaves the floor
    u, v = cam.project(hit, size)[0].astype(int)
    np.testing.assert_allclose(img[v, u], 0.5 * ref[v, u], atol=2)
    toward = centre + (centre[1] / k[1]) * k * np.array([1, 0, 1]) * 1.0
    toward[1] = 0.0
    u2, v2 = cam.project(toward, size)[0].astype(int)
    np.testing.assert_array_equal(img[v2, u2], ref[v2, u2])


def test_a_skeleton_casts_the_key_lights_shadow_only_when_its_style_asks():
    size = (60, 45)
    cam = Camera((0.0, 6.0, 7.0), (0.0, 0.0, 0.0))
    floor = Ground(colors=("#a0a0a0", "#a0a0a0"), shadow=0.0)
    pos = np.array([[0.0, 1.0, 0.0], [0.0, 2.0, 0.0]])
    images = [
        Renderer(size, 2, floor, BLACK, Lighting(shadow=0.5)).render(
            SkeletonPose(pos, [-1, 0], SkeletonStyle(joint_radius=0.2, cast_shadow=cast)), cam
        )
        for cast in (False, True)
    ]
    assert (images[1].astype(int) < images[0].astype(int) - 20).any()


def test_a_mesh_that_casts_no_shadow_leaves_the_floor_lit():
    size = (60, 45)
    cam = Camera((0.0, 6.0, 7.0), (0.0, 0.0, 0.0))
    floor = Ground(colors=("#a0a0a0", "#a0a0a0"), shadow=0.0)
    ghost = box(0.8).placed((0.0, 1.5, 0.0))
    ghost = Mesh(ghost.vertices, ghost.faces, closed=True, shadow=False).transformed(
        ghost.object_to_world
    )
    on = Renderer(size, 2, floor, BLACK, Lighting(shadow=0.5)).render(ghost, cam)
    off = Renderer(size, 2, floor, BLACK, Lighting(shadow=0.0)).render(ghost, cam)
    np.testing.assert_array_equal(on, off)


def test_a_scene_objects_colour_channel_colours_its_material_frame_by_frame():
    text = """
fps: 24
frame_range: [0, 24]
camera: {position: [0, 0.5, 5], look_at: [0, 0.5, 0], fov: 40}
objects:
  - name: ball
    shape: sphere
    transform: {position: [0, 0.5, 0]}
    channels:
      color:
        interpolation: linear
        keys: [{time: 0, value: [1, 0, 0]}, {time: 1, value: [0, 0, 1]}]
"""
    scene = ak.io.parse_scene(text)
    frames, camera, _ = scene_frames(scene, np.array([0.0, 1.0]))
    r = Renderer((64, 48), 2, None, BLACK, FLAT)
    first, last = (r.render(items, camera.at(i)) for i, items in enumerate(frames))
    assert tuple(first[24, 32]) == (255, 0, 0) and tuple(last[24, 32]) == (0, 0, 255)
