"""The glTF 2.0 container: a document builder for writing, a checked reader for reading.

Writing: :class:`Builder` collects nodes, meshes, skins, materials and animations as JSON
objects and packs all binary data into one buffer (accessors aligned to 4 bytes, each in a
buffer view of its own kind), then :func:`encode` gives the bytes of a ``.glb`` (JSON and BIN
chunks) or of a ``.gltf`` (JSON with the buffer embedded as a base64 data URI).

Reading: :class:`Document` parses either container and resolves accessors to numpy arrays,
checking every index, type, count and range it follows; a failure is a
:class:`~animkit.errors.FileFormatError` that names the file and the JSON path
(``walk.glb: accessors[4].bufferView: index 12 out of range (9 buffer views)``).
"""

from __future__ import annotations

import base64
import json
import struct
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from animkit.errors import FileFormatError, InputError
from animkit.io._gltf_files import (
    MAX_FILE_BYTES,
    MAX_VALUES,
    open_regular,
    parse_json,
    read_file,
    resolve_uri,
)
from animkit.typing import FloatArray

__all__ = ["Builder", "Document", "encode"]


GLB_MAGIC = 0x46546C67  # "glTF"
CHUNK_JSON = 0x4E4F534A  # "JSON"
CHUNK_BIN = 0x004E4942  # "BIN\0"
ARRAY_BUFFER = 34962
ELEMENT_ARRAY_BUFFER = 34963

FLOAT, UNSIGNED_BYTE, UNSIGNED_SHORT, UNSIGNED_INT = 5126, 5121, 5123, 5125
BYTE, SHORT = 5120, 5122
_COMPONENT_DTYPE: dict[int, np.dtype[Any]] = {
    BYTE: np.dtype("<i1"),
    UNSIGNED_BYTE: np.dtype("<u1"),
    SHORT: np.dtype("<i2"),
    UNSIGNED_SHORT: np.dtype("<u2"),
    UNSIGNED_INT: np.dtype("<u4"),
    FLOAT: np.dtype("<f4"),
}
_COMPONENT_NAME = {
    BYTE: "BYTE",
    UNSIGNED_BYTE: "UNSIGNED_BYTE",
    SHORT: "SHORT",
    UNSIGNED_SHORT: "UNSIGNED_SHORT",
    UNSIGNED_INT: "UNSIGNED_INT",
    FLOAT: "FLOAT",
}
TYPE_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
_TYPE_FOR_WIDTH = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4", 16: "MAT4"}


# ================================================================================= writing
def _f32_list(a: NDArray[Any]) -> list[float]:
    """Values as the exact doubles of their float32 roundings (what the reader will see)."""
    return [float(v) for v in np.asarray(a, dtype=np.float32).ravel()]


FLOAT32_MAX = float(np.finfo(np.float32).max)


def check_float32(
    values: NDArray[Any], where: str, row: Callable[[int], str] = lambda r: f"row {r}"
) -> None:
    """Refuse values that are not finite in float32 (glTF's only float type): an InputError
    ``"<where> <row(k)>: <value> does not fit glTF's float32 ..."``."""
    a = np.asarray(values, dtype=np.float64)
    rows = a.reshape(a.shape[0], -1) if a.ndim else a.reshape(1, 1)
    bad = ~(np.abs(rows) <= FLOAT32_MAX)
    if bad.any():
        r, c = (int(k) for k in np.argwhere(bad)[0])
        place = f"{where} {row(r)}" if a.ndim else where
        raise InputError(
            f"{place}: {rows[r, c]:g} does not fit glTF's float32 (finite, magnitude at most "
            f"{FLOAT32_MAX:.4g})"
        )


