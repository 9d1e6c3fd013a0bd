"""Blender's F-curve evaluation in Blender's single precision (the default).

Ports of ``fcurve_eval_keyframes`` (Blender's ``fcurve.cc``): the Bézier time solved with
``findzero``/``solve_cubic`` (their epsilons and branches) and ``berekeny``, the
``BLI_easing`` functions, the extrapolation slopes and the Cycles modifier's time
mapping (``fcm_cycles_time``), in ``np.float32`` (C ``float``) with ``np.float64`` where
Blender uses double. :class:`BlenderEvaluator` runs them for a curve's keys and handles.
"""

from __future__ import annotations

import math
from typing import Any, TypeAlias

import numpy as np
from numpy.typing import NDArray

from animkit.curves.fcurve._keys import BEZIER, CONSTANT, INTERPOLATIONS, LINEAR, MODES
from animkit.easing import EASINGS

__all__ = ["BlenderEvaluator"]

FloatArray: TypeAlias = NDArray[np.float64]
F32: TypeAlias = NDArray[np.float32]
Wave: TypeAlias = tuple[NDArray[np.float32], NDArray[np.float32]]

_F = np.float32
_F0, _F1, _F2, _F3 = _F(0.0), _F(1.0), _F(2.0), _F(3.0)
_SMALL32 = _F(-1.0e-10)
_ONE_PLUS32 = _F(1.000001)
_FLT_EPSILON32 = _F(np.finfo(np.float32).eps)
_PI32 = _F(math.pi)
_HALF_PI32 = _F(math.pi / 2.0)
_POW_MIN32 = _F(0.0009765625)
_POW_SCALE32 = _F1 / (_F1 - _F(0.0009765625))
_CYCLE_MODES = ("cycle", "cycle_offset", "mirror")


def _sqrt3d(d: NDArray[np.float64]) -> NDArray[np.float64]:
    """Blender's ``sqrt3d``: the real cube root as exp(log(|d|) / 3), in double."""
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.exp(np.log(np.abs(d)) / 3.0)
    return np.where(d == 0.0, 0.0, np.where(d < 0.0, -r, r))


def _findzero32(
    x: NDArray[np.float32],
    q0: NDArray[np.float32],
    q1: NDArray[np.float32],
    q2: NDArray[np.float32],
    q3: NDArray[np.float32],
) -> tuple[NDArray[np.float32], NDArray[np.bool_]]:
    """Blender's ``findzero``/``solve_cubic``: the first root in [SMALL, 1.000001] and
    whether there is one (flat arrays)."""
    c0 = (q0 - x).astype(np.float64)
    c1 = (_F3 * (q1 - q0)).astype(np.float64)
    c2 = (_F3 * (q0 - _F2 * q1 + q2)).astype(np.float64)
    c3 = (q3 - q0 + _F3 * (q1 - q2)).astype(np.float64)
    n = x.size
    root = np.zeros(n, dtype=np.float32)
    found = np.zeros(n, dtype=bool)

    def take(mask: NDArray[np.bool_], cand: NDArray[np.float64]) -> None:
        o = cand.astype(np.float32)
        ok = mask & ~found & (o >= _SMALL32) & (o <= _ONE_PLUS32)
        root[ok] = o[ok]
        found[ok] = True

    with np.errstate(all="ignore"):
        cub = c3 != 0.0
        a = c2 / c3
        b = c1 / c3
        c = c0 / c3
        a = a / 3
        p = b / 3 - a * a
        q = (2 * a * a * a - a * b + c) / 2
        d = q * q + p * p * p
        m = cub & (d > 0.0)
        t = np.sqrt(d)
        take(m, _sqrt3d(-q + t) + _sqrt3d(-q - t) - a)
        m = cub & (d == 0.0)
        t = _sqrt3d(-q)
        take(m, 2 * t - a)
        take(m, -t - a)
        m = cub & (d < 0.0)
        phi = np.arccos(-q / np.sqrt(-(p * p * p)))
        t = np.sqrt(-p)
        pc = np.cos(phi / 3)
        qs = np.sqrt(3 - 3 * pc * pc)
        take(m, 2 * t * pc - a)
        take(m, -t * (pc + qs) - a)
        take(m, -t * (pc - qs) - a)
        quad = ~cub & (c2 != 0.0)
        disc = c1 * c1 - 4 * c2 * c0
        sd = np.sqrt(disc)
        m = quad & (disc > 0)
        take(m, (-c1 - sd) / (2 * c2))
        take(m, (-c1 + sd) / (2 * c2))
        take(quad & (disc == 0), -c1 / (2 * c2))
        lin = ~cub & (c2 == 0.0) & (c1 != 0.0)
        take(lin, -c0 / c1)
        const = ~cub & (c2 == 0.0) & (c1 == 0.0) & (c0 == 0.0)
        root[const & ~found] = _F0
        found |= const
    return root, found


