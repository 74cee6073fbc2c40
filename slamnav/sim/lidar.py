"""Vectorised 2-D lidar: numpy ray casting against segments and circles.

One cast serves both sensors of the robot: the 10-beam, 180° scan the policy sees (thesis §5.1,
range 0.2–2 m, §6.1) and the dense scan the SLAM filter integrates (default 180 beams over the
same field of view). The cast is a small numba-compiled loop: about 2 µs for the policy's scan and
10 µs for a 180-beam one, against ~1 ms for pymunk's per-ray queries (the book's "How slamnav is
built", "Known behaviour of the dependencies").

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

import numba
import numpy as np

from slamnav.validation import between, check, ge, gt, require


@numba.njit(cache=True)
def _cast_kernel(sx, sy, ex, ey, cx, cy, r2, x, y, headings, max_range, out):
    for k in range(headings.shape[0]):
        dx, dy = math.cos(headings[k]), math.sin(headings[k])
        best = np.inf
        for i in range(sx.shape[0]):                  # segments p + u·e
            denom = dx * ey[i] - dy * ex[i]           # d × e; 0 when parallel: no hit
            if denom == 0.0:
                continue
            px, py = sx[i] - x, sy[i] - y
            t = (px * ey[i] - py * ex[i]) / denom     # ((p − o) × e) / (d × e)
            if t < 0.0 or t >= best:
                continue
            u = (px * dy - py * dx) / denom           # ((p − o) × d) / (d × e)
            if 0.0 <= u <= 1.0:
                best = t
        for i in range(cx.shape[0]):                  # circles (c, r)
            ox, oy = x - cx[i], y - cy[i]
            b = dx * ox + dy * oy
            disc = b * b - (ox * ox + oy * oy - r2[i])
            if disc < 0.0:
                continue
            root = math.sqrt(disc)
            t = -b - root
            if t < 0.0:                               # origin inside the circle: the far root
                t = -b + root
            if 0.0 <= t < best:
                best = t
        out[k] = best if best <= max_range else np.inf
    return out


class RayCaster:
    """Ray casting against fixed geometry: ``segments`` (S, 4) as (x0, y0, x1, y1) and
    ``circles`` (C, 3) as (x, y, r).

    Ray o + t·d (|d| = 1) against segment p + u·e, u ∈ [0, 1]: with the 2-D cross product
    a × b = a_x b_y − a_y b_x, t = ((p − o) × e) / (d × e) and u = ((p − o) × d) / (d × e).
    Against a circle (c, r): t² + 2t·d·(o − c) + |o − c|² − r² = 0, the smaller root ≥ 0
    (the larger one when the origin is inside). The nearest t over all primitives is the range.

    The loop over beams × primitives is compiled with numba: a 10-beam scan costs ~2 µs
    where the same computation as broadcast numpy arrays costs ~37 µs (two dozen array calls
    on tiny arrays), which alone would hold the simulator below 10 000 steps/s.
    """

    def __init__(self, segments: np.ndarray, circles: np.ndarray):
        segments = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
        circles = np.asarray(circles, dtype=np.float64).reshape(-1, 3)
        self.sx, self.sy = segments[:, 0].copy(), segments[:, 1].copy()
        self.ex, self.ey = segments[:, 2] - segments[:, 0], segments[:, 3] - segments[:, 1]
        self.cx, self.cy, self.r2 = circles[:, 0].copy(), circles[:, 1].copy(), circles[:, 2] ** 2

    def cast(self, x: float, y: float, headings: np.ndarray, max_range: float) -> np.ndarray:
        """Distance along each world heading to the first hit; ``np.inf`` beyond ``max_range``."""
        headings = np.ascontiguousarray(headings, dtype=np.float64).reshape(-1)
        out = np.empty(headings.shape[0])
        return _cast_kernel(self.sx, self.sy, self.ex, self.ey, self.cx, self.cy, self.r2,
                            float(x), float(y), headings, float(max_range), out)


def cast_rays(segments: np.ndarray, circles: np.ndarray, x: float, y: float,
              headings: np.ndarray, max_range: float) -> np.ndarray:
    """One-off cast (builds a :class:`RayCaster`); ``np.inf`` where nothing is hit within
    ``max_range``."""
    return RayCaster(segments, circles).cast(x, y, headings, max_range)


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
        check(self, beams=ge(1), fov=between(0, 2 * math.pi, lo_open=True), min_range=ge(0),
              max_range=gt(0), noise_std=ge(0), dropout=between(0, 1, hi_open=True))
        require(self, self.min_range < self.max_range, "max_range", f"must be > min_range ({self.min_range})")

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
        self.caster = RayCaster(segments, circles)

    def scan(self, x: float, y: float, theta: float, rng: np.random.Generator | None = None,
             draws=None) -> np.ndarray:
        """Ranges (float64) for the robot at (x, y, θ); see the module docstring for the
        conventions. ``rng`` draws the noise; ``None`` gives the noise-free scan. ``draws``
        (from :meth:`noise_draws`) applies noise drawn before instead."""
        c = self.config
        r = self.caster.cast(x, y, theta + self.angles, c.max_range)
        return sensor_model(r, rng, c.noise_std, c.dropout, c.min_range, c.max_range, draws)

    def noise_draws(self, rng: np.random.Generator):
        """The draws of one scan's noise, without casting it: ``rng`` moves on exactly as
        :meth:`scan` would move it."""
        c = self.config
        return noise_draws(rng, self.angles.shape, c.noise_std, c.dropout)


def sensor_model(r: np.ndarray, rng, noise_std: float, dropout: float, min_range: float,
                 max_range: float, draws=None) -> np.ndarray:
    """Turn exact ranges ``r`` into readings, in place: Gaussian noise of ``noise_std`` (a
    reading pushed past ``max_range`` becomes no return), a ``dropout`` probability of no
    return, and readings closer than ``min_range`` reported as ``min_range`` (see the module
    docstring). ``rng=None`` applies only the clamp; ``draws`` (:func:`noise_draws`) are
    noise drawn before, applied instead of drawing."""
    if draws is None and rng is not None:
        draws = noise_draws(rng, r.shape, noise_std, dropout)
    if draws is not None:
        noise, lost = draws
        if noise is not None:
            r += noise                                   # inf stays inf
            r[r > max_range] = np.inf
        if lost is not None:
            r[lost] = np.inf
    np.maximum(r, min_range, out=r)
    return r


def noise_draws(rng: np.random.Generator, shape, noise_std: float, dropout: float):
    """The random draws of one reading of ``shape`` beams, in the order :func:`sensor_model`
    makes them: the Gaussian noise (None when ``noise_std`` is 0), then the dropped beams
    (None when ``dropout`` is 0)."""
    noise = rng.normal(0.0, noise_std, shape) if noise_std > 0 else None
    lost = rng.random(shape) < dropout if dropout > 0 else None
    return noise, lost