class Builder:
    """A glTF document being written: JSON objects plus one binary buffer."""

    def __init__(self, generator: str) -> None:
        self.json: dict[str, Any] = {"asset": {"version": "2.0", "generator": generator}}
        self._bin = bytearray()
        self._views: dict[int | None, list[int]] = {}
        self._values = 0  # accessor values written (bounded by MAX_VALUES)

    def add(self, kind: str, obj: Mapping[str, Any]) -> int:
        """Append ``obj`` to the top-level array ``kind``; returns its index."""
        items = self.json.setdefault(kind, [])
        items.append(dict(obj))
        return len(items) - 1

    def _view(self, data: bytes, target: int | None) -> int:
        while len(self._bin) % 4:
            self._bin.append(0)
        view: dict[str, Any] = {"buffer": 0, "byteOffset": len(self._bin), "byteLength": len(data)}
        if target is not None:
            view["target"] = target
        self._bin.extend(data)
        return self.add("bufferViews", view)

    def blob(self, data: bytes) -> int:
        """A buffer view (no target) holding ``data`` (an embedded image); its index."""
        return self._view(data, None)

    def accessor(
        self,
        values: NDArray[Any],
        component: int = FLOAT,
        *,
        target: int | None = None,
        min_max: bool = False,
        normalized: bool = False,
        where: str = "accessor",
    ) -> int:
        """An accessor over ``values`` (N,) or (N, W), in a buffer view of its own.

        Float data is written as float32 (values beyond it raise InputError naming
        ``where`` and the row); ``min_max`` adds the exact per-component bounds of what is
        stored (the validator compares them with the data).
        """
        a = np.asarray(values)
        width = 1 if a.ndim == 1 else int(a.shape[1])
        if component == FLOAT:
            check_float32(a, where)
        self._values += a.size
        if self._values > MAX_VALUES:
            raise InputError(
                f"{where}: the file would hold more than {MAX_VALUES} accessor values, the "
                "most that animkit reads back from one file"
            )
        stored = np.ascontiguousarray(
            a.reshape(a.shape[0], width), dtype=_COMPONENT_DTYPE[component]
        )
        view = self._view(stored.tobytes(), target)
        acc: dict[str, Any] = {
            "bufferView": view,
            "componentType": component,
            "count": int(stored.shape[0]),
            "type": _TYPE_FOR_WIDTH[width],
        }
        if normalized:
            acc["normalized"] = True
        if min_max:
            if component == FLOAT:
                acc["min"] = _f32_list(stored.min(axis=0))
                acc["max"] = _f32_list(stored.max(axis=0))
            else:
                acc["min"] = [int(v) for v in stored.min(axis=0)]
                acc["max"] = [int(v) for v in stored.max(axis=0)]
        return self.add("accessors", acc)

    def finish(self) -> tuple[dict[str, Any], bytes]:
        """The JSON document (with its one buffer, if any data) and the binary data."""
        while len(self._bin) % 4:
            self._bin.append(0)
        doc = dict(self.json)
        if self._bin:
            doc["buffers"] = [{"byteLength": len(self._bin)}]
        return doc, bytes(self._bin)


def encode(doc: dict[str, Any], data: bytes, binary: bool) -> bytes:
    """The file's bytes: a GLB container, or glTF JSON with the buffer as a data URI."""
    if not binary:
        out = dict(doc)
        if data:
            uri = "data:application/octet-stream;base64," + base64.b64encode(data).decode("ascii")
            out["buffers"] = [{"byteLength": len(data), "uri": uri}]
        return (json.dumps(out, indent=1, allow_nan=False) + "\n").encode("utf-8")
    text = json.dumps(doc, separators=(",", ":"), allow_nan=False).encode("utf-8")
    text += b" " * (-len(text) % 4)
    chunks = struct.pack("<II", len(text), CHUNK_JSON) + text
    if data:
        payload = data + b"\0" * (-len(data) % 4)
        chunks += struct.pack("<II", len(payload), CHUNK_BIN) + payload
    return struct.pack("<III", GLB_MAGIC, 2, 12 + len(chunks)) + chunks


# ================================================================================= reading
def _kind(value: object) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int | float):
        return f"the number {value!r}"
    if isinstance(value, str):
        return f"the string {value!r}"
    if value is None:
        return "null"
    if isinstance(value, list):
        return "a list"
    return "an object"