def _sinf(v: NDArray[np.float32]) -> NDArray[np.float32]:
    return np.sin(v.astype(np.float64)).astype(np.float32)


def _cosf(v: NDArray[np.float32]) -> NDArray[np.float32]:
    return np.cos(v.astype(np.float64)).astype(np.float32)


def _pow2f(v: NDArray[np.float32]) -> NDArray[np.float32]:
    return np.exp2(v.astype(np.float64)).astype(np.float32)


def _asinf(v: NDArray[np.float32]) -> NDArray[np.float32]:
    return np.arcsin(v.astype(np.float64)).astype(np.float32)


def _sqrtf(v: NDArray[np.float32]) -> NDArray[np.float32]:
    return np.sqrt(v)


def _chain(start: NDArray[np.float32], v: NDArray[np.float32], p: int) -> NDArray[np.float32]:
    """``start * v * v ...`` (p factors v), left to right as C evaluates it."""
    out = start
    for _ in range(p):
        out = out * v
    return out


def _bounce_out32(t: NDArray[np.float32], b: Any, c: Any, d: Any) -> NDArray[np.float32]:
    t = t / d
    k = _F(7.5625)
    t1 = t - _F(1.5) / _F(2.75)
    t2 = t - _F(2.25) / _F(2.75)
    t3 = t - _F(2.625) / _F(2.75)
    return np.where(
        t < _F1 / _F(2.75),
        c * (k * t * t) + b,
        np.where(
            t < _F2 / _F(2.75),
            c * ((k * t1) * t1 + _F(0.75)) + b,
            np.where(
                t < _F(2.5) / _F(2.75),
                c * ((k * t2) * t2 + _F(0.9375)) + b,
                c * ((k * t3) * t3 + _F(0.984375)) + b,
            ),
        ),
    )


def _bounce_in32(t: NDArray[np.float32], b: Any, c: Any, d: Any) -> NDArray[np.float32]:
    return c - _bounce_out32(d - t, _F0, c, d) + b


def _elastic32(mode: str, time: F32, begin: F32, change: F32, duration: F32, shape: Wave) -> F32:
    """BLI_easing_elastic_ease_* with Blender's blend near the crossing (USE_ELASTIC_BLEND);
    ``shape`` is (amplitude, period)."""
    amplitude, period = shape
    two_pi = _F2 * _PI32
    if mode == "in_out":
        t = time / (duration / _F2)
        at_end = t == _F2
        period = np.where(period == _F0, duration * (_F(0.3) * _F(1.5)), period)
    else:
        t = time / duration
        at_end = t == _F1
        period = np.where(period == _F0, duration * _F(0.3), period)
    t = -t if mode == "out" else t - _F1
    small = (amplitude == _F0) | (amplitude < np.abs(change))
    with np.errstate(all="ignore"):
        s_small = period / _F(4.0)
        s_big = period / (_F2 * _PI32) * _asinf(change / amplitude)
        s = np.where(small, s_small, s_big)
        # elastic_blend (only where the amplitude is small)
        f = np.where(amplitude != _F0, _F1 * (amplitude / np.abs(change)), _F0)
        ts = np.abs(s_small)
        near = np.abs(t * duration) < ts
        ell = np.abs(t * duration) / ts
        f = np.where(near, (f * ell) + (_F1 - ell), f)
        f = np.where(small & (change != _F0), f, _F1)
        amp = np.where(small, change, amplitude)
        wave = amp * _pow2f(_F(10.0) * t) * _sinf((t * duration - s) * two_pi / period)
        if mode == "in":
            out = (-f * wave) + begin
        elif mode == "out":
            out = (f * wave) + change + begin
        else:
            lower = t < _F0
            t2 = -t
            wave2 = amp * _pow2f(_F(10.0) * t2) * _sinf((t2 * duration - s) * two_pi / period)
            out = np.where(
                lower, (f * _F(-0.5)) * wave + begin, (f * _F(0.5)) * wave2 + change + begin
            )
    out = np.where(at_end, begin + change, out)
    return np.where(time == _F0, begin, out)


