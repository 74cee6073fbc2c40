"""Lab 5 helpers (you may use these): the occupied cells of a grid, a mapped arena, a raster."""

from __future__ import annotations

import numpy as np

__all__ = ["occupied_cells", "arena_grid", "reward_surface"]


def occupied_cells(probabilities, bounds, resolution, occupied=0.65):
    """Centres ``(n, 2)`` of the cells with p > ``occupied`` (thesis §6.1: 0.65). Row 0 of the
    grid is at ymin; cell (i, j) is centred at (xmin + (j + 1/2) res, ymin + (i + 1/2) res)."""
    p = np.asarray(probabilities, dtype=np.float64)
    ii, jj = np.nonzero(p > occupied)
    return np.stack([bounds[0] + (jj + 0.5) * resolution, bounds[1] + (ii + 0.5) * resolution], axis=1)


def arena_grid(layout="env1", resolution=0.05, known=0.9, seed=0):
    """A made-up SLAM grid of a shipped arena: walls and obstacles at p = known, free space at
    1 - known, and a random quarter of the cells still unknown (0.5). Returns
    ``(probabilities, bounds, resolution)``."""
    from slamnav.sim import load_layout
    lay = load_layout(layout)
    free = lay.clearance_raster(resolution) > resolution / 2
    p = np.where(free, 1.0 - known, known)
    rng = np.random.default_rng(seed)
    p[rng.random(p.shape) < 0.25] = 0.5
    return p, tuple(lay.bounds), resolution


def reward_surface(fn, bounds, step=0.1):
    """``fn(x, y)`` on a grid of points over ``bounds`` (row 0 at ymin), for plotting."""
    xs = np.arange(bounds[0] + step / 2, bounds[2], step)
    ys = np.arange(bounds[1] + step / 2, bounds[3], step)
    return np.array([[fn(x, y) for x in xs] for y in ys])
