"""Tests to run while you work: ``pytest labs/05-reward-shaping/test_visible.py``. The grader
(``slamnav grade 05``) checks many more cases, against the package's rewards."""

import math

import numpy as np


def test_r_exp_dense_and_reached(sub):
    assert abs(sub.r_exp(0.0, False, False, False)) < 1e-12        # 1 - e^0
    assert sub.r_exp(3.0, True, False, False) == 50.0


def test_heading_term_range(sub):
    assert abs(sub.heading_term((1.0, 0.0, math.pi), (0.0, 0.0)) - math.pi) < 1e-12


def test_r_diff_closer_is_positive(sub):
    assert sub.r_diff(0.9, 1.0, (1.0, 0.0, math.pi), (0.0, 0.0), False, False, False) > 0


def test_map_certainty_unknown_map(sub):
    assert sub.map_certainty(np.full((4, 4), 0.5)) == 0.5


def test_map_term_is_a_penalty(sub):
    assert sub.map_term((0.0, 0.0, 0.0), np.array([[1.0, 0.0]]), 1.0) < 0


def test_shaped_reward_terminal(sub):
    assert sub.shaped_reward(50.0, (0.0, 0.0, 0.0), None, np.array([[1.0, 0.0]]), 1.0, True, False, False) == 50.0