def _easing32(kind: str, mode: str, t: F32, b: F32, c: F32, d: F32, back: F32, wave: Wave) -> F32:
    """Blender's BLI_easing functions in single precision ((n, D) arrays); ``wave`` is
    elastic's (amplitude, period).

    sinf, cosf, powf (of 2) and asinf are taken as correctly rounded: computed in double
    and rounded once.
    """
    half = _F2
    if kind == "elastic":
        return _elastic32(mode, t, b, c, d, wave)
    if kind == "bounce":
        if mode == "in":
            return _bounce_in32(t, b, c, d)
        if mode == "out":
            return _bounce_out32(t, b, c, d)
        return np.where(
            t < d / half,
            _bounce_in32(t * _F2, _F0, c, d) * _F(0.5) + b,
            _bounce_out32(t * _F2 - d, _F0, c, d) * _F(0.5) + c * _F(0.5) + b,
        )
    if kind == "sine":
        if mode == "in":
            return -c * _cosf(t / d * _HALF_PI32) + c + b
        if mode == "out":
            return c * _sinf(t / d * _HALF_PI32) + b
        return -c / half * (_cosf(_PI32 * t / d) - _F1) + b
    if kind == "back":
        o = back
        if mode == "in":
            s = t / d
            return c * s * s * ((o + _F1) * s - o) + b
        if mode == "out":
            s = t / d - _F1
            return c * (s * s * ((o + _F1) * s + o) + _F1) + b
        o = o * _F(1.525)
        s = t / (d / half)
        s2 = s - _F2
        return np.where(
            s < _F1,
            c / half * (s * s * ((o + _F1) * s - o)) + b,
            c / half * (s2 * s2 * ((o + _F1) * s2 + o) + _F2) + b,
        )
    if kind == "circ":
        with np.errstate(invalid="ignore"):
            if mode == "in":
                s = t / d
                return -c * (_sqrtf(_F1 - s * s) - _F1) + b
            if mode == "out":
                s = t / d - _F1
                return c * _sqrtf(_F1 - s * s) + b
            s = t / (d / half)
            s2 = s - _F2
            return np.where(
                s < _F1,
                -c / half * (_sqrtf(_F1 - s * s) - _F1) + b,
                c / half * (_sqrtf(_F1 - s2 * s2) + _F1) + b,
            )
    if kind == "expo":

        def expo_in(t: Any, b: Any, c: Any, d: Any) -> Any:
            v = c * (_pow2f(_F(10.0) * (t / d - _F1)) - _POW_MIN32) * _POW_SCALE32 + b
            return np.where(t == _F0, b, v)

        def expo_out(t: Any, b: Any, c: Any, d: Any) -> Any:
            v = c * (_F1 - (_pow2f(_F(-10.0) * t / d) - _POW_MIN32) * _POW_SCALE32) + b
            return np.where(t == _F0, b, v)

        if mode == "in":
            return expo_in(t, b, c, d)
        if mode == "out":
            return expo_out(t, b, c, d)
        dh = d / _F2
        ch = c / _F2
        return np.where(t <= dh, expo_in(t, b, ch, dh), expo_out(t - dh, b + ch, ch, dh))
    # quad, cubic, quart, quint: powers 2 to 5
    p = ("quad", "cubic", "quart", "quint").index(kind) + 2
    if mode == "in":
        return _chain(c, t / d, p) + b
    if kind == "quad":
        if mode == "out":
            s = t / d
            return -c * s * (s - _F2) + b
        s = t / (d / half)
        s1 = s - _F1
        return np.where(
            s < _F1, _chain(c / half, s, 2) + b, -c / half * (s1 * (s1 - _F2) - _F1) + b
        )
    odd = p % 2 == 1
    if mode == "out":
        s = t / d - _F1
        if odd:
            return c * (_chain(s, s, p - 1) + _F1) + b
        return -c * (_chain(s, s, p - 1) - _F1) + b
    s = t / (d / half)
    s2 = s - _F2
    inner = _chain(c / half, s, p) + b
    if odd:
        outer = c / half * (_chain(s2, s2, p - 1) + _F2) + b
    else:
        outer = -c / half * (_chain(s2, s2, p - 1) - _F2) + b
    return np.where(s < _F1, inner, outer)


