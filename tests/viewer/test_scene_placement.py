"""The viewer draws a scene's skeletons where the scene places them: their transform, and
their parent (an animated object, a joint of another skeleton) followed at every frame,
as ``scene.joint_to_world(name, params, times)`` has them (no browser)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from animkit.io import load_scene
from animkit.viewer import Editor, load_document
from tests.io.test_gltf_skeleton_parent import SCENE


def test_figures_follow_their_parents_frame_by_frame(tmp_path: Path) -> None:
    path = tmp_path / "rider.yaml"
    path.write_text(SCENE)
    scene = load_scene(path)
    editor = Editor(load_document(path))
    times = scene.times
    poses = scene.sample(times)
    moved = 0.0
    for i, name in enumerate(editor.figures):
        want = scene.joint_to_world(name, scene.skeleton_params(name, poses), times)
        for frame in (0, 7, 24):
            editor.set_frame(frame)
            got = editor.figure_positions(i)
            np.testing.assert_allclose(got, want[frame, :, :3, 3], atol=1e-9)
            own = editor.document.figures[i].skeleton.fk(editor.document.figures[i].params[frame])
            moved = max(moved, float(np.abs(got - own[:, :3, 3]).max()))
    assert moved > 0.5  # the parents carry the figures away from their own frames


def test_a_figure_without_a_placement_stays_in_its_own_frame(data_dir: Path) -> None:
    bvh = sorted(data_dir.glob("**/*.bvh"))[0]
    editor = Editor(load_document(bvh))
    np.testing.assert_array_equal(editor.figure_to_world(), np.eye(4))
    fk = editor.skeleton.fk(editor.pose)[:, :3, 3]
    np.testing.assert_array_equal(editor.figure_positions(0), fk)


def test_the_gizmo_is_drawn_and_dragged_where_the_figure_stands(tmp_path: Path) -> None:
    """The browser is sent the placed joints and a gizmo on the placed effector; a gizmo
    event at a world point moves the effector (in the figure's own frame) to that point
    seen from the figure's placement."""
    from types import SimpleNamespace

    from animkit.viewer import serve

    path = tmp_path / "rider.yaml"
    path.write_text(SCENE)
    editor = Editor(load_document(path))
    server, app = serve(editor, "127.0.0.1", 0)
    try:
        app.on_frame(12)
        app.on_select("hand")
        np.testing.assert_allclose(
            app.figure_joints[0].batched_positions, editor.figure_positions(0), atol=1e-5
        )
        place = editor.figure_to_world()
        hand = place @ editor.effector_to_world()
        np.testing.assert_allclose(app.gizmo.position, hand[:3, 3], atol=1e-5)
        goal = hand[:3, 3] + np.array([0.0, 0.0, 0.2])
        handle = SimpleNamespace(position=tuple(goal), wxyz=(1.0, 0.0, 0.0, 0.0))
        app._gizmo_event(SimpleNamespace(target=handle, phase="start"))
        app._gizmo_event(SimpleNamespace(target=handle, phase="end"))
        local = np.linalg.solve(place, np.append(goal, 1.0))[:3]
        np.testing.assert_allclose(editor.effector_to_world()[:3, 3], local, atol=1e-6)
        np.testing.assert_allclose(app.gizmo.position, goal, atol=1e-5)
    finally:
        app.stop()
        server.stop()


CELS = """fps: 12
frame_range: [0, 12]
objects:
  - name: cel
    shape: image
    image: cel.png
    size: 2
    alpha: 0.5
    channels:
      position: {interpolation: linear, keys: [{time: 0, value: [0, 1, 0]},
                 {time: 1, value: [2, 1, -1]}]}
      rotation: {axis: [0.3, 1, 0.2], angle: {interpolation: linear,
                 keys: [{time: 0, value: 0}, {time: 1, value: 2.0}]}}
      scale: {interpolation: linear, keys: [{time: 0, value: [1, 1, 1]},
              {time: 1, value: [1.5, 0.5, 1]}]}
"""


def test_image_objects_are_textured_planes_where_the_renderer_has_them(tmp_path: Path) -> None:
    """viser's image plane (a plane of render_width x render_height turned by pi about x,
    its texture's row 0 at the plane's +y before the turn) lands on the renderer's image
    plane: the four corners (row 0 at the top) at every frame; the texture is the file's,
    its alpha times the object's."""
    import io

    from PIL import Image
    from scipy.spatial.transform import Rotation

    from animkit.render.image import image_plane
    from animkit.viewer import serve

    rgba = np.zeros((4, 8, 4), np.uint8)
    rgba[..., 0], rgba[..., 3] = 250, 255
    rgba[0, 0] = (0, 0, 255, 128)
    Image.fromarray(rgba, "RGBA").save(tmp_path / "cel.png")
    path = tmp_path / "cels.yaml"
    path.write_text(CELS)
    scene = load_scene(path)
    editor = Editor(load_document(path))
    server, app = serve(editor, "127.0.0.1", 0)
    try:
        (handle,) = app.objects
        assert (handle.render_width, handle.render_height) == (2.0, 1.0)
        to_world = scene.object_to_world("cel", scene.sample(scene.times))
        w, h = 2.0, 1.0
        viser_corners = np.array([[-w, h, 0], [w, h, 0], [w, -h, 0], [-w, -h, 0]]) * 0.5
        turn = np.diag([1.0, -1.0, -1.0])  # viser's own Rx(pi)
        for frame in (0, 5, 12):
            app.on_frame(frame)
            r = Rotation.from_quat(np.asarray(handle.wxyz), scalar_first=True).as_matrix()
            placed = (viser_corners @ turn.T) * np.asarray(handle.scale) @ r.T + handle.position
            plane = image_plane(tmp_path / "cel.png", (w, h), to_world[frame])
            bl, br, tr, tl = plane.camera_corners(np.eye(4))
            np.testing.assert_allclose(placed, [tl, tr, br, bl], atol=1e-6)
        with Image.open(io.BytesIO(handle._impl.props._data)) as im:
            sent = np.asarray(im.convert("RGBA")).astype(int)
        want = rgba.astype(int)
        want[..., 3] = np.round(want[..., 3] * 0.5)
        np.testing.assert_allclose(sent, want, atol=1)
    finally:
        app.stop()
        server.stop()
