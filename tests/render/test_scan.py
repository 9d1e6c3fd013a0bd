"""Triangle drawing (numpy setup, compiled scan) equals a scalar reference of the whole
pipeline bit for bit: shading, back-face culling, near clipping, projection, edge setup
and the z-buffered scan, one triangle after another, on random batches and on scenes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from animkit.render import _scan

LIGHT = np.array([0.3, 0.8, 0.52, 0.25, 0.7, -0.6, 0.2, 0.77, 0.2, 0.5])
LIGHT[0:3] /= np.linalg.norm(LIGHT[0:3])
LIGHT[5:8] /= np.linalg.norm(LIGHT[5:8])


def _shade(n, p, rough, light, ortho):
    """The light at one surface point: (diffuse, specular), in Python floats."""
    nl = n[0] * light[0] + n[1] * light[1] + n[2] * light[2]
    fill = n[0] * light[5] + n[1] * light[6] + n[2] * light[7]
    diffuse = light[3] + light[4] * max(0.0, nl) + light[8] * max(0.0, fill)
    spec = 0.0
    if rough < 1.0 and nl > 0.0 and light[4] > 0.0:
        if ortho:
            v = (0.0, 0.0, 1.0)
        else:
            vl = math.sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2])
            v = (-p[0] / vl, -p[1] / vl, -p[2] / vl)
        h = (light[0] + v[0], light[1] + v[1], light[2] + v[2])
        hl = math.sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2])
        if hl > 0.0:
            nh = max(0.0, (n[0] * h[0] + n[1] * h[1] + n[2] * h[2]) / hl)
            r = max(rough, 0.05)
            spec = light[4] * light[9] * (1.0 - rough) * nh ** (2.0 / (r * r * r * r) - 2.0)
    return diffuse, spec


def _screen(p, proj):
    f, d = proj[0], -p[2]
    if proj[3] > 0.5:
        return proj[1] + f * p[0], proj[2] - f * p[1], -d
    return proj[1] + f * p[0] / d, proj[2] - f * p[1] / d, 1.0 / d


def _fill(v, c, smooth, cbuf, kbuf):
    """Z-buffer one screen triangle ``v`` (3 x (x, y, key)) of corner colours ``c``."""
    (x0, y0, k0), (x1, y1, k1), (x2, y2, k2) = v
    c0, c1, c2 = c
    area = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)
    if abs(area) < 1e-12:
        return
    if area < 0.0:
        x1, y1, k1, c1, x2, y2, k2, c2 = x2, y2, k2, c2, x1, y1, k1, c1
        area = -area
    h, w = kbuf.shape
    xmin = max(math.ceil(min(x0, x1, x2) - 0.5), 0)
    xmax = min(math.floor(max(x0, x1, x2) - 0.5), w - 1)
    ymin = max(math.ceil(min(y0, y1, y2) - 0.5), 0)
    ymax = min(math.floor(max(y0, y1, y2) - 0.5), h - 1)
    inv = 1.0 / area
    sx, sy = xmin + 0.5, ymin + 0.5
    a = (-(y2 - y1), -(y0 - y2), -(y1 - y0))
    b = (x2 - x1, x0 - x2, x1 - x0)
    row = [
        b[0] * (sy - y1) + a[0] * (sx - x1),
        b[1] * (sy - y2) + a[1] * (sx - x2),
        b[2] * (sy - y0) + a[2] * (sx - x0),
    ]
    for py in range(ymin, ymax + 1):
        e = list(row)
        for px in range(xmin, xmax + 1):
            if e[0] >= 0.0 and e[1] >= 0.0 and e[2] >= 0.0:
                k = (e[0] * k0 + e[1] * k1 + e[2] * k2) * inv
                if k > kbuf[py, px]:
                    kbuf[py, px] = k
                    for ch in range(3):
                        if smooth:
                            cbuf[py, px, ch] = (e[0] * c0[ch] + e[1] * c1[ch] + e[2] * c2[ch]) * inv
                        else:
                            cbuf[py, px, ch] = c0[ch]
            e = [e[i] + a[i] for i in range(3)]
        row = [row[i] + b[i] for i in range(3)]


def reference(tris, normals, colors, flags, n_closed, light, proj, cbuf, kbuf):
    """The scalar pipeline: each triangle shaded, culled, clipped, projected and scanned."""
    ortho, near = proj[3] > 0.5, proj[4]
    for t in range(tris.shape[0]):
        v = [[float(q) for q in tris[t, i]] for i in range(3)]
        u = [v[1][q] - v[0][q] for q in range(3)]
        w = [v[2][q] - v[0][q] for q in range(3)]
        n = [u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]]
        nn = math.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
        if nn == 0.0:
            continue
        n = [q / nn for q in n]
        facing = n[2] if ortho else -(n[0] * v[0][0] + n[1] * v[0][1] + n[2] * v[0][2])
        sign = 1.0
        if facing < 0.0:
            if t < n_closed:
                continue
            n, sign = [-q for q in n], -1.0
        rough, smooth = float(colors[t, 3]), bool(flags[t] == 1)
        base = [float(colors[t, ch]) for ch in range(3)]
        if smooth:
            corner = []
            for i in range(3):
                ni = [sign * float(normals[t, i, q]) for q in range(3)]
                d, s = _shade(ni, v[i], rough, light, ortho)
                corner.append([min(1.0, base[ch] * d + s) for ch in range(3)])
        else:
            centre = [(v[0][q] + v[1][q] + v[2][q]) / 3.0 for q in range(3)]
            d, s = _shade(n, centre, rough, light, ortho)
            corner = [[min(1.0, base[ch] * d + s) for ch in range(3)]] * 3
        poly, pcol = [], []
        for i in range(3):
            j = (i + 1) % 3
            da, dc = -v[i][2] - near, -v[j][2] - near
            if da >= 0.0:
                poly.append(v[i])
                pcol.append(corner[i])
            if (da >= 0.0) != (dc >= 0.0):
                s = da / (da - dc)
                poly.append([v[i][q] + s * (v[j][q] - v[i][q]) for q in range(3)])
                pcol.append([corner[i][q] + s * (corner[j][q] - corner[i][q]) for q in range(3)])
        if not smooth:
            pcol = [corner[0]] * len(poly)
        screen = [_screen(p, proj) for p in poly]
        for fan in range(len(poly) - 2):
            pick = (0, fan + 1, fan + 2)
            _fill([screen[i] for i in pick], [pcol[i] for i in pick], smooth, cbuf, kbuf)


def _batch(rng, count, ortho):
    """Random camera-space triangles, some reaching behind the near plane, some tiny."""
    centre = rng.uniform([-1.5, -1.2, -4.0], [1.5, 1.2, -0.5], (count, 1, 3))
    tris = centre + rng.normal(0.0, 0.5, (count, 3, 3))
    tris[::9] = centre[::9] + rng.normal(0.0, 1e-4, (len(tris[::9]), 3, 3))
    tris[::13, 1] = tris[::13, 0]  # degenerate
    normals = rng.normal(size=(count, 3, 3))
    normals /= np.linalg.norm(normals, axis=2, keepdims=True)
    colors = rng.uniform(0.0, 1.0, (count, 4)).astype(np.float32)
    colors[::4, 3] = 1.0  # no highlight
    flags = (rng.uniform(size=count) < 0.5).astype(np.uint8)
    proj = np.array([30.0 if ortho else 40.0, 33.0, 25.0, 1.0 if ortho else 0.0, 0.7])
    return tris, normals, colors, flags, proj


@pytest.mark.parametrize("ortho", [False, True])
@pytest.mark.parametrize("seed", range(4))
def test_drawing_equals_the_scalar_pipeline_bit_for_bit(seed, ortho):
    rng = np.random.default_rng(seed)
    tris, normals, colors, flags, proj = _batch(rng, 60, ortho)
    n_closed = 25
    got_c = np.full((50, 66, 3), 0.5, np.float32)
    got_k = np.full((50, 66), -np.inf, np.float32)
    got_k[10:20, 10:30] = 0.4  # something drawn before
    want_c, want_k = got_c.copy(), got_k.copy()
    _scan.draw_triangles(tris, normals, colors, flags, n_closed, LIGHT, proj, got_c, got_k)
    reference(tris, normals, colors, flags, n_closed, LIGHT, proj, want_c, want_k)
    assert (want_k > -np.inf).sum() > 500  # the batch draws something
    np.testing.assert_array_equal(got_k, want_k)
    np.testing.assert_array_equal(got_c, want_c)


def test_the_setup_clips_at_the_near_plane_and_drops_what_it_cannot_see():
    proj = np.array([40.0, 33.0, 25.0, 0.0, 0.7])
    behind = [[0.0, 0.0, -0.2], [1.0, 0.0, -0.3], [0.0, 1.0, -0.1]]
    crossing = [[0.0, 0.0, -2.0], [1.0, 0.0, -2.0], [0.0, 1.0, -0.1]]  # one corner behind
    off = [[90.0, 0.0, -2.0], [91.0, 0.0, -2.0], [90.0, 1.0, -2.0]]  # off the screen
    tris = np.array([behind, crossing, off])
    args = (np.zeros((3, 3, 3)), np.ones((3, 4), np.float32), np.zeros(3, np.uint8), 0)
    edges, boxes = _scan.scan_setup(tris, *args, LIGHT, proj, 50, 66)
    assert edges.shape == (_scan.EDGE_ROWS, 2) and boxes.shape == (_scan.BOX_ROWS, 2)  # a quad


def test_a_depth_pass_writes_the_keys_alone():
    rng = np.random.default_rng(7)
    tris, normals, colors, flags, proj = _batch(rng, 40, False)
    keys = [np.full((50, 66), -np.inf, np.float32) for _ in range(2)]
    cbufs = [np.zeros((50, 66, 3), np.float32) for _ in range(2)]
    _scan.draw_triangles(tris, normals, colors, flags, 0, LIGHT, proj, cbufs[0], keys[0])
    _scan.draw_triangles(tris, normals, colors, flags, 0, LIGHT, proj, cbufs[1], keys[1], False)
    np.testing.assert_array_equal(keys[1], keys[0])
    assert cbufs[0].any() and not cbufs[1].any()
