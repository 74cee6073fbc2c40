"""The pre-registered verdict rules: what a claim row's ``verdict`` says, from the thesis's
value and our 95 % interval alone.

A row compares a thesis value T with our interval [lo, hi] for the same quantity. The rules
were fixed before the campaign's numbers were read, and every row carries what its rule needs
(``thesis``, ``lo``, ``hi``, and ``margin`` for an equality), so anyone can recompute a verdict
from the row (``tests/test_verdicts.py`` does, for every committed ``claims.json``).

**Two-arm claims** (a change or a difference between two arms; T ≠ 0 fixes "the thesis's side"):

* ``reproduced`` — the interval excludes 0 on the thesis's side and contains T;
* ``smaller`` / ``larger`` — on the thesis's side, excludes 0 and T, nearer 0 than T / beyond T;
* ``opposite`` — the interval excludes 0 on the other side;
* ``size-excluded`` — contains 0 but excludes T: an effect of the thesis's size is not there;
* ``inconclusive`` — contains both 0 and T: the seeds cannot tell.

Why five words and not "agrees": an interval that contains 0 is not one outcome. If it also
excludes T, the thesis's effect is ruled out (``size-excluded``); only if it contains T as well
are the seeds too few to say anything (``inconclusive``).

**Direction claims** (the thesis states a direction and no size, §7.5): ``reproduced`` (excludes
0 on the thesis's side), ``opposite``, ``inconclusive`` — the two-arm words that need no T.

**Equality claims** (the thesis says "almost the same"): a ``margin`` m fixed in the claim's
definition before looking; ``equivalent`` (the interval lies inside ±m), ``differs`` (it
excludes 0), else ``inconclusive``. Testing "almost the same" as a one-sided effect would make
a tie look like a failure.

**Level claims** (one thesis value, e.g. 34 % transfer success): ``consistent`` (T inside the
interval), ``higher`` (the interval lies above T), ``lower`` (below). A wide interval is
consistent with more, so every level row states its interval's width beside the verdict.

No interval (fewer than :data:`MIN_SEEDS` seeds in an arm, or nothing to resample): every rule
says ``inconclusive``. Also here: the exact (Clopper–Pearson) interval of a fraction of seeds,
Newcombe's interval for the difference of two fractions, and the Kaplan–Meier median of a
censored time. Light module: numpy only (scipy is imported where the exact interval needs it).
"""

from __future__ import annotations

import math

import numpy as np

#: fewer seeds than this in an arm: no interval, and every verdict is "inconclusive"
MIN_SEEDS = 5

TWO_ARM = ("reproduced", "smaller", "larger", "opposite", "size-excluded", "inconclusive")
DIRECTION = ("reproduced", "opposite", "inconclusive")
EQUALITY = ("equivalent", "differs", "inconclusive")
LEVEL = ("consistent", "higher", "lower", "inconclusive")
#: every word a claim row's ``verdict`` may hold ("n/a": nothing to compare, no runs)
WORDS = tuple(dict.fromkeys((*TWO_ARM, *EQUALITY, *LEVEL, "n/a")))
RULES = ("two-arm", "direction", "equality", "level")


def _missing(*v) -> bool:
    return any(x is None or (isinstance(x, float) and math.isnan(x)) for x in v)


def two_arm(thesis: float, lo: float, hi: float) -> str:
    """The verdict of [lo, hi] against the thesis's effect (≠ 0)."""
    if _missing(lo, hi):
        return "inconclusive"
    if thesis == 0:
        raise ValueError("a two-arm claim needs a thesis effect ≠ 0")
    s = 1.0 if thesis > 0 else -1.0
    lo_s, hi_s = sorted((s * lo, s * hi))    # flipped so that T > 0
    t = s * thesis
    if lo_s > 0:
        if lo_s <= t <= hi_s:
            return "reproduced"
        return "smaller" if hi_s < t else "larger"
    if hi_s < 0:
        return "opposite"
    return "inconclusive" if lo_s <= t <= hi_s else "size-excluded"


