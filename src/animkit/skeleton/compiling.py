"""When to compile: the numpy path for small calls, and a line on stderr while the
compiled kernels compile (the first run on an empty cache).

Numba compiles a kernel at its first call and caches the machine code; a later run loads
it in a fraction of a second, but the first compilation costs seconds per kernel.
:func:`use_compiled` lets a caller with a numpy path run a small call in numpy while the
kernel has not been loaded in this process and has no entry in the compiled-code cache
(numba's ``cache_path``; a cached kernel loads in a fraction of a second). A call of at
most ``SMALL_WORK`` units (a unit is one primitive at one pose) costs far less in numpy
(about ten microseconds a unit) than the compilation, and the results are equal to
rounding. Once the small calls have spent ``SMALL_BUDGET`` units (about a second), or at
the first larger call, the kernel is compiled and used from then on: rent until the rent
reaches the price, so that a long-running process pays the compilation once and a short
one (a demo's first run) not at all.

:func:`first_call` runs a kernel and, when the call is the dispatcher's first in this
process and it has not returned after ``NOTICE_AFTER`` seconds (so it is compiling, not
loading), says so once per process, naming what the kernel is for (:func:`describe`), so
that a fresh install does not sit silent. A listener of numba's compile events says the
same once the compilations of this process (any kernel's: the renderer's too) have run
``NOTICE_AFTER`` seconds in all.
"""

from __future__ import annotations

import sys
import threading
import time
from pathlib import Path
from typing import Any

from numba.core import event

__all__ = [
    "NOTICE_AFTER",
    "SMALL_BUDGET",
    "SMALL_WORK",
    "describe",
    "first_call",
    "use_compiled",
]

NOTICE_AFTER = 2.0  # seconds
SMALL_WORK = 1 << 14  # units of a call that the numpy path takes while a kernel is cold
SMALL_BUDGET = 1 << 17  # units of small calls after which the kernel is compiled anyway
_said = threading.Event()


#: What a package's kernels do, in the notice of their first compilation.
_WHAT = {
    "curves": "the curve kernels",
    "dynamics": "the dynamics kernels (RNEA, CRBA, ABA)",
    "ik": "the IK solver",
    "render": "the renderer",
    "simulate": "the simulator",
    "skeleton": "forward kinematics",
    "spacetime": "the spacetime solver",
}


def describe(dispatcher: Any) -> str:
    """What a kernel is for, in words: "the renderer" for ``animkit.render.raster.…``."""
    module = getattr(getattr(dispatcher, "py_func", dispatcher), "__module__", None) or ""
    parts = module.split(".")
    if parts[0] == "animkit" and len(parts) > 1 and parts[1] in _WHAT:
        return _WHAT[parts[1]]
    return "animkit's kernels"


def _notice(dispatcher: Any = None) -> None:
    if not _said.is_set():
        _said.set()
        print(
            f"animkit: compiling {describe(dispatcher)} to machine code, once (a first run "
            "takes some seconds more; later runs load it from the cache)...",
            file=sys.stderr,
            flush=True,
        )


class _CompileNotice(event.Listener):
    """Says :func:`_notice` once the outermost compilations have run NOTICE_AFTER s."""

    def __init__(self) -> None:
        self.depth = 0
        self.spent = 0.0
        self.began = 0.0
        self.timer: threading.Timer | None = None
        self.compiling: Any = None  # the outermost dispatcher being compiled

    def on_start(self, ev: event.Event) -> None:
        self.depth += 1
        if self.depth > 1 or _said.is_set():
            return
        self.began = time.perf_counter()
        self.compiling = ev.data.get("dispatcher") if isinstance(ev.data, dict) else None
        left = NOTICE_AFTER - self.spent
        if left <= 0.0:
            _notice(self.compiling)
            return
        self.timer = threading.Timer(left, _notice, (self.compiling,))
        self.timer.daemon = True
        self.timer.start()

    def on_end(self, ev: event.Event) -> None:
        self.depth -= 1
        if self.depth > 0:
            return
        self.spent += time.perf_counter() - self.began
        if self.timer is not None:
            self.timer.cancel()
            self.timer = None


event.register("numba:compile", _CompileNotice())

_warm: set[Any] = set()  # the dispatchers called once in this process
_small: dict[Any, int] = {}  # units run in numpy in place of a cold dispatcher
_on_disk: set[Any] = set()  # the dispatchers found in the compiled-code cache


def _cached(dispatcher: Any) -> bool:
    """Whether the compiled-code cache holds an entry of the dispatcher's function."""
    try:
        folder = Path(dispatcher.stats.cache_path)
        func = dispatcher.py_func
    except AttributeError:
        return False
    stem = f"{func.__module__.rpartition('.')[2]}.{func.__qualname__}-"
    try:
        return any(f.name.endswith(".nbi") for f in folder.glob(stem + "*"))
    except OSError:
        return False


def use_compiled(
    dispatcher: Any, work: int, small: int | None = None, budget: int | None = None
) -> bool:
    """Whether a call of ``work`` units runs the compiled ``dispatcher`` (else its numpy
    path): yes once the dispatcher was called in this process or when the cache holds it,
    for a call of more than ``small`` units, and once small calls have spent ``budget``
    units (``SMALL_WORK`` and ``SMALL_BUDGET`` unless given: a caller whose unit is not
    a primitive-pose gives its own two figures)."""
    small = SMALL_WORK if small is None else small
    budget = SMALL_BUDGET if budget is None else budget
    if dispatcher in _warm or dispatcher in _on_disk or work > small:
        return True
    if dispatcher not in _small and _cached(dispatcher):
        _on_disk.add(dispatcher)
        return True
    spent = _small.get(dispatcher, 0) + work
    _small[dispatcher] = spent
    return spent > budget


def first_call(dispatcher: Any, *args: Any) -> Any:
    """``dispatcher(*args)``, announcing a long compilation on stderr."""
    if dispatcher in _warm or _said.is_set():
        return dispatcher(*args)
    timer = threading.Timer(NOTICE_AFTER, _notice, (dispatcher,))
    timer.daemon = True
    timer.start()
    try:
        out = dispatcher(*args)
    finally:
        timer.cancel()
    _warm.add(dispatcher)
    return out
