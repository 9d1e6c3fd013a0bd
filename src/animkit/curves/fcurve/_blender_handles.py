"""Blender's F-curve handle recalculation in Blender's single precision (the default).

A port, operation by operation, of ``BKE_fcurve_handles_recalc_ex`` (Blender's
``fcurve.cc``) with ``calchandleNurb_intern`` and ``BKE_nurb_handle_smooth_fcurve``
(``curve.cc``): C ``float`` arithmetic as ``np.float32`` scalars, in Blender's order, so
that the handles come out as Blender's to the bit. The continuous-acceleration system is
solved by the shared :func:`~animkit.curves.fcurve._limits.solve_with_limits` on float32
arrays, which is Blender's ``BLI_tridiagonal_solve_cyclic`` for that dtype.
"""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
from numpy.typing import NDArray

from animkit.curves.fcurve._handles import FLT_MAX
from animkit.curves.fcurve._keys import ALIGNED, AUTO, AUTO_CLAMPED, FREE, VECTOR, Column
from animkit.curves.fcurve._limits import join_cycle_ends, solve_with_limits

__all__ = ["BlenderHandles"]

FloatArray: TypeAlias = NDArray[np.float64]

_F = np.float32
_F0, _F1, _F2, _F3 = _F(0.0), _F(1.0), _F(2.0), _F(3.0)
_THIRD = _F(1.0) / _F(3.0)
_AUTO_LEN = _F(6.0) / _F(2.5614)  # Blender's continuous-acceleration handle length factor
_F2_5614 = _F(2.5614)
_F_ALIGN_EPS = _F(1e-5)
_FLT_MAX32 = _F(FLT_MAX)
_F_GAP = _F(1e-3)


def _len32(dx: np.float32, dy: np.float32) -> np.float32:
    """``len_v3`` of (dx, dy, 0) in single precision."""
    return _F(np.sqrt(dx * dx + dy * dy))


def _solve32(*system: list[np.float32]) -> list[np.float32] | None:
    """``tridiagonal_solve_with_limits`` on C floats: a, b, c, d, hmin, hmax."""
    a, b, c, d, hmin, hmax = (np.array(v, dtype=np.float32) for v in system)
    h = solve_with_limits(a, b, c, d, hmin, hmax)
    return None if h is None else [np.float32(v) for v in h]


