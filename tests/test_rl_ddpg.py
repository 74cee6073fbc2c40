"""DDPG (Algorithm 4, §6.1): target and soft-update maths on fixed tensors, bounded actions,
hand-derived gradients against autograd, bit-for-bit checkpoints, seeding, and learning."""

import gymnasium as gym
import numpy as np
import pytest
import torch

from slamnav.rl import DDPG, DDPGConfig, ParamNoiseConfig, critic_target, evaluate_gym, soft_update_, train_gym
from slamnav.rl.checkpoint import load_checkpoint

NAV_LOW, NAV_HIGH = np.array([0.0, -1.0]), np.array([0.25, 1.0])



def small_config(**kw):
    base = dict(hidden=(32, 32, 32), batch_size=16, buffer_size=500)
    base.update(kw)
    return DDPGConfig(**base)


def fill(agent, n=200, seed=0, terminal_every=7):
    rng = np.random.default_rng(seed)
    for t in range(n):
        agent.observe(rng.standard_normal(agent.obs_dim), rng.uniform(NAV_LOW, NAV_HIGH), rng.standard_normal(),
                      rng.standard_normal(agent.obs_dim), terminated=(t % terminal_every == 0))


def test_critic_target_on_fixed_tensors():
    r = torch.tensor([[1.0], [2.0], [-0.5]])
    done = torch.tensor([[0.0], [1.0], [0.0]])
    q_next = torch.tensor([[10.0], [10.0], [4.0]])
    y = critic_target(r, done, q_next, gamma=0.9)
    torch.testing.assert_close(y, torch.tensor([[10.0], [2.0], [3.1]]))


def test_soft_update_math():
    target, online = [torch.zeros(3), torch.full((2,), 4.0)], [torch.ones(3), torch.zeros(2)]
    soft_update_(target, online, tau=0.1)
    torch.testing.assert_close(target[0], torch.full((3,), 0.1))
    torch.testing.assert_close(target[1], torch.full((2,), 3.6))
    soft_update_(target, online, tau=0.1)
    torch.testing.assert_close(target[0], torch.full((3,), 0.19))  # 0.1 + 0.1 (1 - 0.1)


@pytest.mark.parametrize("engine", ["manual", "autograd"])
@pytest.mark.parametrize("terminated", [False, True])
def test_update_uses_the_exact_target_and_soft_updates(engine, terminated):
    """With one stored transition every batch row is that transition, so the reported critic
    loss must be (Q(s, a) - y)^2 with y = r + gamma (1 - terminated) Q'(s', pi'(s'))."""
    agent = DDPG(4, NAV_LOW, NAV_HIGH, small_config(grad_engine=engine, gamma=0.9, tau=0.25), seed=1)
    s, a, r, s2 = np.array([0.1, -0.2, 0.3, 0.4]), np.array([0.2, -0.5]), 1.5, np.array([1.0, 0.0, -1.0, 0.5])
    agent.observe(s, a, r, s2, terminated)
    with torch.no_grad():
        st, at, s2t = (torch.tensor(x, dtype=torch.float32)[None] for x in (s, a, s2))
        q_next = agent.critic_target(s2t, agent.actor_target(s2t)).item()
        q_sa = agent.critic(st, at).item()
    y = r + 0.9 * (0.0 if terminated else q_next)
    targets_before = [p.clone() for p in agent._targets]
    info = agent.update()
    assert info["critic_loss"] == pytest.approx((q_sa - y) ** 2, rel=1e-5)
    assert info["q_mean"] == pytest.approx(q_sa, rel=1e-5)
    # Eq. 3.13 with the *updated* online weights.
    for before, after, online in zip(targets_before, agent._targets, agent._online):
        torch.testing.assert_close(after, torch.lerp(before, online, 0.25), rtol=0, atol=0)


