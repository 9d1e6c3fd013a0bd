"""The YAML half of :mod:`animkit.io._scene_text`: plain data from libyaml's (or PyYAML's)
event stream, built in one pass without recursion, every value's line recorded.

Scalars take a fast path where the answer is certain (a quoted string, a plain word that no
YAML 1.1 resolver looks at, a plain decimal number) and PyYAML's resolver and constructor
otherwise; plain words met again come from a cache. Bounds: :data:`MAX_DEPTH` levels,
:data:`MAX_NODES` values with aliases expanded, integers of at most ``MAX_INT_DIGITS``.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

import yaml

from animkit.io._scene_text import (
    MAX_DEPTH,
    MAX_INT_DIGITS,
    MAX_NODES,
    Path,
    TextError,
    TextProblem,
)

__all__ = ["CParser", "YamlBuilder"]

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

_ScalarEvent = yaml.ScalarEvent
_MappingStart, _MappingEnd = yaml.MappingStartEvent, yaml.MappingEndEvent
_SequenceStart, _SequenceEnd = yaml.SequenceStartEvent, yaml.SequenceEndEvent
_AliasEvent, _DocumentStart, _StreamEnd = (
    yaml.AliasEvent,
    yaml.DocumentStartEvent,
    yaml.StreamEndEvent,
)
CParser: Any = getattr(getattr(yaml, "cyaml", None), "CParser", None)

_RESOLVER = yaml.resolver.Resolver()
_CONSTRUCTOR = yaml.constructor.SafeConstructor()
_MERGE_KEY = object()  # a pending key that is the merge key "<<"
_SKIP_KEY = object()  # a pending key that was refused: its value is dropped


_FIRST = frozenset(k for k in _RESOLVER.yaml_implicit_resolvers if k)  # chars a resolver sees
#: A plain scalar that is certainly a decimal int or float (YAML 1.1 reads it as Python does).
_SIMPLE_NUMBER = re.compile(r"-?(?:0|[1-9][0-9]{0,29})(\.[0-9]*)?")
_CACHE_LIMIT = 4096  # distinct plain scalars (keys, names, numbers) resolved once


class _Open:
    """A mapping or sequence being read, and the line of each of its values: a list (one
    per item) or a dict (key -> line of the key)."""

    __slots__ = ("anchor", "is_map", "key", "line", "lines", "merges", "path", "start_count",
                 "value")  # fmt: skip

    def __init__(
        self, mapping: bool, path: Path, anchor: str | None, start_count: int, line: int
    ) -> None:
        self.value: Any = {} if mapping else []
        self.lines: Any = {} if mapping else []
        self.path = path
        self.anchor = anchor
        self.start_count = start_count
        self.line = line
        self.is_map = mapping
        self.key: object = None  # pending key of a mapping (None: the next scalar is a key)
        self.merges: list[tuple[Any, Path, int]] | None = None  # "<<" values, when any


def _fatal(line: int | None, path: Path, message: str) -> TextError:
    return TextError(TextProblem(line, path, message))


def _too_large(line: int) -> TextError:
    return _fatal(
        line, (), f"the document is too large: more than {MAX_NODES} values (aliases expanded)"
    )


def _tagged_scalar(ev: Any, line: int, path: Path, problems: list[TextProblem]) -> Any:
    """The value of any scalar event (the general path: resolver and constructor)."""
    tag = ev.tag
    if tag is None or tag == "!":
        tag = _RESOLVER.resolve(yaml.ScalarNode, ev.value, ev.implicit)
    node = yaml.ScalarNode(tag, ev.value, ev.start_mark, ev.end_mark)
    if tag in (_STR, _VALUE, _TIMESTAMP):
        return str(ev.value)
    if tag == _NULL:
        return None
    if tag in (_BOOL, _INT, _FLOAT):  # an explicit tag may hold anything: "!!int ''"
        digits = sum(c.isdigit() for c in ev.value)
        if tag == _INT and digits > MAX_INT_DIGITS:
            problems.append(TextProblem(line, path, f"number too large: {digits} digits"))
            return None
        try:
            if tag == _BOOL:
                return _CONSTRUCTOR.construct_yaml_bool(node)
            if tag == _INT:
                return _CONSTRUCTOR.construct_yaml_int(node)
            return _CONSTRUCTOR.construct_yaml_float(node)
        except (ValueError, IndexError, KeyError):
            what = "a boolean" if tag == _BOOL else "a number"
            problems.append(TextProblem(line, path, f"not {what}: {ev.value!r}"))
            return None
    if tag == _MERGE:
        return _MERGE_KEY
    problems.append(
        TextProblem(
            line,
            path,
            f"the tag {ev.tag!r} is not allowed: scene files hold plain data only "
            "(strings, numbers, booleans, null, lists and mappings)",
        )
    )
    return None


_SLOW = object()  # a scalar the fast path does not decide


class _Scalars:
    """Scalar values, fast for the common cases: a quoted string, a plain word that no
    resolver looks at, a decimal number; plain scalars met again come from a cache."""

    def __init__(self, problems: list[TextProblem]) -> None:
        self.problems = problems
        self.cache: dict[str, tuple[Any]] = {}

    def fast(self, ev: Any) -> Any:
        """The value of an untagged scalar without looking at its place, or _SLOW."""
        v = ev.value
        if not ev.implicit[0] or (v and v[0] not in _FIRST):
            return v  # quoted, or plain and no resolver's first character: a string
        hit = self.cache.get(v)
        if hit is not None:
            return hit[0]
        m = _SIMPLE_NUMBER.fullmatch(v)
        if m is None:
            return _SLOW
        out = float(v) if m.group(1) is not None else int(v)
        self.remember(v, out)
        return out

    def remember(self, v: str, out: Any) -> None:
        if len(self.cache) >= _CACHE_LIMIT:
            self.cache.clear()
        self.cache[v] = (out,)

    def value(self, ev: Any, line: int, path: Path) -> Any:
        """The value of any scalar (``path`` names it in a problem)."""
        if ev.tag is None:
            out = self.fast(ev)
            if out is not _SLOW:
                return out
            before = len(self.problems)
            out = _tagged_scalar(ev, line, path, self.problems)
            if len(self.problems) == before and out is not _MERGE_KEY:
                self.remember(ev.value, out)
            return out
        return _tagged_scalar(ev, line, path, self.problems)


class YamlBuilder:
    """Plain data from a YAML event stream, in one pass and without recursion.

    Attributes after :meth:`run`: ``root`` (the data), ``problems``, ``tables`` (the path of
    each mapping and sequence -> the lines of its values, a dict or a list) and ``links``
    (the path of a value reached through an alias or a merge -> where it is written).
    """

    def __init__(self) -> None:
        self.stack: list[_Open] = []
        self.anchors: dict[str, tuple[Any, Path, int]] = {}
        self.tables: dict[Path, Any] = {}
        self.links: dict[Path, Path] = {}
        self.problems: list[TextProblem] = []
        self.count = 0
        self.skipped = 0
        self.root: Any = None

    def child_path(self, line: int) -> Path:
        """Path of the next value; records its line (a dropped value gets a private path)."""
        if not self.stack:
            return ()
        top = self.stack[-1]
        if not top.is_map:
            top.lines.append(line)
            return (*top.path, len(top.value))
        key = top.key
        if key is _MERGE_KEY:
            return (*top.path, "<<")
        if key is _SKIP_KEY:
            self.skipped += 1
            return ("\x00skipped", self.skipped)
        return (*top.path, str(key))

    def attach(self, value: Any, line: int, path: Path, source: Path | None = None) -> None:
        """Put a finished value (read at ``path``, or aliased from ``source``) in place
        (a sequence's item has its line recorded already)."""
        if not self.stack:
            self.root = value
            return
        top = self.stack[-1]
        if not top.is_map:
            if source is not None:
                self.links[(*top.path, len(top.value))] = source
            top.value.append(value)
            return
        key = top.key
        top.key = None
        if key is _SKIP_KEY:
            return
        if key is _MERGE_KEY:
            if top.merges is None:
                top.merges = []
            top.merges.append((value, source if source is not None else path, line))
            return
        if source is not None:
            self.links[(*top.path, str(key))] = source
        top.value[key] = value

    def key(self, top: _Open, value: Any, raw: str, line: int) -> None:
        if value is _MERGE_KEY:
            top.key = _MERGE_KEY
            return
        if not isinstance(value, str):
            self.problems.append(
                TextProblem(
                    line,
                    top.path,
                    f"mapping keys must be strings, found {raw!r} "
                    f"({type(value).__name__}); quote it",
                )
            )
            top.key = _SKIP_KEY
            return
        if value in top.lines:  # the keys read so far (merges come at the end)
            self.problems.append(
                TextProblem(
                    line,
                    (*top.path, value),
                    f"duplicate key {value!r} (first at line {top.lines[value]})",
                )
            )
            top.key = _SKIP_KEY
            return
        top.lines[value] = line
        top.key = value

    def start(self, ev: Any, line: int, mapping: bool) -> None:
        stack = self.stack
        if stack and stack[-1].is_map and stack[-1].key is None:
            raise _fatal(line, stack[-1].path, "mapping keys must be strings")
        path = self.child_path(line)
        if len(stack) >= MAX_DEPTH:
            raise _fatal(line, (), f"nested too deeply (more than {MAX_DEPTH} levels)")
        if ev.tag not in (None, "!", _MAP if mapping else _SEQ):
            self.problems.append(
                TextProblem(
                    line,
                    path,
                    f"the tag {ev.tag!r} is not allowed: scene files hold plain data only",
                )
            )
        self.count += 1
        if self.count > MAX_NODES:
            raise _too_large(line)
        frame = _Open(mapping, path, ev.anchor, self.count, line)
        self.tables[path] = frame.lines
        stack.append(frame)

    def end(self) -> None:
        top = self.stack.pop()
        if top.merges:
            self.apply_merges(top)
        if top.anchor is not None:
            self.anchors[top.anchor] = (top.value, top.path, self.count - top.start_count + 1)
        self.attach(top.value, top.line, top.path)

    def apply_merges(self, top: _Open) -> None:
        assert isinstance(top.value, dict) and top.merges is not None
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
        stack = self.stack
        if ev.anchor not in self.anchors:
            raise _fatal(
                line,
                stack[-1].path if stack else (),
                f"unknown alias *{ev.anchor} (an anchor must be defined before it is used, "
                "and cannot be used inside itself)",
            )
        value, source, size = self.anchors[ev.anchor]
        self.count += size
        if self.count > MAX_NODES:
            raise _too_large(line)
        if stack and stack[-1].is_map and stack[-1].key is None:
            raise _fatal(line, stack[-1].path, "an alias cannot be a mapping key")
        self.attach(value, line, self.child_path(line), source)

    def run(self, get_event: Callable[[], Any]) -> None:
        """Read every event of one document (``get_event`` returns them in turn)."""
        stack, scalars = self.stack, _Scalars(self.problems)
        fast, scalar_value = scalars.fast, scalars.value
        first_chars = _FIRST
        documents = 0
        while True:
            ev = get_event()
            cls = ev.__class__
            if cls is _ScalarEvent:  # the common event, handled inline
                line = ev.start_mark.line + 1
                if not stack:
                    self.count += 1
                    self.root = scalar_value(ev, line, ())
                    continue
                top = stack[-1]
                key = top.key
                if ev.tag is not None:
                    value = _SLOW
                else:
                    value = ev.value
                    if ev.implicit[0] and (not value or value[0] in first_chars):
                        value = fast(ev)  # a plain scalar that a resolver may read
                if top.is_map and key is None:  # a key
                    if value.__class__ is not str or value in top.lines:
                        if value is _SLOW:
                            value = scalar_value(ev, line, top.path)
                        self.key(top, value, ev.value, line)
                    else:
                        top.lines[value] = line
                        top.key = value
                    continue
                self.count += 1
                if self.count > MAX_NODES:
                    raise _too_large(line)
                if value is _SLOW or ev.anchor is not None:
                    path = self.child_path(line) if top.is_map else (*top.path, len(top.value))
                    if value is _SLOW:
                        value = scalar_value(ev, line, path)
                    if value is _MERGE_KEY:
                        value = "<<"
                    if ev.anchor is not None:
                        self.anchors[ev.anchor] = (value, path, 1)
                    if top.is_map and key.__class__ is not str:
                        self.attach(value, line, path)  # a merge key's value, or dropped
                        continue
                if not top.is_map:
                    top.lines.append(line)
                    top.value.append(value)
                elif key.__class__ is str:
                    top.key = None
                    top.value[key] = value
                else:  # a merge key's value, or a dropped one
                    self.attach(value, line, self.child_path(line))
            elif cls is _MappingStart or cls is _SequenceStart:
                self.start(ev, ev.start_mark.line + 1, cls is _MappingStart)
            elif cls is _MappingEnd or cls is _SequenceEnd:
                top = stack.pop()
                if top.merges or top.anchor is not None or not stack:
                    stack.append(top)
                    self.end()
                    continue
                parent = stack[-1]  # the common end, inline: into a list or under a key
                if not parent.is_map:
                    parent.value.append(top.value)
                elif parent.key.__class__ is str:
                    parent.value[parent.key] = top.value
                    parent.key = None
                else:
                    self.attach(top.value, top.line, top.path)
            elif cls is _AliasEvent:
                self.alias(ev, ev.start_mark.line + 1)
            elif cls is _DocumentStart:
                documents += 1
                if documents > 1:
                    raise _fatal(
                        ev.start_mark.line + 1, (), "expected one YAML document, found a second one"
                    )
            elif cls is _StreamEnd:
                return
