"""Structure-aware mutations for the fuzzing harness (``scripts/fuzz.py``, ``tests/fuzz``).

Every mutator takes a :class:`random.Random` and returns a new value; none keeps state, so an
input is reproduced from its seed alone. The mutations are the classes of hostile input the
loaders must survive: numbers at and past every limit (1e300, 1e-320, 1e999, NaN, digits
that ``str.isdigit`` accepts and ``int`` refuses, integers of thousands of digits), names
repeated thousands of times, nesting thousands deep, truncation, stray bytes and line breaks.
"""

from __future__ import annotations

import json
import math
import random
import re
from typing import Any

#: Numbers as text: the edges of float64, of the loaders' limits, and things that are not
#: numbers but look like them.
NUMBERS = (
    "0",
    "-0",
    "1",
    "-1",
    "0.5",
    "1e-320",
    "1e-300",
    "5e-324",
    "1e300",
    "-1e300",
    "1.7976931348623157e308",
    "1e308",
    "1e999",
    "-1e999",
    "1e7",
    "1e12",
    "1e13",
    "10000000",
    "1000001",
    "1000000",
    "64000001",
    "4294967296",
    "9" * 40,
    "1" + "0" * 5000,
    "nan",
    "NaN",
    "inf",
    "-inf",
    "Infinity",
    "²",
    "¹⁶",
    "٣",
    "1_000",
    "0x10",
    "1e",
    ".",
    "-",
    "+.e5",
    "",
    " ",
    "1,5",
    "\x00",
    "１２",
    "0.001",
    "3e-7",
)
#: Values for tree mutations (scene and glTF documents).
VALUES: tuple[Any, ...] = (
    0,
    -1,
    1,
    2,
    10_000_000,
    -10_000_000,
    2**31,
    2**53 + 1,
    10**40,
    0.0,
    1e-320,
    1e300,
    -1e300,
    1e-7,
    0.001,
    float("inf"),
    float("nan"),
    True,
    False,
    None,
    "",
    "x",
    "../../etc/passwd",
    "/dev/zero",
    "²",
    "a\x00b",
    "\ud800",
    "é" * 300,
    [],
    {},
    [0, 0, 0],
    [1e300, 1e300, 1e300],
    [16384, 16384],
    [0, 10_000_000],
    {"keys": []},
)
_TOKEN = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


def number(rng: random.Random) -> str:
    """A number (or a near-number) as text."""
    if rng.random() < 0.7:
        return rng.choice(NUMBERS)
    return repr(
        rng.choice((rng.uniform(-1e6, 1e6), rng.gauss(0, 1), float(f"1e{rng.randint(-330, 330)}")))
    )


def value(rng: random.Random) -> Any:
    """A hostile plain-data value (some nested)."""
    r = rng.random()
    if r < 0.6:
        return rng.choice(VALUES)
    if r < 0.75:
        depth = rng.choice((10, 63, 64, 65, 200, 3000))
        nested: Any = 0
        for _ in range(depth):
            nested = [nested] if rng.random() < 0.5 else {"a": nested}
        return nested
    if r < 0.85:
        return [rng.choice(VALUES[:16]) for _ in range(rng.choice((1, 3, 4, 1000)))]
    return {rng.choice(("a", "time", "value", "keys", "name")): rng.choice(VALUES)}


def replace_numbers(rng: random.Random, text: str, count: int = 1) -> str:
    """Replace ``count`` number tokens of ``text`` with hostile numbers."""
    spans = [m.span() for m in _TOKEN.finditer(text)]
    if not spans:
        return text
    chosen = sorted(rng.sample(spans, min(count, len(spans))), reverse=True)
    for start, end in chosen:
        text = text[:start] + number(rng) + text[end:]
    return text


