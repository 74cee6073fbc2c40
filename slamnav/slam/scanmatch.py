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
of every particle's map, in the window the scan can reach, go through one OpenCV distance transform with
labels, which gives every field cell its nearest occupied cell; a query then costs one
label lookup and the exact distance to that cell's hit point. The field can be coarser than
the map (``factor`` map cells per field cell, the field cell's hit point being the mean of
its occupied map cells'): at 1 cm the transform runs on 5 cm cells, 25× fewer, and the hit
points keep the accuracy of the fine map.

Matcher — greedy hill climbing (GMapping's ``ScanMatcher::optimize``)
---------------------------------------------------------------------
From the motion-model sample, try the six moves ±δxy along x, ±δxy along y, ±δθ; take the
best if it raises the score (the log-likelihood, plus the log of the motion model's density
when the filter uses it as a prior), otherwise halve δ; stop after ``iterations`` halvings. All
particles climb at once. A match *fails* — and the filter falls back to the odometry sample,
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

import math
from dataclasses import dataclass

import cv2
import numpy as np

from slamnav.slam import grid as _grid
from slamnav.slam import kernels as _kernels
from slamnav.slam.grid import GridGeometry
from slamnav.slam.motion import wrap


@dataclass
class LikelihoodField:
    """Distance from any point to the nearest occupied cell's *mean hit point*, for the maps
    of all particles over one common world window (module docstring).

    The window is cut into field cells of side ``cell``; ``labels`` ((N·rows_per_map, W)
    int32, the particles' windows stacked with ``rows_per_map − height`` free rows between)
    holds for every field cell the label of its nearest occupied field cell, and
    ``hx``/``hy`` that cell's mean hit point (index 0: none). Hit points' y are *stacked*:
    particle k's window is shifted up by k·rows_per_map·cell, so a label that belongs to
    another particle is always farther than ``cap``. Field cell (r, c) of particle 0 has its
    centre at world (x0 + c·cell, y0 + r·cell)."""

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

        The lookup runs in a compiled (numba) kernel, :func:`slamnav.slam.kernels.distance_sq_kernel`,
        with the same float32 arithmetic as the numpy expression it replaced."""
        x = np.asarray(x, dtype=np.float32)
        y = np.asarray(y, dtype=np.float32)
        rows = np.asarray(rows, dtype=np.intp).reshape((-1,) + (1,) * (x.ndim - 1))
        shape = np.broadcast_shapes(x.shape, y.shape, rows.shape)
        n = shape[0]
        x2 = np.ascontiguousarray(np.broadcast_to(x, shape)).reshape(n, -1)
        y2 = np.ascontiguousarray(np.broadcast_to(y, shape)).reshape(n, -1)
        rows = np.ascontiguousarray(np.broadcast_to(rows, shape)[(slice(None),) + (0,) * (len(shape) - 1)])
        out = np.empty(x2.shape, dtype=np.float32)
        _kernels.distance_sq_kernel(x2, y2, rows, self._row_offsets(rows), *self._kernel_args(), out)
        return out.reshape(shape)

    def _row_offsets(self, rows: np.ndarray) -> np.ndarray:
        """The stacking offset of map ``rows[a]`` in y, float32, as ``distance_sq`` adds it."""
        return (rows * np.float32(self.rows_per_map * self.cell)).astype(np.float32)

    def _kernel_args(self):
        W = self.labels.shape[1]
        return (self._flat_labels, self.hx, self.hy, np.float32(self.x0), np.float32(self.y0),
                np.float32(1.0 / self.cell), np.float32(W - 1), np.float32(self.height - 1),
                int(self.rows_per_map), int(W), np.float32(self.cap * self.cap))

    def distance(self, x: np.ndarray, y: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """Distance (≤ cap) — the square root of :meth:`distance_sq`."""
        return np.sqrt(self.distance_sq(x, y, rows))

    def __post_init__(self):
        self._flat_labels = np.ascontiguousarray(self.labels).reshape(-1)
        self.hx = np.ascontiguousarray(self.hx, dtype=np.float32)
        self.hy = np.ascontiguousarray(self.hy, dtype=np.float32)


def _field_from_hits(n_maps: int, height: int, width: int, k: np.ndarray, r: np.ndarray, c: np.ndarray,
                     hx: np.ndarray, hy: np.ndarray, x0: float, y0: float, cell: float, cap: float,
                     factor: int) -> LikelihoodField:
    """Build a :class:`LikelihoodField` from the occupied fine cells (map k, row r, column c
    inside the window, in fine cells) and their hit points (hx, hy) in fine-cell units from
    the window's corner. ``factor`` fine cells pool into one field cell, whose hit point is
    the mean of its occupied fine cells'."""
    f = factor
    H, W = max(-(-height // f), 1), max(-(-width // f), 1)
    gap = int(math.ceil(cap / cell)) + 2
    HS = H + gap
    flat = (k * HS + r // f) * W + c // f
    size = n_maps * HS * W
    cnt = np.bincount(flat, minlength=size)
    occupied = cnt > 0
    zero = np.flatnonzero(occupied)                       # raster order = OpenCV's label order
    inf = np.array([np.inf])
    res = cell / f
    if zero.size == 0:
        labels = np.zeros((n_maps * HS, W), dtype=np.int32)
        return LikelihoodField(labels, inf, inf, x0, y0, cell, H, HS, cap)
    sx = np.bincount(flat, weights=hx, minlength=size)[zero] / cnt[zero]
    sy = np.bincount(flat, weights=hy, minlength=size)[zero] / cnt[zero]
    # hit points in world units; y stacked by map (see LikelihoodField)
    kz = zero // (HS * W)
    wx = (x0 - cell / 2) + sx * res
    wy = (y0 - cell / 2) + sy * res + kz * (HS * cell)
    img = np.ascontiguousarray((~occupied).astype(np.uint8).reshape(n_maps * HS, W))
    _, labels = cv2.distanceTransformWithLabels(img, cv2.DIST_L2, cv2.DIST_MASK_5,
                                                labelType=cv2.DIST_LABEL_PIXEL)
    return LikelihoodField(labels, np.concatenate([inf, wx]), np.concatenate([inf, wy]),
                           x0, y0, cell, H, HS, cap)


def field_from_maps(maps, occupied_units: int, window: tuple[int, int, int, int], factor: int,
                    cap: float) -> LikelihoodField:
    """The field of every map of ``maps`` (:class:`slamnav.slam.grid.OccupancyMaps`) over the
    cell window ``(i0, i1, j0, j1)`` (rows i0:i1, columns j0:j1): occupied cells are those
    above ``occupied_units``, each with its stored mean hit point; field cells are
    ``factor`` map cells wide."""
    i0, i1, j0, j1 = window
    g = maps.geometry
    h, w = i1 - i0, j1 - j0
    flat = np.flatnonzero(maps.units()[:, i0:i1, j0:j1] > occupied_units)   # cheaper than 3-D nonzero
    k, rest = np.divmod(flat, h * w)
    r, c = np.divmod(rest, w)
    off = maps.offsets()[k, r + i0, c + j0].astype(np.float64) * (1.0 / _grid.OFFSET_SCALE)
    hx = c + 0.5 + off[:, 0]
    hy = r + 0.5 + off[:, 1]
    res = g.resolution
    cell = res * factor
    x0 = g.bounds[0] + j0 * res + cell / 2
    y0 = g.bounds[1] + i0 * res + cell / 2
    return _field_from_hits(maps.n_maps, h, w, k, r, c, hx, hy, x0, y0, cell, cap, factor)


def field_from_occupancy(occupied: np.ndarray, geometry: GridGeometry, cap: float) -> LikelihoodField:
    """One field over the whole grid of a known boolean occupancy (ny, nx), hit points at
    the cell centres — the map a plain particle filter localises in."""
    occupied = np.asarray(occupied, dtype=bool)
    if occupied.shape != geometry.shape:
        raise ValueError(f"occupancy shape {occupied.shape} does not match the grid {geometry.shape}")
    r, c = np.nonzero(occupied)
    k = np.zeros_like(r)
    res = geometry.resolution
    x0, y0 = geometry.bounds[0] + res / 2, geometry.bounds[1] + res / 2
    return _field_from_hits(1, geometry.ny, geometry.nx, k, r, c, c + 0.5, r + 0.5, x0, y0, res, cap, 1)


@dataclass(frozen=True)
class BeamModel:
    """Parameters of the likelihood-field observation model (module docstring)."""

    sigma: float = 0.05
    gain: float = 0.2
    epsilon: float = 0.05
    hit_distance: float = 0.1

    def __post_init__(self):
        for name in ("sigma", "gain", "epsilon", "hit_distance"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0):
                raise ValueError(f"beam model field '{name}' must be a positive number, got {v!r}")


def scan_loglik(field: LikelihoodField, poses: np.ndarray, bx: np.ndarray, by: np.ndarray,
                rows: np.ndarray, model: BeamModel, count_hits: bool = False):
    """log p(z | m, x) (module docstring) for candidate poses ``poses`` (n, C, 3) of the
    particles ``rows`` (n,), with the scan's endpoints (bx, by) (B,) in the robot frame.
    Returns (n, C) log-likelihoods, and with ``count_hits`` also the number of beams ending
    within ``hit_distance`` of the map. The endpoints and the field lookup run in a compiled
    (numba) kernel, :func:`slamnav.slam.kernels.scan_distance_sq_kernel`."""
    p = np.asarray(poses, dtype=np.float32)
    bx, by = np.asarray(bx), np.asarray(by)
    if p.ndim == 3 and np.size(rows) in (1, p.shape[0]) and bx.dtype == np.float32 and by.dtype == np.float32 and bx.ndim == 1 and bx.shape == by.shape:
        # endpoints and field lookup fused in the compiled kernel (same float32 arithmetic)
        c, s = np.cos(p[..., 2]), np.sin(p[..., 2])
        rows_ = np.ascontiguousarray(np.broadcast_to(np.asarray(rows, dtype=np.intp).reshape(-1), (p.shape[0],)))
        d2 = np.empty(p.shape[:2] + bx.shape, dtype=np.float32)
        _kernels.scan_distance_sq_kernel(np.ascontiguousarray(p[..., 0]), np.ascontiguousarray(p[..., 1]),
                                         c, s, bx, by, rows_, field._row_offsets(rows_),
                                         *field._kernel_args(), d2)
    else:
        c, s = np.cos(p[..., 2:3]), np.sin(p[..., 2:3])
        x = p[..., 0:1] + c * bx - s * by
        y = p[..., 1:2] + s * bx + c * by
        d2 = field.distance_sq(x, y, rows)
    ll = d2 * np.float32(-0.5 / model.sigma ** 2)
    np.exp(ll, out=ll)
    ll += np.float32(model.epsilon)
    np.log(ll, out=ll)
    out = model.gain * ll.sum(axis=-1, dtype=np.float64)
    if count_hits:
        return out, np.count_nonzero(d2 < np.float32(model.hit_distance ** 2), axis=-1)
    return out


_MOVES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.float64)


def hill_climb(score, poses: np.ndarray, step_xy: float, step_theta: float, iterations: int,
               max_rounds: int = 60):
    """Greedy hill climbing with step halving (GMapping's ``optimize``), all particles at once.

    ``score(cand, rows)`` returns (n, C) scores for candidate poses ``cand`` (n, C, 3) of the
    particles ``rows``. From each start pose, each round tries the six moves ±δxy in x, ±δxy
    in y, ±δθ; the best replaces the pose if it scores higher, otherwise δ is halved; a
    particle stops after ``iterations`` halvings (or ``max_rounds`` rounds in all).
    Returns the peak poses (N, 3) and their scores (N,)."""
    poses = np.array(poses, dtype=np.float64).reshape(-1, 3)
    n = len(poses)
    best = score(poses[:, None, :], np.arange(n))[:, 0]
    step = np.tile([step_xy, step_xy, step_theta], (n, 1))
    halvings = np.zeros(n, dtype=np.int64)
    active = np.arange(n)
    for _ in range(max_rounds):
        if active.size == 0:
            break
        cand = poses[active, None, :] + _MOVES[None] * step[active, None, :]
        sc = score(cand, active)
        k = np.argmax(sc, axis=1)
        top = sc[np.arange(active.size), k]
        up = top > best[active]
        gain_rows = active[up]
        poses[gain_rows] = cand[up, k[up]]
        best[gain_rows] = top[up]
        flat = active[~up]
        step[flat] *= 0.5
        halvings[flat] += 1
        active = active[halvings[active] < iterations]
    poses[:, 2] = wrap(poses[:, 2])
    return poses, best


def proposal_offsets(points: int, step_xy: float, step_theta: float) -> np.ndarray:
    """The K = points³ pose offsets (K, 3) of a centred grid with the given steps; the zero
    offset first."""
    a = np.arange(points) - (points - 1) / 2
    g = np.stack(np.meshgrid(a * step_xy, a * step_xy, a * step_theta, indexing="ij"), axis=-1).reshape(-1, 3)
    order = np.argsort(np.abs(g).sum(axis=1), kind="stable")
    return g[order]


def gaussian_proposal(samples: np.ndarray, logp: np.ndarray):
    """The Gaussian approximation of the optimal proposal, eq. B.3–B.5.

    ``samples`` (n, K, 3) are the poses x_j around each particle's match peak and ``logp``
    (n, K) their log-weights log p_j. Returns μ (n, 3), Σ (n, 3, 3) and log η (n,) with
    η = Σ_j p_j (module docstring). Headings are averaged as offsets from the first sample,
    so a set of samples straddling ±π is handled."""
    samples = np.asarray(samples, dtype=np.float64)
    logp = np.asarray(logp, dtype=np.float64)
    ref = samples[:, :1, :]
    off = samples - ref
    off[..., 2] = wrap(off[..., 2])
    top = np.max(logp, axis=1, keepdims=True)
    w = np.exp(logp - top)
    eta = np.sum(w, axis=1, keepdims=True)
    log_eta = (top + np.log(eta))[:, 0]
    w /= eta
    m = np.einsum("nk,nkd->nd", w, off)
    d = off - m[:, None, :]
    cov = np.einsum("nk,nki,nkj->nij", w, d, d)
    mean = ref[:, 0, :] + m
    mean[:, 2] = wrap(mean[:, 2])
    return mean, cov, log_eta


def sample_gaussian(mean: np.ndarray, cov: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One draw from N(mean_k, cov_k) for every row k (eq. B.3); headings wrapped."""
    n = len(mean)
    jitter = 1e-12 * np.eye(3)
    L = np.linalg.cholesky(cov + jitter)
    x = mean + np.einsum("nij,nj->ni", L, rng.standard_normal((n, 3)))
    x[:, 2] = wrap(x[:, 2])
    return x
