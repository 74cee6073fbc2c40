"""Odometry motion model (Probabilistic Robotics Table 5.6): exact composition without noise,
the α1…α4 noise levels, the turn-on-the-spot safeguard, and the linearised Gaussian."""

import math

import numpy as np
import pytest
from scipy.stats import multivariate_normal

from slamnav.slam.motion import GaussianPrior, apply_motion, linearised_motion, odometry_increment, sample_motion, wrap


def test_noise_free_motion_is_applied_in_each_particles_own_frame():
    """Odometry (0,0,0) → (1,0,π/2) is: no first turn, 1 m ahead, turn left 90°. A particle
    at (1, 2, π/2) therefore ends at (1, 3, π)."""
    rng = np.random.default_rng(0)
    out = sample_motion(np.array([[1.0, 2.0, math.pi / 2], [0.0, 0.0, 0.0]]),
                          np.zeros(3), np.array([1.0, 0.0, math.pi / 2]), (0, 0, 0, 0), rng)
    np.testing.assert_allclose(out[0, :2], [1.0, 3.0], atol=1e-12)
    assert abs(wrap(out[0, 2] - math.pi)) < 1e-12
    np.testing.assert_allclose(out[1], [1.0, 0.0, math.pi / 2], atol=1e-12)


def test_decompose_backward_motion_and_round_trip():
    r1, t, r2 = odometry_increment(np.zeros(3), np.array([-0.1, 0.0, 0.0]))
    assert (float(r1), float(t), float(r2)) == pytest.approx((0.0, -0.1, 0.0))
    rng = np.random.default_rng(1)
    a = rng.uniform(-2, 2, (100, 3))
    b = a + rng.uniform(-0.3, 0.3, (100, 3))
    back = np.array([apply_motion(p, *odometry_increment(p, q)) for p, q in zip(a, b)])
    np.testing.assert_allclose(back[:, :2], b[:, :2], atol=1e-12)
    np.testing.assert_allclose(wrap(back[:, 2] - b[:, 2]), 0, atol=1e-12)
    with pytest.raises(ValueError, match="a pose is"):
        odometry_increment(a, b)                          # one pair of poses, not a batch


def _increment_over_arrays(prev, cur, alphas):
    """Table 5.6's increment and noise levels written over numpy arrays (the form every run in
    results/ was made with)."""
    prev, cur = np.asarray(prev, dtype=np.float64), np.asarray(cur, dtype=np.float64)
    dx, dy = cur[..., 0] - prev[..., 0], cur[..., 1] - prev[..., 1]
    trans = np.hypot(dx, dy)
    rot1 = np.where(trans > 1e-9, wrap(np.arctan2(dy, dx) - prev[..., 2]), 0.0)
    backward = np.abs(rot1) > np.pi / 2
    rot1 = np.where(backward, wrap(rot1 + np.pi), rot1)
    trans = np.where(backward, -trans, trans)
    rot2 = wrap(cur[..., 2] - prev[..., 2] - rot1)
    a1, a2, a3, a4 = alphas
    turn = np.abs(wrap(rot1 + rot2))
    r1, r2 = np.minimum(np.abs(rot1), turn), np.minimum(np.abs(rot2), turn)
    std = (np.sqrt(a1 * r1 ** 2 + a2 * trans ** 2), np.sqrt(a3 * trans ** 2 + a4 * (r1 ** 2 + r2 ** 2)),
           np.sqrt(a1 * r2 ** 2 + a2 * trans ** 2))
    return (rot1, trans, rot2), std


