"""Writers that fail late, renders stopped by a signal, outputs that replace other files.

ffmpeg failing as it closes the video (a full disk: "Error writing trailer") is played by
a stand-in ffmpeg (``$IMAGEIO_FFMPEG_EXE``, which imageio-ffmpeg honours) that reads every
frame, leaves a truncated file and exits 1; a GIF whose final flush fails by a file whose
``close`` raises ENOSPC. SIGTERM and SIGHUP are sent to a real ``animkit render`` in a
subprocess once its temporary output exists.
"""

from __future__ import annotations

import errno
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from animkit.errors import AnimkitError
from animkit.render import write_video
from animkit.render import writers as writers_module

ROOT = Path(__file__).resolve().parents[2]

FAKE_FFMPEG = """#!{python}
import sys
out = sys.argv[-1]
data = sys.stdin.buffer.read()  # every frame, as a real ffmpeg would
with open(out, "wb") as f:
    f.write(b"truncated" + data[:{keep}])
sys.stderr.write("[out#0/mp4 @ 0x5581] Error writing trailer: No space left on device\\n")
sys.stderr.write("Conversion failed!\\n")
sys.exit(1)
"""


def frames(n: int) -> list[np.ndarray]:
    rng = np.random.default_rng(5)
    return [rng.integers(0, 255, (48, 64, 3), dtype=np.uint8) for _ in range(n)]


def fake_ffmpeg(tmp_path: Path, *, keep: int = 100) -> Path:
    exe = tmp_path / "bin" / "ffmpeg"
    exe.parent.mkdir(exist_ok=True)
    exe.write_text(FAKE_FFMPEG.format(python=sys.executable, keep=keep))
    exe.chmod(0o755)
    return exe


def leftovers(folder: Path, name: str) -> list[str]:
    return sorted(p for p in os.listdir(folder) if p.startswith(f".{name}."))


def test_mp4_failing_at_close_keeps_the_old_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "out" / "walk.mp4"
    out.parent.mkdir()
    out.write_bytes(b"the good old video")
    monkeypatch.setenv("IMAGEIO_FFMPEG_EXE", str(fake_ffmpeg(tmp_path)))
    with pytest.raises(AnimkitError) as failed:
        write_video(out, frames(5), fps=24)
    text = str(failed.value)
    assert "ffmpeg could not finish the video (exit status 1)" in text, text
    assert "Error writing trailer: No space left on device" in text and "\n" not in text
    assert out.read_bytes() == b"the good old video"
    assert os.listdir(out.parent) == ["walk.mp4"]


def test_mp4_whose_ffmpeg_dies_midway_keeps_the_old_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "walk.mp4"
    out.write_bytes(b"old")
    exe = tmp_path / "bin" / "ffmpeg"
    exe.parent.mkdir()
    exe.write_text(f"#!{sys.executable}\nimport sys\nsys.stderr.write('Unknown encoder\\n')\n")
    exe.chmod(0o755)
    monkeypatch.setenv("IMAGEIO_FFMPEG_EXE", str(exe))
    big = [np.zeros((480, 640, 3), np.uint8)] * 200  # more than a pipe holds
    with pytest.raises(AnimkitError, match=r"walk\.mp4: ffmpeg .*exit status 0.*Unknown encoder"):
        write_video(out, big, fps=24)
    assert out.read_bytes() == b"old" and leftovers(tmp_path, "walk.mp4") == []


