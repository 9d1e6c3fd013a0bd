"""Reading the text of a BVH file into what it says (:func:`read_bvh_file`), bounded.

The hierarchy is read without recursion (any depth of nesting), joint names are made unique
in linear time, and every limit is checked before anything of that size is allocated:

- at most :data:`MAX_FRAMES` frames (the ``Frames:`` count and the data lines alike) and at
  most :data:`MAX_SAMPLES` numbers in the MOTION block;
- a ``Frame Time:`` from :data:`MIN_FRAME_TIME` to :data:`MAX_FRAME_TIME` seconds;
- every OFFSET and every channel value finite and at most :data:`MAX_NUMBER` in size, so
  that forward kinematics of any chain stays finite.

Counts are ASCII digits only (``Frames: ²`` is refused, though ``str.isdigit`` accepts it).
Errors are :class:`~animkit.errors.FileFormatError` with a ``path:line:`` prefix.
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from animkit.errors import FileFormatError
from animkit.skeleton.builder import UniqueNames

__all__ = [
    "AXIS",
    "MAX_FRAMES",
    "MAX_FRAME_TIME",
    "MAX_NUMBER",
    "MAX_SAMPLES",
    "MIN_FRAME_TIME",
    "POSITIONS",
    "BVHWarning",
    "ParsedFile",
    "ParsedJoint",
    "read_bvh_file",
]

#: Most frames a BVH file may hold (declared by ``Frames:`` or present).
MAX_FRAMES = 1_000_000
#: Most numbers in the MOTION block (frames times channels).
MAX_SAMPLES = 64_000_000
#: Shortest and longest ``Frame Time:`` accepted, seconds.
MIN_FRAME_TIME = 1e-6
MAX_FRAME_TIME = 3600.0
#: Largest OFFSET or channel value (absolute, file units or degrees).
MAX_NUMBER = 1e12


class BVHWarning(UserWarning):
    """A BVH file that can be read but disagrees with itself (e.g. its ``Frames:`` count)."""


_CHANNEL_NAMES = {
    name.lower(): name
    for name in (
        "Xposition",
        "Yposition",
        "Zposition",
        "Xrotation",
        "Yrotation",
        "Zrotation",
    )
}
POSITIONS = ("Xposition", "Yposition", "Zposition")
AXIS = {"X": 0, "Y": 1, "Z": 2}
_LINE_BREAK = re.compile(r"\r\n|\r|\n")
_FRAMES = re.compile(r"frames\s*:\s*(\S*)", re.IGNORECASE)
_FRAME_TIME = re.compile(r"frame\s*time\s*:\s*(\S*)", re.IGNORECASE)
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_COUNT = re.compile(r"[0-9]+")
_BREAKS = "\n\r\x0b\x0c\x1c\x1d\x1e\x85\u2028\u2029"  # what str.splitlines() splits at
_MAX_COUNT_DIGITS = 12


@dataclass
class ParsedJoint:
    """One node of the hierarchy as the file gives it (End Sites included)."""

    name: str
    parent: int
    offset: tuple[float, float, float]
    channels: list[str]  # canonical names ("Xposition", ...), file order; [] for End Sites
    end_site: bool
    line: int


@dataclass
class ParsedFile:
    """What a BVH file says, in the file's units (degrees for rotations)."""

    joints: list[ParsedJoint]
    data: NDArray[np.float64]  # (F, C) in file order
    frame_time: float


class _Lines:
    """The lines of a text, split one at a time (``\n``, ``\r\n`` or ``\r``), numbered from 1."""

    def __init__(self, text: str) -> None:
        self.text = text
        self.pos = 0  # offset of the first character not yet returned
        self.number = 0  # number of the line last returned

    def next(self) -> str | None:
        if self.pos >= len(self.text):
            return None
        match = _LINE_BREAK.search(self.text, self.pos)
        end = len(self.text) if match is None else match.start()
        line = self.text[self.pos : end]
        self.pos = len(self.text) if match is None else match.end()
        self.number += 1
        return line

    def next_nonblank(self) -> str | None:
        line = self.next()
        while line is not None and not line.strip():
            line = self.next()
        return line


def _count(token: str) -> int | None:
    """A whole number written in ASCII digits (at most 12 of them), else None."""
    if _COUNT.fullmatch(token) is None or len(token.lstrip("0")) > _MAX_COUNT_DIGITS:
        return None
    return int(token)


