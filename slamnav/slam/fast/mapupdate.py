"""Compiled map update: the inverse sensor model of every particle's map in three passes
(reference: :func:`slamnav.slam.reference.integrate_scan`, in float64 log-odds; these
kernels keep int16 units of 0.001 and int8 offsets of 1/254 cell). The hits'
cells are read first (:func:`hits_gather_kernel`), the free samples lowered
(:func:`free_update_kernel`), then the hits written (:func:`hits_scatter_kernel`): a hit wins
over a pass, and every cell changes once per scan, from its value before the scan."""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def free_update_kernel(maps, cf, sf, u0, v0, ray_beam, d, free, lo, idx, vals):
    """Free-space samples of all maps (:class:`~slamnav.slam.fast.args.MapsArgs`) —
    :func:`reference.free_cells` + :func:`reference.log_odds_update` with l_free: cf/sf
    (N, beams) cos/sin, u0/v0 (N,) padded sensor cells, d (S,) sample distances in cells;
    idx (S,) integer and vals (S,) int16 scratch, reused map after map (it stays in cache).
    A sample off the arena lands on the padding ring (never reported) instead of being
    dropped. Every sampled cell gets max(old + free, lo) once, from its value before this
    update: a map's cells are read (and the new values computed) in a first pass and written
    in a second, so a cell sampled twice writes the same value twice."""
    flat = maps.flat
    pw = maps.pw
    umax = maps.pw - 0.5
    vmax = maps.ph - 0.5
    n = cf.shape[0]
    S = ray_beam.shape[0]
    for m in range(n):
        bm = maps.base[m]
        for k in range(S):
            bb = ray_beam[k]
            uu = min(max(u0[m] + cf[m, bb] * d[k], 0.0), umax)
            vv = min(max(v0[m] + sf[m, bb] * d[k], 0.0), vmax)
            i = np.intp(vv) * pw + np.intp(uu) + bm
            idx[k] = i
            v = np.int32(flat[i]) + free
            vals[k] = lo if v < lo else v
        for k in range(S):
            flat[idx[k]] = vals[k]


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
def hits_scatter_kernel(flat, offs, idx, val, obs, n, occ, hi, rate):
    """Write the hits gathered by :func:`hits_gather_kernel` after the free-space update —
    :func:`reference.log_odds_update` with l_occ and :func:`reference.mean_hit_point_update`:
    value min(before + occ, hi), and the cell's running mean hit point (a cell with no
    evidence of occupancy before takes the new point). A cell hit twice takes the last hit's
    values, both computed from the cell as it was before this scan."""
    for t in range(n):
        i = idx[t]
        v = np.int32(val[t]) + occ
        flat[i] = hi if v > hi else v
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
