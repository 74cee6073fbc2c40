"""Grader of lab 4 (particle filter and occupancy grid). Run: ``slamnav grade 04 [FILE]``.

Compares your functions with the package's reference SLAM (slamnav.slam.reference: sample_motion,
log_odds_update, effective_sample_size, systematic_resample, selective_resample) from the same
generator state, and with hand-checked cases (a generator that returns exactly 0, duplicate
cells, a hit and a pass in the same cell, log-weights of -1000).
"""

import math

import numpy as np

from slamnav.labs.checks import ScriptedRng, close, same_draws
from slamnav.slam import reference as ref

ALPHAS = (0.1, 0.02, 0.05, 0.03)
MOVES = {
    "a forward move with a left turn": ((0.0, 0.0, 0.0), (0.1, 0.02, 0.1)),
    "a turn on the spot across the +-pi seam": ((1.0, 1.0, 3.1), (1.0, 1.0, -3.1)),
    "a backward move": ((0.0, 0.0, 0.0), (-0.1, 0.0, 0.05)),
    "a pivot with slip": ((0.0, 0.0, 0.0), (0.002, 0.001, 1.2)),
    "a move near theta = pi": ((0.5, -0.5, 3.0), (0.3, -0.47, -3.05)),
    # rot1 = 1.5, rot2 = 2.5: their sum 4.0 lies beyond pi, so the net turn is |wrap(4.0)| = 2.28, not 4.0
    "a large turn whose rotations sum past pi": ((0.0, 0.0, 0.0), (0.1 * math.cos(1.5), 0.1 * math.sin(1.5), 4.0 - 2 * math.pi)),
    # heading 3.0, travelling in direction -3.1 (just across the seam): rot1 = wrap(-3.1 - 3.0) = 0.18, not -6.1
    "a move whose direction of travel crosses the +-pi seam": ((0.0, 0.0, 3.0), (0.1 * math.cos(-3.1), 0.1 * math.sin(-3.1), -3.05)),
}


# --- sample_motion_odometry -------------------------------------------------------------------
def test_sample_motion_matches_reference(sub):
    for k, (what, (prev, cur)) in enumerate(MOVES.items()):
        poses = np.random.default_rng(k).normal(size=(40, 3))
        r1, r2 = np.random.default_rng(100 + k), np.random.default_rng(100 + k)
        got = sub.sample_motion_odometry(poses.copy(), prev, cur, ALPHAS, r1)
        close(got, ref.sample_motion(poses, prev, cur, ALPHAS, r2),
              f"sample_motion_odometry for {what} (odom {prev} -> {cur}, alphas {ALPHAS})", rtol=1e-9, atol=1e-12)
        same_draws(r1, r2, f"sample_motion_odometry for {what}")


def test_sample_motion_noise_free(sub):
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, math.pi / 2], [0.0, 0.0, 3.1]])
    got = sub.sample_motion_odometry(poses, (0.0, 0.0, 0.0), (0.1, 0.0, 0.2), (0.0, 0.0, 0.0, 0.0),
                                     np.random.default_rng(0))
    close(got, [[0.1, 0.0, 0.2], [1.0, 2.1, math.pi / 2 + 0.2], [0.1 * math.cos(3.1), 0.1 * math.sin(3.1), 3.3 - 2 * math.pi]],
          "sample_motion_odometry with zero noise: odometry 0.1 m ahead and a 0.2 rad turn, applied in each particle's "
          "frame (the heading wrapped to [-pi, pi))",
          atol=1e-12)


def test_sample_motion_leaves_poses_alone(sub):
    poses = np.random.default_rng(9).normal(size=(10, 3))
    before = poses.copy()
    sub.sample_motion_odometry(poses, (0, 0, 0), (0.1, 0.1, 0.3), ALPHAS, np.random.default_rng(0))
    assert np.array_equal(poses, before), "sample_motion_odometry modified its input poses"


# --- update_log_odds ------------------------------------------------------------------------------
L_OCC, L_FREE = math.log(0.7 / 0.3), math.log(0.4 / 0.6)


def test_log_odds_defaults_are_the_thesis_probabilities(sub):
    got = sub.update_log_odds(np.zeros((1, 2)), np.array([[0, 0]]), np.array([[0, 1]]))
    close(got, [[L_OCC, L_FREE]], "one hit and one pass on an unknown grid with the default "
          "l_occ = log(0.7/0.3), l_free = log(0.4/0.6)")


def test_log_odds_hand_case(sub):
    l0 = np.array([[0.0, 1.0, 3.2], [-1.9, 0.5, 0.0]])
    hits = np.array([[0, 0], [0, 2], [1, 1], [0, 0]])           # (0, 0) twice; (1, 1) is also passed
    frees = np.array([[1, 0], [1, 1], [1, 1], [0, 1], [1, 0]])  # (1, 0) twice
    got = sub.update_log_odds(l0, hits, frees, l_occ=0.85, l_free=-0.4, l_min=-2.0, l_max=3.5)
    want = [[0.85, 0.6, 3.5], [-2.0, 1.35, 0.0]]
    close(got, want, "update_log_odds on the 2x3 example (each observed cell changes once; a hit wins over a "
          "pass; add, then clamp to [-2, 3.5])", atol=1e-12)
    assert np.array_equal(l0, [[0.0, 1.0, 3.2], [-1.9, 0.5, 0.0]]), "update_log_odds modified its input grid"


