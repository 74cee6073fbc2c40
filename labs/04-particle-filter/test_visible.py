"""Tests to run while you work: ``pytest labs/04-particle-filter/test_visible.py``. Each case is
small enough to check by hand; the grader (``slamnav grade 04``) compares with the package's
reference SLAM from the same generator state on many more moves and grids."""

import math

import numpy as np

from slamnav.labs.checks import ScriptedRng


def test_sample_motion_without_noise(sub):
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, math.pi / 2], [0.0, 0.0, 3.1]])
    before = poses.copy()
    got = sub.sample_motion_odometry(poses, (0.0, 0.0, 0.0), (0.1, 0.0, 0.2), (0.0, 0.0, 0.0, 0.0),
                                     np.random.default_rng(0))
    # odometry: 0.1 m straight ahead (rot1 = 0), then a 0.2 rad turn (rot2), applied in each particle's frame
    want = [[0.1, 0.0, 0.2], [1.0, 2.1, math.pi / 2 + 0.2], [0.1 * math.cos(3.1), 0.1 * math.sin(3.1), 3.3 - 2 * math.pi]]
    assert np.allclose(got, want, atol=1e-12), f"expected {np.round(want, 4).tolist()}, got {np.round(got, 4).tolist()}"
    assert np.array_equal(poses, before), "sample_motion_odometry must not modify poses"


def test_sample_motion_noise_of_a_straight_move(sub):
    # a pure 0.1 m translation: rot1 = rot2 = 0, so s_rot1 = s_rot2 = sqrt(a2) 0.1 and s_trans = sqrt(a3) 0.1
    alphas, n = (0.1, 0.02, 0.05, 0.03), 4
    rng, twin = np.random.default_rng(3), np.random.default_rng(3)
    got = sub.sample_motion_odometry(np.zeros((n, 3)), (0.0, 0.0, 0.0), (0.1, 0.0, 0.0), alphas, rng)
    z = twin.standard_normal((n, 3))                  # the draw contract: one (N, 3) draw
    h1, t, h2 = math.sqrt(0.02) * 0.1 * z[:, 0], 0.1 + math.sqrt(0.05) * 0.1 * z[:, 1], math.sqrt(0.02) * 0.1 * z[:, 2]
    want = np.stack([t * np.cos(h1), t * np.sin(h1), h1 + h2], axis=1)
    assert np.allclose(got, want, atol=1e-12), f"expected {np.round(want, 5).tolist()}, got {np.round(got, 5).tolist()}"
    assert rng.bit_generator.state == twin.bit_generator.state, "draw exactly one rng.standard_normal((N, 3))"


def test_log_odds_by_hand(sub):
    l0 = np.array([[0.0, 3.2, 5.0], [-1.9, 0.5, -3.0]])
    hits = np.array([[0, 0], [0, 0], [1, 1], [0, 1]])          # (0, 0) twice; (1, 1) is passed too
    frees = np.array([[1, 0], [1, 1], [1, 0]])                 # (1, 0) twice
    got = sub.update_log_odds(l0, hits, frees, l_occ=0.85, l_free=-0.4, l_min=-2.0, l_max=3.5)
    # each observed cell changes once; a hit wins over a pass; add, then clamp to [-2, 3.5];
    # cells (0, 2) = 5.0 and (1, 2) = -3.0 are not observed and stay outside the range
    want = [[0.85, 3.5, 5.0], [-2.0, 1.35, -3.0]]
    assert np.allclose(got, want, atol=1e-12), f"expected {want}, got {np.asarray(got).tolist()}"
    got = sub.update_log_odds(np.array([[5.0, -3.0]]), np.array([[0, 1]]), np.array([[0, 0]]), 0.85, -0.4, -2.0, 3.5)
    assert np.allclose(got, [[3.5, -2.0]]), f"observed cells that start outside are clamped to both bounds, got {got.tolist()}"
    assert l0[0, 0] == 0.0, "update_log_odds must not modify its input"


def test_classify_by_hand(sub):
    p = np.array([0.64, 0.66, 0.5, 0.49])
    got = np.asarray(sub.classify(np.log(p / (1 - p))))
    assert got.tolist() == [-1, 1, -1, 0] and got.dtype == np.int8, f"expected int8 [-1, 1, -1, 0], got {got.dtype} {got.tolist()}"
    got = np.asarray(sub.classify(np.zeros(2), occupied=0.5, free=0.4))
    assert got.tolist() == [-1, -1], "p = 0.5 is not > occupied = 0.5: strict thresholds"


def test_effective_sample_size_by_hand(sub):
    assert abs(sub.effective_sample_size(np.zeros(8)) - 8.0) < 1e-9, "8 equal weights: n_eff = 8"
    assert abs(sub.effective_sample_size(np.log([1.0, 1.0, 2.0])) - 1 / 0.375) < 1e-9, "weights 1:1:2 -> 1 / (1/16 + 1/16 + 1/4)"
    got = sub.effective_sample_size(np.array([-1000.0, -1000.0]))
    assert abs(got - 2.0) < 1e-9, f"log-weights of -1000 must not underflow (subtract the maximum): expected 2, got {got}"


def test_systematic_resample_by_hand(sub):
    got = np.asarray(sub.systematic_resample(np.array([0.0, 0.5, 0.0, 0.5]), ScriptedRng(random=[0.0])))
    # u = 0: pointers 0, 0.25, 0.5, 0.75 against the cumulative weights 0, 0.5, 0.5, 1
    assert got.tolist() == [1, 1, 3, 3] and got.dtype == np.int64, f"expected int64 [1, 1, 3, 3], got {got.dtype} {got.tolist()}"
    got = np.asarray(sub.systematic_resample(np.array([0.3, 0.3, 0.4 - 1e-12]), ScriptedRng(random=[1.0 - 1e-14])))
    assert got.tolist() == [1, 2, 2], f"the last cumulative weight counts as 1: expected [1, 2, 2], got {got.tolist()}"


def test_resample_if_needed_by_hand(sub):
    rng = ScriptedRng(random=[])
    idx, n_eff = sub.resample_if_needed(np.zeros(4), 1.0, rng)
    assert idx is None and rng.calls == [], f"n_eff = 4 is not < 1.0 * 4: no resampling, no draw (got {idx}, {rng.calls})"
    rng = ScriptedRng(random=[0.0])
    idx, n_eff = sub.resample_if_needed(np.log([1.0, 1e-6, 1e-6, 1e-6]), 0.5, rng)
    assert abs(n_eff - 1.0) < 1e-4 and np.asarray(idx).tolist() == [0, 0, 0, 0], (
        f"one dominant weight: n_eff ~ 1 < 0.5 * 4, so resample systematically: expected [0, 0, 0, 0], got {idx}")
