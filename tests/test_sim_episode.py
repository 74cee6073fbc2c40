"""slamnav.sim.episode: the recorder and the scripted observation-only rule of book chapter 1."""

import gymnasium as gym
import numpy as np
import pytest

import slamnav  # noqa: F401  (registers the environments)
from slamnav.sim.episode import record_episode, seek_target


def test_seek_target_turns_towards_the_bearing_and_brakes_for_obstacles():
    free = np.r_[np.full(10, 2.0), 1.0, 0.5, 0.0, 0.0]          # target ahead-left, nothing near
    v, w = seek_target(free)
    assert v > 0.15 and w > 0
    blocked = free.copy()
    blocked[3:7] = 0.3                                         # something close straight ahead
    blocked[:5] = 0.5                                          # the right side is more cluttered
    v2, w2 = seek_target(blocked)
    assert v2 < v and w2 == 1.0                                # slow, and turn left (the freer side)


def test_record_episode_reaches_an_open_target_and_keeps_consistent_arrays():
    env = gym.make("slamnav/Nav-Env1-v0")
    ep = record_episode(env, seed=0, options={"target": (1.2, -1.5)})
    assert ep.outcome == "reached"
    T = ep.steps
    assert ep.poses.shape == (T + 1, 3) and ep.odom.shape == (T + 1, 3) and ep.ranges.shape == (T + 1, 10)
    assert ep.actions.shape == (T, 2) and ep.rewards.shape == (T,)
    assert np.hypot(*(ep.poses[-1, :2] - np.array(ep.target))) < 0.2
    assert np.all((ep.actions[:, 0] >= 0) & (ep.actions[:, 0] <= 0.25))
    assert ep.odometry_error()[0] == 0 and ep.odometry_error()[-1] > 0      # drift from zero


def test_exact_odometry_has_no_drift_and_dense_scans_are_kept():
    env = gym.make("slamnav/Nav-Env1-v0", odom_noise=(0, 0, 0, 0))
    ep = record_episode(env, seed=3, options={"target": (1.2, -1.5)}, max_steps=20, dense=True)
    assert np.allclose(ep.odometry_error(), 0, atol=1e-9)
    assert len(ep.dense) == ep.steps + 1 and len(ep.dense[0][0]) == 180
    with pytest.raises(ValueError, match="max_steps"):
        record_episode(env, max_steps=0)
