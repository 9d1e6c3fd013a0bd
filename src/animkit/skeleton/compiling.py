"""A line on stderr while the compiled kernels compile (the first run on an empty cache).

Numba compiles a kernel at its first call and caches the machine code; a later run loads
it in a fraction of a second. :func:`first_call` runs a kernel and, when the call is the
dispatcher's first in this process and it has not returned after ``NOTICE_AFTER`` seconds
(so it is compiling, not loading), says so once per process, so that a fresh install does
not sit silent for half a minute.
"""

from __future__ import annotations

import sys
import threading
from typing import Any

__all__ = ["NOTICE_AFTER", "first_call"]

NOTICE_AFTER = 2.0  # seconds
_said = threading.Event()


def _notice() -> None:
    if not _said.is_set():
        _said.set()
        print(
            "animkit: preparing the compiled kernels (the first run compiles them, later runs "
            "load them from the cache)...",
            file=sys.stderr,
            flush=True,
        )


_warm: set[Any] = set()  # the dispatchers called once in this process


def first_call(dispatcher: Any, *args: Any) -> Any:
    """``dispatcher(*args)``, announcing a long compilation on stderr."""
    if dispatcher in _warm or _said.is_set():
        return dispatcher(*args)
    timer = threading.Timer(NOTICE_AFTER, _notice)
    timer.daemon = True
    timer.start()
    try:
        out = dispatcher(*args)
    finally:
        timer.cancel()
    _warm.add(dispatcher)
    return out
