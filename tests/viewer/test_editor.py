"""The viewer's logic without a browser: the IK drag is the damped least-norm step, pins
hold, limits hold, keys and saves round-trip through the BVH reader, saving is atomic and
keeps a backup, and no other file is touched."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from animkit.errors import FileFormatError, InputError
from animkit.io import load_bvh
from animkit.viewer import Editor, load_document
from tests.fd import central_difference

HAND = "LeftHandIndex1_end"
FEET = ("LeftToeBase_end", "RightToeBase_end")


def _fd_jacobian(editor: Editor, joint: str, p: np.ndarray) -> np.ndarray:
    """(3, P) derivative of a joint's world position, by central differences."""
    sk = editor.skeleton
    return central_difference(lambda q: sk.points(q, joint), p, h=1e-5)


def _least_norm(jac: np.ndarray, dv: np.ndarray, stiffness: np.ndarray, dp0: np.ndarray):
    """The least-norm step dp = dp0 + M^-1 J^T (J M^-1 J^T)^-1 (dv - J dp0), M = diag."""
    m_inv = 1.0 / stiffness
    jm = jac * m_inv
    y = np.linalg.solve(jm @ jac.T, dv - jac @ dp0)
    return dp0 + jm.T @ y


# --- documents --------------------------------------------------------------------------


def test_document_of_a_bvh_is_its_motion(walk_bvh: Path) -> None:
    doc = load_document(walk_bvh)
    motion = load_bvh(walk_bvh)
    assert doc.kind == "bvh"
    assert doc.num_frames == motion.num_frames == 1096
    assert doc.fps == pytest.approx(120.0, rel=1e-4)
    np.testing.assert_array_equal(doc.figures[0].params, motion.params)
    assert doc.original == walk_bvh.read_bytes()
    assert doc.backup_path == walk_bvh.with_name("walk.bvh.bak")
    assert doc.save_refusal is None


def test_document_refuses_unknown_and_missing_files(tmp_path: Path) -> None:
    with pytest.raises(
        InputError,
        match=r"expected a file ending in \.bvh, \.glb, .* \.yml, found '\.txt'",
    ):
        load_document(tmp_path / "notes.txt")
    with pytest.raises(InputError, match="no such file"):
        load_document(tmp_path / "missing.bvh")
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n")
    with pytest.raises(FileFormatError, match=r"bad\.bvh:"):
        load_document(bad)


def test_urdf_document_is_one_frame_at_rest_and_cannot_be_saved(arm_urdf: Path) -> None:
    doc = load_document(arm_urdf)
    assert doc.kind == "urdf" and doc.up == "+z" and doc.num_frames == 1
    sk = doc.figures[0].skeleton
    np.testing.assert_array_equal(doc.figures[0].params[0], np.clip(sk.rest, sk.lower, sk.upper))
    editor = Editor(doc)
    assert not editor.can_save
    with pytest.raises(InputError, match="URDF file stores a robot model"):
        editor.save()
    assert sorted(p.name for p in arm_urdf.parent.iterdir()) == ["arm.urdf"]


# --- timeline ---------------------------------------------------------------------------


def test_frames_show_their_keyed_pose_and_drop_unkeyed_edits(walk_bvh: Path) -> None:
    editor = Editor(load_document(walk_bvh))
    params = editor.figure.params
    editor.set_frame(500)
    np.testing.assert_array_equal(editor.pose, params[500])
    assert editor.time == pytest.approx(500 / editor.fps)
    x = editor.effector_to_world()[:3, 3]
    editor.drag(x + np.array([0.0, 2.0, 0.0]))
    assert editor.edited
    editor.set_frame(501)
    editor.set_frame(500)
    assert not editor.edited
    np.testing.assert_array_equal(editor.pose, params[500])
    for bad in (-1, 1096, 2.5, True):
        with pytest.raises(InputError, match="frame: expected"):
            editor.set_frame(bad)  # type: ignore[arg-type]


def test_effectors_are_the_end_joints(walk_bvh: Path) -> None:
    editor = Editor(load_document(walk_bvh))
    sk = editor.skeleton
    parents = set(sk.parents.tolist())
    assert set(editor.effectors) == {n for j, n in enumerate(sk.names) if j not in parents}
    assert HAND in editor.effectors and editor.effector == HAND
    assert editor.select("LeftForeArm") == "LeftForeArm"  # any joint may be dragged
    assert editor.select(0) == "Hips"
    with pytest.raises(
        InputError, match="unknown joint 'lefthand' \\(did you mean 'LeftHand'\\?\\); known: Hips"
    ):
        editor.select("lefthand")


# --- IK: the differential step ----------------------------------------------------------


