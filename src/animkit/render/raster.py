"""The compiled inner loops of the software renderer (numba, one thread, no GIL held).

Buffers hold a whole *supersampled* frame: (sH, sW, 3) float32 RGB colours in [0, 1] and
an (sH, sW) float32 depth *key*; samples sit at the centres ``(x + 0.5, y + 0.5)`` of the
supersampled pixels. The key grows towards the camera and is affine in screen space, so it
interpolates linearly over a triangle: ``1 / depth`` for a perspective camera and
``-depth`` for an orthographic one; empty sky holds ``-inf``.

A frame only redraws the *tiles* (squares of ``tile`` samples, a uint8 grid of flags) that
its triangles and shadows touch; the other tiles keep the background drawn once per camera.

``proj`` packs the projection: ``[f, cx, cy, ortho, near]`` with ``f`` the focal length in
samples (perspective) or samples per world unit (orthographic), ``(cx, cy)`` the image
centre in samples, ``ortho`` 1.0 for orthographic, and ``near`` the clipping distance.
Triangles arrive in camera space (the camera looks down ``-z``, ``+y`` up).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "apply_darkness",
    "composite_ghost",
    "downsample",
    "downsample_tiles",
    "fill_triangles",
    "ground_and_sky",
    "mark_boxes",
    "mark_triangles",
    "marked_boxes",
    "shadow_blobs",
]


@njit(cache=True, nogil=True)
def _screen(p, proj):
    f = proj[0]
    d = -p[2]
    if proj[3] > 0.5:
        return proj[1] + f * p[0], proj[2] - f * p[1], -d
    return proj[1] + f * p[0] / d, proj[2] - f * p[1] / d, 1.0 / d


@njit(cache=True, nogil=True)
def fill_triangles(edges, boxes, cbuf, kbuf):
    """Z-buffer screen triangles set up by :func:`animkit.render._scan.scan_setup`.

    Args:
        edges: (22, N) float64, a column per triangle: the edge functions e12, e20, e01 at the
            first sample ``(xmin + 0.5, ymin + 0.5)`` of its box, their steps along x and
            along y, the corners' depth keys, the reciprocal of the edge functions' sum
            (twice the area), and the corners' RGB colours.
        boxes: (5, N) int64, a column per triangle: the box ``xmin, xmax, ymin, ymax``
            (samples, inclusive, inside the buffers) and 1 for a smooth triangle
            (Gouraud), 0 for a flat one (the first corner's colour everywhere).
        cbuf, kbuf: (H, W, 3) float32 colour and (H, W) float32 depth-key buffers.

    A sample is inside when all three edge functions are >= 0 (the triangle turned
    counter-clockwise), so neighbours sharing an edge leave no gap; it is drawn when its
    key is larger than the buffer's. The edge functions step by addition along a row and
    from row to row.
    """
    for t in range(edges.shape[1]):
        row0, row1, row2 = edges[0, t], edges[1, t], edges[2, t]
        a0, a1, a2 = edges[3, t], edges[4, t], edges[5, t]
        b0, b1, b2 = edges[6, t], edges[7, t], edges[8, t]
        k0, k1, k2, inv = edges[9, t], edges[10, t], edges[11, t], edges[12, t]
        r0, g0, bl0 = edges[13, t], edges[14, t], edges[15, t]
        r1, g1, bl1 = edges[16, t], edges[17, t], edges[18, t]
        r2, g2, bl2 = edges[19, t], edges[20, t], edges[21, t]
        smooth = boxes[4, t] != 0
        for py in range(boxes[2, t], boxes[3, t] + 1):
            e0 = row0
            e1 = row1
            e2 = row2
            for px in range(boxes[0, t], boxes[1, t] + 1):
                if e0 >= 0.0 and e1 >= 0.0 and e2 >= 0.0:
                    k = (e0 * k0 + e1 * k1 + e2 * k2) * inv
                    if k > kbuf[py, px]:
                        kbuf[py, px] = k
                        if smooth:
                            cbuf[py, px, 0] = (e0 * r0 + e1 * r1 + e2 * r2) * inv
                            cbuf[py, px, 1] = (e0 * g0 + e1 * g1 + e2 * g2) * inv
                            cbuf[py, px, 2] = (e0 * bl0 + e1 * bl1 + e2 * bl2) * inv
                        else:
                            cbuf[py, px, 0] = r0
                            cbuf[py, px, 1] = g0
                            cbuf[py, px, 2] = bl0
                e0 += a0
                e1 += a1
                e2 += a2
            row0 += b0
            row1 += b1
            row2 += b2


@njit(cache=True, nogil=True)
def mark_triangles(tris, proj, tiles, tile):
    """Mark (in the uint8 ``tiles`` grid) every tile of ``tile`` samples that a triangle's
    screen box meets. A triangle that reaches behind the near plane marks every tile."""
    nty, ntx = tiles.shape
    near = proj[4]
    for t in range(tris.shape[0]):
        xmin = 1e300
        xmax = -1e300
        ymin = 1e300
        ymax = -1e300
        behind = 0
        for i in range(3):
            if -tris[t, i, 2] < near:
                behind += 1
                continue
            x, y, _ = _screen(tris[t, i], proj)
            xmin = min(xmin, x)
            xmax = max(xmax, x)
            ymin = min(ymin, y)
            ymax = max(ymax, y)
        if behind == 3:
            continue
        if behind > 0:
            tiles[:, :] = 1
            return
        tx0 = max(math.floor((xmin - 1.0) / tile), 0)
        tx1 = min(math.floor((xmax + 1.0) / tile), ntx - 1)
        ty0 = max(math.floor((ymin - 1.0) / tile), 0)
        ty1 = min(math.floor((ymax + 1.0) / tile), nty - 1)
        for ty in range(ty0, ty1 + 1):
            for tx in range(tx0, tx1 + 1):
                tiles[ty, tx] = 1


@njit(cache=True, nogil=True)
def mark_boxes(boxes, tiles, tile):
    """Mark every tile that meets a box ``x0, x1, y0, y1`` (samples, ends exclusive)."""
    nty, ntx = tiles.shape
    for i in range(boxes.shape[0]):
        tx0 = max(boxes[i, 0] // tile, 0)
        tx1 = min((boxes[i, 1] - 1) // tile, ntx - 1)
        ty0 = max(boxes[i, 2] // tile, 0)
        ty1 = min((boxes[i, 3] - 1) // tile, nty - 1)
        for ty in range(ty0, ty1 + 1):
            for tx in range(tx0, tx1 + 1):
                tiles[ty, tx] = 1


@njit(cache=True, nogil=True)
def ground_and_sky(cam, proj, ground, colors, cbuf, kbuf, uv, mask):
    """Fill a whole supersampled frame with the sky gradient and the ground plane.

    Args:
        cam: float64 (4, 3): rows right, up, forward (unit, world space) and position.
        proj: the projection (see the module notes).
        ground: float64 ``[nx, ny, nz, height, t1x, t1y, t1z, t2x, t2y, t2z, tile, kind,
            extent, line, enabled]``: the plane ``n . x = height`` with in-plane axes
            ``t1, t2``; ``kind`` 0 checker, 1 grid; ``extent`` the half-size of the square
            drawn around the origin (<= 0: unbounded); ``line`` the grid lines' width as a
            fraction of a tile; ``enabled`` 0 draws no ground.
        colors: float32 (5, 3): sky top, sky bottom (horizon), tile A, tile B, line.
        cbuf, kbuf: (H, W, 3) and (H, W) float32 outputs: colour and depth key.
        uv: (H, W, 2) float32 output: the ground coordinates ``(x . t1, x . t2)`` of every
            ground sample. mask: (H, W) uint8 output, 1 where the ground is seen.

    The checker's contrast fades where a tile shrinks towards a pixel (a cheap filter that
    stops the far ground from flickering), and the ground fades into the horizon colour at
    grazing angles.
    """
    h, w = kbuf.shape
    f = proj[0]
    cx = proj[1]
    cy = proj[2]
    ortho = proj[3] > 0.5
    near = proj[4]
    # Everything the loop reads goes into locals first: the compiler cannot know that the
    # output buffers do not overlap the inputs, and would reload them at every sample.
    nx, ny, nz, hgt = ground[0], ground[1], ground[2], ground[3]
    t1x, t1y, t1z = ground[4], ground[5], ground[6]
    t2x, t2y, t2z = ground[7], ground[8], ground[9]
    inv_tile = 1.0 / ground[10]
    kind = int(ground[11])
    extent = ground[12]
    half_line = 0.5 * ground[13]
    line = ground[13]
    enabled = ground[14] > 0.5
    rx, ry, rz = cam[0, 0], cam[0, 1], cam[0, 2]
    ux, uy, uz = cam[1, 0], cam[1, 1], cam[1, 2]
    fx, fy, fz = cam[2, 0], cam[2, 1], cam[2, 2]
    px0, py0, pz0 = cam[3, 0], cam[3, 1], cam[3, 2]
    top0, top1, top2 = colors[0, 0], colors[0, 1], colors[0, 2]
    hor0, hor1, hor2 = colors[1, 0], colors[1, 1], colors[1, 2]
    a0, a1, a2 = colors[2, 0], colors[2, 1], colors[2, 2]
    b0, b1, b2 = colors[3, 0], colors[3, 1], colors[3, 2]
    l0, l1, l2 = colors[4, 0], colors[4, 1], colors[4, 2]
    inv_f = 1.0 / f
    neg_inf = np.float32(-np.inf)
    for py in range(h):
        sy = (cy - (py + 0.5)) * inv_f
        tsky = (py + 0.5) / h
        sky0 = top0 + (hor0 - top0) * tsky
        sky1 = top1 + (hor1 - top1) * tsky
        sky2 = top2 + (hor2 - top2) * tsky
        for px in range(w):
            sx = (px + 0.5 - cx) * inv_f
            if ortho:
                ox_ = px0 + rx * sx + ux * sy
                oy_ = py0 + ry * sx + uy * sy
                oz_ = pz0 + rz * sx + uz * sy
                dx, dy, dz = fx, fy, fz
            else:
                ox_, oy_, oz_ = px0, py0, pz0
                dx = fx + rx * sx + ux * sy
                dy = fy + ry * sx + uy * sy
                dz = fz + rz * sx + uz * sy
            hit = False
            denom = nx * dx + ny * dy + nz * dz
            t = 0.0
            u = 0.0
            v = 0.0
            if enabled and denom != 0.0:
                t = (hgt - (nx * ox_ + ny * oy_ + nz * oz_)) / denom
                if t > near:
                    gx = ox_ + t * dx
                    gy = oy_ + t * dy
                    gz = oz_ + t * dz
                    u = gx * t1x + gy * t1y + gz * t1z
                    v = gx * t2x + gy * t2y + gz * t2z
                    hit = extent <= 0.0 or (abs(u) <= extent and abs(v) <= extent)
            if hit:
                dlen = math.sqrt(dx * dx + dy * dy + dz * dz)
                cos_t = abs(denom) / dlen
                # World size of one sample's footprint on the ground, in tiles.
                foot = (inv_f if ortho else t * dlen * inv_f) / max(cos_t, 1e-6) * inv_tile
                contrast = min(1.0, max(0.0, 1.5 - 3.0 * foot))
                fu = u * inv_tile
                fv = v * inv_tile
                if kind == 0:
                    odd = (math.floor(fu) + math.floor(fv)) & 1
                    sel = 0.5 * contrast if odd == 0 else -0.5 * contrast
                    c0 = 0.5 * (a0 + b0) + sel * (a0 - b0)
                    c1 = 0.5 * (a1 + b1) + sel * (a1 - b1)
                    c2 = 0.5 * (a2 + b2) + sel * (a2 - b2)
                else:
                    du = abs(fu - math.floor(fu + 0.5))
                    dv = abs(fv - math.floor(fv + 0.5))
                    on = 1.0 if min(du, dv) < half_line else 0.0
                    mix = line + (on - line) * contrast
                    c0 = a0 + (l0 - a0) * mix
                    c1 = a1 + (l1 - a1) * mix
                    c2 = a2 + (l2 - a2) * mix
                fog = min(1.0, max(0.0, 1.0 - 6.0 * cos_t))
                fog = fog * fog
                cbuf[py, px, 0] = c0 + (hor0 - c0) * fog
                cbuf[py, px, 1] = c1 + (hor1 - c1) * fog
                cbuf[py, px, 2] = c2 + (hor2 - c2) * fog
                kbuf[py, px] = -t if ortho else 1.0 / t
                uv[py, px, 0] = u
                uv[py, px, 1] = v
                mask[py, px] = 1
            else:
                cbuf[py, px, 0] = sky0
                cbuf[py, px, 1] = sky1
                cbuf[py, px, 2] = sky2
                kbuf[py, px] = neg_inf
                uv[py, px, 0] = 0.0
                uv[py, px, 1] = 0.0
                mask[py, px] = 0


@njit(cache=True, nogil=True)
def shadow_blobs(blobs, boxes, s, uv, mask, dark):
    """Soft contact shadows: the darkness of the ground under each output pixel.

    Args:
        blobs: float64 (B, 4): ``(u, v, radius, strength)`` of each blob in ground
            coordinates; darkness falls off as ``strength * (1 - r^2/radius^2)^2``.
        boxes: int64 (B, 4): each blob's box ``x0, x1, y0, y1`` in samples (ends
            exclusive).
        s: samples per pixel along an axis.
        uv, mask: the background's ground coordinates and ground mask, per sample.
        dark: (H, W) float32 per output pixel, zeroed in the blobs' tiles; receives the
            largest darkness of any blob (overlapping blobs do not stack into black). A
            shadow is soft, so one sample per pixel (its centre sample) is enough.
    """
    h, w = dark.shape
    c = s // 2
    for i in range(blobs.shape[0]):
        cu = blobs[i, 0]
        cv = blobs[i, 1]
        inv_r2 = 1.0 / (blobs[i, 2] * blobs[i, 2])
        st = blobs[i, 3]
        x0 = max(boxes[i, 0] // s, 0)
        x1 = min(-(-boxes[i, 1] // s), w)
        y0 = max(boxes[i, 2] // s, 0)
        y1 = min(-(-boxes[i, 3] // s), h)
        for py in range(y0, y1):
            sy = py * s + c
            for px in range(x0, x1):
                sx = px * s + c
                if mask[sy, sx] == 0:
                    continue
                du = uv[sy, sx, 0] - cu
                dv = uv[sy, sx, 1] - cv
                q = 1.0 - (du * du + dv * dv) * inv_r2
                if q > 0.0:
                    a = st * q * q
                    if a > dark[py, px]:
                        dark[py, px] = a


@njit(cache=True, nogil=True)
def marked_boxes(tiles, size, h, w):
    """The marked tiles as pixel boxes (N, 4) int64 ``y0, y1, x0, x1`` (end exclusive) of
    a (h, w) image cut into tiles of ``size`` pixels, row by row."""
    nty, ntx = tiles.shape
    out = np.empty((nty * ntx, 4), np.int64)
    n = 0
    for ty in range(nty):
        for tx in range(ntx):
            if tiles[ty, tx] != 0:
                out[n, 0] = ty * size
                out[n, 1] = min(ty * size + size, h)
                out[n, 2] = tx * size
                out[n, 3] = min(tx * size + size, w)
                n += 1
    return out[:n]


@njit(cache=True, nogil=True)
def apply_darkness(tiles, tile, s, cbuf, mask, dark):
    """``colour *= 1 - dark`` on the ground samples of the marked tiles."""
    h, w = dark.shape
    boxes = marked_boxes(tiles, tile // s, h, w)
    for k in range(boxes.shape[0]):
        for py in range(boxes[k, 0], boxes[k, 1]):
            for px in range(boxes[k, 2], boxes[k, 3]):
                a = dark[py, px]
                if a <= 0.0:
                    continue
                m = np.float32(1.0 - a)
                for y in range(py * s, py * s + s):
                    for x in range(px * s, px * s + s):
                        if mask[y, x] != 0:
                            cbuf[y, x, 0] *= m
                            cbuf[y, x, 1] *= m
                            cbuf[y, x, 2] *= m


@njit(cache=True, nogil=True)
def composite_ghost(tiles, tile, cbuf, kbuf, gbuf, gkey, alpha):
    """Blend a ghost layer where it is in front: ``c += alpha (g - c)`` (marked tiles).

    The ghost does not write depth, so it never hides the current frame behind it.
    """
    hs, ws = kbuf.shape
    boxes = marked_boxes(tiles, tile, hs, ws)
    for k in range(boxes.shape[0]):
        for y in range(boxes[k, 0], boxes[k, 1]):
            for x in range(boxes[k, 2], boxes[k, 3]):
                if gkey[y, x] > kbuf[y, x]:
                    for c in range(3):
                        cbuf[y, x, c] += alpha * (gbuf[y, x, c] - cbuf[y, x, c])


@njit(cache=True, nogil=True)
def downsample(cbuf, s, out):
    """Average ``s x s`` blocks of float32 (s H, s W, 3) into uint8 ``out`` (H, W, 3)."""
    h, w, _ = out.shape
    tiles = np.ones((1, 1), np.uint8)
    _downsample_tiles(tiles, max(h, w) * s, cbuf, s, out)


@njit(cache=True, nogil=True)
def downsample_tiles(tiles, tile, cbuf, s, out):
    """:func:`downsample` restricted to the marked tiles (``tile`` in samples)."""
    _downsample_tiles(tiles, tile, cbuf, s, out)


@njit(cache=True, nogil=True)
def _downsample_tiles(tiles, tile, cbuf, s, out):
    h, w, _ = out.shape
    scale = np.float32(255.0 / (s * s))
    half = np.float32(0.5)
    boxes = marked_boxes(tiles, tile // s, h, w)
    for k in range(boxes.shape[0]):
        for y in range(boxes[k, 0], boxes[k, 1]):
            for x in range(boxes[k, 2], boxes[k, 3]):
                r = np.float32(0.0)
                g = np.float32(0.0)
                b = np.float32(0.0)
                for j in range(y * s, y * s + s):
                    for i in range(x * s, x * s + s):
                        r += cbuf[j, i, 0]
                        g += cbuf[j, i, 1]
                        b += cbuf[j, i, 2]
                out[y, x, 0] = _byte(r * scale + half)
                out[y, x, 1] = _byte(g * scale + half)
                out[y, x, 2] = _byte(b * scale + half)


@njit(cache=True, nogil=True)
def _byte(v):
    if v <= 0.0:
        return np.uint8(0)
    if v >= 255.0:
        return np.uint8(255)
    return np.uint8(v)
