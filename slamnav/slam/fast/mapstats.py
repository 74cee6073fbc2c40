"""Compiled passes over one map for the map term (:mod:`slamnav.slam_loop`): how many cells
moved since a reference, and the summary the reward map is built from. Each is one pass over
the int16 cells, reading the probabilities from tables over every int16 value (index
u + 32768), so they give the numbers the float64 probabilities give: the same cells, and
sums equal up to the order of addition (value by value here, cell by cell there)."""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def count_changed_units_kernel(units, p_table, ref, threshold):
    """Cells of ``units`` (ny, nx) int16 whose probability differs from that of the same cell
    of ``ref`` (ny, nx) int16 by more than ``threshold``."""
    n = 0
    for i in range(units.shape[0]):
        for j in range(units.shape[1]):
            a = units[i, j]
            b = ref[i, j]
            if a != b and abs(p_table[np.int64(a) + 32768] - p_table[np.int64(b) + 32768]) > threshold:
                n += 1
    return n


@numba.njit(cache=True)
def _histogram_sums(hist, log_sure):
    """Σ log max(p, 1 − p) over the cells counted in ``hist`` (cells per int16 value, index
    u + 32768), over the observed ones (u ≠ 0), and their number — summed value by value, so
    the result does not depend on the order the cells were visited in."""
    total = 0.0
    seen = 0.0
    n_seen = 0
    for u in range(hist.shape[0]):
        if hist[u]:
            s = hist[u] * log_sure[u]
            total += s
            if u != 32768:
                seen += s
                n_seen += hist[u]
    return total, seen, n_seen


@numba.njit(cache=True)
def summary_kernel(units, p_table, log_sure, occupied, cells):
    """One pass: the cells with p > ``occupied`` written to ``cells`` ((ny·nx, 2) int64; row,
    column, in raster order), Σ log max(p, 1 − p) over all cells and over the observed ones
    (log-odds ≠ 0), and the number observed. Returns (n_occupied, sum_all, sum_observed,
    n_observed)."""
    n = 0
    hist = np.zeros(65536, dtype=np.int64)
    for i in range(units.shape[0]):
        for j in range(units.shape[1]):
            u = np.int64(units[i, j]) + 32768
            if p_table[u] > occupied:
                cells[n, 0] = i
                cells[n, 1] = j
                n += 1
            hist[u] += 1
    total, seen, n_seen = _histogram_sums(hist, log_sure)
    return n, total, seen, n_seen
