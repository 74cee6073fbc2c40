"""The evaluation protocol on hand-made policies, where the answers are known."""

import math

import numpy as np
import pytest

from slamnav.evaluate import evaluate_policy, evaluation_targets, run_episode, summarize, waypoint_tour
from slamnav.sim import NavEnv


def go_to_target(obs):
    """A scripted controller: turn towards the target, drive at full speed once facing it."""
    bearing = float(obs[11])
    return np.array([0.25 if abs(bearing) < 0.2 else 0.0, np.clip(2.0 * bearing, -1, 1)], np.float32)


def test_straight_ahead_targets_take_the_expected_actions():
    env = NavEnv(layout="env1", max_steps=400, lidar_noise=0.0, odom_noise=(0, 0, 0, 0))
    x, y, _ = env.layout.start_poses[0]                    # (0, −2.3) facing +y; the box is 1.6 m ahead
    dists = [0.5, 0.8, 1.0, 1.2]
    summary, eps = evaluate_policy(env, go_to_target, [(x, y + d) for d in dists])
    assert summary["success_ratio"] == 1.0 and summary["reached"] == 4
    # full speed covers 0.05 m per 0.2 s step; the first step loses 0.05 m to acceleration,
    # and the episode ends once d < 0.2 m: ⌈(d − 0.2) / 0.05⌉ + 1 actions
    expected = [math.ceil(round((d - 0.2) / 0.05, 6)) + 1 for d in dists]
    assert [e["actions"] for e in eps] == expected
    assert summary["actions_mean"] == pytest.approx(np.mean(expected))
    assert summary["actions_std"] == pytest.approx(np.std(expected))
    for e, d in zip(eps, dists):
        assert e["path_length"] == pytest.approx(d - 0.2, abs=0.06)


def test_blocked_target_fails_and_counts():
    env = NavEnv(layout="env1", max_steps=60)
    env1 = env.layout
    behind_box = env1.targets["exp1"]                     # straight through the frontal box: crash
    summary, eps = evaluate_policy(env, go_to_target, [behind_box, (0.0, -1.5)])
    assert [e["outcome"] for e in eps] == ["crashed", "reached"]
    assert summary["success_ratio"] == 0.5 and summary["crashed"] == 1
    still = lambda obs: np.zeros(2, np.float32)            # noqa: E731
    summary, eps = evaluate_policy(env, still, [(0.0, -1.5)])
    assert eps[0]["outcome"] == "timeout" and eps[0]["actions"] == 60 and math.isnan(summary["actions_mean"])


def test_evaluation_targets_are_fixed_free_and_reachable():
    env = NavEnv(layout="env2")
    a = evaluation_targets(env, 100, seed=5)
    assert a == evaluation_targets(NavEnv(layout="env2"), 100, seed=5)
    assert a != evaluation_targets(env, 100, seed=6)
    start = env.layout.start_poses[0]
    for t in a:
        assert env.layout.is_free(*t, env.config.robot.radius)
        assert env.free_space.reachable(start, t)


def test_waypoint_tour_on_an_open_arena(tmp_path):
    path = tmp_path / "open.toml"
    path.write_text('name = "open"\nsize = [4.0, 4.0]\nstart_poses = [[-1.5, -1.5, 0.0]]\n'
                    'waypoints = [[1.5, -1.5], [1.5, 1.5], [-1.5, 1.5]]\n')
    env = NavEnv(layout=str(path), max_steps=400)
    res = waypoint_tour(env, go_to_target)
    assert res["completed"] and res["reached"] == 3 and res["failed_at"] is None
    # three 3 m legs, each stopping 0.2 m short of its waypoint (the next leg starts there)
    assert 8.0 < res["distance"] < 9.3
    # a tour whose second waypoint sits behind a wall it cannot pass fails there
    env = NavEnv(layout="env1", max_steps=100)
    res = waypoint_tour(env, go_to_target, waypoints=[(0.0, -1.5), env.layout.targets["exp1"], (1.5, 2.5)])
    assert not res["completed"] and res["failed_at"] == 2 and res["failure"] == "crashed"


def test_summary_of_nothing_reached():
    s = summarize([{"outcome": "crashed", "actions": 3, "path_length": 0.1}])
    assert s["success_ratio"] == 0 and math.isnan(s["actions_mean"])
