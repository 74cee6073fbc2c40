"""The two engines the RBPF runs on: ``"fast"`` (compiled kernels and fixed-point maps, the
default) and ``"reference"`` (the plain float64 numpy/scipy functions of
:mod:`slamnav.slam.reference`).

Both offer the same operations, one per step of :meth:`slamnav.slam.RBPF._process`:
``maps`` (the particles' maps), ``sample_motion`` (predict), ``motion_prior`` / ``field`` /
``scorer`` (match: the scorer's ``climb``), the scorer's ``propose`` (propose and weigh),
``selective_resample`` and ``integrate``. They make the same random draws in the same order.
The fast engine stores log-odds in int16 units of 0.001 and mean hit points in int8 steps
of 1/254 cell, and computes endpoints in float32; from the same state the two agree within
the bounds that storage implies (``tests/test_slam_reference.py`` states and holds them),
and along a drive both filters track the robot alike (``tests/test_slam_engines.py``).
"""

from __future__ import annotations

from slamnav.slam import reference as ref
from slamnav.slam.grid import OccupancyMaps, logit, to_units
from slamnav.slam.motion import GaussianPrior, linearised_motion, sample_motion
from slamnav.slam.resampling import selective_resample
from slamnav.slam.scanmatch import ScanScorer, field_from_maps


class FastEngine:
    """The compiled engine (:mod:`slamnav.slam.fast`) on fixed-point maps
    (:class:`slamnav.slam.grid.OccupancyMaps`)."""

    name = "fast"

    @staticmethod
    def maps(geometry, n_maps, sensor, occupied_threshold=0.5):
        """The maps mark, per block, the cells above ``occupied_threshold`` (a probability:
        the matcher's), so the likelihood field reads only those."""
        return OccupancyMaps(geometry, n_maps, sensor, to_units(float(logit(occupied_threshold))))

    @staticmethod
    def sample_motion(poses, odom_prev, odom_cur, alphas, rng):
        """The motion model has no kernel (numpy over all particles is fast): the reference's."""
        return sample_motion(poses, odom_prev, odom_cur, alphas, rng)

    @staticmethod
    def motion_prior(poses, odom_prev, odom_cur, alphas, min_std):
        """The reference's Gaussian, its 3 × 3 inverses by the compiled adjugate."""
        return GaussianPrior(*linearised_motion(poses, odom_prev, odom_cur, alphas, min_std=min_std))

    @staticmethod
    def field(maps, occupied_threshold, window, factor, cap):
        """``occupied_threshold`` is a probability (the cells above it are matched)."""
        return field_from_maps(maps, to_units(float(logit(occupied_threshold))), window, factor, cap)

    @staticmethod
    def scorer(field, bx, by, model, prior=None):
        return ScanScorer(field, bx, by, model, prior)

    @staticmethod
    def selective_resample(log_w, threshold, rng, method):
        return selective_resample(log_w, threshold, rng, method)

    @staticmethod
    def integrate(maps, poses, scan):
        maps.integrate(poses, scan)


class ReferenceEngine:
    """The readable engine: every operation is a function or class of
    :mod:`slamnav.slam.reference` (follow a step there, and only there)."""

    name = "reference"
    sample_motion = staticmethod(ref.sample_motion)
    motion_prior = staticmethod(ref.linearised_motion)
    scorer = ref.ScanObjective
    selective_resample = staticmethod(ref.selective_resample)
    integrate = staticmethod(ref.integrate_scans)

    @staticmethod
    def maps(geometry, n_maps, sensor, occupied_threshold=0.5):
        """:class:`slamnav.slam.reference.Maps` (``occupied_threshold`` is the fast maps' block
        counting, which the reference does not do)."""
        return ref.Maps(geometry, n_maps, sensor)

    @staticmethod
    def field(maps, occupied_threshold, window, factor, cap):
        """``occupied_threshold`` is a probability (the cells above it are matched)."""
        return ref.likelihood_fields(maps, float(logit(occupied_threshold)), window, factor, cap)


ENGINES = {"fast": FastEngine, "reference": ReferenceEngine}
