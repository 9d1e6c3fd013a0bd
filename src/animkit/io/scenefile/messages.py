"""How the scene loader words its problems: field paths, suggestions, pydantic errors."""

from __future__ import annotations

import difflib
import os
import re
from collections.abc import Mapping, Sequence
from typing import Any

from animkit.io._scene_text import TextProblem
from animkit.io.scenefile import schema as S
from animkit.io.scenefile.settings import SceneProblem

__all__ = [
    "ALIASES",
    "DataPath",
    "clean_loc",
    "error_message",
    "format_path",
    "found",
    "known_list",
    "suggest",
    "text_problem",
    "unknown_name",
    "unusable_file_name",
]

DataPath = tuple[str | int, ...]

#: Names from the literature and from other tools -> the scene file's name for the same
#: thing, for "did you mean" (the Lagrange-multiplier method is SQP here; Blender's and
#: Maya's interpolation names; rotation forms).
ALIASES = {
    "lagrange_multipliers": "sqp",
    "lagrangian": "sqp",
    "lagrange": "sqp",
    "kkt": "sqp",
    "newton": "penalty",
    "gradient": "penalty",
    "gradient_descent": "penalty",
    "bfgs": "penalty",
    "optimization": "penalty",
    "jacobian": "differential",
    "pseudoinverse": "differential",
    "pseudo_inverse": "differential",
    "jacobian_transpose": "differential",
    "dls": "differential",
    "damped_least_squares": "differential",
    "least_squares": "differential",
    "resolved_rate": "differential",
    "spline": "cubic_spline",
    "natural_spline": "cubic_spline",
    "catmull": "catmull_rom",
    "catmullrom": "catmull_rom",
    "tcb": "kochanek_bartels",
    "kb": "kochanek_bartels",
    "constant_step": "step",
    "stepped": "step",
    "flat": "constant",
    "auto": "bezier",
    "smooth": "bezier",
    "spline_bezier": "bezier",
    "quaternion": "slerp",
    "nlerp": "slerp",
    "pchip": "monotone",
    "ball_socket": "ball",
    "spherical": "ball",
    "hinge": "revolute",
    "continuous": "revolute",
    "slider": "prismatic",
    "floating": "free",
    "cube": "box",
}