def _bezier32(
    e: NDArray[np.float32],
    v1: tuple[NDArray[np.float32], NDArray[np.float32]],
    v2: tuple[NDArray[np.float32], NDArray[np.float32]],
    v3: tuple[NDArray[np.float32], NDArray[np.float32]],
    v4: tuple[NDArray[np.float32], NDArray[np.float32]],
) -> NDArray[np.float32]:
    """The Bézier branch of ``fcurve_eval_keyframes_interpolate`` (flat arrays)."""
    (x1, y1), (x2, y2), (x3, y3), (x4, y4) = v1, v2, v3, v4
    flat = (
        (np.abs(y1 - y4) < _FLT_EPSILON32)
        & (np.abs(y2 - y3) < _FLT_EPSILON32)
        & (np.abs(y3 - y4) < _FLT_EPSILON32)
    )
    # BKE_fcurve_correct_bezpart
    h1x, h1y = x1 - x2, y1 - y2
    h2x, h2y = x4 - x3, y4 - y3
    length = x4 - x1
    len1, len2 = np.abs(h1x), np.abs(h2x)
    with np.errstate(all="ignore"):
        some = (len1 + len2) != _F0
        m = some & (len1 > length)
        fac = length / len1
        x2 = np.where(m, x1 - fac * h1x, x2)
        y2 = np.where(m, y1 - fac * h1y, y2)
        m = some & (len2 > length)
        fac = length / len2
        x3 = np.where(m, x4 - fac * h2x, x3)
        y3 = np.where(m, y4 - fac * h2y, y3)
    u, found = _findzero32(e, x1, x2, x3, x4)
    # berekeny
    c0 = y1
    c1 = _F3 * (y2 - y1)
    c2 = _F3 * (y1 - _F2 * y2 + y3)
    c3 = y4 - y1 + _F3 * (y2 - y3)
    with np.errstate(all="ignore"):
        y = c0 + u * c1 + u * u * c2 + u * u * u * c3
    y = np.where(found, y, _F0)
    return np.where(flat, y1, y)


