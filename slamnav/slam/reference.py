"""Reference SLAM: every step of the Rao-Blackwellized particle filter in plain numpy/scipy.

This is the code to read (the book's chapters 6–7 and lab 4 use it). ``RBPF(...,
engine="reference")`` runs the filter on these functions; the default ``engine="fast"`` runs
compiled numba kernels (:mod:`slamnav.slam.fast`) that are tested against them
(``tests/test_slam_reference.py``). One function per step, in the order of one processed
update (thesis chapter 4 and Appendix B; :mod:`slamnav.slam.rbpf` for the whole loop), and
the sections below in the same order:

1. predict — :func:`sample_motion` (the odometry motion model; α1…α4);
2. match — :func:`likelihood_fields`, :func:`scan_log_likelihood`, :func:`hill_climb`, on a
   :class:`ScanObjective`;
3. propose — :func:`improved_proposal` (eq. B.3–B.5) with :func:`gaussian_proposal`;
4. weigh — :func:`proposal_log_weight` (eq. B.6), :func:`normalize_log_weights`;
5. resample — :func:`effective_sample_size` (eq. 4.9), :func:`selective_resample`;
6. integrate — :func:`integrate_scan`, the inverse sensor model in log-odds (eq. 4.10), into
   :class:`Maps`.

Everything is float64: a map is a float array of log-odds and a float array of mean hit
points, with no padding. The fast engine stores the same maps in fixed point (int16 log-odds
in units of 0.001, int8 hit offsets in 1/254 cell, a one-cell padding ring;
:mod:`slamnav.slam.grid`) and computes endpoints in float32; the tests hold the two engines
to the bounds that storage implies (``tests/test_slam_reference.py`` states them).

**Draw contracts.** A function that takes ``rng`` (a ``numpy.random.Generator``) says which
calls it makes, in which order; the fast engine makes exactly the same calls, so from the
same generator state both draw the same numbers.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy import ndimage

from slamnav.slam.grid import HIT_MEAN_RATE, LOGODDS_UNIT, SensorModel, sigmoid
from slamnav.slam.resampling import (effective_sample_size, normalize_log_weights,  # noqa: F401 (step 5)
                                     selective_resample, systematic_resample)

__all__ = [
    "wrap", "odometry_increment", "motion_noise_std", "apply_motion", "sample_motion",
    "linearised_motion", "gaussian_log_density",
    "Field", "pool_occupied_cells", "likelihood_field", "likelihood_fields", "distance_sq",
    "beam_endpoints", "beam_term", "scan_log_likelihood", "ScanObjective",
    "MOVES", "hill_climb", "proposal_offsets", "gaussian_proposal", "sample_gaussian",
    "improved_proposal", "proposal_log_weight",
    "normalize_log_weights", "effective_sample_size", "systematic_resample", "selective_resample",
    "Maps", "hit_cells", "free_cells", "log_odds_update", "mean_hit_point_update",
    "integrate_scan", "integrate_scans",
]


# -- 1. predict: the odometry motion model ------------------------------------------------------

def wrap(a):
    """An angle in [−π, π): (a + π) mod 2π − π (a number for a number, else an array)."""
    a = a if isinstance(a, float) else np.asarray(a)     # (np.float64 is a float: no 0-d array)
    return (a + np.pi) % (2 * np.pi) - np.pi


def odometry_increment(odom_prev, odom_cur):
    """The odometry motion u_t between two poses as (δrot1, δtrans, δrot2), three floats
    (Probabilistic Robotics Table 5.6):

        δrot1 = atan2(ȳ' − ȳ, x̄' − x̄) − θ̄,  δtrans = √((x̄' − x̄)² + (ȳ' − ȳ)²),  δrot2 = θ̄' − θ̄ − δrot1.

    A translation under 1e-9 m is a turn on the spot (δrot1 = 0); a first rotation beyond 90°
    is a backward move (δrot1 += π, δtrans = −δtrans). (numpy's arctan2 and hypot, not
    ``math``'s: on some processors they differ in the last bit, and every run in ``results/``
    used numpy's.)"""
    (x, y, th), (x2, y2, th2) = _pose(odom_prev), _pose(odom_cur)
    dx, dy = x2 - x, y2 - y
    trans = float(np.hypot(dx, dy))
    rot1 = float(wrap(np.arctan2(dy, dx) - th)) if trans > 1e-9 else 0.0
    if abs(rot1) > np.pi / 2:                    # backward
        rot1, trans = float(wrap(rot1 + np.pi)), -trans
    rot2 = float(wrap(th2 - th - rot1))
    return rot1, trans, rot2


def _pose(p) -> list[float]:
    """(x, y, θ) as three floats."""
    p = np.asarray(p, dtype=np.float64)
    if p.shape != (3,):
        raise ValueError(f"a pose is (x, y, θ), got shape {p.shape}")
    return p.tolist()


def motion_noise_std(alphas, rot1, trans, rot2):
    """(σrot1, σtrans, σrot2) of the odometry model with noise parameters α1…α4:

        σ²rot1 = α1·δrot1² + α2·δtrans²,  σ²trans = α3·δtrans² + α4·(δrot1² + δrot2²),
        σ²rot2 = α1·δrot2² + α2·δtrans²,

    with |δrot1|, |δrot2| capped at the net turn |δrot1 + δrot2| (a pivot plus a little slip
    must not draw the noise of two large opposite rotations; :mod:`slamnav.slam.motion`)."""
    a1, a2, a3, a4 = alphas
    turn = abs(wrap(float(rot1 + rot2)))
    r1, r2 = min(abs(rot1), turn), min(abs(rot2), turn)
    t2 = trans * trans
    return (math.sqrt(a1 * r1 ** 2 + a2 * t2), math.sqrt(a3 * t2 + a4 * (r1 ** 2 + r2 ** 2)),
            math.sqrt(a1 * r2 ** 2 + a2 * t2))


def apply_motion(poses, rot1, trans, rot2):
    """Compose a motion onto poses (..., 3): x' = x + δtrans·cos(θ + δrot1),
    y' = y + δtrans·sin(θ + δrot1), θ' = θ + δrot1 + δrot2 (wrapped)."""
    poses = np.asarray(poses, dtype=np.float64)
    h = poses[..., 2] + rot1
    return np.stack([poses[..., 0] + trans * np.cos(h), poses[..., 1] + trans * np.sin(h),
                     wrap(h + rot2)], axis=-1)


def sample_motion(poses, odom_prev, odom_cur, alphas, rng: np.random.Generator) -> np.ndarray:
    """x_t^(n) ~ p(x_t | x_{t−1}^(n), u_t) for every particle (N, 3): the prediction step
    (thesis eq. 4.4, Algorithm 6's first loop; Table 5.6 ``sample_motion_model_odometry``):
    each particle adds its own zero-mean Gaussian noise of :func:`motion_noise_std` to the
    odometry increment and composes it onto its pose.

    Draw contract: one ``rng.standard_normal((N, 3))``, columns δrot1, δtrans, δrot2."""
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    rot1, trans, rot2 = odometry_increment(odom_prev, odom_cur)
    s1, st, s2 = motion_noise_std(alphas, rot1, trans, rot2)
    z = rng.standard_normal((len(poses), 3))
    return apply_motion(poses, rot1 + s1 * z[:, 0], trans + st * z[:, 1], rot2 + s2 * z[:, 2])


def linearised_motion(poses, odom_prev, odom_cur, alphas, min_std=(1e-3, 1e-3)):
    """The motion model as a Gaussian N(x̄_t, Σ_t) per particle: mean (N, 3) the noise-free
    prediction, covariance (N, 3, 3) Σ_t = J·diag(σ²rot1, σ²trans, σ²rot2)·Jᵀ with
    J = ∂(x', y', θ')/∂(δrot1, δtrans, δrot2), plus ``min_std`` (metres, radians) in
    quadrature. The motion prior of the matcher and of the proposal (Grisetti et al. 2007)."""
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    rot1, trans, rot2 = odometry_increment(odom_prev, odom_cur)
    s1, st, s2 = motion_noise_std(alphas, rot1, trans, rot2)
    mean = apply_motion(poses, rot1, trans, rot2)
    h = poses[:, 2] + rot1
    c, s = np.cos(h), np.sin(h)
    J = np.zeros((len(poses), 3, 3))
    J[:, 0, 0], J[:, 0, 1] = -trans * s, c
    J[:, 1, 0], J[:, 1, 1] = trans * c, s
    J[:, 2, 0], J[:, 2, 2] = 1.0, 1.0
    cov = J @ np.diag([s1 ** 2, st ** 2, s2 ** 2]) @ J.transpose(0, 2, 1)
    cov += np.diag([min_std[0] ** 2, min_std[0] ** 2, min_std[1] ** 2])
    return mean, cov


def gaussian_log_density(x, mean, cov):
    """log N(x; μ_n, Σ_n) = −½(x − μ)ᵀΣ⁻¹(x − μ) − ½ log det(2πΣ) for poses x (n, K, 3)
    around mean (n, 3) with cov (n, 3, 3); the heading difference wrapped. Returns (n, K)."""
    d = np.asarray(x, dtype=np.float64) - np.asarray(mean)[:, None, :]
    d[..., 2] = wrap(d[..., 2])
    maha = np.einsum("nki,nij,nkj->nk", d, np.linalg.inv(cov), d)
    return -0.5 * maha - 0.5 * (np.linalg.slogdet(cov)[1] + 3 * math.log(2 * math.pi))[:, None]


# -- 2. match: likelihood field, scan log-likelihood, hill climbing ------------------------------

class Field(NamedTuple):
    """The likelihood fields of N maps over one window of field cells (H, W): for every field
    cell the mean hit point (hit_x, hit_y; inf: no occupied cell) of its nearest occupied
    field cell. Field cell (r, c) has its centre at (x0 + c·cell, y0 + r·cell)."""

    hit_x: np.ndarray
    hit_y: np.ndarray
    x0: float
    y0: float
    cell: float
    cap: float


def pool_occupied_cells(log_odds, hit_offset, window, threshold, factor, corner, fine):
    """Occupied field cells of one map window and their hit points. Map cells of the window
    (i0:i1, j0:j1) with log-odds above ``threshold`` are occupied; ``factor`` × ``factor`` of
    them make a field cell whose hit point is the mean of its occupied cells' hit points
    (cell centre + offset, in cells), ``corner`` the window's (x, y) corner and ``fine`` the
    map cell side. Returns occupied (H, W) bool and the hit points hx, hy (H, W)."""
    i0, i1, j0, j1 = window
    H, W = max(-(-(i1 - i0) // factor), 1), max(-(-(j1 - j0) // factor), 1)
    r, c = np.nonzero(log_odds[i0:i1, j0:j1] > threshold)             # raster order
    off = hit_offset[i0:i1, j0:j1][r, c]
    cell_of = (r // factor) * W + c // factor
    count = np.bincount(cell_of, minlength=H * W)
    sx = np.bincount(cell_of, (c + 0.5) + off[:, 0], minlength=H * W)
    sy = np.bincount(cell_of, (r + 0.5) + off[:, 1], minlength=H * W)
    with np.errstate(invalid="ignore", divide="ignore"):
        hx = corner[0] + (sx / count) * fine
        hy = corner[1] + (sy / count) * fine
    return (count > 0).reshape(H, W), hx.reshape(H, W), hy.reshape(H, W)


def likelihood_field(occupied, hx, hy):
    """For every field cell, the hit point of the nearest occupied field cell (Euclidean,
    between cell centres: ``scipy.ndimage.distance_transform_edt(..., return_indices=True)``);
    inf everywhere if none is occupied. Returns (hit_x, hit_y) (H, W)."""
    if not occupied.any():
        return np.full(occupied.shape, np.inf), np.full(occupied.shape, np.inf)
    _, (ni, nj) = ndimage.distance_transform_edt(~occupied, return_indices=True)
    return np.asarray(hx)[ni, nj], np.asarray(hy)[ni, nj]


def likelihood_fields(maps, threshold, window, factor, cap) -> Field:
    """:func:`likelihood_field` of every map of a :class:`Maps` over the map-cell window
    (i0, i1, j0, j1), field cells ``factor`` map cells wide; cells with log-odds above
    ``threshold`` are occupied; distances are capped at ``cap`` metres (the matcher's field)."""
    g = maps.geometry
    res = g.resolution
    cell = res * factor
    x0 = g.bounds[0] + window[2] * res + cell / 2
    y0 = g.bounds[1] + window[0] * res + cell / 2
    pairs = [likelihood_field(*pool_occupied_cells(maps.store[k], maps.hit_offset[k], window, threshold,
                                                   factor, (x0 - cell / 2, y0 - cell / 2), res))
             for k in range(maps.n_maps)]
    return Field(np.stack([p[0] for p in pairs]), np.stack([p[1] for p in pairs]), x0, y0, cell, cap)


def distance_sq(field: Field, x, y, rows):
    """Squared distance (≤ cap²) from world points (x, y) (n, ...) to the hit point of the
    nearest occupied cell of map ``rows[a]``'s field: the field cell holding the point (the
    edge cell for points off the window) gives the hit point, then d² = dx² + dy²."""
    H, W = field.hit_x.shape[1:]
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    col = (np.clip((x - field.x0) / field.cell, 0, W - 1) + 0.5).astype(np.intp)
    row = (np.clip((y - field.y0) / field.cell, 0, H - 1) + 0.5).astype(np.intp)
    rows = np.asarray(rows, dtype=np.intp).reshape((-1,) + (1,) * (x.ndim - 1))
    dx = x - field.hit_x[rows, row, col]
    dy = y - field.hit_y[rows, row, col]
    return np.minimum(dx * dx + dy * dy, field.cap * field.cap)


def beam_endpoints(poses, bx, by):
    """World endpoints (…, B) of the robot-frame endpoints (bx, by) (B,) seen from poses
    (…, 3): e = (x, y) + R(θ)·b."""
    poses = np.asarray(poses, dtype=np.float64)
    x, y, th = poses[..., 0:1], poses[..., 1:2], poses[..., 2:3]
    c, s = np.cos(th), np.sin(th)
    bx, by = np.asarray(bx, dtype=np.float64), np.asarray(by, dtype=np.float64)
    return x + c * bx - s * by, y + s * bx + c * by


def beam_term(d2, sigma, epsilon):
    """One beam's log-likelihood log(exp(−d²/2σ²) + ε) (likelihood field, Probabilistic
    Robotics §6.4; ε: the floor for a beam that hits unmapped space)."""
    return np.log(np.exp(-np.asarray(d2, dtype=np.float64) / (2.0 * sigma ** 2)) + epsilon)


def scan_log_likelihood(field: Field, poses, rows, bx, by, model):
    """log p(z | m, x) = g · Σ_b log(exp(−d_b²/2σ²) + ε) of candidate poses (n, C, 3) in the
    fields of maps ``rows`` (n,), with ``model`` a :class:`slamnav.slam.scanmatch.BeamModel`
    (σ, gain g, ε, hit_distance). Returns the log-likelihoods (n, C) and the number of beams
    ending within hit_distance of the map (n, C)."""
    ex, ey = beam_endpoints(poses, bx, by)
    d2 = distance_sq(field, ex, ey, np.asarray(rows).reshape(-1, 1, 1))
    hits = np.count_nonzero(d2 < model.hit_distance ** 2, axis=-1)
    return model.gain * np.sum(beam_term(d2, model.sigma, model.epsilon), axis=-1), hits


#: The six moves of the hill climber, in the order they are tried (ties: the first wins).
MOVES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.float64)


def hill_climb(score, poses, step_xy: float, step_theta: float, iterations: int, max_rounds: int = 60):
    """Greedy hill climbing with step halving (GMapping's ``ScanMatcher::optimize``), all
    particles at once: each round tries the six :data:`MOVES` (+x, −x, +y, −y, +θ, −θ by
    δxy, δθ); the best (the first of equal scores) replaces the pose if it scores higher,
    otherwise both steps halve; a particle stops after ``iterations`` halvings or
    ``max_rounds`` rounds. ``score(cand, rows)`` gives (n, C) scores of poses (n, C, 3) of
    particles ``rows``. Returns the peaks (N, 3, headings wrapped) and their scores (N,)."""
    poses = np.array(poses, dtype=np.float64).reshape(-1, 3)
    n = len(poses)
    best = score(poses[:, None, :], np.arange(n))[:, 0]
    step = np.tile([step_xy, step_xy, step_theta], (n, 1))
    halvings = np.zeros(n, dtype=np.int64)
    active = np.arange(n)
    for _ in range(max_rounds):
        if active.size == 0:
            break
        cand = poses[active, None, :] + MOVES[None] * step[active, None, :]
        sc = score(cand, active)
        k = np.argmax(sc, axis=1)
        top = sc[np.arange(active.size), k]
        up = top > best[active]
        poses[active[up]], best[active[up]] = cand[up, k[up]], top[up]
        step[active[~up]] *= 0.5
        halvings[active[~up]] += 1
        active = active[halvings[active] < iterations]
    poses[:, 2] = wrap(poses[:, 2])
    return poses, best


class ScanObjective:
    """What the match step climbs, for one scan: log p(z | m^(n), x) in the particles' fields
    (:func:`scan_log_likelihood`), plus — with ``prior`` = (mean (N, 3), cov (N, 3, 3)) — the
    motion model's log-density :func:`gaussian_log_density`. ``bx``, ``by`` (B,) are the
    scan's endpoints in the robot frame. The filter's match step is :meth:`climb`
    (:func:`hill_climb` on this objective), its proposal :meth:`propose`
    (:func:`improved_proposal`)."""

    def __init__(self, field: Field, bx, by, model, prior=None):
        self.field, self.model, self.prior = field, model, prior
        self.bx = np.asarray(bx, dtype=np.float64).reshape(-1)
        self.by = np.asarray(by, dtype=np.float64).reshape(-1)

    def loglik(self, poses, rows):
        """log p(z | m, x) of poses (n, C, 3) of particles ``rows``: (n, C)."""
        return scan_log_likelihood(self.field, poses, rows, self.bx, self.by, self.model)[0]

    def log_prior(self, poses, rows):
        """The motion model's log-density at poses (n, C, 3) of particles ``rows``: (n, C)."""
        mean, cov = self.prior
        return gaussian_log_density(poses, mean[rows], cov[rows])

    def __call__(self, poses, rows, count_hits: bool = False):
        """The objective (n, C) of poses (n, C, 3) of particles ``rows``; with ``count_hits``
        also the beams ending within hit_distance of the map."""
        rows = np.asarray(rows).reshape(-1)
        ll, hits = scan_log_likelihood(self.field, poses, rows, self.bx, self.by, self.model)
        score = ll if self.prior is None else ll + self.log_prior(poses, rows)
        return (score, hits) if count_hits else score

    def climb(self, poses, step_xy, step_theta, iterations, max_rounds: int = 60):
        """:func:`hill_climb` of every particle on this objective. Returns the peaks (N, 3),
        their scores (N,) and the beams within hit_distance at each peak (N,)."""
        peaks, best = hill_climb(self, poses, step_xy, step_theta, iterations, max_rounds)
        _, hits = self(peaks[:, None, :], np.arange(len(peaks)), count_hits=True)
        return peaks, best, hits[:, 0]

    def propose(self, peaks, rows, offsets, z):
        """:func:`improved_proposal` of particles ``rows`` around their peaks, the motion
        prior included when this objective has one."""
        return improved_proposal(self.loglik, None if self.prior is None else self.log_prior,
                                 np.asarray(peaks), np.asarray(rows), offsets, z)


# -- 3.–4. propose and weigh: the improved proposal (Appendix B) --------------------------------

def proposal_offsets(points: int, step_xy: float, step_theta: float) -> np.ndarray:
    """The K = points³ offsets (K, 3) of a centred grid of poses x_j around the match peak
    (GMapping's ±1 cm, ±0.005 rad), the zero offset first."""
    a = np.arange(points) - (points - 1) / 2
    g = np.stack(np.meshgrid(a * step_xy, a * step_xy, a * step_theta, indexing="ij"), axis=-1).reshape(-1, 3)
    return g[np.argsort(np.abs(g).sum(axis=1), kind="stable")]


def gaussian_proposal(samples, logp):
    """The Gaussian approximation of the optimal proposal (eq. B.3–B.5): with p_j the weights
    of the poses x_j (``samples`` (n, K, 3), ``logp`` (n, K) = log p_j),

        η = Σ_j p_j,   μ = (1/η) Σ_j x_j p_j,   Σ = (1/η) Σ_j p_j (x_j − μ)(x_j − μ)ᵀ.

    Headings are averaged as offsets from the first sample. Returns μ (n, 3), Σ (n, 3, 3) and
    log η (n,). (B.5 as printed has an extra x_j in the sum; Grisetti et al. 2007 have none.)"""
    samples, logp = np.asarray(samples, dtype=np.float64), np.asarray(logp, dtype=np.float64)
    ref = samples[:, :1, :]
    off = samples - ref
    off[..., 2] = wrap(off[..., 2])
    top = np.max(logp, axis=1, keepdims=True)
    w = np.exp(logp - top)
    eta = np.sum(w, axis=1, keepdims=True)
    w /= eta
    m = np.einsum("nk,nkd->nd", w, off)
    d = off - m[:, None, :]
    mean = ref[:, 0, :] + m
    mean[:, 2] = wrap(mean[:, 2])
    return mean, np.einsum("nk,nki,nkj->nij", w, d, d), (top + np.log(eta))[:, 0]


def sample_gaussian(mean, cov, z):
    """x = μ + L·z with L = chol(Σ + 1e-12·I) (eq. B.3), heading wrapped; ``z`` (n, 3) are
    standard normal draws (the caller's draw contract)."""
    L = np.linalg.cholesky(np.asarray(cov) + 1e-12 * np.eye(3))
    x = mean + np.einsum("nij,nj->ni", L, z)
    x[:, 2] = wrap(x[:, 2])
    return x


def proposal_log_weight(loglik):
    """The weight increment of eq. B.6 in log space: w_t = w_{t−1}·k·Σ_j p(z | m, x_j) with
    k = 1/K, i.e. log mean_j exp(ℓ_j) of the K likelihoods ℓ (n, K). Returns (n,)."""
    top = np.max(loglik, axis=1)
    return top + np.log(np.mean(np.exp(loglik - top[:, None]), axis=1))


def improved_proposal(loglik, log_prior, peaks, rows, offsets, z):
    """The improved proposal of particles ``rows`` from their match peaks (N, 3): score the
    K poses x_j = peak + offsets (:func:`proposal_offsets`) with ``loglik(x, rows)`` (and
    ``log_prior(x, rows)`` when not None: the motion model's density multiplies the
    likelihood), fit eq. B.4–B.5, draw the new poses with standard normals ``z`` (len(rows),
    3) (eq. B.3) and return them with the weight increments of eq. B.6.

    Draw contract (the caller's): ``z = rng.standard_normal((len(rows), 3))``, one row per
    matched particle in ``rows`` order, columns x, y, θ before the Cholesky factor."""
    samples = peaks[rows][:, None, :] + offsets[None]
    ll = loglik(samples, rows)
    lp = ll if log_prior is None else ll + log_prior(samples, rows)
    mean, cov, _ = gaussian_proposal(samples, lp)
    return sample_gaussian(mean, cov, z), proposal_log_weight(ll)


# -- 5. resample: n_eff and selective resampling (§4.2.1.1) --------------------------------------
# normalize_log_weights, effective_sample_size (eq. 4.9), systematic_resample and
# selective_resample are slamnav.slam.resampling's, imported at the top: one copy, which both
# engines run.


# -- 6. integrate: the inverse sensor model in log-odds (eq. 4.10) -------------------------------

class Maps:
    """``n_maps`` occupancy grids over one :class:`slamnav.slam.grid.GridGeometry`: ``store``
    (n_maps, ny, nx) the log-odds l_i (0: p = ½, never observed), ``hit_offset`` (n_maps, ny,
    nx, 2) each cell's mean hit point as (x, y) from the cell centre, in cells (within ±½).
    Row i is y, column j is x, row 0 at ymin. The same interface as
    :class:`slamnav.slam.grid.OccupancyMaps` (the fast engine's fixed-point maps)."""

    def __init__(self, geometry, n_maps: int = 1, sensor: SensorModel | None = None):
        self.geometry = geometry
        self.sensor = sensor if sensor is not None else SensorModel()
        self.n_maps = n_maps
        self.store = np.zeros((n_maps,) + geometry.shape)
        self.hit_offset = np.zeros((n_maps,) + geometry.shape + (2,))

    @property
    def nbytes(self) -> int:
        """Bytes held by the maps."""
        return self.store.nbytes + self.hit_offset.nbytes

    def log_odds(self, k: int = 0) -> np.ndarray:
        """Map ``k``'s log-odds (ny, nx) (a copy)."""
        return self.store[k].copy()

    def probabilities(self, k: int = 0) -> np.ndarray:
        """Map ``k``'s occupancy probabilities p = 1 / (1 + e^{−l}) (ny, nx)."""
        return sigmoid(self.store[k])

    def snapshot(self, k: int) -> np.ndarray:
        """Map ``k``'s probabilities now, for :meth:`count_changed`."""
        return self.probabilities(k)

    def count_changed(self, k: int, reference: np.ndarray, threshold: float) -> int:
        """Cells of map ``k`` whose probability differs from ``reference`` (probabilities)
        by more than ``threshold``."""
        return int(np.count_nonzero(np.abs(self.probabilities(k) - reference) > threshold))

    def units(self, k: int | None = None) -> np.ndarray:
        """The log-odds rounded to the fast maps' int16 units (the cell classes and the map
        certainty of :mod:`slamnav.slam.grid` read those)."""
        l = self.store if k is None else self.store[k]
        return np.rint(l / LOGODDS_UNIT).astype(np.int16)

    def integrate(self, poses, scan) -> None:
        """:func:`integrate_scans`: map k seen from ``poses[k]``."""
        integrate_scans(self, poses, scan)

    def resample(self, parents) -> int:
        """Map k becomes a copy of map ``parents[k]``, for parents arranged by
        :func:`slamnav.slam.grid.place_parents` (no map is overwritten before it is read).
        Returns the number of maps copied."""
        targets = np.flatnonzero(np.asarray(parents) != np.arange(self.n_maps))
        for k in targets:
            self.store[k] = self.store[parents[k]]
            self.hit_offset[k] = self.hit_offset[parents[k]]
        return int(targets.size)


def hit_cells(shape, u0, v0, cos_b, sin_b, hit_range_cells):
    """The cell of every beam endpoint and where in it the endpoint fell. The sensor is at
    continuous cell coordinates (u0, v0) (column, row); an endpoint at (u, v) lies in cell
    (⌊v⌋, ⌊u⌋). Endpoints more than one cell outside the grid are dropped; one within a cell
    outside is kept in the border cell (a wall on the arena's boundary plus range noise).
    Returns flat cell indices (H,) and the offsets (H, 2) from the cell centre, in cells,
    clipped to ±½."""
    ny, nx = shape
    u, v = u0 + cos_b * hit_range_cells, v0 + sin_b * hit_range_cells
    near = (u >= -1) & (u < nx + 1) & (v >= -1) & (v < ny + 1)
    u, v = u[near], v[near]
    j = np.clip(np.floor(u), 0, nx - 1).astype(np.int64)
    i = np.clip(np.floor(v), 0, ny - 1).astype(np.int64)
    offset = np.stack([np.clip(u - j - 0.5, -0.5, 0.5), np.clip(v - i - 0.5, -0.5, 0.5)], axis=1)
    return i * nx + j, offset


def free_cells(shape, u0, v0, cos_b, sin_b, sample_cells):
    """The cells of the free-space samples: sample k of its beam at distance d_k cells lies at
    (u0 + cos·d_k, v0 + sin·d_k); ``cos_b``/``sin_b`` are per sample. Samples outside the grid
    are dropped. Returns flat cell indices (a cell may repeat)."""
    ny, nx = shape
    u, v = u0 + cos_b * sample_cells, v0 + sin_b * sample_cells
    inside = (u >= 0) & (u < nx) & (v >= 0) & (v < ny)
    return np.floor(v[inside]).astype(np.int64) * nx + np.floor(u[inside]).astype(np.int64)


def log_odds_update(before, delta, lo, hi):
    """Eq. 4.10 for one cell: l ← clamp(l + δ, l_min, l_max) (Probabilistic Robotics Table
    9.1 with a prior of ½, l_0 = 0; δ = l_occ for a hit (p = 0.7: +0.85), l_free for a pass
    (p = 0.4: −0.4))."""
    return np.clip(before + delta, lo, hi)


def mean_hit_point_update(old, new, had_evidence, rate=HIT_MEAN_RATE):
    """A hit cell's mean hit point h (offsets from the cell centre): h ← e, the new endpoint,
    where the cell had no evidence of occupancy before (log-odds ≤ 0), else
    h ← h + rate·(e − h)."""
    return np.where(np.asarray(had_evidence)[:, None], old + rate * (new - old), new)


def integrate_scan(log_odds, hit_offset, pose, scan, sensor, bounds, resolution):
    """Add one scan seen from ``pose`` to one map (``log_odds`` (ny, nx), ``hit_offset``
    (ny, nx, 2)), in place: eq. 4.10, every observed cell's log-odds gets the inverse sensor
    model. ``scan`` is a :class:`slamnav.slam.grid.PreparedScan`, ``sensor`` a
    :class:`slamnav.slam.grid.SensorModel`. The cells a beam passes get l_free, the cell it
    ends in l_occ; a beam with no return clears free space up to the maximum range and adds
    no hit. Within a scan every observed cell changes once, and a hit wins over a pass; a
    cell hit twice keeps the last hit's (beam order) mean hit point."""
    u0, v0 = (pose[0] - bounds[0]) / resolution, (pose[1] - bounds[1]) / resolution
    c, s = np.cos(pose[2] + scan.angles), np.sin(pose[2] + scan.angles)
    flat_l, flat_h = log_odds.reshape(-1), hit_offset.reshape(-1, 2)
    hits, offset = hit_cells(log_odds.shape, u0, v0, c[scan.hit_beams], s[scan.hit_beams],
                             scan.hit_range / resolution)
    passes = free_cells(log_odds.shape, u0, v0, c[scan.ray_beam], s[scan.ray_beam], scan.ray_cells)
    passed = np.setdiff1d(passes, hits)                # unique cells passed and not hit
    hit, last = np.unique(hits[::-1], return_index=True)
    last = hits.size - 1 - last                        # each hit cell's last hit
    before = flat_l[hit].copy()
    flat_l[passed] = log_odds_update(flat_l[passed], sensor.l_free, sensor.l_min, sensor.l_max)
    flat_l[hit] = log_odds_update(before, sensor.l_occ, sensor.l_min, sensor.l_max)
    flat_h[hit] = mean_hit_point_update(flat_h[hit], offset[last], before > 0)


def integrate_scans(maps: Maps, poses, scan) -> None:
    """:func:`integrate_scan` into every map of ``maps``, map k seen from ``poses[k]``."""
    if not isinstance(maps, Maps):
        raise TypeError(f"integrate_scans integrates into reference.Maps (float log-odds), got "
                        f"{type(maps).__name__}: build the maps with reference.Maps(geometry, n, sensor)")
    g = maps.geometry
    for k, pose in enumerate(np.asarray(poses, dtype=np.float64).reshape(-1, 3)):
        integrate_scan(maps.store[k], maps.hit_offset[k], pose, scan, maps.sensor, g.bounds, g.resolution)
