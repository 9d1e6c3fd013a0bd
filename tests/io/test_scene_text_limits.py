"""Scene text past the readers' limits: huge integers, deep nesting, a render too large.

Each is refused with the file, the line and the field path (``file:line: path: ...``)."""

from __future__ import annotations

from pathlib import Path

import pytest

from animkit.io import SceneError, load_scene


def load_error(path: Path) -> str:
    with pytest.raises(SceneError) as info:
        load_scene(path)
    return str(info.value)


@pytest.mark.parametrize("digits", [31, 400, 5000, 100_000])
def test_json_integers_of_many_digits_are_refused_at_their_place(
    tmp_path: Path, digits: int
) -> None:
    path = tmp_path / "big.json"
    path.write_text('{"fps": 24,\n "frame_range": [0,\n  ' + "7" * digits + "]}")
    assert load_error(path) == f"{path}:3: frame_range[1]: number too large: {digits} digits"


def test_yaml_integers_of_many_digits_are_refused_at_their_place(tmp_path: Path) -> None:
    path = tmp_path / "big.yaml"
    path.write_text("fps: 24\nframe_range: [0, " + "7" * 5000 + "]\n")
    assert load_error(path).startswith(f"{path}:2: frame_range[1]: number too large: 5000 digits")


def test_thirty_digits_are_still_a_number(tmp_path: Path) -> None:
    path = tmp_path / "ok.json"
    path.write_text('{"fps": 24, "frame_range": [0, 1' + "0" * 29 + "]}")
    message = load_error(path)
    assert "frames: at most 1000000" in message and "number too large" not in message


@pytest.mark.parametrize("depth", [65, 100_000])
def test_deep_json_is_refused_with_a_line(tmp_path: Path, depth: int) -> None:
    path = tmp_path / "deep.json"
    path.write_text('{"fps": 24, "x": ' + "[" * depth + "]" * depth + "}")
    assert load_error(path) == f"{path}:1: nested too deeply (more than 64 levels)"


@pytest.mark.parametrize(
    ("size", "supersample", "samples"),
    [
        ("[16384, 16384]", 4, 4294967296),
        ("[8000, 8000]", 1, 64000000),
        ("[8192, 4096]", 2, 134217728),
    ],
)
def test_a_render_too_large_names_render_size(
    tmp_path: Path, size: str, supersample: int, samples: int
) -> None:
    path = tmp_path / "big.yaml"
    path.write_text(
        f"fps: 24\nframe_range: [0, 1]\nrender:\n  supersample: {supersample}\n  size: {size}\n"
    )
    if samples <= 64_000_000:
        assert load_scene(path).render.size == tuple(int(v) for v in size[1:-1].split(","))
        return
    w, h = (int(v) for v in size[1:-1].split(","))
    assert load_error(path) == (
        f"{path}:5: render.size: {w}x{h} pixels at supersample {supersample} is {samples} "
        "samples a frame: at most 64000000 (lower render.size or render.supersample)"
    )


@pytest.mark.parametrize("seconds", ["416667.0", "1.0e+300"])
def test_an_implied_frame_range_is_held_to_the_explicit_limit(tmp_path: Path, seconds: str) -> None:
    """A key far away implies a frame range: refused as an explicit one would be, before
    anything is sampled (the explicit limit is 1,000,000 frames)."""
    path = tmp_path / "far.yaml"
    path.write_text(
        "fps: 24\nobjects:\n  - name: ball\n    shape: sphere\n    channels:\n"
        "      position.y:\n        keys:\n          - {time: 0, value: 0}\n"
        f"          - {{time: {seconds}, value: 1}}\n"
    )
    message = load_error(path)
    assert "frame_range" in message and "at most 1000000" in message


def test_an_implied_frame_range_within_the_limit_loads(tmp_path: Path) -> None:
    path = tmp_path / "near.yaml"
    path.write_text(
        "fps: 24\nobjects:\n  - name: ball\n    shape: sphere\n    channels:\n"
        "      position.y:\n        keys:\n          - {time: 0, value: 0}\n"
        "          - {time: 2.0, value: 1}\n"
    )
    assert load_scene(path).frame_range == (0, 48)
