"""Piecewise-cubic evaluation: find the interval, then Horner. One path for every kind.

A piecewise cubic has breakpoints ``x`` (S + 1,) and per-segment power-basis coefficients
``c`` (S, 4, D): on segment i, with s = t - x[i] (seconds),

    v(t) = c[i, 0] + c[i, 1] s + c[i, 2] s**2 + c[i, 3] s**3.

Times before ``x[0]`` or after ``x[-1]`` are clamped to them (the callers map
extrapolation first). Two implementations share this contract:

* :func:`evaluate` — compiled with numba: one pass over the samples, the interval found by
  checking the previous sample's interval and its successor first (playback asks for
  sorted times), falling back to a binary search; parallel over blocks of samples.
* :func:`evaluate_reference` — plain numpy (``searchsorted`` + gather + Horner), the
  reference that the tests hold the compiled path to.
"""

from __future__ import annotations

import numba
import numpy as np

from animkit.skeleton.compiling import first_call, use_compiled
from animkit.typing import FloatArray

__all__ = [
    "evaluate",
    "evaluate_reference",
    "evaluate_scalar",
    "hermite_coefficients",
    "hermite_reference",
]


# Below this many samples the thread start-up costs more than it saves.
_PARALLEL_MIN = 1 << 15
_BLOCKS = 64
# While a kernel is cold (a first run), calls of up to _SMALL samples take the numpy
# reference (equal bit for bit) until they have spent _BUDGET samples, each call counting
# at least _CALL (numpy's overhead per call); see animkit.skeleton.compiling.use_compiled.
_SMALL = 1 << 14
_BUDGET = 1 << 21
_CALL = 256


@numba.njit(cache=True, nogil=True, fastmath=False, boundscheck=False)
def _find(x: FloatArray, tv: float, i: int, nseg: int) -> int:
    """Index i with x[i] <= tv < x[i+1] (clamped to [0, nseg-1]), trying ``i`` first."""
    if tv >= x[i]:
        if i + 1 >= nseg or tv < x[i + 1]:
            return i
        if i + 2 >= nseg or tv < x[i + 2]:
            return i + 1
        lo = i + 2
        hi = nseg - 1
    else:
        lo = 0
        hi = i - 1
    # binary search: largest k in [lo, hi] with x[k] <= tv (k = lo if none)
    while lo < hi:
        mid = (lo + hi + 1) >> 1
        if x[mid] <= tv:
            lo = mid
        else:
            hi = mid - 1
    return lo


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _clamp_time(tv: float, lo_t: float, hi_t: float) -> float:
    """``tv`` held to the keyed range [lo_t, hi_t]; NaN stays NaN (NaN in, NaN out)."""
    if tv < lo_t:
        return lo_t
    if tv > hi_t:
        return hi_t
    return tv


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _block_range(b: int, n: int) -> tuple[int, int]:
    """(start, stop) of block ``b`` of the ``_BLOCKS`` even blocks of ``n`` samples."""
    size = (n + _BLOCKS - 1) // _BLOCKS
    start = b * size
    return start, min(n, start + size)


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _eval_block(
    x: FloatArray, c: FloatArray, t: FloatArray, order: int, out: FloatArray, start: int, stop: int
) -> None:
    nseg: int = c.shape[0]
    d = c.shape[2]
    lo_t = x[0]
    hi_t = x[nseg]
    i = 0
    for n in range(start, stop):
        tv = _clamp_time(t[n], lo_t, hi_t)
        if tv != tv:
            for k in range(d):
                out[n, k] = np.nan
            continue
        i = _find(x, tv, i, nseg)
        s = tv - x[i]
        if order == 0:
            for k in range(d):
                out[n, k] = c[i, 0, k] + s * (c[i, 1, k] + s * (c[i, 2, k] + s * c[i, 3, k]))
        elif order == 1:
            for k in range(d):
                out[n, k] = c[i, 1, k] + s * (2.0 * c[i, 2, k] + s * 3.0 * c[i, 3, k])
        elif order == 2:
            for k in range(d):
                out[n, k] = 2.0 * c[i, 2, k] + s * 6.0 * c[i, 3, k]
        elif order == 3:
            for k in range(d):
                out[n, k] = 6.0 * c[i, 3, k]
        else:
            for k in range(d):
                out[n, k] = 0.0


@numba.njit(cache=True, nogil=True, parallel=True, boundscheck=False)
def _eval_parallel(
    x: FloatArray, c: FloatArray, t: FloatArray, order: int, out: FloatArray
) -> None:
    for b in numba.prange(_BLOCKS):
        start, stop = _block_range(b, t.shape[0])
        if start < stop:
            _eval_block(x, c, t, order, out, start, stop)


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _scalar_block(
    x: FloatArray, c: FloatArray, t: FloatArray, out: FloatArray, start: int, stop: int
) -> None:
    """Values of a one-component curve, ``c`` (S, 4): the playback hot path."""
    nseg: int = c.shape[0]
    lo_t = x[0]
    hi_t = x[nseg]
    i = 0
    xi = x[0]
    xn = x[1]
    for n in range(start, stop):
        tv = _clamp_time(t[n], lo_t, hi_t)
        if tv != tv:
            out[n] = np.nan
            continue
        if tv < xi or tv >= xn:
            i = _find(x, tv, i, nseg)
            xi = x[i]
            xn = x[i + 1]
        s = tv - xi
        out[n] = c[i, 0] + s * (c[i, 1] + s * (c[i, 2] + s * c[i, 3]))


