"""Hostile glTF files: nothing outside the file's folder is opened, every refusal is located,
and no input costs unbounded time or memory.

The URI tests load from a sandbox folder with a decoy outside it that holds exactly the
bytes the buffer needs (so a refusal cannot come from the content), while an audit hook
records every file the process opens: each case is refused with ``walk.gltf:
buffers[0].uri: ...`` and no opened path lies outside the sandbox.
"""

from __future__ import annotations

import base64
import json
import os
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from animkit.errors import AnimkitError, FileFormatError, InputError
from animkit.io import load_bvh, save_gltf
from animkit.io._gltf_files import MAX_FRAMES, MAX_VALUES
from animkit.io.conversion import convert
from animkit.io.gltf import load_gltf
from animkit.skeleton import Motion

_OPENED: list[str] | None = None


def _audit(event: str, args: tuple[Any, ...]) -> None:
    if _OPENED is not None and event == "open" and isinstance(args[0], str | bytes | os.PathLike):
        _OPENED.append(os.fsdecode(args[0]))


sys.addaudithook(_audit)


@pytest.fixture
def opened() -> Iterator[list[str]]:
    """Every path opened while the test runs (builtins.open, os.open, io.open)."""
    global _OPENED
    _OPENED = []
    try:
        yield _OPENED
    finally:
        _OPENED = None


