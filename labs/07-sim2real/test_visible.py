"""Tests to run while you work: ``pytest labs/07-sim2real/test_visible.py``. Each case is small
enough to check by hand; the grader (``slamnav grade 07``) compares with slamnav.sim2real.difference
on the reality-gap robot and on larger data."""

import numpy as np
import pytest
import torch


class Box:
    def __init__(self, low, high):
        self.low, self.high = np.array(low, dtype=np.float32), np.array(high, dtype=np.float32)


class TinyEnv:
    """Observation = the number of steps taken so far; every episode is truncated after 2 steps."""

    def __init__(self):
        self.action_space = Box([0.0, -1.0], [0.25, 1.0])
        self.t, self.k, self.resets = 0, 0, []

    def reset(self, seed=None):
        self.resets.append(seed)
        self.k = 0
        return np.full(14, float(self.t), dtype=np.float32), {}

    def step(self, a):
        self.t += 1
        self.k += 1
        return np.full(14, float(self.t), dtype=np.float32), 0.0, False, self.k == 2, {}


def test_collect_transitions_by_hand(sub):
    env, rng, twin = TinyEnv(), np.random.default_rng(0), np.random.default_rng(0)
    probe = lambda env, a: np.full(14, 100.0 + env.t, dtype=np.float32)   # called before env.step(a)
    policy = lambda obs: np.array([0.5, 0.0])                             # v = 0.5 is clipped to 0.25
    d = sub.collect_transitions(env, probe, policy, 5, rng, first_episode=3)
    assert np.asarray(d["episode"]).tolist() == [3, 3, 4, 4, 5], f"episodes of 2 steps from 3, got {d['episode']}"
    assert np.asarray(d["obs"])[:, 0].tolist() == [0, 1, 2, 3, 4] and np.asarray(d["next_real"])[:, 0].tolist() == [1, 2, 3, 4, 5]
    assert np.asarray(d["next_sim"])[:, 0].tolist() == [100, 101, 102, 103, 104], "the probe runs before each real step"
    assert np.allclose(d["action"][0], [0.25, 0.0]), "actions are clipped to the action box"
    assert env.resets == [int(twin.integers(2**31)), None, None], "only the first reset is seeded from rng"


def test_split_by_episode_by_hand(sub):
    episode = np.repeat(np.arange(4), 2)                # 4 episodes of 2; want = 0.25 * 8 = 2: one episode
    train, val = sub.split_by_episode(episode, 0.25, np.random.default_rng(0))
    train, val = np.asarray(train), np.asarray(val)
    assert len(val) == 2 and len(set(episode[val])) == 1, f"one whole episode goes to validation, got rows {val.tolist()}"
    assert sorted(np.concatenate([train, val]).tolist()) == list(range(8)), "train and val cover every row once"
    _, val = sub.split_by_episode(np.array([0, 0, 1, 1]), 0.25, np.random.default_rng(0))
    assert len(np.asarray(val)) == 0, "want = 1: an episode of 2 is no closer (|2 - 1| = |0 - 1|): nothing is taken"
    _, val = sub.split_by_episode(np.array([0, 0, 0, 1, 1, 1]), 0.25, np.random.default_rng(0))
    assert len(np.asarray(val)) == 0, "want = 1.5 (never rounded): |3 - 1.5| is not < 1.5"
    with pytest.raises(ValueError):
        sub.split_by_episode(np.array([0, 1]), 0.0, np.random.default_rng(0))


def test_normalisation_stats_by_hand(sub):
    x = np.array([[0.0, 5.0], [2.0, 5.0]], dtype=np.float32)
    y = np.array([[1.0, 3.0], [1.0, 7.0]], dtype=np.float32)
    xm, xs, ym, ys = sub.normalisation_stats(x, y)
    assert np.allclose(xm, [1, 5]) and np.allclose(xs, [1, 1]), "population std of [0, 2] is 1; a constant input column gets 1"
    assert np.allclose(ym, [1, 5]) and np.allclose(ys, [0, 2]), "a constant target column gets 0; population std of [3, 7] is 2"
    assert all(np.asarray(v).dtype == np.float64 for v in (xm, xs, ym, ys)), "float64 statistics from float32 data"


def _val_loss(model, x, y):
    with torch.no_grad():
        out = model.forward_standardised(torch.as_tensor(x))
        return float(torch.mean((out - model.standardise_targets(torch.as_tensor(y))) ** 2))


def test_fit_difference_model_by_hand(sub):
    from provided import DifferenceModel
    rng = np.random.default_rng(0)
    x, y = rng.normal(size=(32, 16)).astype(np.float32), (rng.normal(size=(32, 14)) * 0.1).astype(np.float32)
    xv, yv = x[:8] + 0.1, y[:8]
    model = DifferenceModel(hidden=(8,), seed=0)
    before = {k: v.clone() for k, v in model.net.state_dict().items()}
    rows = sub.fit_difference_model(model, (x, y), (xv, yv), 3, batch_size=16, lr=2.0, rng=np.random.default_rng(1))
    assert [r["epoch"] for r in rows] == [1, 2, 3], f"one row per epoch, numbered from 1, got {[r['epoch'] for r in rows]}"
    assert torch.allclose(model.x_mean, torch.as_tensor(x.mean(axis=0)), atol=1e-6), "the statistics come from the training data"
    trained = {k: v.clone() for k, v in model.net.state_dict().items()}
    model.net.load_state_dict(before)
    untrained = _val_loss(model, xv, yv)
    assert min(r["val_loss"] for r in rows) > untrained, "precondition: with lr = 2 every epoch is worse than the start"
    for k, v in trained.items():
        assert torch.equal(v, before[k]), "no epoch beat the untrained model (lr = 2): fit must return its weights"
    model = DifferenceModel(hidden=(8,), seed=0)
    rows = sub.fit_difference_model(model, (x, y), (xv, yv), 6, batch_size=16, lr=1e-2, rng=np.random.default_rng(1))
    best = min(r["val_loss"] for r in rows)
    assert abs(_val_loss(model, xv, yv) - min(best, untrained)) < 1e-6, "the returned model is the epoch with the lowest val_loss"