def format_path(path: Sequence[str | int]) -> str:
    """``("objects", 2, "keys", 3, "time")`` -> ``"objects[2].keys[3].time"`` (drops the
    ``<tag>`` parts of pydantic locations)."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part.startswith("<") and part.endswith(">") and part != "<<":
            continue
        else:
            out += f".{part}" if out else part
    return out


def clean_loc(loc: Sequence[str | int]) -> DataPath:
    return tuple(
        p for p in loc if not (isinstance(p, str) and p.startswith("<") and p.endswith(">"))
    )


def text_problem(name: str, problem: TextProblem) -> SceneProblem:
    """A :class:`SceneProblem` of ``name`` from a problem found while reading its text."""
    return SceneProblem(name, problem.line, format_path(problem.path), problem.message)


def unusable_file_name(value: str) -> bool:
    """True for a name no file can have: blank, with a NUL byte, or with characters the
    file system's encoding cannot write (a lone surrogate such as ``"\\ud800"`` from a
    JSON escape), which the operating system would refuse with a ValueError."""
    if "\x00" in value or not value.strip():
        return True
    try:
        os.fsencode(value)
    except UnicodeError:
        return True
    return False


def suggest(name: object, known: Sequence[str]) -> str:
    """`` (did you mean 'x'?)`` for the known name closest to ``name`` (by
    :data:`ALIASES`, then by spelling), or ""."""
    if not isinstance(name, str):
        return ""
    alias = ALIASES.get(name.strip().lower().replace("-", "_").replace(" ", "_"))
    if alias is not None and alias in known:
        return f" (did you mean {alias!r}?)"
    close = difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def known_list(names: Sequence[str], limit: int = 40) -> str:
    names = list(names)
    if not names:
        return "none"
    if len(names) <= limit:
        return ", ".join(names)
    return ", ".join(names[:limit]) + f", ... ({len(names) - limit} more)"


def unknown_name(what: str, name: str, known: Sequence[str], hint: str = "") -> str:
    """``unknown {what} 'name' (did you mean ...){hint}; known {what}s: ...``."""
    return (
        f"unknown {what} {name!r}{suggest(name, known)}{hint}; known {what}s: {known_list(known)}"
    )


def found(value: object) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return f"the number {value!r}"
    if isinstance(value, str):
        shown = value if len(value) <= 40 else value[:40] + "..."
        return f"the string {shown!r}"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "a mapping" if value else "an empty mapping"
    return type(value).__name__


_TYPE_WORDS = {
    "float_type": "a number",
    "float_parsing": "a number",
    "int_type": "an integer",
    "int_parsing": "an integer",
    "int_from_float": "an integer",
    "string_type": "a string",
    "bool_type": "true or false",
    "list_type": "a list",
    "dict_type": "a mapping",
    "model_type": "a mapping",
    "model_attributes_type": "a mapping",
    "none_required": "null",
}
_BOUNDS = {
    "greater_than": ("gt", "greater than"),
    "greater_than_equal": ("ge", "at least"),
    "less_than": ("lt", "less than"),
    "less_than_equal": ("le", "at most"),
}


def error_message(err: Mapping[str, Any]) -> str:
    """A pydantic error as the loader says it: what was expected, what was found."""
    kind = str(err["type"])
    ctx = err.get("ctx") or {}
    value = err.get("input")
    loc = clean_loc(err["loc"])
    field = next((p for p in reversed(loc) if isinstance(p, str)), "value")
    if kind == "missing":
        return "required field missing"
    if kind == "extra_forbidden":
        known = S.fields_at(tuple(err["loc"][:-1])) or []
        name = loc[-1] if loc else "?"
        return f"unknown field {name!r}{suggest(name, known)}; known fields: {known_list(known)}"
    if kind == "literal_error":
        choices = re.findall(r"'([^']*)'", str(ctx.get("expected", "")))
        if isinstance(value, str):
            return (
                f"unknown {field} {value!r}{suggest(value, choices)}; known: {known_list(choices)}"
            )
        return f"expected one of {known_list(choices)}, found {found(value)}"
    if kind in _BOUNDS:
        key, words = _BOUNDS[kind]
        return f"must be {words} {ctx.get(key)!r}, found {found(value)}"
    if kind in ("too_short", "too_long"):
        if isinstance(value, list):
            if "min_length" in ctx and kind == "too_short":
                return f"expected at least {ctx['min_length']} items, found {len(value)}"
            return f"expected at most {ctx.get('max_length')} items, found {len(value)}"
        if isinstance(value, str) and kind == "too_short":
            return "expected a non-empty string"
        return f"too long: at most {ctx.get('max_length')} characters"
    if kind == "string_too_long":
        n = len(value) if isinstance(value, str) else "?"
        return f"too long: {n} characters, at most {ctx.get('max_length')}"
    if kind == "string_too_short":
        return "expected a non-empty string"
    if kind == "string_pattern_mismatch":
        return f"expected a name without '/' and without spaces at either end, found {value!r}"
    if kind == "finite_number":
        return f"expected a finite number, found {value!r}"
    if kind == "one_kind":
        return str(err["msg"])
    if kind == "channel_kind":
        if isinstance(value, dict):
            fields = ", ".join(str(k) for k in value) or "none"
            return f"{err['msg']}; found the fields {fields}"
        return f"{err['msg']}; found {found(value)}"
    if kind in _TYPE_WORDS:
        return f"expected {_TYPE_WORDS[kind]}, found {found(value)}"
    msg = str(err["msg"]).replace("Input should be", "expected")
    return f"{msg}, found {found(value)}"
