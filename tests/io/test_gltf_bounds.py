"""The glTF loader in bounded memory: GLB header and chunk lengths checked from the first
bytes, the JSON's depth and size bounded before it is parsed, read block by block (memory
measured with tracemalloc's peak); the block scanner against a reference; long node chains."""

from __future__ import annotations

import itertools
import json
import struct
import tracemalloc
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from animkit.errors import FileFormatError
from animkit.io import _gltf_json
from animkit.io._gltf_json import BLOCK, MAX_DEPTH, MAX_JSON_VALUES, JsonScan
from animkit.io.gltf import load_gltf
from tests.io.test_gltf_hostile import _chain

MIB = 1024 * 1024


def _peak(path: Path, match: str) -> int:
    """tracemalloc's peak (bytes) while ``load_gltf(path)`` is refused with ``match``."""
    tracemalloc.start()
    try:
        with pytest.raises(FileFormatError, match=match):
            load_gltf(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return peak


def _glb(json_chunk: bytes, bin_chunk: bytes = b"", *, length: int | None = None) -> bytes:
    body = struct.pack("<II", len(json_chunk), 0x4E4F534A) + json_chunk
    if bin_chunk:
        body += struct.pack("<II", len(bin_chunk), 0x004E4942) + bin_chunk
    total = 12 + len(body) if length is None else length
    return struct.pack("<III", 0x46546C67, 2, total) + body


def _deep(size: int) -> bytes:
    """JSON text of ``size`` bytes, nested far too deep from its first bytes."""
    head = b'{"asset": {"version": "2.0"}, "extras": '
    depth = (size - len(head)) // 2
    return head + b"[" * depth + b"]" * depth + b"}"


def test_a_large_deep_glb_is_refused_in_one_block_of_memory(tmp_path: Path) -> None:
    path = tmp_path / "deep.glb"
    data = _glb(_deep(34 * MIB))
    path.write_bytes(data)
    del data
    peak = _peak(path, rf"deep\.glb: line 1: arrays and objects nested more than {MAX_DEPTH}")
    assert peak < 32 * BLOCK  # one block's scan arrays (8 MiB), not the file's 34 MiB


def test_a_large_deep_gltf_is_refused_in_one_block_of_memory(tmp_path: Path) -> None:
    path = tmp_path / "deep.gltf"
    path.write_bytes(_deep(21 * MIB))
    peak = _peak(path, rf"deep\.gltf: line 1: arrays and objects nested more than {MAX_DEPTH}")
    assert peak < 32 * BLOCK


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda j: _glb(j, length=12 + 8 + len(j) + 1), r"GLB: the header says \d+ bytes"),
        (
            lambda j: _glb(j)[:12] + struct.pack("<II", 40 * MIB, 0x4E4F534A) + j,
            r"GLB: chunk at byte 12 says 41943040 bytes, past the end",
        ),
        (
            lambda j: _glb(j)[:12] + struct.pack("<II", len(j), 0x004E4942) + j,
            r"GLB: expected the JSON chunk first",
        ),
        (
            lambda j: _glb(j, b"\0" * 64)[:-64] + b"\0" * 63,
            r"GLB: (the header says|chunk at byte)",
        ),
    ],
)
def test_glb_headers_are_checked_before_the_chunks_are_read(
    tmp_path: Path, make: Any, match: str
) -> None:
    """A 30 MiB JSON chunk whose container lies: refused from the first bytes."""
    path = tmp_path / "bad.glb"
    text = b'{"asset": {"version": "2.0"}, "extras": "' + b"x" * (30 * MIB) + b'"}'
    path.write_bytes(make(text))
    assert _peak(path, match) < 1 * MIB


def test_too_many_json_values_are_refused_before_parsing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "many.gltf"
    count = MAX_JSON_VALUES + 10
    path.write_text('{"asset": {"version": "2.0"}, "extras": [' + "0," * count + "0]}")
    peak = _peak(path, rf"many\.gltf: the JSON holds more than {MAX_JSON_VALUES} values")
    # the text read so far, not the millions of objects json.loads would make of it
    assert peak < 2 * path.stat().st_size
    # and the limit is on the text's length too
    monkeypatch.setattr(_gltf_json, "MAX_JSON_BYTES", 4 * BLOCK)
    path.write_text('{"asset": {"version": "2.0"}, "extras": "' + "x" * (5 * BLOCK) + '"}')
    with pytest.raises(FileFormatError, match=r"the JSON is longer than 1048576 bytes"):
        load_gltf(path)


def _depth(value: Any) -> int:
    """Reference: nesting depth of a parsed JSON value (iterative)."""
    deepest, stack = 0, [(value, 1)]
    while stack:
        v, d = stack.pop()
        if isinstance(v, dict | list):
            deepest = max(deepest, d)
            stack.extend((c, d + 1) for c in (v.values() if isinstance(v, dict) else v))
    return deepest


def _members(value: Any) -> int:
    """Reference for the scan's count (opening brackets + commas + 1): every value once,
    and an empty array or object once more (its bracket opens no element)."""
    if isinstance(value, dict | list):
        items = list(value.values() if isinstance(value, dict) else value)
        return 1 + sum(_members(v) for v in items) + (0 if items else 1)
    return 1


_text = st.text(alphabet='ab[]{},:"\\\n é', max_size=8)
_json = st.recursive(
    st.none() | st.booleans() | st.integers(-5, 5) | _text,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(_text, inner, max_size=3),
    max_leaves=30,
)


@given(_json, st.lists(st.integers(0, 400), max_size=6), st.booleans())
def test_the_block_scan_finds_the_depth_of_any_json(
    value: Any, cuts: list[int], indent: bool
) -> None:
    """Split anywhere (inside strings, between a backslash and what it escapes), the scan
    finds the nesting depth the parser does, and counts every value."""
    text = json.dumps(value, indent=1 if indent else None, ensure_ascii=False).encode()
    scan = JsonScan(lambda where, message: FileFormatError(message))
    points = sorted({0, len(text), *(c for c in cuts if c < len(text))})
    for a, b in itertools.pairwise(points):
        scan.feed(text[a:b])
    assert scan.deepest == _depth(value)
    assert scan.depth == 0 and not scan.in_string
    assert scan.values == _members(value)


def test_a_20000_node_chain_reads_back_its_world_transforms(tmp_path: Path) -> None:
    """The node hierarchy is processed once per node (no ancestor walks): a 20,000-node
    chain's world transforms are the running sum of its translations."""
    n = 20_000
    path = tmp_path / "chain.gltf"
    path.write_text(json.dumps(_chain(n)))
    anim = load_gltf(path)
    world = anim.node_to_world([0.0, 1.0])
    heights = world[0, :, 1, 3]
    np.testing.assert_allclose(heights, np.arange(1.0, n + 1.0))
    assert anim.skeleton.num_joints == n
    np.testing.assert_allclose(anim.skeleton.fk(anim.skeleton.rest)[:, 1, 3], heights[:n])