def _doc(
    times: list[float], values: np.ndarray, *, name: str = "n"
) -> tuple[dict[str, Any], bytes]:
    """One node with a LINEAR translation track; (JSON document, its buffer)."""
    t = np.asarray(times, dtype=np.float32)
    v = np.asarray(values, dtype=np.float32).reshape(-1, 3)
    data = t.tobytes() + v.tobytes()
    doc: dict[str, Any] = {
        "asset": {"version": "2.0"},
        "nodes": [{"name": name}],
        "buffers": [{"byteLength": len(data)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": t.nbytes},
            {"buffer": 0, "byteOffset": t.nbytes, "byteLength": v.nbytes},
        ],
        "accessors": [
            {
                "bufferView": 0,
                "componentType": 5126,
                "count": len(t),
                "type": "SCALAR",
                "min": [float(t.min())],
                "max": [float(t.max())],
            },
            {"bufferView": 1, "componentType": 5126, "count": len(v), "type": "VEC3"},
        ],
        "animations": [
            {
                "name": "a",
                "samplers": [{"input": 0, "output": 1, "interpolation": "LINEAR"}],
                "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}],
            }
        ],
    }
    return doc, data


def _embedded(doc: dict[str, Any], data: bytes) -> dict[str, Any]:
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(
        data
    ).decode("ascii")
    return doc


@pytest.fixture
def sandbox(tmp_path: Path) -> tuple[Path, dict[str, Any], bytes]:
    """``tmp/sandbox/walk.gltf`` reading ``walk.bin``; the decoy ``tmp/secret.bin`` (the
    same bytes) outside the sandbox. Yields (sandbox, document, buffer)."""
    folder = tmp_path / "sandbox"
    folder.mkdir()
    doc, data = _doc([0.0, 0.5, 1.0], np.arange(9.0))
    (folder / "walk.bin").write_bytes(data)
    (tmp_path / "secret.bin").write_bytes(data)
    return folder, doc, data


def _load_with_uri(folder: Path, doc: dict[str, Any], uri: str) -> Any:
    doc = json.loads(json.dumps(doc))
    doc["buffers"][0]["uri"] = uri
    (folder / "walk.gltf").write_text(json.dumps(doc))
    return load_gltf(folder / "walk.gltf")


def _inside(paths: list[str], folder: Path) -> list[str]:
    root = folder.resolve()
    python = [Path(p).resolve() for p in (sys.prefix, sys.base_prefix, *sys.path) if p]
    outside = []
    for p in paths:
        resolved = Path(p).resolve()
        if resolved.is_relative_to(root) or resolved.suffix in (".py", ".pyc", ".so"):
            continue
        if any(resolved.is_relative_to(d) for d in python) and not str(resolved).startswith(
            str(folder.parent)
        ):
            continue
        outside.append(p)
    return outside


def test_a_good_external_buffer_is_read(
    sandbox: tuple[Path, dict[str, Any], bytes], opened: list[str]
) -> None:
    folder, doc, _ = sandbox
    (folder / "alias.bin").symlink_to("walk.bin")  # a symlink that stays in the folder
    for uri in ("walk.bin", "alias.bin", "./walk.bin", "wa%6Ck.bin"):
        motion = _load_with_uri(folder, doc, uri).motion(fps=2)
        np.testing.assert_allclose(motion.params[-1], [6, 7, 8])
    assert not _inside(opened, folder)
    assert str(folder / "walk.bin") in opened or str((folder / "walk.bin").resolve()) in opened


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda f: str(f.parent / "secret.bin"), "an absolute path"),
        (lambda f: "../secret.bin", "'..' leads out"),
        (lambda f: "sub/../../secret.bin", "'..' leads out"),
        (lambda f: "%2e%2e/secret.bin", "'..' leads out"),
        (lambda f: "..%5Csecret.bin", "'..' leads out"),
        (lambda f: "/dev/zero", "an absolute path"),
        (lambda f: "/dev/urandom", "an absolute path"),
        (lambda f: "file:///etc/passwd", "only data: URIs and file names"),
        (lambda f: "http://example.com/walk.bin", "only data: URIs and file names"),
        (lambda f: "walk%00.bin", "NUL character"),
        (lambda f: "walk\x00.bin", "NUL character"),
        (lambda f: "", "empty string"),
        (lambda f: (f / "out.bin").symlink_to(f.parent / "secret.bin") or "out.bin", "leads out"),
        (lambda f: (f / "zero.bin").symlink_to("/dev/zero") or "zero.bin", "leads out"),
        (lambda f: (f / "up").symlink_to(f.parent) or "up/secret.bin", "leads out"),
        (lambda f: os.mkfifo(f / "pipe.bin") or "pipe.bin", "a FIFO"),
        (lambda f: (f / "dir.bin").mkdir() or "dir.bin", "a folder"),
        (lambda f: "missing.bin", "not found"),
    ],
)
def test_buffer_uris_never_leave_the_folder(
    sandbox: tuple[Path, dict[str, Any], bytes], opened: list[str], make: Any, message: str
) -> None:
    folder, doc, _ = sandbox
    uri = make(folder)
    with pytest.raises(FileFormatError) as refused:
        _load_with_uri(folder, doc, uri)
    text = str(refused.value)
    assert text.startswith(f"{folder / 'walk.gltf'}: buffers[0].uri: "), text
    assert message in text, text
    assert "\n" not in text
    assert not _inside(opened, folder), opened


def test_image_uris_are_held_to_the_folder_too(sandbox: tuple[Path, dict[str, Any], bytes]) -> None:
    folder, doc, data = sandbox
    doc = _embedded(doc, data)
    doc["images"] = [{"uri": "texture.png"}]  # missing: images are never read, no error
    (folder / "walk.gltf").write_text(json.dumps(doc))
    load_gltf(folder / "walk.gltf")
    for uri, message in (("../secret.png", "'..'"), ("/etc/passwd", "absolute")):
        doc["images"] = [{"uri": "texture.png"}, {"uri": uri}]
        (folder / "walk.gltf").write_text(json.dumps(doc))
        with pytest.raises(FileFormatError, match=rf"walk\.gltf: images\[1\]\.uri: .*{message}"):
            load_gltf(folder / "walk.gltf")


def test_the_file_itself_must_be_a_regular_file(tmp_path: Path) -> None:
    os.mkfifo(tmp_path / "pipe.gltf")
    with pytest.raises(FileFormatError, match=r"pipe\.gltf: the file is a FIFO"):
        load_gltf(tmp_path / "pipe.gltf")  # refused before it is opened: never blocks
    with pytest.raises(FileFormatError, match=r"/dev/zero: the file is a device"):
        load_gltf("/dev/zero")
    (tmp_path / "dir.glb").mkdir()
    with pytest.raises(FileFormatError, match=r"dir\.glb: the file is a folder"):
        load_gltf(tmp_path / "dir.glb")


