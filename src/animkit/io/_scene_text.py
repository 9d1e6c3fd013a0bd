"""Reading scene text (YAML or JSON) into plain data, remembering where every value was.

The scene loader validates plain data (dicts, lists, strings, numbers, booleans, None) and
reports problems by field path; this module turns a field path back into a line of the
file. Both readers are safe and bounded:

- YAML is read with ``yaml.safe_load`` semantics from libyaml's C parser's event stream
  (PyYAML's own parser where PyYAML lacks it), built in one pass without recursion
  (:mod:`animkit.io._scene_yaml`): the standard scalar types only (no Python tags, no
  custom tags; timestamps stay strings), anchors and aliases and ``<<`` merges allowed, but
  the document may hold at most :data:`MAX_NODES` values once aliases are expanded and nest
  at most :data:`MAX_DEPTH` levels. Duplicate keys and keys that are not strings are
  reported (PyYAML would silently keep the last or accept them).
- JSON is read by :func:`json.loads` (fast); positions are found only when a problem has
  to be reported, by a small scanner over the same text. Integers of more than 30 digits
  are refused in both (Python's ``int`` of thousands of digits is slow or refused).

Paths are tuples of mapping keys (str) and sequence indices (int).
"""

from __future__ import annotations

import bisect
import json
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import yaml

__all__ = [
    "MAX_DEPTH",
    "MAX_INT_DIGITS",
    "MAX_NODES",
    "Document",
    "TextError",
    "TextProblem",
    "read_json",
    "read_yaml",
]

#: Deepest nesting of mappings and sequences accepted.
MAX_DEPTH = 64
#: Most values (scalars, mappings, sequences) in a document, aliases expanded.
MAX_NODES = 2_000_000
#: Most digits of an integer literal.
MAX_INT_DIGITS = 30

Path = tuple[str | int, ...]

#: json's own string scanner: (text, index after the opening quote) -> (string, end).
scanstring: Callable[[str, int], tuple[str, int]] = json.decoder.scanstring  # type: ignore[attr-defined]


@dataclass(frozen=True)
class TextProblem:
    """A problem found while reading the text: 1-based line (None when unknown)."""

    line: int | None
    path: Path
    message: str


@dataclass
class Document:
    """Plain data read from a scene file and a way back from a field path to a line.

    Attributes:
        data: the document's value (normally a dict).
        problems: what reading found wrong that does not stop it (duplicate keys, tags).
    """

    data: Any
    problems: list[TextProblem] = field(default_factory=list)
    _locations: dict[Path, int] = field(default_factory=dict)
    _links: dict[Path, Path] = field(default_factory=dict)
    _lazy: Callable[[], tuple[dict[Path, int], list[TextProblem]]] | None = None
    #: the path of each mapping or sequence -> the lines of its values (dict or list)
    _tables: dict[Path, Any] = field(default_factory=dict)

    def _line(self, path: Path) -> int | None:
        line = self._locations.get(path)
        if line is not None or not path:
            return line if path else 1
        table = self._tables.get(path[:-1])
        if table is None:
            return None
        k = path[-1]
        if isinstance(table, dict):
            return table.get(k) if isinstance(k, str) else None
        return table[k] if isinstance(k, int) and 0 <= k < len(table) else None

    def _ensure(self) -> None:
        if self._lazy is not None:
            locations, _ = self._lazy()
            self._locations = locations
            self._lazy = None

    def line_of(self, path: Path) -> int | None:
        """The 1-based line of ``path``, or of its nearest ancestor that has one.

        A value reached through a YAML alias or merge is found where the anchored value
        is written.
        """
        self._ensure()
        links = self._links
        p = tuple(path)
        for _ in range(256):  # each round follows one alias
            for n in range(len(p), -1, -1):
                pre = p[:n]
                line = self._line(pre)
                if line is not None and (n == len(p) or pre not in links):
                    return line
                if pre in links:
                    p = links[pre] + p[n:]
                    break
            else:
                return None
        return None


class TextError(Exception):
    """Reading stopped: the text cannot be read into data."""

    def __init__(self, problem: TextProblem) -> None:
        super().__init__(problem.message)
        self.problem = problem


def read_yaml(text: str) -> Document:
    """Read YAML text (one document) into a :class:`Document`: libyaml's C parser's events
    when PyYAML has it (else PyYAML's own parser), one pass, no recursion.

    Raises:
        TextError: the text is not YAML, or is too deep or too large.
    """
    from animkit.io._scene_yaml import CParser, YamlBuilder

    builder = YamlBuilder()
    parser = CParser(text) if CParser is not None else yaml.SafeLoader(text)
    try:
        builder.run(parser.get_event)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        what = " ".join(str(x) for x in (exc.context, exc.problem) if x)
        raise TextError(TextProblem(line, (), f"not valid YAML: {what}")) from None
    except yaml.YAMLError as exc:
        raise TextError(TextProblem(None, (), f"not valid YAML: {exc}")) from None
    finally:
        parser.dispose()
    return Document(builder.root, builder.problems, {}, builder.links, None, builder.tables)


