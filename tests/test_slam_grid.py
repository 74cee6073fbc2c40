"""Occupancy grid (eq. 4.10): hand-computed inverse sensor model, log-odds accumulation and
clamping, world↔cell transforms, in-place copy-on-resample, map certainty (eq. 5.11)."""

import math

import numpy as np
import pytest

from slamnav.slam.grid import (FREE, OCCUPIED, UNKNOWN, GridGeometry, OccupancyMaps, SensorModel, classify,
                               log_map_posterior, map_certainty, place_parents, prepare_scan, sigmoid)

# a 1 m × 0.5 m strip of 10 × 5 cells of 0.1 m; the sensor sits at x = 0.03 in row 2, so the
# free-space samples at s = 0.05, 0.15, … land at x = 0.08, 0.18, … (columns 0, 1, …),
# never on a cell boundary.
GEOM = GridGeometry((0.0, 0.0, 1.0, 0.5), 0.1)
POSE = np.array([[0.03, 0.25, 0.0]])
OCC, FREE_U = 850, -400          # l_occ = 0.85, l_free = −0.4 in 0.001 units


def integrate(ranges, angles, n=1, sensor=None):
    maps = OccupancyMaps(GEOM, 1, sensor or SensorModel())
    for _ in range(n):
        maps.integrate(POSE, prepare_scan(np.array(ranges, float), np.array(angles, float), maps.sensor, GEOM.resolution))
    return maps


def test_inverse_sensor_model_on_one_beam():
    """Range 0.5 along +x: samples at 0.08 … 0.48 clear columns 0–4 once; the endpoint at
    0.53 is a hit in column 5; nothing else changes."""
    maps = integrate([0.5], [0.0])
    u = maps.units(0)
    expected = np.zeros((5, 10), dtype=np.int16)
    expected[2, :5] = FREE_U
    expected[2, 5] = OCC
    np.testing.assert_array_equal(u, expected)
    p = maps.probabilities(0)
    assert p[2, 5] == pytest.approx(1 / (1 + math.exp(-0.85)))      # 0.7006
    assert p[2, 0] == pytest.approx(1 / (1 + math.exp(0.4)))        # 0.4013
    assert p[0, 0] == 0.5


def test_no_return_clears_to_max_range_only_and_adds_no_hit():
    """A beam with no return (inf), or a return beyond the mapping range, clears the samples
    closer than max_range (0.05, 0.15, 0.25 → columns 0, 1, 2) and adds no hit."""
    sensor = SensorModel(max_range=0.35)
    for r in (np.inf, 0.9):
        u = integrate([r], [0.0], sensor=sensor).units(0)
        assert list(u[2]) == [FREE_U] * 3 + [0] * 7
        assert (u > 0).sum() == 0


def test_log_odds_accumulate_and_clamp():
    """Three scans add exactly 3·l_occ and 3·l_free; seven saturate at the clamps
    (l_max = 3.5, l_min = −2)."""
    u3 = integrate([0.5], [0.0], n=3).units(0)
    assert u3[2, 5] == 3 * OCC and u3[2, 0] == 3 * FREE_U
    u7 = integrate([0.5], [0.0], n=7).units(0)
    assert u7[2, 5] == 3500 and u7[2, 0] == -2000


def test_hit_wins_and_each_cell_updates_once_per_scan():
    """Two beams along +x, one ending at 0.2 (hit in column 2), one at 0.5 passing through
    column 2: the hit wins (+l_occ, not l_occ + l_free), and columns 0–1, crossed by both
    beams, are cleared once."""
    u = integrate([0.2, 0.5], [0.0, 0.0]).units(0)
    assert list(u[2]) == [FREE_U, FREE_U, OCC, FREE_U, FREE_U, OCC, 0, 0, 0, 0]


def test_hit_just_outside_the_bounds_is_kept_in_the_border_cell():
    """A wall on the map boundary plus range noise: an endpoint less than one cell outside
    stays in the border cell (and its mean hit point at the cell's outer edge); one farther
    out is dropped."""
    u = integrate([1.0], [0.0]).units(0)          # endpoint x = 1.03: 0.3 cells outside
    assert u[2, 9] == OCC
    maps = integrate([1.0], [0.0])
    assert maps.offsets(0)[2, 9, 0] == 127        # +0.5 cell: clipped to the cell's edge
    u = integrate([1.2], [0.0], sensor=SensorModel(max_range=2.0)).units(0)   # 1.23: 2.3 cells out
    assert (u > 0).sum() == 0 and u[2, 9] == FREE_U


