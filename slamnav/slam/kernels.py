"""Compiled (numba) inner loops of the scan matcher and the map update.

Each kernel does, element by element and in the same float32 / integer arithmetic, what the
numpy expressions it replaces did (see :meth:`slamnav.slam.scanmatch.LikelihoodField.distance_sq`,
:func:`slamnav.slam.scanmatch.scan_loglik` and :meth:`slamnav.slam.grid.OccupancyMaps.integrate`),
so the results are bit-for-bit the same; only the temporaries and fancy-index passes go.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def _lookup_sq(x, y, row, off, flat_labels, hx, hy, x0, y0, inv, wmax, hmax, rpm, W, cap2):
    """One squared distance (float32 in, float32 out); mirrors ``distance_sq``."""
    u = (x - x0) * inv
    if u < np.float32(0.0):
        u = np.float32(0.0)
    if u > wmax:
        u = wmax
    u = u + np.float32(0.5)
    v = (y - y0) * inv
    if v < np.float32(0.0):
        v = np.float32(0.0)
    if v > hmax:
        v = hmax
    v = v + np.float32(0.5)
    idx = ((np.intp(v) + row * rpm) * W) + np.intp(u)
    lab = flat_labels[idx]
    dx = x - hx[lab]
    dy = (y + off) - hy[lab]
    d = dx * dx + dy * dy
    return cap2 if d > cap2 else d


@numba.njit(cache=True)
def distance_sq_kernel(x, y, rows, offs, flat_labels, hx, hy, x0, y0, inv, wmax, hmax, rpm, W, cap2, out):
    """x, y, out: (n, M) float32; rows (n,) intp; offs (n,) float32 stacking offsets."""
    for a in range(x.shape[0]):
        r = rows[a]
        o = offs[a]
        for j in range(x.shape[1]):
            out[a, j] = _lookup_sq(x[a, j], y[a, j], r, o, flat_labels, hx, hy, x0, y0, inv,
                                   wmax, hmax, rpm, W, cap2)
    return out


@numba.njit(cache=True)
def scan_distance_sq_kernel(px, py, c, s, bx, by, rows, offs, flat_labels, hx, hy, x0, y0, inv,
                            wmax, hmax, rpm, W, cap2, out):
    """Endpoints of scan (bx, by) (B,) float32 from poses (px, py) with heading cos/sin (c, s),
    all (n, C) float32, and their squared distances into out (n, C, B)."""
    for a in range(px.shape[0]):
        r = rows[a]
        o = offs[a]
        for k in range(px.shape[1]):
            p0, p1, ck, sk = px[a, k], py[a, k], c[a, k], s[a, k]
            for b in range(bx.shape[0]):
                xb = (p0 + ck * bx[b]) - sk * by[b]
                yb = (p1 + sk * bx[b]) + ck * by[b]
                out[a, k, b] = _lookup_sq(xb, yb, r, o, flat_labels, hx, hy, x0, y0, inv,
                                          wmax, hmax, rpm, W, cap2)
    return out


@numba.njit(cache=True)
def free_update_kernel(flat, cf, sf, u0, v0, ray_beam, d, base, pw, umax, vmax, free, lo, idx):
    """Free-space samples of all maps: cf/sf (N, beams) float32 cos/sin, u0/v0 (N,) float32,
    d (S,) float32 sample distances in cells, base (N,) map offsets; idx (N·S,) scratch.
    Every sampled cell gets max(old + free, lo) once, from its value before this update
    (duplicates write the same value, as the numpy gather/scatter did)."""
    n = cf.shape[0]
    S = ray_beam.shape[0]
    for m in range(n):
        bm = base[m]
        for k in range(S):
            bb = ray_beam[k]
            uu = cf[m, bb] * d[k] + u0[m]
            vv = sf[m, bb] * d[k] + v0[m]
            if uu < np.float32(0.0):
                uu = np.float32(0.0)
            if uu > umax:
                uu = umax
            if vv < np.float32(0.0):
                vv = np.float32(0.0)
            if vv > vmax:
                vv = vmax
            idx[m * S + k] = np.intp(vv) * pw + np.intp(uu) + bm
    vals = np.empty(idx.shape[0], dtype=np.int16)
    for t in range(idx.shape[0]):
        v = np.int32(flat[idx[t]]) + free
        if v < lo:
            v = lo
        vals[t] = v
    for t in range(idx.shape[0]):
        flat[idx[t]] = vals[t]