def test_data_uris_are_bounded_by_byte_length(tmp_path: Path) -> None:
    doc, data = _doc([0.0, 1.0], np.arange(6.0))
    _embedded(doc, data)
    path = tmp_path / "d.gltf"
    doc["buffers"][0]["byteLength"] = len(data) + 1
    path.write_text(json.dumps(doc))
    with pytest.raises(FileFormatError, match=r"buffers\[0\]\.byteLength: says \d+ bytes"):
        load_gltf(path)
    doc["buffers"][0]["byteLength"] = 10**15
    path.write_text(json.dumps(doc))
    with pytest.raises(FileFormatError, match=r"buffers\[0\]\.byteLength: .* more than the limit"):
        load_gltf(path)
    # what lies past byteLength is not decoded (here: not even base64)
    doc["buffers"][0]["byteLength"] = len(data)
    doc["buffers"][0]["uri"] += "!!not base64!!" * 1000
    path.write_text(json.dumps(doc))
    assert load_gltf(path).motion(fps=1).num_frames == 2


# ------------------------------------------------------------------------------ JSON
@pytest.mark.parametrize(
    ("patch", "message"),
    [
        (
            lambda t: t.replace(
                '"name": "n"', '"name": "n", "extras": ' + "[" * 100_000 + "]" * 100_000
            ),
            r"d\.gltf: line 1: arrays and objects nested more than 256 deep",
        ),
        (
            lambda t: t.replace('"count": 2,', '"count": 1' + "0" * 5000 + ","),
            r"d\.gltf: line 1: an integer of 5001 digits",
        ),
        (
            lambda t: t.replace('"name": "n"', '"name": "n", "translation": [1e999, 0, 0]'),
            r"d\.gltf: line 1: the number 1e999 is out of range",
        ),
        (
            lambda t: t.replace('"name": "n"', '"name": "n", "translation": [NaN, 0, 0]'),
            r"d\.gltf: line 1: NaN is not a JSON number",
        ),
        (
            lambda t: t.replace('"name": "n"', '"name": "n", "translation": [-Infinity, 0, 0]'),
            r"d\.gltf: line 1: -Infinity is not a JSON number",
        ),
        (
            lambda t: t.replace('"name": "n"', '"name": "n", "translation": [1, 0, 0],'),
            r"d\.gltf: not valid JSON \(line 1",
        ),
    ],
)
def test_hostile_json_is_refused_with_its_line(tmp_path: Path, patch: Any, message: str) -> None:
    doc, data = _doc([0.0, 1.0], np.arange(6.0))
    text = patch(json.dumps(_embedded(doc, data)))
    (tmp_path / "d.gltf").write_text(text)
    with pytest.raises(FileFormatError, match=message):
        load_gltf(tmp_path / "d.gltf")


def test_a_huge_number_inside_a_string_is_no_error(tmp_path: Path) -> None:
    doc, data = _doc([0.0, 1.0], np.arange(6.0), name="1" + "0" * 5000 + " [[[[ 1e999 NaN")
    (tmp_path / "d.gltf").write_text(json.dumps(_embedded(doc, data)))
    assert load_gltf(tmp_path / "d.gltf").node_names[0].startswith("10000")


