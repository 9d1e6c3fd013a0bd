"""The warm start's key frames solved one after another in one compiled loop.

Each key frame is solved alone (no smoothness, no contacts), from the answer of the key
before, by the same projected Levenberg-Marquardt steps as the whole clip
(:class:`animkit.mocap._solve._Steps` on one frame): the compiled evaluator
(:func:`animkit.mocap._kernel.evaluate`), the held-unknown solve
(:func:`animkit.mocap._compact.held_kernel`) for the box of the joint limits, a damping that
falls by 3 on success and grows by 4 on failure, and a stop on a relative decrease below the
tolerance. :func:`animkit.mocap._solve.warm_start` runs the same steps from Python, key by
key, as its reference (the tests compare them).
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

from animkit.mocap._compact import held_kernel
from animkit.mocap._kernel import evaluate

__all__ = ["solve_keys"]


@numba.njit(cache=True, nogil=True)
def _clip(x: Any, lo: Any, hi: Any, out: Any) -> None:  # pragma: no cover
    for i in range(x.shape[0]):
        out[i] = min(max(x[i], lo[i]), hi[i])


@numba.njit(cache=True, nogil=True)
def solve_keys(
    q0: Any, keys: Any, iterations: Any, box: Any, problem: Any, out: Any
) -> None:  # pragma: no cover
    """out (K, n): the key frames ``keys`` (K,) solved in turn from q0 (n,), key i with at
    most ``iterations[i]`` steps. ``box``: (tolerance, active-set rounds, lower (n,), upper
    (n,), the parameters' scales (n,)); ``problem``: as :func:`evaluate` takes it."""
    tolerance, rounds, lo, hi, scale = box
    con_r = problem[19]
    n = q0.shape[0]
    c = con_r.shape[0]
    q = np.empty((1, n))
    q_new = np.empty((1, n))
    _clip(q0, lo, hi, q[0])
    cost, cost_new = np.empty(1), np.empty(1)
    raw, raw_new = np.empty((1, c, 3)), np.empty((1, c, 3))
    h, h_new = np.empty((1, n, n)), np.empty((1, n, n))
    g, g_new = np.empty((1, n)), np.empty((1, n))
    diag = np.empty((1, n))
    b = np.zeros((1, n))
    held = np.empty((1, n), dtype=np.bool_)
    d = np.empty((1, n))
    step = np.empty((1, n))
    inv = np.empty((1, n * n))
    target = np.empty(n)
    kept = np.empty(1, dtype=np.bool_)
    everything = np.empty(0)
    for i in range(keys.shape[0]):
        k = keys[i]
        mu = 1e-4
        evaluate(q, k, problem, True, (cost, raw, h, g, kept), everything)
        for _it in range(iterations[i]):
            for j in range(n):
                diag[0, j] = mu * (h[0, j, j] + 1e-9 * scale[j] * scale[j])
                held[0, j] = (q[0, j] <= lo[j] and g[0, j] > 0) or (
                    q[0, j] >= hi[j] and g[0, j] < 0
                )
                d[0, j] = 0.0
            for _round in range(rounds):
                held_kernel(h, diag, b, g, held, d, step, inv)
                past = False
                for j in range(n):
                    target[j] = q[0, j] + step[0, j]
                    if not held[0, j] and (target[j] < lo[j] or target[j] > hi[j]):
                        past = True
                        held[0, j] = True
                        d[0, j] = min(max(target[j], lo[j]), hi[j]) - q[0, j]
                if not past:
                    break
            for j in range(n):
                q_new[0, j] = min(max(q[0, j] + step[0, j], lo[j]), hi[j])
            evaluate(q_new, k, problem, True, (cost_new, raw_new, h_new, g_new, kept), everything)
            settled = False
            better = np.isfinite(cost_new[0]) and cost_new[0] <= cost[0]
            if better:
                decrease = cost[0] - cost_new[0]
                q[:] = q_new
                cost[0] = cost_new[0]
                h[:] = h_new
                g[:] = g_new
                mu = max(mu / 3.0, 1e-12)
                settled = decrease <= tolerance * max(cost[0], 1e-30)
            else:
                mu *= 4.0
            if settled or (not better and mu > 1e2) or cost[0] < 1e-30:
                break
        out[i] = q[0]
