"""Tests to run while you work: ``pytest labs/05-reward-shaping/test_visible.py``. Each case is
small enough to check by hand; the grader (``slamnav grade 05``) compares with the package's rewards
on many random steps and on the env1 grid."""

import math

import numpy as np


def near(a, b, tol=1e-9):
    return abs(float(a) - float(b)) < tol


def test_r_exp_by_hand(sub):
    assert near(sub.r_exp(1.0, False, False, False), 1 - math.exp(0.3)), "1 - e^(gamma d) with gamma 0.3, d = 1"
    assert near(sub.r_exp(1.0, True, True, False), 50.0), "reached wins over crashed"
    assert near(sub.r_exp(1.0, False, False, True), -50.0), "a truncated step counts as a crash (timeout_is_crash)"
    assert near(sub.r_exp(1.0, False, False, True, timeout_is_crash=False), 1 - math.exp(0.3)), "... unless told otherwise"


def test_heading_term_by_hand(sub):
    assert near(sub.heading_term((1.0, 0.0, math.pi), (0.0, 0.0)), math.pi), "facing the target: pi"
    assert near(sub.heading_term((1.0, 0.0, 0.0), (0.0, 0.0)), 0.0), "facing straight away: 0"
    assert near(sub.heading_term((-1.0, 0.0, -math.pi + 0.1), (0.0, 0.0)), 0.1), "2 pi - 0.1 wraps to -0.1: |.| = 0.1"


def test_r_diff_by_hand(sub):
    assert near(sub.r_diff(0.95, 1.0, (1.0, 0.0, math.pi), (0.0, 0.0), False, False, False), 1.0), (
        "0.05 m closer (lambda_g 20 -> +1), facing the target (heading 'error': pi - pi = 0)")
    assert near(sub.r_diff(1.0, 1.0, (1.0, 0.0, 0.0), (0.0, 0.0), False, False, False), -0.1 * math.pi), "facing away: -0.1 pi"
    assert near(sub.r_diff(1.0, 1.0, (1.0, 0.0, 0.0), (0.0, 0.0), False, False, False, heading="literal"), 0.0)
    got = sub.r_diff(1.0, 1.0, (1.0, 0.0, math.pi), (0.0, 0.0), False, False, True, timeout_is_crash=False)
    assert near(got, 0.0), f"a truncated step with timeout_is_crash = False gets the dense reward 0, got {got}"


def test_map_certainty_by_hand(sub):
    p = np.array([[0.9, 0.5], [0.2, 0.5]])
    assert near(sub.map_certainty(p), math.sqrt(0.9 * 0.8)), "geometric mean over the observed cells of max(p, 1 - p)"
    assert near(sub.map_certainty(p, "literal"), 0.9 * 0.5 * 0.8 * 0.5), "literal: the product over all cells"
    assert near(sub.map_certainty(np.full((2, 2), 0.5)), 0.5), "no observed cell: 0.5"


def test_map_term_by_hand(sub):
    cells = np.array([[1.0, 0.0], [0.0, -1.0], [-1.0, 0.0], [3.0, 0.0]])   # ahead, exactly 90 deg right, behind, too far
    want = -2.0 * 0.8 * (math.exp(-1.0) + math.exp(-1.0)) / 2
    assert near(sub.map_term((0.0, 0.0, 0.0), cells, 0.8, weight=2.0), want), "the mean over the two cells in view, times weight and certainty"
    got = sub.map_term((0.0, 0.0, 3.0), np.array([[-1.0, -0.2]]), 1.0)
    assert near(got, -math.exp(-math.hypot(1.0, 0.2))), f"facing theta = 3.0, a cell just across the +-pi seam is in view, got {got}"
    assert near(sub.map_term((0.0, 0.0, 0.0), np.array([[2.0, 0.0]]), 1.0), -math.exp(-2.0)), "a cell at exactly max_range is in view"


def test_shaped_reward_by_hand(sub):
    cells = np.array([[1.0, 0.0]])
    assert near(sub.shaped_reward(50.0, (0.0, 0.0, 0.0), None, cells, 1.0, True, False, False), 50.0), "terminal steps keep the base"
    assert near(sub.shaped_reward(-1.0, (0.0, 0.0, 0.0), None, cells, 1.0, False, False, True), -1.0), "so do truncated ones"
    got = sub.shaped_reward(-1.0, (0.0, 0.0, math.pi), (0.0, 0.0, 0.0), cells, 1.0, False, False, False)
    assert near(got, -1.0 - math.exp(-1.0)), f"the map is read from est_pose (facing the cell), got {got}"
