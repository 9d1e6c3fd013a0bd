"""Scene files written inline in the physics tests: parsed, or refused with their
problems."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

import animkit as ak
from animkit.io import SceneError, parse_scene


def scene_of(text: str, base: Path | str = ".") -> ak.io.Scene:
    """The scene of an indented YAML text (dedented), relative paths from ``base``."""
    return parse_scene(textwrap.dedent(text), base_dir=base)


def problems_of(text: str) -> list[str]:
    """The located problems of a scene text that must be refused."""
    with pytest.raises(SceneError) as info:
        scene_of(text)
    return [str(p) for p in info.value.problems]