def test_hand_derived_gradients_equal_autograd():
    """slamnav.rl.fast.backprop against autograd: same parameters after three updates, for every
    place the action can join the critic."""
    for layer in (0, 1, 2):
        agents = []
        for engine in ("manual", "autograd"):
            ag = DDPG(5, NAV_LOW, NAV_HIGH, small_config(grad_engine=engine, critic_action_layer=layer,
                                                        hidden=(24, 16, 8), critic_weight_decay=0.01), seed=3)
            fill(ag)
            infos = [ag.update() for _ in range(3)]
            agents.append((ag, infos))
        (m, im), (a, ia) = agents
        for x, y in zip(im, ia):
            assert x == pytest.approx(y, rel=1e-5, abs=1e-7)
        for p, q in zip([*m.actor.parameters(), *m.critic.parameters()],
                        [*a.actor.parameters(), *a.critic.parameters()]):
            torch.testing.assert_close(p, q, rtol=1e-5, atol=1e-7)
    assert m.grad_engine == "manual" and a.grad_engine == "autograd"


@pytest.mark.parametrize("noise", ["ou", "gaussian", "param", "none"])
def test_actions_always_inside_bounds(noise):
    cfg = small_config(noise=noise, noise_sigma=3.0, actor_norm="layer" if noise == "param" else "none",
                       param_noise=ParamNoiseConfig(initial_sigma=3.0))
    agent = DDPG(6, NAV_LOW, NAV_HIGH, cfg, seed=0)
    rng = np.random.default_rng(0)
    acts = np.array([agent.act(10 * rng.standard_normal(6)) for _ in range(300)])
    greedy = np.array([agent.act(10 * rng.standard_normal(6), explore=False) for _ in range(50)])
    for x in (acts, greedy):
        assert np.all(x >= NAV_LOW) and np.all(x <= NAV_HIGH) and x.dtype == np.float32
    if noise in ("ou", "gaussian"):
        assert np.mean(acts[:, 0] == 0.0) > 0.2 and np.mean(acts[:, 1] == 1.0) > 0.1  # clipping was needed


def _run(agent, n, seed, reset_at=(5,)):
    """Act, observe and update on a fixed synthetic stream; return everything produced."""
    rng = np.random.default_rng(seed)
    out = []
    for t in range(n):
        if t in reset_at:
            agent.reset_noise()
        obs = rng.standard_normal(agent.obs_dim)
        a = agent.act(obs)
        agent.observe(obs, a, float(rng.standard_normal()), rng.standard_normal(agent.obs_dim), bool(t % 4 == 3))
        info = agent.update()
        out.append((a, info))
    return out


@pytest.mark.parametrize("engine", ["fast", "reference"])
@pytest.mark.parametrize("noise", ["ou", "param"])
def test_checkpoint_round_trip_continues_bit_for_bit(tmp_path, noise, engine):
    cfg = small_config(noise=noise, actor_norm="layer" if noise == "param" else "none",
                       param_noise=ParamNoiseConfig(adapt_interval=3), engine=engine)
    a = DDPG(6, NAV_LOW, NAV_HIGH, cfg, seed=5)
    fill(a, 50)
    _run(a, 12, seed=1)
    path = a.save(tmp_path / "sub" / "agent.pt")
    assert not list(path.parent.glob(".*.tmp"))  # the atomic write left no temporary file
    raw = torch.load(path, weights_only=True)  # plain tensors and containers only
    assert raw["algorithm"] == "ddpg" and raw["updates"] == 12

    b = DDPG.from_checkpoint(path)
    c = DDPG(6, NAV_LOW, NAV_HIGH, cfg, seed=999)  # a different seed, overwritten by load()
    c.load(path)
    obs = np.linspace(-1, 1, 6)
    assert np.array_equal(a.act(obs, explore=False), b.act(obs, explore=False))
    ra, rb, rc = (_run(agent, 10, seed=2, reset_at=(4,)) for agent in (a, b, c))
    for (xa, ia), (xb, ib), (xc, ic) in zip(ra, rb, rc):
        assert np.array_equal(xa, xb) and np.array_equal(xa, xc)
        assert ia == ib == ic
    for p, q in zip(a.state_dict()["critic_opt"]["state"].values(), b.state_dict()["critic_opt"]["state"].values()):
        assert torch.equal(p["exp_avg_sq"], q["exp_avg_sq"])
    for p, q in zip([*a.actor.parameters(), *a.critic_target.parameters()],
                    [*b.actor.parameters(), *b.critic_target.parameters()]):
        assert torch.equal(p, q)
    with pytest.raises(ValueError, match="config"):
        DDPG(6, NAV_LOW, NAV_HIGH, small_config(tau=0.5), seed=5).load_state_dict(load_checkpoint(path))