# ================================================================================ JSON
_WS = re.compile(r"[ \t\n\r]*")
_NUMBER = re.compile(r"-?(?:0|[1-9]\d*)(?:\.\d+)?(?:[eE][-+]?\d+)?")
_LITERALS = ("true", "false", "null", "NaN", "Infinity", "-Infinity")


class _JsonLocator:
    """Positions of every value of a JSON text (that ``json.loads`` accepted)."""

    def __init__(self, text: str) -> None:
        self.text = text
        self.starts = [0] + [m.end() for m in re.finditer(r"\n", text)]
        self.locations: dict[Path, int] = {(): 1}
        self.problems: list[TextProblem] = []

    def line(self, offset: int) -> int:
        return bisect.bisect_right(self.starts, offset)

    def skip(self, i: int) -> int:
        m = _WS.match(self.text, i)
        return m.end() if m else i

    def value(self, i: int, path: Path, depth: int) -> int:
        text = self.text
        i = self.skip(i)
        c = text[i : i + 1]
        if c in ("{", "["):
            if depth >= MAX_DEPTH:
                raise TextError(
                    TextProblem(
                        self.line(i), (), f"nested too deeply (more than {MAX_DEPTH} levels)"
                    )
                )
            return self.container(i, path, depth + 1, c == "{")
        if c == '"':
            return int(scanstring(text, i + 1)[1])
        m = _NUMBER.match(text, i)
        if m:
            digits = len(m.group().lstrip("-"))
            if "." not in m.group() and "e" not in m.group().lower() and digits > MAX_INT_DIGITS:
                raise TextError(
                    TextProblem(self.line(i), path, f"number too large: {digits} digits")
                )
            return m.end()
        for word in _LITERALS:
            if text.startswith(word, i):
                return i + len(word)
        raise TextError(TextProblem(self.line(i), path, "not valid JSON"))

    def container(self, i: int, path: Path, depth: int, mapping: bool) -> int:
        text = self.text
        close = "}" if mapping else "]"
        i = self.skip(i + 1)
        if text[i : i + 1] == close:
            return i + 1
        seen: dict[str, int] = {}
        index = 0
        while True:
            i = self.skip(i)
            if mapping:
                key, end = scanstring(text, i + 1)
                line = self.line(i)
                if key in seen:
                    self.problems.append(
                        TextProblem(
                            line,
                            (*path, key),
                            f"duplicate key {key!r} (first at line {seen[key]})",
                        )
                    )
                else:
                    seen[key] = line
                    self.locations[(*path, key)] = line
                i = self.skip(end)
                i = self.skip(i + 1)  # the ':'
                i = self.value(i, (*path, key), depth)
            else:
                start = self.skip(i)
                self.locations[(*path, index)] = self.line(start)
                i = self.value(start, (*path, index), depth)
                index += 1
            i = self.skip(i)
            if text[i : i + 1] == ",":
                i += 1
                continue
            return i + 1

    def run(self) -> tuple[dict[Path, int], list[TextProblem]]:
        self.value(0, (), 0)
        return self.locations, self.problems


def _depth(data: Any) -> int:
    """Nesting depth of plain data (iterative)."""
    deepest = 0
    todo: list[tuple[Any, int]] = [(data, 0)]
    while todo:
        value, d = todo.pop()
        if isinstance(value, dict):
            deepest = max(deepest, d + 1)
            todo.extend((v, d + 1) for v in value.values())
        elif isinstance(value, list):
            deepest = max(deepest, d + 1)
            todo.extend((v, d + 1) for v in value)
    return deepest


class _LongInteger(Exception):
    """An integer literal of more than ``MAX_INT_DIGITS`` digits (int() would be slow)."""


def read_json(text: str) -> Document:
    """Read JSON text into a :class:`Document` (positions found when first asked for).

    Raises:
        TextError: the text is not JSON, or nests too deeply.
    """
    duplicates = False

    def pairs(items: list[tuple[str, Any]]) -> dict[str, Any]:
        nonlocal duplicates
        out: dict[str, Any] = {}
        for k, v in items:
            if k in out:
                duplicates = True
                continue  # the first one counts; the duplicate is reported below
            out[k] = v
        return out

    def integer(digits: str) -> int:
        if len(digits.lstrip("-")) > MAX_INT_DIGITS:
            raise _LongInteger
        return int(digits)

    locator = _JsonLocator(text)
    try:
        data = json.loads(text, object_pairs_hook=pairs, parse_int=integer)
    except _LongInteger:
        locator.run()  # raises at the first integer of too many digits
        raise TextError(TextProblem(None, (), "number too large")) from None
    except json.JSONDecodeError as exc:
        raise TextError(TextProblem(exc.lineno, (), f"not valid JSON: {exc.msg}")) from None
    except RecursionError:
        locator.run()  # raises at the first place nested too deeply
        raise TextError(TextProblem(None, (), "nested too deeply")) from None
    if _depth(data) > MAX_DEPTH or duplicates:
        locations, problems = locator.run()  # raises when too deep
        return Document(data, problems, locations)
    return Document(data, [], {}, {}, locator.run)