def test_mean_hit_point_is_stored_and_averaged():
    """The first hit sets the cell's mean hit point; later hits move it a quarter of the way."""
    maps = OccupancyMaps(GEOM, 1)
    scan = prepare_scan(np.array([0.5]), np.array([0.0]), maps.sensor, 0.1)
    maps.integrate(POSE, scan)                     # endpoint x = 0.53, cell centre 0.55: −0.2 cell
    dx0 = maps.offsets(0)[2, 5, 0]
    assert dx0 == round((0.53 / 0.1 - 5 - 0.5) * 254)            # −0.2 cell → −51
    scan2 = prepare_scan(np.array([0.54]), np.array([0.0]), maps.sensor, 0.1)
    maps.integrate(POSE, scan2)                    # endpoint 0.57: +0.2 cell → +51
    assert maps.offsets(0)[2, 5, 0] == dx0 + round((51 - dx0) * 0.25)


def test_world_cell_transforms_match_the_layout_raster_convention():
    from slamnav.sim import load_layout
    layout = load_layout("env2")
    g = GridGeometry(layout.bounds, 0.05)
    assert g.shape == layout.occupancy_raster(0.05).shape == (120, 80)
    xs, ys = layout.cell_centers(0.05)
    i, j = np.meshgrid(np.arange(g.ny), np.arange(g.nx), indexing="ij")
    x, y = g.cell_to_world(i, j)
    np.testing.assert_allclose(x[0], xs)
    np.testing.assert_allclose(y[:, 0], ys)
    ii, jj = g.world_to_cell(x, y)
    np.testing.assert_array_equal(ii, i)
    np.testing.assert_array_equal(jj, j)
    assert g.world_to_cell(-1.999, -2.999) == (0, 0)                 # row 0 at ymin
    assert g.world_to_cell(1.999, -2.999) == (0, 79)
    assert g.world_to_cell(-1.999, 2.999) == (119, 0)
    assert not g.contains(*g.world_to_cell(2.01, 0.0))


def test_place_parents_keeps_drawn_parents_in_their_slots():
    assert list(place_parents([0, 0, 0, 1])) == [0, 1, 0, 0]
    assert list(place_parents([1, 1, 3, 3])) == [1, 1, 3, 3]
    rng = np.random.default_rng(0)
    for _ in range(50):
        parents = np.sort(rng.integers(0, 8, 8))
        placed = place_parents(parents)
        assert sorted(placed) == sorted(parents)                     # the same multiset
        drawn = np.unique(parents)
        assert np.all(placed[drawn] == drawn)                        # drawn parents stay put


def test_in_place_resample_copies_only_dropped_maps():
    maps = OccupancyMaps(GEOM, 4)
    for k in range(4):
        maps.store[k] = 10 * (k + 1)
        maps.hit_offset[k] = k
    placed = place_parents([0, 0, 0, 1])
    copied = maps.resample(placed)
    assert copied == 2
    assert [int(maps.store[k, 3, 3]) for k in range(4)] == [10, 20, 10, 10]
    assert [int(maps.hit_offset[k, 3, 3, 0]) for k in range(4)] == [0, 1, 0, 0]
    with pytest.raises(ValueError, match="place_parents"):
        maps.resample([1, 0, 0, 0])                                  # slot 0 overwritten while still a source


def test_classes_and_certainty_are_hand_computed():
    units = np.array([[0, 850, -400, 620, 619, -1]], dtype=np.int16)
    assert list(classify(units)[0]) == [UNKNOWN, OCCUPIED, FREE, OCCUPIED, UNKNOWN, FREE]
    # observed cells: every non-zero one; certainty = geometric mean of max(p, 1 − p)
    l = np.array([0.85, -0.4, 0.62, 0.619, -0.001])
    conf = np.maximum(sigmoid(l), 1 - sigmoid(l))
    assert map_certainty(units) == pytest.approx(float(np.exp(np.mean(np.log(conf)))))
    assert log_map_posterior(units) == pytest.approx(float(np.sum(np.log(conf)) + math.log(0.5)))
    empty = np.zeros((400, 600), dtype=np.int16)
    assert map_certainty(empty) == 0.5
    assert log_map_posterior(empty) == pytest.approx(240_000 * math.log(0.5))   # e^that underflows to 0


@pytest.mark.parametrize("field,value", [("l_occ", -0.5), ("l_free", 0.3), ("max_range", 0.0),
                                         ("l_max", 40.0), ("ray_step", 5.0)])
