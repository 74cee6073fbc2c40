"""NavEnv: the gymnasium interface, targets, seeding, odometry, rewards and rendering."""

import math
from collections import deque

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import slamnav  # noqa: F401  (registers the environments)
from slamnav.rewards import ExpDistanceReward
from slamnav.sim.registration import ENV_IDS
from slamnav.viz.scene import ROBOT, TARGET, SceneTransform


def bfs_reachable(free: np.ndarray, start: tuple[int, int]) -> np.ndarray:
    """Plain breadth-first search over a boolean raster (an independent check of the env's
    flood fill)."""
    seen = np.zeros_like(free)
    q = deque([start])
    seen[start] = True
    while q:
        i, j = q.popleft()
        for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            a, b = i + di, j + dj
            if 0 <= a < free.shape[0] and 0 <= b < free.shape[1] and free[a, b] and not seen[a, b]:
                seen[a, b] = True
                q.append((a, b))
    return seen


@pytest.mark.parametrize("env_id", list(ENV_IDS))
def test_check_env_passes(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    check_env(env.unwrapped)
    assert env.observation_space.shape == (14,) and env.observation_space.dtype == np.float32
    np.testing.assert_array_equal(env.action_space.low, [0.0, -1.0])
    np.testing.assert_array_equal(env.action_space.high, [0.25, 1.0])


def test_observation_layout():
    env = gym.make("slamnav/Nav-Env1-v0")
    obs, info = env.reset(seed=0, options={"target": (1.0, -2.3)})
    x, y, th = info["pose"]                                # (0, −2.3) facing +y
    assert obs[10] == pytest.approx(1.0, abs=1e-6)          # distance
    assert obs[11] == pytest.approx(-math.pi / 2, abs=1e-6) # target to the right
    assert obs[12] == 0 and obs[13] == 0                    # no action yet
    obs, *_ = env.step(np.array([5.0, -3.0]))               # clipped to the bounds
    assert obs[12] == pytest.approx(0.25) and obs[13] == pytest.approx(-1.0)
    assert np.all(obs[:10] <= 2.0) and np.all(obs[:10] >= 0.2)
    assert env.observation_space.contains(obs)


@pytest.mark.parametrize("env_id", list(ENV_IDS))
def test_sampled_targets_are_free_and_reachable(env_id):
    env = gym.make(env_id)
    u = env.unwrapped
    fs = u.free_space
    for k in range(60):
        obs, info = env.reset(seed=k)
        tx, ty = info["target"]
        assert u.layout.is_free(tx, ty, u.config.robot.radius)
        reach = bfs_reachable(fs.free, fs.cell(*info["pose"][:2]))
        assert reach[fs.cell(tx, ty)], f"target {(tx, ty)} not reachable from {info['pose']}"
        assert info["distance"] >= u.config.min_target_distance


@pytest.mark.parametrize("env_id", list(ENV_IDS))
def test_random_start_poses_are_free(env_id):
    env = gym.make(env_id, random_start=True)
    u = env.unwrapped
    headings = []
    for k in range(40):
        obs, info = env.reset(seed=100 + k)
        x, y, th = info["pose"]
        assert u.layout.is_free(x, y, u.config.robot.radius)
        headings.append(th)
        fs = u.free_space
        assert bfs_reachable(fs.free, fs.cell(x, y))[fs.cell(*info["target"])]
    assert np.std(headings) > 1.0                           # headings spread over the circle


def rollout(seed, n=150, **kw):
    env = gym.make("slamnav/Nav-Env2-v0", **kw)
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(7)
    out = [obs]
    poses, odoms, scans = [], [], []
    for _ in range(n):
        obs, r, term, trunc, info = env.step(np.array([rng.uniform(0, 0.25), rng.uniform(-1, 1)]))
        out.append(obs)
        poses.append(info["pose"])
        odoms.append(info["odom_pose"])
        scans.append(env.unwrapped.dense_scan()[0])
        if term or trunc:
            obs, info = env.reset()
    return np.array(out), np.array(poses), np.array(odoms), np.array(scans)


def test_same_seed_same_everything_different_seed_differs():
    a = rollout(3)
    b = rollout(3)
    c = rollout(4)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(a[0], c[0])
    assert not np.array_equal(a[2], c[2])


def test_dense_scan_does_not_change_what_the_policy_sees():
    env1 = gym.make("slamnav/Nav-Env2-v0")
    env2 = gym.make("slamnav/Nav-Env2-v0")
    o1, _ = env1.reset(seed=5)
    o2, _ = env2.reset(seed=5)
    for _ in range(30):
        env2.unwrapped.dense_scan()
        o1, *_ = env1.step(np.array([0.1, 0.2]))
        o2, *_ = env2.step(np.array([0.1, 0.2]))
        np.testing.assert_array_equal(o1, o2)


def test_dense_scan_shape_and_conventions():
    env = gym.make("slamnav/Nav-Env1-v0", lidar_noise=0.0)
    env.reset(seed=0)
    ranges, angles = env.unwrapped.dense_scan()
    assert ranges.shape == angles.shape == (180,)
    assert angles[0] == pytest.approx(-math.pi / 2) and angles[-1] == pytest.approx(math.pi / 2)
    assert np.isinf(ranges).any() and (ranges[np.isfinite(ranges)] <= 2.0).all()
    x, y, th = env.unwrapped.world.pose
    np.testing.assert_allclose(ranges, np.maximum(env.unwrapped.layout.cast(x, y, th, angles, 2.0), 0.2))


def drive_square(env, laps=1):
    """Drive a closed loop (straight legs and on-the-spot turns); returns info after each step."""
    infos = []
    for _ in range(laps):
        for leg in range(4):
            for _ in range(16):
                infos.append(env.step(np.array([0.25, 0.0]))[4])
            for _ in range(8):
                infos.append(env.step(np.array([0.0, math.pi / 2 / 1.6]))[4])
    return infos


def test_odometry_is_exact_without_noise():
    env = gym.make("slamnav/Nav-Env1-v0", odom_noise=(0, 0, 0, 0), max_steps=5000)
    env.reset(seed=0, options={"start_pose": (-1.2, -2.0, 0.0), "target": (1.5, 2.5)})
    for info in drive_square(env):
        np.testing.assert_allclose(info["odom_pose"], info["pose"], atol=1e-9)


def test_odometry_drift_grows_with_distance_when_noisy():
    errs = []
    for seed in range(12):
        env = gym.make("slamnav/Nav-Env1-v0", odom_noise=(0.05, 0.02, 0.05, 0.02), max_steps=5000)
        env.reset(seed=seed, options={"start_pose": (-1.2, -2.0, 0.0), "target": (1.5, 2.5)})
        infos = drive_square(env, laps=3)
        e = [math.hypot(*(i["odom_pose"][:2] - i["pose"][:2])) for i in infos]
        errs.append([np.mean(e[k * 96:(k + 1) * 96]) for k in range(3)])   # per lap
    lap = np.mean(errs, axis=0)
    assert 0 < lap[0] < lap[1] < lap[2]
    assert lap[2] > 0.02                                    # centimetres of drift after 10 m


def test_reaching_a_target_straight_ahead():
    env = gym.make("slamnav/Nav-Env1-v0")
    env.reset(seed=0, options={"target": (0.0, -1.3)})       # 1.0 m ahead of the start pose
    rew = ExpDistanceReward()
    for k in range(40):
        obs, r, term, trunc, info = env.step(np.array([0.25, 0.0]))
        if term:
            break
    assert info["reached"] and not info["crashed"] and r == rew.r_reached
    assert k + 1 == 17                                      # 0.8 m at 0.05 m per step (plus start-up)


def test_crashing_into_the_frontal_obstacle():
    env = gym.make("slamnav/Nav-Env1-v0")
    env.reset(seed=0, options={"target": (1.5, 2.5)})
    for k in range(60):
        obs, r, term, trunc, info = env.step(np.array([0.25, 0.0]))
        if term:
            break
    assert info["crashed"] and info["collision"] and not info["reached"]
    assert r == ExpDistanceReward().r_crashed


def test_range_threshold_crash_rule():
    env = gym.make("slamnav/Nav-Env1-v0", crash_range=0.4)
    env.reset(seed=0, options={"target": (1.5, 2.5)})
    for k in range(60):
        *_, term, trunc, info = env.step(np.array([0.25, 0.0]))
        if term:
            break
    assert info["crashed"] and not info["collision"]        # stopped before touching
    assert info["pose"][1] < -0.7 - 0.4 + 0.06


def test_truncation_at_the_step_limit_and_dense_reward():
    env = gym.make("slamnav/Nav-Env1-v0", max_steps=25)
    env.reset(seed=0, options={"target": (1.5, 2.5)})
    for k in range(25):
        obs, r, term, trunc, info = env.step(np.array([0.0, 0.5]))
        if k < 24:
            assert not trunc and r == pytest.approx(1 - math.exp(0.3 * info["distance"]))
    assert trunc and not term and r == ExpDistanceReward().r_crashed   # eq. 5.7: the step limit is s_ts
    env2 = gym.make("slamnav/Nav-Env1-v0", max_steps=3, reward_fn=ExpDistanceReward(timeout_is_crash=False))
    env2.reset(seed=0)
    for _ in range(3):
        obs, r, term, trunc, info = env2.step(np.array([0.0, 0.5]))
    assert trunc and r == pytest.approx(1 - math.exp(0.3 * info["distance"]))   # the flag off


def test_pose_source_is_pluggable():
    env = gym.make("slamnav/Nav-Env1-v0", pose_source="odom", odom_noise=(0.1, 0.1, 0.1, 0.1))
    env.reset(seed=1, options={"target": (1.5, 2.5)})
    for _ in range(20):
        obs, *_, info = env.step(np.array([0.2, 0.3]))
    u = env.unwrapped
    assert obs[10] == pytest.approx(u.target_polar(info["odom_pose"])[0], abs=1e-5)
    assert obs[10] != pytest.approx(u.target_polar(info["pose"])[0], abs=1e-5)
    u.set_pose_source(lambda e: (1.5, 1.5, 0.0))            # e.g. a SLAM estimate
    obs, *_ = env.step(np.array([0.0, 0.0]))
    assert obs[10] == pytest.approx(1.0, abs=1e-6) and obs[11] == pytest.approx(math.pi / 2, abs=1e-6)
    with pytest.raises(ValueError, match="pose source"):
        u.set_pose_source("gps")


def test_bad_config_and_options_name_the_field():
    with pytest.raises(ValueError, match="max_steps"):
        gym.make("slamnav/Nav-Env1-v0", max_steps=0)
    with pytest.raises(ValueError, match="warp_speed"):
        gym.make("slamnav/Nav-Env1-v0", warp_speed=3)
    with pytest.raises(ValueError, match="odom_noise"):
        gym.make("slamnav/Nav-Env1-v0", odom_noise=(1, 2))
    env = gym.make("slamnav/Nav-Env1-v0")
    with pytest.raises(ValueError, match="target"):
        env.reset(seed=0, options={"target": (0.0, -0.5)})   # inside the frontal box
    with pytest.raises(ValueError, match="start_pose"):
        env.reset(seed=0, options={"start_pose": (9.0, 0.0, 0.0)})
    with pytest.raises(ValueError, match="teleport"):
        env.reset(seed=0, options={"teleport": True})


def test_render_draws_robot_and_target_where_they_are():
    env = gym.make("slamnav/Nav-Env1-v0", render_mode="rgb_array")
    env.reset(seed=0, options={"target": (1.5, 2.5)})
    for _ in range(5):
        env.step(np.array([0.25, 0.0]))
    img = env.render()
    u = env.unwrapped
    tf = SceneTransform(u.layout.bounds)
    assert img.shape == (tf.height, tf.width, 3) and img.dtype == np.uint8
    x, y, _ = u.world.pose
    c, r = tf.ipx(x, y - 0.08)                              # behind the heading line, on the body
    assert tuple(img[r, c]) == ROBOT
    c, r = tf.ipx(1.5 + 0.075, 2.5)                          # inside the target's red ring
    assert tuple(img[r, c]) == TARGET


@pytest.mark.parametrize("vector_cls", [gym.vector.SyncVectorEnv, gym.vector.AsyncVectorEnv])
def test_vector_envs(vector_cls):
    envs = vector_cls([lambda: gym.make("slamnav/Nav-Env1-v0") for _ in range(2)])
    try:
        obs, info = envs.reset(seed=[0, 1])
        assert obs.shape == (2, 14)
        assert not np.array_equal(obs[0], obs[1])
        for _ in range(10):
            obs, r, term, trunc, info = envs.step(np.array([[0.2, 0.1], [0.1, -0.2]], np.float32))
        assert obs.shape == (2, 14) and r.shape == (2,)
        single = gym.make("slamnav/Nav-Env1-v0")
        o, _ = single.reset(seed=0)
        for _ in range(10):
            o, *_ = single.step(np.array([0.2, 0.1], np.float32))
        if not (term[0] or trunc[0]):
            np.testing.assert_array_equal(obs[0], o)
    finally:
        envs.close()


def test_skipping_a_dense_scan_draws_its_noise_so_later_scans_are_unchanged():
    kw = dict(lidar_noise=0.02, lidar_dropout=0.1)
    read, skipping = gym.make("slamnav/Nav-Env2-v0", **kw).unwrapped, gym.make("slamnav/Nav-Env2-v0", **kw).unwrapped
    read.reset(seed=5)
    skipping.reset(seed=5)
    for k in range(40):
        read.step(np.array([0.1, 0.2]))
        skipping.step(np.array([0.1, 0.2]))
        expected = read.dense_scan()[0]
        if k % 3 == 0:
            skipping.skip_dense_scan()
            if k % 2:                         # read after the skip, in the same step: the same scan
                np.testing.assert_array_equal(skipping.dense_scan()[0], expected)
        else:
            np.testing.assert_array_equal(skipping.dense_scan()[0], expected)
    assert np.isinf(expected).any() and not np.isinf(expected).all()     # the dropout and noise ran
