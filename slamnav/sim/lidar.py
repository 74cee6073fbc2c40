"""Vectorised 2-D lidar: numpy ray casting against segments and circles.

One cast serves both sensors of the robot: the 10-beam, 180° scan the policy sees (thesis §5.1,
range 0.2–2 m, §6.1) and the dense scan the SLAM filter integrates (default 180 beams over the
same field of view). Casting every beam against every segment at once costs a few microseconds
per beam, several times cheaper than pymunk's per-ray queries (DESIGN.md §5).

Conventions for the values a scan reports (documented once, used everywhere):

* a return closer than ``min_range`` is reported as ``min_range`` (the obstacle is at most that
  close: the conservative reading for a robot that must not crash);
* **no return** — nothing within ``max_range``, or a dropout — is ``np.inf`` in the dense scan
  (SLAM clears free space along such a beam up to ``max_range`` and adds no hit); the policy's
  observation replaces ``inf`` by ``max_range``, so it stays a bounded ``Box``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def cast_rays(segments: np.ndarray, circles: np.ndarray, x: float, y: float,
              headings: np.ndarray, max_range: float) -> np.ndarray:
    """Distance from (x, y) along each world heading to the first segment or circle.

    Ray o + t·d (|d| = 1) against segment p + u·e, u ∈ [0, 1]: with the 2-D cross product
    a × b = a_x b_y − a_y b_x, t = ((p − o) × e) / (d × e) and u = ((p − o) × d) / (d × e).
    Against a circle (c, r): t² + 2t·d·(o − c) + |o − c|² − r² = 0, the smaller positive root.
    Returns ``np.inf`` where nothing is hit within ``max_range``.
    """
    headings = np.asarray(headings, dtype=np.float64)
    dx, dy = np.cos(headings)[:, None], np.sin(headings)[:, None]
    best = np.full(headings.shape[0], np.inf)
    if len(segments):
        px, py = segments[:, 0] - x, segments[:, 1] - y
        ex, ey = segments[:, 2] - segments[:, 0], segments[:, 3] - segments[:, 1]
        denom = dx * ey - dy * ex                          # (K, S)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (px * ey - py * ex) / denom
            u = (px * dy - py * dx) / denom
        hit = (t >= 0) & (u >= 0) & (u <= 1)
        best = np.where(hit, t, np.inf).min(axis=1)
    if len(circles):
        ox, oy = x - circles[:, 0], y - circles[:, 1]
        b = dx * ox + dy * oy                              # (K, C)
        cc = ox * ox + oy * oy - circles[:, 2] ** 2
        disc = b * b - cc
        with np.errstate(invalid="ignore"):
            root = np.sqrt(disc)
        t_near = -b - root
        t = np.where(t_near >= 0, t_near, -b + root)       # origin inside: the far root
        t = np.where((disc >= 0) & (t >= 0), t, np.inf)
        best = np.minimum(best, t.min(axis=1))
    best[best > max_range] = np.inf
    return best


@dataclass(frozen=True)
class LidarConfig:
    """A planar lidar: ``beams`` rays spread evenly over ``fov`` radians centred on the heading
    (both ends included), each reading in [min_range, max_range] with Gaussian noise of std
    ``noise_std`` metres and a ``dropout`` probability of no return."""

    beams: int = 10
    fov: float = math.pi
    min_range: float = 0.2
    max_range: float = 2.0
    noise_std: float = 0.0
    dropout: float = 0.0

    def __post_init__(self):
        if not (isinstance(self.beams, int) and self.beams >= 1):
            raise ValueError(f"lidar field 'beams' must be a positive integer, got {self.beams!r}")
        if not 0 < self.fov <= 2 * math.pi:
            raise ValueError(f"lidar field 'fov' must be in (0, 2π] radians, got {self.fov!r}")
        if not 0 <= self.min_range < self.max_range:
            raise ValueError(f"lidar fields 'min_range' < 'max_range' required, got "
                             f"{self.min_range!r}, {self.max_range!r}")
        if self.noise_std < 0:
            raise ValueError(f"lidar field 'noise_std' must be ≥ 0, got {self.noise_std!r}")
        if not 0 <= self.dropout < 1:
            raise ValueError(f"lidar field 'dropout' must be in [0, 1), got {self.dropout!r}")

    @property
    def angles(self) -> np.ndarray:
        """Beam angles in the robot frame, ascending (right to left). A full circle does not
        repeat its first beam."""
        if self.beams == 1:
            return np.zeros(1)
        if self.fov >= 2 * math.pi - 1e-12:
            return -math.pi + np.arange(self.beams) * (2 * math.pi / self.beams)
        return np.linspace(-self.fov / 2, self.fov / 2, self.beams)


class Lidar:
    """A :class:`LidarConfig` bound to a layout's geometry; :meth:`scan` adds the noise."""

    def __init__(self, config: LidarConfig, segments: np.ndarray, circles: np.ndarray):
        self.config = config
        self.angles = config.angles
        self._segments, self._circles = segments, circles

    def scan(self, x: float, y: float, theta: float, rng: np.random.Generator | None = None) -> np.ndarray:
        """Ranges (float64) for the robot at (x, y, θ); see the module docstring for the
        conventions. ``rng`` draws the noise; ``None`` gives the noise-free scan."""
        c = self.config
        r = cast_rays(self._segments, self._circles, x, y, theta + self.angles, c.max_range)
        if rng is not None and (c.noise_std > 0 or c.dropout > 0):
            hit = np.isfinite(r)
            if c.noise_std > 0:
                r = r + rng.normal(0.0, c.noise_std, r.shape)
                r[hit & (r > c.max_range)] = np.inf
            if c.dropout > 0:
                r[rng.random(r.shape) < c.dropout] = np.inf
        np.maximum(r, c.min_range, out=r)
        return r