def test_sensor_model_rejects_bad_values_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        SensorModel(**{field: value})


def test_grid_geometry_rejects_bad_bounds_and_resolution():
    with pytest.raises(ValueError, match="bounds"):
        GridGeometry((1, 0, 0, 1), 0.1)
    with pytest.raises(ValueError, match="resolution"):
        GridGeometry((0, 0, 1, 1), -0.1)


def _random_drive(maps, rng, scans=40, resample_every=7, no_return=0.1):
    """Scans from random poses around three spots, a fraction ``no_return`` of the beams
    without a return, with resampling now and then."""
    g = maps.geometry
    angles = np.linspace(-math.pi / 2, math.pi / 2, 180)
    spots = rng.uniform([g.bounds[0] + 0.3, g.bounds[1] + 0.3], [g.bounds[2] - 0.3, g.bounds[3] - 0.3], (3, 2))
    for t in range(scans):
        centre = spots[t % 3] + rng.normal(0, 0.02, 2)
        poses = np.column_stack([centre + rng.normal(0, 0.01, (maps.n_maps, 2)),
                                 rng.uniform(-math.pi, math.pi) + rng.normal(0, 0.01, maps.n_maps)])
        ranges = rng.uniform(0.1, 1.2, angles.size)
        ranges[rng.random(angles.size) < no_return] = np.inf
        yield poses, prepare_scan(ranges, angles, maps.sensor, g.resolution)
        if t % resample_every == resample_every - 1:
            maps.resample(place_parents(rng.integers(0, maps.n_maps, maps.n_maps)))


def test_block_counts_follow_every_write_and_the_skips_change_nothing():
    """The per-block masks and counts the free update and the field skip by stay equal to a
    recount through integration and resampling, and the maps (and fields) equal those made
    without any skip."""
    from slamnav.slam.scanmatch import field_from_maps
    g = GridGeometry((-1.0, -1.0, 1.0, 1.5), 0.01)
    kept, plain = OccupancyMaps(g, 4), OccupancyMaps(g, 4)
    skipped = 0
    blocks_skipped = 0
    for (poses, scan), _ in zip(_random_drive(kept, np.random.default_rng(3), 60, no_return=0.8),
                                _random_drive(plain, np.random.default_rng(3), 60, no_return=0.8)):
        b = kept.blocks()
        skipped += int((b.full == np.tile(b.group_blocks, kept.n_maps)).sum())
        blocks_skipped += int((b.lo_mask == np.tile(b.whole, kept.n_maps)).sum())
        plain.blocks().lo_mask[:] = 0               # no cell looks at l_min: every sample is read
        plain.blocks().full[:] = 0
        kept.integrate(poses, scan)
        plain.integrate(poses, scan)
        assert np.array_equal(kept.padded(), plain.padded())
    assert skipped > 0 and blocks_skipped > skipped, "the drive saturated too little to test the skips"
    counts = kept.blocks()
    masks, occupied, full = counts.lo_mask.copy(), counts.occ_mask.copy(), counts.full.copy()
    kept.store                                      # handing out the array makes them stale
    fresh = kept.blocks()
    assert np.array_equal(fresh.lo_mask, masks) and np.array_equal(fresh.occ_mask, occupied)
    assert np.array_equal(fresh.full, full)
    assert occupied.any()
    window = (10, 240, 5, 190)
    a = field_from_maps(kept, 0, window, 5, 0.25)
    unmasked = OccupancyMaps(g, 4, counted_units=-1)     # its masks are for another threshold: not used
    unmasked.store[...] = kept.padded()
    unmasked.hit_offset[...] = kept.hit_offset
    b = field_from_maps(unmasked, 0, window, 5, 0.25)
    assert np.array_equal(a.labels, b.labels) and np.array_equal(a.hx, b.hx) and np.array_equal(a.hy, b.hy)


def test_writing_the_store_directly_is_seen_by_the_next_update():
    g = GridGeometry((-1.0, -1.0, 1.0, 1.0), 0.05)
    maps = OccupancyMaps(g, 1)
    angles = np.array([0.0])
    scan = prepare_scan(np.array([0.5]), angles, maps.sensor, g.resolution)
    for _ in range(8):
        maps.integrate(np.zeros((1, 3)), scan)       # the cells on the beam reach l_min
    maps.store[0, 1:-1, 1:-1] = 0                   # written from outside: everything unknown
    maps.integrate(np.zeros((1, 3)), scan)
    assert maps.units(0)[20, 22] == round(maps.sensor.l_free / 1e-3)


