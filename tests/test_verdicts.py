"""The pre-registered verdict rules: each word on constructed intervals, the exact interval of
a fraction of seeds, the censored median, and every committed verdict recomputed from its row."""

import json
import math
from pathlib import Path

import pytest
from scipy import stats as sps

from slamnav.experiments import verdicts as V

RESULTS = Path(__file__).resolve().parent.parent / "results"


@pytest.mark.parametrize("thesis, lo, hi, word", [
    (-0.40, -0.50, -0.30, "reproduced"),      # excludes 0 on the thesis's side, contains T
    (-0.40, -0.20, -0.05, "smaller"),         # thesis's side, between T and 0
    (-0.40, -0.70, -0.50, "larger"),          # thesis's side, beyond T
    (-0.40, 0.05, 0.30, "opposite"),
    (-0.40, -0.21, 0.20, "size-excluded"),    # contains 0, excludes T (Env-1 collisions at 5 seeds)
    (-0.40, -0.60, 0.20, "inconclusive"),     # contains both
    (0.15, 0.10, 0.20, "reproduced"),
    (0.15, 0.02, 0.10, "smaller"),
    (0.15, -0.30, -0.01, "opposite"),
    (0.15, -0.05, 0.10, "size-excluded"),
    (0.15, math.nan, math.nan, "inconclusive"),
])
def test_two_arm_words(thesis, lo, hi, word):
    assert V.two_arm(thesis, lo, hi) == word


def test_equality_level_and_direction_words():
    assert V.equality(0.10, -0.065, 0.087) == "equivalent"
    assert V.equality(0.10, 0.02, 0.15) == "differs"
    assert V.equality(0.10, -0.15, 0.05) == "inconclusive"
    assert V.level(0.34, 0.78, 0.86) == "higher" and V.level(0.89, 0.32, 0.74) == "lower"
    assert V.level(0.74, 0.60, 0.87) == "consistent" and V.level(0.74, math.nan, 1.0) == "inconclusive"
    assert V.direction(-1, -0.5, -0.4) == "reproduced" and V.direction(-1, 0.6, 0.9) == "opposite"
    assert V.direction(-1, -0.2, 0.1) == "inconclusive"
    with pytest.raises(ValueError):
        V.two_arm(0.0, -1, 1)
    with pytest.raises(ValueError):
        V.equality(0.0, -1, 1)


def test_clopper_pearson_is_exact():
    assert V.clopper_pearson(0, 5) == (0.0, pytest.approx(1 - 0.025 ** (1 / 5)))
    lo, hi = V.clopper_pearson(3, 5)
    assert (lo, hi) == (pytest.approx(0.1466, abs=1e-4), pytest.approx(0.9473, abs=1e-4))
    # the defining property: P(X ≥ 3 | lo) = P(X ≤ 3 | hi) = 2.5 %
    assert sps.binom.sf(2, 5, lo) == pytest.approx(0.025) and sps.binom.cdf(3, 5, hi) == pytest.approx(0.025)


def test_newcombe_difference_of_fractions():
    d, lo, hi = V.newcombe(1, 5, 3, 5)            # Newcombe (1998), method 10
    assert d == pytest.approx(0.4) and lo < 0 < hi < 1
    d, lo, hi = V.newcombe(0, 20, 20, 20)
    assert d == 1.0 and lo > 0.7 and hi == pytest.approx(1.0)


def test_kaplan_meier_median_with_censoring():
    # 5 runs: events at 0.2, 0.4, 0.6; two censored at the budget: S = 0.8, 0.6, 0.4 → median 0.6
    assert V.kaplan_meier_median([0.2, 0.4, 0.6, 1.0, 1.0], [1, 1, 1, 0, 0]) == 0.6
    assert V.kaplan_meier_median([0.2, 1.0, 1.0, 1.0, 1.0], [1, 0, 0, 0, 0]) == math.inf


def _committed_rows():
    for f in sorted(RESULTS.glob("*/*/claims.json")):
        for r in json.loads(f.read_text()):
            yield f.relative_to(RESULTS).as_posix(), r


def test_every_committed_verdict_follows_from_its_own_row():
    """For every row of every claims.json under results/: the verdict is a rule's word, and the
    rule applied to the row's own thesis, lo, hi (and margin) gives exactly that word."""
    rows = list(_committed_rows())
    assert any(p.startswith("medium/") for p, _ in rows)
    for path, r in rows:
        assert r["verdict"] in V.WORDS, (path, r["claim"], r["verdict"])
        assert r["rule"] in V.RULES
        if r["rule"] == "equality":
            assert r["margin"] > 0, (path, r["claim"])
        if r["verdict"] == "n/a":
            assert math.isnan(r["ours"]) or math.isnan(r["lo"]), (path, r["claim"])
            continue
        assert V.verdict_of(r | {"verdict": None}) == r["verdict"], (path, r["claim"])
        allowed = {"two-arm": V.TWO_ARM, "direction": V.DIRECTION, "equality": V.EQUALITY, "level": V.LEVEL}
        assert r["verdict"] in allowed[r["rule"]]
