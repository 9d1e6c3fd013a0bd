"""A scene with many problems stops building after ``MAX_PROBLEMS`` of them (seed 47 scene
#11491: 3,000 copies of the bounce ball, one of them broken and all named alike, built every
copy to report 2,999 duplicate names: 2.9 s of CPU)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
import yaml

from animkit.io import load_scene
from animkit.io.scenefile import objects as scene_objects
from animkit.io.scenefile.build import MAX_PROBLEMS
from animkit.io.scenefile.settings import SceneError

ROOT = Path(__file__).resolve().parents[2]


def _alike(tmp_path: Path, n: int) -> Path:
    """examples/scenes/bounce.yaml with its ball copied ``n`` times under one name."""
    doc = yaml.safe_load((ROOT / "examples/scenes/bounce.yaml").read_text())
    doc["objects"] = [doc["objects"][0]] * n
    path = tmp_path / f"alike{n}.json"
    path.write_text(json.dumps(doc, indent=1))
    return path


def _built(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    built: list[int] = []
    original = scene_objects.ObjectSection.scene_object

    def counted(self: Any, i: int, *args: Any) -> Any:
        built.append(i)
        return original(self, i, *args)

    monkeypatch.setattr(scene_objects.ObjectSection, "scene_object", counted)
    return built


def test_a_file_of_many_broken_copies_stops_after_max_problems(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = _alike(tmp_path, 3 * MAX_PROBLEMS)
    built = _built(monkeypatch)
    with pytest.raises(SceneError) as e:
        load_scene(path)
    problems = e.value.problems
    assert len(problems) == MAX_PROBLEMS + 1
    assert all("duplicate object name 'ball'" in p.message for p in problems[:-1])
    assert problems[-1].message.startswith(f"stopped after {MAX_PROBLEMS} problems")
    assert [p.path for p in problems[:3]] == [
        "objects[1].name",
        "objects[2].name",
        "objects[3].name",
    ]
    assert all(p.line is not None and p.line > 1 for p in problems[:-1])  # each one located
    assert len(built) == MAX_PROBLEMS + 1  # not the 300 copies


def test_fewer_problems_are_all_reported_and_every_object_is_built(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    n = MAX_PROBLEMS // 2
    path = _alike(tmp_path, n)
    built = _built(monkeypatch)
    with pytest.raises(SceneError) as e:
        load_scene(path)
    assert len(e.value.problems) == n - 1
    assert not any("stopped after" in p.message for p in e.value.problems)
    assert built == list(range(n))
