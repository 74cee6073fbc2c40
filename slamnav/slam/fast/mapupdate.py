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


#: The bits of the lower-left 4 × 4 quarter of an 8 × 8 block's mask (rows 0–3, columns 0–3).
_QUARTER = np.uint64(sum(1 << (8 * r + c) for r in range(4) for c in range(4)))


@numba.njit(cache=True, inline="always")
def _walk_step(k, e, c, s, ic, js, um, vm, d, umax, vmax, per_cell, blocks, cb, cg):
    """One step of a beam's walk (see :func:`free_update_kernel`) from sample k, the beam's
    direction (c, s) with ic = 1/c, js = 1/s (0 where c or s is 0), from the sensor at padded
    cell coordinates (um, vm). Returns the next sample to look at and, when sample k's cell
    must be lowered, its padded column, row, block and bit in the block (column −1 when not)."""
    ur = um + c * d[k]
    vr = vm + s * d[k]
    iu = np.intp(min(max(ur, 0.0), umax))
    iv = np.intp(min(max(vr, 0.0), vmax))
    q = (iv >> 5) * blocks.gw + (iu >> 5)
    b = (iv >> 3) * blocks.bw + (iu >> 3)
    if blocks.full[cg + q] == blocks.group_blocks[q]:
        sq, x0, y0 = 32, (iu >> 5) << 5, (iv >> 5) << 5
    else:
        mb = blocks.lo_mask[cb + b]
        wb = blocks.whole[b]
        if mb == wb:
            sq, x0, y0 = 8, (iu >> 3) << 3, (iv >> 3) << 3
        else:
            # the 4 × 4 quarter of the block holding the cell (bits 8r + c, r and c in one half)
            qm = _QUARTER << np.uint64(((iv & 4) << 3) | (iu & 4))
            if (mb & qm) == (wb & qm):
                sq, x0, y0 = 4, (iu >> 2) << 2, (iv >> 2) << 2
            else:
                bit = ((iv & 7) << 3) | (iu & 7)
                if mb & (np.uint64(1) << np.uint64(bit)):
                    return k + 1, -1, iv, b, bit               # the cell is at lo already
                return k + 1, iu, iv, b, bit
    k += 1
    if x0 <= ur < x0 + sq and y0 <= vr < y0 + sq:
        # every later sample of the beam inside this square is in it too
        jump = (_square_exit(ur, vr, x0, y0, sq, c, s, ic, js) - 1e-6) * per_cell
        if jump >= 1.0:
            k += np.intp(min(jump, e - k))
    return k, -1, 0, 0, 0


@numba.njit(cache=True, inline="always")
def _beam(g, m, starts, ends, group_beam, cf, sf):
    """Beam g's samples (k, e) for map m, its direction and the direction's inverses."""
    k, e = starts[g], ends[g]
    c, s = cf[m, group_beam[g]], sf[m, group_beam[g]]
    return k, e, c, s, (1.0 / c if c != 0.0 else 0.0), (1.0 / s if s != 0.0 else 0.0)