def test_log_odds_clamps_only_observed_cells(sub):
    l0 = np.array([[5.0, -3.0, 0.0]])                         # unobserved cells outside [l_min, l_max] stay as they are
    got = sub.update_log_odds(l0, np.array([[0, 2]]), np.zeros((0, 2), dtype=np.int64),
                              l_occ=0.85, l_free=-0.4, l_min=-2.0, l_max=3.5)
    close(got, [[5.0, -3.0, 0.85]], "update_log_odds clamps only the cells the scan changed (the others keep 5.0 and -3.0)",
          atol=1e-12)


def test_log_odds_clamps_an_observed_cell_that_starts_outside(sub):
    # both bounds hold for every changed cell: a hit on -3.0 gives -2.15 -> -2.0, a pass through 5.0 gives 4.6 -> 3.5
    got = sub.update_log_odds(np.array([[5.0, -3.0]]), np.array([[0, 1]]), np.array([[0, 0]]),
                              l_occ=0.85, l_free=-0.4, l_min=-2.0, l_max=3.5)
    close(got, [[3.5, -2.0]], "a pass through a cell at 5.0 and a hit on a cell at -3.0 (both start outside "
          "[l_min, l_max] = [-2, 3.5]; each changed value is clamped to both bounds)", atol=1e-12)


def test_log_odds_add_before_clamp(sub):
    got = sub.update_log_odds(np.array([[3.5, -2.0]]), np.array([[0, 1]]), np.array([[0, 0]]),
                              l_occ=0.85, l_free=-0.4, l_min=-2.0, l_max=3.5)
    close(got, [[3.1, -1.15]], "a pass through a cell at l_max = 3.5 and a hit on a cell at l_min = -2", atol=1e-12)


def test_log_odds_matches_reference_rule(sub):
    rng = np.random.default_rng(5)
    units = rng.integers(-2000, 3501, size=(12, 9)).astype(np.int16)
    hits, frees = rng.integers(0, 9, size=(30, 2)), rng.integers(0, 9, size=(80, 2))
    hits[:, 0] %= 12
    frees[:, 0] %= 12
    flat = units.reshape(-1).copy()                           # the reference's rule, in int16 units
    h = np.unique(hits[:, 0] * 9 + hits[:, 1])
    f = np.setdiff1d(np.unique(frees[:, 0] * 9 + frees[:, 1]), h)
    flat[f] = ref.log_odds_update(flat[f], -400, -2000, 3500)
    flat[h] = ref.log_odds_update(flat[h], 850, -2000, 3500)
    got = sub.update_log_odds(units.astype(np.float64) / 1000, hits, frees, 0.85, -0.4, -2.0, 3.5)
    close(got, flat.reshape(12, 9) / 1000, "update_log_odds on a random 12x9 grid with 30 hits and 80 passes",
          atol=1e-9)


# --- classify ----------------------------------------------------------------------------------------
def test_classify_thresholds(sub):
    p = np.array([[0.64, 0.66, 0.5], [0.49, 0.97, 0.12]])
    got = np.asarray(sub.classify(np.log(p / (1 - p))))
    assert got.dtype == np.int8, f"classify should return int8, got {got.dtype}"
    assert got.tolist() == [[-1, 1, -1], [0, 1, 0]], (
        f"classify of p = {p.tolist()}: expected [[-1, 1, -1], [0, 1, 0]] (occupied p > 0.65, free p < 0.5, "
        f"unknown otherwise, p = 0.5 included), got {got.tolist()}")


def test_classify_custom_thresholds(sub):
    l = np.array([-1.0, -0.3, 0.0, 0.3, 1.0, 2.0])
    p = 1 / (1 + np.exp(-l))
    want = np.where(p > 0.8, 1, np.where(p < 0.3, 0, -1))
    got = np.asarray(sub.classify(l, occupied=0.8, free=0.3))
    assert got.tolist() == want.tolist(), f"classify(l = {l.tolist()}, occupied=0.8, free=0.3): expected {want.tolist()}, got {got.tolist()}"


def test_classify_thresholds_are_strict(sub):
    got = np.asarray(sub.classify(np.zeros(3), occupied=0.5, free=0.4))
    assert got.tolist() == [-1, -1, -1], f"classify(l = 0, occupied=0.5, free=0.4): p = 0.5 is not > 0.5, expected unknown -1, got {got.tolist()}"


