"""``animkit solve``: the scene's spacetime problem solved, the motion written and read back."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import numpy as np
import pytest

import animkit as ak
from animkit.cli import main

JUMP = """\
fps: 30
spacetime:
  character: luxo
  duration: 1.0
  samples: 16
  jump: {distance: 0.4}
"""

EXPLICIT = """\
fps: 30
spacetime:
  character: luxo
  samples: 16
  free_timing: true
  start:
    pose: {lower.angle: 0.45, upper.angle: -1.1, head.angle: 1.0}
    velocity: 0
    position: {joint: base, at: [0, 0, 0], axes: x}
  land:
    pose: {lower.angle: 0.45, upper.angle: -1.1, head.angle: 1.0}
    velocity: 0
    position: {joint: base, at: [0.4, 0, 0], axes: x}
  contacts:
    - {joint: base, points: [[-0.1, 0, 0], [0.1, 0, 0]], during: [0, 0.35]}
    - {joint: base, points: [[-0.1, 0, 0], [0.1, 0, 0]], during: [0.7, 1.0]}
  free: [[0.35, 0.7]]
  objective: {effort: 1, smoothness: 0.001}
"""


def run(*args: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(args))
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def solved(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str, str]:
    folder = tmp_path_factory.mktemp("solve")
    scene = folder / "jump.yaml"
    scene.write_text(EXPLICIT)
    out = folder / "jumped.yaml"
    code, stdout, stderr = run("solve", str(scene), "-o", str(out))
    assert code == 0, stderr
    return out, stdout, stderr


def test_the_written_scene_lands_on_the_mark(solved: tuple[Path, str, str]) -> None:
    out, _, _ = solved
    scene = ak.io.load_scene(out)
    assert scene.spacetime is None and "luxo" in scene.skeletons
    motion = scene.motion("luxo")
    sk = motion.skeleton
    x = motion.params[:, sk.param_index("base.tx")]
    z = motion.params[:, sk.param_index("base.tz")]
    assert abs(x[0]) < 1e-3 and abs(x[-1] - 0.4) < 1e-3  # start and landing marks, 1 mm
    assert abs(z[0]) < 1e-6 and abs(z[-1]) < 1e-6 and z.max() > 0.02  # on the ground, flies
    hinges = [sk.param_index(n) for n in ("lower.angle", "upper.angle", "head.angle")]
    np.testing.assert_allclose(motion.params[-1, hinges], [0.45, -1.1, 1.0], atol=1e-6)
    # the lamp stands in the scene y up: its base on the ground, its head above
    world = scene.joint_to_world("luxo", motion.params)
    assert abs(world[0, 0, 1, 3]) < 1e-6 and (world[:, 3, 1, 3] > 0.1).all()


def test_a_progress_line_per_iteration(solved: tuple[Path, str, str]) -> None:
    _, stdout, stderr = solved
    lines = stderr.splitlines()
    assert lines and all(line.startswith("solve: iteration") for line in lines)
    iterations = int(stdout.split("solved in ")[1].split()[0])
    assert iterations <= len(lines) <= iterations + 2  # iteration 0 of each stage, too
    assert "violation" in lines[-1] and "kkt" in lines[-1]


def test_bvh_and_gltf_outputs_load_back(tmp_path: Path) -> None:
    scene = tmp_path / "jump.yaml"
    scene.write_text(JUMP)
    code, _, err = run("solve", str(scene), "-o", str(tmp_path / "jump.bvh"), "--quiet")
    assert code == 0 and err == ""
    motion = ak.io.load_bvh(tmp_path / "jump.bvh")
    x = motion.params[:, motion.skeleton.param_index("base.tx")]
    assert motion.num_frames == 31 and abs(x[-1] - 0.4) < 1e-3 and abs(x[0]) < 1e-3
    code, _, err = run("solve", str(scene), "-o", str(tmp_path / "jump.glb"), "--quiet")
    assert code == 0, err
    anim = ak.io.load_gltf(tmp_path / "jump.glb").motion(30.0)
    assert anim.num_frames >= 30


@pytest.mark.parametrize(
    ("text", "args", "message"),
    [
        ("fps: 30\nframe_range: [0, 10]\n", (), "no spacetime section"),
        (JUMP, ("-o", "x.txt"), "expected a .yaml, .yml, .json, .glb, .gltf or .bvh output"),
        (EXPLICIT.replace("character: luxo", "character: luxor"), (),
         "jump.yaml:3: spacetime.character: unknown character 'luxor'"),
        (JUMP.replace("samples: 16", "samples: 2"), (), "jump.yaml:5: spacetime.samples"),
        (EXPLICIT.replace("during: [0.7, 1.0]", "during: [0.8, 1.0]"), (),
         "spacetime: Problem phases: (0.7, 0.8) s is neither"),
        (EXPLICIT.replace("joint: base, points", "joint: bass, points", 1), (),
         "jump.yaml:15: spacetime.contacts[0].joint: unknown joint 'bass'"),
        (EXPLICIT.replace("upper.angle: -1.1, head", "uper.angle: -1.1, head"), (),
         "jump.yaml:7: spacetime.start.pose.uper.angle: unknown parameter"),
        (JUMP + "  contacts: [{joint: base, points: [[0, 0, 0]], during: [0, 1]}]\n", (),
         "spacetime.jump: jump gives the contact and free phases"),
    ],
)  # fmt: skip
def test_bad_input_exits_2_with_one_located_line(
    tmp_path: Path, text: str, args: tuple[str, ...], message: str
) -> None:
    scene = tmp_path / "jump.yaml"
    scene.write_text(text)
    out = tmp_path / "out.yaml"
    code, _, stderr = run("solve", str(scene), "-o", str(out), *args)
    assert code == 2, stderr
    assert message in stderr and "Traceback" not in stderr
    assert stderr.startswith("animkit: error:")
    assert not out.exists() and not (tmp_path / "x.txt").exists()


def test_not_converging_writes_nothing(tmp_path: Path) -> None:
    scene = tmp_path / "jump.yaml"
    scene.write_text(JUMP + "  max_iterations: 3\n")
    out = tmp_path / "out.bvh"
    code, _, stderr = run("solve", str(scene), "-o", str(out))
    assert code == 1 and "did not converge in" in stderr and "Traceback" not in stderr
    assert sum(line.startswith("solve: iteration") for line in stderr.splitlines()) >= 3
    assert not out.exists() and list(tmp_path.iterdir()) == [scene]


def test_a_planar_scene_skeleton_with_physics_bodies_is_a_character(tmp_path: Path) -> None:
    bvh = Path(__file__).parent / "io" / "scenes" / "planar_lamp.bvh"
    (tmp_path / "lamp.bvh").write_bytes(bvh.read_bytes())
    text = (
        EXPLICIT.replace("character: luxo", "character: lamp")
        .replace(".angle", ".y")
        .replace("[0.4, 0, 0]", "[0.3, 0, 0]")
    )
    text += """\
