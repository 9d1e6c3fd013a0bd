"""BVH files at and past the loader's limits: sizes, depths, counts and numbers.

Every file here either loads, with the result checked, or is refused with a
``FileFormatError`` that names the file, the line and the limit. The large files (20,000
joints, 20,000 levels of nesting) check that loading costs O(n) or O(n log n): a quadratic
step would take minutes. No test times anything.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from animkit.errors import FileFormatError
from animkit.io import _bvh_parse, load_bvh
from animkit.skeleton.builder import UniqueNames, unique_names

N = 20_000


def bvh(
    offset: str = "0 0 0",
    frames: str = "1",
    frame_time: str = "0.0333",
    data: str = "0 0 0 0 0 0 0 0 0",
    channels: str = "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
) -> str:
    return (
        f"HIERARCHY\nROOT Hips\n{{\n  OFFSET {offset}\n  {channels}\n  JOINT Knee\n  {{\n"
        "    OFFSET 0 -1 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n    End Site\n"
        f"    {{\n      OFFSET 0 -1 0\n    }}\n  }}\n}}\nMOTION\nFrames: {frames}\n"
        f"Frame Time: {frame_time}\n{data}\n"
    )


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "limits.bvh"
    path.write_text(text, encoding="utf-8")
    return path


def refused(path: Path, line: int, message: str) -> None:
    with pytest.raises(FileFormatError, match=rf"^{re.escape(str(path))}:{line}: {message}"):
        load_bvh(path)


# ------------------------------------------------------------------------- size and depth
def test_twenty_thousand_joints_of_one_name_get_blenders_suffixes(tmp_path: Path) -> None:
    body = "".join(
        "  JOINT J\n  {\n    OFFSET 0 1 0\n    CHANNELS 1 Zrotation\n  }\n" for _ in range(N)
    )
    text = f"HIERARCHY\nROOT J\n{{\n  OFFSET 0 0 0\n  CHANNELS 0\n{body}}}\nMOTION\nFrames: 1\n"
    text += "Frame Time: 0.1\n" + " ".join(["0"] * N) + "\n"
    motion = load_bvh(write(tmp_path, text))
    names = motion.skeleton.names
    assert len(names) == N + 1 and len(set(names)) == N + 1
    assert names[:3] == ("J", "J.001", "J.002") and names[-1] == f"J.{N:03d}"
    assert list(motion.skeleton.parents[1:]) == [0] * N


def test_a_hierarchy_twenty_thousand_levels_deep_loads_without_recursion(tmp_path: Path) -> None:
    opens = "".join(f"JOINT J{i}\n{{\nOFFSET 0 1 0\nCHANNELS 1 Zrotation\n" for i in range(1, N))
    text = f"HIERARCHY\nROOT J0\n{{\nOFFSET 0 0 0\nCHANNELS 1 Zrotation\n{opens}" + "}\n" * N
    text += "MOTION\nFrames: 1\nFrame Time: 0.1\n" + " ".join(["0"] * N) + "\n"
    motion = load_bvh(write(tmp_path, text))
    sk = motion.skeleton
    assert sk.num_joints == N and list(sk.parents) == list(range(-1, N - 1))
    # each joint is one unit above its parent: the last one sits at y = N - 1
    assert sk.fk(motion.params[0])[-1, 1, 3] == pytest.approx(N - 1)


def test_a_deep_hierarchy_saves_and_reads_back(tmp_path: Path) -> None:
    """save_bvh writes any depth without recursion: 3,000 levels round-trip."""
    from animkit.io import save_bvh

    depth = 3000
    opens = "".join(
        f"JOINT J{i}\n{{\nOFFSET 0 1 0\nCHANNELS 1 Zrotation\n" for i in range(1, depth)
    )
    text = f"HIERARCHY\nROOT J0\n{{\nOFFSET 0 0 0\nCHANNELS 1 Zrotation\n{opens}" + "}\n" * depth
    text += "MOTION\nFrames: 1\nFrame Time: 0.1\n" + " ".join(["0.5"] * depth) + "\n"
    motion = load_bvh(write(tmp_path, text))
    out = tmp_path / "out.bvh"
    save_bvh(out, motion)
    back = load_bvh(out)
    assert list(back.skeleton.parents) == list(motion.skeleton.parents)
    np.testing.assert_allclose(
        back.skeleton.fk(back.params)[:, -1], motion.skeleton.fk(motion.params)[:, -1], atol=1e-9
    )


def test_saving_keeps_the_mode_and_follows_a_symlink(tmp_path: Path) -> None:
    import os
    import stat

    from animkit.io import save_bvh

    text = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Zrotation\n}\n"
    motion = load_bvh(write(tmp_path, text + "MOTION\nFrames: 1\nFrame Time: 0.1\n1\n"))
    private = tmp_path / "private.bvh"
    private.write_text("old")
    private.chmod(0o600)
    save_bvh(private, motion)
    assert stat.S_IMODE(private.stat().st_mode) == 0o600
    assert load_bvh(private).num_frames == 1
    real = tmp_path / "real.bvh"
    real.write_text("old")
    link = tmp_path / "link.bvh"
    link.symlink_to(real)
    save_bvh(link, motion)
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert load_bvh(real).num_frames == 1
    assert not any(p.name.startswith(".") for p in tmp_path.iterdir())  # no temporaries


def test_an_unclosed_deep_hierarchy_is_refused_at_the_end(tmp_path: Path) -> None:
    opens = "".join(f"JOINT J{i}\n{{\nOFFSET 0 1 0\nCHANNELS 0\n" for i in range(1, N))
    text = f"HIERARCHY\nROOT J0\n{{\nOFFSET 0 0 0\nCHANNELS 0\n{opens}MOTION\n"
    path = write(tmp_path, text)
    refused(path, 4 * N + 2, rf"joint 'J{N - 1}' \(line {4 * N - 2}\): expected JOINT")


# ------------------------------------------------------------------------ frames and time
def test_millions_of_declared_frames_with_no_channels_are_refused(tmp_path: Path) -> None:
    text = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 0\n}\nMOTION\nFrames: 50000000\n"
    path = write(tmp_path, text + "Frame Time: 0.01\n")
    refused(path, 8, r"'Frames: 50000000': at most 1000000 frames$")


def test_the_frame_limit_itself_is_accepted(tmp_path: Path) -> None:
    text = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 0\n}\nMOTION\nFrames: 1000000\n"
    motion = load_bvh(write(tmp_path, text + "Frame Time: 0.01\n"))
    assert motion.params.shape == (1_000_000, 0)


def test_more_data_lines_than_the_frame_limit_are_refused(tmp_path: Path) -> None:
    text = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 1\n"
    path = write(tmp_path, text + "Frame Time: 0.01\n" + "0\n" * 1_000_001)
    refused(path, 10, r"the MOTION block has 1000001 frames: at most 1000000$")


def test_more_numbers_than_the_sample_limit_are_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(_bvh_parse, "MAX_SAMPLES", 20)
    path = write(tmp_path, bvh(frames="3", data="\n".join(["0 0 0 0 0 0 0 0 0"] * 3)))
    refused(path, 19, r"the MOTION block has 3 frames of 9 channels \(27 numbers\): at most 20")


@pytest.mark.parametrize("value", ["1e-320", "5e-324", "1e300", "1e7", "0", "-0.01", "nan", "inf"])
def test_frame_times_out_of_range_are_refused(tmp_path: Path, value: str) -> None:
    path = write(tmp_path, bvh(frame_time=value))
    refused(path, 18, rf"expected a Frame Time from 1e-06 to 3600 seconds, found '{value}'$")


@pytest.mark.parametrize("value", ["1e-6", "3600"])
def test_frame_times_at_the_limits_load(tmp_path: Path, value: str) -> None:
    motion = load_bvh(write(tmp_path, bvh(frame_time=value)))
    assert motion.frame_time == float(value) and np.isfinite(motion.fps)


# ---------------------------------------------------------------------- counts and numbers
@pytest.mark.parametrize("count", ["²", "¹⁶", "١", "１", "1e3", "-1", "9" * 40])
def test_counts_are_ascii_digits(tmp_path: Path, count: str) -> None:
    refused(
        write(tmp_path, bvh(frames=count)),
        17,
        rf"expected a whole number of frames \(digits 0-9\) after Frames:, found '{count}'$",
    )
    channels = f"CHANNELS {count} Xposition Yposition Zposition Zrotation Xrotation Yrotation"
    refused(
        write(tmp_path, bvh(channels=channels)),
        5,
        rf"joint 'Hips' \(line 2\): expected the number of channels \(digits 0-9\) after "
        rf"CHANNELS, found '{count}'$",
    )


@pytest.mark.parametrize("value", ["1e999", "-1e999", "1e300", "1.5e12"])
def test_offsets_too_large_are_refused_with_file_and_line(tmp_path: Path, value: str) -> None:
    path = write(tmp_path, bvh(offset=f"0 {value} 0"))
    refused(
        path,
        4,
        rf"joint 'Hips' \(line 2\): expected 3 numbers after OFFSET, each finite and at most "
        rf"1e\+12 in size, found '{value}'$",
    )


@pytest.mark.parametrize("value", ["1e999", "1e300", "-2e12"])
def test_channel_values_too_large_are_refused_with_frame_and_column(
    tmp_path: Path, value: str
) -> None:
    path = write(tmp_path, bvh(data=f"0 0 0 0 0 0 0 {value} 0"))
    refused(
        path,
        19,
        rf"frame 0: expected a finite number of at most 1e\+12 in column 8, found '{value}'",
    )


def test_numbers_at_the_limit_load_with_finite_kinematics(tmp_path: Path) -> None:
    path = write(tmp_path, bvh(offset="1e12 -1e12 1e12", data="1e12 1e12 -1e12 1e12 0 0 0 1e12 0"))
    motion = load_bvh(path, position_channels="add")
    assert np.isfinite(motion.skeleton.fk(motion.params)).all()
    assert motion.skeleton.fk(motion.params)[0, 0, 0, 3] == 2e12


# ------------------------------------------------------------------------------ renaming
def naive_unique(names: list[str]) -> list[str]:
    """Blender's rule written the obvious, quadratic way: the reference."""
    out: list[str] = []
    for name in names:
        candidate, n = name, 0
        while candidate in out:
            n += 1
            candidate = f"{name}.{n:03d}"
        out.append(candidate)
    return out


@given(st.lists(st.sampled_from(["J", "J.001", "J.002", "K", "J.001.001", "K.1000", "J.1000"])))
def test_unique_names_match_the_obvious_rule(names: list[str]) -> None:
    assert unique_names(names) == naive_unique(names)


def test_unique_names_share_what_is_taken() -> None:
    taken = UniqueNames(["Hips_end"])
    assert [taken.take(n) for n in ("Hips_end", "Hips_end", "Knee")] == [
        "Hips_end.001",
        "Hips_end.002",
        "Knee",
    ]
    assert "Knee" in taken and "Hips" not in taken
