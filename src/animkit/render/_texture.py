"""The compiled loop that draws a textured rectangle (an image plane) into the buffers.

Each sample's ray (through the sample's centre, see :mod:`animkit.render.raster`) meets
the plane ``o + a ex + b ey`` exactly, so the texture lookup is perspective-correct; the
texture is sampled bilinearly with its edges clamped (premultiplied by alpha), and
blended over what is drawn where it lies in front of it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["draw_image", "draw_image_reference"]


@njit(cache=True, nogil=True)
def draw_image(o, ex, ey, tex, alpha, proj, box, cbuf, kbuf):
    """Blend a plane's texture into ``cbuf`` / ``kbuf`` over the sample box.

    Args:
        o, ex, ey: (3,) camera-space corner (texture bottom-left) and edge vectors (to the
            bottom-right and top-left corners).
        tex: (h, w, 4) float32 premultiplied RGBA, row 0 at the top.
        alpha: the plane's opacity in [0, 1].
        proj: the packed projection ``[f, cx, cy, ortho, near]``.
        box: (4,) int64 ``x0, x1, y0, y1`` samples to visit (half-open).
        cbuf, kbuf: the colour (sH, sW, 3) and depth-key (sH, sW) buffers.
    """
    f, cx, cy, ortho, near = proj[0], proj[1], proj[2], proj[3] > 0.5, proj[4]
    nx = ex[1] * ey[2] - ex[2] * ey[1]
    ny = ex[2] * ey[0] - ex[0] * ey[2]
    nz = ex[0] * ey[1] - ex[1] * ey[0]
    # dual basis: q . dx = a, q . dy = b for q = a ex + b ey in the plane
    gxx, gxy, gyy = ex @ ex, ex @ ey, ey @ ey
    det = gxx * gyy - gxy * gxy
    if det <= 0.0:
        return
    dx = (gyy * ex - gxy * ey) / det
    dy = (gxx * ey - gxy * ex) / det
    th, tw = tex.shape[0], tex.shape[1]
    for py in range(box[2], box[3]):
        sy = -(py + 0.5 - cy) / f
        for px in range(box[0], box[1]):
            sx = (px + 0.5 - cx) / f
            if ortho:
                rx, ry, rz, vx, vy, vz = sx, sy, 0.0, 0.0, 0.0, -1.0
            else:
                rx, ry, rz, vx, vy, vz = 0.0, 0.0, 0.0, sx, sy, -1.0
            den = nx * vx + ny * vy + nz * vz
            if abs(den) < 1e-300:
                continue
            lam = (nx * (o[0] - rx) + ny * (o[1] - ry) + nz * (o[2] - rz)) / den
            hz = rz + lam * vz
            depth = -hz
            if depth < near:
                continue
            qx, qy, qz = rx + lam * vx - o[0], ry + lam * vy - o[1], hz - o[2]
            a = qx * dx[0] + qy * dx[1] + qz * dx[2]
            b = qx * dy[0] + qy * dy[1] + qz * dy[2]
            if a < 0.0 or a >= 1.0 or b < 0.0 or b >= 1.0:
                continue
            key = -depth if ortho else 1.0 / depth
            if key <= kbuf[py, px]:
                continue
            u = a * tw - 0.5
            v = (1.0 - b) * th - 0.5
            u0 = math.floor(u)
            v0 = math.floor(v)
            fu = u - u0
            fv = v - v0
            i0 = min(max(u0, 0), tw - 1)
            i1 = min(max(u0 + 1, 0), tw - 1)
            j0 = min(max(v0, 0), th - 1)
            j1 = min(max(v0 + 1, 0), th - 1)
            w00 = (1.0 - fu) * (1.0 - fv)
            w10 = fu * (1.0 - fv)
            w01 = (1.0 - fu) * fv
            w11 = fu * fv
            cover = alpha * (
                w00 * tex[j0, i0, 3] + w10 * tex[j0, i1, 3] + w01 * tex[j1, i0, 3]
                + w11 * tex[j1, i1, 3]
            )  # fmt: skip
            if cover <= 0.0:
                continue
            for c in range(3):
                src = alpha * (
                    w00 * tex[j0, i0, c] + w10 * tex[j0, i1, c] + w01 * tex[j1, i0, c]
                    + w11 * tex[j1, i1, c]
                )  # fmt: skip
                cbuf[py, px, c] = src + (1.0 - cover) * cbuf[py, px, c]
            if cover >= 0.5:
                kbuf[py, px] = key


def draw_image_reference(o, ex, ey, tex, alpha, proj, box, cbuf, kbuf):
    """numpy twin of :func:`draw_image` (same arguments), for the tests."""
    f, cx, cy, ortho, near = proj[0], proj[1], proj[2], proj[3] > 0.5, proj[4]
    ys, xs = np.mgrid[box[2] : box[3], box[0] : box[1]]
    s = np.stack([(xs + 0.5 - cx) / f, -(ys + 0.5 - cy) / f, np.zeros(xs.shape)], -1)
    if ortho:
        r, v = s, np.broadcast_to([0.0, 0.0, -1.0], s.shape)
    else:
        r, v = np.zeros(s.shape), s + np.array([0.0, 0.0, -1.0])
    n = np.cross(ex, ey)
    lam = ((o - r) @ n) / (v @ n)
    hit = r + lam[..., None] * v
    g = np.array([[ex @ ex, ex @ ey], [ex @ ey, ey @ ey]])
    ab = np.linalg.solve(g, np.stack([(hit - o) @ ex, (hit - o) @ ey], -1)[..., None])[..., 0]
    a, b = ab[..., 0], ab[..., 1]
    depth = -hit[..., 2]
    key = -depth if ortho else 1.0 / depth
    th, tw = tex.shape[:2]
    u, w = a * tw - 0.5, (1.0 - b) * th - 0.5
    u0, w0 = np.floor(u), np.floor(w)
    fu, fw = (u - u0)[..., None], (w - w0)[..., None]
    i0, i1 = np.clip(u0, 0, tw - 1).astype(int), np.clip(u0 + 1, 0, tw - 1).astype(int)
    j0, j1 = np.clip(w0, 0, th - 1).astype(int), np.clip(w0 + 1, 0, th - 1).astype(int)
    texel = alpha * (
        (1 - fu) * (1 - fw) * tex[j0, i0] + fu * (1 - fw) * tex[j0, i1]
        + (1 - fu) * fw * tex[j1, i0] + fu * fw * tex[j1, i1]
    )  # fmt: skip
    ok = (a >= 0) & (a < 1) & (b >= 0) & (b < 1) & (depth >= near)
    ok &= key > kbuf[ys, xs]
    ok &= texel[..., 3] > 0.0
    dst = cbuf[ys, xs]
    blended = texel[..., :3] + (1.0 - texel[..., 3:]) * dst
    cbuf[ys, xs] = np.where(ok[..., None], blended, dst)
    kbuf[ys, xs] = np.where(ok & (texel[..., 3] >= 0.5), key, kbuf[ys, xs])
