"""Tests to run while you work: ``pytest labs/07-sim2real/test_visible.py``. The grader
(``slamnav grade 07``) compares with slamnav.sim2real.difference on the reality-gap robot."""

import numpy as np


def test_split_covers_all_rows(sub):
    episode = np.repeat(np.arange(8), 5)
    train, val = sub.split_by_episode(episode, 0.25, np.random.default_rng(0))
    assert len(train) + len(val) == 40


def test_normalisation_shapes(sub):
    xm, xs, ym, ys = sub.normalisation_stats(np.ones((4, 16)), np.ones((4, 14)))
    assert xs.shape == (16,) and np.all(xs == 1) and np.all(ys == 0)
