"""Evaluation helpers: pose error against ground truth, map quality against the layout's raster.

Pose error: the Euclidean position error ‖(x̂, ŷ) − (x, y)‖ and the absolute heading error
|wrap(θ̂ − θ)|, per pose.

Map quality, for a probability map p and the ground-truth raster G (True = obstacle or wall,
``Layout.occupancy_raster`` at the map's resolution), with the map's occupied cells
O = {p > 0.65} and free cells F = {p < 0.5}:

* **precision** = |O ∩ D_t(G)| / |O| — the fraction of mapped obstacle cells that lie within
  t cells (Chebyshev distance) of a true obstacle cell; D_t is dilation by a (2t+1)² square.
* **recall** = |S ∩ D_t(O)| / |S| over the obstacle *surface* S — true obstacle cells with a
  free 8-neighbour (a lidar sees only the outside of an obstacle; its interior is never
  observable, so counting it would cap recall far below 1 for reasons that are no error of
  the map). Cells outside the arena count as obstacle, so the arena's border ring is surface.
* **recall_seen**: the same over the surface cells within t + 1 cells of mapped free space —
  the surface the robot had a chance to see from where it drove.
* **free_observed** = |F ∩ ¬G| / |¬G|: how much of the true free space the map knows is free.

Why a tolerance t of one or two cells: the map is built from range readings with noise
(1 cm σ in the simulator), and a wall that lies on a cell boundary is hit on both sides of it;
an estimated pose off by a centimetre shifts every wall cell by up to one cell at 1–5 cm
resolution. A cell-exact comparison would grade those as errors; t = 1 accepts them and
still fails a map whose walls are doubled or displaced by two cells or more.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import cv2
import numpy as np

from slamnav.slam.motion import wrap


def pose_errors(estimate, truth):
    """(position error, |heading error|) for poses (..., 3); arrays of the leading shape."""
    e, t = np.asarray(estimate, dtype=np.float64), np.asarray(truth, dtype=np.float64)
    return np.hypot(e[..., 0] - t[..., 0], e[..., 1] - t[..., 1]), np.abs(wrap(e[..., 2] - t[..., 2]))


def _dilate(mask: np.ndarray, t: int) -> np.ndarray:
    if t <= 0:
        return mask.copy()
    k = np.ones((2 * t + 1, 2 * t + 1), dtype=np.uint8)
    return cv2.dilate(mask.astype(np.uint8), k, borderType=cv2.BORDER_CONSTANT, borderValue=0).astype(bool)


def obstacle_surface(truth: np.ndarray) -> np.ndarray:
    """True obstacle cells with at least one free 8-neighbour (outside the raster counts as
    obstacle)."""
    truth = np.asarray(truth, dtype=bool)
    free_near = _dilate(~truth, 1)
    return truth & free_near


@dataclass(frozen=True)
class MapQuality:
    precision: float
    recall: float
    recall_seen: float
    free_observed: float
    n_occupied: int
    n_surface: int
    tolerance: int

    def as_dict(self) -> dict:
        return asdict(self)


def _ratio(a: int, b: int) -> float:
    return float(a) / b if b else float("nan")


def map_quality(prob: np.ndarray, truth: np.ndarray, occupied_threshold: float = 0.65,
                free_threshold: float = 0.5, tolerance: int = 1) -> MapQuality:
    """Precision / recall of occupied cells and the observed free fraction (module docstring)."""
    prob, truth = np.asarray(prob, dtype=np.float64), np.asarray(truth, dtype=bool)
    if prob.shape != truth.shape:
        raise ValueError(f"map shape {prob.shape} does not match the ground-truth raster {truth.shape}")
    if not (isinstance(tolerance, int) and tolerance >= 0):
        raise ValueError(f"map quality field 'tolerance' must be a non-negative integer, got {tolerance!r}")
    occ = prob > occupied_threshold
    free = prob < free_threshold
    surface = obstacle_surface(truth)
    near_truth = _dilate(truth, tolerance)
    near_map = _dilate(occ, tolerance)
    seen = surface & _dilate(free, tolerance + 1)
    return MapQuality(
        precision=_ratio(np.count_nonzero(occ & near_truth), np.count_nonzero(occ)),
        recall=_ratio(np.count_nonzero(surface & near_map), np.count_nonzero(surface)),
        recall_seen=_ratio(np.count_nonzero(seen & near_map), np.count_nonzero(seen)),
        free_observed=_ratio(np.count_nonzero(free & ~truth), np.count_nonzero(~truth)),
        n_occupied=int(np.count_nonzero(occ)), n_surface=int(np.count_nonzero(surface)),
        tolerance=tolerance)