# ---------------------------------------------------------------------- denial of service
def test_key_times_that_fan_out_are_refused_before_sampling(tmp_path: Path) -> None:
    doc, data = _doc([0.0, 1e7], np.arange(6.0))
    (tmp_path / "d.gltf").write_text(json.dumps(_embedded(doc, data)))
    anim = load_gltf(tmp_path / "d.gltf")  # the curves are exact: loading costs nothing
    with pytest.raises(
        InputError, match=rf"d\.gltf: .* more than the limit of {MAX_FRAMES} frames"
    ):
        anim.motion()
    with pytest.raises(InputError, match=rf"more than the limit of {MAX_FRAMES} frames"):
        anim.motion(fps=1e6)
    assert anim.motion(fps=0.01).num_frames == 100_001
    # a frame time from the file's own extras: tiny, huge, or not a number
    for frame_time in (1e-300, 5e-324, -1.0, 0.0, 1e308, "x"):
        doc, data = _doc([0.0, 10.0], np.arange(6.0))
        doc["animations"][0]["extras"] = {"animkit": {"frame_time": frame_time}}
        (tmp_path / "e.gltf").write_text(json.dumps(_embedded(doc, data)))
        try:
            motion = load_gltf(tmp_path / "e.gltf").motion()
        except InputError as exc:
            assert "more than the limit" in str(exc), exc
        else:
            assert 1 <= motion.num_frames <= MAX_FRAMES and motion.frame_time > 0


def test_accessor_counts_are_bounded_before_allocating(tmp_path: Path) -> None:
    doc, data = _doc([0.0, 1.0], np.arange(6.0))
    _embedded(doc, data)
    doc["accessors"][1] = {"componentType": 5126, "count": 10**12, "type": "VEC3"}  # zeros
    (tmp_path / "d.gltf").write_text(json.dumps(doc))
    with pytest.raises(
        FileFormatError,
        match=rf"accessors\[1\]\.count: 1000000000000 VEC3 elements: .* limit of {MAX_VALUES}",
    ):
        load_gltf(tmp_path / "d.gltf")
    doc["accessors"][1] = {
        "componentType": 5126,
        "count": 2,
        "type": "VEC3",
        "sparse": {
            "count": 10**9,
            "indices": {"bufferView": 0, "componentType": 5125},
            "values": {"bufferView": 1},
        },
    }
    (tmp_path / "d.gltf").write_text(json.dumps(doc))
    with pytest.raises(FileFormatError, match=r"accessors\[1\]\.sparse\.count"):
        load_gltf(tmp_path / "d.gltf")


def _chain(n: int, name: str | None = None) -> dict[str, Any]:
    doc, data = _doc([0.0, 1.0], np.arange(6.0))
    doc["nodes"] = [
        {
            "name": name or f"n{i}",
            "translation": [0.0, 1.0, 0.0],
            **({"children": [i + 1]} if i + 1 < n else {}),
        }
        for i in range(n)
    ]
    doc["animations"][0]["channels"][0]["target"]["node"] = n - 1
    return _embedded(doc, data)


def test_node_chains_of_any_depth_and_repeated_names(tmp_path: Path) -> None:
    n = 20_000
    (tmp_path / "chain.gltf").write_text(json.dumps(_chain(n)))
    anim = load_gltf(tmp_path / "chain.gltf")
    assert anim.skeleton.num_joints == n
    motion = anim.motion(fps=2)
    tip = anim.skeleton.fk(motion.params[-1])[-1, :3, 3]
    np.testing.assert_allclose(tip, [3.0, 4.0 + (n - 1), 5.0])
    (tmp_path / "same.gltf").write_text(json.dumps(_chain(n, name="J")))
    names = load_gltf(tmp_path / "same.gltf").node_names
    assert len(set(names)) == n and names[:3] == ("J", "J.001", "J.002")
    assert names[-1] == f"J.{n - 1:03d}"


# --------------------------------------------------------------------------- export
def test_values_beyond_float32_are_refused_on_export(tmp_path: Path, data_dir: Path) -> None:
    motion = load_bvh(data_dir / "bvh" / "cmu_05_20_mb.bvh")
    params = motion.params.copy()
    params[7, 0] = 1e308
    big = Motion(motion.skeleton, params, motion.frame_time)
    out = tmp_path / "big.glb"
    with pytest.raises(
        InputError,
        match=r"big\.glb: animation: node 'Hips' translation at 0\.05833\d* s: 1e\+308 does "
        r"not fit glTF's float32",
    ):
        save_gltf(out, big)
    assert sorted(os.listdir(tmp_path)) == []
    # a BVH whose OFFSET is 1e308: convert refuses it too (the BVH reader already holds
    # offsets to 1e12, naming the line), writing nothing
    text = (data_dir / "bvh" / "cmu_05_20_mb.bvh").read_text()
    (tmp_path / "far.bvh").write_text(
        text.replace("OFFSET 0.00000 0.00000 0.00000", "OFFSET 1e308 0 0", 1)
    )
    with pytest.raises(AnimkitError, match=r"far\.bvh:\d+: .*OFFSET.*at most 1e\+12"):
        convert(tmp_path / "far.bvh", tmp_path / "far.glb")
    assert sorted(os.listdir(tmp_path)) == ["far.bvh"]


