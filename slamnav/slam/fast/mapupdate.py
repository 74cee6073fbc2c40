"""Compiled map update: the inverse sensor model of every particle's map in three passes
(reference: :func:`slamnav.slam.reference.integrate_scan`, in float64 log-odds; these
kernels keep int16 units of 0.001 and int8 offsets of 1/254 cell). The hits'
cells are read first (:func:`hits_gather_kernel`), the free samples lowered
(:func:`free_update_kernel`), then the hits written (:func:`hits_scatter_kernel`): a hit wins
over a pass, and every cell changes once per scan, from its value before the scan."""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, inline="always")
def _square_exit(ur, vr, x0, y0, side, c, s, ic, js):
    """Distance along the beam (direction c, s; ic = 1/c, js = 1/s, 0 where c or s is 0) from
    (ur, vr) to where it leaves the square [x0, x0 + side) × [y0, y0 + side)."""
    t = np.inf
    if c > 0:
        t = (x0 + side - ur) * ic
    elif c < 0:
        t = (x0 - ur) * ic
    if s > 0:
        t = min(t, (y0 + side - vr) * js)
    elif s < 0:
        t = min(t, (y0 - vr) * js)
    return t


@numba.njit(cache=True)
def free_update_kernel(maps, cf, sf, u0, v0, ray_beam, starts, ends, d, dstep, free, lo, idx, vals, bidx, blocks):
    """Free-space samples of all maps (:class:`~slamnav.slam.fast.args.MapsArgs`) —
    :func:`reference.free_cells` + :func:`reference.log_odds_update` with l_free: cf/sf
    (N, beams) cos/sin, u0/v0 (N,) padded sensor cells; the samples, beam after beam, are
    ray_beam (S,) and d (S,) their distances in cells (``dstep`` apart along a beam), beam g's
    being starts[g]:ends[g]; idx (S,) integer, vals (S,) int16 and bidx (S,) integer scratch,
    reused map after map (it stays in cache). A sample off the arena lands on the padding ring
    (never reported) instead of being dropped. Every sampled cell gets max(old + free, lo)
    once, from its value before this update: a map's cells are read (and the new values
    computed) in a first pass and written in a second, so a cell sampled twice writes the
    same value twice.

    Samples in a block whose cells are all at ``lo`` already are skipped (max(lo + free, lo)
    = lo: the skip changes nothing), and the beam jumps to its first sample past that block,
    or past the whole group of 4 × 4 blocks when all of them are at ``lo``; ``blocks``
    (:class:`~slamnav.slam.fast.args.BlockArgs`) holds the counts, which every write keeps
    up to date. Once the robot has been over a stretch of floor a few times most samples fall
    in such blocks, so the update costs little more than the cells it changes."""
    flat = maps.flat
    pw = maps.pw
    umax = maps.pw - 0.5
    vmax = maps.ph - 0.5
    n = cf.shape[0]
    at_lo, above, cells, full, groups = blocks.at_lo, blocks.above, blocks.cells, blocks.full, blocks.group_blocks
    sh, bw, thr, gw = blocks.shift, blocks.bw, blocks.thr, blocks.gw
    gsh = sh + 2
    side = 1 << sh
    gside = 1 << gsh
    nb = cells.shape[0]
    ng = groups.shape[0]
    per_cell = 1.0 / dstep
    for m in range(n):
        bm = maps.base[m]
        mk = bm // blocks.stride
        cb = mk * nb
        cg = mk * ng
        w = 0
        for g in range(starts.shape[0]):
            k = starts[g]
            e = ends[g]
            c = cf[m, ray_beam[k]]
            s = sf[m, ray_beam[k]]
            ic = 1.0 / c if c != 0.0 else 0.0
            js = 1.0 / s if s != 0.0 else 0.0
            while k < e:
                ur = u0[m] + c * d[k]
                vr = v0[m] + s * d[k]
                iu = np.intp(min(max(ur, 0.0), umax))
                iv = np.intp(min(max(vr, 0.0), vmax))
                q = (iv >> gsh) * gw + (iu >> gsh)
                b = (iv >> sh) * bw + (iu >> sh)
                if full[cg + q] == groups[q]:
                    sq, x0, y0 = gside, (iu >> gsh) << gsh, (iv >> gsh) << gsh
                elif at_lo[cb + b] == cells[b]:
                    sq, x0, y0 = side, (iu >> sh) << sh, (iv >> sh) << sh
                else:
                    i = iv * pw + iu + bm
                    idx[w] = i
                    bidx[w] = b
                    v = np.int32(flat[i]) + free
                    vals[w] = lo if v < lo else v
                    w += 1
                    k += 1
                    continue
                k += 1
                if x0 <= ur < x0 + sq and y0 <= vr < y0 + sq:
                    # every later sample of the beam inside this square is in it too
                    jump = (_square_exit(ur, vr, x0, y0, sq, c, s, ic, js) - 1e-6) * per_cell
                    if jump >= 1.0:
                        k += np.intp(min(jump, e - k))
        for k in range(w):
            i = idx[k]
            old = flat[i]
            new = vals[k]
            if old != new:
                flat[i] = new
                b = bidx[k]
                was = at_lo[cb + b]
                at_lo[cb + b] = was + (new == lo) - (old == lo)
                above[cb + b] = above[cb + b] + (new > thr) - (old > thr)
                if (was == cells[b]) != (at_lo[cb + b] == cells[b]):
                    bv = b // bw
                    q = cg + (bv >> 2) * gw + ((b - bv * bw) >> 2)
                    full[q] = full[q] + (at_lo[cb + b] == cells[b]) - (was == cells[b])


