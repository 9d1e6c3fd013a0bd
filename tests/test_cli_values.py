"""Command-line option values: every bad value is one line, exit status 2, naming the option;
warnings are one line each in animkit's words.

The commands run as a user runs them (``python -m animkit.cli`` in a fresh process), so that
what is checked is exactly what a terminal shows.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from animkit.cli import _frames, _size

ROOT = Path(__file__).resolve().parents[1]


def run(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "animkit.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        check=False,
    )


def one_line_error(proc: subprocess.CompletedProcess[str]) -> str:
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("animkit: error: ") and "Traceback" not in proc.stderr
    return lines[0]


@pytest.mark.parametrize(
    ("option", "value", "expected"),
    [
        ("--size", "¹⁶x16", "--size: expected WIDTHxHEIGHT in pixels (16 to 8192)"),
        ("--size", "٦٤٠x480", "--size: expected WIDTHxHEIGHT"),
        ("--size", "9" * 5000 + "x16", "... (5003 characters)"),
        ("--size", "8193x16", "--size: expected WIDTHxHEIGHT in pixels (16 to 8192)"),
        (
            "--fps",
            "0.001",
            "argument --fps: expected frames per second from 1 to 1000, found '0.001'",
        ),
        ("--fps", "inf", "argument --fps: expected frames per second from 1 to 1000, found 'inf'"),
        ("--fps", "nan", "argument --fps: expected frames per second from 1 to 1000, found 'nan'"),
        ("--fps", "1e999", "argument --fps: expected frames per second"),
        ("--fps", "²", "argument --fps: expected frames per second from 1 to 1000, found '²'"),
        ("--frames", "²:3", "--frames: expected FIRST:LAST frame numbers (0 to 999999999)"),
        ("--frames", "0:" + "9" * 5000, "--frames: expected FIRST:LAST frame numbers"),
        ("--frames", "5:2", "--frames: expected 0 <= FIRST <= LAST; found '5:2'"),
        ("--frames", "-1:4", "argument --frames: expected one argument"),
        ("--frames=-1:4", None, "--frames: expected FIRST:LAST frame numbers"),
    ],
)
def test_bad_option_values_are_one_line_naming_the_option(
    tmp_path: Path, option: str, value: str | None, expected: str
) -> None:
    scene = ROOT / "examples/scenes/bounce.yaml"
    given = [option] if value is None else [option, value]
    line = one_line_error(run("render", str(scene), "-o", "out.gif", *given, cwd=tmp_path))
    assert expected in line
    assert list(tmp_path.iterdir()) == []


def test_the_fps_of_convert_is_checked_the_same_way(tmp_path: Path) -> None:
    line = one_line_error(run("convert", "in.bvh", "out.glb", "--fps", "0", cwd=tmp_path))
    assert "argument --fps: expected frames per second from 1 to 1000, found '0'" in line


def test_good_values_parse() -> None:
    assert _size("640x480") == (640, 480) and _size(" 16 X 8192 ") == (16, 8192)
    assert _frames("0:120") == slice(0, 121) and _frames(":") == slice(None, None)
    assert _frames("7:") == slice(7, None) and _frames(":7") == slice(None, 8)


def test_a_warning_is_one_line_in_animkits_words(tmp_path: Path) -> None:
    text = (ROOT / "examples/scenes/mocap.bvh").read_text()
    frames = next(line for line in text.splitlines() if line.startswith("Frames:"))
    path = tmp_path / "short.bvh"
    path.write_text(text.replace(frames, "Frames: 99999"))
    proc = run("info", str(path), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.splitlines() == [
        f"animkit: warning: {path}:{text.splitlines().index(frames) + 1}: 'Frames: 99999' but "
        f"the file has {int(frames.split()[1])} frames of data; reading the "
        f"{int(frames.split()[1])} frames present"
    ]


def test_numpy_warnings_are_said_without_a_path(tmp_path: Path) -> None:
    code = (
        "import sys, numpy as np, animkit.cli as cli\n"
        "def noisy(args):\n"
        "    np.float64(1e308) * 10\n"
        "    return 0\n"
        "cli._cmd_schema = noisy\n"
        "sys.exit(cli.main(['schema']))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, check=False
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.splitlines() == [
        "animkit: warning: numerical problem: overflow encountered in scalar multiply"
    ]


def test_info_of_a_chain_twenty_thousand_links_long(tmp_path: Path) -> None:
    n = 20_000
    links = "".join(f'<link name="l{i}"/>' for i in range(n))
    joints = "".join(
        f'<joint name="j{i}" type="fixed"><parent link="l{i}"/><child link="l{i + 1}"/></joint>'
        for i in range(n - 1)
    )
    path = tmp_path / "chain.urdf"
    path.write_text(f'<robot name="r">{links}{joints}</robot>')
    proc = run("info", str(path), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[1] == f"  joints: {n}, parameters: 0"
    tree = lines[lines.index("  l0 (fixed)") :]
    assert len(tree) == n and tree[1] == "    l1 (fixed)"
    assert tree[-1] == "  " + "  " * 32 + f"l{n - 1} (fixed)"  # indentation stops at 32 levels


def test_an_fps_that_resamples_into_too_many_frames_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "slow.bvh"
    text = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\n"
    path.write_text(text + "Frames: 3\nFrame Time: 3600\n0\n1\n2\n")
    line = one_line_error(run("render", str(path), "-o", "out.gif", "--fps", "200", cwd=tmp_path))
    assert line == (
        "animkit: error: --fps: 3 frames 3600 s apart resampled at 200 fps make 1440001 "
        "frames: at most 1000000"
    )
