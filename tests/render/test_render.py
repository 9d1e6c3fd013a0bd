"""The software renderer: coverage, depth, antialiasing, ground, shadows, onion skins, inputs.

Quantities are checked against closed forms: the area of a sphere's projected outline,
the horizon of a level camera, the checker tile under a pixel found by casting its ray.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from animkit.errors import InputError
from animkit.render import (
    Camera,
    Ground,
    Lighting,
    Mesh,
    OnionSkin,
    Renderer,
    SkeletonPose,
    SkeletonStyle,
    Sky,
    box,
    capsule,
    cylinder,
    lamp,
    plane,
    render_frames,
    sphere,
)

BLACK = Sky("#000000", "#000000")
FLAT = Lighting(key_intensity=0.0, fill_intensity=0.0, ambient=1.0)  # colour = base colour


def flat(size, supersample=2, ground=None, sky=BLACK):
    return Renderer(size, supersample, ground, sky, FLAT)


def coverage(img):
    """Covered area in pixels of a white shape on black (antialiased edges count partly)."""
    return img[..., 0].astype(np.float64).sum() / 255.0


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_a_sphere_covers_the_area_of_its_projected_outline(projection):
    w, h, d, r = 160, 120, 6.0, 1.0
    fov = math.radians(40.0)
    cam = Camera((0.0, 0.0, d), (0.0, 0.0, 0.0), fov=fov, projection=projection)
    img = flat((w, h), supersample=4).render(sphere(r, "white", subdivisions=4), cam)
    f = cam.focal_pixels((w, h))
    # Perspective: the outline is a circle of angular radius asin(r/d), so of radius
    # f tan(asin(r/d)) = f r / sqrt(d^2 - r^2) pixels. Orthographic: r pixels-per-unit.
    radius = f * r / math.sqrt(d * d - r * r) if projection == "perspective" else f * r
    assert coverage(img) == pytest.approx(math.pi * radius**2, rel=0.01)
    ys, xs = np.mgrid[0:h, 0:w] + 0.5
    weight = img[..., 0] / 255.0
    assert (weight * xs).sum() / weight.sum() == pytest.approx(w / 2, abs=0.05)
    assert (weight * ys).sum() / weight.sum() == pytest.approx(h / 2, abs=0.05)


def test_an_off_centre_sphere_lands_where_the_camera_projects_its_centre():
    size = (160, 120)
    cam = Camera((0.0, 0.0, 8.0), (0.0, 0.0, 0.0), projection="orthographic", height=6.0)
    centre = np.array([1.3, -0.7, 0.4])
    img = flat(size, supersample=3).render(sphere(0.6, "white", subdivisions=3).placed(centre), cam)
    ys, xs = np.mgrid[0:120, 0:160] + 0.5
    weight = img[..., 0] / 255.0
    expected = cam.project(centre, size)[0]
    got = [(weight * xs).sum() / weight.sum(), (weight * ys).sum() / weight.sum()]
    np.testing.assert_allclose(got, expected, atol=0.05)


def test_nearer_surfaces_hide_farther_ones_whatever_the_drawing_order():
    cam = Camera((0.0, 0.0, 5.0), (0.0, 0.0, 0.0))
    back = box((2.0, 2.0, 0.2), "#ff0000").placed((0.3, 0.0, -1.0))
    front = box((1.0, 1.0, 0.2), "#0000ff").placed((0.0, 0.0, 1.0))
    r = flat((80, 60))
    a = r.render([back, front], cam)
    b = r.render([front, back], cam)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a[30, 40], [0, 0, 255])  # the front box, in the middle
    assert a[30, 54, 0] == 255 and a[30, 54, 2] == 0  # the back box shows beside it


def test_supersampling_gives_edges_partial_coverage():
    cam = Camera((0.0, 0.0, 5.0), (0.0, 0.0, 0.0), projection="orthographic", height=4.0)
    # A square turned 30 degrees: its edges cut pixels at every fraction.
    square = plane(2.0, "white").placed(rotation=_quat())
    hard = flat((64, 64), supersample=1).render(square, cam)
    soft = flat((64, 64), supersample=4).render(square, cam)
    assert set(np.unique(hard[..., 0])) <= {0, 255}
    partial = (soft[..., 0] > 0) & (soft[..., 0] < 255)
    assert partial.sum() > 4 * 30  # a ring of partly covered pixels along the edges
    k = 64 / 4.0  # pixels per unit
    assert coverage(soft) == pytest.approx(4.0 * k * k, rel=0.005)  # 2 x 2 units of area
    assert coverage(hard) == pytest.approx(4.0 * k * k, rel=0.05)


def _quat():
    # A plane facing the camera (+z), turned 30 degrees about the view axis.
    from animkit.rotations import quat_from_axis_angle, quat_multiply

    face = quat_from_axis_angle([1.0, 0.0, 0.0], math.pi / 2)
    spin = quat_from_axis_angle([0.0, 0.0, 1.0], math.radians(30))
    return quat_multiply(spin, face)


def test_geometry_crossing_the_near_plane_is_clipped_not_dropped():
    # A level camera 1 unit above a huge floor tile that passes under and behind it.
    cam = Camera((0.0, 1.0, 0.0), (0.0, 1.0, -1.0), near=0.05)
    img = flat((64, 48), supersample=2).render(plane(1000.0, "white"), cam)
    # Below the horizon (the middle row for a level camera) everything is floor ...
    assert (img[26:, :, 0] == 255).all()
    # ... above it nothing is.
    assert (img[:23, :, 0] == 0).all()


def test_ground_horizon_and_checker_tiles_follow_the_camera_rays():
    size = (96, 72)
    a, b = "#ffffff", "#000000"
    ground = Ground(height=0.0, tile=1.0, colors=(a, b), shadow=0.0)
    sky = Sky("#0000ff", "#0000ff")
    cam = Camera((0.3, 2.0, 0.2), (0.3, 2.0, -1.0), fov=math.radians(60))  # level camera
    img = Renderer(size, 1, ground, sky, FLAT).render([], cam)
    assert (img[: 72 // 2 - 1] == [0, 0, 255]).all()  # sky above the horizon
    # Cast rays through pixel centres well below the horizon and find their tile.
    f = cam.focal_pixels(size)
    checked = 0
    for v in range(60, 72, 3):
        for u in range(0, 96, 7):
            x = (u + 0.5 - 48) / f
            y = (36 - (v + 0.5)) / f
            direction = np.array([x, y, -1.0])  # camera axes are the world axes here
            t = -2.0 / direction[1]
            gx, gz = 0.3 + t * direction[0], 0.2 + t * direction[2]
            frac = np.array([gx % 1.0, gz % 1.0])
            if (np.minimum(frac, 1 - frac) < 0.1).any():
                continue  # too close to a tile edge for one sample to be sure
            even = (math.floor(gx) + math.floor(gz)) % 2 == 0
            # Far tiles lose contrast (they shrink towards a pixel), but keep their side.
            assert (img[v, u, 0] > 128) == even, (u, v)
            checked += 1
    assert checked > 10


def test_a_grid_ground_draws_lines_on_the_tile_edges_within_its_extent():
    size = (96, 72)
    floor, lines = "#404040", "#ffffff"
    ground = Ground(kind="grid", tile=1.0, colors=(floor, lines), line_width=0.2, extent=3.0)
    sky = Sky("#0000ff", "#0000ff")
    # Looking straight down, image up is -z: x runs to the right, z downwards.
    cam = Camera(
        (0.3, 10.0, 0.2), (0.3, 0.0, 0.2), up=(0, 0, -1), projection="orthographic", height=8.0
    )
    img = Renderer(size, 1, ground, sky, FLAT).render([], cam)

    def at(x, z):
        u, v = cam.project([x, 0.0, z], size)[0].astype(int)
        return tuple(img[v, u])

    for x in (-2.0, -1.0, 0.0, 1.0, 2.0):
        assert at(x, 0.55) == (255, 255, 255)  # on a line x = n
        assert at(x + 0.5, 0.55) == (64, 64, 64)  # between lines
    assert at(0.5, 1.0) == (255, 255, 255)  # on a line z = n
    assert at(3.6, 0.5) == (0, 0, 255)  # beyond the extent: no ground, the sky shows


def test_a_contact_shadow_darkens_the_ground_only_near_what_casts_it():
    size = (96, 72)
    cam = Camera((0.0, 3.0, 5.0), (0.0, 0.0, 0.0))
    ground = Ground(colors=("#a0a0a0", "#a0a0a0"), shadow=0.6)
    lit = Renderer(size, 2, Ground(colors=("#a0a0a0", "#a0a0a0"), shadow=0.0))
    shaded = Renderer(size, 2, ground)
    resting = box(1.0, "tab:blue").placed((0.0, 0.5, 0.0))
    img, ref = shaded.render(resting, cam), lit.render(resting, cam)
    u, v = cam.project([0.0, 0.0, 0.7], size)[0].astype(int)  # the floor in front of it
    assert int(img[v, u].sum()) < int(ref[v, u].sum()) - 30
    far = cam.project([1.8, 0.0, 1.0], size)[0].astype(int)
    np.testing.assert_array_equal(img[far[1], far[0]], ref[far[1], far[0]])
    floating = box(1.0, "tab:blue").placed((0.0, 4.5, 0.0))  # high above: no shadow at all
    np.testing.assert_array_equal(shaded.render(floating, cam), lit.render(floating, cam))


def _skeleton():
    positions = np.array([[0, 1, 0], [0, 2, 0], [0.6, 2.8, 0], [-0.6, 2.8, 0.2], [0.3, 0, 0.1]])
    return positions.astype(float), np.array([-1, 0, 1, 1, 0])


@pytest.mark.parametrize(
    "drawable",
    [
        sphere(1.0),
        box((1.0, 2.0, 0.5)),
        cylinder(0.6, 1.5),
        cylinder(0.6, 1.5, top_radius=0.0),
        capsule(0.4, 1.0),
        "skeleton",
    ],
    ids=["sphere", "box", "cylinder", "cone", "capsule", "skeleton"],
)
def test_culling_back_faces_of_closed_shapes_changes_no_pixel(drawable):
    """Back-face culling must only skip hidden faces: true if every face winds outwards."""
    cam = Camera((2.0, 2.5, 4.0), (0.0, 1.0, 0.0))
    if drawable == "skeleton":
        pos, par = _skeleton()
        culled = SkeletonPose(pos, par, SkeletonStyle(color="white", joint_color="white"))
        w2c = cam.world_to_camera()
        tris_cam, _ = culled.camera_triangles(w2c)
        tris = (tris_cam - w2c[:3, 3]) @ w2c[:3, :3]  # back to world space
        faces = np.arange(tris.shape[0] * 3).reshape(-1, 3)
        two_sided = Mesh(tris.reshape(-1, 3), faces, "white")
    else:
        d = drawable.with_color("white")  # as built, at a fixed detail
        culled = Mesh(d.vertices, d.faces, "white", normals=d.normals, closed=True)
        two_sided = Mesh(d.vertices, d.faces, "white", normals=d.normals)
    r = Renderer((96, 72), 2, None)
    np.testing.assert_array_equal(r.render(culled, cam), r.render(two_sided, cam))


def test_primitives_wind_outwards_with_their_volume():
    def volume(m):
        t = m.vertices[m.faces]
        return np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6.0

    assert volume(box((1.0, 2.0, 3.0))) == pytest.approx(6.0)
    assert volume(sphere(1.0, subdivisions=4)) == pytest.approx(4 / 3 * math.pi, rel=5e-3)
    assert volume(cylinder(1.0, 2.0, segments=256)) == pytest.approx(2 * math.pi, rel=1e-3)
    assert volume(cylinder(1.0, 2.0, top_radius=0.0, segments=256)) == pytest.approx(
        2 * math.pi / 3, rel=1e-3
    )
    exact = math.pi * 0.25 * 1.0 + 4 / 3 * math.pi * 0.125
    assert volume(capsule(0.5, 1.0, segments=128, rings=32)) == pytest.approx(exact, rel=2e-3)
    pos, par = _skeleton()
    tris, _ = SkeletonPose(pos, par).camera_triangles(np.eye(4))
    bones = tris[: 8 * 4]
    assert (np.einsum("ij,ij->i", bones[:, 0], np.cross(bones[:, 1], bones[:, 2])) != 0).all()
    per_bone = np.einsum("ij,ij->i", bones[:, 0], np.cross(bones[:, 1], bones[:, 2]))
    assert (per_bone.reshape(4, 8).sum(axis=1) > 0).all()


def test_frames_only_redraw_what_changed_and_keep_no_stale_pixels():
    cam = Camera((0.0, 2.0, 6.0), (0.0, 0.5, 0.0))
    r = Renderer((96, 72), 2, Ground(tile=0.5))
    empty = r.render([], cam)
    a = r.render(sphere(0.5, "tab:red").placed((-1.5, 0.5, 0.0)), cam)
    b = r.render(box(0.8, "tab:green").placed((1.5, 0.4, 0.0)), cam)
    a2 = r.render(sphere(0.5, "tab:red").placed((-1.5, 0.5, 0.0)), cam)
    np.testing.assert_array_equal(a, a2)
    fresh = Renderer((96, 72), 2, Ground(tile=0.5)).render(
        box(0.8, "tab:green").placed((1.5, 0.4, 0.0)), cam
    )
    np.testing.assert_array_equal(b, fresh)
    # Far from the objects (and their shadows) a frame is exactly the empty setting.
    np.testing.assert_array_equal(a[:, 60:], empty[:, 60:])
    np.testing.assert_array_equal(b[:, :30], empty[:, :30])


def _walker(frames: int):
    """A skeleton sliding along +x, two units per frame (so that its frames do not overlap)."""
    pos, par = _skeleton()
    return np.stack([pos + np.array([i * 2.0, 0.0, 0.0]) for i in range(frames)]), par


def test_onion_skin_draws_tinted_ghosts_of_neighbours_without_hiding_the_frame():
    positions, parents = _walker(5)
    cam = Camera((4.0, 1.5, 16.0), (4.0, 1.5, 0.0))
    style = SkeletonStyle(color="#808080", joint_color="#808080")
    # One sample per pixel: a pixel the frame covers is covered whole, so it must not change.
    kwargs = {"parents": parents, "style": style, "ground": None, "sky": BLACK, "supersample": 1}
    plain = list(render_frames(positions, cam, (128, 64), **kwargs))
    onion = OnionSkin(before=2, after=1, opacity=0.5, tint_before="#ff0000", tint_after="#0000ff")
    ghosted = list(render_frames(positions, cam, (128, 64), onion=onion, **kwargs))
    middle = 2
    here = plain[middle].sum(axis=2) > 0
    np.testing.assert_array_equal(ghosted[middle][here], plain[middle][here])
    added = (ghosted[middle].sum(axis=2) > 0) & ~here
    # Ghosts at the earlier frames' places lean red, at the later frame's place blue.
    u_prev = cam.project(positions[middle - 1, 1], (128, 64))[0][0]
    u_next = cam.project(positions[middle + 1, 1], (128, 64))[0][0]
    cols = np.nonzero(added.any(axis=0))[0]
    left = ghosted[middle][:, : int(u_prev) + 2][added[:, : int(u_prev) + 2]]
    right = ghosted[middle][:, int(u_next) - 1 :][added[:, int(u_next) - 1 :]]
    assert cols.min() < u_prev < u_next < cols.max()
    assert left.size and (left[:, 0] > left[:, 2]).all()
    assert right.size and (right[:, 2] > right[:, 0]).all()
    # Ghosts are fainter than the frame they belong to.
    assert left.max() < plain[middle - 1].max()
    # The first frame has no earlier ghosts; without onion nothing is added.
    first_added = (ghosted[0].sum(axis=2) > 0) & ~(plain[0].sum(axis=2) > 0)
    u0 = cam.project(positions[0, 1], (128, 64))[0][0]
    assert not first_added[:, : int(u0) - 8].any()


def test_onion_skin_reads_only_as_far_ahead_as_it_needs():
    positions, parents = _walker(8)
    pulled = []

    def frames():
        for i, p in enumerate(positions):
            pulled.append(i)
            yield SkeletonPose(p, parents)

    cam = Camera((4.0, 1.5, 12.0), (4.0, 1.5, 0.0))
    it = render_frames(frames(), cam, (32, 16), onion=OnionSkin(before=1, after=2, step=2))
    next(it)
    assert pulled == [0, 1, 2, 3, 4]  # frame 0 and the ghost of frame 4
    assert sum(1 for _ in it) == 7


def test_an_animated_camera_renders_each_frame_through_its_own_camera():
    positions, parents = _walker(3)
    eye = np.array([[0.0, 2.0, 8.0], [8.0, 2.0, 0.0], [0.0, 8.0, 0.5]])
    moving = Camera(eye, (1.0, 1.5, 0.0))
    frames = list(render_frames(positions, moving, (48, 36), parents=parents))
    for i in range(3):
        (one,) = render_frames(positions[i : i + 1], moving.at(i), (48, 36), parents=parents)
        np.testing.assert_array_equal(frames[i], one)
    with pytest.raises(InputError, match="at least 4 frames, found 3"):
        render_frames(np.concatenate([positions, positions[:1]]), moving, (48, 36), parents=parents)


def test_transforms_motions_and_drawables_are_the_same_frames():
    positions, parents = _walker(2)
    transforms = np.tile(np.eye(4), (2, positions.shape[1], 1, 1))
    transforms[..., :3, 3] = positions
    cam = Camera((1.0, 2.0, 7.0), (0.5, 1.5, 0.0))
    from_positions = list(render_frames(positions, cam, (48, 36), parents=parents))
    from_transforms = list(render_frames(transforms, cam, (48, 36), parents=parents))
    radius = SkeletonPose(positions[0], parents).joint_radius
    style = SkeletonStyle(joint_radius=radius)
    from_poses = list(
        render_frames((SkeletonPose(p, parents, style) for p in positions), cam, (48, 36))
    )

    class FakeSkeleton:
        def __init__(self):
            self.parents = parents

        def fk(self, params):
            return transforms[: params.shape[0]]

    class FakeMotion:
        skeleton = FakeSkeleton()
        params = np.zeros((2, 1))

    from_motion = list(render_frames(FakeMotion(), cam, (48, 36)))
    for i in range(2):
        np.testing.assert_array_equal(from_positions[i], from_transforms[i])
        np.testing.assert_array_equal(from_positions[i], from_poses[i])
        np.testing.assert_array_equal(from_positions[i], from_motion[i])


def test_a_lamp_is_one_mesh_of_coloured_parts_standing_on_the_floor():
    m = lamp(color="#d9d9dc", shade_color="#e0a030", bulb_color="#fff6c0")
    assert isinstance(m, Mesh) and m.face_colors is not None
    colours = {tuple(c) for c in np.round(m.face_colors * 255).astype(int).tolist()}
    assert colours == {(217, 217, 220), (224, 160, 48), (255, 246, 192)}
    assert float(m.world_vertices()[:, 1].min()) == pytest.approx(0.0, abs=1e-12)
    cam = Camera((1.5, 1.6, 4.0), (0.3, 0.8, 0.0))
    img = next(render_frames([m.placed((0.0, 0.0, 0.0))], cam, (64, 48), ground=None, sky=BLACK))
    assert (img.sum(axis=2) > 0).mean() > 0.05
    shade = (img[..., 0].astype(int) - img[..., 2].astype(int)) > 60  # orange: the shade
    assert shade.sum() > 10


CAM = Camera((0.0, 1.0, 5.0), (0.0, 1.0, 0.0))


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: render_frames(np.zeros((0, 3, 3)), CAM, parents=[-1, 0, 1]), "at least one frame"),
        (lambda: render_frames(np.zeros((2, 3, 2)), CAM, parents=[-1, 0, 1]), r"\(F, J, 3\)"),
        (lambda: render_frames(np.zeros((2, 3, 3)), CAM), "parents: expected the"),
        (lambda: render_frames(np.zeros((2, 3, 3)), CAM, parents=[-1, 0]), r"expected \(3,\)"),
        (lambda: render_frames(np.zeros((2, 3, 3)), CAM, parents=[-1, 5, 0]), r"parents\[1\]"),
        (lambda: render_frames(np.zeros((2, 3, 3)), CAM, parents=[-1, 1, 0]), r"parents\[1\]"),
        (lambda: render_frames([], CAM), "at least one frame, found none"),
        (lambda: render_frames(42, CAM), "expected joint positions"),
        (lambda: render_frames([[]], "camera"), "camera: expected"),
        (lambda: render_frames([[]], CAM, size=(0, 10)), "size: expected"),
        (lambda: render_frames([[]], CAM, size=(64, 48, 3)), "size: expected"),
        (lambda: render_frames([[]], CAM, supersample=0), "supersample"),
        (lambda: render_frames([[]], CAM, ground=Ground(kind="dots")), "ground.kind"),
        (lambda: render_frames([[]], CAM, ground=Ground(tile=0.0)), "ground.tile"),
        (lambda: render_frames([[]], CAM, onion=OnionSkin(step=0)), "onion.step"),
        (lambda: render_frames([[]], CAM, onion=OnionSkin(opacity=2.0)), "onion.opacity"),
        (lambda: sphere(-1.0), "sphere.radius"),
        (lambda: box((1.0, 0.0, 1.0)), "box.size.y"),
        (lambda: Mesh([[0, 0, 0]], [[0, 0, 1]]), r"faces: expected indices in 0..0"),
        (lambda: Mesh([[0, 0, 0]], [[0, 0, 0]], color="nocolour"), "colour"),
        (lambda: Mesh([[0, 0, 0]], [[0, 0, 0]], color=(2.0, 0, 0)), r"in \[0, 1\]"),
        (lambda: SkeletonPose([[0, 0, 0], [0, math.inf, 0]], [-1, 0]), r"positions\[1\]"),
        (
            lambda: SkeletonPose(
                [[0, 0, 0], [0, 1, 0]], [-1, 0], SkeletonStyle(bone_colors=["red"])
            ),
            "expected 2 colours",
        ),
    ],
)
def test_bad_input_is_refused_with_what_was_expected(call, message):
    with pytest.raises(InputError, match=message):
        call()


def test_an_empty_generator_is_refused_when_it_runs_out():
    it = render_frames((f for f in []), CAM, (16, 12))
    with pytest.raises(InputError, match="at least one frame, found none"):
        next(it)


def test_a_frame_that_is_not_drawable_is_named():
    it = render_frames([[sphere(1.0)], [sphere(1.0), "ball"]], CAM, (16, 12))
    next(it)
    with pytest.raises(InputError, match=r"drawables\[1\]: expected a Mesh or a SkeletonPose"):
        next(it)
