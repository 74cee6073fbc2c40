"""The odometry motion model ``p(x_t | x_{t−1}, u_t)``, vectorised over particles.

*Probabilistic Robotics* (Thrun, Burgard, Fox), §5.4, Table 5.6 ``sample_motion_model_odometry``;
the prediction step of the particle filters (thesis Algorithm 6, first loop; eq. 4.4).

The control ``u_t`` is the pair of odometry poses (x̄, ȳ, θ̄) → (x̄', ȳ', θ̄'), decomposed into
a rotation, a translation and a rotation:

    δrot1  = atan2(ȳ' − ȳ, x̄' − x̄) − θ̄,   δtrans = √((x̄' − x̄)² + (ȳ' − ȳ)²),
    δrot2  = θ̄' − θ̄ − δrot1.

(A translation shorter than 1e-9 m is a turn on the spot: δrot1 = 0. A motion whose first
rotation exceeds 90° is a backward move: δrot1 += π, δtrans = −δtrans.) Each particle draws
its own noisy version, zero-mean Gaussian with the variances

    σ²rot1  = α1·δrot1² + α2·δtrans²,
    σ²trans = α3·δtrans² + α4·(δrot1² + δrot2²),
    σ²rot2  = α1·δrot2² + α2·δtrans²,

(with one safeguard: in the variances, |δrot1| and |δrot2| are capped at the net turn
|δrot1 + δrot2|). Then it composes the noisy motion onto its pose:

    x' = x + δ̂trans·cos(θ + δ̂rot1),  y' = y + δ̂trans·sin(θ + δ̂rot1),  θ' = θ + δ̂rot1 + δ̂rot2.

Why the cap: on a turn on the spot the odometry slips a few centimetres (the α4 term), and
decomposing that slip plus the turn gives a large first rotation and an almost equal and
opposite second one — say +1.2 and −1.0 rad for a 0.2 rad turn. Table 5.6 would then draw
±0.4 rad of heading noise and ±0.3 m of translation noise for a robot that only pivoted,
scattering the particles beyond any scan match. Capped, the noise is that of the turn the
robot made; for ordinary motion (each rotation no larger than the net turn, or a straight
drive with both rotations near zero) nothing changes except for S-shaped increments.

These are the same α1…α4 as the simulator's odometry noise (:mod:`slamnav.sim.odometry`), so
a filter told the simulator's alphas has a correct motion model.

:func:`linearised_motion` is the same model linearised — a Gaussian N(x̄_t, Σ_t) around the
noise-free prediction with Σ_t = J·diag(σ²rot1, σ²trans, σ²rot2)·Jᵀ, J = ∂(x', y', θ')/∂(δrot1,
δtrans, δrot2) — used as the motion prior in the improved proposal (Appendix B).
"""

from __future__ import annotations

import numpy as np

from slamnav.slam.fast.score import gaussian_precision_kernel
from slamnav.slam.options import ALPHAS  # noqa: F401 (re-exported)
# The model itself is written once, in the reference module (no kernel: it is numpy over all
# particles at once, and both engines run it); this module re-exports it under the same names.
from slamnav.slam.reference import (apply_motion, linearised_motion, motion_noise_std,  # noqa: F401
                                    odometry_increment, sample_motion, wrap)


class GaussianPrior:
    """log N(x; mean_n, cov_n) for batches of poses, with the inverse and log-determinant of
    every covariance computed once. The heading difference is wrapped."""

    def __init__(self, mean: np.ndarray, cov: np.ndarray):
        self.mean = np.ascontiguousarray(mean, dtype=np.float64).reshape(-1, 3)
        cov = np.ascontiguousarray(cov, dtype=np.float64).reshape(-1, 3, 3)
        self.precision = np.empty_like(cov)
        self.norm = np.empty(len(cov))
        # 3 x 3 inverses and log-determinants by the adjugate, compiled (numpy's batched
        # LAPACK calls cost ~60 µs for 30 particles, most of it call overhead)
        if not gaussian_precision_kernel(cov, self.precision, self.norm):
            raise ValueError("motion covariance is not positive definite")

    def logpdf(self, x: np.ndarray, rows=None) -> np.ndarray:
        """log-density of poses ``x`` (n, K, 3) under the Gaussians ``rows`` (n,) (default:
        all, in order); returns (n, K)."""
        rows = slice(None) if rows is None else np.asarray(rows)
        d = np.asarray(x, dtype=np.float64) - self.mean[rows][:, None, :]
        d[..., 2] = wrap(d[..., 2])
        maha = np.einsum("nki,nij,nkj->nk", d, self.precision[rows], d)
        return self.norm[rows][:, None] - 0.5 * maha
