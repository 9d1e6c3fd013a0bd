"""Drawing triangles: the per-triangle work (shading, near clipping, projection, edge
setup) in numpy over the whole batch, and only the per-sample scan in the compiled
:func:`animkit.render.raster.fill_triangles`.

The per-triangle work is a few thousand rows a frame, which numpy does in about a
millisecond; keeping it out of the compiled code leaves a kernel that compiles in a
fifth of the time (a first run's price). Every value is computed with the operations,
order and precision of a scalar loop over the triangles, so the images equal those of a
single compiled kernel doing all of it, bit for bit (``tests/render/test_scan.py``
checks that against a scalar reference of the whole pipeline). The one operation that is
not correctly rounded, the highlight's power, is the C library's ``pow`` on both sides
(a numpy built with AVX-512 routines of its own may differ from it in a last bit).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from animkit.render import raster
from animkit.skeleton.compiling import first_call
from animkit.typing import FloatArray

__all__ = ["draw_triangles", "scan_setup"]

#: Rows of the setup that :func:`animkit.render.raster.fill_triangles` reads.
EDGE_ROWS = 22  # row0..2, a0..2, b0..2, k0..2, 1/area, then 3 x RGB of the corners
BOX_ROWS = 5  # xmin, xmax, ymin, ymax (samples, inclusive), smooth


def _shade(
    normal: list[FloatArray],
    point: list[FloatArray],
    rough: FloatArray,
    light: FloatArray,
    ortho: bool,
) -> tuple[FloatArray, FloatArray]:
    """Light reaching surfaces of unit normals ``n`` at points ``p`` (components (N,),
    camera space) of roughness ``rough`` (N,): the diffuse factor (ambient + key + fill)
    and the specular term of a Blinn-Phong highlight whose exponent follows the
    roughness (``2 / r^4 - 2``, the Beckmann match of Walter et al., "Microfacet Models
    for Refraction", EGSR 2007); a roughness of 1 has none."""
    nx, ny, nz = normal
    px, py, pz = point
    nl = nx * light[0] + ny * light[1] + nz * light[2]
    diffuse = (
        light[3]
        + light[4] * np.maximum(0.0, nl)
        + light[8] * np.maximum(0.0, nx * light[5] + ny * light[6] + nz * light[7])
    )
    spec = np.zeros_like(diffuse)
    lit = np.flatnonzero((rough < 1.0) & (nl > 0.0)) if light[4] > 0.0 else np.zeros(0, int)
    if lit.size == 0:
        return diffuse, spec
    px, py, pz = px[lit], py[lit], pz[lit]
    if ortho:
        vx, vy, vz = np.zeros(lit.size), np.zeros(lit.size), np.ones(lit.size)
    else:
        vl = np.sqrt(px * px + py * py + pz * pz)
        with np.errstate(divide="ignore", invalid="ignore"):  # a corner at the eye
            vx, vy, vz = -px / vl, -py / vl, -pz / vl
    hx, hy, hz = light[0] + vx, light[1] + vy, light[2] + vz
    hl = np.sqrt(hx * hx + hy * hy + hz * hz)
    on = hl > 0.0
    lit, hx, hy, hz, hl = lit[on], hx[on], hy[on], hz[on], hl[on]
    nh = np.maximum(0.0, (nx[lit] * hx + ny[lit] * hy + nz[lit] * hz) / hl)
    r = np.maximum(rough[lit], 0.05)
    power = 2.0 / (r * r * r * r) - 2.0
    spec[lit] = light[4] * light[9] * (1.0 - rough[lit]) * nh**power
    return diffuse, spec


def _corner_colours(  # type: ignore[no-untyped-def]
    pk: FloatArray, face: FloatArray, normals, ix, sign, smooth, colors, light, ortho: bool
) -> FloatArray:
    """The corners' colours (9, N) (corner-major RGB) of the triangles ``pk`` (9, N)
    (rows ``ix`` of the batch): shaded at each corner with the batch's ``normals``
    (smooth), or once at the centroid with the unit ``face`` normal (3, N) (flat; the
    three corners alike), in one shading pass over both. ``sign`` turns each face towards
    the camera."""
    sm = np.flatnonzero(smooth)
    fl = np.flatnonzero(~smooth)
    nc = normals.reshape(-1, 9)[ix[sm]].T * sign[sm]  # (9, S)
    ps = pk[:, sm]
    pf = pk[:, fl]
    centre = [(pf[q] + pf[3 + q] + pf[6 + q]) / 3.0 for q in range(3)]
    comp = [np.concatenate([nc[q], nc[3 + q], nc[6 + q], face[q, fl]]) for q in range(3)]
    pos = [np.concatenate([ps[q], ps[3 + q], ps[6 + q], centre[q]]) for q in range(3)]
    c = colors[ix].T  # (4, N) float32
    rough = c[3].astype(np.float64)
    rough = np.concatenate([rough[sm], rough[sm], rough[sm], rough[fl]])
    diffuse, spec = _shade(comp, pos, rough, light, ortho)
    s_n = sm.size
    col = np.empty((9, pk.shape[1]))
    for ch in range(3):
        base = np.concatenate([c[ch, sm], c[ch, sm], c[ch, sm], c[ch, fl]])
        shaded = np.minimum(1.0, base * diffuse + spec)
        for i in range(3):
            col[3 * i + ch, sm] = shaded[i * s_n : (i + 1) * s_n]
            col[3 * i + ch, fl] = shaded[3 * s_n :]
    return col


def _clip(
    tri: FloatArray, col: FloatArray, near: float, smooth: bool
) -> tuple[FloatArray, FloatArray]:
    """One triangle (3, 3) with corner colours ``col`` (3, 3) clipped against the near
    plane (depth = -z >= near): the polygon's corners (n, 3) and colours (n, 3), n in
    0, 3, 4; the colours of a smooth triangle interpolated along the clipped edges."""
    poly: list[FloatArray] = []
    pcol: list[FloatArray] = []
    for i in range(3):
        j = (i + 1) % 3
        a, c = tri[i], tri[j]
        da = -float(a[2]) - near
        dc = -float(c[2]) - near
        if da >= 0.0:
            poly.append(a)
            pcol.append(col[i] if smooth else col[0])
        if (da >= 0.0) != (dc >= 0.0):
            s = da / (da - dc)
            poly.append(a + s * (c - a))
            pcol.append(col[i] + s * (col[j] - col[i]) if smooth else col[0])
    if len(poly) < 3:
        return np.zeros((0, 3)), np.zeros((0, 3))
    return np.array(poly), np.array(pcol)


def _clip_crossing(  # type: ignore[no-untyped-def]
    pk: FloatArray, col: FloatArray, smooth, cross, near: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The triangles ``cross`` (that reach behind the near plane) of ``pk`` and ``col``
    (9, N) clipped one by one, each into a triangle or a quad drawn as the fan (0, 1, 2),
    (0, 2, 3), in their places: the new (9, M) corners, colours and smooth flags."""
    order = [np.delete(np.arange(pk.shape[1]) * 2, cross)]
    pts = [np.delete(pk, cross, axis=1)]
    cols = [np.delete(col, cross, axis=1)]
    for t in cross.tolist():
        poly, pcol = _clip(pk[:, t].reshape(3, 3), col[:, t].reshape(3, 3), near, smooth[t])
        for fan in range(poly.shape[0] - 2):
            order.append(np.array([2 * t + fan]))
            pts.append(poly[[0, fan + 1, fan + 2]].reshape(9, 1))
            cols.append(pcol[[0, fan + 1, fan + 2]].reshape(9, 1))
    keys = np.concatenate(order)
    by = np.argsort(keys, kind="stable")
    return (
        np.concatenate(pts, axis=1)[:, by],
        np.concatenate(cols, axis=1)[:, by],
        smooth[keys[by] // 2],
    )


def scan_setup(
    tris: FloatArray,
    normals: FloatArray,
    colors: NDArray[np.float32],
    flags: NDArray[np.uint8],
    n_closed: int,
    light: FloatArray,
    proj: FloatArray,
    height: int,
    width: int,
    shade: bool = True,
) -> tuple[FloatArray, NDArray[np.int64]]:
    """The rows that :func:`animkit.render.raster.fill_triangles` scans: ``edges``
    (22, N) float64 and ``boxes`` (5, N) int64, a column per screen triangle in drawing
    order (the triangles in order, a triangle clipped into a quad drawn as the fan
    (0, 1, 2), (0, 2, 3)); arguments as :func:`draw_triangles` takes them, ``height`` and
    ``width`` the buffers' size in samples; ``shade`` False leaves the colours 0 (a pass
    that only needs the depth keys).

    Culled, degenerate and off-screen triangles give no column. Each holds the edge
    functions e12, e20, e01 at the first sample of the triangle's box and their steps in
    x and y, the corners' depth keys, 1 / (twice the area) and the corners' colours.
    """
    ortho = proj[3] > 0.5
    near = float(proj[4])
    pt = tris.reshape(-1, 9).T  # (9, T): corner-major x, y, z
    ux, uy, uz = pt[3] - pt[0], pt[4] - pt[1], pt[5] - pt[2]
    wx, wy, wz = pt[6] - pt[0], pt[7] - pt[1], pt[8] - pt[2]
    nx = uy * wz - uz * wy
    ny = uz * wx - ux * wz
    nz = ux * wy - uy * wx
    nn = np.sqrt(nx * nx + ny * ny + nz * nz)
    with np.errstate(divide="ignore", invalid="ignore"):
        nx, ny, nz = nx / nn, ny / nn, nz / nn
    facing = nz if ortho else -(nx * pt[0] + ny * pt[1] + nz * pt[2])
    back = facing < 0.0
    keep = nn != 0.0
    if n_closed > 0:
        keep[:n_closed] &= ~back[:n_closed]  # back faces of closed meshes are culled
    ok0, ok1, ok2 = (-pt[2] - near) >= 0.0, (-pt[5] - near) >= 0.0, (-pt[8] - near) >= 0.0
    keep &= ok0 | ok1 | ok2  # wholly behind the near plane: nothing to draw
    ix = np.flatnonzero(keep)
    pk = pt[:, ix]
    smooth = flags[ix] == 1
    if shade:
        sign = np.where(back[ix], -1.0, 1.0)
        face = np.stack([nx[ix], ny[ix], nz[ix]]) * sign
        col = _corner_colours(pk, face, normals, ix, sign, smooth, colors, light, ortho)
    else:
        col = np.zeros((9, ix.size))
    # Near clipping: triangles wholly in front stay as they are; the few that cross the
    # plane are clipped one by one.
    cross = np.flatnonzero(~(ok0 & ok1 & ok2)[ix])
    if cross.size:
        pk, col, smooth = _clip_crossing(pk, col, smooth, cross, near)
    f = proj[0]
    if ortho:
        x = [proj[1] + f * pk[3 * i] for i in range(3)]
        y = [proj[2] - f * pk[3 * i + 1] for i in range(3)]
        k = [pk[3 * i + 2] for i in range(3)]  # the key -depth is z itself
    else:
        d = [-pk[3 * i + 2] for i in range(3)]
        x = [proj[1] + f * pk[3 * i] / d[i] for i in range(3)]
        y = [proj[2] - f * pk[3 * i + 1] / d[i] for i in range(3)]
        k = [1.0 / d[i] for i in range(3)]
    x0, x1, x2 = x
    y0, y1, y2 = y
    area = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)
    flip = area < 0.0  # counter-clockwise: corners 1 and 2 swap
    x1, x2 = np.where(flip, x2, x1), np.where(flip, x1, x2)
    y1, y2 = np.where(flip, y2, y1), np.where(flip, y1, y2)
    k1, k2 = np.where(flip, k[2], k[1]), np.where(flip, k[1], k[2])
    c1 = np.where(flip, col[6:9], col[3:6])
    c2 = np.where(flip, col[3:6], col[6:9])
    area = np.abs(area)
    with np.errstate(invalid="ignore"):
        xmin = np.maximum(np.ceil(np.minimum(np.minimum(x0, x1), x2) - 0.5), 0.0)
        xmax = np.minimum(np.floor(np.maximum(np.maximum(x0, x1), x2) - 0.5), width - 1.0)
        ymin = np.maximum(np.ceil(np.minimum(np.minimum(y0, y1), y2) - 0.5), 0.0)
        ymax = np.minimum(np.floor(np.maximum(np.maximum(y0, y1), y2) - 0.5), height - 1.0)
    ok = np.flatnonzero((area >= 1e-12) & (xmin <= xmax) & (ymin <= ymax))
    edges = np.empty((EDGE_ROWS, ok.size))
    boxes = np.empty((BOX_ROWS, ok.size), np.int64)
    if ok.size == 0:
        return edges, boxes
    x0, x1, x2, y0, y1, y2 = x0[ok], x1[ok], x2[ok], y0[ok], y1[ok], y2[ok]
    xmin, ymin = xmin[ok], ymin[ok]
    sx = xmin + 0.5
    sy = ymin + 0.5
    a0, b0 = -(y2 - y1), x2 - x1
    a1, b1 = -(y0 - y2), x0 - x2
    a2, b2 = -(y1 - y0), x1 - x0
    edges[0] = b0 * (sy - y1) + a0 * (sx - x1)
    edges[1] = b1 * (sy - y2) + a1 * (sx - x2)
    edges[2] = b2 * (sy - y0) + a2 * (sx - x0)
    edges[3], edges[4], edges[5] = a0, a1, a2
    edges[6], edges[7], edges[8] = b0, b1, b2
    edges[9], edges[10], edges[11] = k[0][ok], k1[ok], k2[ok]
    edges[12] = 1.0 / area[ok]
    edges[13:16], edges[16:19], edges[19:22] = col[0:3, ok], c1[:, ok], c2[:, ok]
    boxes[0], boxes[1], boxes[2], boxes[3] = xmin, xmax[ok], ymin, ymax[ok]
    boxes[4] = smooth[ok]
    return edges, boxes


def draw_triangles(
    tris: FloatArray,
    normals: FloatArray,
    colors: NDArray[np.float32],
    flags: NDArray[np.uint8],
    n_closed: int,
    light: FloatArray,
    proj: FloatArray,
    cbuf: NDArray[np.float32],
    kbuf: NDArray[np.float32],
    shade: bool = True,
) -> None:
    """Shade and z-buffer camera-space triangles into a whole supersampled frame.

    Args:
        tris: (T, 3, 3) float64 vertices in camera space.
        normals: (T, 3, 3) float64 unit normals at the corners, camera space; read for
            the triangles flagged smooth.
        colors: (T, 4) float32 base colours in [0, 1] and roughness in [0, 1].
        flags: (T,) uint8: 1 for a smooth (Gouraud-shaded) triangle, 0 for a flat one.
        n_closed: the first ``n_closed`` triangles belong to closed, outward-wound meshes
            and are skipped when they face away from the camera (back-face culling).
        light: float64 ``[lx, ly, lz, ambient, key, fx, fy, fz, fill, specular]``: a key
            light and a fill light, unit directions towards the lights in camera space,
            and the strength of the key light's highlight.
        proj: the projection (see :mod:`animkit.render.raster`).
        cbuf, kbuf: (H, W, 3) float32 colour and (H, W) float32 depth-key buffers.
        shade: False draws the colour 0 (a pass that reads only the depth keys).

    Open faces are two-sided: the normal is turned towards the camera. A corner's colour
    is ``min(1, base * (ambient + key max(0, n.l) + fill max(0, n.f)) + highlight)``;
    smooth triangles interpolate their corners' colours (Gouraud), flat ones are shaded
    once at the centroid.
    """
    if tris.shape[0] == 0:
        return
    h, w = kbuf.shape
    edges, boxes = scan_setup(tris, normals, colors, flags, n_closed, light, proj, h, w, shade)
    if edges.shape[1]:
        first_call(raster.fill_triangles, edges, boxes, cbuf, kbuf)
