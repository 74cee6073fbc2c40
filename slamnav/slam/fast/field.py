"""Compiled likelihood field: pooling the occupied cells' hit points, the exact nearest-cell
transform, and the distance lookup (reference: :func:`slamnav.slam.reference.likelihood_fields`
and :func:`slamnav.slam.reference.distance_sq`; float32 hit points and distances)."""

from __future__ import annotations

import numba
import numpy as np


#: the trailing-zero count of a 64-bit word w with one bit set: TRAILING[(w · DE_BRUIJN) >> 58]
DE_BRUIJN = np.uint64(0x03F79D71B4CB0A89)
TRAILING = np.zeros(64, dtype=np.int64)
for _i in range(64):
    TRAILING[((1 << _i) * 0x03F79D71B4CB0A89 % (1 << 64)) >> 58] = _i
del _i


@numba.njit(cache=True)
def lookup_sq(x, y, row, f):
    """One squared distance (float32 in, float32 out) in map ``row``'s field ``f``
    (:class:`~slamnav.slam.fast.args.FieldArgs`) — :func:`reference.distance_sq` for one point."""
    u = (x - f.x0) * f.inv
    if u < np.float32(0.0):
        u = np.float32(0.0)
    if u > f.wmax:
        u = f.wmax
    u = u + np.float32(0.5)
    v = (y - f.y0) * f.inv
    if v < np.float32(0.0):
        v = np.float32(0.0)
    if v > f.hmax:
        v = f.hmax
    v = v + np.float32(0.5)
    lab = f.labels[((np.intp(v) + row * f.rpm) * f.W) + np.intp(u)]
    dx = x - f.hx[lab]
    dy = y - f.hy[lab]
    d = dx * dx + dy * dy
    return f.cap2 if d > f.cap2 else d


@numba.njit(cache=True)
def endpoint_extent_kernel(px, py, c, s, bx, by):
    """(x min, x max, y min, y max) over particles n and beams j of the scan endpoints
    x = px[n] + c[n]·bx[j] − s[n]·by[j], y = py[n] + s[n]·bx[j] + c[n]·by[j] (c, s the
    headings' cos/sin; bx, by float32, robot frame), without the (N, M) arrays."""
    x0, x1, y0, y1 = np.inf, -np.inf, np.inf, -np.inf
    for n in range(px.shape[0]):
        for j in range(bx.shape[0]):
            u, v = np.float64(bx[j]), np.float64(by[j])
            x = px[n] + c[n] * u - s[n] * v
            y = py[n] + s[n] * u + c[n] * v
            x0, x1, y0, y1 = min(x0, x), max(x1, x), min(y0, y), max(y1, y)
    return x0, x1, y0, y1


@numba.njit(cache=True)
def distance_sq_kernel(x, y, rows, f, out):
    """x, y, out: (n, M) float32; rows (n,) intp — :func:`reference.distance_sq`."""
    for a in range(x.shape[0]):
        r = rows[a]
        for j in range(x.shape[1]):
            out[a, j] = lookup_sq(x[a, j], y[a, j], r, f)
    return out