def text_edit(rng: random.Random, text: str) -> str:
    """One blind edit: truncate, delete, duplicate or insert bytes, lines or breaks."""
    if not text:
        return rng.choice(("\x00", "\ufeff", "\n" * 3, "{"))
    kind = rng.randrange(9)
    i = rng.randrange(len(text) + 1)
    j = min(len(text), i + rng.choice((1, 2, 8, 64, 1000)))
    if kind == 0:
        return text[:i]
    if kind == 1:
        return text[:i] + text[j:]
    if kind == 2:
        return text[:i] + text[i:j] * rng.choice((2, 10, 1000)) + text[i:]
    if kind == 3:
        extra = rng.choice(("\x00", "\r", "\n", "\r\n", "\t", "\x0c", "\u2028", "\x85", "\ufeff"))
        return text[:i] + extra + text[i:]
    if kind == 4:
        extra = rng.choice(("{", "}", "[", "]", ":", '"', "'", "&a", "*a", "<", ">", "&#0;", "#"))
        return text[:i] + extra + text[i:]
    if kind == 5:
        extra = "".join(
            chr(rng.choice((rng.randrange(32, 127), rng.randrange(0x80, 0x3000)))) for _ in range(8)
        )
        return text[:i] + extra + text[i:]
    lines = text.splitlines(keepends=True)
    if not lines:
        return text
    a = rng.randrange(len(lines))
    b = rng.randrange(len(lines))
    if kind == 6:
        del lines[a]
    elif kind == 7:
        lines.insert(b, lines[a])
    else:
        lines[a], lines[b] = lines[b], lines[a]
    return "".join(lines)


# ---------------------------------------------------------------------------- trees
def paths(data: Any) -> list[tuple[Any, ...]]:
    """Every path into plain data (dict keys and list indices), the root included."""
    most = 20_000
    out: list[tuple[Any, ...]] = []
    todo: list[tuple[Any, tuple[Any, ...]]] = [(data, ())]
    while todo and len(out) < most:
        node, path = todo.pop()
        out.append(path)
        # only the last children pushed can still be popped before `most` paths are out:
        # the others are not pushed (the same paths, in bounded memory for a huge list)
        room = most - len(out)
        if isinstance(node, dict):
            keys = list(node)[-room:] if room else []
            todo.extend((node[k], (*path, k)) for k in keys)
        elif isinstance(node, list):
            todo.extend((node[i], (*path, i)) for i in range(max(0, len(node) - room), len(node)))
    return out


def _get(data: Any, path: tuple[Any, ...]) -> Any:
    for p in path:
        data = data[p]
    return data


def tree_edit(rng: random.Random, data: Any) -> Any:
    """One structure-aware edit of plain data (edited in place where possible; returned)."""
    all_paths = paths(data)
    path = rng.choice(all_paths)
    node = _get(data, path)
    kind = rng.randrange(8)
    if not path:
        return value(rng) if kind == 0 else data
    parent = _get(data, path[:-1])
    key = path[-1]
    if kind <= 2:  # replace by a hostile value
        parent[key] = value(rng)
    elif kind == 3:  # numbers nudged or blown up
        if isinstance(node, int | float) and not isinstance(node, bool):
            parent[key] = node * rng.choice((-1, 0, 10, 1e6, 1e300, 1e-300)) + rng.choice(
                (0, 1, 1e7)
            )
        else:
            parent[key] = rng.choice(VALUES)
    elif kind == 4:  # delete
        del parent[key]
    elif kind == 5:  # duplicate a list entry or copy a value to another key
        if isinstance(parent, list):
            parent.insert(rng.randrange(len(parent) + 1), copy_value(node))
        else:
            other = rng.choice(list(parent))
            parent[other] = copy_value(node)
    elif kind == 6:  # many copies of an entry (thousands of repeated names)
        if isinstance(parent, list):
            parent.extend(copy_value(node) for _ in range(rng.choice((2, 100, 3000))))
        else:
            parent[str(key) + rng.choice(("", "_", "x"))] = copy_value(node)
    else:  # rename a key / change a type
        if isinstance(parent, dict):
            new = rng.choice((str(key).upper(), str(key)[:-1], str(key) + "s", "", "<<", "a/b"))
            parent[new] = parent.pop(key)
        else:
            parent[key] = _text(node) if not isinstance(node, str) else [node]
    return data


def _text(node: Any) -> str:
    try:
        return str(node)[:1000]
    except RecursionError:
        return "deep"


def copy_value(node: Any, depth: int = 0) -> Any:
    """A copy of plain data; below 200 levels, values are shared, not copied (a deep value
    copied thousands of times would otherwise cost a recursion error each time)."""
    if depth > 200:
        return node
    if isinstance(node, dict):
        return {k: copy_value(v, depth + 1) for k, v in node.items()}
    if isinstance(node, list):
        return [copy_value(v, depth + 1) for v in node]
    return node


