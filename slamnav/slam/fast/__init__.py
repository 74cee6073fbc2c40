"""The fast engine: compiled (numba) kernels behind the matcher and the map update.

Each kernel names the function of :mod:`slamnav.slam.reference` it must equal, and
``tests/test_slam_reference.py`` holds it to that:

* exact (bit for bit): the map update (:mod:`.mapupdate` = :func:`reference.integrate_scan`),
  the field's pooling and nearest-cell transform and its lookup (:mod:`.field` =
  :func:`reference.likelihood_fields` / :func:`reference.distance_sq`), the climber's rule
  given the same objective (:func:`.score.climb_kernel` = :func:`reference.hill_climb`);
* to a stated tolerance: the scan score (:func:`.score.scan_score_kernel` =
  :func:`reference.scan_log_likelihood`) reads the beam term log(exp(−d²/2σ²) + ε) from a
  table (error ≤ 1.2e-7 a beam) and sums the beams in order; the motion prior's 3 × 3
  inverses come from the adjugate (:func:`.score.gaussian_precision_kernel`); the proposal
  (:func:`.score.proposal_kernel` = :func:`reference.improved_proposal`) sums and factors
  its 3 × 3 covariance by hand.

The kernels take their many arguments packed in the named tuples of :mod:`.args`.
"""