def _finite(token: str) -> float | None:
    """A number of at most :data:`MAX_NUMBER` in size, else None."""
    if _NUMBER.fullmatch(token) is None:
        return None
    value = float(token)
    return value if abs(value) <= MAX_NUMBER else None


class _Tokens:
    """Whitespace-separated tokens of the hierarchy, with the line each comes from."""

    def __init__(self, lines: _Lines, path: str) -> None:
        self.lines = lines
        self.path = path
        self.tokens: list[str] = []
        self.pos = 0

    @property
    def line(self) -> int:
        """Number of the line the current tokens come from."""
        return self.lines.number

    def error(self, message: str, line: int | None = None) -> FileFormatError:
        return FileFormatError(f"{self.path}:{self.line if line is None else line}: {message}")

    def peek(self) -> str | None:
        while self.pos >= len(self.tokens):
            line = self.lines.next()
            if line is None:
                return None
            self.tokens = line.split()
            self.pos = 0
        return self.tokens[self.pos]

    def take(self, expected: str, context: str) -> str:
        token = self.peek()
        if token is None:
            raise self.error(f"the file ends inside the hierarchy ({context}): expected {expected}")
        self.pos += 1
        return token

    def rest_of_line(self) -> list[str]:
        rest = self.tokens[self.pos :]
        self.pos = len(self.tokens)
        return rest

    def number(self, what: str, context: str) -> float:
        token = self.take(what, context)
        if _NUMBER.fullmatch(token) is None:
            raise self.error(f"{context}: expected {what}, found {token!r}")
        value = _finite(token)
        if value is None:
            raise self.error(
                f"{context}: expected {what}, each finite and at most {MAX_NUMBER:g} in size, "
                f"found {token!r}"
            )
        return value


def _parse_hierarchy(tokens: _Tokens) -> list[ParsedJoint]:
    """Read from ``HIERARCHY`` through ``MOTION``; return the nodes in file order.

    Joints nest to any depth: the open joints are kept on a list, not on the call stack.
    """
    first = tokens.take("HIERARCHY", "start of file")
    if first.upper() != "HIERARCHY":
        raise tokens.error(f"expected HIERARCHY at the start of a BVH file, found {first!r}")
    joints: list[ParsedJoint] = []
    open_joints: list[tuple[int, str]] = []  # (index, context) of the joints not yet closed
    while True:
        if open_joints:
            index, context = open_joints[-1]
            token = tokens.take("JOINT, End Site or '}'", f"{context} is not closed")
            keyword = token.upper()
            if keyword == "JOINT":
                open_joints.append(_parse_joint(tokens, "JOINT", index, joints))
            elif keyword == "END":
                _parse_end_site(tokens, index, joints)
            elif token == "}":
                open_joints.pop()
            else:
                raise tokens.error(f"{context}: expected JOINT, End Site or '}}', found {token!r}")
            continue
        next_token = tokens.peek()
        if next_token is None:
            raise tokens.error("the file ends after the hierarchy: expected MOTION")
        token, keyword = next_token, next_token.upper()
        if keyword == "ROOT":
            tokens.take("ROOT", "hierarchy")
            open_joints.append(_parse_joint(tokens, "ROOT", -1, joints))
        elif keyword == "MOTION":
            tokens.take("MOTION", "hierarchy")
            tokens.rest_of_line()
            break
        elif token == "}":
            raise tokens.error("'}' closes no joint: there are more '}' than '{'")
        else:
            raise tokens.error(f"expected ROOT or MOTION, found {token!r}")
    if not joints:
        raise tokens.error("the hierarchy has no ROOT joint")
    return joints


def _open_brace(tokens: _Tokens, opened: bool, context: str) -> None:
    if not opened:
        token = tokens.take("'{'", context)
        if token != "{":
            raise tokens.error(f"{context}: expected '{{', found {token!r}")


def _parse_offset(tokens: _Tokens, context: str) -> tuple[float, float, float]:
    token = tokens.take("OFFSET", context)
    if token.upper() != "OFFSET":
        raise tokens.error(f"{context}: expected OFFSET, found {token!r}")
    what = "3 numbers after OFFSET"
    return (
        tokens.number(what, context),
        tokens.number(what, context),
        tokens.number(what, context),
    )