def test_one_seed_fixes_everything_and_no_global_rng_is_used():
    torch_state, np_state = torch.random.get_rng_state(), np.random.get_state()[1].copy()
    runs = []
    for seed in (7, 7, 8):
        ag = DDPG(6, NAV_LOW, NAV_HIGH, small_config(), seed=seed)
        fill(ag, 40)
        runs.append(_run(ag, 6, seed=3))
    assert torch.equal(torch.random.get_rng_state(), torch_state)
    assert np.array_equal(np.random.get_state()[1], np_state)
    assert all(np.array_equal(x, y) and i == j for (x, i), (y, j) in zip(runs[0], runs[1]))
    assert not np.array_equal(runs[0][0][0], runs[2][0][0])


def test_config_validation_names_the_field():
    for kw, field in [({"tau": 0.0}, "tau"), ({"noise": "pink"}, "noise"), ({"gamma": 1.5}, "gamma"),
                      ({"hidden": ()}, "hidden"), ({"batch_size": 64, "buffer_size": 10}, "buffer_size"),
                      ({"critic_action_layer": 3}, "critic_action_layer"), ({"actor_norm": "group"}, "actor_norm"),
                      ({"grad_engine": "manual", "actor_norm": "layer"}, "grad_engine"),
                      ({"engine": "slow"}, "engine"), ({"engine": "reference", "adam": "loop"}, "adam")]:
        with pytest.raises(ValueError, match=field):
            DDPGConfig(**kw)
    cfg = DDPGConfig()
    assert (cfg.actor_lr, cfg.critic_lr, cfg.critic_weight_decay, cfg.gamma, cfg.tau) == (1e-4, 1e-3, 1e-2, 0.99, 1e-3)
    assert (cfg.batch_size, cfg.buffer_size, cfg.hidden, cfg.noise) == (64, 100_000, (512, 512, 512), "ou")
    assert DDPGConfig.from_dict(cfg.to_dict()) == cfg


class _TimeLimitOnly(gym.Env):
    """Every episode is cut by a time limit after 3 steps; nothing is ever terminal."""

    observation_space = gym.spaces.Box(-1, 1, (2,), np.float32)
    action_space = gym.spaces.Box(np.array([0.0, -1.0], np.float32), np.array([0.25, 1.0], np.float32))

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(2, np.float32), {}

    def step(self, action):
        self.t += 1
        return np.full(2, self.t / 10, np.float32), 1.0, False, self.t == 3, {}


def test_truncation_is_not_stored_as_terminal():
    agent = DDPG(2, NAV_LOW, NAV_HIGH, small_config(batch_size=4), seed=0)
    log = train_gym(agent, _TimeLimitOnly(), total_steps=12, warmup=6, seed=0)
    assert log.episode_lengths == [3, 3, 3, 3]
    assert len(agent.replay) == 12 and np.all(agent.replay.data[:12, -1] == 0.0)


@pytest.mark.slow
def test_ddpg_learns_pendulum():
    """DDPG on Pendulum-v1: mean return >= -300 over 10 noise-free episodes.

    Smaller than the thesis to fit CI: 2 x 128 hidden units instead of 3 x 512, 6 000
    environment steps (1 000 of them random warm-up), actor lr 1e-3 instead of 1e-4, tau 5e-3
    instead of 1e-3 and no critic L2 (the thesis values learn Pendulum too, but need several
    times more steps). OU noise sigma 0.2, theta 0.15, dt = 1 step, one update per step as in
    the thesis. Seed 0 here (-112); seeds 1-7 gave -114, -112, -137, -139, -125, -130, -113
    during development.
    """
    env = gym.make("Pendulum-v1")
    cfg = DDPGConfig(hidden=(128, 128), actor_lr=1e-3, tau=5e-3, critic_weight_decay=0.0)
    agent = DDPG(3, env.action_space.low, env.action_space.high, cfg, seed=0)
    train_gym(agent, env, total_steps=6000, warmup=1000, seed=0)
    returns = evaluate_gym(agent, env, episodes=10)
    assert returns.mean() >= -300, returns
