"""The whole filter on both engines: RBPF(engine="fast") against RBPF(engine="reference") on a
scripted drive through env2, fed the same odometry and scans from the same seed.

What must agree, and how closely: the decisions (which calls process a scan, which resample,
how many particles match) exactly; the maps (log-odds and mean hit points) bit for bit; the
particles and log-weights to the rounding that the fast scorer's beam-term table (≤ 1.2e-7 a
beam) and its summation order introduce — measured on this drive: particles within 4.4e-8 m
after 240 steps with 12 particles (1.1e-6 m after the whole 470-step lap with 30),
log-weights within 5e-6 (3.7e-4).
The tolerances below are those with a margin."""

import numpy as np
import pytest

from slamnav.demos import record_drive
from slamnav.slam import RBPF


def replay(frames, angles, bounds, n, res, **options):
    """Both engines along the recorded frames; the worst differences seen at any step."""
    fast = RBPF(bounds, res, n, 0, engine="fast", **options)
    ref = RBPF(bounds, res, n, 0, engine="reference", **options)
    worst = {"particles": 0.0, "log_weights": 0.0, "pose": 0.0, "matched": 0}
    for odom, _, ranges in frames:
        assert fast.update(odom, ranges, angles) == ref.update(odom, ranges, angles)
        assert (fast.last.matched, fast.last.resampled, fast.last.maps_copied) == \
               (ref.last.matched, ref.last.resampled, ref.last.maps_copied)
        np.testing.assert_array_equal(fast.maps.store, ref.maps.store)
        worst["particles"] = max(worst["particles"], float(np.abs(fast.particles - ref.particles).max()))
        worst["log_weights"] = max(worst["log_weights"], float(np.abs(fast.log_weights - ref.log_weights).max()))
        worst["pose"] = max(worst["pose"], float(np.abs(fast.pose - ref.pose).max()))
        worst["matched"] = max(worst["matched"], fast.last.matched)
    np.testing.assert_array_equal(fast.maps.hit_offset, ref.maps.hit_offset)
    assert fast.best == ref.best
    return fast, worst


@pytest.fixture(scope="module")
def lap():
    env, frames, angles = record_drive("env2", steps=1000)
    return env, frames, angles


def test_engines_agree_on_a_scripted_drive(lap):
    env, frames, angles = lap
    fast, worst = replay(frames[:241], angles, env.layout.bounds, 12, 0.05, max_range=env.config.dense_max_range)
    assert fast.n_scans > 40 and fast.n_resamples >= 2 and worst["matched"] == 12     # the drive exercised it all
    assert worst["particles"] < 1e-6 and worst["pose"] < 1e-6
    assert worst["log_weights"] < 1e-4


@pytest.mark.slow
@pytest.mark.parametrize("res,n,steps", [(0.05, 30, 1000), (0.01, 10, 200)])
def test_engines_agree_on_the_whole_lap_and_at_1_cm(lap, res, n, steps):
    env, frames, angles = lap
    fast, worst = replay(frames[:steps + 1], angles, env.layout.bounds, n, res, max_range=env.config.dense_max_range)
    assert fast.n_resamples >= 5
    assert worst["particles"] < 1e-5 and worst["pose"] < 1e-5
    assert worst["log_weights"] < 5e-3


def test_unknown_engine_is_refused_naming_it():
    with pytest.raises(ValueError, match="RBPF field 'engine' must be one of 'fast', 'reference', got 'numpy'"):
        RBPF((-2.0, -3.0, 2.0, 3.0), 0.05, 4, 0, engine="numpy")
