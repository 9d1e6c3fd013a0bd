"""run_demo and the DEMOS table: the default is the lamp hop, every video demo writes a real
MP4 under its own name, bad input is refused before anything is written."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from animkit.demos import DEFAULT_DEMO, DEMOS, run_demo
from animkit.errors import InputError, UnknownNameError

VIDEO_DEMOS = ["luxo", "bounce", "clock", "reach", "walk", "ragdoll", "jump", "multiplane"]


def test_table_lists_every_demo_and_the_default_is_the_lamp():
    assert DEFAULT_DEMO == "luxo"
    assert set(DEMOS) == {*VIDEO_DEMOS, "curves"}
    for name in VIDEO_DEMOS:
        default, fn, about = DEMOS[name]
        assert default == f"{name}.mp4"
        assert callable(fn) and about


def test_no_name_renders_the_lamp_hop_into_the_current_folder(tmp_path, monkeypatch, read_video):
    monkeypatch.chdir(tmp_path)
    out = run_demo(size=(64, 48), fps=6, frames=4)
    assert out == Path("luxo.mp4")
    frames, count = read_video(tmp_path / "luxo.mp4")
    assert count == len(frames) == 4
    assert [p.name for p in tmp_path.iterdir()] == ["luxo.mp4"]


@pytest.mark.parametrize("name", VIDEO_DEMOS)
def test_each_video_demo_writes_its_own_mp4(name, tmp_path, monkeypatch, read_video):
    monkeypatch.chdir(tmp_path)
    out = run_demo(name, size=(48, 32), fps=6, frames=5, supersample=1)
    assert out == Path(f"{name}.mp4")
    frames, count = read_video(tmp_path / out)
    assert count == len(frames) == 5
    assert frames[0].shape == (32, 48, 3)
    assert np.asarray(frames[0], dtype=np.float64).std() > 5  # not blank


def test_unknown_demo_lists_the_known_ones():
    with pytest.raises(UnknownNameError, match=r"unknown demo 'lamp'; known demos: bounce, clock"):
        run_demo("lamp")


@pytest.mark.parametrize(
    ("name", "out", "options", "message"),
    [
        ("bounce", "b.jpg", {}, r"b\.jpg: expected an output ending in \.mp4 or \.gif"),
        ("luxo", "l.mp4", {"size": (63, 48)}, r"even width and height, found 63x48"),
        ("clock", "c.mp4", {"fps": 0}, r"fps: expected frames per second in 1\.\.240, found 0"),
        ("reach", "r.mp4", {"frames": 0}, r"frames: expected a whole number >= 1"),
        ("walk", "w.mp4", {"size": (640,)}, r"size: expected \(width, height\)"),
        ("curves", "c.png", {"fps": 24}, r"demo 'curves': takes no options, found fps"),
    ],
)
def test_bad_input_is_refused_and_nothing_is_written(tmp_path, name, out, options, message):
    with pytest.raises(InputError, match=message):
        run_demo(name, tmp_path / out, **options)
    assert list(tmp_path.iterdir()) == []
