"""Grader of lab 7 (sim-to-real). Run: ``slamnav grade 07 [FILE]``.

Compares your functions with slamnav.sim2real.difference (collect_transitions on the same
reality-gap robot from the same generator state, split_by_episode, the DifferenceModel's
normalisation, fit) and with hand-checked cases on a scripted environment.
"""

import copy

import numpy as np
import torch

from slamnav.labs.checks import close, raises, same_draws
from slamnav.sim2real import difference as ref


class Box:
    def __init__(self, low, high):
        self.low, self.high = np.array(low, dtype=np.float32), np.array(high, dtype=np.float32)


class ScriptedEnv:
    """Observation k+1 after k steps; step 2 of each episode terminates when ``term`` else the
    episode is truncated after 3 steps. Records resets and whether probe came before step."""

    def __init__(self):
        self.action_space = Box([0.0, -1.0], [0.25, 1.0])
        self.t, self.k, self.resets, self.log = 0, 0, [], []

    def reset(self, seed=None):
        self.resets.append(seed)
        self.k = 0
        return np.full(14, float(self.t), dtype=np.float32), {}

    def step(self, a):
        self.log.append(("step", self.t))
        self.t += 1
        self.k += 1
        ep = len(self.resets)
        term = self.k == 2 and ep % 2 == 1
        trunc = self.k == 3
        return np.full(14, float(self.t), dtype=np.float32), 0.0, term, trunc, {}


def probe(env, a):
    env.log.append(("probe", env.t))
    return np.full(14, 100.0 + env.t, dtype=np.float32)


def policy(obs):
    return np.array([0.5, -0.25 + 0.01 * float(obs[0])])     # v above its limit: clipped to 0.25


# --- collect_transitions ------------------------------------------------------------------------
def test_collect_on_a_scripted_env(sub):
    env, rng, check = ScriptedEnv(), np.random.default_rng(0), np.random.default_rng(0)
    d = sub.collect_transitions(env, probe, policy, 7, rng, first_episode=5)
    seed = int(check.integers(2**31))
    assert env.resets == [seed, None, None, None], (f"resets: the first with seed=int(rng.integers(2**31)) = {seed}, "
                                                    f"later ones without a seed; got {env.resets}")
    assert env.log[:2] == [("probe", 0), ("step", 0)], "probe(env, a) must be called before env.step(a)"
    assert np.asarray(d["episode"]).tolist() == [5, 5, 6, 6, 6, 7, 7], (
        f"episode numbers (terminated after 2 steps in odd episodes, truncated after 3 steps; first_episode = 5): "
        f"expected [5, 5, 6, 6, 6, 7, 7], got {np.asarray(d['episode']).tolist()}")
    close(np.asarray(d["obs"])[:, 0], [0, 1, 2, 3, 4, 5, 6], "obs[:, 0] of the scripted env")
    close(np.asarray(d["next_real"])[:, 0], [1, 2, 3, 4, 5, 6, 7], "next_real[:, 0] of the scripted env")
    close(np.asarray(d["next_sim"])[:, 0], [100, 101, 102, 103, 104, 105, 106], "next_sim[:, 0] (the probe's output)")
    close(np.asarray(d["action"])[:3], [[0.25, -0.25], [0.25, -0.24], [0.25, -0.23]],
          "the first actions (policy output clipped to the action box)", rtol=1e-6)
    same_draws(rng, check, "collect_transitions with noise = 0 (one rng.integers for the first reset, nothing else)")
    for key, dtype, shape in (("obs", np.float32, (7, 14)), ("action", np.float32, (7, 2)), ("episode", np.int64, (7,))):
        arr = np.asarray(d[key])
        assert arr.dtype == dtype and arr.shape == shape, f"{key}: expected {np.dtype(dtype).name} {shape}, got {arr.dtype} {arr.shape}"


def test_collect_rejects_bad_arguments(sub):
    raises(ValueError, lambda: sub.collect_transitions(ScriptedEnv(), probe, policy, 0, np.random.default_rng(0)),
           "collect_transitions with n = 0")
    raises(ValueError, lambda: sub.collect_transitions(ScriptedEnv(), probe, policy, 5, np.random.default_rng(0), noise=-1.0),
           "collect_transitions with noise = -1")


