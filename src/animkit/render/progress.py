"""A one-line progress bar on stderr for long renders."""

from __future__ import annotations

import sys
import time
from typing import IO

__all__ = ["Progress"]


class Progress:
    """A one-line progress bar on stderr: ``rendering  42/120 [====    ] 35% 58.1 fps``.

    ``enabled=None`` shows it only when the stream is a terminal; a bar appears only once
    the work has taken longer than ``delay`` seconds, so short renders print nothing.
    """

    def __init__(
        self,
        total: int | None,
        enabled: bool | None = None,
        *,
        label: str = "rendering",
        stream: IO[str] | None = None,
        delay: float = 0.5,
    ) -> None:
        self.stream = stream if stream is not None else sys.stderr
        if enabled is None:
            isatty = getattr(self.stream, "isatty", None)
            enabled = bool(isatty()) if callable(isatty) else False
        self.enabled = enabled
        self.total = total
        self.label = label
        self.delay = delay
        self.done = 0
        self.shown = False
        self._start = time.perf_counter()
        self._last = 0.0
        self._drawn = -1

    def update(self, n: int = 1) -> None:
        """Count ``n`` more frames; redraw at most ten times a second."""
        self.done += n
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self._start < self.delay or (now - self._last < 0.1 and self.done != self.total):
            return
        self._last = now
        self._draw(now)

    def _draw(self, now: float) -> None:
        elapsed = max(now - self._start, 1e-9)
        rate = self.done / elapsed
        if self.total:
            frac = min(self.done / self.total, 1.0)
            bar = "=" * int(24 * frac)
            text = (
                f"\r{self.label} {self.done}/{self.total} [{bar:<24}] {100 * frac:3.0f}% "
                f"{rate:.1f} fps"
            )
        else:
            text = f"\r{self.label} {self.done} frames {rate:.1f} fps"
        self.stream.write(text)
        self.stream.flush()
        self.shown = True
        self._drawn = self.done

    def close(self) -> None:
        """Finish the line (only if a bar was shown)."""
        if self.shown:
            if self._drawn != self.done:
                self._draw(time.perf_counter())
            self.stream.write("\n")
            self.stream.flush()
