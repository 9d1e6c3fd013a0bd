"""Blender's tridiagonal solve with handle limits, in either precision.

``tridiagonal_solve_with_limits`` of Blender's ``curve.cc`` solves the continuous-
acceleration system for the handle heights, locks every height that leaves its limits
at the limit, releases a locked one that wants to move back inside, and repeats until
nothing changes. Each step looks at every unknown on its own, so the loop here does each
step for all unknowns at once; the arithmetic follows the dtype of the inputs (float32:
Blender's own numbers, float64: the same algorithm exactly) through
:func:`animkit.curves._tridiag.solve_cyclic`.
"""

from __future__ import annotations

from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from animkit.curves._tridiag import solve_cyclic

__all__ = ["join_cycle_ends", "solve_with_limits"]

F = TypeVar("F", bound=np.floating)


def join_cycle_ends(
    hmin: list[np.float32] | NDArray[F], hmax: list[np.float32] | NDArray[F]
) -> None:
    """In a full cycle the last key is the first one again: the first unknown takes the
    tighter of the two ends' limits (in place; lists of C floats or arrays)."""
    hmin[0] = max(hmin[0], hmin[-1])
    hmax[0] = min(hmax[0], hmax[-1])


def solve_with_limits(
    a: NDArray[F],
    b: NDArray[F],
    c: NDArray[F],
    d: NDArray[F],
    hmin: NDArray[F],
    hmax: NDArray[F],
    block: NDArray[np.intp] | None = None,
    blocks: int = 1,
) -> NDArray[F] | None:
    """Heights h (n,) with ``a[i] h[i-1] + b[i] h[i] + c[i] h[i+1] = d[i]`` (cyclic
    indices) where they stay in ``[hmin, hmax]``, limited where they do not.

    ``block`` (n,) names each unknown's independent block (default: one block); blocks lie
    end to end (``a`` at a block's start and ``c`` at its end are 0) and each goes through
    Blender's lock and release steps as if solved alone; a settled block is left as it
    is. Returns None when the system is singular (non-finite heights).
    """
    n = b.size
    if block is None:
        block = np.zeros(n, dtype=np.intp)
    a0, b0, c0, d0 = a.copy(), b.copy(), c.copy(), d.copy()
    a, b, c, d = a.copy(), b.copy(), c.copy(), d.copy()
    is_locked = np.zeros(n, dtype=bool)
    unlocks = np.zeros(n, dtype=np.int64)
    running = np.ones(blocks, dtype=bool)
    prev = (np.arange(n) - 1) % n
    nxt = (np.arange(n) + 1) % n

    def per_block(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
        if blocks == 1:
            return np.array([mask.any()])
        return np.bincount(block[mask], minlength=blocks) > 0

    h: NDArray[F] = np.zeros(n, dtype=b.dtype)
    for _ in range(64 * n + 64):  # Blender loops until settled; this bound is never reached
        new = solve_cyclic(a, b, c, d[:, None])[:, 0]
        if not np.all(np.isfinite(new)):
            return None
        live = running[block]
        h = np.where(live, new, h).astype(b.dtype)
        # lock the heights out of their limits; where only zero targets are out, all of them
        out = ~((h >= hmin) & (h <= hmax)) & live
        overshoot = per_block(out)
        target = np.where(h > hmax, hmax, hmin)
        lock = out & (target != 0.0)
        lock |= out & (overshoot & ~per_block(lock))[block]
        locked = per_block(lock)
        if lock.any():
            is_locked |= lock
            a[lock], c[lock], b[lock], d[lock] = 0.0, 0.0, 1.0, target[lock]
        # where nothing was locked: release the locked heights that pull back inside
        with np.errstate(all="ignore"):
            state = a0 * h[prev] + b0 * h + c0 * h[nxt] - d0
            relax = -state * b0
        free = is_locked & (unlocks < 2) & live & ~locked[block]
        free &= ((relax > 0) & (h < hmax)) | ((relax < 0) & (h > hmin))
        unlocked = per_block(free)
        if free.any():
            a[free], b[free], c[free], d[free] = a0[free], b0[free], c0[free], d0[free]
            is_locked[free] = False
            unlocks[free] += 1
        running &= overshoot | unlocked
        if not running.any():
            return h
    return h