skeletons:
  - {name: lamp, bvh: lamp.bvh, up_axis: z, motion: false}
physics:
  skeletons:
    - name: lamp
      simulate: false
      bodies:
        base: {mass: 0.5, com: [0, 0, 0.02], inertia: [0.0005, 0.0017, 0.0017]}
        lower: {mass: 0.25, com: [0, 0, 0.125], inertia: [0.0013, 0.0013, 0.0001]}
        upper: {mass: 0.25, com: [0, 0, 0.125], inertia: [0.0013, 0.0013, 0.0001]}
        head: {mass: 0.3, com: [0.06, 0, 0], inertia: [0.0002, 0.00036, 0.0002]}
"""
    scene = tmp_path / "jump.yaml"
    scene.write_text(text)
    out = tmp_path / "out" / "jumped.yaml"
    out.parent.mkdir()
    code, _, stderr = run("solve", str(scene), "-o", str(out), "--quiet")
    assert code == 0, stderr
    solved = ak.io.load_scene(out)  # the BVH reference rewritten relative to out's folder
    assert solved.skeletons["lamp"].source == "bvh"
    motion = solved.motion("lamp")
    x = motion.params[:, motion.skeleton.param_index("base.tx")]
    assert abs(x[0]) < 1e-3 and abs(x[-1] - 0.3) < 1e-3
    np.testing.assert_allclose(motion.params[-1, 3:], [0.45, -1.1, 1.0], atol=1e-6)
    # without bodies it is refused, at the character
    bare = tmp_path / "bare.yaml"
    bare.write_text(text.split("physics:")[0])
    code, _, stderr = run("solve", str(bare), "-o", str(tmp_path / "x.yaml"))
    assert code == 2 and "bare.yaml:3: spacetime.character: skeleton 'lamp' has no bodies" in stderr


def test_info_describes_the_problem_without_solving_it(tmp_path: Path) -> None:
    scene = tmp_path / "jump.yaml"
    scene.write_text(EXPLICIT)
    code, out, _ = run("info", str(scene))
    assert code == 0
    assert (
        "spacetime: luxo, 1 s, 16 samples; 0-0.35 s contact, 0.35-0.7 s free, 0.7-1 s contact"
        in out
    )