def test_the_command_line_exits_1_on_a_failed_mp4(
    tmp_path: Path, data_dir: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "walk.mp4"
    out.write_bytes(b"the good old video")
    env = {**os.environ, "IMAGEIO_FFMPEG_EXE": str(fake_ffmpeg(tmp_path))}
    run = subprocess.run(
        [sys.executable, "-m", "animkit.cli", "render", str(data_dir / "bvh" / "cmu_05_20_mb.bvh"),
         "-o", str(out), "--size", "64x48", "--frames", "0:4"],
        capture_output=True, text=True, env=env, cwd=ROOT, timeout=300,
    )  # fmt: skip
    assert run.returncode == 1, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("animkit: error: "), run.stderr
    assert "Error writing trailer: No space left on device" in lines[0]
    assert out.read_bytes() == b"the good old video"
    assert sorted(os.listdir(tmp_path)) == ["bin", "walk.mp4"]


class FullDisk:
    """A file whose final flush fails as on a full disk (the data reach the file first)."""

    def __init__(self, path: Any, mode: str) -> None:
        self._f = open(path, mode)  # noqa: SIM115

    def write(self, data: bytes) -> int:
        return self._f.write(data)

    def close(self) -> None:
        self._f.close()
        raise OSError(errno.ENOSPC, "No space left on device")


def test_a_gif_whose_flush_fails_leaves_no_temporary(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "walk.gif"
    out.write_bytes(b"old gif")
    monkeypatch.setattr(writers_module, "open", FullDisk, raising=False)
    with pytest.raises(OSError, match="No space left on device"):
        write_video(out, frames(3), fps=10)
    assert out.read_bytes() == b"old gif"
    assert os.listdir(tmp_path) == ["walk.gif"]


# ------------------------------------------------------------------------------- signals
def _temporaries(folder: Path, name: str) -> list[Path]:
    return [folder / p for p in leftovers(folder, name)]


@pytest.mark.parametrize(
    ("name", "signum"),
    [
        ("walk.mp4", signal.SIGTERM),
        ("walk.mp4", signal.SIGHUP),
        ("walk.gif", signal.SIGTERM),
        ("frames", signal.SIGHUP),
    ],
)
def test_a_signal_mid_render_cleans_up_like_ctrl_c(
    tmp_path: Path, data_dir: Path, name: str, signum: int
) -> None:
    out = tmp_path / name
    proc = subprocess.Popen(
        # a long clip at 60 fps (about 1,800 frames): the render cannot end before the signal
        [sys.executable, "-m", "animkit.cli", "render", str(data_dir / "bvh" / "cmu_94_01.bvh"),
         "-o", str(out), "--size", "320x240", "--fps", "60"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 240
        while True:  # wait until frames are being written
            temps = _temporaries(tmp_path, name)
            written = any(
                (t.is_dir() and len(os.listdir(t)) > 2) or (t.is_file() and t.stat().st_size > 0)
                for t in temps
            )
            if written or (name.endswith(".mp4") and temps):
                break
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the render did not start"
            time.sleep(0.05)
        if name.endswith(".mp4"):
            time.sleep(1.0)  # some frames into ffmpeg
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 128 + signum, err
    assert err.strip().splitlines()[-1] == f"animkit: stopped by {signal.Signals(signum).name}"
    assert os.listdir(tmp_path) == [], os.listdir(tmp_path)


# ------------------------------------------------------------------------ replacing
def test_an_output_keeps_the_mode_of_the_file_it_replaces_and_follows_a_link(
    tmp_path: Path,
) -> None:
    for name in ("a.gif", "a.mp4"):
        out = tmp_path / name
        out.write_bytes(b"old")
        out.chmod(0o600)
        write_video(out, frames(2), fps=10)
        assert stat.S_IMODE(out.stat().st_mode) == 0o600 and out.read_bytes() != b"old"
    real = tmp_path / "real"
    real.mkdir()
    (real / "b.gif").write_bytes(b"old")
    (real / "b.gif").chmod(0o640)
    link = tmp_path / "link.gif"
    link.symlink_to(real / "b.gif")
    write_video(link, frames(2), fps=10)
    assert link.is_symlink() and os.readlink(link) == str(real / "b.gif")
    assert (real / "b.gif").read_bytes()[:6] == b"GIF89a"
    assert stat.S_IMODE((real / "b.gif").stat().st_mode) == 0o640
    assert sorted(os.listdir(real)) == ["b.gif"]