class BlenderHandles:
    """Blender's handle recalculation for one component in Blender's single precision.

    A port, operation by operation, of ``BKE_fcurve_handles_recalc_ex`` (fcurve.cc) with
    ``calchandleNurb_intern`` and ``BKE_nurb_handle_smooth_fcurve`` (curve.cc).
    """

    def __init__(self, keys: Column) -> None:
        """Reads ``keys`` as C floats; :meth:`store` writes the handles back into it."""
        self.keys = keys
        self.k = keys.x.size
        self.x = [_F(v) for v in keys.x]
        self.y = [_F(v) for v in keys.y]
        self.hl = [[_F(p[0]), _F(p[1])] for p in keys.hl]
        self.hr = [[_F(p[0]), _F(p[1])] for p in keys.hr]
        self.tl = [int(v) for v in keys.tl]
        self.tr = [int(v) for v in keys.tr]
        self.locked = [False] * self.k

    def store(self) -> None:
        """Write the recalculated handles into the keys' ``hl`` and ``hr``."""
        self.keys.hl[:] = np.array(self.hl, dtype=np.float32)
        self.keys.hr[:] = np.array(self.hr, dtype=np.float32)

    def _autoh(self, i: int) -> bool:
        return self.tl[i] in (AUTO, AUTO_CLAMPED) and self.tr[i] in (AUTO, AUTO_CLAMPED)

    def recalc(self, cyclic_modifier: bool, extend_constant: bool, smooth: bool) -> None:
        k, x, y, hl, hr = self.k, self.x, self.y, self.hl, self.hr
        for i in range(k):  # sort_time_fcurve
            if hl[i][0] > x[i] and hr[i][0] < x[i]:
                hl[i], hr[i] = hr[i], hl[i]
            else:
                hl[i][0] = min(hl[i][0], x[i])
                hr[i][0] = max(hr[i][0], x[i])
        if k < 2:
            return
        cycle = cyclic_modifier and self._autoh(0) and self._autoh(k - 1)
        with np.errstate(all="ignore"):
            for i in range(k):
                lo = np.nextafter(x[i] - _F_GAP, _F(-np.inf))
                hi = np.nextafter(x[i] + _F_GAP, _F(np.inf))
                hl[i][0] = min(hl[i][0], lo)
                hr[i][0] = max(hr[i][0], hi)
                prev: tuple[np.float32, np.float32] | None = None
                nxt: tuple[np.float32, np.float32] | None = None
                if i > 0:
                    prev = (x[i - 1], y[i - 1])
                elif cycle:
                    dx, dy = x[0] - x[k - 1], y[0] - y[k - 1]
                    prev = (x[k - 2] + dx, y[k - 2] + dy)
                if i < k - 1:
                    nxt = (x[i + 1], y[i + 1])
                elif cycle:
                    dx, dy = x[k - 1] - x[0], y[k - 1] - y[0]
                    nxt = (x[1] + dx, y[1] + dy)
                self._calc(i, prev, nxt, smooth)
                if self._autoh(i) and not cycle and i in (0, k - 1) and extend_constant:
                    hl[i][1] = hr[i][1] = y[i]
                    self.locked[i] = True
        if cycle and (self.locked[0] or self.locked[k - 1]):
            for i in (0, k - 1):
                hl[i][1] = hr[i][1] = y[i]
                self.locked[i] = True
        if smooth:
            with np.errstate(all="ignore"):
                self._smooth_all(cycle)

    def _calc(
        self,
        i: int,
        prev: tuple[np.float32, np.float32] | None,
        nxt: tuple[np.float32, np.float32] | None,
        smooth: bool,
    ) -> None:
        """``calchandleNurb_intern`` for an F-curve key (left handle selected)."""
        h1, h2 = self.tl[i], self.tr[i]
        self.locked[i] = False
        if h1 == FREE and h2 == FREE:
            return
        p2x, p2y = self.x[i], self.y[i]
        hl, hr = self.hl[i], self.hr[i]
        if prev is None:
            assert nxt is not None
            p3x, p3y = nxt
            p1x, p1y = _F2 * p2x - p3x, _F2 * p2y - p3y
        else:
            p1x, p1y = prev
        if nxt is None:
            p3x, p3y = _F2 * p2x - p1x, _F2 * p2y - p1y
        else:
            p3x, p3y = nxt
        dax, day = p2x - p1x, p2y - p1y
        dbx, dby = p3x - p2x, p3y - p2y
        len_a = dax if dax != _F0 else _F1
        len_b = dbx if dbx != _F0 else _F1
        auto1, auto2 = h1 in (AUTO, AUTO_CLAMPED), h2 in (AUTO, AUTO_CLAMPED)
        if auto1 or auto2:
            tvx = dbx / len_b + dax / len_a
            tvy = dby / len_b + day / len_a
            length = (_AUTO_LEN if smooth else tvx) * _F2_5614
            if length != _F0:
                left_violate = right_violate = False
                if not smooth:
                    if len_a > _F(5.0) * len_b:
                        len_a = _F(5.0) * len_b
                    if len_b > _F(5.0) * len_a:
                        len_b = _F(5.0) * len_a
                both = prev is not None and nxt is not None
                ydiff1 = p1y - p2y
                ydiff2 = p3y - p2y
                extreme = (ydiff1 <= _F0 and ydiff2 <= _F0) or (ydiff1 >= _F0 and ydiff2 >= _F0)
                if auto1:
                    len_a = len_a / length
                    hl[0], hl[1] = p2x + tvx * -len_a, p2y + tvy * -len_a
                    if h1 == AUTO_CLAMPED and both:
                        if extreme:
                            hl[1] = p2y
                            self.locked[i] = True
                        elif (p1y > hl[1]) if ydiff1 <= _F0 else (p1y < hl[1]):
                            hl[1] = p1y
                            left_violate = True
                if auto2:
                    len_b = len_b / length
                    hr[0], hr[1] = p2x + tvx * len_b, p2y + tvy * len_b
                    if h2 == AUTO_CLAMPED and both:
                        if extreme:
                            hr[1] = p2y
                            self.locked[i] = True
                        elif (p3y < hr[1]) if ydiff1 <= _F0 else (p3y > hr[1]):
                            hr[1] = p3y
                            right_violate = True
                if left_violate or right_violate:
                    h1x = hl[0] - p2x
                    h2x = p2x - hr[0]
                    if left_violate:
                        hr[1] = p2y + ((p2y - hl[1]) / h1x) * h2x
                    else:
                        hl[1] = p2y + ((p2y - hr[1]) / h2x) * h1x
        if h1 == VECTOR:
            hl[0], hl[1] = p2x + dax * -_THIRD, p2y + day * -_THIRD
        if h2 == VECTOR:
            hr[0], hr[1] = p2x + dbx * _THIRD, p2y + dby * _THIRD
        if FREE in (h1, h2) or ALIGNED not in (h1, h2):
            return
        len_a = _len32(p2x - hl[0], p2y - hl[1])
        len_b = _len32(p2x - hr[0], p2y - hr[1])
        if len_a == _F0:
            len_a = _F1
        if len_b == _F0:
            len_b = _F1
        ratio = len_a / len_b
        if h2 == ALIGNED and len_a > _F_ALIGN_EPS:
            f = _F1 / ratio
            hr[0], hr[1] = p2x + f * (p2x - hl[0]), p2y + f * (p2y - hl[1])
        if h1 == ALIGNED and len_b > _F_ALIGN_EPS:
            hl[0], hl[1] = p2x + ratio * (p2x - hr[0]), p2y + ratio * (p2y - hr[1])

    # ------------------------------------------------------- continuous acceleration
    def _free_auto(self, i: int) -> bool:
        return self._autoh(i) and not self.locked[i]

    def _smooth_all(self, cyclic: bool) -> None:
        """``BKE_nurb_handle_smooth_fcurve``."""
        total = self.k
        cyclic = cyclic and self._free_auto(0) and self._free_auto(total - 1)
        base = 0
        if cyclic:
            for i in range(1, total - 1):
                if not self._free_auto(i):
                    base = i
                    break
            if base == 0:
                self._smooth(0, total, cyclic)
                return
        start, count = base, 1
        j = start + 1
        for _ in range(1, total):
            if j == total - 1 and cyclic:
                j = 0
            if not self._free_auto(j):
                self._smooth(start, count + 1, cyclic)
                start, count = j, 1
            else:
                count += 1
            j += 1
        if count > 1:
            self._smooth(start, count, cyclic)

    def _solve_end(self, i: int, htype: int, end: bool) -> bool:
        return htype == VECTOR or (end and htype in (AUTO, AUTO_CLAMPED) and not self.locked[i])

    def _output(self, i: int, right: bool, dy: np.float32, endpoint: bool) -> None:
        """``bezier_output_handle``."""
        this, other = (self.hr[i], self.hl[i]) if right else (self.hl[i], self.hr[i])
        t_this = self.tr[i] if right else self.tl[i]
        t_other = self.tl[i] if right else self.tr[i]
        if t_this not in (AUTO, AUTO_CLAMPED, VECTOR):
            return
        px, py = self.x[i], self.y[i]
        this[1] = py + dy
        if t_other == ALIGNED:
            hlen = _len32(other[0] - px, other[1] - py)
            h2len = _len32(this[0] - px, this[1] - py)
            tx, ty = px - this[0], py - this[1]
            s = hlen / h2len
            other[0], other[1] = px + tx * s, py + ty * s
        elif endpoint and t_other in (AUTO, AUTO_CLAMPED, VECTOR):
            tx, ty = px - this[0], py - this[1]
            other[0], other[1] = px + tx, py + ty

    @staticmethod
    def _adj(hx: np.float32, hy: np.float32, dx: np.float32) -> tuple[np.float32, np.float32]:
        """``bezier_calc_handle_adj``: the fixed handle's height and its correction."""
        fac = dx / (hx + dx / _F3)
        if fac < _F1:
            hx, hy = hx * fac, hy * fac
        return hy, _F1 - _F3 * hx / dx

    def _smooth(self, start: int, count: int, cycle: bool) -> None:
        """``bezier_handle_calc_smooth_fcurve``."""
        total, x, y, tl, tr = self.k, self.x, self.y, self.tl, self.tr
        if count < 2:
            return
        full = start == 0 and count == total and cycle
        first = start
        last = start + count - total if start + count > total else start + count - 1
        solve_first = self._solve_end(first, tr[first], start == 0)
        solve_last = self._solve_end(last, tl[last], start + count == total)
        if count == 2 and not full and solve_first == solve_last:
            return
        nan = _F(np.nan)
        dx, dy = [nan] * count, [nan] * count
        j = start + 1
        for i in range(1, count):
            dx[i] = x[j] - x[j - 1]
            dy[i] = y[j] - y[j - 1]
            if cycle and j == total - 1:
                j = 0
            j += 1
        ell = [_F1] * count
        if full:
            dx[0], dy[0] = dx[count - 1], dy[count - 1]
            ell[0] = ell[count - 1] = dx[1] / dx[0]
        for i in range(1, count - 1):
            ell[i] = dx[i + 1] / dx[i]
        hmax = [_FLT_MAX32] * count
        hmin = [-_FLT_MAX32] * count

        def clamp(i: int, d: np.float32, on: bool) -> None:
            if not on:
                return
            if d > _F0:
                hmax[i] = min(hmax[i], d)
                hmin[i] = _F0
            elif d < _F0:
                hmax[i] = _F0
                hmin[i] = max(hmin[i], d)
            else:
                hmax[i] = hmin[i] = _F0

        clamped_cur = AUTO_CLAMPED in (tl[first], tr[first])
        j = start + 1
        for i in range(1, count):
            clamped_prev = clamped_cur
            clamped_cur = AUTO_CLAMPED in (tl[j], tr[j])
            if cycle and j == total - 1:
                j = 0
                clamped_cur = clamped_cur or AUTO_CLAMPED in (tl[j], tr[j])
            clamp(i - 1, dy[i], clamped_prev)
            clamp(i, dy[i] * ell[i], clamped_cur)
            j += 1
        a, b, c, d = [_F0] * count, [_F0] * count, [_F0] * count, [_F0] * count

        def continuous(i: int) -> None:
            a[i] = ell[i] * ell[i]
            b[i] = _F2 * (ell[i] + _F1)
            c[i] = _F1 / ell[i + 1]
            d[i] = dy[i] * ell[i] * ell[i] + dy[i + 1]

        first_adj = last_adj = _F0
        solve_count = count
        if full:
            solve_count = count - 1
            join_cycle_ends(hmin, hmax)
            solve_first = solve_last = True
            continuous(0)
        else:
            if not solve_first:
                hy, first_adj = self._adj(
                    self.hr[first][0] - x[first], self.hr[first][1] - y[first], dx[1]
                )
                a[0], b[0], c[0], d[0] = _F0, _F1, _F0, hy
            else:
                a[0], b[0], c[0], d[0] = _F0, _F2, _F1 / ell[1], dy[1]
            e = count - 1
            if not solve_last:
                hy, last_adj = self._adj(
                    x[last] - self.hl[last][0], y[last] - self.hl[last][1], dx[e]
                )
                a[e], b[e], c[e], d[e] = _F0, _F1, _F0, hy
            else:
                a[e], b[e], c[e], d[e] = ell[e] * ell[e], _F2 * ell[e], _F0, dy[e] * ell[e] * ell[e]
        for i in range(1, count - 1):
            continuous(i)
        if not full:
            if count > 2 or solve_last:
                b[1] = b[1] + ell[1] * first_adj
            if count > 2 or solve_first:
                b[count - 2] = b[count - 2] + last_adj
        n = solve_count
        h = _solve32(a[:n], b[:n], c[:n], d[:n], hmin[:n], hmax[:n])
        if h is None:
            return
        if full:
            h = [*h, h[0]]
        j = start + 1
        for i in range(1, count - 1):
            end = j == total - 1
            self._output(j, False, -h[i] / ell[i], end)
            if end:
                j = 0
            self._output(j, True, h[i], end)
            j += 1
        if solve_first:
            self._output(first, True, h[0], start == 0)
        if solve_last:
            self._output(last, False, -h[count - 1] / ell[count - 1], start + count == total)
