"""Writers: MP4, GIF and PNG folders read back by independent readers; safe, streaming output."""

from __future__ import annotations

import io
import os
import tracemalloc

import imageio_ffmpeg
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from PIL import Image

import animkit as ak
from animkit.errors import InputError
from animkit.render import (
    Camera,
    Ground,
    encode_png,
    open_writer,
    render_frames,
    render_motion,
    sphere,
    write_video,
)
from animkit.render.writers import Progress, output_kind
from tests.media import read_mp4


def moving_ball(n: int, size=(64, 48)):
    """Frames of a ball crossing the view: a real render, small and quick."""
    cam = Camera((0.0, 1.5, 6.0), (0.0, 0.6, 0.0))
    ball = sphere(0.5, "tab:red")
    frames = (ball.placed((-2.0 + 4.0 * i / max(n - 1, 1), 0.5, 0.0)) for i in range(n))
    return render_frames(frames, cam, size, ground=Ground(tile=0.5))


def ramp(n: int, size=(64, 48)):
    """Plain test images: a gradient whose brightness grows with the frame index."""
    w, h = size
    x = np.linspace(0, 1, w)[None, :, None]
    for i in range(n):
        yield (np.broadcast_to(x * 255 * (i + 1) / n, (h, w, 3))).astype(np.uint8)


def test_mp4_frame_count_size_and_pixels_read_back(tmp_path):
    source = list(moving_ball(12))
    out = write_video(tmp_path / "ball.mp4", iter(source), fps=24)
    assert out == tmp_path / "ball.mp4"
    frames = read_mp4(out)
    assert len(frames) == 12
    assert frames[0].shape == (48, 64, 3)
    count, secs = imageio_ffmpeg.count_frames_and_secs(str(out))
    assert count == 12
    assert secs == pytest.approx(12 / 24, abs=0.05)
    # Lossy, but the same pictures: the ball is where it was drawn.
    for got, want in zip(frames, source, strict=True):
        assert np.abs(got.astype(int) - want).mean() < 6.0
    assert os.listdir(tmp_path) == ["ball.mp4"]


def test_gif_frames_durations_and_colours_read_back(tmp_path):
    source = list(moving_ball(7))
    out = write_video(tmp_path / "ball.gif", source, fps=12.5)
    with Image.open(out) as im:
        assert im.n_frames == 7
        assert im.size == (64, 48)
        assert im.info.get("loop") == 0
        for i in range(7):
            im.seek(i)
            assert im.info["duration"] == 80  # 1/12.5 s in ms
            got = np.asarray(im.convert("RGB")).astype(int)
            assert np.abs(got - source[i]).mean() < 3.0
    assert os.listdir(tmp_path) == ["ball.gif"]


def test_gif_delays_keep_the_average_rate(tmp_path):
    out = write_video(tmp_path / "r.gif", ramp(9), fps=30)
    durations = []
    with Image.open(out) as im:
        for i in range(im.n_frames):
            im.seek(i)
            durations.append(im.info["duration"])
    assert set(durations) <= {30, 40}
    assert sum(durations) == 300  # 9 frames at 30 fps, in whole hundredths of a second


@pytest.mark.parametrize("encoder", ["zlib", "pillow"])
def test_png_folder_holds_every_frame_losslessly(tmp_path, encoder):
    source = list(moving_ball(5))
    out = write_video(tmp_path / "frames", source, fps=24, encoder=encoder)
    names = sorted(os.listdir(out))
    assert names == [f"frame_{i:06d}.png" for i in range(5)]
    for name, want in zip(names, source, strict=True):
        with Image.open(out / name) as im:
            assert im.mode == "RGB"
            np.testing.assert_array_equal(np.asarray(im), want)
    assert os.listdir(tmp_path) == ["frames"]


@given(
    st.integers(1, 40),
    st.integers(1, 40),
    st.integers(0, 9),
    st.integers(0, 2**32 - 1),
)
def test_encode_png_round_trips_through_pillow(w, h, level, seed):
    image = np.random.default_rng(seed).integers(0, 256, (h, w, 3), dtype=np.uint8)
    with Image.open(io.BytesIO(encode_png(image, compress_level=level))) as im:
        im.load()
        assert im.format == "PNG" and im.mode == "RGB"
        np.testing.assert_array_equal(np.asarray(im), image)


def failing(frames, after: int, error: BaseException):
    for i, frame in enumerate(frames):
        if i == after:
            raise error
        yield frame


@pytest.mark.parametrize("name", ["v.mp4", "v.gif", "frames"])
@pytest.mark.parametrize("error", [RuntimeError("boom"), KeyboardInterrupt()])
def test_an_interrupted_render_leaves_no_output(tmp_path, name, error):
    target = tmp_path / name
    with pytest.raises(type(error)):
        write_video(target, failing(moving_ball(6), 3, error), fps=10)
    assert not target.exists()
    assert os.listdir(tmp_path) == []  # no temporary file or folder left behind either


@pytest.mark.parametrize("name", ["v.mp4", "v.gif", "frames"])
def test_an_interrupted_render_keeps_the_previous_output(tmp_path, name):
    target = tmp_path / name
    write_video(target, ramp(2), fps=10)
    before = sorted(os.listdir(target)) if target.is_dir() else target.read_bytes()
    with pytest.raises(RuntimeError):
        write_video(target, failing(ramp(5), 3, RuntimeError("boom")), fps=10)
    after = sorted(os.listdir(target)) if target.is_dir() else target.read_bytes()
    assert after == before
    assert os.listdir(tmp_path) == [name]


def test_a_png_folder_from_an_earlier_render_is_replaced_whole(tmp_path):
    target = tmp_path / "frames"
    write_video(target, ramp(5), fps=10)
    write_video(target, ramp(2), fps=10)
    assert sorted(os.listdir(target)) == ["frame_000000.png", "frame_000001.png"]