@numba.njit(cache=True)
def free_update_kernel(maps, cf, sf, u0, v0, group_beam, starts, ends, d, dstep, free, lo, idx, vals, bidx, bpos,
                       blocks):
    """Free-space samples of all maps (:class:`~slamnav.slam.fast.args.MapsArgs`) —
    :func:`reference.free_cells` + :func:`reference.log_odds_update` with l_free: cf/sf
    (N, beams) cos/sin, u0/v0 (N,) padded sensor cells; the samples, beam after beam, are
    d (S,) their distances in cells (``dstep`` apart along a beam), the g-th beam with samples
    being beam group_beam[g] and its samples starts[g]:ends[g]; idx (S,) integer, vals (S,) int16, bidx and bpos (S,) integer
    scratch, reused map after map (it stays in cache). A sample off the arena lands on the padding ring
    (never reported) instead of being dropped. Every sampled cell gets max(old + free, lo)
    once, from its value before this update: a map's cells are read (and the new values
    computed) in a first pass and written in a second, so a cell sampled twice writes the
    same value twice.

    A cell at ``lo`` already would not change (max(lo + free, lo) = lo), so a sample there is
    skipped without reading the map: ``blocks`` (:class:`~slamnav.slam.fast.args.BlockArgs`)
    marks every cell at ``lo`` in one bit of its 8 × 8 block's mask (and every cell above
    ``blocks.thr`` in another mask, for the likelihood field), which every write keeps up to
    date. A beam in a block all at ``lo`` (or in a 4 × 4 quarter of one, or in a group of
    4 × 4 such blocks) jumps to its first sample past it. Once the robot has been over a stretch of floor a few times
    most samples are skipped, and the update reads the map only where it changes. Each
    step of a walk waits on the one before (where the last jump landed), so two beams are
    walked side by side: their steps overlap in the processor (about 20 % faster, measured on
    maps saved from a training run)."""
    flat = maps.flat
    pw = maps.pw
    umax = maps.pw - 0.5
    vmax = maps.ph - 0.5
    masks, occ, whole, full = blocks.lo_mask, blocks.occ_mask, blocks.whole, blocks.full
    bw, thr, gw = blocks.bw, blocks.thr, blocks.gw
    nb = whole.shape[0]
    ng = blocks.group_blocks.shape[0]
    per_cell = 1.0 / dstep
    one = np.uint64(1)
    G = starts.shape[0]
    for m in range(cf.shape[0]):
        bm = maps.base[m]
        mk = bm // blocks.stride
        cb = mk * nb
        cg = mk * ng
        um, vm = u0[m], v0[m]
        w = 0
        for g in range(0, G, 2):                    # beams g and g + 1 side by side
            ka, ea, ca, sa, ica, jsa = _beam(g, m, starts, ends, group_beam, cf, sf)
            kb, eb, cb2, sb2, icb, jsb = _beam(min(g + 1, G - 1), m, starts, ends, group_beam, cf, sf)
            if g + 1 >= G:
                eb = kb
            while ka < ea or kb < eb:
                for lane in range(2):
                    if lane == 0:
                        if ka >= ea:
                            continue
                        ka, iu, iv, b, bit = _walk_step(ka, ea, ca, sa, ica, jsa, um, vm, d, umax, vmax, per_cell,
                                                        blocks, cb, cg)
                    else:
                        if kb >= eb:
                            continue
                        kb, iu, iv, b, bit = _walk_step(kb, eb, cb2, sb2, icb, jsb, um, vm, d, umax, vmax, per_cell,
                                                        blocks, cb, cg)
                    if iu >= 0:
                        i = iv * pw + iu + bm
                        idx[w] = i
                        bidx[w] = b
                        bpos[w] = bit
                        v = np.int32(flat[i]) + free
                        vals[w] = lo if v < lo else v
                        w += 1
        for k in range(w):
            i = idx[k]
            old = flat[i]
            new = vals[k]
            if old != new:
                flat[i] = new
                b = bidx[k]
                bit = one << np.uint64(bpos[k])
                if (new > thr) != (old > thr):
                    occ[cb + b] ^= bit
                if new == lo:
                    masks[cb + b] |= bit
                    if masks[cb + b] == whole[b]:
                        bv = b // bw
                        full[cg + (bv >> 2) * gw + ((b - bv * bw) >> 2)] += 1


