"""Saving never loosens a file: FILE and FILE.bak keep the original's mode (and owner, where
this process may set it); a symlinked FILE has the file it points to written, the link
kept; the temporary is private while it is written."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import numpy as np
import pytest

from animkit._files import atomic_path
from animkit.io import load_bvh, save_gltf
from animkit.skeleton import Motion
from animkit.viewer import Editor, load_document

HAND = "LeftHandIndex1_end"


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def _edit_and_save(path: Path) -> Editor:
    editor = Editor(load_document(path))
    editor.set_frame(min(20, editor.num_frames - 1))
    editor.select(HAND)
    x = editor.effector_to_world()[:3, 3]
    editor.reach(x + np.array([0.5, 1.0, 0.0]))
    editor.set_key()
    editor.save()
    return editor


@pytest.mark.parametrize("mode", [0o600, 0o640, 0o604])
def test_a_saved_bvh_and_its_backup_keep_the_original_mode(walk_bvh: Path, mode: int) -> None:
    walk_bvh.chmod(mode)
    original = walk_bvh.read_bytes()
    _edit_and_save(walk_bvh)
    backup = walk_bvh.with_name("walk.bvh.bak")
    assert backup.read_bytes() == original and walk_bvh.read_bytes() != original
    assert _mode(walk_bvh) == mode and _mode(backup) == mode
    assert sorted(os.listdir(walk_bvh.parent)) == ["walk.bvh", "walk.bvh.bak"]


def test_a_saved_gltf_keeps_its_mode(data_dir: Path, tmp_path: Path) -> None:
    walk = load_bvh(data_dir / "bvh" / "cmu_05_20_mb.bvh")
    path = tmp_path / "walk.glb"
    save_gltf(path, Motion(walk.skeleton, walk.params[:40], walk.frame_time))
    path.chmod(0o600)
    _edit_and_save(path)
    assert _mode(path) == 0o600 and _mode(path.with_name("walk.glb.bak")) == 0o600


def test_a_symlinked_file_is_written_through_its_link(walk_bvh: Path, tmp_path: Path) -> None:
    real = walk_bvh
    real.chmod(0o600)
    elsewhere = tmp_path / "links"
    elsewhere.mkdir()
    link = elsewhere / "walk.bvh"
    link.symlink_to(real)
    original = real.read_bytes()
    editor = _edit_and_save(link)
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert real.read_bytes() != original and _mode(real) == 0o600
    assert load_bvh(link).params[20] == pytest.approx(editor.pose, abs=1e-6)
    assert (elsewhere / "walk.bvh.bak").read_bytes() == original
    assert sorted(os.listdir(real.parent)) == ["walk.bvh"]


@pytest.mark.skipif(os.geteuid() != 0, reason="only root can give a file to another user")
def test_the_owner_is_kept_where_it_can_be(walk_bvh: Path) -> None:
    os.chown(walk_bvh, 4321, 4322)
    walk_bvh.chmod(0o640)
    _edit_and_save(walk_bvh)
    for p in (walk_bvh, walk_bvh.with_name("walk.bvh.bak")):
        info = p.stat()
        assert (info.st_uid, info.st_gid, _mode(p)) == (4321, 4322, 0o640)


def test_atomic_path_writes_privately_then_keeps_the_mode(tmp_path: Path) -> None:
    target = tmp_path / "out.txt"
    target.write_text("old")
    target.chmod(0o600)
    with atomic_path(target) as tmp:
        assert _mode(tmp.parent) == 0o700 and tmp.parent.parent == tmp_path
        tmp.write_text("new")
        tmp.chmod(0o666)  # a writer that opens it wide: still nobody else's to read
    assert target.read_text() == "new" and _mode(target) == 0o600
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError
    assert target.read_text() == "new" and os.listdir(tmp_path) == ["out.txt"]
    # a new file: the umask's mode; like=: another file's
    fresh = tmp_path / "fresh.txt"
    with atomic_path(fresh, like=target) as tmp:
        tmp.write_text("x")
    assert _mode(fresh) == 0o600
    umask = os.umask(0o022)
    os.umask(umask)
    with atomic_path(tmp_path / "other.txt") as tmp:
        tmp.write_text("x")
    assert _mode(tmp_path / "other.txt") == 0o666 & ~umask