# --- effective_sample_size ------------------------------------------------------------------------------
def test_ess_hand_cases(sub):
    close(sub.effective_sample_size(np.zeros(8)), 8.0, "n_eff of 8 equal weights")
    close(sub.effective_sample_size(np.array([0.0, -np.inf, -np.inf])), 1.0, "n_eff when one particle has all weight")
    close(sub.effective_sample_size(np.log([1.0, 1.0, 2.0])), 1 / (0.0625 + 0.0625 + 0.25), "n_eff of weights 1:1:2")


def test_ess_without_underflow(sub):
    lw = np.array([-1000.0, -1000.0, -1001.0, -1003.0])
    got = sub.effective_sample_size(lw)
    close(got, ref.effective_sample_size(lw), "n_eff of log-weights around -1000 (subtract the maximum first)")


def test_ess_matches_reference(sub):
    rng = np.random.default_rng(6)
    for k in range(10):
        lw = rng.normal(size=30) * (k + 1) - 50 * k
        close(sub.effective_sample_size(lw), ref.effective_sample_size(lw), f"n_eff of 30 random log-weights (set {k})")


# --- systematic_resample -----------------------------------------------------------------------------------
def test_systematic_resample_matches_reference(sub):
    rng = np.random.default_rng(7)
    for k in range(10):
        w = np.exp(ref.normalize_log_weights(rng.normal(size=25) * 2))
        r1, r2 = np.random.default_rng(k), np.random.default_rng(k)
        got = np.asarray(sub.systematic_resample(w, r1))
        want = ref.systematic_resample(w, r2)
        assert got.tolist() == want.tolist(), f"systematic_resample (25 particles, set {k}): expected {want.tolist()}, got {got.tolist()}"
        same_draws(r1, r2, "systematic_resample")


def test_systematic_resample_left_boundary(sub):
    got = np.asarray(sub.systematic_resample(np.array([0.0, 0.5, 0.0, 0.5]), ScriptedRng(random=[0.0])))
    assert got.tolist() == [1, 1, 3, 3], (
        f"systematic_resample(weights [0, 0.5, 0, 0.5]) with rng.random() = 0.0: pointers 0, 0.25, 0.5, 0.75 must pick "
        f"[1, 1, 3, 3] (a weight-0 particle is never chosen), got {got.tolist()}")
    assert got.dtype == np.int64, f"systematic_resample should return int64 indices, got {got.dtype}"


def test_systematic_resample_rounding(sub):
    w = np.array([0.3, 0.3, 0.4 - 1e-12])                     # sums to 1 - 1e-12
    got = np.asarray(sub.systematic_resample(w, ScriptedRng(random=[1.0 - 1e-14])))
    assert got.tolist() == [1, 2, 2], (f"systematic_resample(weights [0.3, 0.3, 0.4 - 1e-12]) with u = 1 - 1e-14: the last "
                                      f"cumulative weight counts as 1, so the last pointer picks particle 2: expected "
                                      f"[1, 2, 2], got {got.tolist()}")


# --- resample_if_needed ----------------------------------------------------------------------------------------
def test_resample_if_needed_matches_reference(sub):
    rng = np.random.default_rng(8)
    decisions = set()
    for k in range(12):
        lw = rng.normal(size=20) * (0.2 + 0.4 * k)
        r1, r2 = np.random.default_rng(k), np.random.default_rng(k)
        idx, n_eff = sub.resample_if_needed(lw, 0.5, r1)
        want_idx, want_n = ref.selective_resample(lw, 0.5, r2)
        close(n_eff, want_n, f"the n_eff returned by resample_if_needed (set {k})")
        decisions.add(want_idx is None)
        if want_idx is None:
            assert idx is None, f"n_eff = {want_n:.2f} >= 0.5 * 20: resample_if_needed must not resample (return None)"
        else:
            assert idx is not None and np.asarray(idx).tolist() == want_idx.tolist(), (
                f"n_eff = {want_n:.2f} < 0.5 * 20: expected the systematic resample {want_idx.tolist()}, got {idx}")
        same_draws(r1, r2, f"resample_if_needed (set {k}: {'no resampling, no draw' if want_idx is None else 'one draw'})")
    assert decisions == {True, False}, "grader precondition: the sets must include both decisions"


def test_resample_if_needed_not_every_step(sub):
    rng = ScriptedRng(random=[])
    idx, n_eff = sub.resample_if_needed(np.log([0.3, 0.3, 0.4]), 0.5, rng)
    assert idx is None and rng.calls == [], f"n_eff = {n_eff:.2f} >= 1.5: no resampling and no draw (got {idx}, draws {rng.calls})"


def test_resample_if_needed_threshold_is_strict(sub):
    rng = ScriptedRng(random=[0.5])
    idx, n_eff = sub.resample_if_needed(np.zeros(4), 1.0, rng)
    assert idx is None and rng.calls == [], (f"4 equal weights: n_eff = {n_eff} is not < 1.0 * 4, so no resampling and no draw "
                                             f"(got {idx}, draws {rng.calls})")
