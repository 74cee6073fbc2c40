"""The whole filter on both engines: RBPF(engine="fast") against RBPF(engine="reference") on a
scripted drive through env2, fed the same odometry and scans from the same seed.

The reference keeps float64 maps, the fast engine fixed-point ones (int16 log-odds, int8 hit
offsets: the bounds are stated in tests/test_slam_reference.py). From the same state, one
processed update agrees: the same decisions (which particles match, whether it resamples)
and the same particles and weights to the rounding of that storage. Along a whole drive the
rounding changes a hill-climbing move here and there and the two filters' particle sets part
(on this drive the first differing decision comes within the first 25 steps), so there the
test is that both track the robot alike and build the same map."""

import numpy as np
import pytest

from slamnav.demos import record_drive
from slamnav.slam import RBPF
from slamnav.slam.grid import LOGODDS_UNIT, OFFSET_SCALE


@pytest.fixture(scope="module")
def lap():
    env, frames, angles = record_drive("env2", steps=1000)
    return env, frames, angles


def as_reference_state(state: dict) -> dict:
    """A fast filter's state with its maps in the reference's float64 form (no padding ring)."""
    out = dict(state)
    out["log_odds"] = state["log_odds"][:, 1:-1, 1:-1] * LOGODDS_UNIT
    out["hit_offset"] = state["hit_offset"][:, 1:-1, 1:-1] / OFFSET_SCALE
    return out


@pytest.mark.parametrize("start, draw", [(40, True), (120, True), (200, True), (120, False)])
def test_one_processed_update_agrees_from_the_same_state(lap, start, draw):
    env, frames, angles = lap
    bounds, opts = env.layout.bounds, {"max_range": env.config.dense_max_range, "proposal_draw": draw}
    fast = RBPF(bounds, 0.05, 12, 0, engine="fast", **opts)
    for odom, _, ranges in frames[:start]:
        fast.update(odom, ranges, angles)
    ref = RBPF(bounds, 0.05, 12, 0, engine="reference", **opts)
    ref.load_state_dict(as_reference_state(fast.state_dict()))
    processed = 0
    for odom, _, ranges in frames[start:start + 40]:
        assert fast.update(odom, ranges, angles) == ref.update(odom, ranges, angles)
        if fast.last.processed:
            processed += 1
            break
    assert processed == 1 and fast.last.matched > 0
    assert (fast.last.matched, fast.last.resampled, fast.last.maps_copied) == \
           (ref.last.matched, ref.last.resampled, ref.last.maps_copied)
    assert fast.best == ref.best
    np.testing.assert_allclose(fast.particles, ref.particles, atol=1e-5, rtol=0)
    np.testing.assert_allclose(fast.log_weights, ref.log_weights, atol=1e-3, rtol=0)
    assert np.max(np.abs(fast.maps.units() * LOGODDS_UNIT - ref.maps.store)) <= 1e-9
    assert rng_draws_match(fast.rng, ref.rng)


def rng_draws_match(a, b) -> bool:
    """Both generators made the same draws: their next numbers are equal."""
    return a.bit_generator.state == b.bit_generator.state


def track(frames, angles, bounds, n, res, engine, **options):
    """The filter along the frames: its position error against the true pose at every step."""
    f = RBPF(bounds, res, n, 0, engine=engine, **options)
    err = [float(np.hypot(*(f.pose[:2] - np.asarray(true)[:2]))) for odom, true, ranges in frames
           if f.update(odom, ranges, angles) or True]
    return f, np.array(err)


def check_alike(lap, steps, n, res, mean_error, gap, agree):
    env, frames, angles = lap
    opts = {"max_range": env.config.dense_max_range}
    fast, e_fast = track(frames[:steps + 1], angles, env.layout.bounds, n, res, "fast", **opts)
    ref, e_ref = track(frames[:steps + 1], angles, env.layout.bounds, n, res, "reference", **opts)
    assert (fast.n_updates, fast.n_scans) == (ref.n_updates, ref.n_scans)      # the same scans processed
    assert fast.n_resamples >= 2 and ref.n_resamples >= 2
    assert e_fast.mean() < mean_error and e_ref.mean() < mean_error
    assert abs(e_fast.mean() - e_ref.mean()) < gap
    assert np.mean(fast.classes() == ref.classes()) > agree


def test_both_engines_track_a_drive_alike(lap):
    """240 steps, 12 particles, 5 cm (measured: mean errors 4.3 and 4.9 cm, the best maps'
    cell classes 98.6 % the same)."""
    check_alike(lap, 240, 12, 0.05, mean_error=0.07, gap=0.02, agree=0.97)


@pytest.mark.slow
@pytest.mark.parametrize("res,n,steps,agree", [(0.05, 30, 1000, 0.95), (0.01, 10, 200, 0.9)])
def test_both_engines_track_the_whole_lap_and_1_cm_alike(lap, res, n, steps, agree):
    """At 1 cm a wall is a line of 1 cm cells: a few millimetres between the two filters'
    poses moves it by a cell, so fewer cells agree (measured: 92.7 %)."""
    check_alike(lap, steps, n, res, mean_error=0.08, gap=0.03, agree=agree)


def test_unknown_engine_is_refused_naming_it():
    with pytest.raises(ValueError, match="RBPF field 'engine' must be one of 'fast', 'reference', got 'numpy'"):
        RBPF((-2.0, -3.0, 2.0, 3.0), 0.05, 4, 0, engine="numpy")


def test_a_state_of_the_other_engine_is_refused():
    fast = RBPF((-2.0, -3.0, 2.0, 3.0), 0.05, 4, 0)
    ref = RBPF((-2.0, -3.0, 2.0, 3.0), 0.05, 4, 0, engine="reference")
    with pytest.raises(ValueError, match="other engine"):
        ref.load_state_dict(fast.state_dict())
