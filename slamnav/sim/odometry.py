"""Wheel-encoder odometry with the α1…α4 noise model of *Probabilistic Robotics* (Thrun et al.,
§5.4, "sample_motion_model_odometry").

Each control period the robot's true motion between two poses is decomposed into a first
rotation, a translation and a second rotation,

    δrot1 = atan2(Δy, Δx) − θ,   δtrans = √(Δx² + Δy²),   δrot2 = Δθ − δrot1,

each is corrupted with zero-mean Gaussian noise of variance

    σ²rot1  = α1·δrot1² + α2·δtrans²
    σ²trans = α3·δtrans² + α4·(δrot1² + δrot2²)
    σ²rot2  = α1·δrot2² + α2·δtrans²,

and the noisy increment is composed onto the odometry pose. Errors therefore accumulate: the
odometry pose drifts away from the true pose with the distance travelled and the angle turned,
as a real robot's does, and is exactly the true pose when all α are 0. The same decomposition,
run backwards over particles, is the SLAM motion model (:mod:`slamnav.slam`).
"""

from __future__ import annotations

import math

import numpy as np


def decompose(prev: np.ndarray, cur: np.ndarray) -> tuple[float, float, float]:
    """(δrot1, δtrans, δrot2) taking pose ``prev`` to ``cur``. For a turn on the spot
    (δtrans < 1e-9) δrot1 is 0 and the whole turn is δrot2."""
    dx, dy = cur[0] - prev[0], cur[1] - prev[1]
    trans = math.hypot(dx, dy)
    rot1 = wrap(math.atan2(dy, dx) - prev[2]) if trans > 1e-9 else 0.0
    if abs(rot1) > math.pi / 2:            # moving backwards (pushed): rotate the other way
        rot1, trans = wrap(rot1 + math.pi), -trans
    rot2 = wrap(cur[2] - prev[2] - rot1)
    return rot1, trans, rot2


def wrap(a):
    """Wrap an angle (or array of angles) to [−π, π)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


class Odometry:
    """Integrates noisy motion increments into an odometry pose.

    ``alphas`` = (α1, α2, α3, α4); ``rng`` draws the noise, so the drift is reproducible from
    the environment's seed.
    """

    def __init__(self, alphas=(0.0, 0.0, 0.0, 0.0), rng: np.random.Generator | None = None):
        alphas = tuple(float(a) for a in alphas)
        if len(alphas) != 4 or any(a < 0 or not math.isfinite(a) for a in alphas):
            raise ValueError(f"odometry field 'odom_noise' must be 4 non-negative numbers "
                             f"(α1, α2, α3, α4), got {alphas!r}")
        self.alphas = alphas
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.pose = np.zeros(3)

    def reset(self, pose) -> None:
        """Start integrating from ``pose`` (a reset places the robot at a known pose)."""
        self.pose = np.array(pose, dtype=np.float64)

    def update(self, prev_true: np.ndarray, cur_true: np.ndarray) -> np.ndarray:
        """Add the noisy version of the true motion ``prev_true → cur_true``; returns the new
        odometry pose."""
        rot1, trans, rot2 = decompose(prev_true, cur_true)
        a1, a2, a3, a4 = self.alphas
        if a1 or a2 or a3 or a4:
            n1, n2, n3 = self.rng.standard_normal(3).tolist()
            rot1, trans, rot2 = (rot1 + n1 * math.sqrt(a1 * rot1 ** 2 + a2 * trans ** 2),
                                 trans + n2 * math.sqrt(a3 * trans ** 2 + a4 * (rot1 ** 2 + rot2 ** 2)),
                                 rot2 + n3 * math.sqrt(a1 * rot2 ** 2 + a2 * trans ** 2))
        x, y, th = self.pose
        x += trans * math.cos(th + rot1)
        y += trans * math.sin(th + rot1)
        self.pose = np.array([x, y, wrap(th + rot1 + rot2)])
        return self.pose