def test_collect_matches_reference_on_the_gap_robot(sub):
    from provided import make_envs, seek
    from slamnav.sim.env import NavConfig
    from slamnav.sim2real import RealityGap, RealNavEnv
    real, my_probe = make_envs(max_steps=25)
    r1, r2 = np.random.default_rng(3), np.random.default_rng(3)
    got = sub.collect_transitions(real, my_probe, seek, 60, r1, noise=0.3)
    cfg = NavConfig(max_steps=25)
    want = ref.collect_transitions(RealNavEnv(cfg, gap=RealityGap()), ref.SimProbe(cfg), seek, 60, r2, noise=0.3)
    assert want.episode[-1] >= 2, "grader precondition: the run spans several episodes"
    for key in ("obs", "action", "next_real", "next_sim", "episode"):
        close(got[key], getattr(want, key), f"collect_transitions' {key} on the reality-gap robot (60 steps, noise 0.3)",
              rtol=1e-6, atol=1e-6)
    same_draws(r1, r2, "collect_transitions with noise = 0.3")


# --- split_by_episode ---------------------------------------------------------------------------------
def _transitions(episode):
    n = len(episode)
    z = np.zeros((n, 14), np.float32)
    return ref.Transitions(z, np.zeros((n, 2), np.float32), z, z, np.asarray(episode, np.int64))


def test_split_matches_reference(sub):
    rng = np.random.default_rng(4)
    for k in range(8):
        episode = np.repeat(np.arange(12), rng.integers(3, 30, size=12))
        r1, r2 = np.random.default_rng(k), np.random.default_rng(k)
        train, val = sub.split_by_episode(episode, 0.25, r1)
        _, want_val = ref.split_by_episode(_transitions(episode), 0.25, r2)
        got_eps = sorted(set(episode[np.asarray(val)].tolist()))
        want_eps = sorted(set(want_val.episode.tolist()))
        assert got_eps == want_eps, f"validation episodes of split {k}: expected {want_eps}, got {got_eps}"
        same_draws(r1, r2, "split_by_episode")


def test_split_keeps_episodes_whole(sub):
    episode = np.repeat(np.arange(20), 7)[::-1].copy()
    train, val = sub.split_by_episode(episode, 0.25, np.random.default_rng(0))
    train, val = np.asarray(train), np.asarray(val)
    assert sorted(np.concatenate([train, val]).tolist()) == list(range(len(episode))), "train and val rows must cover every row once"
    assert not set(episode[train]) & set(episode[val]), "an episode is on both sides of the split (split by whole episodes)"
    assert train.tolist() == sorted(train.tolist()) and val.tolist() == sorted(val.tolist()), "the row indices must be sorted"
    assert len(val) == 35, f"20 episodes of 7 transitions, val_fraction 0.25: 5 episodes (35 rows) go to validation, got {len(val)}"


def test_split_tie_rule(sub):
    # sizes 2 and 2, want = 0.25 * 4 = 1: taking the first episode gives |2 - 1| = 1, not < |0 - 1| = 1
    train, val = sub.split_by_episode(np.array([0, 0, 1, 1]), 0.25, np.random.default_rng(0))
    assert len(np.asarray(val)) == 0, "an episode is taken only when it brings the count strictly closer to the target"
    # sizes 3 and 3, want = 0.25 * 6 = 1.5 (not whole, not rounded): |3 - 1.5| = 1.5 is not < |0 - 1.5| = 1.5
    train, val = sub.split_by_episode(np.array([0, 0, 0, 1, 1, 1]), 0.25, np.random.default_rng(0))
    assert len(np.asarray(val)) == 0, (
        f"episodes of sizes 3 and 3 at val_fraction 0.25: want = 1.5 exactly (do not round it), and taking an "
        f"episode gives |3 - 1.5| = 1.5, not strictly closer than |0 - 1.5|: expected no validation rows, got {len(np.asarray(val))}")
    raises(ValueError, lambda: sub.split_by_episode(np.array([0, 1]), 1.0, np.random.default_rng(0)),
           "split_by_episode with val_fraction = 1")
    raises(ValueError, lambda: sub.split_by_episode(np.array([0, 1]), 0.0, np.random.default_rng(0)),
           "split_by_episode with val_fraction = 0")


# --- normalisation_stats ----------------------------------------------------------------------------------
def test_normalisation_hand_case(sub):
    x = np.array([[0.0, 5.0], [2.0, 5.0]])
    y = np.array([[1.0, 3.0], [1.0, 7.0]])
    xm, xs, ym, ys = sub.normalisation_stats(x, y)
    close(xm, [1.0, 5.0], "x_mean")
    close(xs, [1.0, 1.0], "x_std (population std 1 for [0, 2]; a constant input column gets std 1)")
    close(ym, [1.0, 5.0], "y_mean")
    close(ys, [0.0, 2.0], "y_std (a constant target column gets std 0; population std of [3, 7] is 2)")