def direction(sign: float, lo: float, hi: float) -> str:
    """The verdict on a direction without a size: ``sign`` < 0 means the thesis says "lower"."""
    if _missing(lo, hi):
        return "inconclusive"
    lo_s, hi_s = sorted((math.copysign(1, sign) * lo, math.copysign(1, sign) * hi))
    return "reproduced" if lo_s > 0 else "opposite" if hi_s < 0 else "inconclusive"


def equality(margin: float, lo: float, hi: float) -> str:
    """The verdict on "almost the same" with the pre-set ``margin`` (> 0)."""
    if _missing(lo, hi):
        return "inconclusive"
    if not margin > 0:
        raise ValueError(f"an equality claim needs a margin > 0, not {margin!r}")
    if -margin <= lo and hi <= margin:
        return "equivalent"
    return "differs" if lo > 0 or hi < 0 else "inconclusive"


def level(thesis: float, lo: float, hi: float) -> str:
    """The verdict on one level: is the thesis's value inside, below or above our interval?"""
    if _missing(lo, hi):
        return "inconclusive"
    return "consistent" if lo <= thesis <= hi else "higher" if lo > thesis else "lower"


def verdict_of(row: dict) -> str:
    """The verdict a claim row's own numbers give under its ``rule`` (``"n/a"`` stays: a row
    without runs has nothing to recompute)."""
    rule = row["rule"]
    if row.get("verdict") == "n/a":
        return "n/a"
    if rule == "two-arm":
        return two_arm(row["thesis"], row["lo"], row["hi"])
    if rule == "direction":
        return direction(row["thesis"], row["lo"], row["hi"])
    if rule == "equality":
        return equality(row["margin"], row["lo"], row["hi"])
    if rule == "level":
        return level(row["thesis"], row["lo"], row["hi"])
    raise ValueError(f"unknown rule {rule!r}; rules: {', '.join(RULES)}")


def half_width(lo: float, hi: float) -> float:
    """Half the interval's width: an effect must be about this large for the seeds to show it."""
    return math.nan if _missing(lo, hi) else (hi - lo) / 2


# --- fractions of seeds ------------------------------------------------------------------------

def clopper_pearson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """The exact (Clopper–Pearson) interval of a binomial proportion k / n: the beta quantiles
    B(α/2; k, n − k + 1) and B(1 − α/2; k + 1, n − k), 0 and 1 at the ends."""
    if n <= 0:
        return math.nan, math.nan
    from scipy.stats import beta
    a = (1 - confidence) / 2
    lo = 0.0 if k == 0 else float(beta.ppf(a, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - a, k + 1, n - k))
    return lo, hi


def wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson's score interval of k / n (the building block of :func:`newcombe`)."""
    if n <= 0:
        return math.nan, math.nan
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def newcombe(k_a: int, n_a: int, k_b: int, n_b: int) -> tuple[float, float, float]:
    """(p_b − p_a, lower, upper): Newcombe's hybrid score interval (his method 10) for the
    difference of two independent proportions; it keeps its coverage at 5–20 seeds and at 0 or
    n successes, where the normal approximation fails."""
    if n_a <= 0 or n_b <= 0:
        return math.nan, math.nan, math.nan
    pa, pb = k_a / n_a, k_b / n_b
    la, ua = wilson(k_a, n_a)
    lb, ub = wilson(k_b, n_b)
    d = pb - pa
    lo = d - math.sqrt((pb - lb) ** 2 + (ua - pa) ** 2)
    hi = d + math.sqrt((ub - pb) ** 2 + (pa - la) ** 2)
    return d, lo, hi


def kaplan_meier_median(times, events) -> float:
    """The Kaplan–Meier median of times where ``events`` is False for a censored time (the run
    never got there within its budget): the first time at which the survival estimate drops to
    0.5 or below; ``inf`` when it never does (more than half censored before the median)."""
    t = np.asarray(times, float)
    e = np.asarray(events, bool)
    s = 1.0
    for u in np.unique(t[e]):
        at_risk = np.sum(t >= u)
        d = np.sum((t == u) & e)
        s *= 1 - d / at_risk
        if s <= 0.5 + 1e-12:
            return float(u)
    return math.inf
