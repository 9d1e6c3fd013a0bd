"""The command line: the main job, exit codes, one-line errors, nothing half-written."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from animkit._files import atomic_path
from animkit.errors import InputError
from tests.media import read_mp4


def run(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "animkit.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        check=False,
    )


def test_demo_curves_writes_a_real_picture(tmp_path):
    proc = run("demo", "curves", "-o", "c.png", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "wrote c.png" in proc.stdout
    with Image.open(tmp_path / "c.png") as img:
        assert img.format == "PNG"
        assert img.width > 800 and img.height > 800
        pixels = np.asarray(img.convert("RGB"), dtype=np.float64)
    # not blank: many distinct colours (curves, keys, handles, text)
    assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 200
    assert list(tmp_path.iterdir()) == [tmp_path / "c.png"]  # no temporary left behind


def test_demo_default_name_and_output(tmp_path):
    proc = run("demo", "--size", "64x48", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "luxo.mp4" in proc.stdout
    frames = read_mp4(tmp_path / "luxo.mp4")
    assert frames[0].shape == (48, 64, 3)
    assert len(frames) > 24


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["demo", "nope"], "unknown demo 'nope'; known demos: "),
        (["demo", "curves", "-o", "missing/c.png"], "the folder missing does not exist"),
        (["demo", "curves", "-o", "c.jpg"], "c.jpg: expected a .png output file"),
        (["demo", "-o", "c.jpg"], "c.jpg: expected an output ending in .mp4 or .gif"),
        (["demo", "--bogus"], "unrecognized arguments: --bogus"),
        (["frobnicate"], "invalid choice: 'frobnicate'"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, args, message):
    proc = run(*args, cwd=tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("animkit: error: ")
    assert message in lines[0]
    assert "Traceback" not in proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_debug_shows_the_traceback(tmp_path):
    proc = run("--debug", "demo", "nope", cwd=tmp_path)
    assert proc.returncode == 2
    assert "Traceback" in proc.stderr


def test_version(tmp_path):
    proc = run("--version", cwd=tmp_path)
    assert proc.returncode == 0
    assert proc.stdout.startswith("animkit ")


def test_atomic_path_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "out.png"
    target.write_bytes(b"old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_bytes(b"half")
        raise RuntimeError("disk full")
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.png"]
    with atomic_path(target) as tmp:
        tmp.write_bytes(b"new")
    assert target.read_bytes() == b"new"
    with pytest.raises(InputError, match="does not exist"), atomic_path(tmp_path / "a" / "b.png"):
        pass


def test_render_a_bvh_to_mp4(tmp_path, data_dir):
    bvh = data_dir / "bvh" / "cmu_05_20_mb.bvh"
    proc = run(
        "render", str(bvh), "-o", "walk.mp4", "--size", "96x64", "--frames", "0:11", cwd=tmp_path
    )
    assert proc.returncode == 0, proc.stderr
    frames = np.stack(read_mp4(tmp_path / "walk.mp4"))
    assert frames.shape[1:3] == (64, 96)
    assert frames.shape[0] >= 1
    assert frames.std() > 5  # a figure and a floor, not a flat colour


def test_info_lists_joints_and_frames(tmp_path, data_dir):
    proc = run("info", str(data_dir / "bvh" / "cmu_05_20_mb.bvh"), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "frames: 1096 at 120 fps" in proc.stdout
    assert "joints: 38, parameters: 96" in proc.stdout
    assert "  Hips  [Hips.tx, Hips.ty, Hips.tz, Hips.z, Hips.y, Hips.x]" in proc.stdout


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["info", "missing.bvh"], "missing.bvh: No such file or directory"),
        (["info", "notes.txt"], "notes.txt: expected a scene (.yaml, .yml, .json), .bvh, .glb,"),
        (["render", "x.bvh", "-o", "o.mp4", "--size", "64x"], "--size: expected WIDTHxHEIGHT"),
        (["render", "x.bvh", "-o", "o.mp4", "--frames", "5:2"], "--frames: expected 0 <= FIRST"),
        (["render", "x.bvh", "-o", "o.mp4", "--frames", "a:b"], "--frames: expected FIRST:LAST"),
        (["render", "x.bvh"], "x.bvh: give -o OUT (.mp4, .gif or a folder of PNGs)"),
        (["plot", "x.urdf", "-o", "x.png"], "x.urdf: expected a scene (.yaml, .yml, .json), .bvh"),
    ],
)
def test_render_and_info_refuse_bad_input(tmp_path, args, message):
    proc = run(*args, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_convert_bvh_to_glb_and_back(tmp_path, data_dir):
    bvh = data_dir / "bvh" / "cmu_05_20_mb.bvh"
    proc = run("convert", str(bvh), "walk.glb", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "walk.glb").read_bytes()[:4] == b"glTF"
    proc = run("convert", "walk.glb", "back.bvh", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    import animkit as ak

    original = ak.io.load_bvh(bvh).positions()
    back = ak.io.load_bvh(tmp_path / "back.bvh").positions()
    np.testing.assert_allclose(back, original, atol=1e-3)


def test_convert_refuses_unknown_pairs(tmp_path, data_dir):
    proc = run("convert", str(data_dir / "bvh" / "cmu_05_20_mb.bvh"), "out.txt", cwd=tmp_path)
    assert proc.returncode == 2
    assert "cannot convert .bvh to .txt" in proc.stderr
    assert list(tmp_path.iterdir()) == []


SCENES = Path(__file__).resolve().parents[1] / "examples" / "scenes"


def test_render_a_scene_to_gif(tmp_path):
    proc = run(
        "render",
        str(SCENES / "bounce.yaml"),
        "-o",
        "b.gif",
        "--size",
        "80x60",
        "--frames",
        "0:5",
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    with Image.open(tmp_path / "b.gif") as img:
        assert img.size == (80, 60)
        assert img.n_frames == 6


def test_render_a_scene_to_png_folder_matches_the_library(tmp_path):
    import animkit as ak
    from animkit.render.scene import scene_frames

    proc = run(
        "render",
        str(SCENES / "reach.json"),
        "-o",
        "frames",
        "--size",
        "64x48",
        "--frames",
        "3:4",
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    files = sorted((tmp_path / "frames").iterdir())
    assert len(files) == 2
    scene = ak.io.load_scene(SCENES / "reach.json")
    drawables, _, _ = scene_frames(scene, scene.times[3:5])
    kinds = [sorted(type(d).__name__ for d in frame) for frame in drawables]
    assert kinds == [["Mesh", "SkeletonPose"]] * 2
    with Image.open(files[0]) as img:
        assert img.size == (64, 48)


def test_plot_info_and_schema_of_a_scene(tmp_path):
    proc = run("plot", str(SCENES / "bounce.yaml"), "-o", "p.png", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    with Image.open(tmp_path / "p.png") as img:
        assert img.format == "PNG"
    proc = run("info", str(SCENES / "reach.json"), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "frames: 0..72 at 24 fps (73 frames)" in proc.stdout
    assert "skeleton arm (joints): 5 joints, 4 parameters" in proc.stdout
    proc = run("schema", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    import json

    schema = json.loads(proc.stdout)
    assert "objects" in schema["properties"]


def test_a_bad_scene_renders_nothing(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("fps: 24\nframe_range: [0, 10]\nobjects:\n  - name: ball\n    shape: donut\n")
    proc = run("render", str(bad), "-o", "out.mp4", cwd=tmp_path)
    assert proc.returncode == 2
    assert "bad.yaml:5: objects[0].shape" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]


def test_help_shows_examples(tmp_path):
    proc = run("--help", cwd=tmp_path)
    assert proc.returncode == 0
    assert "examples:" in proc.stdout
    assert "animkit demo" in proc.stdout
    for command in ("demo", "render", "plot", "convert", "view", "info", "schema"):
        assert command in proc.stdout