def test_normalisation_is_float64(sub):
    x = np.random.default_rng(6).normal(size=(20, 16)).astype(np.float32)
    y = np.random.default_rng(7).normal(size=(20, 14)).astype(np.float32)
    for got, name in zip(sub.normalisation_stats(x, y), ("x_mean", "x_std", "y_mean", "y_std")):
        dtype = np.asarray(got).dtype
        assert dtype == np.float64, (f"normalisation_stats' {name} is {dtype} for float32 data: the statistics are "
                                     "float64 (the docstring's dtype rule: convert before summing)")


def test_normalisation_matches_the_model(sub):
    rng = np.random.default_rng(5)
    x = (rng.normal(size=(50, 16)) * rng.uniform(0.1, 5, 16)).astype(np.float32)
    y = (rng.normal(size=(50, 14)) * rng.uniform(0.01, 2, 14)).astype(np.float32)
    x[:, 3] = 1.5
    y[:, 2] = -0.5
    m = ref.DifferenceModel(hidden=(8,))
    m.set_normalisation(x, y)
    for got, want, name in zip(sub.normalisation_stats(x, y), (m.x_mean, m.x_std, m.y_mean, m.y_std),
                               ("x_mean", "x_std", "y_mean", "y_std")):
        close(got, want, f"{name} of a 50-row sample (compared with DifferenceModel.set_normalisation)", rtol=1e-5, atol=1e-6)


# --- fit_difference_model -----------------------------------------------------------------------------------
def data(seed, n):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, 16)).astype(np.float32)
    y = (np.tanh(x[:, :14] * 1.5) * 0.1 + rng.normal(0, 0.05, (n, 14))).astype(np.float32)
    return x, y


def run_fit(sub, epochs, lr, n_train=48, seed=0):
    from provided import DifferenceModel
    (xt, yt), (xv, yv) = data(seed, n_train), data(seed + 1, 40)
    mine, theirs = DifferenceModel(hidden=(32, 32), seed=seed), ref.DifferenceModel(hidden=(32, 32), seed=seed)
    initial = copy.deepcopy(theirs.net.state_dict())
    r1, r2 = np.random.default_rng(seed), np.random.default_rng(seed)
    got = sub.fit_difference_model(mine, (xt, yt), (xv, yv), epochs, batch_size=16, lr=lr, rng=r1)
    train = ref.Transitions(xt[:, :14], xt[:, 14:], yt, np.zeros_like(yt), np.zeros(n_train, np.int64))
    val = ref.Transitions(xv[:, :14], xv[:, 14:], yv, np.zeros_like(yv), np.zeros(40, np.int64))
    want = ref.fit(theirs, train, val, epochs, batch_size=16, lr=lr, rng=r2)
    return mine, theirs, got, want, initial, (r1, r2)


def _compare(got, want, mine, theirs, rngs, what):
    assert len(got) == len(want), f"{what}: expected {len(want)} rows (one per epoch), got {len(got)}"
    for g, w in zip(got, want):
        assert g["epoch"] == w["epoch"], f"{what}: epochs are numbered from 1, got {g['epoch']} for epoch {w['epoch']}"
        close(g["train_loss"], w["train_loss"], f"{what}: train_loss of epoch {w['epoch']}", rtol=2e-4, atol=1e-7)
        close(g["val_loss"], w["val_loss"], f"{what}: val_loss of epoch {w['epoch']}", rtol=2e-4, atol=1e-7)
    for (name, p), q in zip(mine.net.named_parameters(), theirs.net.parameters()):
        close(p.detach(), q.detach(), f"{what}: the returned model's {name}", rtol=1e-3, atol=1e-5)
    same_draws(*rngs, f"{what} (one rng.permutation per epoch)")


def test_fit_keeps_the_best_epoch(sub):
    mine, theirs, got, want, _, rngs = run_fit(sub, 30, 1e-2)
    best = int(np.argmin([w["val_loss"] for w in want]))
    assert best < len(want) - 1, "grader precondition: the best epoch is not the last"
    _compare(got, want, mine, theirs, rngs, "fit_difference_model (30 epochs, lr 1e-2: it overfits)")


def test_fit_improves_a_fresh_model(sub):
    mine, theirs, got, want, _, rngs = run_fit(sub, 5, 3e-3, n_train=200, seed=2)
    assert want[-1]["val_loss"] < want[0]["val_loss"], "grader precondition: training helps in this scenario"
    _compare(got, want, mine, theirs, rngs, "fit_difference_model (5 epochs, lr 3e-3)")


def test_fit_may_keep_the_untrained_model(sub):
    mine, theirs, got, want, initial, rngs = run_fit(sub, 3, 2.0, seed=3)
    for k, v in theirs.net.state_dict().items():
        assert torch.equal(v, initial[k]), "grader precondition: with lr = 2 no epoch beats the untrained model"
    _compare(got, want, mine, theirs, rngs, "fit_difference_model (lr = 2: every epoch is worse than the start)")