class BlenderEvaluator:
    """Values of an F-curve computed as Blender computes them, in single precision.

    Args:
        times: (K,) key times; values: (K, D) key values.
        left, right: (K, D, 2) handle points after the recalculation.
        ipo: (K,) interpolation codes; code: (K-1,) segment codes (see ``FCurve``).
        back, amplitude, period: (K,) easing parameters.
        extrapolation: the (before, after) modes.
        key_snap: Blender's key-time threshold.
    """

    def __init__(
        self,
        times: FloatArray,
        values: FloatArray,
        left: FloatArray,
        right: FloatArray,
        ipo: NDArray[np.int64],
        code: NDArray[np.int64],
        params: tuple[FloatArray, FloatArray, FloatArray],
        extrapolation: tuple[str, str],
        key_snap: float,
    ) -> None:
        self._x32 = times.astype(np.float32)
        self._v32 = values.astype(np.float32)
        self._hl32 = left.astype(np.float32)
        self._hr32 = right.astype(np.float32)
        self._ipo, self._code = ipo, code
        self._back32, self._amp32, self._per32 = (p.astype(np.float32) for p in params)
        self._extrapolation = extrapolation
        self._snap32 = np.float32(key_snap)
        self.dim = values.shape[1]

    def sample(self, t: FloatArray) -> FloatArray:
        """Values at flat times ``t`` (N,) computed as Blender computes them: (N, D)."""
        x, v = self._x32, self._v32
        k, dim = x.size, self.dim
        e = t.astype(np.float32)
        given = e.copy()
        yofs = np.zeros((e.size, dim), dtype=np.float32)
        before, after = self._extrapolation
        t0, t1 = x[0], x[-1]
        cycdx = t1 - t0
        for side, mode in ((-1, before), (1, after)):  # fcm_cycles_time
            if mode not in _CYCLE_MODES or k < 2 or cycdx == _F0:
                continue
            mask = given < t0 if side < 0 else given > t1
            if not mask.any():
                continue
            rel = given[mask] - (t0 if side < 0 else t1)
            cycle = _F(side) * rel / cycdx
            cyct = np.fmod(rel, cycdx)
            if mode == "cycle_offset":
                q = rel / cycdx
                count = np.floor(q) if side < 0 else np.ceil(q)
                yofs[mask] = count[:, None] * (v[-1] - v[0])[None, :]
            edge = t1 if side == 1 else t0
            if mode == "mirror":
                odd = np.trunc(cycle).astype(np.int64) % 2 != 0
                odd1 = np.trunc(cycle + _F1).astype(np.int64) % 2 != 0
                at_edge = np.where(odd, t0 if side == 1 else t1, edge)
                played = np.where(odd1, (t0 if side < 0 else t1) - cyct, t0 + cyct)
            else:
                at_edge = np.full(rel.shape, edge)
                played = t0 + cyct
            new = np.where(cyct == _F0, at_edge, played).astype(np.float32)
            e[mask] = np.where(new < t0, new + cycdx, new)
        out = np.empty((e.size, dim), dtype=np.float32)
        extend_linear = "linear" in (before, after)
        lo = e <= t0
        hi = ~lo & (e >= t1)
        mid = ~(lo | hi)
        for mask, end, toward, handle in (
            (lo, 0, 1, self._hl32[0]),
            (hi, k - 1, k - 2, self._hr32[-1]),
        ):
            if mask.any():
                out[mask] = self._extrapolate32(e[mask], end, toward, handle, extend_linear)
        if mid.any():
            out[mid] = self._interpolate32(e[mid])
        return (out + yofs).astype(np.float64)

    def _extrapolate32(
        self,
        e: NDArray[np.float32],
        end: int,
        toward: int,
        handle: NDArray[np.float32],
        extend_linear: bool,
    ) -> NDArray[np.float32]:
        """``fcurve_eval_keyframes_extrapolate``: (n, D)."""
        x, v = self._x32, self._v32
        name = INTERPOLATIONS[int(self._ipo[end])]
        ve = v[end]
        flat = np.broadcast_to(ve, (e.size, ve.size))
        if name == "constant" or not extend_linear:
            return flat
        dx = (x[end] - e)[:, None]
        if name == "linear":
            if x.size == 1:
                return flat
            fac = x[toward] - x[end]
            if fac == _F0:
                return flat
            slope = (v[toward] - ve) / fac
            return ve - slope * dx
        fac = x[end] - handle[:, 0]
        flat_handle = fac == _F0  # a handle on the key's own time: Blender holds the value
        slope = (ve - handle[:, 1]) / np.where(flat_handle, np.float32(1.0), fac)
        return np.where(flat_handle, ve, ve - np.where(flat_handle, _F0, slope) * dx)

    def _interpolate32(self, e: NDArray[np.float32]) -> NDArray[np.float32]:
        """``fcurve_eval_keyframes_interpolate`` at times strictly inside: (n, D)."""
        x, v = self._x32, self._v32
        n, dim = e.size, self.dim
        nxt = np.clip(np.searchsorted(x, e, side="right"), 1, x.size - 1)
        seg = nxt - 1
        out = np.empty((n, dim), dtype=np.float32)
        begin, end_value = v[seg], v[nxt]
        change = end_value - begin
        duration = (x[nxt] - x[seg])[:, None]
        time = (e - x[seg])[:, None]
        code = self._code[seg]
        for c in np.unique(code).tolist():
            idx = np.flatnonzero(code == c)
            if c == CONSTANT:
                out[idx] = begin[idx]
            elif c == LINEAR:
                out[idx] = change[idx] * time[idx] / duration[idx] + begin[idx]
            elif c == BEZIER:
                s, q = seg[idx], nxt[idx]
                shape = (idx.size, dim)
                xs = np.broadcast_to(x[s][:, None], shape).ravel()
                xq = np.broadcast_to(x[q][:, None], shape).ravel()
                ee = np.broadcast_to(e[idx][:, None], shape).ravel()
                y = _bezier32(
                    ee,
                    (xs, v[s].ravel()),
                    (self._hr32[s, :, 0].ravel(), self._hr32[s, :, 1].ravel()),
                    (self._hl32[q, :, 0].ravel(), self._hl32[q, :, 1].ravel()),
                    (xq, v[q].ravel()),
                )
                out[idx] = y.reshape(shape)
            else:
                kind = EASINGS[(c - 3) // 3]
                mode = MODES[(c - 3) % 3]
                s = seg[idx]
                shape = (idx.size, dim)

                back, amp, per = (
                    np.broadcast_to(p[s][:, None], shape)
                    for p in (self._back32, self._amp32, self._per32)
                )
                out[idx] = _easing32(
                    kind,
                    mode,
                    np.broadcast_to(time[idx], shape),
                    begin[idx],
                    change[idx],
                    np.broadcast_to(duration[idx], shape),
                    back,
                    (amp, per),
                )
        # the key snap of the binary search (threshold 0.0001 frames), and the next key
        d0 = np.abs(e - x[seg])
        d1 = np.abs(x[nxt] - e)
        at1 = ((d1 <= self._snap32) & (d1 < d0)) | (d1 < _F(1e-8))
        at0 = (d0 <= self._snap32) & ~at1
        out[at0] = v[seg[at0]]
        out[at1] = v[nxt[at1]]
        return out
