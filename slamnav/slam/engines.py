"""The two engines the RBPF runs on: ``"fast"`` (compiled kernels, the default) and
``"reference"`` (the plain numpy/scipy functions of :mod:`slamnav.slam.reference`).

Both offer the same six operations, one per step of :meth:`slamnav.slam.RBPF._process`:
``sample_motion`` (predict), ``motion_prior`` / ``field`` / ``scorer`` (match: the scorer's
``climb``), the scorer's ``propose`` (propose and weigh), ``selective_resample`` and
``integrate``. They make the same random draws in the same order, so on the same inputs the
two filters agree: bit for bit in the map update, the motion samples and the field, to the
beam-term table's error (≤ 1.2e-7 a beam) in scores and weights (``tests/test_slam_engines.py``).
"""

from __future__ import annotations

import numpy as np

from slamnav.slam import reference as ref
from slamnav.slam.motion import GaussianPrior, linearised_motion, sample_motion
from slamnav.slam.resampling import selective_resample
from slamnav.slam.scanmatch import ScanScorer, field_from_maps


class FastEngine:
    """The compiled engine (:mod:`slamnav.slam.fast`)."""

    name = "fast"

    @staticmethod
    def sample_motion(poses, odom_prev, odom_cur, alphas, rng):
        """The motion model has no kernel (numpy over all particles is fast): the reference's."""
        return sample_motion(poses, odom_prev, odom_cur, alphas, rng)

    @staticmethod
    def motion_prior(poses, odom_prev, odom_cur, alphas, min_std):
        """The reference's Gaussian, its 3 × 3 inverses by the compiled adjugate."""
        return GaussianPrior(*linearised_motion(poses, odom_prev, odom_cur, alphas, min_std=min_std))

    @staticmethod
    def field(maps, occupied_units, window, factor, cap):
        return field_from_maps(maps, occupied_units, window, factor, cap)

    @staticmethod
    def scorer(field, bx, by, model, prior=None):
        return ScanScorer(field, bx, by, model, prior)

    @staticmethod
    def selective_resample(log_w, threshold, rng, method):
        return selective_resample(log_w, threshold, rng, method)

    @staticmethod
    def integrate(maps, poses, scan):
        maps.integrate(poses, scan)


class ReferenceScorer:
    """The matcher's objective on the reference functions: the same calls as
    :class:`slamnav.slam.scanmatch.ScanScorer` (score, ``climb``, ``propose``). ``prior`` is
    (mean (N, 3), cov (N, 3, 3)) or None."""

    def __init__(self, field: ref.Field, bx, by, model, prior=None):
        self.field, self.model, self.prior = field, model, prior
        self.bx = np.asarray(bx, dtype=np.float32).reshape(-1)
        self.by = np.asarray(by, dtype=np.float32).reshape(-1)

    def loglik(self, poses, rows):
        return ref.scan_log_likelihood(self.field, poses, rows, self.bx, self.by, self.model)[0]

    def log_prior(self, poses, rows):
        mean, cov = self.prior
        return ref.gaussian_log_density(poses, mean[rows], cov[rows])

    def __call__(self, poses, rows, count_hits: bool = False):
        rows = np.asarray(rows).reshape(-1)
        ll, hits = ref.scan_log_likelihood(self.field, poses, rows, self.bx, self.by, self.model)
        score = ll if self.prior is None else ll + self.log_prior(poses, rows)
        return (score, hits) if count_hits else score

    def climb(self, poses, step_xy, step_theta, iterations, max_rounds: int = 60):
        peaks, best = ref.hill_climb(self, poses, step_xy, step_theta, iterations, max_rounds)
        _, hits = self(peaks[:, None, :], np.arange(len(peaks)), count_hits=True)
        return peaks, best, hits[:, 0]

    def propose(self, peaks, rows, offsets, z):
        return ref.improved_proposal(self.loglik, None if self.prior is None else self.log_prior,
                                     np.asarray(peaks), np.asarray(rows), offsets, z)


class ReferenceEngine:
    """The readable engine (:mod:`slamnav.slam.reference`)."""

    name = "reference"

    @staticmethod
    def sample_motion(poses, odom_prev, odom_cur, alphas, rng):
        return ref.sample_motion(poses, odom_prev, odom_cur, alphas, rng)

    @staticmethod
    def motion_prior(poses, odom_prev, odom_cur, alphas, min_std):
        return ref.linearised_motion(poses, odom_prev, odom_cur, alphas, min_std=min_std)

    @staticmethod
    def field(maps, occupied_units, window, factor, cap):
        return ref.likelihood_fields(maps, occupied_units, window, factor, cap)

    @staticmethod
    def scorer(field, bx, by, model, prior=None):
        return ReferenceScorer(field, bx, by, model, prior)

    @staticmethod
    def selective_resample(log_w, threshold, rng, method):
        return ref.selective_resample(log_w, threshold, rng, method)

    @staticmethod
    def integrate(maps, poses, scan):
        ref.integrate_scans(maps, poses, scan)


ENGINES = {"fast": FastEngine, "reference": ReferenceEngine}
