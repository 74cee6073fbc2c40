"""Statistics on synthetic data with known answers."""

import math

import numpy as np
import pytest
from scipy import stats as sps

from slamnav.experiments.stats import difference, interval, iqm, relative_change, stratified_bootstrap
from slamnav.experiments.verdicts import two_arm


def test_iqm_of_known_samples():
    assert iqm([1, 2, 3, 4, 5, 6, 7, 8]) == pytest.approx(4.5)         # mean of 3, 4, 5, 6
    assert iqm([100, 1, 2, 3]) == pytest.approx(2.5)                    # outliers do not count
    assert iqm([5]) == 5.0
    rng = np.random.default_rng(0)
    for n in (4, 7, 10, 13):
        x = rng.normal(size=n)
        assert iqm(x) == pytest.approx(sps.trim_mean(x, 0.25))          # rliable's definition


def test_bootstrap_is_seeded_and_stratified():
    a = stratified_bootstrap([1.0, 2.0, 3.0, 4.0], "mean", reps=50, rng=1)
    b = stratified_bootstrap([1.0, 2.0, 3.0, 4.0], "mean", reps=50, rng=1)
    np.testing.assert_array_equal(a, b)
    # two tasks on very different scales: every replicate keeps 3 runs of each task
    s = np.array([[0.0, 100.0], [0.1, 100.1], [0.2, 100.2]])
    per = stratified_bootstrap(s, "mean", reps=200, rng=2, per_task=True)
    assert per[:, 0].max() <= 0.2 + 1e-9 and per[:, 1].min() >= 100.0 - 1e-9


@pytest.mark.parametrize("aggregate", ["mean", "iqm"])
def test_confidence_interval_coverage(aggregate):
    """95 % percentile-bootstrap intervals from 10 seeds cover the true value about 95 % of the
    time (the percentile bootstrap under-covers a little at n = 10: accept 88–99 %)."""
    rng = np.random.default_rng(3)
    hits, trials = 0, 300
    for _ in range(trials):
        x = rng.normal(1.0, 1.0, size=10)
        _, lo, hi = interval(x, aggregate, reps=1000, rng=rng)
        hits += lo <= 1.0 <= hi                     # symmetric: mean and IQM are both 1
    assert 0.88 <= hits / trials <= 0.99


def test_relative_change_and_its_interval():
    rng = np.random.default_rng(4)
    a = rng.normal(100, 5, size=10)
    b = rng.normal(65, 5, size=10)                  # about −35 %
    point, lo, hi = relative_change(a, b, "mean", rng=5)
    assert point == pytest.approx(b.mean() / a.mean() - 1)
    assert lo < point < hi and hi < 0 and -0.45 < lo and hi < -0.25
    assert two_arm(-0.351, lo, hi) == "reproduced"
    assert two_arm(+0.2, lo, hi) == "opposite"
    p2 = relative_change(a, a + rng.normal(0, 5, 10), "mean", rng=6)
    assert p2[1] < 0 < p2[2] and two_arm(-0.351, p2[1], p2[2]) == "size-excluded"


def test_difference_resamples_both_arms():
    a, b = np.zeros(10), np.ones(10)
    assert difference(a, b, "mean", rng=0) == (1.0, 1.0, 1.0)          # no spread: the interval is the point
    point, lo, hi = difference([0.0, 1.0] * 5, [1.0, 2.0] * 5, "mean", rng=0)
    assert point == pytest.approx(1.0) and lo < 1.0 < hi
    assert math.isnan(difference([1.0], [2.0])[1])                     # one run: no interval
