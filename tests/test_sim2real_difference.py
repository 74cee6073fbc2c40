"""The difference model of thesis §6.3.1 (d(s, a) ≈ s′_real − s′_sim), its data and the
corrected simulator of Algorithm 9; the trajectory mismatch of the transfer experiment.

Smaller than the thesis: the data come from a hand-written go-to-target controller (with
action noise) instead of a trained policy — the model does not care who drives, and it spares
the tests a training run — and the network trains for 40–60 epochs on 600–2000 transitions.
The network itself is the thesis's 16 → 3 × 300 → 14.
"""

import math

import numpy as np
import pytest

from slamnav.rl.seeding import set_torch_threads
from slamnav.sim.env import NavConfig, NavEnv
from slamnav.sim2real import RealityGap, RealNavEnv
from slamnav.sim2real.algorithm9 import CorrectedSim
from slamnav.sim2real.difference import (DifferenceModel, SimProbe, Transitions, collect_transitions, fit,
                                         observation_difference, prediction_errors, split_by_episode)
from slamnav.sim2real.transfer import mismatch, point_to_polyline, trajectory_distance

CFG = NavConfig(max_steps=150)


@pytest.fixture(autouse=True)
def _one_thread():
    set_torch_threads(1)


def seek(obs):
    """Turn towards the target (bearing obs[11]), drive when roughly facing it."""
    phi = float(obs[11])
    return np.array([0.2 if abs(phi) < 1.0 else 0.05, float(np.clip(1.5 * phi, -1, 1))])


def collect(gap, n, seed=0):
    return collect_transitions(RealNavEnv(CFG, gap=gap), SimProbe(CFG), seek, n, np.random.default_rng(seed),
                               noise=0.2)


def test_zero_gap_probe_reproduces_the_real_step_and_d_is_learned_as_zero():
    """With no gap, the training simulator put into the real robot's state reproduces the real
    next state: the target's distance and bearing to float32 rounding (but at wall contacts), the ranges up to the
    training lidar's own 1 cm noise (the probe is noise-free). The model trained on these
    differences predicts d ≈ 0 on held-out transitions and does not make the prediction worse."""
    data = collect(RealityGap.zero(), 600)
    y = data.targets
    off = np.abs(y[:, 10:]).max(axis=1)                         # d, φ, v, ω
    # exact but for the few steps in contact with a wall, where the probe's fresh pymunk space
    # (no cached contacts) resolves the contact slightly differently: < 2 mm / 2 mrad
    assert np.mean(off > 1e-5) <= 0.01 and off.max() < 2e-3
    assert abs(y[:, :10].mean()) < 2e-3 and y[:, :10].std() < 0.012
    train, val = split_by_episode(data, 0.25, np.random.default_rng(1))
    model = DifferenceModel(seed=0)
    fit(model, train, val, epochs=40, rng=np.random.default_rng(2))
    d = model.predict(val.obs, val.action)
    assert np.abs(d).mean(axis=0).max() < 2e-3                  # ≪ the 1 cm noise it sees
    assert np.abs(d[:, 10:]).max() < 1e-4
    err = prediction_errors(model, val)
    assert err["mse_corrected"]["all"] <= 1.05 * err["mse_sim"]["all"]


def test_default_gap_corrected_prediction_beats_the_simulator_on_held_out_data(capsys):
    """The thesis's sizes for the data: 2000 real transitions, split 3:1 by episode. On held-out
    transitions (the validation quarter, and 500 from fresh episodes that played no part in
    training or in picking the epoch), s′_sim + d(s, a) is closer to s′_real than s′_sim alone.
    Measured here (seed 0, 60 epochs), on the fresh episodes: the mean squared one-step error falls by ≈ 47 %
    over all 14 components, ≈ 47 % on the ranges and ≈ 95 % on the target's distance and
    bearing (on the validation quarter: ≈ 52 %, 51 %, 95 %)."""
    data = collect(RealityGap(), 2000)
    train, val = split_by_episode(data, 0.25, np.random.default_rng(1))
    assert set(train.episode).isdisjoint(val.episode)
    assert 0.2 < len(val) / len(data) < 0.3
    model = DifferenceModel(seed=0)
    rows = fit(model, train, val, epochs=60, rng=np.random.default_rng(2))
    assert rows[-1]["train_loss"] < 0.5 * rows[0]["train_loss"]
    assert prediction_errors(model, val)["reduction"]["all"] > 0.3
    # validation picked the epoch: measure on 500 transitions of fresh episodes instead
    err = prediction_errors(model, collect(RealityGap(), 500, seed=7))
    with capsys.disabled():
        print(f"\n[sim2real] held-out one-step MSE, default gap: s'_sim {err['mse_sim']['all']:.5f} -> "
              f"corrected {err['mse_corrected']['all']:.5f} (reduction {100 * err['reduction']['all']:.1f} %; "
              f"ranges {100 * err['reduction']['ranges']:.1f} %, target {100 * err['reduction']['target']:.1f} %)")
    assert err["reduction"]["all"] > 0.3
    assert err["reduction"]["ranges"] > 0.3
    assert err["reduction"]["target"] > 0.5


