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
    assert "  Hips  [Hips.tx, Hips.ty, Hips.tz, Hips.rz, Hips.ry, Hips.rx]" in proc.stdout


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


# ------------------------------------------------------------ every command, every format
ROUNDED_BVH = """\
HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Chest
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 10 0
    }
  }
}
MOTION
Frames: 20
Frame Time: 0.0333330
"""


def rounded_bvh(folder: Path) -> Path:
    rows = [f"0 90 0 0 {2 * k} 0 {k} 0 0" for k in range(20)]
    path = folder / "rounded.bvh"
    path.write_text(ROUNDED_BVH + "\n".join(rows) + "\n")
    return path


def in_process(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    from animkit.cli import main

    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_render_writes_to_the_scene_s_render_output_without_o(tmp_path, capsys, monkeypatch):
    text = (SCENES / "bounce.yaml").read_text().replace("output: bounce.mp4", "output: out/")
    text = text.replace("size: [640, 360]", "size: [64, 36]")
    (tmp_path / "b.yaml").write_text(text)
    monkeypatch.chdir(tmp_path)
    code, _, err = in_process(capsys, "render", "b.yaml", "--frames", "0:2")
    assert code == 0, err
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "frame_000000.png",
        "frame_000001.png",
        "frame_000002.png",
    ]


def test_frames_are_inclusive_for_a_rounded_bvh_frame_time(tmp_path, capsys):
    path = rounded_bvh(tmp_path)
    out = tmp_path / "frames"
    code, _, err = in_process(
        capsys, "render", str(path), "-o", str(out), "--frames", "0:10", "--size", "32x24"
    )
    assert code == 0, err
    assert len(list(out.iterdir())) == 11


def test_render_info_and_plot_take_urdf_and_gltf(tmp_path, capsys):
    urdf = Path(__file__).parent / "io" / "scenes" / "arm.urdf"
    code, out, err = in_process(capsys, "info", str(urdf))
    assert code == 0, err
    assert "up axis: z, lengths in m" in out
    assert (
        "upper (revolute about (0, 1, 0))  [upper.ry (shoulder): [-1.5, 1.5] rad "
        "([-85.9, 85.9] deg)]" in out
    )
    code, _, err = in_process(
        capsys, "render", str(urdf), "-o", str(tmp_path / "u"), "--frames", "0:0", "--size", "32x24"
    )
    assert code == 0, err
    assert len(list((tmp_path / "u").iterdir())) == 1
    bvh = rounded_bvh(tmp_path)
    code, _, err = in_process(capsys, "convert", str(bvh), str(tmp_path / "r.glb"))
    assert code == 0, err
    code, out, err = in_process(capsys, "info", str(tmp_path / "r.glb"))
    assert code == 0, err
    assert "glTF animation" in out and "Chest" in out
    for source in (bvh, tmp_path / "r.glb"):
        png = tmp_path / f"{source.suffix[1:]}.png"
        code, _, err = in_process(capsys, "plot", str(source), "-o", str(png))
        assert code == 0, err
        with Image.open(png) as img:
            assert img.format == "PNG"


def test_info_lists_procedural_channels_and_render_output(capsys):
    code, out, err = in_process(capsys, "info", str(SCENES / "bounce.yaml"))
    assert code == 0, err
    assert (
        "objects/ball/position.y = radius + height * abs(sin(omega*t + theta0)) * exp(-k*t)" in out
    )
    assert "objects/ball/stretch: squash and stretch (strength 0.35" in out
    assert f"render.output: {SCENES / 'bounce.mp4'}" in out


def test_a_scene_warning_is_one_line_naming_the_place(tmp_path):
    (tmp_path / "w.yaml").write_text(
        "frame_range: [0, 2]\nobjects:\n  - name: b\n    shape: box\n    channels:\n"
        "      position: {value: [0, 1, 0]}\n      position.y: {expression: 't'}\n"
    )
    proc = run("info", "w.yaml", cwd=tmp_path)
    assert proc.returncode == 0
    assert proc.stderr == (
        "animkit: warning: w.yaml:7: objects[0].channels.position.y: overrides "
        "the y of position, which is bound too: the y values of position are not used (bind "
        "position alone, or its components one by one)\n"
    )
