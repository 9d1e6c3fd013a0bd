"""The scene YAML reader's scalars agree with PyYAML's safe_load (the reference) wherever
both read plain data: the fast paths (quoted strings, plain words no resolver looks at,
decimal numbers, the cache of words met before) give what PyYAML's resolver gives."""

from __future__ import annotations

import datetime

import yaml
from hypothesis import given
from hypothesis import strategies as st

from animkit.io._scene_text import read_yaml

WORDS = st.text(alphabet="0123456789.-+_:eExXoObB~yYnNtTfF abc", min_size=1, max_size=8)


def _plain(v: object) -> bool:
    return not isinstance(v, datetime.date | bytes) and not (
        isinstance(v, int) and not isinstance(v, bool) and len(str(abs(v))) > 30
    )


@given(st.lists(WORDS, min_size=1, max_size=12), st.booleans())
def test_scalars_read_as_pyyaml_reads_them(words: list[str], flow: bool) -> None:
    items = [w.strip() for w in words if w.strip() and not w.strip().startswith(("-", "? "))]
    items = [w for w in items if ": " not in w and not w.endswith(":") and "#" not in w]
    text = ("[" + ", ".join(items) + "]") if flow else "".join(f"- {w}\n" for w in items)
    text += "\n" if flow else ""
    try:
        expected = yaml.safe_load(text)
    except yaml.YAMLError:
        return
    if expected is None or not all(_plain(v) for v in expected):
        return
    got = read_yaml(text).data
    assert [type(v) for v in got] == [type(v) for v in expected]
    assert [repr(v) for v in got] == [repr(v) for v in expected]


def test_a_repeated_word_reads_the_same_from_the_cache() -> None:
    text = "".join(f"- {w}\n" for w in ["yes", "on", "0x1F", "1_000", "null", "1.5", ".inf"] * 3)
    got = read_yaml(text).data
    assert got == yaml.safe_load(text)
    assert [repr(v) for v in got[:7]] * 3 == [repr(v) for v in got]
