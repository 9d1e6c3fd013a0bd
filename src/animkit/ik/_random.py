"""Counter-based random numbers for restarts, identical in numpy and in compiled code.

A restart's start pose depends only on (seed, key of the problem, attempt, variable), where
the key is a hash of the problem's target numbers. So a problem gets the same restarts
whether it is solved alone or in a batch, by the numpy reference or the compiled solver.
SplitMix64 mixes the counters (uint64 arithmetic wraps, as intended).
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = ["problem_key_one", "problem_keys", "uniform", "uniform_one"]

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_ATTEMPT = np.uint64(0xD1B54A32D192ED03)
_VARIABLE = np.uint64(0x8CB92BA72F3D8DD7)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_SCALE = 1.0 / float(1 << 53)


def _mix(x: NDArray[np.uint64]) -> NDArray[np.uint64]:
    z = x + _GOLDEN
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


def problem_keys(seed: int, packed: NDArray[np.float64]) -> NDArray[np.uint64]:
    """(N,) keys of problems from their packed target numbers (N, T) and the seed."""
    bits = np.ascontiguousarray(packed, dtype=np.float64).view(np.uint64)
    key = np.full(bits.shape[0], np.uint64(seed & 0xFFFFFFFFFFFFFFFF), dtype=np.uint64)
    for k in range(bits.shape[1]):
        key = _mix(key ^ bits[:, k])
    return key


def uniform(keys: NDArray[np.uint64], attempt: int, n: int) -> NDArray[np.float64]:
    """(N, n) numbers in [0, 1) for the problems ``keys`` (N,) at restart ``attempt``."""
    base = _mix(keys ^ (np.full(keys.shape, attempt, dtype=np.uint64) * _ATTEMPT))
    var = (np.arange(n, dtype=np.uint64) + np.uint64(1)) * _VARIABLE
    out = _mix(base[:, None] ^ var[None, :]) >> _S11
    return out.astype(np.float64) * _SCALE


@numba.njit(cache=True, inline="always")
def _mix_one(x: np.uint64) -> np.uint64:
    z = x + np.uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@numba.njit(cache=True)
def uniform_one(key: np.uint64, attempt: int, i: int) -> float:
    """The number of :func:`uniform` for one problem, attempt and variable i."""
    base = _mix_one(key ^ (np.uint64(attempt) * np.uint64(0xD1B54A32D192ED03)))
    v = _mix_one(base ^ ((np.uint64(i) + np.uint64(1)) * np.uint64(0x8CB92BA72F3D8DD7)))
    return float(v >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@numba.njit(cache=True)
def problem_key_one(seed: np.uint64, bits: np.ndarray) -> np.uint64:
    """The key of :func:`problem_keys` for one problem (its target numbers' bits (T,))."""
    key = seed
    for k in range(bits.shape[0]):
        key = _mix_one(key ^ bits[k])
    return key
