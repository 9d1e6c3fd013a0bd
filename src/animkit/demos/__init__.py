"""Built-in demos: scenes that the command line runs with no files needed."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from animkit.errors import UnknownNameError

__all__ = ["DEMOS", "run_demo"]


def _curves(out: Path) -> Path:
    from animkit.demos.curves import write_curves_demo

    return write_curves_demo(out)


#: name -> (default output file, function writing it, one-line description)
DEMOS: dict[str, tuple[str, Callable[[Path], Path], str]] = {
    "curves": (
        "curves.png",
        _curves,
        "every interpolation through one set of keys, drawn as a graph editor draws them",
    ),
}


def run_demo(name: str, out: str | Path | None = None) -> Path:
    """Run the demo ``name`` and return the path of what it wrote."""
    if name not in DEMOS:
        raise UnknownNameError(f"unknown demo {name!r}; known demos: {', '.join(sorted(DEMOS))}")
    default, fn, _ = DEMOS[name]
    return fn(Path(out) if out is not None else Path(default))