# ----------------------------------------------------------------------- writing
#: Most values a document is written with by the dumpers (shared deep values repeated
#: thousands of times would expand to millions) and most characters of a document.
MAX_VALUES = 200_000
MAX_CHARS = 2_000_000


def _count(data: Any, cap: int) -> int:
    """How many values ``data`` holds, shared ones counted each time, up to ``cap``."""
    n = 0
    todo = [data]
    while todo and n < cap:
        node = todo.pop()
        n += 1
        if isinstance(node, dict):
            todo.extend(node.values())
        elif isinstance(node, list):
            todo.extend(node)
    return n


def dump_document(rng: random.Random, data: Any, fmt: str) -> str:
    """Plain data as JSON or YAML text (deep data as flow-style text, without recursion;
    data of more than :data:`MAX_VALUES` values as flow-style text cut at
    :data:`MAX_CHARS`, itself a hostile input)."""
    if _count(data, MAX_VALUES + 1) > MAX_VALUES:
        return flow(data)
    try:
        if fmt == "json":
            return json.dumps(data, allow_nan=True)
        import yaml

        return yaml.dump(  # libyaml's emitter where PyYAML has it: 3x the Python one
            data,
            Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper),
            allow_unicode=rng.random() < 0.5,
            default_flow_style=rng.choice((None, True, False)),
        )
    except (RecursionError, ValueError, TypeError):
        return flow(data)
    except Exception:
        return flow(data)


class _Raw(str):
    """Text already written (punctuation), as opposed to a value still to write."""


def _plain(data: Any) -> bool:
    """True when ``json.dumps`` writes ``data`` as :func:`flow_iterative` does: at most
    :data:`MAX_VALUES` values (shared ones counted each time), only str keys, no int of
    13,000 bits or more, nothing but dicts, lists, str, int, float, bool and None."""
    n = 0
    todo = [data]
    while todo:
        node = todo.pop()
        n += 1
        if n > MAX_VALUES:
            return False
        if isinstance(node, dict):
            if not all(type(k) is str for k in node):
                return False
            todo.extend(node.values())
        elif isinstance(node, list):
            todo.extend(node)
        elif isinstance(node, int) and not isinstance(node, bool):
            if node.bit_length() >= 13_000:
                return False
        elif node is not None and not isinstance(node, str | float | bool):
            return False
    return True


def flow(data: Any) -> str:
    """JSON (also YAML flow style), cut after :data:`MAX_CHARS` characters: by
    ``json.dumps`` where that writes the same text (:func:`_plain`, and not too deep), else
    by :func:`flow_iterative`."""
    if _plain(data):
        try:
            return json.dumps(data, ensure_ascii=False)[:MAX_CHARS]
        except (RecursionError, ValueError):
            pass
    return flow_iterative(data)


def flow_iterative(data: Any) -> str:
    """JSON (also YAML flow style) written iteratively, for data too deep for json.dumps;
    cut after :data:`MAX_CHARS` characters."""
    out: list[str] = []
    todo: list[Any] = [data]
    written = 0
    while todo and written < MAX_CHARS:
        item = todo.pop()
        if isinstance(item, _Raw):
            out.append(item)
        elif isinstance(item, dict):
            parts: list[Any] = []
            for i, (k, v) in enumerate(item.items()):
                key = json.dumps(str(k), ensure_ascii=False)
                parts += [_Raw(("" if i == 0 else ", ") + key + ": "), v]
            todo += [_Raw("}"), *reversed(parts), _Raw("{")]
        elif isinstance(item, list):
            parts = []
            for i, v in enumerate(item):
                parts += [_Raw("" if i == 0 else ", "), v]
            todo += [_Raw("]"), *reversed(parts), _Raw("[")]
        elif item is None or isinstance(item, bool):
            out.append("null" if item is None else "true" if item else "false")
        elif isinstance(item, int):
            out.append(str(item) if item.bit_length() < 13_000 else "1e4000")
        elif isinstance(item, float):
            out.append(repr(item) if math.isfinite(item) else json.dumps(item))
        else:
            try:
                out.append(json.dumps(item, ensure_ascii=False))
            except (TypeError, ValueError):
                out.append("null")
        written += len(out[-1]) if out else 0
    return "".join(out)[:MAX_CHARS]