def test_an_export_near_the_float32_limit_passes_the_validator(tmp_path: Path) -> None:
    from tests.web.harness import validate

    doc, data = _doc([0.0, 1.0], np.array([3e38, 0, 0, -3e38, 0, 0]))
    _embedded(doc, data)
    (tmp_path / "edge.gltf").write_text(json.dumps(doc))
    motion = load_gltf(tmp_path / "edge.gltf").motion(fps=1)
    save_gltf(tmp_path / "again.glb", motion)
    report = validate([tmp_path / "again.glb"])[0]
    assert report["issues"]["numErrors"] == 0, report["issues"]


@pytest.mark.parametrize(
    ("edit", "where"),
    [
        (lambda d: d["animations"][0]["channels"][0]["target"].update(path=[1]), "target.path"),
        (
            lambda d: d["accessors"][1].update(componentType=[5126]),
            r"samplers\[0\]\.output",
        ),
        (lambda d: d["accessors"][1].update(type={"VEC3": 1}), r"samplers\[0\]\.output"),
        (lambda d: d["accessors"][1].update(count=True), r"accessors\[1\]\.count"),
        (lambda d: d["nodes"][0].update(translation=[1e300, 0, 0]), r"nodes\[0\]\.translation"),
        (lambda d: d["buffers"][0].update(uri=["walk.bin"]), r"buffers\[0\]\.uri"),
    ],
)
def test_values_of_the_wrong_kind_are_located(tmp_path: Path, edit: Any, where: str) -> None:
    doc, data = _doc([0.0, 1.0], np.arange(6.0))
    _embedded(doc, data)
    edit(doc)
    (tmp_path / "d.gltf").write_text(json.dumps(doc))
    with pytest.raises(FileFormatError, match=rf"d\.gltf: .*{where}"):
        load_gltf(tmp_path / "d.gltf")


def test_bad_channel_hints_fall_back_to_the_default_layout(tmp_path: Path) -> None:
    doc, data = _doc([0.0, 1.0], np.arange(6.0))
    _embedded(doc, data)
    doc["nodes"][0]["extras"] = {"animkit": {"channels": ["", "Xrotation", 3]}}
    (tmp_path / "d.gltf").write_text(json.dumps(doc))
    assert load_gltf(tmp_path / "d.gltf").skeleton.dof == 3
    doc["nodes"][0]["extras"] = {"animkit": {"channels": ["", "Yrotation", "Xrotation"]}}
    (tmp_path / "d.gltf").write_text(json.dumps(doc))
    assert load_gltf(tmp_path / "d.gltf").skeleton.dof == 3


