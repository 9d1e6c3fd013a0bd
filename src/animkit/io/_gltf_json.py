"""Reading a glTF file's JSON in bounded memory: the GLB header and chunk lengths checked
from the first bytes, the JSON's nesting depth and value count checked block by block as
it is read, before anything is decoded or parsed.

- :func:`read_container`: ``(json bytes, GLB BIN chunk or None)`` of an open file. A GLB's
  12-byte header and 8-byte chunk headers are checked against the file's size before a
  chunk is read; the JSON (a GLB's JSON chunk or a whole ``.gltf``) is read in blocks of
  :data:`BLOCK` bytes through :class:`JsonScan` and refused as soon as it nests deeper
  than :data:`MAX_DEPTH`, holds more than :data:`MAX_JSON_VALUES` values or is longer than
  :data:`MAX_JSON_BYTES`, so a hostile file costs one block of memory, not its size.
- :class:`JsonScan`: the scan itself, vectorized per block (strings, with their escaped
  quotes, are told apart from structure), carrying its state across blocks.
"""

from __future__ import annotations

import struct
from typing import BinaryIO

import numpy as np

from animkit.io._gltf_files import ErrorFactory

__all__ = ["BLOCK", "MAX_DEPTH", "MAX_JSON_BYTES", "MAX_JSON_VALUES", "JsonScan", "read_container"]

#: Bytes read (and scanned) at a time.
BLOCK = 256 * 1024
#: Deepest nesting of arrays and objects accepted (glTF itself needs under ten levels).
MAX_DEPTH = 256
#: Longest JSON text read: a GLB's JSON chunk, or a ``.gltf`` with its data URIs.
MAX_JSON_BYTES = 256 * 1024 * 1024
#: Most JSON values (array elements, object members) in one file.
MAX_JSON_VALUES = 4_000_000
_GLB_MAGIC = b"glTF"
_CHUNK_JSON = 0x4E4F534A
_CHUNK_BIN = 0x004E4942


class JsonScan:
    """Nesting depth and value count of JSON text fed in blocks (see the module)."""

    def __init__(self, error: ErrorFactory) -> None:
        self.error = error
        self.depth = 0
        self.in_string = False
        self.backslashes = 0  # the run of backslashes that ended the last block
        self.values = 1
        self.lines = 0  # line breaks before the current block
        self.deepest = 0  # the deepest nesting seen so far

    def feed(self, block: bytes) -> None:
        """Scan the next ``block``.

        Raises:
            FileFormatError: nesting deeper than :data:`MAX_DEPTH` (with its line), or
                more than :data:`MAX_JSON_VALUES` values.
        """
        b = np.frombuffer(block, dtype=np.uint8)
        n = b.size
        if n == 0:
            return
        idx = np.arange(n, dtype=np.int32)  # int32: a block is far below 2**31
        last_plain = np.where(
            b != 92, idx, np.int32(-1)
        )  # latest non-backslash at or before each byte
        np.maximum.accumulate(last_plain, out=last_plain)
        quotes = np.flatnonzero(b == 34)
        before = quotes - 1
        safe = np.maximum(before, 0)
        run = np.where(before >= 0, before - last_plain[safe], 0)
        reaches_start = (before < 0) | (last_plain[safe] < 0)
        run += np.where(reaches_start, self.backslashes, 0)
        real = quotes[run % 2 == 0]  # quotes that open or close a string
        count = np.zeros(n, dtype=np.int32)
        count[real] = 1
        np.cumsum(count, out=count)
        inside = (count & 1).astype(bool) ^ self.in_string
        outside = ~inside
        opens = ((b == 91) | (b == 123)) & outside
        closes = ((b == 93) | (b == 125)) & outside
        depth = np.cumsum(opens.astype(np.int32) - closes, dtype=np.int32) + np.int32(self.depth)
        self.deepest = max(self.deepest, int(depth.max()))
        if self.deepest > MAX_DEPTH:
            at = int(np.argmax(depth > MAX_DEPTH))
            line = self.lines + int(np.count_nonzero(b[:at] == 10)) + 1
            raise self.error(
                f"line {line}", f"arrays and objects nested more than {MAX_DEPTH} deep"
            )
        self.values += int(np.count_nonzero(opens)) + int(np.count_nonzero((b == 44) & outside))
        if self.values > MAX_JSON_VALUES:
            raise self.error("", f"the JSON holds more than {MAX_JSON_VALUES} values (the limit)")
        self.depth = int(depth[-1])
        self.in_string = bool(inside[-1])  # the quotes' parity carried on
        self.backslashes = (
            self.backslashes + n if last_plain[-1] < 0 else n - 1 - int(last_plain[-1])
        )
        self.lines += int(np.count_nonzero(b == 10))


