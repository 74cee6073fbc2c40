"""Compiled passes over one map for the map term (:mod:`slamnav.slam_loop`): how many cells
moved since a reference, and the summary the reward map is built from. Each is one pass over
the int16 cells, reading the probabilities from tables over every int16 value (index
u + 32768), so they give the numbers the float64 probabilities give: the same cells, and
sums equal up to the order of addition (value by value here, cell by cell there)."""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def count_changed_kernel(units, p_table, ref, threshold):
    """Cells of ``units`` (ny, nx) int16 whose probability differs from ``ref`` (ny, nx)
    float64 by more than ``threshold``."""
    n = 0
    for i in range(units.shape[0]):
        for j in range(units.shape[1]):
            if abs(p_table[np.int64(units[i, j]) + 32768] - ref[i, j]) > threshold:
                n += 1
    return n


@numba.njit(cache=True)
def count_changed_units_kernel(units, p_table, ref, threshold):
    """The same as :func:`count_changed_kernel` against a reference kept as int16 units."""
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


@numba.njit(cache=True)
def count_changed_blocks_kernel(units, ref, p_table, threshold, masks, ref_masks, whole, bw):
    """:func:`count_changed_units_kernel` block by block: ``masks`` / ``ref_masks`` ((bh·bw,)
    uint64) mark the cells at l_min of the map and of the reference in 8 × 8 blocks of the
    *padded* grid (cell (i, j) of ``units`` is padded cell (i + 1, j + 1)); a block all at
    l_min in both has no changed cell and is not read."""
    ny, nx = units.shape
    n = 0
    for b in range(masks.shape[0]):
        if masks[b] == whole[b] and ref_masks[b] == whole[b]:
            continue
        bv = b // bw
        bu = b - bv * bw
        for pr in range(max(bv * 8, 1), min(bv * 8 + 8, ny + 1)):
            for pc in range(max(bu * 8, 1), min(bu * 8 + 8, nx + 1)):
                a = units[pr - 1, pc - 1]
                r = ref[pr - 1, pc - 1]
                if a != r and abs(p_table[np.int64(a) + 32768] - p_table[np.int64(r) + 32768]) > threshold:
                    n += 1
    return n


@numba.njit(cache=True)
def summary_blocks_kernel(units, p_table, log_sure, occupied, cells, masks, whole, bw, lo):
    """:func:`summary_kernel` block by block (``masks`` as in
    :func:`count_changed_blocks_kernel`): a block all at ``lo`` adds its cells' log max(p,
    1 − p) at once and holds no occupied cell. The occupied cells come out block by block
    (the caller puts them in raster order); the sums are :func:`summary_kernel`'s exactly
    (both sum value by value, :func:`_histogram_sums`)."""
    ny, nx = units.shape
    n = 0
    hist = np.zeros(65536, dtype=np.int64)
    for b in range(masks.shape[0]):
        bv = b // bw
        bu = b - bv * bw
        r0, r1 = max(bv * 8, 1), min(bv * 8 + 8, ny + 1)
        c0, c1 = max(bu * 8, 1), min(bu * 8 + 8, nx + 1)
        if r0 >= r1 or c0 >= c1:
            continue
        if masks[b] == whole[b]:
            hist[np.int64(lo) + 32768] += (r1 - r0) * (c1 - c0)
            continue
        for pr in range(r0, r1):
            for pc in range(c0, c1):
                u = np.int64(units[pr - 1, pc - 1]) + 32768
                if p_table[u] > occupied:
                    cells[n, 0] = pr - 1
                    cells[n, 1] = pc - 1
                    n += 1
                hist[u] += 1
    total, seen, n_seen = _histogram_sums(hist, log_sure)
    return n, total, seen, n_seen