def test_split_is_three_to_one_by_whole_episodes():
    ep = np.repeat(np.arange(20), 10)                           # 20 episodes of 10 transitions
    z = np.zeros((200, 14), np.float32)
    data = Transitions(z, np.zeros((200, 2), np.float32), z, z, ep)
    train, val = split_by_episode(data, 0.25, np.random.default_rng(0))
    assert len(val) == 50 and len(train) == 150
    assert len(set(val.episode)) == 5 and set(train.episode).isdisjoint(val.episode)
    # one long episode of 120 and eight of 10: taking the long one (120 vs 50 wanted) is worse
    # than leaving it out, so validation gets five short ones
    ep = np.concatenate([np.zeros(120, int), np.repeat(np.arange(1, 9), 10)])
    z = np.zeros((200, 14), np.float32)
    train, val = split_by_episode(Transitions(z, np.zeros((200, 2), np.float32), z, z, ep), 0.25,
                                  np.random.default_rng(0))
    assert 0 not in set(val.episode) and len(val) == 50


def test_bearing_difference_wraps():
    a = np.zeros((1, 14))
    b = np.zeros((1, 14))
    a[0, 11], b[0, 11] = math.pi - 0.1, -math.pi + 0.1          # 0.2 rad apart across ±π
    assert observation_difference(a, b)[0, 11] == pytest.approx(-0.2)


def test_corrected_sim_adds_d_to_the_simulator_next_state():
    """A model that outputs a constant c (a constant target in its data: the output is exactly
    the mean) shifts every next observation by c: ranges clipped to [0, 2 m], the bearing wrapped,
    the last action left as the command; the reset observation is the simulator's."""
    c = np.array([0.1] * 10 + [0.05, 0.2, 0.3, 0.3], dtype=np.float32)
    model = DifferenceModel(hidden=(8, 8, 8))
    model.set_normalisation(np.random.default_rng(0).normal(size=(50, 16)), np.tile(c, (50, 1)))
    sim, corrected = NavEnv(CFG), CorrectedSim(NavEnv(CFG), model)
    o_sim, _ = sim.reset(seed=4)
    o_cor, _ = corrected.reset(seed=4)
    assert np.array_equal(o_sim, o_cor)
    for _ in range(5):
        s, *_ = sim.step([0.2, 0.3])
        o, _, _, _, info = corrected.step([0.2, 0.3])
        assert np.array_equal(info["sim_obs"], s)
        assert np.allclose(o[:10], np.minimum(s[:10] + 0.1, 2.0), atol=1e-6)
        assert o[10] == pytest.approx(s[10] + 0.05, abs=1e-6)
        assert o[11] == pytest.approx((s[11] + 0.2 + math.pi) % (2 * math.pi) - math.pi, abs=1e-6)
        assert np.array_equal(o[12:], s[12:])


def test_trajectory_distance_hand_computed():
    x = np.linspace(0, 1, 11)
    p = np.stack([x, np.zeros_like(x)], axis=1)
    q = np.stack([x, np.full_like(x, 0.1)], axis=1)
    assert trajectory_distance(p, p) == 0.0
    assert trajectory_distance(p, q) == pytest.approx(0.1)
    # distance to the polyline, not to its vertices: (0.5, 0.3) is 0.3 from the segment (0,0)-(1,0)
    assert point_to_polyline(np.array([[0.5, 0.3]]), np.array([[0.0, 0.0], [1.0, 0.0]]))[0] == pytest.approx(0.3)
    # a path that stops half-way: P→Q mean over P's half = 0; Q→P mean over Q = mean of max(x − 0.5, 0)
    half = p[:6]
    expected = 0.5 * (0.0 + np.mean(np.maximum(x - 0.5, 0.0)))
    assert trajectory_distance(half, p) == pytest.approx(expected)
    eps = [{"target": [1, 0], "trajectory": p}, {"target": [1, 0.1], "trajectory": q}]
    assert mismatch(eps, [{"target": [1, 0], "trajectory": q}, {"target": [1, 0.1], "trajectory": q}]) \
        == pytest.approx(0.05)
    with pytest.raises(ValueError, match="paired"):
        mismatch(eps, eps[::-1])
