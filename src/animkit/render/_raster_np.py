"""Numpy versions of the renderer's small kernels, equal to :mod:`animkit.render.raster`
bit for bit (the same operations in the same order and precision).

They draw a demo's frames while the compiled kernels are cold (see
:mod:`animkit.render._paths`): the background, the tile marks, the contact shadows and the
downsampling cost milliseconds a frame in numpy against a second of compilation each.
Arguments, shapes and units are those of the kernels of the same names.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from animkit.render._triangles import spans_of
from animkit.typing import FloatArray

__all__ = [
    "apply_darkness",
    "downsample",
    "downsample_tiles",
    "ground_and_sky",
    "mark_boxes",
    "mark_triangles",
    "shadow_blobs",
]

F32 = np.float32


def _mark(tiles: NDArray[np.uint8], tx0, tx1, ty0, ty1) -> None:  # type: ignore[no-untyped-def]
    """Mark the tiles of the boxes ``tx0..tx1, ty0..ty1`` (tile indices, ends inclusive)."""
    keep = (tx0 <= tx1) & (ty0 <= ty1)
    if not keep.any():
        return
    nty, ntx = tiles.shape
    d = np.zeros((nty + 1, ntx + 1), np.int64)
    tx0, tx1, ty0, ty1 = tx0[keep], tx1[keep] + 1, ty0[keep], ty1[keep] + 1
    np.add.at(d, (ty0, tx0), 1)
    np.add.at(d, (ty0, tx1), -1)
    np.add.at(d, (ty1, tx0), -1)
    np.add.at(d, (ty1, tx1), 1)
    covered = d.cumsum(axis=0).cumsum(axis=1)[:nty, :ntx] > 0
    tiles[covered] = 1


def _tile_index(v: FloatArray, tile: int, n: int) -> NDArray[np.int64]:
    """``floor(v / tile)`` as tile indices, clipped to ``-1..n`` (beyond that, no tile)."""
    return np.clip(np.floor(v / tile), -1, n).astype(np.int64)


def mark_triangles(tris: FloatArray, proj: FloatArray, tiles: NDArray[np.uint8], tile: int) -> None:
    nty, ntx = tiles.shape
    z = tris[:, :, 2]
    behind = (-z < proj[4]).sum(axis=1)
    if ((behind > 0) & (behind < 3)).any():
        tiles[:, :] = 1
        return
    t = tris[behind == 0]
    if t.shape[0] == 0:
        return
    f = proj[0]
    if proj[3] > 0.5:
        x = proj[1] + f * t[:, :, 0]
        y = proj[2] - f * t[:, :, 1]
    else:
        d = -t[:, :, 2]
        x = proj[1] + f * t[:, :, 0] / d
        y = proj[2] - f * t[:, :, 1] / d
    tx0 = np.maximum(_tile_index(x.min(axis=1) - 1.0, tile, ntx), 0)
    tx1 = np.minimum(_tile_index(x.max(axis=1) + 1.0, tile, ntx), ntx - 1)
    ty0 = np.maximum(_tile_index(y.min(axis=1) - 1.0, tile, nty), 0)
    ty1 = np.minimum(_tile_index(y.max(axis=1) + 1.0, tile, nty), nty - 1)
    _mark(tiles, tx0, tx1, ty0, ty1)


def mark_boxes(boxes: NDArray[np.int64], tiles: NDArray[np.uint8], tile: int) -> None:
    nty, ntx = tiles.shape
    b = np.asarray(boxes, np.int64)
    tx0 = np.maximum(b[:, 0] // tile, 0)
    tx1 = np.minimum((b[:, 1] - 1) // tile, ntx - 1)
    ty0 = np.maximum(b[:, 2] // tile, 0)
    ty1 = np.minimum((b[:, 3] - 1) // tile, nty - 1)
    _mark(tiles, tx0, tx1, ty0, ty1)


def ground_and_sky(  # type: ignore[no-untyped-def]
    cam: FloatArray, proj: FloatArray, ground: FloatArray, colors, cbuf, kbuf, uv, mask
) -> None:
    h, w = kbuf.shape
    f, cx, cy = proj[0], proj[1], proj[2]
    ortho = proj[3] > 0.5
    near = proj[4]
    nx, ny, nz, hgt = ground[0], ground[1], ground[2], ground[3]
    inv_tile = 1.0 / ground[10]
    extent = ground[12]
    line = ground[13]
    c = np.asarray(colors, F32)
    top, hor, a, b, ln = c[0], c[1], c[2], c[3], c[4]
    inv_f = 1.0 / f
    sy = ((cy - (np.arange(h) + 0.5)) * inv_f)[:, None]
    sx = ((np.arange(w) + 0.5 - cx) * inv_f)[None, :]
    tsky = (np.arange(h) + 0.5) / h
    for ch in range(3):
        cbuf[:, :, ch] = (top[ch] + (hor[ch] - top[ch]) * tsky)[:, None]
    kbuf[:] = F32(-np.inf)
    uv[:] = 0.0
    mask[:] = 0
    if not ground[14] > 0.5:
        return
    r, u_, fw, p = cam[0], cam[1], cam[2], cam[3]
    if ortho:
        o = [p[i] + r[i] * sx + u_[i] * sy for i in range(3)]
        dx, dy, dz = (np.broadcast_to(np.float64(fw[i]), (h, w)) for i in range(3))
    else:
        o = [np.float64(p[i]) for i in range(3)]
        dx, dy, dz = (fw[i] + r[i] * sx + u_[i] * sy for i in range(3))
    denom = nx * dx + ny * dy + nz * dz
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (hgt - (nx * o[0] + ny * o[1] + nz * o[2])) / denom
        hit = (denom != 0.0) & (t > near)
    ys, xs = np.nonzero(hit)
    t = t[ys, xs]
    dx, dy, dz = dx[ys, xs], dy[ys, xs], dz[ys, xs]
    ox, oy, oz = (np.broadcast_to(v, (h, w))[ys, xs] for v in o)
    gx, gy, gz = ox + t * dx, oy + t * dy, oz + t * dz
    u = gx * ground[4] + gy * ground[5] + gz * ground[6]
    v = gx * ground[7] + gy * ground[8] + gz * ground[9]
    if extent > 0.0:
        keep = (np.abs(u) <= extent) & (np.abs(v) <= extent)
        ys, xs, t, u, v = ys[keep], xs[keep], t[keep], u[keep], v[keep]
        dx, dy, dz, d_ = dx[keep], dy[keep], dz[keep], denom[ys, xs]
    else:
        d_ = denom[ys, xs]
    dlen = np.sqrt(dx * dx + dy * dy + dz * dz)
    cos_t = np.abs(d_) / dlen
    foot = ((inv_f if ortho else t * dlen * inv_f) / np.maximum(cos_t, 1e-6)) * inv_tile
    contrast = np.minimum(1.0, np.maximum(0.0, 1.5 - 3.0 * foot))
    fu = u * inv_tile
    fv = v * inv_tile
    if int(ground[11]) == 0:
        odd = (np.floor(fu).astype(np.int64) + np.floor(fv).astype(np.int64)) & 1
        sel = np.where(odd == 0, 0.5 * contrast, -0.5 * contrast)
        cols = [0.5 * np.float64(a[i] + b[i]) + sel * np.float64(a[i] - b[i]) for i in range(3)]
    else:
        du = np.abs(fu - np.floor(fu + 0.5))
        dv = np.abs(fv - np.floor(fv + 0.5))
        on = np.where(np.minimum(du, dv) < 0.5 * line, 1.0, 0.0)
        mix = line + (on - line) * contrast
        cols = [np.float64(a[i]) + np.float64(ln[i] - a[i]) * mix for i in range(3)]
    fog = np.minimum(1.0, np.maximum(0.0, 1.0 - 6.0 * cos_t))
    fog = fog * fog
    for ch in range(3):
        cbuf[ys, xs, ch] = cols[ch] + (np.float64(hor[ch]) - cols[ch]) * fog
    kbuf[ys, xs] = -t if ortho else 1.0 / t
    uv[ys, xs, 0] = u
    uv[ys, xs, 1] = v
    mask[ys, xs] = 1


def shadow_blobs(blobs, boxes, s, uv, mask, dark) -> None:  # type: ignore[no-untyped-def]
    h, w = dark.shape
    c = s // 2
    for i in range(blobs.shape[0]):
        cu, cv, rad, st = blobs[i]
        inv_r2 = 1.0 / (rad * rad)
        x0 = max(boxes[i, 0] // s, 0)
        x1 = min(-(-boxes[i, 1] // s), w)
        y0 = max(boxes[i, 2] // s, 0)
        y1 = min(-(-boxes[i, 3] // s), h)
        if x0 >= x1 or y0 >= y1:
            continue
        sl = (slice(y0 * s + c, y1 * s, s), slice(x0 * s + c, x1 * s, s))
        du = uv[(*sl, 0)] - cu
        dv = uv[(*sl, 1)] - cv
        q = 1.0 - (du * du + dv * dv) * inv_r2
        a = st * q * q
        out = dark[y0:y1, x0:x1]
        put = (mask[sl] != 0) & (q > 0.0) & (a > out)
        out[put] = a[put]


def apply_darkness(tiles, tile, s, cbuf, mask, dark) -> None:  # type: ignore[no-untyped-def]
    tp = tile // s
    ys, xs = np.nonzero(dark > 0.0)  # the darkened pixels: the work is theirs alone
    marked = tiles[ys // tp, xs // tp] != 0
    ys, xs = ys[marked], xs[marked]
    if ys.size == 0:
        return
    m = (1.0 - dark[ys, xs]).astype(F32)
    for j in range(s):
        for i in range(s):
            yy, xx = ys * s + j, xs * s + i
            on = mask[yy, xx] != 0
            cbuf[yy[on], xx[on]] *= m[on][:, None]


def _down(cbuf, s: int, out, y0: int, y1: int, x0: int, x1: int) -> None:  # type: ignore[no-untyped-def]
    """Downsample the output pixels ``y0:y1, x0:x1``."""
    acc = np.zeros((y1 - y0, x1 - x0, 3), F32)
    for j in range(s):
        for i in range(s):
            acc += cbuf[y0 * s + j : y1 * s : s, x0 * s + i : x1 * s : s]
    v = acc * F32(255.0 / (s * s)) + F32(0.5)
    out[y0:y1, x0:x1] = np.clip(v, 0.0, 255.0).astype(np.uint8)


def downsample(cbuf, s, out) -> None:  # type: ignore[no-untyped-def]
    h, w, _ = out.shape
    _down(cbuf, s, out, 0, h, 0, w)


def downsample_tiles(tiles, tile, cbuf, s, out) -> None:  # type: ignore[no-untyped-def]
    h, w, _ = out.shape
    tp = tile // s
    for y0, y1, x0, x1 in spans_of(tiles, tp, 1):
        if y0 < min(y1, h) and x0 < min(x1, w):
            _down(cbuf, s, out, y0, min(y1, h), x0, min(x1, w))
