"""Blender's F-curve handle recalculation in double precision (``precision="float64"``).

The rules of ``BKE_fcurve_handles_recalc_ex`` (Blender's ``fcurve.cc``) with
``calchandleNurb_intern`` and the continuous-acceleration smoothing of ``curve.cc``,
vectorized over the keys: the same handles as Blender's but for its single-precision
rounding. :mod:`animkit.curves.fcurve._blender_handles` is the operation-by-operation
float32 port.
"""

from __future__ import annotations

import math
from typing import TypeAlias

import numpy as np
from numpy.typing import NDArray

from animkit.curves.fcurve._keys import ALIGNED, AUTO, AUTO_CLAMPED, FREE, VECTOR, Column
from animkit.curves.fcurve._limits import join_cycle_ends, solve_with_limits

__all__ = ["FLT_MAX", "Handles", "is_auto"]

FloatArray: TypeAlias = NDArray[np.float64]

#: C's FLT_MAX: the open limit of an unclamped handle.
FLT_MAX = 3.4028234663852886e38


def is_auto(t: NDArray[np.int8]) -> NDArray[np.bool_]:
    """Where a handle type code is auto or auto-clamped."""
    return (t == AUTO) | (t == AUTO_CLAMPED)


class Handles:
    """Blender's handle recalculation for one component (one F-curve)."""

    def __init__(self, keys: Column) -> None:
        """Recalculates the handles of ``keys`` in place (its ``hl`` and ``hr``)."""
        self.x, self.y = keys.x, keys.y
        self.hl, self.hr = keys.hl, keys.hr
        self.tl, self.tr = keys.tl, keys.tr
        self.locked = np.zeros(keys.x.size, dtype=bool)

    # ---------------------------------------------------------------- local rule
    def recalc(self, cyclic_modifier: bool, extend_constant: bool, smooth: bool) -> None:
        x, y, hl, hr, tl, tr = self.x, self.y, self.hl, self.hr, self.tl, self.tr
        k = x.size
        # sort_time_fcurve: swap handles that both crossed their key, else clamp their times
        swap = (hl[:, 0] > x) & (hr[:, 0] < x)
        if swap.any():
            hl[swap], hr[swap] = hr[swap].copy(), hl[swap].copy()
        np.minimum(hl[:, 0], x, out=hl[:, 0])
        np.maximum(hr[:, 0], x, out=hr[:, 0])
        if k < 2:
            return
        # Blender 5.0 keeps handles a little more than 0.001 from their key (#141029),
        # computed in single precision
        x32 = x.astype(np.float32)
        gap = np.float32(1e-3)
        lo = np.nextafter(x32 - gap, np.float32(-np.inf)).astype(np.float64)
        hi = np.nextafter(x32 + gap, np.float32(np.inf)).astype(np.float64)
        np.minimum(hl[:, 0], lo, out=hl[:, 0])
        np.maximum(hr[:, 0], hi, out=hr[:, 0])
        auto_l, auto_r = is_auto(tl), is_auto(tr)
        autoh = auto_l & auto_r
        cycle = cyclic_modifier and bool(autoh[0] and autoh[-1])
        px, py = np.empty(k), np.empty(k)
        nx, ny = np.empty(k), np.empty(k)
        px[1:], py[1:] = x[:-1], y[:-1]
        nx[:-1], ny[:-1] = x[1:], y[1:]
        both = np.ones(k, dtype=bool)
        if cycle:  # neighbours from the adjacent cycles
            px[0], py[0] = x[-2] + x[0] - x[-1], y[-2] + y[0] - y[-1]
            nx[-1], ny[-1] = x[1] + x[-1] - x[0], y[1] + y[-1] - y[0]
        else:  # mirror the only neighbour
            px[0], py[0] = 2.0 * x[0] - nx[0], 2.0 * y[0] - ny[0]
            nx[-1], ny[-1] = 2.0 * x[-1] - px[-1], 2.0 * y[-1] - py[-1]
            both[0] = both[-1] = False
        ax, ay = x - px, y - py
        bx, by = nx - x, ny - y
        la = np.where(ax == 0.0, 1.0, ax)
        lb = np.where(bx == 0.0, 1.0, bx)
        tvx = bx / lb + ax / la
        tvy = by / lb + ay / la
        length = np.full(k, 6.0) if smooth else tvx * 2.5614
        ok = length != 0.0
        length = np.where(ok, length, 1.0)
        if not smooth:
            la = np.where(la > 5.0 * lb, 5.0 * lb, la)
            lb = np.where(lb > 5.0 * la, 5.0 * la, lb)
        any_auto = auto_l | auto_r
        yd1, yd2 = py - y, ny - y
        extreme = ((yd1 <= 0) & (yd2 <= 0)) | ((yd1 >= 0) & (yd2 >= 0))
        rising = yd1 <= 0
        # auto handles along (slope in + slope out), clamped ones limited
        m = any_auto & auto_l & ok
        f = la / length
        hl[m, 0] = (x - tvx * f)[m]
        hl[m, 1] = (y - tvy * f)[m]
        clamp = m & (tl == AUTO_CLAMPED) & both
        flat = clamp & extreme
        hl[flat, 1] = y[flat]
        self.locked |= flat
        left_violate = clamp & ~extreme & np.where(rising, py > hl[:, 1], py < hl[:, 1])
        hl[left_violate, 1] = py[left_violate]
        m = any_auto & auto_r & ok
        f = lb / length
        hr[m, 0] = (x + tvx * f)[m]
        hr[m, 1] = (y + tvy * f)[m]
        clamp = m & (tr == AUTO_CLAMPED) & both
        flat = clamp & extreme
        hr[flat, 1] = y[flat]
        self.locked |= flat
        right_violate = clamp & ~extreme & np.where(rising, ny < hr[:, 1], ny > hr[:, 1])
        hr[right_violate, 1] = ny[right_violate]
        with np.errstate(divide="ignore", invalid="ignore"):
            h1x, h2x = hl[:, 0] - x, x - hr[:, 0]
            m = left_violate
            hr[m, 1] = (y + (y - hl[:, 1]) / h1x * h2x)[m]
            m = right_violate & ~left_violate
            hl[m, 1] = (y + (y - hr[:, 1]) / h2x * h1x)[m]
        # vector handles: a third of the way to the neighbour
        m = tl == VECTOR
        hl[m, 0], hl[m, 1] = (x - ax / 3.0)[m], (y - ay / 3.0)[m]
        m = tr == VECTOR
        hr[m, 0], hr[m, 1] = (x + bx / 3.0)[m], (y + by / 3.0)[m]
        # aligned handles: the right one follows the left one, each keeps its length
        m = ~((tl == FREE) | (tr == FREE)) & ((tl == ALIGNED) | (tr == ALIGNED))
        if m.any():
            len_a = np.hypot(x - hl[:, 0], y - hl[:, 1])
            len_b = np.hypot(x - hr[:, 0], y - hr[:, 1])
            len_a = np.where(len_a == 0.0, 1.0, len_a)
            len_b = np.where(len_b == 0.0, 1.0, len_b)
            ratio = len_a / len_b
            m2 = m & (tr == ALIGNED) & (len_a > 1e-5)
            hr[m2, 0] = (x + (x - hl[:, 0]) / ratio)[m2]
            hr[m2, 1] = (y + (y - hl[:, 1]) / ratio)[m2]
            m1 = m & (tl == ALIGNED) & (len_b > 1e-5)
            hl[m1, 0] = (x + ratio * (x - hr[:, 0]))[m1]
            hl[m1, 1] = (y + ratio * (y - hr[:, 1]))[m1]
        # flat auto handles on the end keys (ease in and out) unless extrapolating
        if not cycle and extend_constant:
            for i in (0, k - 1):
                if autoh[i]:
                    hl[i, 1] = hr[i, 1] = y[i]
                    self.locked[i] = True
        if cycle and (self.locked[0] or self.locked[-1]):
            for i in (0, k - 1):
                hl[i, 1] = hr[i, 1] = y[i]
                self.locked[i] = True
        if smooth:
            self._smooth(cycle)

    # ------------------------------------------------------- continuous acceleration
    def _smooth(self, cycle: bool, batched: bool = True) -> None:
        """Blender's second pass: smooth every run of free auto keys between fixed ones."""
        k = self.x.size
        free = is_auto(self.tl) & is_auto(self.tr) & ~self.locked
        cyclic = cycle and bool(free[0] and free[-1])
        base = 0
        if cyclic:
            stops = np.flatnonzero(~free[1 : k - 1])
            if stops.size == 0:
                self._sequence(0, k, True)
                return
            base = int(stops[0]) + 1
        # walk the keys after ``base`` (in a cycle the last key is the first one again);
        # each fixed key closes a run that started at the previous one
        walk = np.arange(base + 1, base + k)
        keys = np.where(walk <= k - 1, walk, walk - (k - 1))
        stop = walk[~free[keys]]
        starts = np.concatenate([[base], stop[:-1]]) if stop.size else np.zeros(0, np.intp)
        counts = stop - starts + 1 if stop.size else np.zeros(0, np.intp)
        if stop.size == 0 or stop[-1] != walk[-1]:
            tail = int(stop[-1]) if stop.size else base
            starts = np.append(starts, tail)
            counts = np.append(counts, walk[-1] - tail + 1)
        keep = counts > 1
        starts = np.where(starts <= k - 1, starts, starts - (k - 1))[keep]
        counts = counts[keep]
        hazard = bool(np.any((self.tl == VECTOR) & (self.tr == ALIGNED)))
        if batched and not hazard and self._batch(starts, counts, cyclic):
            return
        for start, count in zip(starts.tolist(), counts.tolist(), strict=True):
            self._sequence(start, count, cyclic)

    def _batch(self, starts: NDArray[np.intp], counts: NDArray[np.intp], cycle: bool) -> bool:
        """All runs at once, as one block-diagonal system; False if that cannot be done.

        Equivalent to smoothing the runs one after another (Blender's order) because no
        run reads what another one writes (the caller checks the one way it could: a key
        with a vector left and an aligned right handle between two runs).
        """
        x, y, hl, hr, tl, tr = self.x, self.y, self.hl, self.hr, self.tl, self.tr
        total = x.size
        auto_l, auto_r = is_auto(tl), is_auto(tr)
        last = np.where(
            starts + counts - 1 <= total - 1, starts + counts - 1, starts + counts - total
        )
        solve_first = (tr[starts] == VECTOR) | (
            (starts == 0) & auto_r[starts] & ~self.locked[starts]
        )
        solve_last = (tl[last] == VECTOR) | (
            (starts + counts == total) & auto_l[last] & ~self.locked[last]
        )
        keep = ~((counts == 2) & (solve_first == solve_last))
        if not keep.any():
            return True
        starts, counts, last = starts[keep], counts[keep], last[keep]
        solve_first, solve_last = solve_first[keep], solve_last[keep]
        m = counts.size
        # positions: runs laid end to end; i is the position within its run
        offset = np.concatenate([[0], np.cumsum(counts)[:-1]])
        n = int(counts.sum())
        run = np.repeat(np.arange(m), counts)
        i = np.arange(n) - offset[run]
        pos = starts[run] + i
        js = np.where(pos <= total - 1, pos, pos - (total - 1))
        first_pos, last_pos = offset, offset + counts - 1
        inner = (i > 0) & (i < counts[run] - 1)
        dx = np.where(i > 0, x[js] - x[js - 1], np.nan)
        dy = np.where(i > 0, y[js] - y[js - 1], np.nan)
        nxt = np.minimum(np.arange(n) + 1, n - 1)
        ell = np.ones(n)
        ell[inner] = dx[nxt][inner] / dx[inner]
        # limits of auto-clamped handles
        clamped = (tl[js] == AUTO_CLAMPED) | (tr[js] == AUTO_CLAMPED)
        if cycle:
            wrap = (js == total - 1) & (i > 0)
            clamped |= wrap & bool((tl[0] == AUTO_CLAMPED) or (tr[0] == AUTO_CLAMPED))
        hmax = np.full(n, FLT_MAX)
        hmin = np.full(n, -FLT_MAX)
        has_next = i < counts[run] - 1
        for idx, val in (
            (np.flatnonzero(has_next & clamped), dy[nxt]),  # own right handle, next gap
            (np.flatnonzero((i > 0) & clamped), dy * ell),  # own left handle, own gap
        ):
            hmin[idx] = np.maximum(hmin[idx], np.minimum(val[idx], 0.0))
            hmax[idx] = np.minimum(hmax[idx], np.maximum(val[idx], 0.0))
        # equations: continuity inside, zero acceleration or the fixed handle at the ends
        a = np.zeros(n)
        b = np.ones(n)
        c = np.zeros(n)
        d = np.zeros(n)
        e = np.flatnonzero(inner)
        a[e] = ell[e] * ell[e]
        b[e] = 2.0 * (ell[e] + 1.0)
        c[e] = 1.0 / ell[nxt[e]]
        d[e] = dy[e] * ell[e] * ell[e] + dy[nxt[e]]
        first_adj = np.zeros(m)
        last_adj = np.zeros(m)
        f = first_pos[solve_first]
        b[f], c[f], d[f] = 2.0, 1.0 / ell[f + 1], dy[f + 1]
        fixed = ~solve_first
        if fixed.any():
            kf = starts[fixed]
            _, hy, first_adj[fixed] = self._adjust_many(
                hr[kf, 0] - x[kf], hr[kf, 1] - y[kf], dx[first_pos[fixed] + 1]
            )
            d[first_pos[fixed]] = hy
        f = last_pos[solve_last]
        a[f], b[f], d[f] = ell[f] * ell[f], 2.0 * ell[f], dy[f] * ell[f] * ell[f]
        fixed = ~solve_last
        if fixed.any():
            kl = last[fixed]
            _, hy, last_adj[fixed] = self._adjust_many(
                x[kl] - hl[kl, 0], y[kl] - hl[kl, 1], dx[last_pos[fixed]]
            )
            d[last_pos[fixed]] = hy
        use = (counts > 2) | solve_last
        np.add.at(b, first_pos[use] + 1, ell[first_pos[use] + 1] * first_adj[use])
        use = (counts > 2) | solve_first
        np.add.at(b, last_pos[use] - 1, last_adj[use])
        h = solve_with_limits(a, b, c, d, hmin, hmax, run, m)
        if h is None:
            return False
        # write the handles: the inner keys of every run, then the run ends
        k_in = js[e]
        end = k_in == total - 1
        self._output_many(k_in, False, -h[e] / ell[e], end)
        self._output_many(np.where(end, 0, k_in), True, h[e], end)
        self._output_many(
            starts[solve_first], True, h[first_pos[solve_first]], starts[solve_first] == 0
        )
        sl = solve_last
        self._output_many(
            last[sl], False, -h[last_pos[sl]] / ell[last_pos[sl]], starts[sl] + counts[sl] == total
        )
        return True

    @staticmethod
    def _adjust_many(
        hx: FloatArray, hy: FloatArray, dx: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Vectorized :meth:`_adjust`."""
        fac = dx / (hx + dx / 3.0)
        scale = np.where(fac < 1.0, fac, 1.0)
        hx, hy = hx * scale, hy * scale
        return hx, hy, 1.0 - 3.0 * hx / dx

    def _output_many(
        self,
        keys: NDArray[np.intp],
        right: bool,
        dy: FloatArray,
        endpoint: NDArray[np.bool_] | bool,
    ) -> None:
        """Vectorized :meth:`_output` over distinct keys."""
        this, other = (self.hr, self.hl) if right else (self.hl, self.hr)
        t_this = (self.tr if right else self.tl)[keys]
        t_other = (self.tl if right else self.tr)[keys]
        endpoint = np.broadcast_to(endpoint, keys.shape)
        ok = (t_this == AUTO) | (t_this == AUTO_CLAMPED) | (t_this == VECTOR)
        keys, dy, t_other, endpoint = keys[ok], dy[ok], t_other[ok], endpoint[ok]
        x, y = self.x[keys], self.y[keys]
        this[keys, 1] = y + dy
        tx, ty = this[keys, 0], this[keys, 1]
        al = t_other == ALIGNED
        if al.any():
            ka = keys[al]
            h_other = np.hypot(x[al] - other[ka, 0], y[al] - other[ka, 1])
            h_this = np.hypot(x[al] - tx[al], y[al] - ty[al])
            with np.errstate(divide="ignore", invalid="ignore"):
                sc = h_other / h_this
            other[ka, 0] = x[al] + (x[al] - tx[al]) * sc
            other[ka, 1] = y[al] + (y[al] - ty[al]) * sc
        mirror = ~al & endpoint & (is_auto(t_other) | (t_other == VECTOR))
        if mirror.any():
            km = keys[mirror]
            other[km, 0] = 2.0 * x[mirror] - tx[mirror]
            other[km, 1] = 2.0 * y[mirror] - ty[mirror]

    def _output(self, i: int, right: bool, dy: float, endpoint: bool) -> None:
        """Set the height of an auto or vector handle; fix up its partner."""
        x, y = self.x[i], self.y[i]
        this, other = (self.hr, self.hl) if right else (self.hl, self.hr)
        t_this = self.tr[i] if right else self.tl[i]
        t_other = self.tl[i] if right else self.tr[i]
        if t_this not in (AUTO, AUTO_CLAMPED, VECTOR):
            return
        this[i, 1] = y + dy
        if t_other == ALIGNED:
            h_other = math.hypot(x - other[i, 0], y - other[i, 1])
            h_this = math.hypot(x - this[i, 0], y - this[i, 1])
            with np.errstate(divide="ignore", invalid="ignore"):
                s = np.float64(h_other) / np.float64(h_this)
            other[i, 0] = x + (x - this[i, 0]) * s
            other[i, 1] = y + (y - this[i, 1]) * s
        elif endpoint and t_other in (AUTO, AUTO_CLAMPED, VECTOR):
            other[i, 0] = 2.0 * x - this[i, 0]
            other[i, 1] = 2.0 * y - this[i, 1]

    def _sequence(self, start: int, count: int, cycle: bool) -> None:
        """Smooth the run of auto keys from ``start`` over ``count`` keys (wrapping)."""
        x, y, hl, hr, tl, tr = self.x, self.y, self.hl, self.hr, self.tl, self.tr
        total = x.size
        if count < 2:
            return
        full = start == 0 and count == total and cycle
        pos = start + np.arange(count)
        js = np.where(pos <= total - 1, pos, pos - (total - 1))  # last key == first key
        first, last = start, int(js[-1])
        solve_first = bool(tr[first] == VECTOR) or (
            start == 0 and bool(is_auto(tr[first])) and not self.locked[first]
        )
        solve_last = bool(tl[last] == VECTOR) or (
            start + count == total and bool(is_auto(tl[last])) and not self.locked[last]
        )
        if count == 2 and not full and solve_first == solve_last:
            return
        dx = np.full(count, np.nan)
        dy = np.full(count, np.nan)
        dx[1:] = x[js[1:]] - x[js[1:] - 1]
        dy[1:] = y[js[1:]] - y[js[1:] - 1]
        ell = np.ones(count)
        if full:
            dx[0], dy[0] = dx[-1], dy[-1]
            ell[0] = ell[-1] = dx[1] / dx[0]
        ell[1 : count - 1] = dx[2:] / dx[1 : count - 1]
        # limits of auto-clamped handles: no reversal, no overshoot of the neighbours
        clamped = (tl[js] == AUTO_CLAMPED) | (tr[js] == AUTO_CLAMPED)
        if cycle:
            wrap = js == total - 1
            wrap[0] = False
            clamped |= wrap & bool((tl[0] == AUTO_CLAMPED) or (tr[0] == AUTO_CLAMPED))
        hmax = np.full(count, FLT_MAX)
        hmin = np.full(count, -FLT_MAX)
        for idx, val, use in (
            (np.arange(count - 1), dy[1:], clamped[:-1]),  # right handle of i-1 vs dy[i]
            (np.arange(1, count), dy[1:] * ell[1:], clamped[1:]),  # left handle of i
        ):
            hmin[idx] = np.where(use, np.maximum(hmin[idx], np.minimum(val, 0.0)), hmin[idx])
            hmax[idx] = np.where(use, np.minimum(hmax[idx], np.maximum(val, 0.0)), hmax[idx])
        a, b, c, d = np.zeros(count), np.zeros(count), np.zeros(count), np.zeros(count)
        n = count

        def continuous(i: int) -> None:
            a[i] = ell[i] * ell[i]
            b[i] = 2.0 * (ell[i] + 1.0)
            c[i] = 1.0 / ell[i + 1 if i + 1 < count else 0]
            d[i] = dy[i] * ell[i] * ell[i] + dy[i + 1 if i + 1 < count else 0]

        first_adj = last_adj = 0.0
        if full:
            n = count - 1
            join_cycle_ends(hmin, hmax)
            solve_first = solve_last = True
            continuous(0)
        else:
            if not solve_first:
                _, hy, first_adj = self._adjust(
                    hr[first, 0] - x[first], hr[first, 1] - y[first], dx[1]
                )
                a[0], b[0], c[0], d[0] = 0.0, 1.0, 0.0, hy
            else:
                a[0], b[0], c[0], d[0] = 0.0, 2.0, 1.0 / ell[1], dy[1]
            e = count - 1
            if not solve_last:
                _, hy, last_adj = self._adjust(x[last] - hl[last, 0], y[last] - hl[last, 1], dx[e])
                a[e], b[e], c[e], d[e] = 0.0, 1.0, 0.0, hy
            else:
                a[e], b[e], c[e], d[e] = ell[e] * ell[e], 2.0 * ell[e], 0.0, dy[e] * ell[e] ** 2
        for i in range(1, count - 1):
            continuous(i)
        if not full:
            if count > 2 or solve_last:
                b[1] += ell[1] * first_adj
            if count > 2 or solve_first:
                b[count - 2] += last_adj
        h = solve_with_limits(a[:n], b[:n], c[:n], d[:n], hmin[:n], hmax[:n])
        if h is None:
            return
        if full:
            h = np.append(h, h[0])
        for i in range(1, count - 1):
            j = int(js[i])
            end = j == total - 1
            self._output(j, False, -h[i] / ell[i], end)
            if end:
                j = 0
            self._output(j, True, h[i], end)
        if solve_first:
            self._output(first, True, h[0], start == 0)
        if solve_last:
            self._output(last, False, -h[count - 1] / ell[count - 1], start + count == total)

    @staticmethod
    def _adjust(hx: float, hy: float, dx: float) -> tuple[float, float, float]:
        """A fixed handle longer than 2/3 of the interval is scaled to fit; its correction."""
        fac = dx / (hx + dx / 3.0)
        if fac < 1.0:
            hx, hy = hx * fac, hy * fac
        return hx, hy, 1.0 - 3.0 * hx / dx
