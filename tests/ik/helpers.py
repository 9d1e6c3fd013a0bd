"""Helpers shared by the IK tests."""

from __future__ import annotations

import numpy as np

from animkit.skeleton import Skeleton


def random_inside(
    sk: Skeleton, rng: np.random.Generator, n: int, spread: float = 1.0
) -> np.ndarray:
    """n poses (n, P) drawn inside the limits (infinite limits: rest +- spread)."""
    lo = np.where(np.isfinite(sk.lower), sk.lower, sk.rest - spread)
    hi = np.where(np.isfinite(sk.upper), sk.upper, sk.rest + spread)
    return rng.uniform(lo, hi, (n, sk.dof))


def inside_limits(sk: Skeleton, p: np.ndarray) -> bool:
    return bool(np.all(p >= sk.lower) and np.all(p <= sk.upper) and np.isfinite(p).all())
