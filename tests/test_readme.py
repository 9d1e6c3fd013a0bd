"""The README's tour runs as written (the blocks that need no files)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

README = Path(__file__).resolve().parents[1] / "README.md"


def python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_the_curve_and_channel_tours_run():
    blocks = python_blocks()
    curves = next(b for b in blocks if "cubic_spline" in b)
    channels = next(b for b in blocks if "squash_stretch" in b)
    namespace: dict[str, object] = {}
    exec(compile(curves, "README.md (curves)", "exec"), namespace)
    exec(compile("import animkit as ak\n" + channels, "README.md (channels)", "exec"), namespace)
    c = namespace["c"]
    assert np.asarray(c(np.linspace(0, 3, 7))).shape == (7,)  # type: ignore[operator]
    stretch = namespace["stretch"]
    m = stretch.sample(np.linspace(0, 2, 9))  # type: ignore[attr-defined]
    np.testing.assert_allclose(np.linalg.det(m), 1.0, atol=1e-9)


def test_the_scene_graph_and_multiplane_tours_run():
    blocks = python_blocks()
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