def test_a_drag_is_the_weighted_least_norm_step(walk_bvh: Path) -> None:
    """No pull, away from singularities: dp = M^-1 J^T (J M^-1 J^T)^-1 dv, with J by
    finite differences, dv the gizmo's target minus the effector, M the stiffnesses."""
    editor = Editor(load_document(walk_bvh), root_stiffness=10.0, nullspace_gain=0.0)
    editor.set_stiffness("LeftArm", 5.0)
    editor.set_frame(300)
    p = editor.pose
    x = editor.effector_to_world()[:3, 3]
    target = x + np.array([1.0, 1.5, -0.5])
    editor.drag(target)
    jac = _fd_jacobian(editor, HAND, p)
    expected = _least_norm(jac, target - x, editor.stiffness, np.zeros_like(p))
    np.testing.assert_allclose(editor.pose - p, expected, rtol=1e-6, atol=1e-9)
    # stiffer parameters moved less than they would with unit stiffness
    assert editor.stiffness[editor.skeleton.param_slice("Hips")].tolist() == [10.0] * 6
    unit = _least_norm(jac, target - x, np.ones_like(p), np.zeros_like(p))
    arm = editor.skeleton.param_slice("LeftArm")
    assert np.linalg.norm(expected[arm]) < np.linalg.norm(unit[arm])


def test_pins_are_rows_of_the_step_and_hold(walk_bvh: Path) -> None:
    editor = Editor(load_document(walk_bvh), nullspace_gain=0.0)
    editor.set_frame(120)
    for foot in FEET:
        editor.pin(foot)
    p = editor.pose
    feet = {f: editor.effector_to_world(f)[:3, 3] for f in FEET}
    x = editor.effector_to_world()[:3, 3]
    target = x + np.array([0.0, 2.0, 1.0])
    editor.drag(target)
    jac = np.concatenate([_fd_jacobian(editor, j, p) for j in (HAND, *FEET)])
    dv = np.concatenate([target - x, np.zeros(6)])
    expected = _least_norm(jac, dv, editor.stiffness, np.zeros_like(p))
    np.testing.assert_allclose(editor.pose - p, expected, rtol=1e-6, atol=1e-9)
    # a drag of 20 events, then the refinement of the drag's end
    size = editor.size()
    for k in range(1, 21):
        report = editor.drag(x + (target - x) * 4.0 * k / 20)
        assert report.steps == 1 and report.seconds > 0.0
    report = editor.reach(x + (target - x) * 4.0)
    assert report.position_error < 1e-6 * size
    assert report.pin_error < 1e-6 * size
    for foot, held in feet.items():
        np.testing.assert_allclose(editor.effector_to_world(foot)[:3, 3], held, atol=1e-6 * size)
    np.testing.assert_allclose(
        editor.effector_to_world()[:3, 3], x + (target - x) * 4.0, atol=1e-6 * size
    )


def test_the_natural_pose_pulls_in_the_null_space(walk_bvh: Path) -> None:
    """dp0 = -gain/2 M^-1 grad g with g = (p - p_bar)^T M (p - p_bar): the step is
    dp0 + M^-1 J^T (J M^-1 J^T)^-1 (dv - J dp0), and the pull lowers |p - p_bar| while the
    effector still reaches its target."""
    doc = load_document(walk_bvh)
    editor = Editor(doc, nullspace_gain=0.3)
    editor.set_frame(50)
    p_bar = editor.natural_pose()
    x = editor.effector_to_world()[:3, 3]
    editor.drag(x + np.array([2.0, 0.0, 0.0]))  # at p = p_bar the pull is zero
    p = editor.pose
    x1 = editor.effector_to_world()[:3, 3]
    target = x + np.array([2.5, 0.0, 0.0])
    editor.drag(target)
    jac = _fd_jacobian(editor, HAND, p)
    dp0 = -0.3 * (p - p_bar)
    expected = _least_norm(jac, target - x1, editor.stiffness, dp0)
    np.testing.assert_allclose(editor.pose - p, expected, rtol=1e-6, atol=1e-9)

    # drag the hand around a loop and back to where it started: without the pull the
    # figure drifts into another pose; the pull brings it back to the natural one
    def drift(gain: float) -> float:
        ed = Editor(load_document(walk_bvh), nullspace_gain=gain)
        ed.set_frame(50)
        for k in range(1, 61):
            a = 2.0 * np.pi * k / 60
            ed.drag(x + 8.0 * np.array([np.sin(a), 1.0 - np.cos(a), 0.5 * np.sin(2.0 * a)]))
        report = ed.reach(x)
        assert report.position_error < 1e-6 * ed.size()
        d = ed.pose - p_bar
        return float(d @ (ed.stiffness * d))

    assert drift(0.3) < 1e-2 * drift(0.0)