@numba.njit(cache=True, nogil=True, parallel=True, boundscheck=False)
def _scalar_parallel(x: FloatArray, c: FloatArray, t: FloatArray, out: FloatArray) -> None:
    for b in numba.prange(_BLOCKS):
        start, stop = _block_range(b, t.shape[0])
        if start < stop:
            _scalar_block(x, c, t, out, start, stop)


def evaluate_scalar(x: FloatArray, c: FloatArray, t: FloatArray) -> FloatArray:
    """Values (N,) of a one-component piecewise cubic, ``c`` (S, 4) C-contiguous, at flat
    times ``t`` (N,); the same contract as :func:`evaluate` with order 0."""
    if not use_compiled(_scalar_block, max(t.shape[0], _CALL), _SMALL, _BUDGET):
        return evaluate_reference(x, c[:, :, None], t)[:, 0]
    out = np.empty(t.shape[0])
    if t.shape[0] >= _PARALLEL_MIN:
        _scalar_parallel(x, c, t, out)
    else:
        first_call(_scalar_block, x, c, t, out, 0, t.shape[0])
    return out


def evaluate(x: FloatArray, c: FloatArray, t: FloatArray, order: int = 0) -> FloatArray:
    """Evaluate the ``order``-th derivative at flat times ``t`` (N,); returns (N, D).

    ``x`` (S + 1,) and ``c`` (S, 4, D) must be float64 and C-contiguous.
    """
    if not use_compiled(_eval_block, max(t.shape[0] * c.shape[2], _CALL), _SMALL, _BUDGET):
        return evaluate_reference(x, c, t, order)
    out = np.empty((t.shape[0], c.shape[2]))
    if t.shape[0] >= _PARALLEL_MIN:
        _eval_parallel(x, c, t, order, out)
    else:
        first_call(_eval_block, x, c, t, order, out, 0, t.shape[0])
    return out


def evaluate_reference(x: FloatArray, c: FloatArray, t: FloatArray, order: int = 0) -> FloatArray:
    """Plain-numpy evaluation with the same contract as :func:`evaluate`."""
    nseg: int = c.shape[0]
    tc = np.clip(t, x[0], x[-1])
    i = np.clip(np.searchsorted(x, tc, side="right") - 1, 0, nseg - 1)
    s = (tc - x[i])[:, None]
    a = c[i]  # (N, 4, D)
    if order == 0:
        return a[:, 0] + s * (a[:, 1] + s * (a[:, 2] + s * a[:, 3]))
    if order == 1:
        return a[:, 1] + s * (2.0 * a[:, 2] + s * 3.0 * a[:, 3])
    if order == 2:
        return 2.0 * a[:, 2] + s * 6.0 * a[:, 3]
    if order == 3:
        return 6.0 * a[:, 3] + 0.0 * s
    return np.zeros((t.shape[0], c.shape[2])) + 0.0 * s  # NaN in, NaN out


def hermite_reference(
    x: FloatArray, y: FloatArray, m_out: FloatArray, m_in: FloatArray
) -> FloatArray:
    """Plain-numpy :func:`hermite_coefficients` (the same operations in the same order)."""
    inv = (1.0 / (x[1:] - x[:-1]))[:, None]
    y0 = y[:-1]
    delta = (y[1:] - y0) * inv
    m0 = m_out[:-1]
    m1 = m_in[1:]
    c2 = (3.0 * delta - 2.0 * m0 - m1) * inv
    c3 = (m0 + m1 - 2.0 * delta) * inv * inv
    return np.ascontiguousarray(np.stack([y0, m0, c2, c3], axis=1), dtype=np.float64)


@numba.njit(cache=True, nogil=True, boundscheck=False)
def _hermite_kernel(
    x: FloatArray, y: FloatArray, m_out: FloatArray, m_in: FloatArray, c: FloatArray
) -> None:
    for i in range(c.shape[0]):
        h = x[i + 1] - x[i]
        inv = 1.0 / h
        for k in range(c.shape[2]):
            y0 = y[i, k]
            delta = (y[i + 1, k] - y0) * inv
            m0 = m_out[i, k]
            m1 = m_in[i + 1, k]
            c[i, 0, k] = y0
            c[i, 1, k] = m0
            c[i, 2, k] = (3.0 * delta - 2.0 * m0 - m1) * inv
            c[i, 3, k] = (m0 + m1 - 2.0 * delta) * inv * inv


def hermite_coefficients(
    x: FloatArray, y: FloatArray, m_out: FloatArray, m_in: FloatArray
) -> FloatArray:
    """Power-basis coefficients (S, 4, D) of the cubic Hermite segments.

    Segment i runs from key i to key i + 1 with values ``y`` (K, D), leaving key i with
    slope ``m_out[i]`` and arriving at key i + 1 with slope ``m_in[i + 1]`` (value units
    per second; both (K, D)). Equal in and out slopes give a C1 curve; different ones
    give the broken tangents of a bouncing ball.
    """
    if not use_compiled(_hermite_kernel, max(y.size, _CALL), _SMALL, _BUDGET):
        return hermite_reference(x, y, m_out, m_in)
    c = np.empty((x.shape[0] - 1, 4, y.shape[1]))
    first_call(
        _hermite_kernel,
        x,
        np.ascontiguousarray(y),
        np.ascontiguousarray(m_out),
        np.ascontiguousarray(m_in),
        c,
    )
    return c