def test_export_limits_match_what_import_reads(
    tmp_path: Path, data_dir: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import animkit as ak
    from animkit.io import _gltf_doc
    from animkit.io.gltf import SkeletonAnimation

    walk = load_bvh(data_dir / "bvh" / "cmu_05_20_mb.bvh")
    sk = walk.skeleton
    # a sampled curve over a range that fans out: refused before sampling
    wave = ak.curves.lagrange([0.0, 1.0, 2.0], [0.0, 1.0, 0.0])
    anim = SkeletonAnimation(sk, {sk.param_names[3]: wave})
    with pytest.raises(InputError, match=rf"0\.\.1e\+07 s at 30 fps: .* limit of {MAX_FRAMES}"):
        save_gltf(tmp_path / "long.glb", anim, time_range=(0.0, 1e7), fps=30)
    # no file is written that the reader would refuse for its size
    monkeypatch.setattr(_gltf_doc, "MAX_VALUES", 20_000)
    short = Motion(sk, walk.params[:5], walk.frame_time)
    long = Motion(sk, walk.params[:200], walk.frame_time)
    save_gltf(tmp_path / "short.glb", short, bones=False)
    assert load_gltf(tmp_path / "short.glb").motion().num_frames == 5
    with pytest.raises(InputError, match=r"more than 20000 accessor values"):
        save_gltf(tmp_path / "long.glb", long, bones=False)
    assert sorted(os.listdir(tmp_path)) == ["short.glb"]
    monkeypatch.setattr(_gltf_doc, "MAX_VALUES", 200_000)
    save_gltf(tmp_path / "long.glb", long, bones=False)
    monkeypatch.setattr(_gltf_doc, "MAX_VALUES", 20_000)
    with pytest.raises(FileFormatError, match=r"limit of 20000 read from one file"):
        load_gltf(tmp_path / "long.glb")


def test_a_cubic_rotation_through_zero_stays_a_rotation(tmp_path: Path) -> None:
    doc, _ = _doc([0.0, 1.0], np.zeros(6))
    # CUBICSPLINE (in-tangent, value, out-tangent) per key, x y z w: q, then -q, no tangents
    rot = np.array([[0, 0, 0, 0], [0, 0, 0, 1], [0, 0, 0, 0]] * 2, np.float32)
    rot[4, 3] = -1.0
    times = np.array([0.0, 1.0], np.float32)
    data = times.tobytes() + rot.tobytes()
    doc["buffers"] = [{"byteLength": len(data)}]
    doc["bufferViews"][1] = {"buffer": 0, "byteOffset": 8, "byteLength": rot.nbytes}
    doc["accessors"][1] = {"bufferView": 1, "componentType": 5126, "count": 6, "type": "VEC4"}
    doc["animations"][0]["samplers"][0]["interpolation"] = "CUBICSPLINE"
    doc["animations"][0]["channels"][0]["target"]["path"] = "rotation"
    (tmp_path / "c.gltf").write_text(json.dumps(_embedded(doc, data)))
    anim = load_gltf(tmp_path / "c.gltf")
    local = anim.node_local(np.linspace(0.0, 1.0, 9))  # passes through 0 at t = 0.5
    assert np.isfinite(local).all()
    np.testing.assert_allclose(local[:, 0, :3, :3], np.broadcast_to(np.eye(3), (9, 3, 3)))
    assert np.isfinite(anim.motion(fps=8).params).all()


@pytest.mark.parametrize("second", [5.605e-45, 1e-13, 2.0**-40])
def test_key_times_closer_than_the_curves_key_gap_are_refused_at_the_sampler(
    tmp_path: Path, second: float
) -> None:
    """seed 47 gltf #21805: a key at 5.6e-45 s after one at 0 s increases strictly, but
    closer than the curves' key gap: the clip's curve refused it without a place."""
    doc, data = _doc([0.0, second, 1.0], np.arange(9.0))
    (tmp_path / "d.gltf").write_text(json.dumps(_embedded(doc, data)))
    with pytest.raises(
        FileFormatError,
        match=r"d\.gltf: animations\[0\]\.samplers\[0\]\.input: key times must increase "
        r"strictly: key 1 at .* follows 0 s .*expected at least 1e-12",
    ):
        load_gltf(tmp_path / "d.gltf")


def test_keys_a_key_gap_apart_load_and_build_the_clip(tmp_path: Path) -> None:
    doc, data = _doc([0.0, 2.0**-30, 1.0], np.arange(9.0))
    (tmp_path / "d.gltf").write_text(json.dumps(_embedded(doc, data)))
    anim = load_gltf(tmp_path / "d.gltf")
    assert np.isfinite(anim.clip.sample(np.linspace(0.0, 1.0, 5))["objects/n/position"]).all()
