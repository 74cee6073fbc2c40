"""The reality-gap robot (thesis §6.3): zero gap = the training simulator step for step; each
gap component against a hand-computed case; validation names the field."""

import math

import gymnasium as gym
import numpy as np
import pytest

import slamnav  # noqa: F401  (registers the training envs)
from slamnav.sim.env import NavConfig, NavEnv
from slamnav.sim.layout import load_layout
from slamnav.sim.world import RobotConfig
from slamnav.sim2real import BiasedOdometry, RealityGap, RealNavEnv, RealWorld

NO_LIDAR_NOISE = dict(lidar_noise=0.0, lidar_dropout=0.0)


def _same_run(a, b, seed, n_steps, options=None):
    """Drive ``a`` and ``b`` with the same seeded random actions; assert identical outputs."""
    rng = np.random.default_rng(seed)
    oa, ia = a.reset(seed=seed, options=options)
    ob, ib = b.reset(seed=seed, options=options)
    assert np.array_equal(oa, ob) and ia["target"] == ib["target"]
    ends = 0
    for _ in range(n_steps):
        act = rng.uniform([0.0, -1.0], [0.25, 1.0])
        ra, rb = a.step(act), b.step(act)
        assert np.array_equal(ra[0], rb[0])                       # observation
        assert ra[1] == rb[1] and ra[2] == rb[2] and ra[3] == rb[3]   # reward, terminated, truncated
        for key in ("pose", "odom_pose"):
            assert np.array_equal(ra[4][key], rb[4][key])
        assert ra[4]["crashed"] == rb[4]["crashed"] and ra[4]["reached"] == rb[4]["reached"]
        if ra[2] or ra[3]:
            ends += 1
            oa, ia = a.reset(options=options)
            ob, ib = b.reset(options=options)
            assert np.array_equal(oa, ob) and ia["target"] == ib["target"]
    return ends


@pytest.mark.parametrize("pose_source", ["true", "odom"])
def test_zero_gap_is_the_training_simulator_step_for_step(pose_source):
    """Same seed and actions: the same observations, poses, odometry, rewards and episode ends,
    bit for bit, over several episodes (random starts and targets, crashes included)."""
    cfg = NavConfig(max_steps=120, random_start=True, pose_source=pose_source)
    ends = _same_run(NavEnv(cfg), RealNavEnv(cfg, gap=RealityGap.zero()), seed=5, n_steps=500)
    assert ends >= 3


def test_registered_real_env_with_zero_gap_matches_registered_training_env():
    sim = gym.make("slamnav/Nav-Env2-v0", max_steps=80)
    real = gym.make("slamnav/Nav-Env2-Real-v0", gap=RealityGap.zero(), max_steps=80)
    assert isinstance(real.unwrapped, RealNavEnv) and real.unwrapped.layout.name == "env2"
    _same_run(sim, real, seed=11, n_steps=200)


def test_default_gap_differs_from_training_simulator():
    """The default gap is a different robot: for the same actions the paths part, and the
    observations differ by more than the training lidar's 1 cm noise."""
    cfg = NavConfig(max_steps=400)
    sim, real = NavEnv(cfg), RealNavEnv(cfg)
    assert real.config.robot.mass == 17.0 and real.config.robot.length == 0.30
    sim.reset(seed=0, options={"target": (0.0, 2.5)})
    real.reset(seed=0, options={"target": (0.0, 2.5)})
    for _ in range(10):
        os_, *_, is_ = sim.step([0.25, 0.0])
        or_, *_, ir_ = real.step([0.25, 0.0])
    # lag, acceleration limit and slip: the real robot has driven less far; the bias turned it left
    assert ir_["pose"][1] - (-2.3) < is_["pose"][1] - (-2.3) - 0.02
    assert ir_["pose"][2] > math.pi / 2 + 0.005
    assert np.abs(or_[:10] - os_[:10]).max() > 0.03


def _world(gap, pose=(0.0, -2.3, 0.0)):
    w = RealWorld(load_layout("env1"), RobotConfig(), 0.2, 5, gap)
    w.reset(pose)
    return w


IDEAL = RealityGap.zero()


# pymunk integrates a body's position with the velocity it had at the start of a substep, then
# solves the joints: substep k moves the robot by the speed set in substep k − 1 (the first
# substep of an episode by 0). The hand computations below follow that order.

