"""Compiled scan score, hill climber and improved proposal.

These compute log p(z | m, x) (+ the motion prior's log-density) per candidate pose and run
the whole greedy climb and the proposal of every particle in compiled code. The per-beam
term log(exp(−d²/2σ²) + ε) is read from a table over d² ∈ [0, cap²] with linear
interpolation (:func:`slamnav.slam.scanmatch.beam_term_table`): scalar exp and log cost ~6 ns
a beam here, the table ~1 ns, and its error (≤ 1.2e-7 at the default 4096 intervals) is below
float32's. References: :func:`slamnav.slam.reference.scan_log_likelihood`,
:func:`~slamnav.slam.reference.hill_climb`, :func:`~slamnav.slam.reference.improved_proposal`.
"""

from __future__ import annotations

import numba
import numpy as np

from slamnav.slam.fast.field import lookup_sq


@numba.njit(cache=True)
def wrap(a):
    """(a + π) mod 2π − π, as :func:`slamnav.slam.reference.wrap` (Python's modulo sign rule)."""
    two_pi = 2.0 * np.pi
    r = (a + np.pi) % two_pi
    return r - np.pi


@numba.njit(cache=True)
def beam_term(d2, beam):
    """log(exp(−d²/2σ²) + ε) by linear interpolation in ``beam.table`` (d² = k / tscale at
    entry k) — :func:`reference.beam_term` to 1.2e-7."""
    table = beam.table
    t = np.float64(d2) * beam.tscale
    k = np.intp(t)
    if k >= table.shape[0] - 1:
        return table[table.shape[0] - 1]
    return table[k] + (t - k) * (table[k + 1] - table[k])


@numba.njit(cache=True)
def prior_logpdf(x, y, th, a, prior):
    """log N((x, y, θ); mean_a, prec_a⁻¹) with the heading difference wrapped —
    :func:`reference.gaussian_log_density` for one pose."""
    mean, prec = prior.mean, prior.prec
    d0 = x - mean[a, 0]
    d1 = y - mean[a, 1]
    dt = wrap(th - mean[a, 2])
    maha = (d0 * (prec[a, 0, 0] * d0 + prec[a, 0, 1] * d1 + prec[a, 0, 2] * dt)
            + d1 * (prec[a, 1, 0] * d0 + prec[a, 1, 1] * d1 + prec[a, 1, 2] * dt)
            + dt * (prec[a, 2, 0] * d0 + prec[a, 2, 1] * d1 + prec[a, 2, 2] * dt))
    return prior.norm[a] - 0.5 * maha


@numba.njit(cache=True)
def pose_score_above(x, y, th, a, bx, by, f, beam, prior, use_prior, thr):
    """Score of one pose (float64 x, y, θ) of particle ``a``: g·Σ_b log(exp(−d_b²/2σ²) + ε)
    (+ the prior's log-density when ``use_prior``), and the beams within hit_distance —
    :func:`reference.scan_log_likelihood` of one pose, endpoints as :func:`reference.beam_endpoints`.

    Abandoned (−∞ returned) as soon as it cannot exceed ``thr``: no beam term exceeds
    table[0] = log(1 + ε) (the term falls with d²), so once g·(Σ so far + beams left ·
    table[0]) + prior < thr − 1e-9 the pose cannot win. A pose that is not abandoned gets its
    full score, summed in the same order; thr = −∞ abandons none."""
    p0 = np.float32(x)
    p1 = np.float32(y)
    ck = np.float32(np.cos(th))
    sk = np.float32(np.sin(th))
    pr = prior_logpdf(x, y, th, a, prior) if use_prior else 0.0
    bound = thr - 1e-9 - pr
    tmax = beam.table[0]
    gain = beam.gain
    nb = bx.shape[0]
    acc = 0.0
    hits = 0
    for b in range(nb):
        xb = (p0 + ck * bx[b]) - sk * by[b]
        yb = (p1 + sk * bx[b]) + ck * by[b]
        d2 = lookup_sq(xb, yb, a, f)
        if d2 < beam.hit2:
            hits += 1
        acc += beam_term(d2, beam)
        if gain * (acc + (nb - 1 - b) * tmax) < bound:
            return -np.inf, hits
    s = gain * acc
    if use_prior:
        s += pr
    return s, hits