def test_orientation_is_constrained_when_enabled(walk_bvh: Path) -> None:
    editor = Editor(load_document(walk_bvh))
    editor.select("LeftHand")
    editor.orientation = True
    frame = editor.effector_to_world()
    turn = Rotation.from_rotvec([0.2, -0.3, 0.1])
    wanted = (turn * Rotation.from_matrix(frame[:3, :3])).as_matrix()
    target = frame[:3, 3] + np.array([0.5, 0.5, 0.0])
    wxyz = Rotation.from_matrix(wanted).as_quat(scalar_first=True)
    report = editor.reach(target, wxyz)
    assert report.orientation_error is not None and report.orientation_error < 1e-6
    reached = editor.effector_to_world()
    angle = (Rotation.from_matrix(reached[:3, :3]).inv() * Rotation.from_matrix(wanted)).magnitude()
    assert angle < 1e-6
    np.testing.assert_allclose(reached[:3, 3], target, atol=1e-6 * editor.size())
    editor.orientation = False  # the rotation is then ignored
    assert len(editor.constraints(target, wxyz)) == 1


def test_pins_may_hold_orientation(walk_bvh: Path) -> None:
    editor = Editor(load_document(walk_bvh))
    editor.set_frame(300)
    editor.pin_orientation = True
    editor.pin("LeftFoot")
    held = editor.pins["LeftFoot"]
    x = editor.effector_to_world()[:3, 3]
    for k in range(1, 11):
        editor.drag(x + k * np.array([-0.4, 0.4, 0.3]))
    report = editor.reach(x + 10 * np.array([-0.4, 0.4, 0.3]))
    assert report.position_error < 1e-6 * editor.size()
    assert report.pin_orientation_error < 1e-6
    now = editor.effector_to_world("LeftFoot")
    assert Rotation.from_matrix(now[:3, :3].T @ held[:3, :3]).magnitude() < 1e-6


def test_limits_hold_for_an_unreachable_target(arm_urdf: Path) -> None:
    editor = Editor(load_document(arm_urdf))
    sk = editor.skeleton
    assert editor.effector == "hand"
    x = editor.effector_to_world()[:3, 3]
    far = x + np.array([2.0, 1.0, -0.5])
    for k in range(1, 11):
        report = editor.drag(x + (far - x) * k / 10)
        p = editor.pose
        assert np.all(p >= sk.lower) and np.all(p <= sk.upper)
    report = editor.reach(far, max_steps=50)
    p = editor.pose
    assert np.all(np.isfinite(p)) and np.all(p >= sk.lower) and np.all(p <= sk.upper)
    assert report.position_error > 0.5  # out of reach: the step does what it can
    assert np.isclose(p, sk.lower).any() or np.isclose(p, sk.upper).any()


def test_lock_root_keeps_the_root_still(walk_bvh: Path) -> None:
    editor = Editor(load_document(walk_bvh))
    editor.lock_root = True
    root = editor.skeleton.param_slice("Hips")
    before = editor.pose[root]
    x = editor.effector_to_world()[:3, 3]
    editor.drag(x + np.array([3.0, 3.0, 0.0]), steps=5)
    np.testing.assert_array_equal(editor.pose[root], before)
    assert not np.array_equal(editor.pose, editor.figure.params[0])


def test_bad_drags_are_refused(walk_bvh: Path) -> None:
    editor = Editor(load_document(walk_bvh))
    with pytest.raises(InputError, match="target position: expected 3 finite numbers"):
        editor.drag([0.0, np.nan, 0.0])
    with pytest.raises(InputError, match="steps: expected a whole number >= 1"):
        editor.drag([0.0, 0.0, 0.0], steps=0)
    with pytest.raises(InputError, match="stiffness: expected a finite number > 0"):
        editor.set_stiffness("Hips", 0.0)
    editor.orientation = True
    with pytest.raises(InputError, match="target rotation: expected a quaternion"):
        editor.drag([0.0, 0.0, 0.0], np.eye(4))


# --- keys and saving --------------------------------------------------------------------