def test_velocity_lag_and_slip_hand_computed():
    """τ = 0.1 s, 10 % slip, u = 0.2 m/s from rest, Δt = 0.04 s: the tracked speed after substep
    k is 0.2 (1 − e^{−0.4 k}), the body is driven at 0.9 × that, and moves by it one substep later."""
    w = _world(IDEAL.replace(velocity_lag=0.1, linear_slip=0.1))
    w.step(0.2, 0.0)
    expected = sum(0.9 * 0.2 * (1 - math.exp(-0.4 * k)) * 0.04 for k in range(0, 5))
    assert w.pose[0] == pytest.approx(expected, abs=1e-7)
    assert w.pose[1] == pytest.approx(-2.3, abs=1e-9)
    assert w.tracked[0] == pytest.approx(0.2 * (1 - math.exp(-2.0)), abs=1e-12)


def test_acceleration_limit_hand_computed():
    """a_max = 0.5 m/s²: from rest the speed rises 0.02 m/s per substep, 0.02 k; one period moves
    0.04 × 0.02 × (0 + 1 + … + 4) = 0.008 m and ends at 0.1 m/s; the next moves
    0.04 × (0.10 + 0.12 + … + 0.18) = 0.028 m."""
    w = _world(IDEAL.replace(max_linear_accel=0.5))
    w.step(0.25, 0.0)
    assert w.pose[0] == pytest.approx(0.008, abs=1e-7)
    assert w.tracked[0] == pytest.approx(0.1, abs=1e-12)
    w.step(0.25, 0.0)
    assert w.pose[0] == pytest.approx(0.036, abs=1e-7)


def test_steering_bias_turns_by_bias_times_distance():
    """b = 0.4 rad/m, told to drive straight at 0.25 m/s: the first period drives 4 × 0.01 m and
    turns 0.4 × 0.04 = 0.016 rad. Angular slip scales a commanded turn: ω = 0.5 rad/s with 20 %
    slip turns at 0.4 rad/s, 0.064 rad in the four moving substeps."""
    w = _world(IDEAL.replace(steering_bias=0.4))
    w.step(0.25, 0.0)
    driven = math.hypot(w.pose[0], w.pose[1] + 2.3)
    assert driven == pytest.approx(0.04, abs=1e-5)
    assert w.pose[2] == pytest.approx(0.4 * 0.04, abs=1e-9)
    w.step(0.25, 0.0)                                   # from now on 5 substeps per period
    assert w.pose[2] == pytest.approx(0.4 * 0.09, abs=1e-9)
    w = _world(IDEAL.replace(angular_slip=0.2))
    w.step(0.0, 0.5)
    assert w.pose[2] == pytest.approx(0.064, abs=1e-9)


def test_biased_odometry_scales_distance_and_rotation():
    odo = BiasedOdometry((0, 0, 0, 0), None, scale=1.03, turn_scale=0.95)
    odo.reset([0.0, 0.0, 0.0])
    odo.update(np.array([0.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]))
    assert odo.pose == pytest.approx([1.03, 0.0, 0.0], abs=1e-12)
    odo.update(np.array([1.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.5]))      # turn on the spot
    assert odo.pose == pytest.approx([1.03, 0.0, 0.475], abs=1e-12)


def _box_layout(tmp_path):
    p = tmp_path / "box.toml"
    p.write_text('name = "box"\nsize = [4.0, 4.0]\nstart_poses = [[0.0, 0.5, 90.0]]\n')
    return str(p)


def _box_range(x, y, heading):
    """Distance from (x, y) along ``heading`` to the walls of the square [−2, 2]²."""
    c, s = math.cos(heading), math.sin(heading)
    ts = []
    if abs(c) > 1e-12:
        ts += [(2 - x) / c, (-2 - x) / c]
    if abs(s) > 1e-12:
        ts += [(2 - y) / s, (-2 - y) / s]
    return min(t for t in ts if t > 0)


