"""The README's tour runs exactly as printed, from the repository root."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


def python_blocks(path: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", path.read_text(), flags=re.S)


@pytest.fixture
def repository_copy(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """The working directory the README assumes, with its files, writable elsewhere."""
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_every_python_block_of_the_readme_runs_as_printed(repository_copy: Path) -> None:
    blocks = python_blocks(README)
    assert len(blocks) >= 3
    namespace: dict[str, object] = {}
    for k, block in enumerate(blocks):  # in order, one session, nothing added
        exec(compile(block, f"README.md (python block {k + 1})", "exec"), namespace)
    c = namespace["c"]
    assert np.asarray(c(np.linspace(0, 3, 7))).shape == (7,)  # type: ignore[operator]
    stretch = namespace["stretch"]
    m = stretch.sample(np.linspace(0, 2, 9))  # type: ignore[attr-defined]
    np.testing.assert_allclose(np.linalg.det(m), 1.0, atol=1e-9)
    motion = namespace["motion"]
    assert namespace["first"].num_frames == 25  # type: ignore[attr-defined]
    assert namespace["between"].shape == (2, motion.skeleton.dof)  # type: ignore[attr-defined]
    assert namespace["J"].shape == (6, namespace["sk"].dof)  # type: ignore[attr-defined]
    assert (repository_copy / "out.bvh").is_file() and (repository_copy / "walk.glb").is_file()


def test_the_example_scenes_readme_runs_as_printed(repository_copy: Path) -> None:
    (block,) = python_blocks(ROOT / "examples" / "scenes" / "README.md")
    exec(compile(block, "examples/scenes/README.md", "exec"), {})
    assert (repository_copy / "my_bounce.yaml").is_file()


def test_the_scene_graph_and_multiplane_tours_run():
    blocks = python_blocks(ROOT / "README.md")
    graph = next(b for b in blocks if "SceneGraph" in b)
    layers = next(b for b in blocks if "layer_planes" in b)
    namespace: dict[str, object] = {}
    prelude = "import numpy as np\nimport animkit as ak\n"
    exec(compile(prelude + graph, "README.md (scene graph)", "exec"), namespace)
    world = namespace["node_to_world"]
    assert world["lamp"].shape == (49, 4, 4)  # type: ignore[index]
    np.testing.assert_allclose(world["lamp"], world["car"])  # type: ignore[index]
    exec(compile(prelude + layers, "README.md (multiplane)", "exec"), namespace)
    images = list(namespace["frames"])  # type: ignore[call-overload]
    assert len(images) == 3 and images[0].shape == (90, 160, 3)
