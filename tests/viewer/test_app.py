"""The viser layer without a browser: a real server on a free port, driven through the
event handlers the browser calls; the command line's refusals; the drawing geometry."""

from __future__ import annotations

import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from animkit.errors import InputError
from animkit.io import load_bvh
from animkit.viewer import Editor, load_document, serve
from animkit.viewer._drawing import bone_instances, unit_cylinder, unit_sphere

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def served(walk_bvh: Path):  # type: ignore[no-untyped-def]
    editor = Editor(load_document(walk_bvh))
    server, app = serve(editor, "127.0.0.1", 0)
    yield editor, server, app
    app.stop()
    server.stop()


def test_events_drive_the_editor_and_the_drawing(served, walk_bvh: Path) -> None:  # type: ignore[no-untyped-def]
    editor, server, app = served
    assert server.get_port() > 0
    np.testing.assert_allclose(app.joints.batched_positions, editor.joint_positions(), atol=1e-4)
    app.on_frame(400)
    assert editor.frame == 400
    app.on_select("LeftToeBase_end")
    app.on_pin()
    assert "LeftToeBase_end" in editor.pins
    app.on_select("LeftHandIndex1_end")
    x = editor.effector_to_world()[:3, 3]
    np.testing.assert_allclose(app.gizmo.position, x, atol=1e-9)
    np.testing.assert_allclose(app.gizmo.wxyz, (1, 0, 0, 0))  # world-aligned: position only
    before = editor.pose
    app.on_drag(x, None, "start")
    for k in range(1, 11):
        report = app.on_drag(x + np.array([0.0, 0.4 * k, 0.0]), None, "update")
        assert report is not None and report.steps == 1
    report = app.on_drag(x + np.array([0.0, 4.0, 0.0]), None, "end")
    assert report is not None and report.position_error < 1e-6 * editor.size()
    assert not np.allclose(editor.pose, before)
    # what the browser was sent is the edited pose; the gizmo is back on the effector
    np.testing.assert_allclose(app.joints.batched_positions, editor.joint_positions(), atol=1e-4)
    np.testing.assert_allclose(app.gizmo.position, x + np.array([0.0, 4.0, 0.0]), atol=1e-4)
    colors = np.asarray(app.joints.batched_colors)
    names = editor.skeleton.names
    assert tuple(colors[names.index("LeftToeBase_end")]) == (220, 50, 60)
    assert tuple(colors[names.index("LeftHandIndex1_end")]) == (255, 190, 30)
    # a typed target, orientation on: the gizmo turns with the effector
    app.on_orientation(True)
    assert app.gizmo.disable_rotations is False
    frame = editor.effector_to_world()
    assert Rotation.from_quat(app.gizmo.wxyz, scalar_first=True).approx_equal(
        Rotation.from_matrix(frame[:3, :3]), atol=1e-6
    )
    report = app.on_target(frame[:3, 3] + np.array([1.0, 0.0, 0.0]))
    assert report is not None and report.orientation_error is not None
    assert report.position_error < 1e-6 * editor.size() and report.orientation_error < 1e-6
    app.on_key()
    app.on_save()
    saved = load_bvh(walk_bvh)
    np.testing.assert_allclose(saved.params[400], editor.pose, atol=1e-6)
    assert walk_bvh.with_name("walk.bvh.bak").exists()


def test_playback_follows_the_clock_and_wraps(served) -> None:  # type: ignore[no-untyped-def]
    editor, _, app = served
    app.on_fps(200.0)
    app.on_frame(1090)
    app.on_play(True)
    time.sleep(0.1)
    app.tick()
    assert editor.frame < 1090  # about 20 frames on: wrapped past the last frame (1095)
    first = editor.frame
    time.sleep(0.05)
    app.tick()
    assert editor.frame > first
    app.on_play(False)
    stopped = editor.frame
    time.sleep(0.05)
    app.tick()
    assert editor.frame == stopped
    app.on_fps(float("nan"))  # refused quietly: the rate stays
    assert "playing at 200 fps" in app._status_text()


def test_it_listens_on_127_0_0_1_only_and_shares_no_link(served) -> None:  # type: ignore[no-untyped-def]
    _, server, _ = served
    port = server.get_port()
    listening = []  # (address, port) of the listening IPv4/IPv6 sockets, from the kernel
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, hex_port = local.split(":")
            if state == "0A" and int(hex_port, 16) == port:  # 0A: LISTEN
                listening.append(address)
    assert listening == ["0100007F"]  # 127.0.0.1, and nothing on another address
    assert server.request_share_url() is None  # no tunnel to a public relay


def test_a_port_in_use_is_an_error(walk_bvh: Path) -> None:
    editor = Editor(load_document(walk_bvh))
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        with pytest.raises(InputError, match=f"port {port} on 127.0.0.1 is in use"):
            serve(editor, "127.0.0.1", port)
    with pytest.raises(InputError, match="--port: expected a whole number from 0 to 65535"):
        serve(editor, "127.0.0.1", 70000)
    with pytest.raises(InputError, match=r"--host: cannot serve on 'no such host\.invalid'"):
        serve(editor, "no such host.invalid", 0)


def test_command_line_refusals_are_one_line_and_status_2(tmp_path: Path) -> None:
    run = subprocess.run(
        [sys.executable, "-m", "animkit.viewer", str(tmp_path / "missing.bvh")],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=ROOT,
    )
    assert run.returncode == 2
    assert run.stderr.strip().count("\n") == 0
    assert run.stderr.startswith("animkit view: error: ") and "no such file" in run.stderr
    run = subprocess.run(
        [sys.executable, "-m", "animkit.viewer", "x.bvh", "--port", "many"],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=ROOT,
    )
    assert run.returncode == 2 and "invalid int value: 'many'" in run.stderr


def test_drawing_meshes_are_closed_and_face_outward() -> None:
    for vertices, faces, center in (
        (*unit_sphere(), np.zeros(3)),
        (*unit_cylinder(), np.array([0.0, 0.0, 0.5])),
    ):
        tri = vertices[faces]
        normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        outward = np.einsum("ij,ij->i", normals, tri.mean(axis=1) - center)
        assert (outward > 0).all()
        edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), 1)
        _, counts = np.unique(edges, axis=0, return_counts=True)
        assert (counts == 2).all()  # every edge shared by two faces: closed


def test_bone_instances_carry_the_unit_cylinder_onto_the_bones(rng: np.random.Generator) -> None:
    start = rng.normal(size=(50, 3))
    end = start + rng.normal(size=(50, 3))
    end[0] = start[0] + (0.0, 0.0, -2.0)  # straight down: the half-turn case
    end[1] = start[1]  # zero length
    wxyz, pos, scales = bone_instances(start, end, 0.1)
    rot = Rotation.from_quat(wxyz, scalar_first=True)
    tip = pos + rot.apply(scales * (0.0, 0.0, 1.0))
    np.testing.assert_allclose(tip, end, atol=1e-12)
    np.testing.assert_allclose(scales[2:, :2], 0.1)
    assert (scales[1] == 0).all()
