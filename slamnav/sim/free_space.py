"""Where the robot can be: the footprint-inflated free-space raster and its connected parts.

A cell is free for the robot when its centre is farther than the robot's enclosing radius (plus
a margin) from every obstacle and wall. Two free cells are mutually reachable when a 4-connected
path of free cells joins them — the breadth-first flood fill done by ``scipy.ndimage.label`` —
which is how the environment guarantees a collision-free path from the start to every target it
samples.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from slamnav.sim.layout import Layout


class FreeSpace:
    """Free-space raster of ``layout`` for a robot needing ``clearance`` metres around its centre."""

    def __init__(self, layout: Layout, clearance: float, resolution: float = 0.05):
        self.layout, self.clearance, self.resolution = layout, float(clearance), float(resolution)
        self.free = layout.clearance_raster(resolution) > clearance
        self.labels, self.n_components = ndimage.label(self.free)   # 4-connectivity flood fill
        self.xs, self.ys = layout.cell_centers(resolution)
        self._cells = {}

    def cell(self, x: float, y: float) -> tuple[int, int]:
        xmin, ymin = self.layout.bounds[:2]
        i = int(np.clip((y - ymin) // self.resolution, 0, self.free.shape[0] - 1))
        j = int(np.clip((x - xmin) // self.resolution, 0, self.free.shape[1] - 1))
        return i, j

    def component(self, x: float, y: float) -> int:
        """Label of the free region containing (x, y) — or, when its own cell is just inside the
        inflation margin, of the nearest free cell within two cells; 0 if none."""
        i, j = self.cell(x, y)
        r = 2
        win = self.labels[max(i - r, 0):i + r + 1, max(j - r, 0):j + r + 1]
        if self.labels[i, j]:
            return int(self.labels[i, j])
        ii, jj = np.nonzero(win)
        if len(ii) == 0:
            return 0
        k = np.argmin((ii + max(i - r, 0) - i) ** 2 + (jj + max(j - r, 0) - j) ** 2)
        return int(win[ii[k], jj[k]])

    def reachable(self, a, b) -> bool:
        """True when a collision-free raster path joins points ``a`` and ``b``."""
        ca = self.component(*a[:2])
        return ca != 0 and ca == self.component(*b[:2])

    def sample(self, rng: np.random.Generator, component: int | None = None,
               avoid=None, min_distance: float = 0.0) -> tuple[float, float]:
        """A point uniform over the free cells (of ``component`` if given; else the largest
        region), jittered within its cell, at least ``min_distance`` from ``avoid``."""
        if component is None:
            sizes = np.bincount(self.labels.ravel())[1:]
            component = int(np.argmax(sizes)) + 1
        cells = self._cells.get(component)
        if cells is None:
            cells = self._cells[component] = np.argwhere(self.labels == component)
        if len(cells) == 0:
            raise ValueError(f"layout {self.layout.name!r} has no free space for the robot")
        for _ in range(1000):
            i, j = cells[rng.integers(len(cells))]
            h = self.resolution / 2
            x = self.xs[j] + rng.uniform(-h, h)
            y = self.ys[i] + rng.uniform(-h, h)
            if avoid is None or np.hypot(x - avoid[0], y - avoid[1]) >= min_distance:
                return float(x), float(y)
        raise ValueError(f"layout {self.layout.name!r}: no free point at least {min_distance} m "
                         f"from {tuple(avoid[:2])}")
