"""Statistics over seeds: interquartile mean, stratified-bootstrap confidence intervals, and the
difference and relative change between two arms. The verdict rules that read these intervals
are :mod:`slamnav.experiments.verdicts`.

Definitions follow rliable (Agarwal et al., "Deep RL at the edge of the statistical precipice",
NeurIPS 2021):

* **IQM** — the interquartile mean: sort the n scores, drop ⌊n/4⌋ from each end, average the
  rest (rliable computes it as ``scipy.stats.trim_mean(x, 0.25)``, which is exactly this).
* **Stratified bootstrap** — resample runs *with replacement within each task* (stratum), keep
  the number of runs per task, recompute the aggregate; the 2.5 % and 97.5 % percentiles of
  ``reps`` such replicates are the 95 % interval (percentile bootstrap). With one task it is
  the ordinary bootstrap over seeds.
* **Relative change** of arm B against arm A — ``agg(B) / agg(A) − 1``, with both arms
  resampled independently in each replicate, so the interval carries the uncertainty of both.

Every function takes a ``numpy.random.Generator`` or a seed; nothing touches a global RNG.
"""

from __future__ import annotations

import math

import numpy as np


def iqm(x) -> float:
    """Interquartile mean of ``x``: the mean of the sorted values after dropping ⌊n/4⌋ from
    each end (so 10 seeds average the middle 6)."""
    x = np.sort(np.asarray(x, dtype=np.float64).ravel())
    n = x.size
    if n == 0:
        return math.nan
    cut = n // 4
    return float(x[cut:n - cut].mean())


def mean(x) -> float:
    return float(np.mean(np.asarray(x, dtype=np.float64)))


def median(x) -> float:
    return float(np.median(np.asarray(x, dtype=np.float64)))


AGGREGATES = {"iqm": iqm, "mean": mean, "median": median}


def _rng(rng):
    return rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)


def stratified_bootstrap(scores, aggregate="iqm", reps: int = 2000, rng=0, per_task: bool = False):
    """Replicates of ``aggregate`` over ``scores``.

    ``scores`` is a 1-D array of runs, or a 2-D array (runs × tasks): each replicate resamples
    the runs of every task independently (the strata), then aggregates all resampled scores
    (or, with ``per_task``, returns one column per task)."""
    agg = AGGREGATES[aggregate] if isinstance(aggregate, str) else aggregate
    s = np.asarray(scores, dtype=np.float64)
    if s.ndim == 1:
        s = s[:, None]
    n, m = s.shape
    g = _rng(rng)
    idx = g.integers(0, n, size=(reps, n, m))
    samples = np.take_along_axis(np.broadcast_to(s, (reps, n, m)), idx, axis=1)
    if per_task:
        return np.array([[agg(samples[r, :, j]) for j in range(m)] for r in range(reps)])
    flat = samples.reshape(reps, n * m)
    if agg is AGGREGATES["iqm"]:                       # vectorised forms of the named aggregates
        cut = (n * m) // 4
        return np.sort(flat, axis=1)[:, cut:n * m - cut].mean(axis=1)
    if agg is AGGREGATES["mean"]:
        return flat.mean(axis=1)
    return np.array([agg(row) for row in flat])


def interval(scores, aggregate="iqm", confidence: float = 0.95, reps: int = 2000, rng=0):
    """(point estimate, lower, upper) of ``aggregate`` with a percentile stratified bootstrap."""
    agg = AGGREGATES[aggregate] if isinstance(aggregate, str) else aggregate
    point = agg(np.asarray(scores, dtype=np.float64).ravel())
    if np.asarray(scores).size < 2:
        return point, math.nan, math.nan
    reps_ = stratified_bootstrap(scores, agg, reps, rng)
    a = (1 - confidence) / 2
    lo, hi = np.nanpercentile(reps_, [100 * a, 100 * (1 - a)])
    return point, float(lo), float(hi)


def _two_arm(a, b, combine, aggregate, confidence, reps, rng):
    agg = AGGREGATES[aggregate] if isinstance(aggregate, str) else aggregate
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        point = float(combine(np.float64(agg(a)), np.float64(agg(b))))
    if a.size < 2 or b.size < 2:
        return point, math.nan, math.nan
    g = _rng(rng)
    ra = stratified_bootstrap(a, agg, reps, g)
    rb = stratified_bootstrap(b, agg, reps, g)
    with np.errstate(divide="ignore", invalid="ignore"):
        rep = combine(ra, rb)
    rep = rep[np.isfinite(rep)]
    if rep.size == 0:
        return point, math.nan, math.nan
    al = (1 - confidence) / 2
    lo, hi = np.percentile(rep, [100 * al, 100 * (1 - al)])
    return point, float(lo), float(hi)


def difference(a, b, aggregate="iqm", confidence: float = 0.95, reps: int = 2000, rng=0):
    """``agg(b) − agg(a)`` with its interval (both arms resampled independently)."""
    return _two_arm(a, b, lambda x, y: y - x, aggregate, confidence, reps, rng)


def relative_change(a, b, aggregate="iqm", confidence: float = 0.95, reps: int = 2000, rng=0):
    """``agg(b) / agg(a) − 1`` of arm ``b`` against baseline arm ``a``, with its interval.
    Returns (point, lower, upper) as fractions (−0.35 = 35 % fewer)."""
    return _two_arm(a, b, lambda x, y: y / x - 1, aggregate, confidence, reps, rng)
