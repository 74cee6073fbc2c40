"""Tests to run while you work: ``pytest labs/04-particle-filter/test_visible.py``. The grader
(``slamnav grade 04``) compares with the package's reference SLAM from the same generator state."""

import numpy as np


def test_sample_motion_shape(sub):
    out = sub.sample_motion_odometry(np.zeros((5, 3)), (0, 0, 0), (0.1, 0, 0), (0.1, 0.1, 0.1, 0.1),
                                     np.random.default_rng(0))
    assert np.asarray(out).shape == (5, 3)


def test_log_odds_one_hit(sub):
    out = sub.update_log_odds(np.zeros((2, 2)), np.array([[0, 0]]), np.zeros((0, 2), int))
    assert out[0, 0] > 0 and out[1, 1] == 0


def test_classify_unknown(sub):
    assert sub.classify(np.zeros((1, 1)))[0, 0] == -1


def test_ess_equal_weights(sub):
    assert abs(sub.effective_sample_size(np.zeros(10)) - 10) < 1e-9


def test_resample_all_weight_on_one(sub):
    idx = sub.systematic_resample(np.array([0.0, 1.0, 0.0]), np.random.default_rng(0))
    assert list(idx) == [1, 1, 1]