@numba.njit(cache=True)
def pool_hits_kernel(store, offsets, i0, i1, j0, j1, thr, factor, H, HS, W, x0c, y0c, res, scale,
                     lab, hx, hy, blocks, use_blocks):
    """Occupied field cells of every map's window and their hit points —
    :func:`reference.pool_occupied_cells`, all maps at once. ``store`` (N, rows, cols) int16
    (padded, C-contiguous; cells above ``thr`` are occupied), rows i0:i1 and columns j0:j1;
    ``factor`` × ``factor`` fine cells make a field cell whose hit point is the mean of its
    occupied fine cells' (fine cell centre + ``offsets`` (N, rows, cols, 2) · ``scale``).

    Writes label L ≥ 1 into ``lab`` ((N·HS, W) int32, zero-filled; map k's field rows are
    k·HS … k·HS + H − 1) at the occupied field cells, in raster order, and the hit point of
    label L into hx[L], hy[L] (world units: x0c / y0c the window's corner, ``res`` the fine
    cell). Returns the number of labels + 1. The field cells with hits are kept in a bitmap,
    so the labels are given without a pass over every field cell of every map.

    The cells are visited block by block (8 × 8 cells, raster order inside each), through
    each block's mask of occupied cells: with ``use_blocks`` (the masks ``blocks`` are for
    this ``thr``) the kept one, so only the occupied cells are read; otherwise one made from
    the block's cells."""
    n_maps = store.shape[0]
    occ, sh, bw = blocks.occ_mask, 3, blocks.bw
    nb = blocks.whole.shape[0]
    cnt = np.zeros(H * W, dtype=np.int64)
    sx = np.zeros(H * W)
    sy = np.zeros(H * W)
    touched = np.zeros((H * W + 63) >> 6, dtype=np.uint64)   # one bit per field cell with a hit
    L = 0
    for k in range(n_maps):
        for br in range(i0 >> sh, ((i1 - 1) >> sh) + 1):
            ra, rz = max(i0, br << sh), min(i1, (br + 1) << sh)
            for bc in range(j0 >> sh, ((j1 - 1) >> sh) + 1):
                ca, cz = max(j0, bc << sh), min(j1, (bc + 1) << sh)
                if use_blocks:
                    mask = occ[k * nb + br * bw + bc]
                else:                               # the mask made from the cells themselves
                    mask = np.uint64(0)
                    for pr in range(ra, rz):
                        for pc in range(ca, cz):
                            if store[k, pr, pc] > thr:
                                mask |= np.uint64(1) << np.uint64(((pr & 7) << 3) | (pc & 7))
                if mask == 0:
                    continue
                for pr in range(ra, rz):
                    bits = (mask >> np.uint64((pr & 7) << 3)) & np.uint64(255)
                    if bits == 0:
                        continue
                    r = pr - i0
                    fr = r // factor
                    for pc in range(ca, cz):
                        if (bits >> np.uint64(pc & 7)) & np.uint64(1):
                            c = pc - j0
                            idx = fr * W + c // factor
                            if cnt[idx] == 0:
                                touched[idx >> 6] |= np.uint64(1) << np.uint64(idx & 63)
                            cnt[idx] += 1
                            sx[idx] += (c + 0.5) + offsets[k, pr, pc, 0] * scale
                            sy[idx] += (r + 0.5) + offsets[k, pr, pc, 1] * scale
        # the field cells with hits, in raster order: the set bits of ``touched``, lowest first
        for wd in range(touched.shape[0]):
            bits = touched[wd]
            while bits != 0:
                low = bits & (~bits + np.uint64(1))
                idx = (wd << 6) + TRAILING[(low * DE_BRUIJN) >> np.uint64(58)]
                fr = idx // W
                L += 1
                hx[L] = x0c + (sx[idx] / cnt[idx]) * res
                hy[L] = y0c + (sy[idx] / cnt[idx]) * res
                lab[k * HS + fr, idx - fr * W] = L
                cnt[idx] = 0
                sx[idx] = 0.0
                sy[idx] = 0.0
                bits ^= low
            touched[wd] = np.uint64(0)
    return L + 1


@numba.njit(cache=True)
def nearest_label_kernel(lab, n_maps, H, HS, reach):
    """Exact Euclidean nearest-occupied-cell labels (Felzenszwalb & Huttenlocher's two-pass
    distance transform, between cell centres), map by map, in place — the nearest cell of
    ``scipy.ndimage.distance_transform_edt(..., return_indices=True)`` in
    :func:`reference.likelihood_field`, ties included. ``lab`` (n_maps·HS, W) int32 holds a
    label > 0 at occupied cells and 0 elsewhere in map k's rows k·HS … k·HS + H − 1;
    afterwards every one of those cells within ``reach`` cells of an occupied cell of the same
    map holds the label of the nearest one (cells farther keep 0: farther than the field's
    cap, so it makes no difference). Rows between the maps' blocks are left alone."""
    W = lab.shape[1]
    near = np.empty((H, W), dtype=np.int32)      # nearest occupied row in the same column, −1: none
    up = np.empty(W, dtype=np.int32)
    v = np.empty(W, dtype=np.int64)
    z = np.empty(W + 1)
    f = np.empty(W)
    r2max = reach * reach
    for k in range(n_maps):
        base = k * HS
        for c in range(W):                        # pass 1, down the columns, row by row
            near[0, c] = 0 if lab[base, c] > 0 else -1
        for r in range(1, H):
            for c in range(W):
                near[r, c] = r if lab[base + r, c] > 0 else near[r - 1, c]
        for c in range(W):
            up[c] = -1
        for r in range(H - 1, -1, -1):            # … and up
            for c in range(W):
                if lab[base + r, c] > 0:
                    up[c] = r
                u = up[c]
                if u >= 0:
                    d = near[r, c]
                    if d < 0 or u - r < r - d:
                        near[r, c] = u
        for r in range(H):                        # pass 2, along the rows: lower envelope
            n = -1
            for q in range(W):
                if near[r, q] < 0:
                    continue
                dq = r - near[r, q]
                if dq * dq > r2max:
                    continue
                f[q] = dq * dq
                if n < 0:
                    n = 0
                    v[0] = q
                    z[0] = -np.inf
                    z[1] = np.inf
                    continue
                p = v[n]
                s = ((f[q] + q * q) - (f[p] + p * p)) / (2.0 * (q - p))
                while s <= z[n]:             # z[0] = −∞ stops it at the first parabola
                    n -= 1
                    p = v[n]
                    s = ((f[q] + q * q) - (f[p] + p * p)) / (2.0 * (q - p))
                n += 1
                v[n] = q
                z[n] = s
                z[n + 1] = np.inf
            if n < 0:
                continue
            j = 0
            for c in range(W):
                while z[j + 1] < c:
                    j += 1
                q = v[j]
                dc = c - q
                if f[q] + dc * dc <= r2max:
                    lab[base + r, c] = lab[base + near[r, q], q]
