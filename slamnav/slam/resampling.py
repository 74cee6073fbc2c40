"""Importance weights in log space, the effective sample size and selective resampling
(thesis §4.2.1.1, eq. 4.9).

Weights are kept as log-weights ``log w^(n)`` so a product of many small likelihoods never
underflows; normalising is a log-sum-exp:

    w̃^(n) = w^(n) / Σ_m w^(m) = exp(log w^(n) − logsumexp(log w)).

The effective number of particles (eq. 4.9) is

    n_eff = 1 / Σ_n (w̃^(n))²,

N for uniform weights and 1 when one particle carries all the weight. The filter resamples
only when n_eff < threshold·N (threshold ½, as the thesis takes from Doucet et al.).

The resamplers are filterpy's (``filterpy.monte_carlo``: systematic, stratified, multinomial,
residual), re-stated so that their uniform draws come from *our* ``numpy.random.Generator``.
filterpy's functions call ``numpy.random.random`` — bound when filterpy is imported — so the
only way to feed them a Generator would be to overwrite a global of a third-party module for
the duration of each call: a process-wide side effect, unsafe with threads, and invisible to
anyone else using filterpy. The algorithms are a few lines each; given the same uniform
numbers, systematic, stratified and multinomial return exactly filterpy's indices
(``tests/test_slam_rbpf.py`` checks this by feeding filterpy the same draws). Residual
resampling deliberately differs: filterpy 2.0.0 computes the residual as ``w − ⌊Nw⌋``
instead of ``Nw − ⌊Nw⌋``, negative for any particle with w > 1/N (rlabbe/filterpy#290). Systematic resampling, the default, places N pointers
(u + k)/N, k = 0…N−1, with one u ~ U[0, 1), on the cumulative weights (Kitagawa 1996): a
particle of weight w̃ is drawn ⌊Nw̃⌋ or ⌈Nw̃⌉ times, the lowest variance of the four.
"""

from __future__ import annotations

import numpy as np


def normalize_log_weights(log_w):
    """log w̃ = log w − logsumexp(log w): normalised weights in log space (no underflow)."""
    log_w = np.asarray(log_w, dtype=np.float64)
    top = np.max(log_w)
    if not np.isfinite(top):
        raise ValueError(f"log-weights have no finite maximum ({top}); the filter has lost every particle")
    return log_w - (top + np.log(np.sum(np.exp(log_w - top))))


def effective_sample_size(log_w) -> float:
    """n_eff = 1 / Σ_n (w̃^(n))² (eq. 4.9): N for equal weights, 1 for a single survivor."""
    w = np.exp(normalize_log_weights(log_w))
    return float(1.0 / np.sum(w * w))


def _pointers_to_indices(weights: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """Index of the particle whose cumulative-weight interval holds each sorted position
    (filterpy's while-loop, as a binary search). The cumulative sum's last entry is set to 1
    (round-off must not leave the last pointer out) and the index is clamped to N − 1: a
    pointer (u + N − 1)/N can itself round up to 1.0."""
    n = len(weights)
    cum = np.cumsum(weights)
    cum[-1] = 1.0
    return np.minimum(np.searchsorted(cum, positions, side="right"), n - 1).astype(np.int64)


def systematic_resample(weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Systematic resampling (Kitagawa 1996): N pointers (u + k)/N, k = 0…N−1, on the
    cumulative weights; particle n is drawn once per pointer in its interval.

    Draw contract: one ``rng.random()`` (u)."""
    n = len(weights)
    return _pointers_to_indices(np.asarray(weights, dtype=np.float64), (rng.random() + np.arange(n)) / n)


def stratified_resample(weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Stratified resampling: one pointer (u_k + k)/N, u_k ~ U[0, 1), in each stratum.

    Draw contract: one ``rng.random(N)``."""
    n = len(weights)
    return _pointers_to_indices(np.asarray(weights, dtype=np.float64), (rng.random(n) + np.arange(n)) / n)


def multinomial_resample(weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Multinomial resampling: N independent draws ∝ w̃ (Algorithm 6's "draw n with
    probability ∝ w")."""
    n = len(weights)
    cum = np.cumsum(np.asarray(weights, dtype=np.float64))
    cum[-1] = 1.0
    return np.searchsorted(cum, rng.random(n)).astype(np.int64)


def residual_resample(weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Residual resampling: ⌊N w̃⌋ copies of each particle deterministically, the remaining
    draws multinomial on the residual weights."""
    w = np.asarray(weights, dtype=np.float64)
    n = len(w)
    copies = np.floor(n * w).astype(np.int64)
    idx = np.repeat(np.arange(n), copies)
    rest = n - idx.size
    if rest:
        resid = n * w - copies
        resid /= resid.sum()
        cum = np.cumsum(resid)
        cum[-1] = 1.0
        idx = np.concatenate([idx, np.searchsorted(cum, rng.random(rest))])
    return idx.astype(np.int64)


RESAMPLERS = {
    "systematic": systematic_resample,
    "stratified": stratified_resample,
    "multinomial": multinomial_resample,
    "residual": residual_resample,
}


def selective_resample(log_w: np.ndarray, threshold: float, rng: np.random.Generator,
                       method: str = "systematic"):
    """Resample only if n_eff < threshold·N (§4.2.1.1, threshold ½), with the resampler named
    ``method`` (:data:`RESAMPLERS`). Returns (parent indices or None, n_eff).

    Draw contract: none when n_eff ≥ threshold·N; else the resampler's (systematic: one
    ``rng.random()``)."""
    n_eff = effective_sample_size(log_w)
    if n_eff >= threshold * len(log_w):
        return None, n_eff
    w = np.exp(normalize_log_weights(log_w))
    return RESAMPLERS[method](w, rng), n_eff
