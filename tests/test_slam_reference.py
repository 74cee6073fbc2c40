"""The fast engine (numba kernels, slamnav.slam.fast) against the reference engine
(slamnav.slam.reference), step by step: the same inputs, no formula re-derived here.

The reference keeps float64 log-odds and mean hit points; the fast engine stores them in fixed
point and computes endpoints in float32. The bounds that storage implies, held below:

* log-odds: int16 units of 0.001. The increments l_occ, l_free are rounded to whole units
  once (to_units), so after k updates a cell is off by at most k·(|l_occ − q(l_occ)| +
  |l_free − q(l_free)|) — zero at the defaults (0.85 and −0.4 are whole units), where the
  two maps hold the same log-odds to float64 round-off (LOGODDS_TOL);
* mean hit points: int8 steps of 1/254 cell. A first hit stores the rounded offset
  (error ≤ ½ step); each later hit h ← h + ¼(e − h) adds the rounding of the new endpoint
  (¼ · ½ step) and of the increment (½ step) to ¾ of the error before, so the error stays
  below (⅛ + ½)/(1 − ¾) = 2.5 steps: OFFSET_BOUND = 2.5/254 cell;
* field, scores and proposal, from the same map: the fast engine's float32 endpoints and hit
  points (≤ 1e-6 m off for coordinates within 8 m) move d² by ≤ 2·cap·1e-6, which moves a
  beam term log(exp(−d²/2σ²) + ε) by ≤ d²-error/2σ², plus the beam-term table's 1.2e-7:
  BEAM_TERM_TOL a beam, gain·B·BEAM_TERM_TOL a pose.
The motion model and the resamplers have no kernel: both engines run the same functions."""


import math

import numpy as np
import pytest

from slamnav.sim import load_layout
from slamnav.slam import reference as ref
from slamnav.slam.grid import (LOGODDS_UNIT, OFFSET_SCALE, GridGeometry, OccupancyMaps, SensorModel, prepare_scan,
                               to_units)
from slamnav.slam.motion import GaussianPrior, linearised_motion, sample_motion
from slamnav.slam.resampling import RESAMPLERS, effective_sample_size, normalize_log_weights, selective_resample
from slamnav.slam.scanmatch import BeamModel, ScanScorer, beam_term_table, field_from_maps

ANGLES = np.linspace(-math.pi / 2, math.pi / 2, 180)
ALPHAS = (0.05, 0.02, 0.05, 0.02)
CAP = 0.2                      # the filter's field cap at its defaults: max(3σ, hit distance) + one cell
LOGODDS_TOL = 1e-9             # float64 round-off of sums of 0.85 and −0.4 (whole int16 units)
OFFSET_BOUND = 2.5 / OFFSET_SCALE
SIGMA = BeamModel().sigma
BEAM_TERM_TOL = 1.2e-7 + 2 * CAP * 1e-6 / (2 * SIGMA ** 2)


def mapped(res=0.05, n=4, scans=25, seed=0):
    """Two sets of ``n`` env2 maps, one built by the fast update and one by the reference,
    from the same random noisy scans (10 % dropouts) at random poses."""
    layout = load_layout("env2")
    g = GridGeometry(layout.bounds, res)
    fast, slow = OccupancyMaps(g, n, SensorModel()), ref.Maps(g, n, SensorModel())
    rng = np.random.default_rng(seed)
    for _ in range(scans):
        poses = np.column_stack([rng.uniform(-1.8, 1.8, n), rng.uniform(-2.8, 2.8, n), rng.uniform(-3, 3, n)])
        r = layout.cast(*poses[0], ANGLES, 2.0) + rng.normal(0, 0.01, ANGLES.size)
        r[rng.random(ANGLES.size) < 0.1] = np.inf
        scan = prepare_scan(r, ANGLES, fast.sensor, res)
        fast.integrate(poses, scan)
        ref.integrate_scans(slow, poses, scan)
    return layout, g, fast, slow


def test_motion_sampling_is_the_reference_one_and_keeps_its_draw_contract():
    """The motion model has no kernel: both engines run reference.sample_motion (and the
    linearised model of the motion prior). It draws exactly one standard_normal((N, 3)),
    columns δrot1, δtrans, δrot2: rebuilt from that draw by hand (through the reference's own
    increment, noise and composition), the samples are equal bit for bit."""
    from slamnav.slam.engines import FastEngine, ReferenceEngine
    assert sample_motion is ref.sample_motion and linearised_motion is ref.linearised_motion
    rng = np.random.default_rng(1)
    poses = rng.normal(0, 1, (30, 3))
    for prev, cur in (([0, 0, 0.1], [0.1, 0.05, 0.3]), ([1, 2, 3], [0.9, 2.0, -3.1]), ([0, 0, 0], [0, 0, 0.2])):
        a = FastEngine.sample_motion(poses, prev, cur, ALPHAS, np.random.default_rng(5))
        b = ReferenceEngine.sample_motion(poses, prev, cur, ALPHAS, np.random.default_rng(5))
        np.testing.assert_array_equal(a, b)
        z = np.random.default_rng(5).standard_normal((30, 3))
        r1, t, r2 = ref.odometry_increment(prev, cur)
        s1, st, s2 = ref.motion_noise_std(ALPHAS, r1, t, r2)
        np.testing.assert_array_equal(a, ref.apply_motion(poses, r1 + s1 * z[:, 0], t + st * z[:, 1], r2 + s2 * z[:, 2]))
    g1, g2 = np.random.default_rng(9), np.random.default_rng(9)
    ref.sample_motion(poses, [0, 0, 0], [0.1, 0, 0], ALPHAS, g1)
    g2.standard_normal((30, 3))
    assert g1.random() == g2.random()                     # nothing else was drawn