@pytest.mark.parametrize("reduction", ["sector_min", "nearest"])
def test_x4_scan_cropped_and_reduced_hand_computed(tmp_path, reduction):
    """1091 raw beams at −π + 2πj/1091 in the robot frame; keep |φ| ≤ 90°, drop returns beyond
    2 m, then per policy direction θ_k (−90°, −70°, …, 90°) the minimum over |φ − θ_k| ≤ 10°
    (or the nearest raw beam). Robot at (0, 0.5) facing +y: the front wall is 1.5 m away."""
    layout = _box_layout(tmp_path)
    env = RealNavEnv(NavConfig(layout=layout), gap=RealityGap(beam_reduction=reduction, **NO_LIDAR_NOISE))
    x, y, th = 0.0, 0.5, math.pi / 2
    got = env.lidar.scan(x, y, th, None)
    raw = [-math.pi + 2 * math.pi * j / 1091 for j in range(1091)]
    raw = [p for p in raw if abs(p) <= math.pi / 2]
    expected = []
    for k in range(10):
        theta_k = math.radians(-90 + 20 * k)
        if reduction == "sector_min":
            beams = [p for p in raw if abs(p - theta_k) <= math.radians(10) + 1e-12]
        else:
            beams = [min(raw, key=lambda p: abs(p - theta_k))]
        r = [_box_range(x, y, th + p) for p in beams]
        r = [v for v in r if v <= 2.0]
        expected.append(min(r) if r else math.inf)
    assert np.allclose(got, expected, rtol=0, atol=1e-9)
    if reduction == "sector_min":
        # the sector [0°, 20°] contains a beam 0.165° off the heading: it sees the wall at ~1.5 m,
        # where the training lidar's single beam at 10° reads 1.5 / cos 10°
        assert got[5] == pytest.approx(1.5 / math.cos(math.pi / 1091), abs=1e-9)
        sim = NavEnv(NavConfig(layout=layout)).lidar.scan(x, y, th, None)
        assert sim[5] == pytest.approx(1.5 / math.cos(math.radians(10)), abs=1e-9)


def test_x4_noise_and_dropout_are_seeded_and_biased_low(tmp_path):
    """Sector-min of noisy returns reads shorter than the truth on average (the minimum of ~60
    noisy readings); a sector survives heavy dropout, a single beam does not; same seed, same scan."""
    env = RealNavEnv(NavConfig(layout=_box_layout(tmp_path)), gap=RealityGap(lidar_noise=0.02, lidar_dropout=0.0))
    truth = env.lidar.scan(0.0, 0.5, math.pi / 2, None)
    noisy = np.array([env.lidar.scan(0.0, 0.5, math.pi / 2, np.random.default_rng(s)) for s in range(50)])
    finite = np.isfinite(truth)
    bias = (noisy[:, finite] - truth[finite]).mean(axis=0)
    assert np.all(bias < 0)
    # the two sectors facing the wall hold ~15 beams within 1 % of 1.5 m: their minimum reads
    # ≈ 1.7 σ short (σ = 2 cm)
    assert (noisy[:, 4:6] - truth[4:6]).mean() < -0.02
    a = env.lidar.scan(0.0, 0.5, math.pi / 2, np.random.default_rng(3))
    b = env.lidar.scan(0.0, 0.5, math.pi / 2, np.random.default_rng(3))
    assert np.array_equal(a, b)
    env = RealNavEnv(NavConfig(layout=_box_layout(tmp_path)), gap=RealityGap(lidar_noise=0.0, lidar_dropout=0.7))
    dropped = env.lidar.scan(0.0, 0.5, math.pi / 2, np.random.default_rng(0))
    # ~18 of the ~60 beams of each frontal sector survive, and the nearest of them is within a
    # few beams (≤ 2°) of the true minimum
    assert np.all(dropped[4:6] < truth[4:6] * 1.001)
    nearest = RealNavEnv(NavConfig(layout=_box_layout(tmp_path)),
                         gap=RealityGap(lidar_noise=0.0, lidar_dropout=0.7, beam_reduction="nearest"))
    lost = np.array([nearest.lidar.scan(0.0, 0.5, math.pi / 2, np.random.default_rng(s))[5] for s in range(200)])
    assert 0.6 < np.isinf(lost).mean() < 0.8            # one raw beam: lost with probability 0.7


@pytest.mark.parametrize("field,value", [
    ("length", -0.3), ("mass", 0.0), ("velocity_lag", -0.1), ("max_linear_accel", 0.0),
    ("linear_slip", 1.0), ("angular_slip", -0.1), ("steering_bias", math.inf), ("lidar_model", "rplidar"),
    ("lidar_resolution", 0.0), ("lidar_max_range", 0.1), ("beam_reduction", "mean"), ("sector_width", 0.0),
    ("lidar_noise", -1.0), ("lidar_dropout", 1.0), ("odom_scale", 0.0), ("odom_noise", (0.1, 0.1)),
])
def test_bad_gap_value_names_the_field(field, value):
    with pytest.raises(ValueError, match=f"'{field}'"):
        RealityGap(**{field: value})


def test_bad_gap_type_and_unknown_field():
    with pytest.raises(ValueError, match="'gap'"):
        RealNavEnv(NavConfig(), gap={"velocity_lag": 0.1})
    with pytest.raises(ValueError, match="RealityGap field .wheel_radius. is unknown"):
        RealityGap().replace(wheel_radius=0.1)