@numba.njit(cache=True)
def scan_score_kernel(poses, rows, bx, by, f, beam, prior, out, hits):
    """Scores (n, C) and hit counts (n, C) of candidate poses (n, C, 3) of particles ``rows``
    — :func:`reference.scan_log_likelihood` (+ :func:`reference.gaussian_log_density`)."""
    for i in range(poses.shape[0]):
        a = rows[i]
        for k in range(poses.shape[1]):
            s, h = pose_score_above(poses[i, k, 0], poses[i, k, 1], poses[i, k, 2], a, bx, by, f, beam,
                                    prior, prior.has_prior, -np.inf)
            out[i, k] = s
            hits[i, k] = h


@numba.njit(cache=True)
def climb_kernel(poses, rows, bx, by, f, beam, prior, step_xy, step_theta, iterations, max_rounds, best, hits):
    """Greedy hill climbing of every pose (n, 3), in place — :func:`reference.hill_climb`'s
    rule, bit for bit given the same objective: each round tries ±δ in x, y, θ (in that
    order, the first of equal scores winning), moves if the best raises the score, else halves
    δ; a particle stops after ``iterations`` halvings or ``max_rounds`` rounds. Headings
    wrapped at the end. Writes the peak scores into ``best`` and the hit counts at the peak
    into ``hits``. A move's score is abandoned once it cannot win (:func:`pose_score_above`),
    which changes no result and, on the env2 replay of bench/bench_slam.py, took a full RBPF
    update from 3.2 to 2.8 ms."""
    use = prior.has_prior
    for i in range(poses.shape[0]):
        a = rows[i]
        x, y, th = poses[i, 0], poses[i, 1], poses[i, 2]
        b, h = pose_score_above(x, y, th, a, bx, by, f, beam, prior, use, -np.inf)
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
                s, hh = pose_score_above(cx, cy, ct, a, bx, by, f, beam, prior, use, max(b, top))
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
        poses[i, 2] = wrap(th)
        best[i] = b
        hits[i] = h


@numba.njit(cache=True)
def proposal_kernel(peaks, rows, offsets, bx, by, f, beam, prior, z, new, log_inc):
    """For every matched particle a = rows[i]: score the K poses x_j = peaks[a] + offsets[j]
    (log-likelihood ℓ_j; log p_j = ℓ_j + the motion prior's log-density when it has one), fit
    μ, Σ of eq. B.4–B.5 (headings as offsets from x_0 = the peak, wrapped), draw
    new[a] = μ + chol(Σ + 1e-12·I)·z[i] (eq. B.3, heading wrapped) and write the weight
    increment of eq. B.6 with k = 1/K, log mean_j exp ℓ_j, into log_inc[a] —
    :func:`reference.improved_proposal` (its :func:`~reference.gaussian_proposal`,
    :func:`~reference.sample_gaussian` and :func:`~reference.proposal_log_weight`)."""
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
            l, _ = pose_score_above(x, y, t, a, bx, by, f, beam, prior, False, -np.inf)
            ll[j] = l
            lp[j] = l + prior_logpdf(x, y, t, a, prior) if prior.has_prior else l
            if ll[j] > top_l:
                top_l = ll[j]
            if lp[j] > top_p:
                top_p = lp[j]
            o[j, 0] = x - px
            o[j, 1] = y - py
            o[j, 2] = wrap(t - pt)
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
        mx, my, mt = px + m0, py + m1, wrap(pt + m2)
        new[a, 0] = mx + l00 * z[i, 0]
        new[a, 1] = my + (l10 * z[i, 0] + l11 * z[i, 1])
        new[a, 2] = wrap(mt + (l20 * z[i, 0] + l21 * z[i, 1] + l22 * z[i, 2]))
        acc = 0.0
        for j in range(K):
            acc += np.exp(ll[j] - top_l)
        log_inc[a] = top_l + np.log(acc / K)


@numba.njit(cache=True)
def gaussian_precision_kernel(cov, prec, norm):
    """Inverse and −½(log det + 3 log 2π) of every 3 × 3 covariance (n, 3, 3), by the adjugate
    (the numpy.linalg.inv / slogdet of :func:`reference.gaussian_log_density`, to rounding).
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
