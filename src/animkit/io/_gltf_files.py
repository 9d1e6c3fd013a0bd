"""What a glTF file may make animkit read: its own bytes, its JSON, the files its URIs name.

- :func:`read_file`: a regular file of at most :data:`MAX_FILE_BYTES`, refused before it is
  opened when it is a device, a FIFO, a folder or too large (and checked again on the open
  descriptor, which never blocks).
- :func:`resolve_uri`: a buffer's or image's URI as a file inside the glTF's folder: a
  relative path without ``..``, no NUL, no scheme, whose every symlink stays in the folder.
- :func:`parse_json`: the JSON text with its numbers checked as they are read (no NaN or
  Infinity, no float beyond float64, no integer of more than 20 digits) and a located
  error, instead of a RecursionError, for nesting deeper than Python's parser goes.

Every refusal is a :class:`~animkit.errors.FileFormatError` made by the caller's ``error``
function, so that it names the file and the JSON path (``walk.gltf: buffers[0].uri: ...``).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import stat
import urllib.parse
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, BinaryIO

from animkit.errors import FileFormatError

__all__ = [
    "MAX_FILE_BYTES",
    "MAX_FRAMES",
    "MAX_VALUES",
    "open_regular",
    "parse_json",
    "read_file",
    "resolve_uri",
]

#: Largest glTF file, and largest file one of its URIs names, that is read, in bytes.
MAX_FILE_BYTES = 512 * 1024 * 1024
#: Most frames an animation is sampled at (as for scenes).
MAX_FRAMES = 1_000_000
#: Most accessor values (components) decoded from one file: 64 M, 512 MB as float64.
MAX_VALUES = 64_000_000
_MAX_INT_DIGITS = 20

ErrorFactory = Callable[[str, str], FileFormatError]


def _kind(mode: int) -> str | None:
    """What a file of ``mode`` is, when it is not a regular file."""
    if stat.S_ISREG(mode):
        return None
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


@contextlib.contextmanager
def open_regular(
    path: Path, shown: str, where: str, error: ErrorFactory, *, follow: bool = True
) -> Iterator[tuple[BinaryIO, int]]:
    """The regular file ``path`` opened for reading, with its size in bytes (``shown``
    names it in messages); ``follow=False`` for a resolved path, which must not have
    become a symlink since. Read errors inside the block are located the same way.

    Raises:
        FileFormatError: at ``where``: missing, not a regular file, larger than
            :data:`MAX_FILE_BYTES`, or unreadable.
    """
    try:
        info = os.stat(path) if follow else os.lstat(path)
    except (OSError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or "not a file name"
        raise error(where, f"cannot read {shown}: {reason}") from None
    kind = _kind(info.st_mode)
    if kind is not None:
        raise error(where, f"{shown} is {kind}, not a regular file")
    if info.st_size > MAX_FILE_BYTES:
        raise error(where, f"{shown} is too large: {info.st_size} bytes, at most {MAX_FILE_BYTES}")
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    if not follow:
        flags |= getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        raise error(where, f"cannot read {shown}: {exc.strerror}") from None
    try:
        opened = os.fstat(fd)
        if (opened.st_dev, opened.st_ino) != (info.st_dev, info.st_ino) or _kind(opened.st_mode):
            raise error(where, f"{shown} changed while it was opened")
        with os.fdopen(fd, "rb", closefd=False) as f:
            yield f, int(opened.st_size)
    except OSError as exc:
        raise error(where, f"cannot read {shown}: {exc.strerror}") from None
    finally:
        os.close(fd)


def read_file(
    path: Path, shown: str, where: str, error: ErrorFactory, *, follow: bool = True
) -> bytes:
    """The bytes of the regular file ``path`` (see :func:`open_regular`).

    Raises:
        FileFormatError: at ``where``: missing, not a regular file, larger than
            :data:`MAX_FILE_BYTES`, or unreadable.
    """
    with open_regular(path, shown, where, error, follow=follow) as (f, _size):
        data = f.read(MAX_FILE_BYTES + 1)
    if len(data) > MAX_FILE_BYTES:
        raise error(where, f"{shown} is too large: more than {MAX_FILE_BYTES} bytes")
    return data


def resolve_uri(
    folder: Path,
    uri: str,
    where: str,
    error: ErrorFactory,
    *,
    what: str = "file",
    must_exist: bool = True,
) -> Path:
    """The file that a relative ``uri`` names inside ``folder`` (the glTF's folder); with
    ``must_exist=False`` a missing file is no error (its lexical path is returned).

    Raises:
        FileFormatError: at ``where``: a URI with a scheme, an absolute path, a ``..``
            component, a NUL character, or a path (or symlink) that leads out of
            ``folder``; a file that does not exist.
    """
    if not uri.strip():
        raise error(where, "expected a file name or a data: URI, found an empty string")
    if re.match(r"[A-Za-z][A-Za-z0-9+.-]*:", uri):
        raise error(
            where, f"{uri[:60]!r}: only data: URIs and file names relative to the glTF are read"
        )
    name = urllib.parse.unquote(uri)
    if "\x00" in name:
        raise error(where, f"{uri[:60]!r}: a file name cannot hold a NUL character")
    rel = Path(name)
    if rel.is_absolute() or name.startswith(("/", "\\")):
        raise error(
            where, f"{uri[:60]!r}: an absolute path; expected a file name relative to the glTF"
        )
    if any(part == ".." for part in re.split(r"[\\/]", name)):
        raise error(where, f"{uri[:60]!r}: '..' leads out of the glTF's folder")
    root = folder.resolve()
    candidate = root / rel
    try:
        resolved = candidate.resolve(strict=True)
    except FileNotFoundError:
        if not must_exist:
            return candidate
        raise error(where, f"{what} {uri[:60]!r} not found (looked for {candidate})") from None
    except (OSError, RuntimeError) as exc:
        raise error(where, f"cannot read {uri[:60]!r}: {exc}") from None
    if not resolved.is_relative_to(root):
        raise error(where, f"{uri[:60]!r} leads out of the glTF's folder {root} (a symlink)")
    return resolved


class _Refused(ValueError):
    """A JSON literal refused while parsing; ``literal`` is its text."""

    def __init__(self, literal: str, message: str) -> None:
        super().__init__(message)
        self.literal = literal


def _parse_int(text: str) -> int:
    if len(text.lstrip("-")) > _MAX_INT_DIGITS:
        raise _Refused(text, f"an integer of {len(text.lstrip('-'))} digits (at most 20)")
    return int(text)


def _parse_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise _Refused(text, f"the number {text[:40]} is out of range (beyond float64)")
    return value


def _parse_constant(text: str) -> float:
    raise _Refused(text, f"{text} is not a JSON number")


_STRING = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"')


def _line_of(text: str, literal: str) -> int | None:
    """The line of the first occurrence of ``literal`` outside strings (1-based)."""
    pos = 0
    while True:
        at = text.find(literal, pos)
        if at < 0:
            return None
        inside = False
        for m in _STRING.finditer(text, 0, at + len(literal)):
            if m.start() <= at < m.end():
                inside = True
                pos = m.end()
                break
        if not inside:
            return text.count("\n", 0, at) + 1


def parse_json(text: str, error: ErrorFactory) -> Any:
    """``text`` parsed as JSON, refusing what glTF cannot mean (see the module's notes).

    Raises:
        FileFormatError: not valid JSON, a refused number, or nesting too deep; the
            message gives the line.
    """
    try:
        return json.loads(
            text,
            parse_int=_parse_int,
            parse_float=_parse_float,
            parse_constant=_parse_constant,
        )
    except _Refused as exc:
        line = _line_of(text, exc.literal)
        raise error(f"line {line}" if line else "", str(exc)) from None
    except json.JSONDecodeError as exc:
        raise error(
            "", f"not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})"
        ) from None
    except RecursionError:  # the callers bound the depth first (see _gltf_json)
        raise error("", "arrays and objects nested too deep to read") from None