def as_reference(fast: OccupancyMaps) -> ref.Maps:
    """The reference maps holding exactly what the fixed-point maps hold."""
    out = ref.Maps(fast.geometry, fast.n_maps, fast.sensor)
    out.store[:] = fast.units() * LOGODDS_UNIT
    out.hit_offset[:] = fast.offsets() / OFFSET_SCALE
    return out


@pytest.mark.parametrize("res", [0.05, 0.01])
def test_map_update_agrees_within_the_fixed_point_bounds(res):
    _, _, fast, slow = mapped(res)
    np.testing.assert_array_equal(fast.units() != 0, slow.store != 0)              # the same cells observed
    assert np.max(np.abs(fast.units() * LOGODDS_UNIT - slow.store)) <= LOGODDS_TOL
    hit = np.any(fast.offsets() != 0, axis=-1) | np.any(slow.hit_offset != 0, axis=-1)
    err = np.abs(fast.offsets() / OFFSET_SCALE - slow.hit_offset)[hit]
    assert err.max() <= OFFSET_BOUND and hit.sum() > 300
    assert (slow.store > 0).sum() > 500 and (slow.store < 0).sum() > 5000     # walls and free space


def test_the_log_odds_bound_grows_with_the_rounding_of_the_increments():
    """l_occ = 0.8504 is stored as 850 units: after k hits a cell is off by ≤ k·0.0004."""
    layout = load_layout("env2")
    g = GridGeometry(layout.bounds, 0.05)
    sensor = SensorModel(l_occ=0.8504, l_max=30.0)
    fast, slow = OccupancyMaps(g, 1, sensor), ref.Maps(g, 1, sensor)
    pose = np.array([[0.0, -2.0, 1.5]])
    r = layout.cast(*pose[0], ANGLES, 2.0)
    scan = prepare_scan(r, ANGLES, sensor, 0.05)
    for k in range(1, 6):
        fast.integrate(pose, scan)
        ref.integrate_scans(slow, pose, scan)
        err = np.max(np.abs(fast.units() * LOGODDS_UNIT - slow.store))
        assert err <= k * abs(0.8504 - to_units(0.8504) * LOGODDS_UNIT) + LOGODDS_TOL
    assert err > 4 * 0.0004 - 1e-9                                  # the bound is reached


@pytest.mark.parametrize("res,factor", [(0.05, 1), (0.05, 2), (0.01, 5)])
def test_likelihood_field_distances_agree_with_edt(res, factor):
    """Distances from random points (in and off the window) to the nearest occupied cell's
    hit point, on the same map: the compiled field (the Felzenszwalb–Huttenlocher transform,
    float32) and the reference (scipy's distance_transform_edt, float64) agree to float32
    rounding."""
    _, g, fast, _ = mapped(res, scans=15)
    window = (3, g.ny - 7, 2, g.nx - 4)
    cap = CAP - 0.05 + factor * res
    f = field_from_maps(fast, 0, window, factor, cap)
    r = ref.likelihood_fields(as_reference(fast), 0.0, window, factor, cap)
    rng = np.random.default_rng(2)
    x = rng.uniform(-2.2, 2.2, (4, 5000)).astype(np.float32)
    y = rng.uniform(-3.2, 3.2, (4, 5000)).astype(np.float32)
    d_fast = f.distance_sq(x, y, np.arange(4))
    np.testing.assert_allclose(d_fast, ref.distance_sq(r, x, y, np.arange(4)), atol=2 * cap * 1e-6, rtol=0)
    assert 0.05 < np.mean(d_fast < np.float32(cap * cap)) < 0.95      # both near and capped points


def scorer_pair(seed=3, prior=False):
    layout, g, fast, _ = mapped(0.05, scans=20, seed=seed)
    window = (0, g.ny, 0, g.nx)
    f, r = field_from_maps(fast, 0, window, 1, CAP), ref.likelihood_fields(as_reference(fast), 0.0, window, 1, CAP)
    truth = np.array([0.05, -2.1, 1.45])
    hits = layout.cast(*truth, ANGLES, 2.0)
    keep = np.flatnonzero(np.isfinite(hits))[::2]
    bx = (hits[keep] * np.cos(ANGLES[keep])).astype(np.float32)
    by = (hits[keep] * np.sin(ANGLES[keep])).astype(np.float32)
    rng = np.random.default_rng(seed)
    starts = truth + rng.normal(0, [0.04, 0.04, 0.05], (4, 3))
    mean, cov = starts + rng.normal(0, 0.01, (4, 3)), np.tile(np.diag([4e-4, 4e-4, 1e-3]), (4, 1, 1))
    return f, r, bx, by, starts, (mean, cov) if prior else None