def _parse_channels(tokens: _Tokens, context: str) -> list[str]:
    token = tokens.take("CHANNELS", context)
    if token.upper() != "CHANNELS":
        raise tokens.error(f"{context}: expected CHANNELS, found {token!r}")
    count_token = tokens.take("the number of channels", context)
    count = _count(count_token)
    if count is None:
        raise tokens.error(
            f"{context}: expected the number of channels (digits 0-9) after CHANNELS, "
            f"found {count_token!r}"
        )
    names = tokens.rest_of_line()
    if len(names) != count:
        raise tokens.error(f"{context}: CHANNELS {count} is followed by {len(names)} names")
    channels: list[str] = []
    for name in names:
        canonical = _CHANNEL_NAMES.get(name.lower())
        if canonical is None:
            known = ", ".join(_CHANNEL_NAMES.values())
            raise tokens.error(f"{context}: unknown channel {name!r}; known channels: {known}")
        if canonical in POSITIONS and canonical in channels:
            raise tokens.error(f"{context}: channel {canonical} is listed twice")
        channels.append(canonical)
    return channels


def _parse_joint(
    tokens: _Tokens, keyword: str, parent: int, joints: list[ParsedJoint]
) -> tuple[int, str]:
    """Read a joint's name, OFFSET and CHANNELS; return its index and its context."""
    line = tokens.line
    words = tokens.rest_of_line()
    opened = bool(words) and words[-1] == "{"
    if opened:
        words = words[:-1]
    if not words:
        raise tokens.error(f"{keyword} without a name")
    name = "_".join(words)
    shown = name if len(name) <= 60 else name[:57] + "..."
    context = f"joint {shown!r} (line {line})"
    _open_brace(tokens, opened, context)
    offset = _parse_offset(tokens, context)
    channels = _parse_channels(tokens, context)
    joints.append(ParsedJoint(name, parent, offset, channels, end_site=False, line=line))
    return len(joints) - 1, context


def _parse_end_site(tokens: _Tokens, parent: int, joints: list[ParsedJoint]) -> None:
    line = tokens.line
    words = tokens.rest_of_line()
    if not words or words[0].upper() != "SITE":
        found = words[0] if words else "the end of the line"
        raise tokens.error(f"expected 'End Site', found 'End' followed by {found!r}")
    opened = words[-1] == "{"
    name = joints[parent].name
    shown = name if len(name) <= 60 else name[:57] + "..."
    context = f"End Site of {shown!r} (line {line})"
    _open_brace(tokens, opened, context)
    offset = _parse_offset(tokens, context)
    token = tokens.take("'}'", f"{context} is not closed")
    if token != "}":
        raise tokens.error(f"{context}: expected '}}' after the OFFSET, found {token!r}")
    joints.append(ParsedJoint("", parent, offset, [], end_site=True, line=line))


def _header_field(
    lines: _Lines, path: str, after: str, pattern: re.Pattern[str], expected: str
) -> str:
    """The value of the next nonblank line, which must read ``expected`` (``pattern`` with one
    group); ``after`` names what the file would end after."""
    line = lines.next_nonblank()
    if line is None:
        raise FileFormatError(
            f"{path}:{lines.number}: the file ends after {after}: expected '{expected}'"
        )
    match = pattern.fullmatch(line.strip())
    if match is None:
        raise FileFormatError(
            f"{path}:{lines.number}: expected '{expected}', found {line.strip()[:80]!r}"
        )
    return match.group(1)


def _parse_motion_header(lines: _Lines, path: str) -> tuple[int, int, float]:
    """Read ``Frames:`` and ``Frame Time:``; return (frames, the Frames: line, frame_time)."""
    text = _header_field(lines, path, "MOTION", _FRAMES, "Frames: <count>")
    frames = _count(text)
    if frames is None:
        raise FileFormatError(
            f"{path}:{lines.number}: expected a whole number of frames (digits 0-9) after "
            f"Frames:, found {text[:80]!r}"
        )
    if frames > MAX_FRAMES:
        raise FileFormatError(
            f"{path}:{lines.number}: 'Frames: {frames}': at most {MAX_FRAMES} frames"
        )
    frames_line = lines.number
    text = _header_field(lines, path, "Frames", _FRAME_TIME, "Frame Time: <seconds>")
    frame_time = float(text) if _NUMBER.fullmatch(text) else math.nan
    if not MIN_FRAME_TIME <= frame_time <= MAX_FRAME_TIME:
        raise FileFormatError(
            f"{path}:{lines.number}: expected a Frame Time from {MIN_FRAME_TIME:g} to "
            f"{MAX_FRAME_TIME:g} seconds, found {text[:80]!r}"
        )
    return frames, frames_line, frame_time


