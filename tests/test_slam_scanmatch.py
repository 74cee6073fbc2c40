"""Scan matcher and improved proposal (Appendix B): the Gaussian proposal of eq. B.3–B.5
recovers a known likelihood's mean and covariance; hill climbing finds a known optimum; the
likelihood field measures to mean hit points and keeps particles apart; a perturbed pose is
matched back in a known-pose map of env2."""

import math

import numpy as np
import pytest

from slamnav.sim import load_layout
from slamnav.slam.grid import GridGeometry, OccupancyMaps, SensorModel, prepare_scan, to_units, logit
from slamnav.slam.motion import wrap
from slamnav.slam.scanmatch import (BeamModel, field_from_maps, field_from_occupancy, gaussian_proposal,
                                    hill_climb, proposal_offsets, scan_loglik)


def grid_samples(center, half_widths, points):
    axes = [np.linspace(c - h, c + h, points) for c, h in zip(center, half_widths)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(1, -1, 3)


@pytest.mark.parametrize("theta", [0.1, math.pi - 0.01])
def test_proposal_recovers_mean_and_covariance_of_a_gaussian_likelihood(theta):
    """p(z | m, x_j) = N(x_j; μ*, Σ*) on a grid of K = 15³ poses around a point near μ*:
    eq. B.4–B.5 give back μ* and Σ*, and η·ΔV ≈ ∫ p = 1. Near θ = π the grid straddles ±π."""
    mu = np.array([0.3, -0.2, theta])
    A = np.array([[0.02, 0.0, 0.0], [0.008, 0.015, 0.0], [0.01, -0.004, 0.03]])
    cov = A @ A.T
    std = np.sqrt(np.diag(cov))
    center = mu + np.array([0.004, -0.003, 0.005])
    samples = grid_samples(center, 5 * std, 15)
    d = samples[0] - mu
    d[:, 2] = wrap(d[:, 2])
    logp = -0.5 * np.einsum("ki,ij,kj->k", d, np.linalg.inv(cov), d) - 0.5 * np.log(np.linalg.det(2 * np.pi * cov))
    samples[0, :, 2] = wrap(samples[0, :, 2])
    m, S, log_eta = gaussian_proposal(samples, logp[None])
    np.testing.assert_allclose(m[0, :2], mu[:2], atol=1e-6)
    assert abs(wrap(m[0, 2] - mu[2])) < 1e-6
    np.testing.assert_allclose(S[0], cov, rtol=1e-3, atol=1e-9)
    dv = np.prod(2 * 5 * std / 14)
    assert math.exp(log_eta[0]) * dv == pytest.approx(1.0, rel=1e-3)


def test_proposal_offsets_are_a_centred_grid():
    off = proposal_offsets(3, 0.01, 0.005)
    assert off.shape == (27, 3)
    np.testing.assert_array_equal(off[0], 0.0)
    np.testing.assert_allclose(off.mean(axis=0), 0.0, atol=1e-15)
    assert set(np.round(off[:, 0], 6)) == {-0.01, 0.0, 0.01}


def test_hill_climb_finds_a_known_optimum_for_every_particle():
    target = np.array([[0.031, -0.017, 0.022], [-0.06, 0.04, -0.08]])
    weights = np.array([1.0, 1.0, 4.0])

    def score(cand, rows):
        return -np.sum(weights * (cand - target[rows][:, None, :]) ** 2, axis=-1)

    peaks, best = hill_climb(score, np.zeros((2, 3)), 0.05, 0.05, iterations=10)
    np.testing.assert_allclose(peaks, target, atol=2e-4)
    assert np.all(best > -1e-6)


GEOM = GridGeometry((0.0, 0.0, 1.0, 1.0), 0.1)


def test_field_measures_to_the_mean_hit_point_not_the_cell_centre():
    maps = OccupancyMaps(GEOM, 2)
    maps.units()[0, 5, 5] = 1000                         # one occupied cell, centre (0.55, 0.55)
    maps.offsets()[0, 5, 5] = (127, -127)                # its hits at (+0.5, −0.5) cell: (0.6, 0.5)
    f = field_from_maps(maps, to_units(float(logit(0.65))), (0, 10, 0, 10), factor=1, cap=0.5)
    d = f.distance(np.array([[0.6, 0.8, 0.1]]), np.array([[0.5, 0.5, 0.5]]), np.array([0]))
    np.testing.assert_allclose(d[0], [0.0, 0.2, 0.5], atol=1e-3)   # exact to (0.6, 0.5); capped
    # map 1 is empty: its particle sees nothing, even next to map 0's obstacle
    d1 = f.distance(np.array([[0.6]]), np.array([[0.5]]), np.array([1]))
    assert d1[0, 0] == pytest.approx(0.5)


def test_pooled_field_uses_the_mean_of_its_cells_hit_points():
    maps = OccupancyMaps(GEOM, 1)
    maps.units()[0, 2, 2] = maps.units()[0, 3, 3] = 1000   # centres (0.25, 0.25) and (0.35, 0.35)
    f = field_from_maps(maps, 619, (0, 10, 0, 10), factor=2, cap=0.5)
    # one 0.2 m field cell holds both: its hit point is their mean (0.3, 0.3)
    assert f.distance(np.array([[0.3]]), np.array([[0.3]]), np.array([0]))[0, 0] == pytest.approx(0.0, abs=1e-5)


def test_known_occupancy_field_and_likelihood():
    occ = np.zeros((10, 10), dtype=bool)
    occ[:, 7] = True                                     # a wall at x = 0.75
    f = field_from_occupancy(occ, GEOM, cap=0.3)
    d = f.distance(np.array([[0.75, 0.65, 0.45, 0.0]]), np.array([[0.55, 0.55, 0.55, 0.55]]), np.array([0]))
    np.testing.assert_allclose(d[0], [0.0, 0.1, 0.3, 0.3], atol=1e-5)
    # log p(z | x) of one beam ending on the wall from x = 0.35: g·log(e^0 + ε)
    model = BeamModel(sigma=0.05, gain=0.5, epsilon=0.1, hit_distance=0.1)
    ll, hits = scan_loglik(f, np.array([[[0.35, 0.55, 0.0]]]), np.array([0.4], np.float32),
                           np.array([0.0], np.float32), np.array([0]), model, count_hits=True)
    assert ll[0, 0] == pytest.approx(0.5 * math.log(1.1), rel=1e-5)
    assert hits[0, 0] == 1


def test_matcher_recovers_a_perturbed_pose_in_a_known_pose_map():
    """Map env2 from six exact scans at known poses along a short drive, then start the
    matcher 4 cm / 3 cm / 0.05 rad off the true pose of a new scan: it climbs back to within
    1 cm and 0.01 rad (the start is 5 cm and 2.9° off)."""
    layout = load_layout("env2")
    g = GridGeometry(layout.bounds, 0.05)
    maps = OccupancyMaps(g, 1, SensorModel())
    angles = np.linspace(-math.pi / 2, math.pi / 2, 180)
    for pose in ([0.0, -2.3, 1.57], [0.0, -2.2, 1.6], [0.03, -2.1, 1.5], [0.0, -2.0, 1.6],
                 [0.1, -1.9, 1.4], [0.1, -1.8, 1.3]):
        r = layout.cast(*pose, angles, 2.0)
        maps.integrate(np.array([pose]), prepare_scan(r, angles, maps.sensor, 0.05))
    truth = np.array([0.05, -2.1, 1.45])
    r = layout.cast(*truth, angles, 2.0)
    hit = np.flatnonzero(np.isfinite(r))[::2]
    bx = (r[hit] * np.cos(angles[hit])).astype(np.float32)
    by = (r[hit] * np.sin(angles[hit])).astype(np.float32)
    field = field_from_maps(maps, 0, (0, g.ny, 0, g.nx), factor=1, cap=0.2)    # matcher threshold p > 0.5
    model = BeamModel()
    start = truth + np.array([0.04, -0.03, 0.05])
    peak, _ = hill_climb(lambda c, rows: scan_loglik(field, c, bx, by, rows, model), start[None], 0.05, 0.05, 6)
    assert np.hypot(*(peak[0, :2] - truth[:2])) < 0.01
    assert abs(wrap(peak[0, 2] - truth[2])) < 0.01


# -- the compiled scorer, climber and field transform -----------------------------------------
from slamnav.slam.fast import field as kernels
from slamnav.slam.motion import GaussianPrior
from slamnav.slam.scanmatch import ScanScorer, beam_term_table


def random_maps(seed=0, n=4, res=0.05):
    """``n`` maps of env2's walls at slightly different offsets, with random hit offsets."""
    rng = np.random.default_rng(seed)
    layout = load_layout("env2")
    g = GridGeometry(layout.bounds, res)
    maps = OccupancyMaps(g, n, SensorModel())
    occ = layout.occupancy_raster(res)
    for k in range(n):
        shifted = np.roll(occ, shift=(k % 2, k // 2), axis=(0, 1))
        maps.units()[k][shifted] = 1000
        maps.offsets()[k][...] = rng.integers(-127, 128, maps.offsets()[k].shape)
    return layout, g, maps


def scan_endpoints(layout, pose):
    """Every second return of the 180-beam, 2 m scan from ``pose``, robot frame, float32."""
    angles = np.linspace(-math.pi / 2, math.pi / 2, 180)
    r = layout.cast(*pose, angles, 2.0)
    hit = np.flatnonzero(np.isfinite(r))[::2]
    return (r[hit] * np.cos(angles[hit])).astype(np.float32), (r[hit] * np.sin(angles[hit])).astype(np.float32)


def test_beam_term_table_is_within_its_error_bound():
    sigma, eps, cap = 0.05, 0.05, 0.2
    table, scale = beam_term_table(sigma, eps, cap)
    d2 = np.random.default_rng(1).uniform(0, cap * cap, 20000)
    t = d2 * scale
    k = t.astype(int)
    approx = table[k] + (t - k) * (table[k + 1] - table[k])
    exact = np.log(np.exp(-d2 / (2 * sigma ** 2)) + eps)
    assert np.max(np.abs(approx - exact)) <= 1.2e-7
    assert table[-1] == table[-2] == pytest.approx(math.log(math.exp(-8.0) + eps))


def test_compiled_score_matches_the_formula_with_and_without_the_motion_prior():
    layout, g, maps = random_maps()
    field = field_from_maps(maps, 0, (0, g.ny, 0, g.nx), factor=1, cap=0.2)
    rng = np.random.default_rng(2)
    bx = rng.uniform(0.2, 2.0, 60).astype(np.float32)
    by = rng.uniform(-1.0, 1.0, 60).astype(np.float32)
    poses = np.stack([rng.uniform(-0.5, 0.5, (4, 9)), rng.uniform(-2, 2, (4, 9)),
                      rng.uniform(-3, 3, (4, 9))], axis=-1)
    rows = np.array([2, 0, 3, 1])
    model = BeamModel(sigma=0.05, gain=0.3, epsilon=0.05, hit_distance=0.1)
    p32 = poses.astype(np.float32)
    c, s = np.cos(p32[..., 2:3]), np.sin(p32[..., 2:3])
    d2 = field.distance_sq(p32[..., 0:1] + c * bx - s * by, p32[..., 1:2] + s * bx + c * by, rows).astype(np.float64)
    expect = model.gain * np.sum(np.log(np.exp(-d2 / (2 * model.sigma ** 2)) + model.epsilon), axis=-1)
    got, hits = ScanScorer(field, bx, by, model)(poses, rows, count_hits=True)
    np.testing.assert_allclose(got, expect, atol=1e-5)
    np.testing.assert_array_equal(hits, np.count_nonzero(d2 < np.float32(0.1 ** 2), axis=-1))
    assert np.ptp(got) > 1.0                       # the poses are told apart
    mean = rng.normal(0, 0.3, (4, 3))
    A = rng.normal(0, 0.05, (4, 3, 3))
    prior = GaussianPrior(mean, A @ A.transpose(0, 2, 1) + 1e-3 * np.eye(3))
    with_prior = ScanScorer(field, bx, by, model, prior)(poses, rows)
    np.testing.assert_allclose(with_prior, got + prior.logpdf(poses, rows), rtol=1e-12, atol=1e-9)


def test_compiled_climb_follows_the_reference_hill_climb_exactly():
    """ScanScorer.climb is hill_climb's rule: given the same objective, the same peaks and
    scores, bit for bit; and the hit count is the peak's."""
    layout, g, maps = random_maps(3, n=3)
    field = field_from_maps(maps, 0, (0, g.ny, 0, g.nx), factor=1, cap=0.2)
    truth = np.array([0.05, -2.1, 1.45])
    bx, by = scan_endpoints(layout, truth)
    rng = np.random.default_rng(4)
    start = truth + rng.normal(0, [0.04, 0.04, 0.05], (3, 3))
    prior = GaussianPrior(start + rng.normal(0, 0.01, (3, 3)), np.tile(np.diag([4e-4, 4e-4, 1e-3]), (3, 1, 1)))
    for pr in (None, prior):
        scorer = ScanScorer(field, bx, by, BeamModel(), pr)
        ref_peaks, ref_best = hill_climb(scorer, start, 0.05, 0.05, 5)
        peaks, best, hits = scorer.climb(start, 0.05, 0.05, 5)
        np.testing.assert_array_equal(peaks, ref_peaks)
        np.testing.assert_array_equal(best, ref_best)
        _, h = scorer(peaks[:, None, :], np.arange(3), count_hits=True)
        np.testing.assert_array_equal(hits, h[:, 0])
        assert np.all(best >= scorer(start[:, None, :], np.arange(3))[:, 0])


def brute_nearest(occ, reach):
    """For every cell, the squared distance to the nearest occupied cell centre (inf beyond reach)."""
    rr, cc = np.nonzero(occ)
    ii, jj = np.indices(occ.shape)
    if rr.size == 0:
        return np.full(occ.shape, np.inf)
    d2 = (ii[..., None] - rr) ** 2 + (jj[..., None] - cc) ** 2
    best = d2.min(axis=-1).astype(float)
    best[best > reach * reach] = np.inf
    return best


@pytest.mark.parametrize("seed", range(4))
def test_nearest_label_transform_is_exact_within_reach_and_per_map(seed):
    rng = np.random.default_rng(seed)
    n, H, W, gap, reach = 3, 17, 23, 4, 6
    HS = H + gap
    occ = rng.random((n, H, W)) < [[[0.02]], [[0.1]], [[0.0]]]      # map 2 empty
    lab = np.zeros((n * HS, W), dtype=np.int32)
    where = np.zeros((n * H * W + 1, 2), dtype=int)
    L = 0
    for k in range(n):
        for r, c in zip(*np.nonzero(occ[k])):
            L += 1
            lab[k * HS + r, c] = L
            where[L] = (r, c)
    kernels.nearest_label_kernel(lab, n, H, HS, reach)
    for k in range(n):
        block = lab[k * HS:k * HS + H]
        expect = brute_nearest(occ[k], reach)
        ii, jj = np.indices((H, W))
        got = np.where(block > 0, (ii - where[block, 0]) ** 2 + (jj - where[block, 1]) ** 2, np.inf)
        np.testing.assert_array_equal(got, expect)
        # every label found belongs to this map
        labels = np.unique(block[block > 0])
        assert np.all((labels >= 1) & occ[k][where[labels, 0], where[labels, 1]])
        assert np.all(lab[k * HS + H:(k + 1) * HS] == 0)


@pytest.mark.parametrize("with_prior", [False, True])
def test_compiled_proposal_matches_the_reference_gaussian_and_draw(with_prior):
    """ScanScorer.propose = gaussian_proposal + sample_gaussian on likelihood × prior, and the
    weight increment is log mean_j p(z | m, x_j) (eq. B.6, k = 1/K)."""
    from slamnav.slam.scanmatch import sample_gaussian
    layout, g, maps = random_maps(5, n=4)
    field = field_from_maps(maps, 0, (0, g.ny, 0, g.nx), factor=1, cap=0.2)
    truth = np.array([0.0, -2.0, math.pi - 0.002])            # samples straddle ±π
    bx, by = scan_endpoints(layout, truth)
    rng = np.random.default_rng(6)
    peaks = truth + rng.normal(0, [0.01, 0.01, 0.002], (4, 3))
    prior = GaussianPrior(peaks + 0.005, np.tile(np.diag([1e-4, 1e-4, 4e-4]), (4, 1, 1))) if with_prior else None
    scorer = ScanScorer(field, bx, by, BeamModel(), prior)
    offsets = proposal_offsets(3, 0.01, 0.005)
    rows = np.array([0, 2, 3])
    z = rng.standard_normal((3, 3))
    new, log_inc = scorer.propose(peaks, rows, offsets, z)
    samples = peaks[rows, None, :] + offsets[None]
    loglik = ScanScorer(field, bx, by, BeamModel())(samples, rows)
    logp = loglik + (prior.logpdf(samples, rows) if with_prior else 0.0)
    mu, sigma, _ = gaussian_proposal(samples, logp)

    class Fixed:                                              # hands sample_gaussian the same z
        def standard_normal(self, shape):
            return z
    expect = sample_gaussian(mu, sigma, Fixed())
    np.testing.assert_allclose(new[:, :2], expect[:, :2], atol=1e-10)
    assert np.all(np.abs(wrap(new[:, 2] - expect[:, 2])) < 1e-10)
    top = loglik.max(axis=1)
    np.testing.assert_allclose(log_inc, top + np.log(np.mean(np.exp(loglik - top[:, None]), axis=1)), rtol=1e-12)


def test_gaussian_prior_inverts_its_covariances_and_refuses_a_singular_one():
    rng = np.random.default_rng(7)
    A = rng.normal(0, 0.1, (5, 3, 3))
    cov = A @ A.transpose(0, 2, 1) + 1e-4 * np.eye(3)
    prior = GaussianPrior(np.zeros((5, 3)), cov)
    np.testing.assert_allclose(prior.precision, np.linalg.inv(cov), rtol=1e-9)
    np.testing.assert_allclose(prior.norm, -0.5 * (np.linalg.slogdet(cov)[1] + 3 * np.log(2 * np.pi)), rtol=1e-12)
    with pytest.raises(ValueError, match="positive definite"):
        GaussianPrior(np.zeros((1, 3)), np.diag([1.0, 1.0, 0.0])[None])


def test_endpoint_extent_is_the_array_forms_min_and_max_exactly():
    """The matching window's extent (RBPF._field_window) from the compiled pass equals the
    min and max of the endpoint arrays x = px + c·bx − s·by, y = py + s·bx + c·by, exactly."""
    rng = np.random.default_rng(11)
    for n, m in ((1, 3), (30, 90), (7, 180)):
        poses = np.column_stack([rng.uniform(-3, 3, (n, 2)), rng.uniform(-4, 4, n)])
        bx, by = (rng.uniform(-2, 2, m).astype(np.float32) for _ in range(2))
        c, s = np.cos(poses[:, 2:3]), np.sin(poses[:, 2:3])
        x = poses[:, 0:1] + c * bx - s * by
        y = poses[:, 1:2] + s * bx + c * by
        got = kernels.endpoint_extent_kernel(poses[:, 0], poses[:, 1], np.cos(poses[:, 2]), np.sin(poses[:, 2]), bx, by)
        assert got == (x.min(), x.max(), y.min(), y.max())
