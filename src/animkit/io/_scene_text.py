"""Reading scene text (YAML or JSON) into plain data, remembering where every value was.

The scene loader validates plain data (dicts, lists, strings, numbers, booleans, None) and
reports problems by field path; this module turns a field path back into a line of the
file. Both readers are safe and bounded:

- YAML is read with ``yaml.safe_load`` semantics from libyaml's (or PyYAML's) event
  stream, built here without recursion: the standard scalar types only (no Python tags,
  no custom tags; timestamps stay strings), anchors and aliases and ``<<`` merges allowed,
  but the document may hold at most :data:`MAX_NODES` values once aliases are expanded
  and nest at most :data:`MAX_DEPTH` levels. Duplicate keys and keys that are not strings
  are reported (PyYAML would silently keep the last or accept them).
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

__all__ = ["MAX_DEPTH", "MAX_NODES", "Document", "TextProblem", "read_json", "read_yaml"]

#: Deepest nesting of mappings and sequences accepted.
MAX_DEPTH = 64
#: Most values (scalars, mappings, sequences) in a document, aliases expanded.
MAX_NODES = 2_000_000
#: Most digits of an integer literal.
_MAX_INT_DIGITS = 30

Path = tuple[str | int, ...]

_STR = "tag:yaml.org,2002:str"
_INT = "tag:yaml.org,2002:int"
_FLOAT = "tag:yaml.org,2002:float"
_BOOL = "tag:yaml.org,2002:bool"
_NULL = "tag:yaml.org,2002:null"
_TIMESTAMP = "tag:yaml.org,2002:timestamp"
_MERGE = "tag:yaml.org,2002:merge"
_VALUE = "tag:yaml.org,2002:value"
_MAP = "tag:yaml.org,2002:map"
_SEQ = "tag:yaml.org,2002:seq"

_Loader: Any = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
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
        locations, links = self._locations, self._links
        p = tuple(path)
        for _ in range(256):  # each round follows one alias
            for n in range(len(p), -1, -1):
                pre = p[:n]
                if pre in locations and (n == len(p) or pre not in links):
                    return locations[pre]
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


# ================================================================================ YAML
_RESOLVER = yaml.resolver.Resolver()
_CONSTRUCTOR = yaml.constructor.SafeConstructor()
_MERGE_KEY = object()  # a pending key that is the merge key "<<"
_SKIP_KEY = object()  # a pending key that was refused: its value is dropped


@dataclass
class _Open:
    """A mapping or sequence being read."""

    value: dict[str, Any] | list[Any]
    path: Path
    anchor: str | None
    start_count: int
    line: int
    key: object = None  # pending key of a mapping (None: the next scalar is a key)
    key_lines: dict[str, int] = field(default_factory=dict)
    merges: list[tuple[Any, Path, int]] = field(default_factory=list)


class _YamlBuilder:
    def __init__(self) -> None:
        self.stack: list[_Open] = []
        self.anchors: dict[str, tuple[Any, Path, int]] = {}
        self.locations: dict[Path, int] = {(): 1}
        self.links: dict[Path, Path] = {}
        self.problems: list[TextProblem] = []
        self.count = 0
        self.skipped = 0
        self.root: Any = None
        self.documents = 0

    # -------------------------------------------------------------------- helpers
    def fatal(self, line: int | None, path: Path, message: str) -> TextError:
        return TextError(TextProblem(line, path, message))

    def grow(self, n: int, line: int) -> None:
        self.count += n
        if self.count > MAX_NODES:
            raise self.fatal(
                line,
                (),
                f"the document is too large: more than {MAX_NODES} values (aliases expanded)",
            )

    def child_path(self, line: int) -> Path:
        """Path of the next value; records its line (a dropped value gets a private path)."""
        if not self.stack:
            return ()
        top = self.stack[-1]
        if isinstance(top.value, list):
            path = (*top.path, len(top.value))
            self.locations[path] = line
            return path
        key = top.key
        if key is _MERGE_KEY:
            return (*top.path, "<<")
        if key is _SKIP_KEY:
            self.skipped += 1
            return ("\x00skipped", self.skipped)
        assert isinstance(key, str)
        return (*top.path, key)

    def attach(self, value: Any, line: int, path: Path, source: Path | None = None) -> None:
        """Put a finished value (read at ``path``, or aliased from ``source``) in place."""
        if not self.stack:
            self.root = value
            return
        top = self.stack[-1]
        if isinstance(top.value, list):
            if source is not None:
                self.links[(*top.path, len(top.value))] = source
            top.value.append(value)
            return
        key = top.key
        top.key = None
        if key is _SKIP_KEY:
            return
        if key is _MERGE_KEY:
            top.merges.append((value, source if source is not None else path, line))
            return
        assert isinstance(key, str)
        if source is not None:
            self.links[(*top.path, key)] = source
        top.value[key] = value

    def scalar_value(self, ev: Any, line: int, path: Path) -> Any:
        tag = ev.tag
        if tag is None or tag == "!":
            tag = _RESOLVER.resolve(yaml.ScalarNode, ev.value, ev.implicit)
        node = yaml.ScalarNode(tag, ev.value, ev.start_mark, ev.end_mark)
        if tag in (_STR, _VALUE, _TIMESTAMP):
            return str(ev.value)
        if tag == _NULL:
            return None
        if tag == _BOOL:
            return _CONSTRUCTOR.construct_yaml_bool(node)
        if tag == _INT:
            digits = sum(c.isdigit() for c in ev.value)
            if digits > _MAX_INT_DIGITS:
                self.problems.append(TextProblem(line, path, f"number too large: {digits} digits"))
                return None
            try:
                return _CONSTRUCTOR.construct_yaml_int(node)
            except ValueError:
                self.problems.append(TextProblem(line, path, f"not a number: {ev.value!r}"))
                return None
        if tag == _FLOAT:
            try:
                return _CONSTRUCTOR.construct_yaml_float(node)
            except ValueError:
                self.problems.append(TextProblem(line, path, f"not a number: {ev.value!r}"))
                return None
        if tag == _MERGE:
            return _MERGE_KEY
        self.problems.append(
            TextProblem(
                line,
                path,
                f"the tag {ev.tag!r} is not allowed: scene files hold plain data only "
                "(strings, numbers, booleans, null, lists and mappings)",
            )
        )
        return None

    # --------------------------------------------------------------------- events
    def key(self, top: _Open, ev: Any, line: int) -> None:
        value = self.scalar_value(ev, line, top.path)
        if value is _MERGE_KEY:
            top.key = _MERGE_KEY
            return
        if not isinstance(value, str):
            self.problems.append(
                TextProblem(
                    line,
                    top.path,
                    f"mapping keys must be strings, found {ev.value!r} "
                    f"({type(value).__name__}); quote it",
                )
            )
            top.key = _SKIP_KEY
            return
        if value in top.key_lines:
            self.problems.append(
                TextProblem(
                    line,
                    (*top.path, value),
                    f"duplicate key {value!r} (first at line {top.key_lines[value]})",
                )
            )
            top.key = _SKIP_KEY
            return
        top.key_lines[value] = line
        self.locations[(*top.path, value)] = line
        top.key = value

    def start(self, ev: Any, line: int, mapping: bool) -> None:
        allowed = (None, "!", _MAP if mapping else _SEQ)
        path = self.child_path(line)
        if len(self.stack) >= MAX_DEPTH:
            raise self.fatal(line, (), f"nested too deeply (more than {MAX_DEPTH} levels)")
        if ev.tag not in allowed:
            self.problems.append(
                TextProblem(
                    line,
                    path,
                    f"the tag {ev.tag!r} is not allowed: scene files hold plain data only",
                )
            )
        self.grow(1, line)
        container: dict[str, Any] | list[Any] = {} if mapping else []
        self.stack.append(_Open(container, path, ev.anchor, self.count, line))

    def end(self, line: int) -> None:
        top = self.stack.pop()
        if isinstance(top.value, dict):
            self.apply_merges(top)
        size = self.count - top.start_count + 1
        if top.anchor is not None:
            self.anchors[top.anchor] = (top.value, top.path, size)
        self.attach(top.value, top.line, top.path)

    def apply_merges(self, top: _Open) -> None:
        assert isinstance(top.value, dict)
        for value, source, line in top.merges:
            parts = value if isinstance(value, list) else [value]
            for j, part in enumerate(parts):
                if not isinstance(part, dict):
                    self.problems.append(
                        TextProblem(
                            line, top.path, "a '<<' merge takes a mapping or a list of them"
                        )
                    )
                    continue
                base = (*source, j) if isinstance(value, list) else source
                for k, v in part.items():
                    if k not in top.value:
                        top.value[k] = v
                        self.links[(*top.path, k)] = (*base, k)

    def alias(self, ev: Any, line: int) -> None:
        if ev.anchor not in self.anchors:
            raise self.fatal(
                line,
                self.stack[-1].path if self.stack else (),
                f"unknown alias *{ev.anchor} (an anchor must be defined before it is used, "
                "and cannot be used inside itself)",
            )
        value, source, size = self.anchors[ev.anchor]
        self.grow(size, line)
        if self.stack and isinstance(self.stack[-1].value, dict) and self.stack[-1].key is None:
            raise self.fatal(line, self.stack[-1].path, "an alias cannot be a mapping key")
        path = self.child_path(line)
        self.attach(value, line, path, source)

    def event(self, ev: Any) -> None:
        line = ev.start_mark.line + 1 if ev.start_mark is not None else 0
        if isinstance(ev, yaml.DocumentStartEvent):
            self.documents += 1
            if self.documents > 1:
                raise self.fatal(line, (), "expected one YAML document, found a second one")
            return
        if isinstance(ev, yaml.MappingStartEvent | yaml.SequenceStartEvent):
            if self.stack and isinstance(self.stack[-1].value, dict) and self.stack[-1].key is None:
                raise self.fatal(line, self.stack[-1].path, "mapping keys must be strings")
            self.start(ev, line, isinstance(ev, yaml.MappingStartEvent))
            return
        if isinstance(ev, yaml.MappingEndEvent | yaml.SequenceEndEvent):
            self.end(line)
            return
        if isinstance(ev, yaml.ScalarEvent):
            if self.stack and isinstance(self.stack[-1].value, dict) and self.stack[-1].key is None:
                self.key(self.stack[-1], ev, line)
                return
            path = self.child_path(line)
            self.grow(1, line)
            value = self.scalar_value(ev, line, path)
            if value is _MERGE_KEY:
                value = "<<"
            if ev.anchor is not None:
                self.anchors[ev.anchor] = (value, path, 1)
            self.attach(value, line, path)
            return
        if isinstance(ev, yaml.AliasEvent):
            self.alias(ev, line)


def read_yaml(text: str) -> Document:
    """Read YAML text (one document) into a :class:`Document`.

    Raises:
        TextError: the text is not YAML, or is too deep or too large.
    """
    builder = _YamlBuilder()
    try:
        for ev in yaml.parse(text, Loader=_Loader):
            builder.event(ev)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        what = " ".join(str(x) for x in (exc.context, exc.problem) if x)
        raise TextError(TextProblem(line, (), f"not valid YAML: {what}")) from None
    except yaml.YAMLError as exc:
        raise TextError(TextProblem(None, (), f"not valid YAML: {exc}")) from None
    return Document(builder.root, builder.problems, builder.locations, builder.links)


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
            if "." not in m.group() and "e" not in m.group().lower() and digits > _MAX_INT_DIGITS:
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
    """An integer literal of more than ``_MAX_INT_DIGITS`` digits (int() would be slow)."""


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
        if len(digits.lstrip("-")) > _MAX_INT_DIGITS:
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
