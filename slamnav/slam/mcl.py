"""A plain particle filter — Monte Carlo localisation in a known map (thesis Algorithm 6).

The teaching counterpart of :class:`slamnav.slam.RBPF`: the map is given (e.g. the layout's
ground-truth raster), so a particle is only a pose. Algorithm 6, once per update:

    for n = 1 … N:   x_t^(n) ~ p(x_t | x_{t−1}^(n), u_t)          (odometry motion model)
                     w_t^(n) = p(z_t | x_t^(n), m)                 (observation model)
    for n = 1 … N:   draw index n with probability ∝ w_t^(n), add x_t^(n) to 𝒳_t

With the motion model as the proposal, the general weight of eq. 4.7 reduces to the
observation likelihood — here the likelihood field of :mod:`slamnav.slam.scanmatch` over the
known map, computed once. Weights are kept in log space. Algorithm 6 resamples at every
step (``resample_threshold = 1``); a smaller threshold gives the selective resampling of
§4.2.1.1 instead. As for the RBPF, an update is skipped until the odometry has moved
``linear_update`` / ``angular_update``: resampling a robot at rest over and over only
impoverishes the particle set. :attr:`MCL.pose` is the weighted mean (circular mean for θ).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slamnav.slam.grid import POSITIVE, GridGeometry
from slamnav.slam.motion import ALPHAS, odometry_increment, sample_motion, wrap
from slamnav.slam.resampling import RESAMPLERS, effective_sample_size, normalize_log_weights, selective_resample
from slamnav.slam.scanmatch import BeamModel, field_from_occupancy, scan_loglik
from slamnav.validation import ConfigError, between, build, check, ge, one_of


@dataclass(frozen=True)
class MCLOptions:
    """Settings of :class:`MCL` (keywords of ``MCL(...)``); the names match
    :class:`slamnav.slam.RBPFOptions` where the meaning is the same."""

    alphas: tuple[float, float, float, float] = (0.05, 0.02, 0.05, 0.02)
    sigma: float = 0.05
    gain: float = 0.2
    epsilon: float = 0.05
    beam_skip: int = 2
    max_range: float = 2.0
    linear_update: float = 0.05
    angular_update: float = 0.05
    resample_threshold: float = 1.0
    resampler: str = "systematic"

    def __post_init__(self):
        check(self, alphas=ALPHAS, sigma=POSITIVE, gain=POSITIVE, epsilon=POSITIVE, max_range=POSITIVE,
              linear_update=POSITIVE, angular_update=POSITIVE, beam_skip=ge(1),
              resample_threshold=between(0, 1), resampler=one_of(*RESAMPLERS))


class MCL:
    """Particle-filter localisation in the known boolean ``occupancy`` (ny, nx) over
    ``bounds`` at ``resolution`` (module docstring). Start it with :meth:`reset` (around a
    known pose) or :meth:`reset_uniform` (global localisation)."""

    def __init__(self, occupancy, bounds, resolution: float, n_particles: int = 500, seed=0, **options):
        if not (isinstance(n_particles, int) and n_particles >= 1):
            raise ConfigError.bad("n_particles", "must be an integer ≥ 1", n_particles, "MCL")
        self.options = o = build(MCLOptions, options)     # names an unknown or bad option
        self.geometry = GridGeometry(bounds, resolution)
        self.rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.model = BeamModel(o.sigma, o.gain, o.epsilon, 2 * o.sigma)
        self.field = field_from_occupancy(occupancy, self.geometry, cap=3 * o.sigma + resolution)
        self.occupancy = np.asarray(occupancy, dtype=bool)
        self.n_particles = n_particles
        self.particles = np.zeros((n_particles, 3))
        self.log_weights = np.full(n_particles, -math.log(n_particles))
        self._odom_ref = None
        self.n_resamples = 0

    def reset(self, pose, std=(0.05, 0.05, 0.05)) -> None:
        """Particles drawn from N(pose, diag(std²))."""
        pose = np.asarray(pose, dtype=np.float64).reshape(3)
        self.particles = pose + self.rng.standard_normal((self.n_particles, 3)) * np.asarray(std, dtype=np.float64)
        self.particles[:, 2] = wrap(self.particles[:, 2])
        self.log_weights = np.full(self.n_particles, -math.log(self.n_particles))
        self._odom_ref = None

    def reset_uniform(self, free=None) -> None:
        """Particles uniform over the free cells (default: cells not occupied), uniform θ."""
        free = ~self.occupancy if free is None else np.asarray(free, dtype=bool)
        ii, jj = np.nonzero(free)
        k = self.rng.integers(len(ii), size=self.n_particles)
        x, y = self.geometry.cell_to_world(ii[k], jj[k])
        h = self.geometry.resolution / 2
        jitter = self.rng.uniform(-h, h, (self.n_particles, 2))
        self.particles = np.stack([x + jitter[:, 0], y + jitter[:, 1],
                                   self.rng.uniform(-math.pi, math.pi, self.n_particles)], axis=1)
        self.log_weights = np.full(self.n_particles, -math.log(self.n_particles))
        self._odom_ref = None

    def update(self, odom_pose, ranges, angles) -> bool:
        """One step of Algorithm 6 (if the odometry moved enough). Returns True if it ran."""
        odom = np.asarray(odom_pose, dtype=np.float64).reshape(3)
        o = self.options
        if self._odom_ref is None:
            self._odom_ref = odom
            moved = False
        else:
            _, trans, _ = odometry_increment(self._odom_ref, odom)
            if abs(float(trans)) < o.linear_update and abs(float(wrap(odom[2] - self._odom_ref[2]))) < o.angular_update:
                return False
            moved = True
        if moved:
            self.particles = sample_motion(self.particles, self._odom_ref, odom, o.alphas, self.rng)
        self._odom_ref = odom
        ranges = np.asarray(ranges, dtype=np.float64)
        angles = np.asarray(angles, dtype=np.float64)
        hit = np.flatnonzero(np.isfinite(ranges) & (ranges <= o.max_range))[::o.beam_skip]
        if hit.size:
            bx = (ranges[hit] * np.cos(angles[hit])).astype(np.float32)
            by = (ranges[hit] * np.sin(angles[hit])).astype(np.float32)
            ll = scan_loglik(self.field, self.particles[:, None, :], bx, by,
                             np.zeros(self.n_particles, dtype=np.int64), self.model)[:, 0]
            self.log_weights = normalize_log_weights(self.log_weights + ll)
        if o.resample_threshold >= 1:                       # Algorithm 6: every update
            parents = RESAMPLERS[o.resampler](self.weights, self.rng)
        else:
            parents, _ = selective_resample(self.log_weights, o.resample_threshold, self.rng, o.resampler)
        if parents is not None:
            self.particles = self.particles[parents]
            self.log_weights = np.full(self.n_particles, -math.log(self.n_particles))
            self.n_resamples += 1
        return True

    @property
    def weights(self) -> np.ndarray:
        return np.exp(normalize_log_weights(self.log_weights))

    @property
    def neff(self) -> float:
        return effective_sample_size(self.log_weights)

    @property
    def pose(self) -> np.ndarray:
        """Weighted mean pose; θ is the circular mean atan2(Σ w sin θ, Σ w cos θ)."""
        w = self.weights
        p = self.particles
        th = math.atan2(float(np.sum(w * np.sin(p[:, 2]))), float(np.sum(w * np.cos(p[:, 2]))))
        return np.array([float(np.sum(w * p[:, 0])), float(np.sum(w * p[:, 1])), th])
