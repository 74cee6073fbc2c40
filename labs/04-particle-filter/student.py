# Your work for this lab: replace each `raise NotImplementedError(...)` below with your code.
# (Generated from labs/_solutions/04_particle_filter.py by `python -m slamnav.labs.stubs`.)
"""Lab 4 -- Particle filter and occupancy grid (thesis §4.1-§4.2, eq. 4.4, 4.9, 4.10;
Probabilistic Robotics Tables 5.6 and 9.1).

Poses are ``(x, y, theta)`` rows, theta in radians; particle sets are float64 arrays ``(N, 3)``.
Grids are float64 log-odds arrays ``(H, W)``, row = y, column = x; ``p = 1 / (1 + e^{-l})``.
Weights are kept as log-weights (float64 ``(N,)``); they need not be normalised.

Use numpy and ``math`` only, and ``provided`` (``wrap``, ``odometry_increment``, ...).
"""

from __future__ import annotations

import math

import numpy as np

from provided import odometry_increment, wrap

L_OCC = math.log(0.7 / 0.3)      # a hit: p = 0.7
L_FREE = math.log(0.4 / 0.6)     # a pass: p = 0.4


def sample_motion_odometry(poses, odom_prev, odom_cur, alphas, rng):
    """The prediction step (eq. 4.4): ``x_t ~ p(x_t | x_{t-1}, u_t)`` for every particle, with
    the odometry motion model (Table 5.6).

    1. ``rot1, trans, rot2 = odometry_increment(odom_prev, odom_cur)`` (provided).
    2. Noise standard deviations from ``alphas = (a1, a2, a3, a4)``, with the rotations capped
       at the net turn ``turn = |wrap(rot1 + rot2)|``: ``r1 = min(|rot1|, turn)``,
       ``r2 = min(|rot2|, turn)`` (so that a pivot plus a little slip does not draw the noise
       of two large opposite rotations), then::

           s_rot1  = sqrt(a1 r1^2 + a2 trans^2)
           s_trans = sqrt(a3 trans^2 + a4 (r1^2 + r2^2))
           s_rot2  = sqrt(a1 r2^2 + a2 trans^2)

    3. Draw contract: exactly one ``z = rng.standard_normal((N, 3))``; particle n uses row n,
       columns (rot1, trans, rot2): ``h1 = rot1 + s_rot1 z[n, 0]``, ``t = trans + s_trans z[n, 1]``,
       ``h2 = rot2 + s_rot2 z[n, 2]``.
    4. Compose: ``x' = x + t cos(theta + h1)``, ``y' = y + t sin(theta + h1)``,
       ``theta' = wrap(theta + h1 + h2)``.

    Returns a new ``(N, 3)`` float64 array; ``poses`` is not modified.
    """
    raise NotImplementedError("sample_motion_odometry is not implemented yet")


def update_log_odds(log_odds, hits, frees, l_occ=L_OCC, l_free=L_FREE, l_min=-2.0, l_max=3.5):
    """Integrate one scan into a grid (eq. 4.10, Table 9.1 with the prior p = 0.5, l_0 = 0).

    ``hits`` and ``frees`` are int arrays ``(k, 2)`` of (row, col) cells: the cells beams ended
    in, and the cells beams passed through. A cell may appear several times in either.
    Within one scan every observed cell changes **once**, from its value before the scan:

    * a cell in ``hits`` (however often, and even if also in ``frees``): ``l + l_occ``;
    * a cell in ``frees`` only: ``l + l_free``;

    and each changed value is then clamped to ``[l_min, l_max]`` (add first, then clamp).
    Returns a new array; ``log_odds`` is not modified.
    """
    raise NotImplementedError("update_log_odds is not implemented yet")


def classify(log_odds, occupied=0.65, free=0.5):
    """Cell classes, an int8 array of the grid's shape, from ``p = 1 / (1 + e^{-l})``:
    1 (occupied) where ``p > occupied`` (thesis §6.1: 0.65), 0 (free) where ``p < free``,
    -1 (unknown) otherwise -- including a never-observed cell, l = 0, p = 0.5."""
    raise NotImplementedError("classify is not implemented yet")


def effective_sample_size(log_w):
    """``n_eff = 1 / sum_n w_n^2`` (eq. 4.9) of the *normalised* weights
    ``w_n = exp(log_w[n]) / sum_m exp(log_w[m])``, computed without underflow (subtract
    ``max(log_w)`` before exponentiating: log-weights of -1000 are normal). N for equal
    weights, 1 when one particle has all the weight. Returns a float."""
    raise NotImplementedError("effective_sample_size is not implemented yet")


def systematic_resample(weights, rng):
    """Systematic resampling: N pointers spaced 1/N apart, one random offset.

    ``weights`` (N,) are normalised (they sum to 1 up to rounding). Draw contract: exactly one
    ``u = rng.random()``; pointer k is ``(u + k) / N`` for k = 0..N-1. Particle n is chosen once
    for every pointer ``p`` with ``c_{n-1} <= p < c_n``, where ``c_n`` are the cumulative weights
    (``c_{-1} = 0``) and the last one is taken as exactly 1 (rounding must not drop the last
    pointer). So a particle of weight 0 is never chosen, even when ``u == 0``. Returns the
    chosen indices, int64 ``(N,)``, in increasing order.
    """
    raise NotImplementedError("systematic_resample is not implemented yet")


def resample_if_needed(log_w, threshold, rng):
    """Selective resampling (§4.2.1.1): resample only when ``n_eff < threshold * N``.

    Returns ``(indices, n_eff)``: ``indices`` = :func:`systematic_resample` of the normalised
    weights (draws one ``rng.random()``) when resampling, else ``None`` (and no draw at all);
    ``n_eff`` = :func:`effective_sample_size` of ``log_w``.
    """
    raise NotImplementedError("resample_if_needed is not implemented yet")