def _read_scanned(
    f: BinaryIO, length: int | None, error: ErrorFactory, what: str, prefix: bytes = b""
) -> bytes:
    """``length`` bytes of JSON from ``f`` (None: to the end, at most
    :data:`MAX_JSON_BYTES`) after ``prefix`` (bytes already read), scanned block by block."""
    scan = JsonScan(error)
    scan.feed(prefix)
    out = bytearray(prefix)
    while length is None or len(out) < length:
        want = BLOCK if length is None else min(BLOCK, length - len(out))
        block = f.read(want)
        if not block:
            break
        scan.feed(block)
        out += block
        if len(out) > MAX_JSON_BYTES:
            raise error("", f"{what} is longer than {MAX_JSON_BYTES} bytes (the limit)")
    if length is not None and len(out) < length:
        raise error("", f"GLB: the file ends inside the JSON chunk ({len(out)} of {length} bytes)")
    return bytes(out)


def read_container(f: BinaryIO, size: int, error: ErrorFactory) -> tuple[bytes, bytes | None]:
    """(JSON text bytes, the GLB BIN chunk or None) of the open file ``f`` of ``size``
    bytes; a GLB is recognized by its magic, anything else is read as JSON text.

    Raises:
        FileFormatError: a GLB header or chunk length that disagrees with the file, a JSON
            chunk that is not first or too long, or JSON too deep or too large.
    """
    head = f.read(12)
    if head[:4] != _GLB_MAGIC:
        return _read_scanned(f, None, error, "the JSON", prefix=head), None
    if len(head) < 12 or size < 20:
        raise error("", "GLB: the file is shorter than a GLB header and one chunk")
    _magic, version, length = struct.unpack("<III", head)
    if version != 2:
        raise error("", f"GLB: expected container version 2, found {version}")
    if length != size:
        raise error("", f"GLB: the header says {length} bytes, the file has {size} bytes")
    json_size, kind = struct.unpack("<II", f.read(8))
    if kind != _CHUNK_JSON:
        raise error("", "GLB: expected the JSON chunk first")
    if 20 + json_size > size:
        raise error("", f"GLB: chunk at byte 12 says {json_size} bytes, past the end of the file")
    if json_size > MAX_JSON_BYTES:
        raise error(
            "", f"GLB: a JSON chunk of {json_size} bytes, more than the limit of {MAX_JSON_BYTES}"
        )
    text = _read_scanned(f, json_size, error, "the JSON chunk")
    pos = 20 + json_size
    binary: bytes | None = None
    while pos < size:
        if pos + 8 > size:
            raise error("", f"GLB: truncated chunk header at byte {pos}")
        chunk_size, kind = struct.unpack("<II", f.read(8))
        if pos + 8 + chunk_size > size:
            raise error(
                "", f"GLB: chunk at byte {pos} says {chunk_size} bytes, past the end of the file"
            )
        if kind == _CHUNK_BIN and binary is None and pos == 20 + json_size:
            binary = f.read(chunk_size)
        else:
            f.seek(chunk_size, 1)  # another chunk: its length checked, its bytes not read
        pos += 8 + chunk_size
    return text, binary