def test_map_summary_and_changed_cells_equal_the_probabilities_numbers():
    """The compiled passes the map term uses give the numbers the float64 probabilities give
    (RewardMap.refresh reads those)."""
    from slamnav.rewards import RewardMap
    g = GridGeometry((-1.0, -1.0, 1.0, 1.5), 0.01)
    maps = OccupancyMaps(g, 2)
    for poses, scan in _random_drive(maps, np.random.default_rng(5), scans=40, no_return=0.2):
        maps.integrate(poses, scan)
    arc = prepare_scan(np.full(180, 0.8), np.linspace(-math.pi / 2, math.pi / 2, 180), maps.sensor, g.resolution)
    for _ in range(5):                              # a wall seen five times: occupied cells
        maps.integrate(np.array([[0.0, 0.2, 0.3], [0.003, 0.2, 0.3]]), arc)
    p = maps.probabilities(1)
    slow, fast = RewardMap(g.bounds, g.resolution), RewardMap(g.bounds, g.resolution)
    slow.refresh(p)
    fast.set_summary(*maps.summary(1, fast.occupied))
    assert len(slow.cells) > 100 and np.array_equal(slow.cells, fast.cells)
    assert fast.log_posterior == pytest.approx(slow.log_posterior, rel=1e-10)
    assert fast.geometric_certainty == pytest.approx(slow.geometric_certainty, rel=1e-10)
    ref = maps.probabilities(0)
    for threshold in (0.0, 0.1, 0.25, 0.6):
        expect = int(np.count_nonzero(np.abs(p - ref) > threshold))
        assert maps.count_changed(1, ref, threshold) == expect          # against probabilities
        assert maps.count_changed(1, maps.snapshot(0), threshold) == expect   # against int16 units
    assert maps.count_changed(1, ref, 0.25) > 0
    from slamnav.slam.grid import units_summary
    again = RewardMap(g.bounds, g.resolution)
    again.set_summary(*units_summary(maps.snapshot(1), again.occupied))
    assert np.array_equal(again.cells, fast.cells)
    assert (again.log_posterior, again.geometric_certainty) == (fast.log_posterior, fast.geometric_certainty)


def _split_over_arrays(ranges, sensor, resolution):
    """prepare_scan's split written with numpy array operations."""
    hit = np.isfinite(ranges) & (ranges <= sensor.max_range) & (ranges >= 0)
    free_len = np.where(ranges < 0, 0.0, np.where(hit, ranges, sensor.max_range))
    step = sensor.ray_step * resolution
    n = np.maximum(np.ceil(free_len / step - 0.5), 0).astype(np.intp)
    ray_beam = np.repeat(np.arange(len(ranges)), n)
    ends = np.cumsum(n)
    first = ends - n
    dist = (np.arange(ray_beam.size) - np.repeat(first, n) + 0.5) * step
    some = n > 0
    return dict(hit_beams=np.flatnonzero(hit), hit_range=ranges[hit], ray_beam=ray_beam, ray_dist=dist,
                ray_cells=dist / resolution, ray_starts=first[some], ray_ends=ends[some])


def test_prepare_scan_is_the_array_form_exactly():
    """The compiled split gives exactly the arrays (values and integer types) of the same rule
    over numpy arrays: returns, no-returns (inf), zero and negative ranges, returns beyond
    max_range, at 1, 3 and 5 cm and with samples every ½, 1 and 2 cells."""
    rng = np.random.default_rng(4)
    for _ in range(200):
        b = int(rng.integers(1, 400))
        ranges = rng.uniform(-0.5, 3.0, b)
        ranges[rng.random(b) < 0.1] = np.inf
        ranges[rng.random(b) < 0.05] = 0.0
        sensor = SensorModel(max_range=float(rng.uniform(0.5, 3.0)), ray_step=float(rng.choice([0.5, 1.0, 2.0])))
        resolution = float(rng.choice([0.01, 0.03, 0.05]))
        scan = prepare_scan(ranges, np.linspace(-3, 3, b), sensor, resolution)
        assert scan.ray_step == sensor.ray_step * resolution
        for name, want in _split_over_arrays(ranges, sensor, resolution).items():
            got = getattr(scan, name)
            assert got.dtype == want.dtype, name
            np.testing.assert_array_equal(got, want, err_msg=name)
