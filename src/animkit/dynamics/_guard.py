"""The guards of :func:`animkit.dynamics.simulate`'s steps: a step that gains energy is done
as two halves, and a step that still moves a parameter absurdly far is refused.

The leapfrog's kicks are explicit in the velocity at one end: where a light segment (a
finger, a toe: inertias of 1e-4 kg m² and less) hangs on a heavy one that an impact sets
turning, the velocity terms couple them by h |ṗ| |∂M/∂p| |M⁻¹| > 1 and the step amplifies
the light segment's motion, many times over in one step. A stable step keeps the energy of
a passive figure within its O(h²) error, so a step that gains more than the forces' work
and a small fraction of the figure's energy scale is repeated as two halves, recursively,
until it does not (at most 2^SPLITS pieces): the shorter steps are stable, and the halving
happens only around the impacts that need it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from animkit.errors import InputError
from animkit.skeleton import Skeleton
from animkit.typing import FloatArray

__all__ = ["JUMP", "SPLITS", "advance", "check_step"]

SPLITS = 6  # a step whose energy jumps is done as two halves, at most this deep (64 x)
JUMP = 1e-3  # a jump: a gain above this x (m |g| L + kinetic energy) in one step

State = tuple[FloatArray, FloatArray, FloatArray]


def advance(
    step: Callable[[float, FloatArray, FloatArray, FloatArray, float], State],
    accept: Callable[[float, FloatArray, FloatArray, FloatArray, State], bool],
    flight: Any,
    t: float,
    p: FloatArray,
    pd: FloatArray,
    momentum: FloatArray,
    h: float,
    depth: int = 0,
) -> State:
    """(p, ṗ, π) after ``step`` over h from (p, ṗ, π) at t, as two halves (recursively)
    where ``accept`` refuses the whole step. ``flight`` (None or an object with a
    ``momentum`` the step updates) is put back before the halves."""
    saved = None if flight is None else flight.momentum
    try:
        new = step(t, p, pd, momentum, h)
    except np.linalg.LinAlgError:  # a singular pose, reached by a diverging step
        if depth >= SPLITS:
            raise InputError(
                f"simulate: the mass matrix became singular at t = {t:g} s (a joint at "
                "gimbal lock, or the motion diverged); give more substeps or a shorter dt"
            ) from None
        new = (np.full_like(p, np.nan),) * 3
    if depth >= SPLITS or accept(t, p, pd, momentum, new):
        return new
    if flight is not None:
        flight.momentum = saved
    half = 0.5 * h
    p, pd, momentum = advance(step, accept, flight, t, p, pd, momentum, half, depth + 1)
    return advance(step, accept, flight, t + half, p, pd, momentum, half, depth + 1)


def check_step(
    sk: Skeleton,
    lengths: NDArray[np.bool_],
    p: FloatArray,
    p_new: FloatArray,
    step: int,
    t: float,
    h: float,
    substeps: int,
) -> None:
    """Refuse a step (numbered from 1, at t) that moved an angle by more than half a turn
    or a length (``lengths`` (P,) True) by more than the figure's size: it diverged."""
    move = np.abs(p_new - p)
    limit = np.where(lengths, sk.characteristic_length, math.pi)
    bad = np.flatnonzero(~(move <= limit))
    if bad.size:
        i = int(bad[0])
        raise InputError(
            f"simulate: step {step} (t = {t:g} s) moved parameter {sk.param_names[i]!r} by "
            f"{move[i]:g} (at most {limit[i]:g} expected): the motion diverged at the step "
            f"{h:g} s; give more substeps (e.g. substeps={4 * substeps}) or a shorter dt"
        )
