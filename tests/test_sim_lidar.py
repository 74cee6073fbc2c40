"""The vectorised lidar against a brute-force pymunk reference, and its noise conventions."""

import math

import numpy as np
import pymunk
import pytest

from slamnav.sim import Lidar, LidarConfig, load_layout


def pymunk_reference(layout):
    space = pymunk.Space()
    for x0, y0, x1, y1 in layout.segments:
        space.add(pymunk.Segment(space.static_body, (x0, y0), (x1, y1), 0.0))
    for x, y, r in layout.circles:
        space.add(pymunk.Circle(space.static_body, r, (x, y)))
    def cast(x, y, heading, max_range):
        end = (x + max_range * math.cos(heading), y + max_range * math.sin(heading))
        hit = space.segment_query_first((x, y), end, 0.0, pymunk.ShapeFilter())
        return np.inf if hit is None else hit.alpha * max_range
    return cast


@pytest.mark.parametrize("name", ["env1", "env2", "tour"])
def test_ranges_match_pymunk_segment_queries(name):
    layout = load_layout(name)
    ref = pymunk_reference(layout)
    rng = np.random.default_rng(42)
    angles = LidarConfig(beams=37, fov=2 * math.pi).angles
    xmin, ymin, xmax, ymax = layout.bounds
    n_poses = 0
    while n_poses < 40:
        x, y = rng.uniform(xmin, xmax), rng.uniform(ymin, ymax)
        if not layout.is_free(x, y, 0.05):
            continue
        th = rng.uniform(-math.pi, math.pi)
        ours = layout.cast(x, y, th, angles, 3.0)
        theirs = np.array([ref(x, y, th + a, 3.0) for a in angles])
        np.testing.assert_array_equal(np.isfinite(ours), np.isfinite(theirs))
        fin = np.isfinite(ours)
        np.testing.assert_allclose(ours[fin], theirs[fin], atol=1e-6)
        n_poses += 1


def test_policy_scan_conventions():
    cfg = LidarConfig()                                      # the thesis's 10 beams over 180°
    assert cfg.beams == 10 and cfg.angles[0] == pytest.approx(-math.pi / 2) and cfg.angles[-1] == pytest.approx(math.pi / 2)
    layout = load_layout("env1")
    lidar = Lidar(cfg, layout.segments, layout.circles)
    # facing the frontal box from 1.0 m: the middle beams see it; beams along the walls see nothing
    r = lidar.scan(0.0, -1.7, math.pi / 2)
    assert np.isinf(r).any()                                 # no return: inf, not max range
    assert (r[np.isfinite(r)] <= cfg.max_range).all()
    # at 0.1 m from the bottom wall the backward-facing... the side beams: closer than min → min
    r = lidar.scan(-1.9, 0.0, math.pi / 2)                   # 0.1 m from the left wall
    assert r[-1] == pytest.approx(cfg.min_range)             # leftmost beam points at the wall


def test_noise_and_dropout_are_seeded_and_shaped():
    layout = load_layout("env1")
    cfg = LidarConfig(beams=200, fov=math.pi, noise_std=0.02, dropout=0.1)
    lidar = Lidar(cfg, layout.segments, layout.circles)
    clean = Lidar(LidarConfig(beams=200, fov=math.pi), layout.segments, layout.circles).scan(0, 0, 0)
    a = lidar.scan(0.0, 0.0, 0.0, np.random.default_rng(3))
    b = lidar.scan(0.0, 0.0, 0.0, np.random.default_rng(3))
    c = lidar.scan(0.0, 0.0, 0.0, np.random.default_rng(4))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    both = np.isfinite(a) & np.isfinite(clean)
    err = a[both] - clean[both]
    assert 0.01 < err.std() < 0.03 and abs(err.mean()) < 0.01
    dropped = np.isinf(a) & np.isfinite(clean)
    assert 5 <= dropped.sum() <= 40                          # ≈ 10 % of the returns


def test_bad_lidar_config():
    with pytest.raises(ValueError, match="dropout"):
        LidarConfig(dropout=1.5)
    with pytest.raises(ValueError, match="min_range"):
        LidarConfig(min_range=3.0, max_range=2.0)