def test_the_increment_and_its_noise_are_bit_for_bit_the_array_form():
    """odometry_increment and motion_noise_std work on one pair of poses in floats; they give
    exactly (not approximately) the numbers of the same formulas over numpy arrays, on
    ordinary steps, near-zero translations (turns on the spot), pure turns, backward moves
    and arbitrary jumps, so a run's trajectory does not depend on which form computed it."""
    from slamnav.slam.motion import motion_noise_std
    alphas = (0.05, 0.02, 0.05, 0.02)
    rng = np.random.default_rng(7)
    for i in range(4000):
        prev = np.array([*rng.uniform(-4, 4, 2), rng.uniform(-math.pi, math.pi)])
        cur = {0: prev + rng.normal(0, 0.1, 3), 1: prev + rng.normal(0, 1e-9, 3),
               2: prev + [0.0, 0.0, rng.normal(0, 0.3)], 3: prev + [*rng.normal(0, 0.1, 2), 0.0] * np.array([-1, -1, 1]),
               4: np.array([*rng.uniform(-4, 4, 2), rng.uniform(-7, 7)])}[i % 5]
        (r1, t, r2), std = _increment_over_arrays(prev, cur, alphas)
        got = odometry_increment(prev, cur)
        assert all(type(v) is float for v in got)
        assert got == (float(r1), float(t), float(r2)), (prev, cur)
        assert motion_noise_std(alphas, *got) == tuple(float(v) for v in std), (prev, cur)


def test_noise_levels_follow_the_alphas():
    """A straight 0.1 m step: σ_trans = √α3·0.1, and the heading noise is
    √(σ²rot1 + σ²rot2) = √(2·α2)·0.1 (both rotations get α2·δtrans²)."""
    rng = np.random.default_rng(2)
    n = 40000
    a2, a3 = 0.02, 0.04
    out = sample_motion(np.zeros((n, 3)), np.zeros(3), np.array([0.1, 0.0, 0.0]), (0.0, a2, a3, 0.0), rng)
    assert out[:, 0].std() == pytest.approx(math.sqrt(a3) * 0.1, rel=0.03)
    assert out[:, 2].std() == pytest.approx(math.sqrt(2 * a2) * 0.1, rel=0.03)
    assert abs(out[:, 0].mean() - 0.1) < 1e-3


def test_turn_on_the_spot_with_slip_gets_the_noise_of_the_turn():
    """A 0.2 rad turn whose odometry also slipped 2 cm sideways decomposes into
    δrot1 = π/2, δrot2 ≈ −1.37 rad; the heading noise stays that of a 0.2 rad turn
    (√(2·α1)·0.2 = 0.063 rad) instead of √(α1·(δrot1² + δrot2²)) = 0.47 rad of the raw model."""
    rng = np.random.default_rng(3)
    n = 40000
    a1 = 0.05
    odom_cur = np.array([0.0, 0.02, 0.2])
    r1, t, r2 = odometry_increment(np.zeros(3), odom_cur)
    assert float(r1) == pytest.approx(math.pi / 2) and float(r2) == pytest.approx(0.2 - math.pi / 2)
    out = sample_motion(np.zeros((n, 3)), np.zeros(3), odom_cur, (a1, 0.0, 0.0, 0.0), rng)
    hd = wrap(out[:, 2] - 0.2)
    assert hd.std() == pytest.approx(math.sqrt(2 * a1) * 0.2, rel=0.05)


def test_linearised_gaussian_matches_the_samples():
    rng = np.random.default_rng(4)
    alphas = (0.05, 0.02, 0.05, 0.02)
    start = np.array([[0.3, -0.2, 0.7]])
    o0, o1 = np.array([1.0, 1.0, 0.2]), np.array([1.09, 1.03, 0.35])
    mean, cov = linearised_motion(start, o0, o1, alphas, min_std=(0.0, 0.0))
    s = sample_motion(np.repeat(start, 60000, axis=0), o0, o1, alphas, rng)
    np.testing.assert_allclose(s.mean(axis=0), mean[0], atol=2e-3)
    np.testing.assert_allclose(np.cov(s.T), cov[0], rtol=0.1, atol=2e-6)


def test_gaussian_prior_logpdf_matches_scipy():
    rng = np.random.default_rng(5)
    mean = rng.normal(size=(3, 3)) * 0.1
    A = rng.normal(size=(3, 3, 3)) * 0.05
    cov = A @ A.transpose(0, 2, 1) + 1e-4 * np.eye(3)
    x = mean[:, None, :] + rng.normal(size=(3, 7, 3)) * 0.05
    got = GaussianPrior(mean, cov).logpdf(x)
    for n in range(3):
        np.testing.assert_allclose(got[n], multivariate_normal(mean[n], cov[n]).logpdf(x[n]), rtol=1e-9)
    assert GaussianPrior(mean, cov).logpdf(x[1:2], rows=[1]) == pytest.approx(got[1:2])
