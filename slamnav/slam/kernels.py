"""Compiled (numba) inner loops of the scan matcher and the map update.

Two kinds of kernel live here:

* exact replacements — the field lookup (:func:`distance_sq_kernel`) and the map update
  (:func:`free_update_kernel`, :func:`hits_gather_kernel`, :func:`hits_scatter_kernel`) do,
  element by element and in the same float32 / integer arithmetic, what the numpy
  expressions they replaced did, so maps and distances are bit-for-bit the same;
* compiled algorithms — the scan score, the hill climber, the improved proposal, the 3 × 3
  precisions and the likelihood field's pooling and distance transform. They follow the
  reference code in :mod:`slamnav.slam.scanmatch` and :mod:`slamnav.slam.motion` (the climber
  bit for bit; the others to rounding, and the beam term through a table: see below), which
  the tests compare them with.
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
def free_update_kernel(flat, cf, sf, u0, v0, ray_beam, d, base, pw, umax, vmax, free, lo, idx, vals):
    """Free-space samples of all maps: cf/sf (N, beams) float32 cos/sin, u0/v0 (N,) float32,
    d (S,) float32 sample distances in cells, base (N,) map offsets; idx (N·S,) integer (int32
    when the store is small enough: half the memory traffic) and vals (N·S,) int16 scratch. Every sampled cell gets max(old + free, lo) once, from its value
    before this update: all cells are read (and the new values computed) in a first pass and
    written in a second, so a cell sampled twice writes the same value twice."""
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
            i = np.intp(vv) * pw + np.intp(uu) + bm
            idx[m * S + k] = i
            v = np.int32(flat[i]) + free
            vals[m * S + k] = lo if v < lo else v
    for t in range(idx.shape[0]):
        flat[idx[t]] = vals[t]



# -- the scan score and the hill climber, end to end ------------------------------------------
# These compute log p(z | m, x) (+ the motion prior's log-density) per candidate pose and run
# the whole greedy climb of every particle in compiled code. The per-beam term
# log(exp(−d²/2σ²) + ε) is read from a table over d² ∈ [0, cap²] with linear interpolation
# (:func:`slamnav.slam.scanmatch.beam_term_table`): scalar exp and log cost ~6 ns a beam here,
# the table ~1 ns, and its error (≤ 1e-7 at the default 4096 intervals) is below float32's.


@numba.njit(cache=True)
def _wrap(a):
    """(a + π) mod 2π − π, as :func:`slamnav.slam.motion.wrap` (Python's modulo sign rule)."""
    two_pi = 2.0 * np.pi
    r = (a + np.pi) % two_pi
    return r - np.pi


@numba.njit(cache=True)
def _beam_term(d2, table, tscale):
    """log(exp(−d²/2σ²) + ε) by linear interpolation in ``table`` (d² = k / tscale at entry k)."""
    t = np.float64(d2) * tscale
    k = np.intp(t)
    if k >= table.shape[0] - 1:
        return table[table.shape[0] - 1]
    return table[k] + (t - k) * (table[k + 1] - table[k])


@numba.njit(cache=True)
def _pose_score(x, y, th, a, bx, by, off, flat_labels, hx, hy, x0, y0, inv, wmax, hmax, rpm, W, cap2,
                table, tscale, gain, hit2, has_prior, mean, prec, norm):
    """Score of one pose (float64 x, y, θ) of particle ``a``: g·Σ_b log(exp(−d_b²/2σ²) + ε)
    (+ log N(pose; mean_a, prec_a⁻¹) when ``has_prior``), and the beams within hit_distance."""
    return _pose_score_above(x, y, th, a, bx, by, off, flat_labels, hx, hy, x0, y0, inv, wmax, hmax, rpm,
                             W, cap2, table, tscale, gain, hit2, has_prior, mean, prec, norm, -np.inf)


@numba.njit(cache=True)
def _pose_score_above(x, y, th, a, bx, by, off, flat_labels, hx, hy, x0, y0, inv, wmax, hmax, rpm, W,
                      cap2, table, tscale, gain, hit2, has_prior, mean, prec, norm, thr):
    """The score of :func:`_pose_score`, abandoned (−∞ returned) as soon as it cannot exceed
    ``thr``: no beam term exceeds table[0] = log(1 + ε) (the term falls with d²), so once
    g·(Σ so far + beams left · table[0]) + prior < thr − 1e-9 the pose cannot win. A pose that
    is not abandoned gets its full score, summed in the same order; thr = −∞ abandons none."""
    p0 = np.float32(x)
    p1 = np.float32(y)
    t = np.float32(th)
    ck = np.cos(t)
    sk = np.sin(t)
    pr = _prior_logpdf(x, y, th, a, mean, prec, norm) if has_prior else 0.0
    bound = thr - 1e-9 - pr
    tmax = table[0]
    nb = bx.shape[0]
    acc = 0.0
    hits = 0
    for b in range(nb):
        xb = (p0 + ck * bx[b]) - sk * by[b]
        yb = (p1 + sk * bx[b]) + ck * by[b]
        d2 = _lookup_sq(xb, yb, a, off, flat_labels, hx, hy, x0, y0, inv, wmax, hmax, rpm, W, cap2)
        if d2 < hit2:
            hits += 1
        acc += _beam_term(d2, table, tscale)
        if gain * (acc + (nb - 1 - b) * tmax) < bound:
            return -np.inf, hits
    s = gain * acc
    if has_prior:
        s += pr
    return s, hits


@numba.njit(cache=True)
def _prior_logpdf(x, y, th, a, mean, prec, norm):
    """log N((x, y, θ); mean_a, prec_a⁻¹) with the heading difference wrapped."""
    d0 = x - mean[a, 0]
    d1 = y - mean[a, 1]
    dt = _wrap(th - mean[a, 2])
    maha = (d0 * (prec[a, 0, 0] * d0 + prec[a, 0, 1] * d1 + prec[a, 0, 2] * dt)
            + d1 * (prec[a, 1, 0] * d0 + prec[a, 1, 1] * d1 + prec[a, 1, 2] * dt)
            + dt * (prec[a, 2, 0] * d0 + prec[a, 2, 1] * d1 + prec[a, 2, 2] * dt))
    return norm[a] - 0.5 * maha


@numba.njit(cache=True)
def scan_score_kernel(poses, rows, offs, bx, by, flat_labels, hx, hy, x0, y0, inv, wmax, hmax, rpm, W,
                      cap2, table, tscale, gain, hit2, has_prior, mean, prec, norm, out, hits):
    """Scores (n, C) and hit counts (n, C) of candidate poses (n, C, 3) of particles ``rows``."""
    for i in range(poses.shape[0]):
        a = rows[i]
        for k in range(poses.shape[1]):
            s, h = _pose_score(poses[i, k, 0], poses[i, k, 1], poses[i, k, 2], a, bx, by, offs[i],
                               flat_labels, hx, hy, x0, y0, inv, wmax, hmax, rpm, W, cap2,
                               table, tscale, gain, hit2, has_prior, mean, prec, norm)
            out[i, k] = s
            hits[i, k] = h


@numba.njit(cache=True)
def climb_kernel(poses, rows, offs, bx, by, flat_labels, hx, hy, x0, y0, inv, wmax, hmax, rpm, W, cap2,
                 table, tscale, gain, hit2, has_prior, mean, prec, norm, step_xy, step_theta, iterations,
                 max_rounds, best, hits):
    """Greedy hill climbing of every pose (n, 3), in place (GMapping's ``optimize``; the rule of
    :func:`slamnav.slam.scanmatch.hill_climb`): each round tries ±δ in x, y, θ (in that order,
    the first of equal scores winning), moves if the best raises the score, else halves δ; a
    particle stops after ``iterations`` halvings or ``max_rounds`` rounds. Headings wrapped at
    the end. Writes the peak scores into ``best`` and the hit counts at the peak into ``hits``.
    A move's score is abandoned once it cannot win (:func:`_pose_score_above`), which changes
    no result (tests compare with hill_climb bit for bit) and, on the env2 replay of
    bench/bench_slam.py, took a full RBPF update from 3.2 to 2.8 ms."""
    for i in range(poses.shape[0]):
        a = rows[i]
        x, y, th = poses[i, 0], poses[i, 1], poses[i, 2]
        b, h = _pose_score(x, y, th, a, bx, by, offs[i], flat_labels, hx, hy, x0, y0, inv, wmax, hmax,
                           rpm, W, cap2, table, tscale, gain, hit2, has_prior, mean, prec, norm)
        sxy, sth = step_xy, step_theta
        halvings = 0
        rounds = 0
        first = 0                    # the move tried first: the last one taken
        while halvings < iterations and rounds < max_rounds:
            rounds += 1
            top = -np.inf
            top_m = 6
            top_h = 0
            tx, ty, tt = x, y, th
            for j in range(6):
                # the last move taken is tried first (it often wins again, and a high score
                # early lets the others be abandoned sooner); the winner is still the first
                # move in the fixed order ±x, ±y, ±θ among equal scores, as in hill_climb
                m = first if j == 0 else (j - 1 if j <= first else j)
                cx, cy, ct = x, y, th
                if m == 0:
                    cx = x + sxy
                elif m == 1:
                    cx = x - sxy
                elif m == 2:
                    cy = y + sxy
                elif m == 3:
                    cy = y - sxy
                elif m == 4:
                    ct = th + sth
                else:
                    ct = th - sth
                # a move must beat the current pose and the best move so far
                s, hh = _pose_score_above(cx, cy, ct, a, bx, by, offs[i], flat_labels, hx, hy, x0, y0,
                                          inv, wmax, hmax, rpm, W, cap2, table, tscale, gain, hit2,
                                          has_prior, mean, prec, norm, max(b, top))
                if s > top or (s == top and s > -np.inf and m < top_m):
                    top, top_m, top_h, tx, ty, tt = s, m, hh, cx, cy, ct
            if top > b:
                x, y, th, b, h = tx, ty, tt, top, top_h
                first = top_m
            else:
                sxy *= 0.5
                sth *= 0.5
                halvings += 1
        poses[i, 0] = x
        poses[i, 1] = y
        poses[i, 2] = _wrap(th)
        best[i] = b
        hits[i] = h


# -- the likelihood field: pooled hit points and the nearest occupied cell ---------------------


@numba.njit(cache=True)
def pool_hits_kernel(store, offsets, i0, i1, j0, j1, thr, factor, H, HS, W, x0c, y0c, res, cell, scale,
                     lab, hx, hy):
    """Occupied field cells of every map's window, rows i0:i1 and columns j0:j1 of ``store``
    (N, rows, cols) int16 (C-contiguous; cells above ``thr``), ``factor`` × ``factor`` fine
    cells to a field cell, each with the mean of its occupied fine cells' hit points (fine
    cell centre + ``offsets`` (N, rows, cols, 2) · ``scale``).

    Writes label L ≥ 1 into ``lab`` ((N·HS, W) int32, zero-filled; map k's field rows are
    k·HS … k·HS + H − 1) at the occupied field cells, in raster order, and the hit point of
    label L into hx[L], hy[L] (world units: x0c / y0c are the window's corner, ``res`` the fine
    cell, map k's y shifted by k·HS·cell). Returns the number of labels + 1."""
    n_maps = store.shape[0]
    cnt = np.zeros(H * W, dtype=np.int64)
    sx = np.zeros(H * W)
    sy = np.zeros(H * W)
    L = 0
    for k in range(n_maps):
        for r in range(i1 - i0):
            fr = r // factor
            row = store[k, i0 + r]
            orow = offsets[k, i0 + r]
            for c in range(j1 - j0):
                if row[j0 + c] > thr:
                    idx = fr * W + c // factor
                    cnt[idx] += 1
                    sx[idx] += (c + 0.5) + orow[j0 + c, 0] * scale
                    sy[idx] += (r + 0.5) + orow[j0 + c, 1] * scale
        shift = k * (HS * cell)
        for fr in range(H):
            for fc in range(W):
                idx = fr * W + fc
                if cnt[idx] > 0:
                    L += 1
                    hx[L] = x0c + (sx[idx] / cnt[idx]) * res
                    hy[L] = (y0c + (sy[idx] / cnt[idx]) * res) + shift
                    lab[k * HS + fr, fc] = L
                    cnt[idx] = 0
                    sx[idx] = 0.0
                    sy[idx] = 0.0
    return L + 1


@numba.njit(cache=True)
def nearest_label_kernel(lab, n_maps, H, HS, reach):
    """Exact Euclidean nearest-occupied-cell labels (Felzenszwalb & Huttenlocher's two-pass
    distance transform, between cell centres), map by map, in place: ``lab`` (n_maps·HS, W)
    int32 holds a label > 0 at occupied cells and 0 elsewhere in map k's rows k·HS … k·HS + H − 1;
    afterwards every one of those cells within ``reach`` cells of an occupied cell of the same
    map holds the label of the nearest one (cells farther keep 0). Rows between the maps'
    blocks are left alone."""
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


# -- the hits of the map update ------------------------------------------------------------


@numba.njit(cache=True)
def hits_gather_kernel(flat, c, s, hb, hr, u0, v0, base, pw, ph, scale, idx, val, obs):
    """The hit cells of every map, before the free-space update (a hit wins over a pass).

    c, s (N, beams) float64 cos/sin of the world beam headings; hb (H,) the beams with a
    return, hr (H,) their ranges in cells; u0, v0 (N,) the sensor's padded cell coordinates;
    base (N,) the maps' offsets in ``flat``. For every map and hit (map-major), an endpoint
    inside the padded grid writes its flat index, the cell's current value and where in the
    cell it fell (x, y in 1/``scale`` cells, rounded half to even) into idx, val, obs (an
    endpoint within one cell outside the arena lands in the border cell). Returns the count."""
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
            i = base[m] + cv * pw + cu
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
    """Write the hits gathered by :func:`hits_gather_kernel` after the free-space update:
    value min(before + occ, hi), and the cell's running mean hit point (a cell with no evidence
    of occupancy before takes the new point). A cell hit twice takes the last hit's values,
    both computed from the cell as it was before this scan."""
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


# -- the improved proposal (eq. B.3–B.6), per matched particle ---------------------------------


@numba.njit(cache=True)
def proposal_kernel(peaks, rows, offsets, offs, bx, by, flat_labels, hx, hy, x0, y0, inv, wmax, hmax, rpm,
                    W, cap2, table, tscale, gain, hit2, has_prior, mean, prec, norm, z, new, log_inc):
    """For every matched particle a = rows[i]: score the K poses x_j = peaks[a] + offsets[j]
    (log-likelihood ℓ_j; log p_j = ℓ_j + the motion prior's log-density when ``has_prior``), fit
    μ, Σ of eq. B.4–B.5 (headings as offsets from x_0 = the peak, wrapped), draw
    new[a] = μ + chol(Σ + 1e-12·I)·z[i] (eq. B.3, heading wrapped) and write the weight
    increment of eq. B.6 with k = 1/K, log mean_j exp ℓ_j, into log_inc[a] — the maths of
    :func:`slamnav.slam.scanmatch.gaussian_proposal` and :func:`slamnav.slam.scanmatch.sample_gaussian`."""
    K = offsets.shape[0]
    ll = np.empty(K)
    lp = np.empty(K)
    o = np.empty((K, 3))
    for i in range(rows.shape[0]):
        a = rows[i]
        px, py, pt = peaks[a, 0], peaks[a, 1], peaks[a, 2]
        top_l = -np.inf
        top_p = -np.inf
        for j in range(K):
            x = px + offsets[j, 0]
            y = py + offsets[j, 1]
            t = pt + offsets[j, 2]
            l, _ = _pose_score(x, y, t, a, bx, by, offs[i], flat_labels, hx, hy, x0, y0, inv, wmax, hmax,
                               rpm, W, cap2, table, tscale, gain, hit2, False, mean, prec, norm)
            ll[j] = l
            lp[j] = l + _prior_logpdf(x, y, t, a, mean, prec, norm) if has_prior else l
            if ll[j] > top_l:
                top_l = ll[j]
            if lp[j] > top_p:
                top_p = lp[j]
            o[j, 0] = x - px
            o[j, 1] = y - py
            o[j, 2] = _wrap(t - pt)
        # eq. B.4-B.5 with normalised weights
        eta = 0.0
        for j in range(K):
            lp[j] = np.exp(lp[j] - top_p)
            eta += lp[j]
        m0 = m1 = m2 = 0.0
        for j in range(K):
            lp[j] /= eta
            m0 += lp[j] * o[j, 0]
            m1 += lp[j] * o[j, 1]
            m2 += lp[j] * o[j, 2]
        c00 = c01 = c02 = c11 = c12 = c22 = 0.0
        for j in range(K):
            d0, d1, d2 = o[j, 0] - m0, o[j, 1] - m1, o[j, 2] - m2
            w = lp[j]
            c00 += w * d0 * d0
            c01 += w * d0 * d1
            c02 += w * d0 * d2
            c11 += w * d1 * d1
            c12 += w * d1 * d2
            c22 += w * d2 * d2
        c00 += 1e-12
        c11 += 1e-12
        c22 += 1e-12
        # Cholesky of the 3 x 3 covariance
        l00 = np.sqrt(c00)
        l10 = c01 / l00
        l20 = c02 / l00
        l11 = np.sqrt(c11 - l10 * l10)
        l21 = (c12 - l20 * l10) / l11
        l22 = np.sqrt(c22 - l20 * l20 - l21 * l21)
        mx, my, mt = px + m0, py + m1, _wrap(pt + m2)
        new[a, 0] = mx + l00 * z[i, 0]
        new[a, 1] = my + (l10 * z[i, 0] + l11 * z[i, 1])
        new[a, 2] = _wrap(mt + (l20 * z[i, 0] + l21 * z[i, 1] + l22 * z[i, 2]))
        acc = 0.0
        for j in range(K):
            acc += np.exp(ll[j] - top_l)
        log_inc[a] = top_l + np.log(acc / K)


@numba.njit(cache=True)
def gaussian_precision_kernel(cov, prec, norm):
    """Inverse and −½(log det + 3 log 2π) of every 3 × 3 covariance (n, 3, 3), by the adjugate.
    Returns False if one is not positive definite (a leading minor ≤ 0)."""
    for n in range(cov.shape[0]):
        a = cov[n]
        m00 = a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1]
        m01 = a[1, 0] * a[2, 2] - a[1, 2] * a[2, 0]
        m02 = a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]
        det = a[0, 0] * m00 - a[0, 1] * m01 + a[0, 2] * m02
        if not (a[0, 0] > 0 and a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0] > 0 and det > 0):
            return False
        inv = 1.0 / det
        prec[n, 0, 0] = m00 * inv
        prec[n, 0, 1] = -(a[0, 1] * a[2, 2] - a[0, 2] * a[2, 1]) * inv
        prec[n, 0, 2] = (a[0, 1] * a[1, 2] - a[0, 2] * a[1, 1]) * inv
        prec[n, 1, 0] = -m01 * inv
        prec[n, 1, 1] = (a[0, 0] * a[2, 2] - a[0, 2] * a[2, 0]) * inv
        prec[n, 1, 2] = -(a[0, 0] * a[1, 2] - a[0, 2] * a[1, 0]) * inv
        prec[n, 2, 0] = m02 * inv
        prec[n, 2, 1] = -(a[0, 0] * a[2, 1] - a[0, 1] * a[2, 0]) * inv
        prec[n, 2, 2] = (a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]) * inv
        norm[n] = -0.5 * (np.log(det) + 3.0 * np.log(2.0 * np.pi))
    return True