class Document:
    """A glTF file read into memory: its JSON and its buffers, with checked accessors.

    Args:
        path: the ``.gltf`` or ``.glb`` file (the container is recognized by its bytes).

    Raises:
        FileFormatError: the file is not a glTF 2.0 file that can be read; the message
            starts with the file name and names the JSON path.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.name = str(path)
        from animkit.io._gltf_json import read_container

        with open_regular(self.path, "the file", "", self.error) as (f, size):
            text, self._glb_bin = read_container(f, size, self.error)
        try:
            decoded = text.decode("utf-8")
        except UnicodeDecodeError:
            raise self.error("", "expected UTF-8 JSON text or a GLB container") from None
        doc = parse_json(decoded, self.error)
        if not isinstance(doc, dict):
            raise self.error("", f"expected a JSON object at the top, found {_kind(doc)}")
        self.json: dict[str, Any] = doc
        asset = self.obj("asset", doc.get("asset"))
        version = asset.get("version")
        if not isinstance(version, str) or not version.startswith("2."):
            raise self.error("asset.version", f"expected a glTF 2.x version, found {version!r}")
        required = doc.get("extensionsRequired", [])
        if required:
            names = ", ".join(str(n) for n in self.array("extensionsRequired", required))
            raise self.error(
                "extensionsRequired",
                f"the file requires extensions animkit does not support: {names}",
            )
        self._buffers: dict[int, bytes] = {}
        self._accessors: dict[int, FloatArray] = {}
        self._decoded = 0  # accessor values decoded so far (bounded by MAX_VALUES)

    # ------------------------------------------------------------------------ helpers
    def error(self, where: str, message: str) -> FileFormatError:
        """A FileFormatError ``"<file>: <where>: <message>"``."""
        return FileFormatError(
            f"{self.name}: {where}: {message}" if where else f"{self.name}: {message}"
        )

    def obj(self, where: str, value: object) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.error(where, f"expected an object, found {_kind(value)}")
        return value

    def array(self, where: str, value: object) -> list[Any]:
        if not isinstance(value, list):
            raise self.error(where, f"expected an array, found {_kind(value)}")
        return value

    def items(self, kind: str) -> list[Any]:
        """The top-level array ``kind`` (empty when absent)."""
        if kind not in self.json:
            return []
        return self.array(kind, self.json[kind])

    def item(self, kind: str, index: int) -> dict[str, Any]:
        return self.obj(f"{kind}[{index}]", self.items(kind)[index])

    def index(self, where: str, value: object, kind: str) -> int:
        """``value`` checked as an index into the top-level array ``kind``."""
        count = len(self.items(kind))
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(where, f"expected an index into {kind}, found {_kind(value)}")
        if not 0 <= value < count:
            raise self.error(where, f"index {value} out of range ({count} {kind})")
        return value

    def integer(self, where: str, value: object, minimum: int = 0) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise self.error(where, f"expected an integer >= {minimum}, found {_kind(value)}")
        return value

    def numbers(self, where: str, value: object, count: int) -> FloatArray:
        seq = self.array(where, value)
        if len(seq) != count or not all(
            isinstance(v, int | float) and not isinstance(v, bool) for v in seq
        ):
            raise self.error(where, f"expected {count} numbers, found {json.dumps(seq)[:80]}")
        out = np.array(seq, dtype=np.float64)
        if not (np.abs(out) <= FLOAT32_MAX).all():
            raise self.error(
                where, f"expected finite numbers within glTF's float32 (at most {FLOAT32_MAX:.4g})"
            )
        return out

    def check_images(self) -> None:
        """Refuse an image URI that names a file outside the glTF's folder (images are
        never read; a missing image is no error)."""
        for i, _ in enumerate(self.items("images")):
            uri = self.item("images", i).get("uri")
            if isinstance(uri, str) and not uri.startswith("data:"):
                resolve_uri(self.path.parent, uri, f"images[{i}].uri", self.error, must_exist=False)

    # ---------------------------------------------------------------------- buffers
    def buffer(self, i: int) -> bytes:
        """The bytes of ``buffers[i]`` (GLB BIN chunk, data URI or a file beside this one)."""
        if i in self._buffers:
            return self._buffers[i]
        where = f"buffers[{i}]"
        buf = self.item("buffers", i)
        length = self.integer(f"{where}.byteLength", buf.get("byteLength"), 1)
        if length > MAX_FILE_BYTES:
            raise self.error(
                f"{where}.byteLength", f"{length} bytes, more than the limit of {MAX_FILE_BYTES}"
            )
        uri = buf.get("uri")
        if uri is None:
            if i != 0 or self._glb_bin is None:
                raise self.error(
                    where,
                    "the buffer has no uri and there is no GLB binary chunk for it (missing "
                    "buffer data)",
                )
            data = self._glb_bin
        elif not isinstance(uri, str):
            raise self.error(f"{where}.uri", f"expected a string, found {_kind(uri)}")
        elif uri.startswith("data:"):
            head, comma, body = uri.partition(",")
            if not comma or not head.endswith(";base64"):
                raise self.error(f"{where}.uri", "expected a base64 data URI")
            needed = body[: 4 * -(-length // 3)]  # the characters that hold byteLength bytes
            try:
                data = base64.b64decode(needed, validate=True)
            except ValueError:
                raise self.error(f"{where}.uri", "the data URI is not valid base64") from None
        else:
            file = resolve_uri(
                self.path.parent, uri, f"{where}.uri", self.error, what="buffer file"
            )
            data = read_file(
                file, f"buffer file {uri[:60]!r}", f"{where}.uri", self.error, follow=False
            )
        if len(data) < length:
            raise self.error(
                f"{where}.byteLength", f"says {length} bytes, the data has only {len(data)}"
            )
        self._buffers[i] = data
        return data

    def accessor(self, i: int, where: str) -> FloatArray:
        """Accessor ``i`` as float64 (count, width) (normalized integers mapped to [-1, 1] or
        [0, 1]); ``where`` is the JSON path that led here, for errors."""
        if i in self._accessors:
            return self._accessors[i]
        at = f"accessors[{i}]"
        acc = self.item("accessors", i)
        comp = acc.get("componentType")
        if not isinstance(comp, int) or comp not in _COMPONENT_DTYPE:
            raise self.error(
                f"{at}.componentType", f"expected a glTF component type, found {comp!r}"
            )
        kind = acc.get("type")
        if not isinstance(kind, str) or kind not in TYPE_WIDTH:
            raise self.error(
                f"{at}.type", f"expected one of {', '.join(TYPE_WIDTH)}, found {kind!r}"
            )
        width = TYPE_WIDTH[kind]
        count = self.integer(f"{at}.count", acc.get("count"), 1)
        if count * width > MAX_VALUES - self._decoded:
            raise self.error(
                f"{at}.count",
                f"{count} {kind} elements: more values than the limit of {MAX_VALUES} read "
                "from one file",
            )
        self._decoded += count * width
        dtype = _COMPONENT_DTYPE[comp]
        if "bufferView" in acc:
            vi = self.index(f"{at}.bufferView", acc["bufferView"], "bufferViews")
            vat = f"bufferViews[{vi}]"
            view = self.item("bufferViews", vi)
            bi = self.index(f"{vat}.buffer", view.get("buffer"), "buffers")
            data = self.buffer(bi)
            v_off = self.integer(f"{vat}.byteOffset", view.get("byteOffset", 0))
            v_len = self.integer(f"{vat}.byteLength", view.get("byteLength"), 1)
            if v_off + v_len > len(data):
                raise self.error(
                    vat,
                    f"bytes {v_off}..{v_off + v_len} lie past the end of buffer {bi} "
                    f"({len(data)} bytes)",
                )
            a_off = self.integer(f"{at}.byteOffset", acc.get("byteOffset", 0))
            element = dtype.itemsize * width
            stride = self.integer(f"{vat}.byteStride", view.get("byteStride", element), 1)
            need = a_off + stride * (count - 1) + element
            if need > v_len:
                raise self.error(
                    at,
                    f"{count} elements of {element} bytes (stride {stride}) from byte "
                    f"{a_off} need {need} bytes; buffer view {vi} has {v_len}",
                )
            if a_off % dtype.itemsize or stride % dtype.itemsize:
                raise self.error(at, "data not aligned to its component size")
            raw = np.frombuffer(data, dtype=np.uint8, count=need, offset=v_off)
            rows = np.lib.stride_tricks.as_strided(
                raw[a_off:], shape=(count, element), strides=(stride, 1)
            )
            values = np.ascontiguousarray(rows).view(dtype).reshape(count, width).astype(np.float64)
        else:
            values = np.zeros((count, width))
        if "sparse" in acc:
            values = self._sparse(at, acc["sparse"], values, dtype, width)
        if acc.get("normalized") is True and comp != FLOAT:
            info = np.iinfo(dtype)
            values = values / info.max
            if info.min < 0:
                values = np.maximum(values, -1.0)
        if not np.isfinite(values).all():
            raise self.error(at, f"non-finite numbers (reached from {where})")
        values.setflags(write=False)
        self._accessors[i] = values
        return values

    def _sparse(
        self, at: str, sparse: object, values: FloatArray, dtype: np.dtype[Any], width: int
    ) -> FloatArray:
        sp = self.obj(f"{at}.sparse", sparse)
        n = self.integer(f"{at}.sparse.count", sp.get("count"), 1)
        if n > values.shape[0]:
            raise self.error(
                f"{at}.sparse.count", f"{n} sparse elements in an accessor of {values.shape[0]}"
            )
        out = values.copy()
        idx_spec = self.obj(f"{at}.sparse.indices", sp.get("indices"))
        val_spec = self.obj(f"{at}.sparse.values", sp.get("values"))
        idx_comp = idx_spec.get("componentType")
        if idx_comp not in (UNSIGNED_BYTE, UNSIGNED_SHORT, UNSIGNED_INT):
            raise self.error(f"{at}.sparse.indices.componentType", f"found {idx_comp!r}")

        def read(spec: dict[str, Any], where: str, dt: np.dtype[Any], w: int) -> NDArray[Any]:
            vi = self.index(f"{where}.bufferView", spec.get("bufferView"), "bufferViews")
            view = self.item("bufferViews", vi)
            bi = self.index(f"bufferViews[{vi}].buffer", view.get("buffer"), "buffers")
            data = self.buffer(bi)
            off = self.integer(f"bufferViews[{vi}].byteOffset", view.get("byteOffset", 0))
            off += self.integer(f"{where}.byteOffset", spec.get("byteOffset", 0))
            size = n * w * dt.itemsize
            if off + size > len(data):
                raise self.error(where, "sparse data lies past the end of its buffer")
            return np.frombuffer(data, dtype=dt, count=n * w, offset=off).reshape(n, w)

        idx = read(idx_spec, f"{at}.sparse.indices", _COMPONENT_DTYPE[idx_comp], 1)[:, 0]
        vals = read(val_spec, f"{at}.sparse.values", dtype, width)
        if idx.size and int(idx.max()) >= out.shape[0]:
            raise self.error(f"{at}.sparse.indices", f"index {int(idx.max())} out of range")
        out[idx.astype(np.intp)] = vals
        return out

    def accessor_type(self, i: int) -> tuple[str, str]:
        """(type, component name) of accessor ``i``, e.g. ("VEC3", "FLOAT")."""
        acc = self.item("accessors", i)
        comp = acc.get("componentType")
        name = _COMPONENT_NAME.get(comp, "?") if isinstance(comp, int) else "?"
        return str(acc.get("type")), name


def is_rigid(matrix: FloatArray, tol: float = 1e-5) -> bool:
    """True when a 4x4 column-major-read matrix is a rotation and translation only."""
    r = matrix[:3, :3]
    return bool(
        np.abs(r.T @ r - np.eye(3)).max() < tol
        and np.linalg.det(r) > 0
        and np.abs(matrix[3] - (0, 0, 0, 1)).max() < tol
    )