@numba.njit(cache=True)
def hits_gather_kernel(maps, c, s, hb, hr, u0, v0, scale, idx, val, obs):
    """The hit cells of every map, before the free-space update — :func:`reference.hit_cells`.

    c, s (N, beams) float64 cos/sin of the world beam headings; hb (H,) the beams with a
    return, hr (H,) their ranges in cells; u0, v0 (N,) the sensor's padded cell coordinates.
    For every map and hit (map-major), an endpoint inside the padded grid writes its flat
    index, the cell's current value and where in the cell it fell (x, y in 1/``scale`` cells,
    rounded half to even) into idx, val, obs (an endpoint within one cell outside the arena
    lands in the border cell). Returns the count."""
    flat, pw, ph = maps.flat, maps.pw, maps.ph
    n = 0
    umax = pw - 1.5
    vmax = ph - 1.5
    for m in range(c.shape[0]):
        for j in range(hb.shape[0]):
            b = hb[j]
            hu = u0[m] + c[m, b] * hr[j]
            hv = v0[m] + s[m, b] * hr[j]
            if not (hu >= 0 and hu < pw and hv >= 0 and hv < ph):
                continue
            cu = np.int64(min(max(hu, 1.0), umax))
            cv = np.int64(min(max(hv, 1.0), vmax))
            i = maps.base[m] + cv * pw + cu
            idx[n] = i
            val[n] = flat[i]
            ox = min(max(hu - cu - 0.5, -0.5), 0.5)
            oy = min(max(hv - cv - 0.5, -0.5), 0.5)
            obs[n, 0] = np.int16(np.rint(ox * scale))
            obs[n, 1] = np.int16(np.rint(oy * scale))
            n += 1
    return n


@numba.njit(cache=True)
def hits_scatter_kernel(flat, offs, idx, val, obs, n, occ, hi, rate, lo, blocks):
    """Write the hits gathered by :func:`hits_gather_kernel` after the free-space update —
    :func:`reference.log_odds_update` with l_occ and :func:`reference.mean_hit_point_update`:
    value min(before + occ, hi), and the cell's running mean hit point (a cell with no
    evidence of occupancy before takes the new point). A cell hit twice takes the last hit's
    values, both computed from the cell as it was before this scan. The block counts
    (``blocks``, with ``lo`` the map's l_min in units) follow every changed value."""
    sh, bw, thr, stride, pw = blocks.shift, blocks.bw, blocks.thr, blocks.stride, blocks.pw
    nb = blocks.cells.shape[0]
    ng = blocks.group_blocks.shape[0]
    for t in range(n):
        i = idx[t]
        v = np.int32(val[t]) + occ
        new = hi if v > hi else v
        old = flat[i]
        if old != new:
            flat[i] = new
            m = i // stride
            r = i - m * stride
            row = r // pw
            col = r - row * pw
            bl = (row >> sh) * bw + (col >> sh)
            b = m * nb + bl
            was = blocks.at_lo[b]
            blocks.at_lo[b] = was + (new == lo) - (old == lo)
            blocks.above[b] = blocks.above[b] + (new > thr) - (old > thr)
            if (was == blocks.cells[bl]) != (blocks.at_lo[b] == blocks.cells[bl]):
                q = m * ng + (row >> (sh + 2)) * blocks.gw + (col >> (sh + 2))
                blocks.full[q] = blocks.full[q] + (blocks.at_lo[b] == blocks.cells[bl]) - (was == blocks.cells[bl])
    for t in range(n):                     # every mean from the offsets before this scan
        i = idx[t]
        for a in range(2):
            if val[t] > 0:
                old = np.int16(offs[i, a])
                obs[t, a] = np.int16(old + np.int16(np.rint(np.int16(obs[t, a] - old) * rate)))
    for t in range(n):
        i = idx[t]
        for a in range(2):
            offs[i, a] = np.int8(min(max(obs[t, a], -127), 127))


@numba.njit(cache=True)
def count_blocks_kernel(store, lo, blocks):
    """Recount ``blocks`` (:class:`~slamnav.slam.fast.args.BlockArgs`) from ``store`` (N, ph,
    pw) int16: per block, the cells at ``lo`` and the cells above ``blocks.thr``; per group
    of 4 × 4 blocks, the blocks all at ``lo``."""
    sh, bw, thr = blocks.shift, blocks.bw, blocks.thr
    nb = blocks.cells.shape[0]
    blocks.at_lo[:] = 0
    blocks.above[:] = 0
    for m in range(store.shape[0]):
        for i in range(store.shape[1]):
            rb = m * nb + (i >> sh) * bw
            for j in range(store.shape[2]):
                v = store[m, i, j]
                b = rb + (j >> sh)
                if v == lo:
                    blocks.at_lo[b] += 1
                if v > thr:
                    blocks.above[b] += 1
    ng = blocks.group_blocks.shape[0]
    blocks.full[:] = 0
    for m in range(store.shape[0]):
        for b in range(nb):
            if blocks.at_lo[m * nb + b] == blocks.cells[b]:
                bv = b // bw
                blocks.full[m * ng + (bv >> 2) * blocks.gw + ((b - bv * bw) >> 2)] += 1