def test_a_folder_with_other_files_is_refused_before_rendering(tmp_path):
    target = tmp_path / "frames"
    target.mkdir()
    (target / "notes.txt").write_text("mine")
    consumed = []

    def frames():
        consumed.append(1)
        yield from ramp(2)

    with pytest.raises(InputError, match=r"other entries \(notes\.txt\)"):
        write_video(target, frames(), fps=10)
    assert consumed == []
    assert os.listdir(target) == ["notes.txt"]


@pytest.mark.parametrize(
    ("path", "message"),
    [
        ("out.avi", "expected an output ending in .mp4 or .gif, or a folder"),
        ("out.png", r"found the suffix '\.png'"),
        ("missing/out.mp4", "does not exist"),
    ],
)
def test_bad_output_paths_are_refused(tmp_path, path, message):
    with pytest.raises(InputError, match=message):
        write_video(tmp_path / path, ramp(2), fps=10)
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("fps", [0, -1, float("nan"), "fast", 1e6])
def test_bad_frame_rates_are_refused(tmp_path, fps):
    with pytest.raises(InputError, match="fps: expected"):
        write_video(tmp_path / "v.gif", ramp(2), fps=fps)


@pytest.mark.parametrize("name", ["v.mp4", "v.gif", "frames"])
def test_empty_frames_are_refused_and_write_nothing(tmp_path, name):
    with pytest.raises(InputError, match="expected at least one frame, found none"):
        write_video(tmp_path / name, [], fps=10)
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize(
    ("frames", "message"),
    [
        ([np.zeros((8, 8, 3), np.float64)], r"frames\[0\]: expected an \(H, W, 3\) uint8"),
        ([np.zeros((8, 8), np.uint8)], r"frames\[0\]: expected an \(H, W, 3\) uint8"),
        (
            [np.zeros((8, 8, 3), np.uint8), np.zeros((8, 6, 3), np.uint8)],
            r"frames\[1\]: expected an \(8, 8, 3\) uint8 image like the first",
        ),
    ],
)
def test_bad_frames_are_refused_and_write_nothing(tmp_path, frames, message):
    for name in ("v.gif", "frames"):
        with pytest.raises(InputError, match=message):
            write_video(tmp_path / name, frames, fps=10)
    assert os.listdir(tmp_path) == []


def test_mp4_needs_an_even_size(tmp_path):
    with pytest.raises(InputError, match="even width and height, found 63x48"):
        write_video(tmp_path / "v.mp4", ramp(2, (63, 48)), fps=10)
    assert os.listdir(tmp_path) == []


def test_the_writer_as_a_context_manager(tmp_path):
    with open_writer(tmp_path / "v.gif", fps=5) as out:
        for frame in ramp(3):
            out.write(frame)
        assert not (tmp_path / "v.gif").exists()  # not before the end
    with Image.open(tmp_path / "v.gif") as im:
        assert im.n_frames == 3
    with pytest.raises(ValueError), open_writer(tmp_path / "w.gif", fps=5) as out:
        out.write(next(ramp(1)))
        raise ValueError
    assert not (tmp_path / "w.gif").exists()


def test_output_kind_follows_the_suffix(tmp_path):
    assert output_kind("a.MP4") == "mp4"
    assert output_kind("a.gif") == "gif"
    assert output_kind("frames") == "png"
    (tmp_path / "shots.v2").mkdir()
    assert output_kind(tmp_path / "shots.v2") == "png"  # an existing folder, whatever its name


def test_frames_stream_memory_does_not_grow_with_their_number(tmp_path):
    def peak(n: int) -> int:
        tracemalloc.start()
        write_video(tmp_path / f"f{n}", moving_ball(n, (160, 120)), fps=10)
        _, top = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        return top

    peak(2)  # warm-up: kernels and caches
    few, many = peak(4), peak(40)
    frame_bytes = 160 * 120 * 3
    assert many < few + 4 * frame_bytes  # holding the 40 frames would take 40 frames more


def test_progress_bar_shows_on_request_and_stays_quiet_otherwise():
    stream = io.StringIO()
    bar = Progress(4, True, stream=stream, delay=0.0, label="rendering")
    for _ in range(4):
        bar.update()
    bar.close()
    text = stream.getvalue()
    assert "rendering 4/4" in text and "100%" in text and text.endswith("\n")
    quiet = io.StringIO()  # not a terminal: the default shows nothing
    bar = Progress(4, None, stream=quiet, delay=0.0)
    for _ in range(4):
        bar.update()
    bar.close()
    assert quiet.getvalue() == ""


def test_render_motion_writes_the_real_capture(tmp_path, data_dir):
    motion = ak.io.load_bvh(data_dir / "bvh" / "cmu_05_20_mb.bvh")
    out = render_motion(motion, tmp_path / "clip.gif", size=(64, 48), frames=slice(0, 48), fps=30)
    with Image.open(out) as im:
        assert im.n_frames == 12  # 48 frames at 120 fps are 0.4 s: 12 frames at 30 fps
        assert im.size == (64, 48)
        im.seek(0)
        first = np.asarray(im.convert("RGB")).astype(int)
    # The figure is in the picture: it differs from the empty setting somewhere in the middle.
    assert first.std() > 10
    with pytest.raises(InputError, match="selects no frame"):
        render_motion(motion, tmp_path / "none.gif", frames=slice(5000, None))
    with pytest.raises(InputError, match=r"found the suffix '\.avi'"):
        render_motion(motion, tmp_path / "x.avi")
    assert os.listdir(tmp_path) == ["clip.gif"]