def _diagnose_data(block: str, first_line: int, columns: int, path: str) -> FileFormatError | None:
    """Find the first bad data line (slow path, only run once the fast parse has failed)."""
    frame = 0
    for i, line in enumerate(_LINE_BREAK.split(block)):
        words = line.split()
        if not words:
            continue
        where = f"{path}:{first_line + i}: frame {frame}"
        if len(words) != columns:
            return FileFormatError(
                f"{where}: expected {columns} numbers (one per channel), found {len(words)}"
            )
        for column, word in enumerate(words):
            if _finite(word) is None:
                size = "" if _NUMBER.fullmatch(word) is None else f" of at most {MAX_NUMBER:g}"
                return FileFormatError(
                    f"{where}: expected a finite number{size} in column {column + 1}, "
                    f"found {word[:80]!r}"
                )
        frame += 1
    return None


def _check_size(block: str, first_line: int, columns: int, path: str) -> None:
    """Refuse a MOTION block of more than MAX_FRAMES lines or MAX_SAMPLES numbers, before
    reading its numbers."""
    breaks = sum(block.count(c) for c in _BREAKS)  # at least the lines splitlines() finds, - 1
    if breaks + 1 <= min(MAX_FRAMES, MAX_SAMPLES // max(columns, 1)):
        return
    rows = sum(1 for line in block.splitlines() if line and not line.isspace())
    if rows > MAX_FRAMES:
        raise FileFormatError(
            f"{path}:{first_line}: the MOTION block has {rows} frames: at most {MAX_FRAMES}"
        )
    if rows * columns > MAX_SAMPLES:
        raise FileFormatError(
            f"{path}:{first_line}: the MOTION block has {rows} frames of {columns} channels "
            f"({rows * columns} numbers): at most {MAX_SAMPLES} numbers"
        )


def _parse_data(block: str, first_line: int, columns: int, path: str) -> NDArray[np.float64]:
    """The (F, columns) numbers of the MOTION block, parsed in bulk.

    ``block`` is the text after the ``Frame Time:`` line, ``first_line`` its line number.
    """
    if not block or block.isspace():
        return np.zeros((0, columns))
    _check_size(block, first_line, columns, path)
    error: FileFormatError | None
    if columns > 0:
        try:
            data = np.loadtxt(block.splitlines(), dtype=np.float64, comments=None, ndmin=2)
        except ValueError as exc:
            error = _diagnose_data(block, first_line, columns, path)
            if error is not None:
                raise error from None
            raise FileFormatError(f"{path}:{first_line}: cannot read the frames: {exc}") from None
        if data.shape[1] == columns and (np.abs(data) <= MAX_NUMBER).all():
            return data
    error = _diagnose_data(block, first_line, columns, path)
    if error is None:  # cannot happen: a wrong width or a bad number shows line by line
        raise FileFormatError(f"{path}:{first_line}: cannot read the frames")
    raise error


def read_bvh_file(path: str) -> ParsedFile:
    """Read and check a BVH file; names made unique (Blender's ``.001`` suffixes, End Sites
    named ``"<parent>_end"``).

    Raises:
        FileFormatError: ``path:line: ...`` for anything the file gets wrong or over a limit.

    Warns:
        BVHWarning: the ``Frames:`` count disagrees with the number of data lines.
    """
    raw = Path(path).read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")
    text = text.removeprefix("\ufeff")
    lines = _Lines(text)
    joints = _parse_hierarchy(_Tokens(lines, path))
    frames, frames_line, frame_time = _parse_motion_header(lines, path)
    columns = sum(len(j.channels) for j in joints)
    data = _parse_data(text[lines.pos :], lines.number + 1, columns, path)
    if columns == 0:  # frames of no numbers are blank lines: only Frames: can count them
        data = np.zeros((frames, 0))
    if data.shape[0] != frames:
        warnings.warn(
            BVHWarning(
                f"{path}:{frames_line}: 'Frames: {frames}' but the file has "
                f"{data.shape[0]} frames of data; reading the {data.shape[0]} frames present"
            ),
            stacklevel=3,
        )
    taken = UniqueNames()
    for joint in joints:
        if not joint.end_site:
            joint.name = taken.take(joint.name)
    for joint in joints:
        if joint.end_site:
            joint.name = taken.take(f"{joints[joint.parent].name}_end")
    return ParsedFile(joints, data, frame_time)