@numba.njit(cache=True)
def scan_samples_kernel(ranges, max_range, step, resolution):
    """:func:`slamnav.slam.grid.prepare_scan`'s split of a scan (``ranges`` (B,), no NaN), in
    two passes: the beams with a return within ``max_range`` (hit_beams, hit_range), then the
    free-space samples of every beam, beam after beam, as ray_cells = (k + ½)·``step`` /
    ``resolution`` (their distances in cells; beam b of free length ℓ has
    max(⌈ℓ/step − ½⌉, 0) of them), and for each beam with samples which beam it is and where
    its samples start and end."""
    B = ranges.shape[0]
    n = np.empty(B, dtype=np.intp)
    hit = np.empty(B, dtype=np.bool_)
    total = 0
    n_hit = 0
    n_some = 0
    for b in range(B):
        r = ranges[b]
        hit[b] = np.isfinite(r) and r <= max_range and r >= 0
        free = r if hit[b] else max_range
        if r < 0:
            free = 0.0
        k = np.ceil(free / step - 0.5)
        n[b] = np.intp(k) if k > 0 else 0
        total += n[b]
        n_hit += hit[b]
        n_some += n[b] > 0
    hit_beams = np.empty(n_hit, dtype=np.intp)
    hit_range = np.empty(n_hit, dtype=np.float64)
    ray_cells = np.empty(total, dtype=np.float64)
    group_beam = np.empty(n_some, dtype=np.intp)
    starts = np.empty(n_some, dtype=np.intp)
    ends = np.empty(n_some, dtype=np.intp)
    h = 0
    g = 0
    o = 0
    for b in range(B):
        if hit[b]:
            hit_beams[h] = b
            hit_range[h] = ranges[b]
            h += 1
        if n[b] > 0:
            group_beam[g] = b
            starts[g] = o
            ends[g] = o + n[b]
            g += 1
        for k in range(n[b]):
            ray_cells[o] = ((k + 0.5) * step) / resolution
            o += 1
    return hit_beams, hit_range, ray_cells, group_beam, starts, ends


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
    and masks (``blocks``, with ``lo`` the map's l_min in units) follow every changed value."""
    bw, thr, stride, pw = blocks.bw, blocks.thr, blocks.stride, blocks.pw
    nb = blocks.whole.shape[0]
    ng = blocks.group_blocks.shape[0]
    one = np.uint64(1)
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
            bl = (row >> 3) * bw + (col >> 3)
            b = m * nb + bl
            bit = one << np.uint64(((row & 7) << 3) | (col & 7))
            if (new > thr) != (old > thr):
                blocks.occ_mask[b] ^= bit
            if old == lo:                  # (a hit never lowers a cell to lo)
                if blocks.lo_mask[b] == blocks.whole[bl]:
                    blocks.full[m * ng + (row >> 5) * blocks.gw + (col >> 5)] -= 1
                blocks.lo_mask[b] &= ~bit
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
    """Remake ``blocks`` (:class:`~slamnav.slam.fast.args.BlockArgs`) from ``store`` (N, ph,
    pw) int16: per 8 × 8 block, the masks of its cells at ``lo`` and above ``blocks.thr``;
    per group of 4 × 4 blocks, the blocks all at ``lo``."""
    bw, thr = blocks.bw, blocks.thr
    nb = blocks.whole.shape[0]
    ng = blocks.group_blocks.shape[0]
    one = np.uint64(1)
    blocks.lo_mask[:] = 0
    blocks.occ_mask[:] = 0
    blocks.full[:] = 0
    for m in range(store.shape[0]):
        for i in range(store.shape[1]):
            rb = m * nb + (i >> 3) * bw
            for j in range(store.shape[2]):
                v = store[m, i, j]
                b = rb + (j >> 3)
                if v == lo:
                    blocks.lo_mask[b] |= one << np.uint64(((i & 7) << 3) | (j & 7))
                if v > thr:
                    blocks.occ_mask[b] |= one << np.uint64(((i & 7) << 3) | (j & 7))
        for b in range(nb):
            if blocks.lo_mask[m * nb + b] == blocks.whole[b]:
                bv = b // bw
                blocks.full[m * ng + (bv >> 2) * blocks.gw + ((b - bv * bw) >> 2)] += 1
