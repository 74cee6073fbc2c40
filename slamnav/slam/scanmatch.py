"""Scan matching and the improved proposal (thesis §4.2.1, Appendix B, eq. B.1–B.6).

Observation model — likelihood field
------------------------------------
A scan z_t is scored against a particle's map m^(n) by where its beam endpoints fall
(Thrun et al., *Probabilistic Robotics* §6.4; GMapping's matcher scores the same thing):
with d_b the distance from endpoint b (seen from pose x) to the nearest occupied cell,

    log p(z_t | m, x) = g · Σ_b log( exp(−d_b² / 2σ²) + ε ).

σ is the endpoint spread the map tolerates, ε keeps a beam that hits unmapped space from
vetoing the pose (the "random measurement" floor), and the gain g ≤ 1 tempers the product
over beams, which are far from independent (neighbouring beams hit the same wall) — GMapping
does the same with its ``ogain``. Beams with no return carry no endpoint and are skipped.

d is measured to the occupied cell's **mean hit point**, as GMapping does: every map cell
keeps the running mean of where in it the beams ended (:mod:`slamnav.slam.grid`), so a wall
that crosses a cell off-centre is matched where it is, not at the cell centre — matching
against cell centres biases the peak by up to half a cell, and the map, built from the
biased poses, drifts. For each update, the matcher's occupied cells (p > 0.5 by default)
of every particle's map, in the window the scan can reach, go through an exact Euclidean
distance transform with labels (Felzenszwalb & Huttenlocher's two passes, compiled), which
gives every field cell its nearest occupied cell; a query then costs one label lookup and the
exact distance to that cell's hit point. The field can be coarser than
the map (``factor`` map cells per field cell, the field cell's hit point being the mean of
its occupied map cells'): at 1 cm the transform runs on 5 cm cells, 25× fewer, and the hit
points keep the accuracy of the fine map.

Matcher — greedy hill climbing (GMapping's ``ScanMatcher::optimize``)
---------------------------------------------------------------------
From the motion-model sample, try the six moves ±δxy along x, ±δxy along y, ±δθ; take the
best if it raises the score (the log-likelihood, plus the log of the motion model's density
when the filter uses it as a prior), otherwise halve δ; stop after ``iterations`` halvings.
:func:`hill_climb` is the rule written in numpy for any score function (all particles at
once); :meth:`ScanScorer.climb` runs the same rule on the scan objective in compiled code,
particle by particle, and is what the filter uses. There the per-beam term
log(exp(−d²/2σ²) + ε) comes from a table over d² (:func:`beam_term_table`, error ≤ 1.2e-7).
A match *fails* — and the filter falls back to the odometry sample,
as GMapping does — when fewer than a fraction of the beams end within ``hit_distance`` of
the map at the peak (e.g. the first scans, or a view of unmapped space).

Improved proposal (eq. B.3–B.5)
-------------------------------
Around the peak x̂, K poses x_j on a small grid are scored; with
p_j = p(z_t | m, x_j)·p(x_j | x_{t−1}, u_t) (the motion term is the constant k of eq. B.2 when
the filter's motion prior is off, as in the thesis),

    η = Σ_j p_j,   μ = (1/η) Σ_j x_j p_j,   Σ = (1/η) Σ_j p_j (x_j − μ)(x_j − μ)ᵀ,

and the new pose is drawn from N(μ, Σ) (eq. B.3). (The thesis's B.5 prints an extra factor
x_j inside the sum; the covariance of Grisetti et al. (2007), which the thesis follows, has
none.) The weight update of eq. B.6, w_t = w_{t−1}·k·Σ_j p(z_t | m, x_j), is done by the
filter (:mod:`slamnav.slam.rbpf`), in log space.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from slamnav.slam import grid as _grid
from slamnav.slam.fast import field as _field_kernels
from slamnav.slam.fast import score as _score_kernels
from slamnav.slam.fast.args import NO_PRIOR, BeamArgs, FieldArgs, PriorArgs
from slamnav.slam import reference as _reference
from slamnav.slam.grid import POSITIVE, GridGeometry
from slamnav.slam.motion import wrap
from slamnav.slam.reference import gaussian_proposal, hill_climb, proposal_offsets  # noqa: F401 (re-exported)
from slamnav.validation import check


@dataclass
class LikelihoodField:
    """Distance from any point to the nearest occupied cell's *mean hit point*, for the maps
    of all particles over one common world window (module docstring).

    The window is cut into field cells of side ``cell``; ``labels`` ((N·rows_per_map, W)
    int32, the particles' windows stacked with ``rows_per_map − height`` free rows between)
    holds for every field cell the label of its nearest occupied field cell of the same
    map, and ``hx``/``hy`` that cell's mean hit point (index 0: none). Field cell (r, c) has
    its centre at world (x0 + c·cell, y0 + r·cell). The reference is
    :func:`slamnav.slam.reference.likelihood_fields` (one (H, W) field per map, by
    ``scipy.ndimage.distance_transform_edt``, in float64); from the same map the two find the
    same nearest cells, and distances that agree to float32 rounding."""

    labels: np.ndarray
    hx: np.ndarray
    hy: np.ndarray
    x0: float
    y0: float
    cell: float
    height: int
    rows_per_map: int
    cap: float

    def distance_sq(self, x: np.ndarray, y: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """Squared distance (≤ cap², float32) from world points (x, y), shape (n, ...), to
        the nearest mean hit point of map ``rows[a]`` for ``x[a]``: the nearest occupied field
        cell is read from the label of the field cell holding the point (the edge cell for
        points off the window), then the exact squared Euclidean distance to its hit point is
        taken.

        The lookup runs in a compiled (numba) kernel,
        :func:`slamnav.slam.fast.field.distance_sq_kernel` — :func:`slamnav.slam.reference.distance_sq`."""
        x = np.asarray(x, dtype=np.float32)
        y = np.asarray(y, dtype=np.float32)
        rows = np.asarray(rows, dtype=np.intp).reshape((-1,) + (1,) * (x.ndim - 1))
        shape = np.broadcast_shapes(x.shape, y.shape, rows.shape)
        n = shape[0]
        x2 = np.ascontiguousarray(np.broadcast_to(x, shape)).reshape(n, -1)
        y2 = np.ascontiguousarray(np.broadcast_to(y, shape)).reshape(n, -1)
        rows = np.ascontiguousarray(np.broadcast_to(rows, shape)[(slice(None),) + (0,) * (len(shape) - 1)])
        out = np.empty(x2.shape, dtype=np.float32)
        _field_kernels.distance_sq_kernel(x2, y2, rows, self.args, out)
        return out.reshape(shape)

    def distance(self, x: np.ndarray, y: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """Distance (≤ cap) — the square root of :meth:`distance_sq`."""
        return np.sqrt(self.distance_sq(x, y, rows))

    def __post_init__(self):
        self.hx = np.ascontiguousarray(self.hx, dtype=np.float32)
        self.hy = np.ascontiguousarray(self.hy, dtype=np.float32)
        W = self.labels.shape[1]
        #: the field packed for the kernels (:class:`slamnav.slam.fast.args.FieldArgs`)
        self.args = FieldArgs(np.ascontiguousarray(self.labels).reshape(-1), self.hx, self.hy,
                              np.float32(self.x0), np.float32(self.y0), np.float32(1.0 / self.cell),
                              np.float32(W - 1), np.float32(self.height - 1), int(self.rows_per_map), int(W),
                              np.float32(self.cap * self.cap))


def _field_shape(height: int, width: int, cell: float, cap: float, factor: int):
    """Field rows H and columns W of a window of height × width fine cells, and the rows per
    map HS = H + a free gap wider than ``cap`` (see :class:`LikelihoodField`). The gap,
    ⌈cap / cell⌉ + 2 cells, is also how far the nearest-cell transform looks: a query within
    cap of a hit point is within cap + √2 cells of that hit point's cell centre."""
    H, W = max(-(-height // factor), 1), max(-(-width // factor), 1)
    return H, W, H + int(math.ceil(cap / cell)) + 2


def field_from_maps(maps, occupied_units: int, window: tuple[int, int, int, int], factor: int,
                    cap: float) -> LikelihoodField:
    """The field of every map of ``maps`` (:class:`slamnav.slam.grid.OccupancyMaps`) over the
    cell window ``(i0, i1, j0, j1)`` (rows i0:i1, columns j0:j1): occupied cells are those
    above ``occupied_units``, each with its stored mean hit point; field cells are
    ``factor`` map cells wide, their hit point the mean of their occupied map cells'. The
    pooling and the nearest-cell transform are compiled kernels
    (:func:`slamnav.slam.fast.field.pool_hits_kernel`, :func:`slamnav.slam.fast.field.nearest_label_kernel`);
    the reference is :func:`slamnav.slam.reference.likelihood_fields`."""
    i0, i1, j0, j1 = window
    g = maps.geometry
    res = g.resolution
    cell = res * factor
    H, W, HS = _field_shape(i1 - i0, j1 - j0, cell, cap, factor)
    n = maps.n_maps
    x0 = g.bounds[0] + j0 * res + cell / 2
    y0 = g.bounds[1] + i0 * res + cell / 2
    labels = np.zeros((n * HS, W), dtype=np.int32)
    hx = np.empty(n * H * W + 1)
    hy = np.empty(n * H * W + 1)
    hx[0] = hy[0] = np.inf
    # the store has a one-cell border: map cell (i, j) is store cell (i + 1, j + 1)
    blocks = maps.blocks()
    used = _field_kernels.pool_hits_kernel(maps.padded(), maps.hit_offset, i0 + 1, i1 + 1, j0 + 1, j1 + 1,
                                           int(occupied_units), int(factor), H, HS, W, x0 - cell / 2,
                                           y0 - cell / 2, cell / factor, 1.0 / _grid.OFFSET_SCALE, labels, hx, hy,
                                           blocks, int(occupied_units) == blocks.thr)
    _field_kernels.nearest_label_kernel(labels, n, H, HS, HS - H)
    return LikelihoodField(labels, hx[:used], hy[:used], x0, y0, cell, H, HS, cap)


def field_from_occupancy(occupied: np.ndarray, geometry: GridGeometry, cap: float) -> LikelihoodField:
    """One field over the whole grid of a known boolean occupancy (ny, nx), hit points at
    the cell centres — the map a plain particle filter localises in."""
    occupied = np.asarray(occupied, dtype=bool)
    if occupied.shape != geometry.shape:
        raise ValueError(f"occupancy shape {occupied.shape} does not match the grid {geometry.shape}")
    res = geometry.resolution
    H, W, HS = _field_shape(geometry.ny, geometry.nx, res, cap, 1)
    r, c = np.nonzero(occupied)                          # raster order
    labels = np.zeros((HS, W), dtype=np.int32)
    labels[r, c] = np.arange(1, r.size + 1, dtype=np.int32)
    x0, y0 = geometry.bounds[0] + res / 2, geometry.bounds[1] + res / 2
    hx = np.concatenate([[np.inf], x0 + c * res])
    hy = np.concatenate([[np.inf], y0 + r * res])
    _field_kernels.nearest_label_kernel(labels, 1, H, HS, HS - H)
    return LikelihoodField(labels, hx, hy, x0, y0, res, H, HS, cap)


@dataclass(frozen=True)
class BeamModel:
    """Parameters of the likelihood-field observation model (module docstring)."""

    sigma: float = 0.05
    gain: float = 0.2
    epsilon: float = 0.05
    hit_distance: float = 0.1

    def __post_init__(self):
        check(self, sigma=POSITIVE, gain=POSITIVE, epsilon=POSITIVE, hit_distance=POSITIVE)


@functools.lru_cache(maxsize=16)
def beam_term_table(sigma: float, epsilon: float, cap: float, intervals: int = 4096):
    """The per-beam term log(exp(−d²/2σ²) + ε) tabulated at d² = k·cap²/intervals,
    k = 0 … intervals (one more entry repeats the last, for d² = cap² after rounding), for
    linear interpolation in the compiled scorer. Its second derivative in u = d²/2σ² is at most
    ¼, so the interpolation error is at most (Δu)²/32 with Δu = cap²/(2σ²·intervals): 1.2e-7
    at the defaults (σ 5 cm, cap 0.2 m). Returns (table, intervals / cap²); read-only."""
    cap2 = float(cap) ** 2
    d2 = np.arange(intervals + 2, dtype=np.float64) * (cap2 / intervals)
    d2[-1] = d2[-2]
    table = np.log(np.exp(-d2 / (2.0 * sigma ** 2)) + epsilon)
    table.flags.writeable = False
    return table, intervals / cap2


class ScanScorer:
    """The matcher's objective for one scan: log p(z | m^(n), x) (module docstring) of
    candidate poses against the particles' fields, plus — with ``prior``, a
    :class:`slamnav.slam.motion.GaussianPrior` with one Gaussian per particle — the log-density
    of the motion model at the pose. ``bx``, ``by`` (B,) are the scan's endpoints in the robot
    frame. Scoring, the climb and the proposal run in compiled kernels
    (:mod:`slamnav.slam.fast.score`); their references are
    :func:`slamnav.slam.reference.scan_log_likelihood`, :func:`~slamnav.slam.reference.hill_climb`
    and :func:`~slamnav.slam.reference.improved_proposal`."""

    def __init__(self, field: LikelihoodField, bx, by, model: BeamModel, prior=None):
        self.field = field
        self.bx = np.ascontiguousarray(bx, dtype=np.float32).reshape(-1)
        self.by = np.ascontiguousarray(by, dtype=np.float32).reshape(-1)
        if self.bx.shape != self.by.shape:
            raise ValueError(f"scan endpoints bx {self.bx.shape} and by {self.by.shape} differ in length")
        self.model = model
        if prior is None:
            self.prior = NO_PRIOR
        else:
            self.prior = PriorArgs(True, np.ascontiguousarray(prior.mean, dtype=np.float64),
                                   np.ascontiguousarray(prior.precision, dtype=np.float64),
                                   np.ascontiguousarray(prior.norm, dtype=np.float64))
        table, tscale = beam_term_table(model.sigma, model.epsilon, field.cap)
        self.beam = BeamArgs(table, float(tscale), float(model.gain), np.float32(model.hit_distance ** 2))

    @staticmethod
    def _rows(rows, n):
        return np.ascontiguousarray(np.broadcast_to(np.asarray(rows, dtype=np.intp).reshape(-1), (n,)))

    def __call__(self, poses, rows, count_hits: bool = False):
        """Scores (n, C) of poses (n, C, 3) of the particles ``rows`` (n,); with
        ``count_hits`` also the number of beams ending within ``hit_distance`` of the map."""
        p = np.ascontiguousarray(poses, dtype=np.float64)
        if p.ndim != 3 or p.shape[2] != 3:
            raise ValueError(f"poses must have shape (n, C, 3), got {p.shape}")
        rows = self._rows(rows, p.shape[0])
        out = np.empty(p.shape[:2])
        hits = np.empty(p.shape[:2], dtype=np.int64)
        _score_kernels.scan_score_kernel(p, rows, self.bx, self.by, self.field.args, self.beam, self.prior,
                                         out, hits)
        return (out, hits) if count_hits else out

    def climb(self, poses, step_xy: float, step_theta: float, iterations: int, max_rounds: int = 60):
        """:func:`hill_climb` of every particle's pose (N, 3) (particle k starts at
        ``poses[k]``) on this objective, compiled. Returns the peaks (N, 3), their scores (N,)
        and the beams within ``hit_distance`` at each peak (N,)."""
        p = np.array(poses, dtype=np.float64).reshape(-1, 3)
        n = len(p)
        best = np.empty(n)
        hits = np.empty(n, dtype=np.int64)
        _score_kernels.climb_kernel(p, self._rows(np.arange(n), n), self.bx, self.by, self.field.args, self.beam,
                                    self.prior, float(step_xy), float(step_theta), int(iterations),
                                    int(max_rounds), best, hits)
        return p, best, hits

    def propose(self, peaks, rows, offsets, z):
        """The improved proposal of the particles ``rows`` from their match peaks (``peaks``
        (N, 3), all particles): score the K poses peaks[a] + offsets (K, 3) (zero offset
        first), fit eq. B.4–B.5 on likelihood × prior, draw from it with the standard normals
        ``z`` (len(rows), 3) (eq. B.3), and return the new poses (len(rows), 3) and the weight
        increments log mean_j p(z | m, x_j) (len(rows),) of eq. B.6 with k = 1/K —
        :func:`slamnav.slam.reference.improved_proposal` in one compiled pass."""
        peaks = np.ascontiguousarray(peaks, dtype=np.float64).reshape(-1, 3)
        rows_ = self._rows(rows, np.size(rows))
        new = np.zeros_like(peaks)
        log_inc = np.zeros(len(peaks))
        _score_kernels.proposal_kernel(peaks, rows_, np.ascontiguousarray(offsets, dtype=np.float64), self.bx,
                                       self.by, self.field.args, self.beam, self.prior,
                                       np.ascontiguousarray(z, dtype=np.float64), new, log_inc)
        return new[rows_], log_inc[rows_]


def scan_loglik(field: LikelihoodField, poses: np.ndarray, bx: np.ndarray, by: np.ndarray,
                rows: np.ndarray, model: BeamModel, count_hits: bool = False):
    """log p(z | m, x) (module docstring) for candidate poses ``poses`` (n, C, 3) of the
    particles ``rows`` (n,), with the scan's endpoints (bx, by) (B,) in the robot frame.
    Returns (n, C) log-likelihoods, and with ``count_hits`` also the number of beams ending
    within ``hit_distance`` of the map (:class:`ScanScorer` without a prior)."""
    return ScanScorer(field, bx, by, model)(poses, rows, count_hits)


def sample_gaussian(mean: np.ndarray, cov: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One draw from N(mean_k, cov_k) for every row k (eq. B.3); headings wrapped — one
    ``rng.standard_normal((n, 3))`` into :func:`slamnav.slam.reference.sample_gaussian`."""
    return _reference.sample_gaussian(mean, cov, rng.standard_normal((len(mean), 3)))
