"""The fast engine: compiled (numba) kernels behind the matcher and the map update.

Each kernel names the function of :mod:`slamnav.slam.reference` it computes, and
``tests/test_slam_reference.py`` holds it to that. The reference works in float64 on float
maps; the kernels keep the maps in fixed point (int16 log-odds in units of 0.001, int8 mean
hit offsets in 1/254 cell, a padding ring; :mod:`slamnav.slam.grid`) and score in float32, so
they agree to the bounds that implies (stated in the test's docstring):

* the map update (:mod:`.mapupdate` = :func:`reference.integrate_scan`): the same cells, the
  same log-odds at the default increments (whole units), the mean hit points within 2.5/254
  cell;
* the field's pooling, nearest-cell transform and lookup (:mod:`.field` =
  :func:`reference.likelihood_fields` / :func:`reference.distance_sq`): from the same map,
  the same nearest cell, distances to float32 rounding;
* the climber's rule given the same objective (:func:`.score.climb_kernel` =
  :func:`reference.hill_climb`): exact;
* the scan score (:func:`.score.scan_score_kernel` = :func:`reference.scan_log_likelihood`)
  reads the beam term log(exp(−d²/2σ²) + ε) from a table (error ≤ 1.2e-7 a beam) on float32
  distances; the motion prior's 3 × 3 inverses come from the adjugate
  (:func:`.score.gaussian_precision_kernel`); the proposal (:func:`.score.proposal_kernel` =
  :func:`reference.improved_proposal`) sums and factors its 3 × 3 covariance by hand.

The kernels take their many arguments packed in the named tuples of :mod:`.args`.
"""
