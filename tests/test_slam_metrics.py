"""Evaluation helpers: pose error with angle wrap-around, and map precision / recall with a
matching tolerance, on hand-made rasters."""

import math

import numpy as np
import pytest

from slamnav.slam.metrics import map_quality, obstacle_surface, pose_errors


def test_pose_errors_wrap_the_heading():
    pos, hdg = pose_errors(np.array([[1.0, 1.0, math.pi - 0.1]]), np.array([[1.3, 1.4, -math.pi + 0.1]]))
    assert pos[0] == pytest.approx(0.5)
    assert hdg[0] == pytest.approx(0.2)


def room(n=8):
    """An n × n raster: the border ring and a 2 × 2 block are obstacles."""
    t = np.zeros((n, n), dtype=bool)
    t[0, :] = t[-1, :] = t[:, 0] = t[:, -1] = True
    t[3:5, 3:5] = True
    return t


def test_surface_excludes_interiors_and_cells_only_outside_the_map_touches():
    t = np.zeros((5, 5), dtype=bool)
    t[1:4, 1:4] = True
    s = obstacle_surface(t)
    assert s.sum() == 8 and not s[2, 2]           # the 3 × 3 block's centre is never seen
    assert obstacle_surface(np.ones((3, 3), dtype=bool)).sum() == 0


def test_a_perfect_map_scores_one_and_a_shifted_one_needs_the_tolerance():
    t = room()
    prob = np.where(t, 0.9, 0.2)
    q = map_quality(prob, t, tolerance=0)
    assert (q.precision, q.recall, q.recall_seen, q.free_observed) == (1.0, 1.0, 1.0, 1.0)
    # the inner block mapped one cell to the right: 2 of its 4 cells land on free space
    shifted = np.where(t, 0.9, 0.2)
    shifted[3:5, 3:5] = 0.2
    shifted[3:5, 4:6] = 0.9
    q0 = map_quality(shifted, t, tolerance=0)
    n_occ = t.sum()                                # 28 ring + 4 block = 32 occupied either way
    assert q0.n_occupied == n_occ
    assert q0.precision == pytest.approx((n_occ - 2) / n_occ)
    # surface: 28 ring cells (all have a free neighbour) + 4 block cells; 2 block cells unmatched
    assert q0.recall == pytest.approx((q0.n_surface - 2) / q0.n_surface)
    q1 = map_quality(shifted, t, tolerance=1)
    assert q1.precision == 1.0 and q1.recall == 1.0


def test_unobserved_walls_and_spurious_cells():
    t = room()
    prob = np.full(t.shape, 0.5)                   # nothing observed …
    prob[1:7, 1:4] = 0.2                           # … but the left part of the room
    prob[1:7, 0] = 0.9                             # and its wall
    prob[6, 6] = 0.9                               # plus one spurious obstacle cell in free space
    q = map_quality(prob, t, tolerance=0)
    assert q.n_occupied == 7 and q.precision == pytest.approx(6 / 7)
    assert q.recall == pytest.approx(6 / q.n_surface)
    assert q.recall_seen > q.recall               # the seen part of the surface is mostly mapped
    assert q.free_observed == pytest.approx(16 / (~t).sum())   # 18 cells marked free, 2 of them the block
    with pytest.raises(ValueError, match="shape"):
        map_quality(prob[:-1], t)