def test_set_key_and_save_round_trip_through_the_bvh_reader(walk_bvh: Path) -> None:
    original = walk_bvh.read_bytes()
    before = load_bvh(walk_bvh).params
    editor = Editor(load_document(walk_bvh))
    editor.set_frame(700)
    editor.pin(FEET[0])
    x = editor.effector_to_world()[:3, 3]
    editor.reach(x + np.array([1.0, 2.0, 0.0]))
    pose = editor.pose
    assert editor.set_key() == 700 and editor.dirty and not editor.edited
    assert editor.save() == walk_bvh
    assert not editor.dirty
    assert walk_bvh.with_name("walk.bvh.bak").read_bytes() == original
    after = load_bvh(walk_bvh)
    np.testing.assert_allclose(after.params[700], pose, atol=1e-6)
    keep = np.ones(len(before), dtype=bool)
    keep[700] = False
    np.testing.assert_allclose(after.params[keep], before[keep], atol=1e-7)
    assert after.frame_time == pytest.approx(1 / editor.fps, rel=1e-12)
    reached = after.skeleton.points(after.params[700], HAND)
    np.testing.assert_allclose(reached, x + np.array([1.0, 2.0, 0.0]), atol=1e-4)
    # a second save rewrites the file, never the backup of the original
    editor.set_frame(701)
    editor.drag(editor.effector_to_world()[:3, 3] + np.array([0.0, 1.0, 0.0]))
    editor.set_key()
    editor.save()
    assert walk_bvh.with_name("walk.bvh.bak").read_bytes() == original
    assert sorted(p.name for p in walk_bvh.parent.iterdir()) == ["walk.bvh", "walk.bvh.bak"]


def test_a_crash_while_saving_leaves_the_file_whole(
    walk_bvh: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    original = walk_bvh.read_bytes()
    editor = Editor(load_document(walk_bvh))
    editor.drag(editor.effector_to_world()[:3, 3] + np.array([0.0, 1.0, 0.0]))
    editor.set_key()
    import animkit.io.bvh as bvh_module

    def broken_savetxt(f, data, **kwargs):  # type: ignore[no-untyped-def]
        f.write("0.0 1.0 2.0\n")  # half a frame, then the machine "crashes"
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(bvh_module.np, "savetxt", broken_savetxt)
    with pytest.raises(OSError, match="No space left"):
        editor.save()
    assert walk_bvh.read_bytes() == original
    assert sorted(p.name for p in walk_bvh.parent.iterdir()) == ["walk.bvh", "walk.bvh.bak"]
    assert editor.dirty  # the keys are still waiting to be saved
    monkeypatch.undo()
    editor.save()
    assert load_bvh(walk_bvh).num_frames == 1096


def test_the_editor_touches_no_other_file(walk_bvh: Path) -> None:
    """Audit every file opened, renamed or removed while a file is opened, edited and saved
    twice: inside the data folder only FILE, FILE.bak and their temporaries; no write
    anywhere else."""
    folder = walk_bvh.parent
    (folder / "other.bvh").write_bytes(walk_bvh.read_bytes())  # a neighbour not to touch
    events: list[tuple[str, str, object]] = []
    recording = [True]

    def hook(event: str, args: tuple) -> None:  # type: ignore[type-arg]
        if not recording[0]:
            return
        if event == "open" and isinstance(args[0], str | bytes | os.PathLike):
            events.append((event, os.fsdecode(args[0]), args[1:]))
        elif event in ("os.rename", "os.replace", "shutil.copyfile"):
            events.append((event, os.fsdecode(args[0]), ()))
            events.append((event, os.fsdecode(args[1]), ()))
        elif event == "os.remove":
            events.append((event, os.fsdecode(args[0]), ()))

    sys.addaudithook(hook)
    try:
        editor = Editor(load_document(walk_bvh))
        editor.pin(FEET[1])
        editor.reach(editor.effector_to_world()[:3, 3] + np.array([1.0, 1.0, 1.0]))
        editor.set_key()
        editor.save()
        editor.set_frame(3)
        editor.set_key()
        editor.save()
    finally:
        recording[0] = False
    allowed = {walk_bvh.name, walk_bvh.name + ".bak"}

    def ours(path: str) -> bool:
        name = Path(path).name
        return name in allowed or any(name.startswith(f".{a}.") for a in allowed)

    for event, path, rest in events:
        p = Path(path)
        if p.is_relative_to(folder) or p.parent == folder:
            assert ours(path), (event, path)
        elif event == "open":
            mode, flags = rest[0], rest[1]
            writing = (isinstance(mode, str) and any(c in mode for c in "wax+")) or (
                isinstance(flags, int) and flags & (os.O_WRONLY | os.O_RDWR | os.O_CREAT)
            )
            assert not writing or "__pycache__" in p.parts, (event, path)
        else:
            raise AssertionError((event, path))
    opened = {Path(path).name for event, path, _ in events if Path(path).parent == folder}
    assert {"walk.bvh", "walk.bvh.bak"} <= opened
    assert "other.bvh" not in opened


def test_a_save_without_new_keys_writes_nothing(walk_bvh: Path) -> None:
    editor = Editor(load_document(walk_bvh))
    editor.drag(editor.effector_to_world()[:3, 3] + np.array([0.0, 1.0, 0.0]))  # not keyed
    assert editor.save() == walk_bvh
    assert sorted(p.name for p in walk_bvh.parent.iterdir()) == ["walk.bvh"]
