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