def test_scan_log_likelihood_agrees_to_the_stated_bound():
    f, r, bx, by, starts, _ = scorer_pair()
    model = BeamModel()
    rng = np.random.default_rng(4)
    poses = starts[:, None, :] + rng.normal(0, [0.05, 0.05, 0.05], (4, 20, 3))
    fast, fast_hits = ScanScorer(f, bx, by, model)(poses, np.arange(4), count_hits=True)
    slow, slow_hits = ref.scan_log_likelihood(r, poses, np.arange(4), bx, by, model)
    assert np.max(np.abs(fast - slow)) <= model.gain * len(bx) * BEAM_TERM_TOL
    np.testing.assert_array_equal(fast_hits, slow_hits)
    assert np.ptp(slow) > 1.0                                   # the poses are told apart
    table, _ = beam_term_table(model.sigma, model.epsilon, CAP)
    d2 = np.linspace(0, CAP * CAP, 10001)
    t = d2 * (4096 / CAP ** 2)
    k = np.minimum(t.astype(int), 4095)
    assert np.max(np.abs(table[k] + (t - k) * (table[k + 1] - table[k]) - ref.beam_term(d2, 0.05, 0.05))) <= 1.2e-7


@pytest.mark.parametrize("with_prior", [False, True])
def test_hill_climb_reaches_the_same_peaks(with_prior):
    """The compiled climber on the fast objective and the reference climber on the reference
    objective, from the same map: the same moves, so the same peaks (bit for bit unless two
    moves tie within the objectives' agreement), scores within the stated bound."""
    f, r, bx, by, starts, prior = scorer_pair(5, with_prior)
    model = BeamModel()
    fast = ScanScorer(f, bx, by, model, GaussianPrior(*prior) if prior else None)

    def objective(cand, rows):
        ll = ref.scan_log_likelihood(r, cand, rows, bx, by, model)[0]
        return ll + (ref.gaussian_log_density(cand, prior[0][rows], prior[1][rows]) if prior else 0.0)

    peaks, best, _ = fast.climb(starts, 0.05, 0.05, 5)
    ref_peaks, ref_best = ref.hill_climb(objective, starts, 0.05, 0.05, 5)
    np.testing.assert_array_equal(peaks, ref_peaks)
    np.testing.assert_allclose(best, ref_best, atol=model.gain * len(bx) * BEAM_TERM_TOL + 1e-9, rtol=0)
    assert np.all(ref_best > objective(starts[:, None, :], np.arange(4))[:, 0])     # it climbed


@pytest.mark.parametrize("with_prior", [False, True])
def test_proposal_gives_the_same_mean_cov_samples_and_weights(with_prior):
    f, r, bx, by, starts, prior = scorer_pair(6, with_prior)
    model = BeamModel()
    fast = ScanScorer(f, bx, by, model, GaussianPrior(*prior) if prior else None)
    offsets = ref.proposal_offsets(3, 0.01, 0.005)
    rows = np.array([0, 2, 3])
    z = np.random.default_rng(7).standard_normal((3, 3))
    new, log_inc = fast.propose(starts, rows, offsets, z)

    def loglik(x, rows_):
        return ref.scan_log_likelihood(r, x, rows_, bx, by, model)[0]

    def log_prior(x, rows_):
        return ref.gaussian_log_density(x, prior[0][rows_], prior[1][rows_])

    ref_new, ref_inc = ref.improved_proposal(loglik, log_prior if prior else None, starts, rows, offsets, z)
    np.testing.assert_allclose(new, ref_new, atol=1e-6, rtol=0)
    np.testing.assert_allclose(log_inc, ref_inc, atol=model.gain * len(bx) * BEAM_TERM_TOL, rtol=0)
    assert np.ptp(new[:, 0]) > 1e-4                              # the draws differ between particles


def test_both_engines_run_one_copy_of_the_weights_and_resamplers():
    """Step 5 has no kernel: the reference module's names are slamnav.slam.resampling's."""
    assert ref.normalize_log_weights is normalize_log_weights
    assert ref.effective_sample_size is effective_sample_size
    assert ref.selective_resample is selective_resample
    assert ref.systematic_resample is RESAMPLERS["systematic"]


def test_systematic_resample_stays_in_range_when_the_last_pointer_rounds_to_one():
    """u just below 1: (u + N − 1)/N rounds to exactly 1.0 for every N ≥ 2, which
    searchsorted(side="right") would map past the last particle."""
    class AlmostOne:
        def random(self):
            return float(np.nextafter(1.0, 0.0))
    for n in (2, 3, 30):
        idx = ref.systematic_resample(np.full(n, 1.0 / n), AlmostOne())
        assert idx.max() == n - 1 and idx.min() >= 0
        assert list(idx) == sorted(idx)
        assert selective_resample(np.log([1.0] + [1e-6] * (n - 1)), 1.0, AlmostOne())[0].max() == n - 1
