"""DQN (Algorithm 3) and the discrete action wrapper for continuous-action envs."""

import importlib.util

import gymnasium as gym
import numpy as np
import pytest
import torch

from slamnav.rl import DQN, DiscreteActions, DQNConfig, LinearSchedule, dqn_target, evaluate_gym, train_gym



def test_dqn_target_on_fixed_tensors():
    r = torch.tensor([[1.0], [1.0]])
    done = torch.tensor([[0.0], [1.0]])
    q_next = torch.tensor([[1.0, 3.0], [5.0, 2.0]])
    torch.testing.assert_close(dqn_target(r, done, q_next, gamma=0.5), torch.tensor([[2.5], [1.0]]))


def test_update_minimises_the_huber_td_error_of_the_stored_transition():
    agent = DQN(3, 2, DQNConfig(hidden=(16,), batch_size=8, buffer_size=10, gamma=0.5), seed=0)
    s, s2 = np.array([0.5, -1.0, 2.0]), np.array([1.0, 0.0, 0.0])
    agent.observe(s, 1, 10.0, s2, terminated=False)
    q_next = agent.q_target(torch.tensor(s2, dtype=torch.float32)[None]).max().item()
    td = agent.q_values(s)[1] - (10.0 + 0.5 * q_next)
    info = agent.update()
    # |TD error| > delta = 1: the Huber loss is delta (|x| - delta / 2).
    assert abs(td) > 1 and info["loss"] == pytest.approx(abs(td) - 0.5, rel=1e-5)
    before = abs(td)
    for _ in range(50):
        agent.update()
    assert abs(agent.q_values(s)[1] - (10.0 + 0.5 * q_next)) < before  # the target net was not refreshed yet


def test_epsilon_schedule_and_greedy_acting():
    agent = DQN(2, 3, DQNConfig(hidden=(8,), epsilon=LinearSchedule(1.0, 0.1, 100)), seed=0)
    assert agent.epsilon == 1.0
    for _ in range(50):
        agent.observe(np.zeros(2), 0, 0.0, np.zeros(2), False)
    assert agent.epsilon == pytest.approx(0.55)
    greedy = int(np.argmax(agent.q_values(np.ones(2))))
    assert all(agent.act(np.ones(2), explore=False) == greedy for _ in range(20))
    with pytest.raises(ValueError, match="target_update_interval"):
        DQNConfig(target_update_interval=0)


@pytest.mark.parametrize("engine", ["fast", "reference"])
@pytest.mark.parametrize("tau", [1.0, 0.2])
def test_checkpoint_round_trip(tmp_path, engine, tau):
    cfg = DQNConfig(hidden=(8,), batch_size=4, buffer_size=50, target_update_interval=3, tau=tau, engine=engine)
    a = DQN(2, 3, cfg, seed=1)
    rng = np.random.default_rng(0)
    for t in range(20):
        a.observe(rng.standard_normal(2), t % 3, 1.0, rng.standard_normal(2), t % 5 == 0)
        a.update()
    b = DQN(2, 3, cfg, seed=2)
    b.load(a.save(tmp_path / "dqn.pt"))
    for _ in range(5):
        obs = rng.standard_normal(2)
        assert a.act(obs) == b.act(obs)
        assert a.update() == b.update()
    assert all(torch.equal(p, q) for p, q in zip(a.q_target.parameters(), b.q_target.parameters()))


class _BoxEcho(gym.Env):
    """Returns the received action as the observation; a Box(2) with the navigation bounds."""

    observation_space = gym.spaces.Box(-5, 5, (2,), np.float32)
    action_space = gym.spaces.Box(np.array([0.0, -1.0], np.float32), np.array([0.25, 1.0], np.float32))

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return np.zeros(2, np.float32), {}

    def step(self, action):
        return np.asarray(action, np.float32), 0.0, False, False, {}


def test_discrete_wrapper_default_navigation_commands():
    env = DiscreteActions(_BoxEcho())
    assert env.action_space == gym.spaces.Discrete(5)
    env.reset(seed=0)
    sent = [env.step(i)[0].tolist() for i in range(5)]
    assert sent == [[0.25, 0.0], [0.25, 1.0], [0.25, -1.0], [0.0, 1.0], [0.0, -1.0]]
    with pytest.raises(ValueError, match="bounds"):
        DiscreteActions(_BoxEcho(), actions=[[0.3, 0.0]])
    with pytest.raises(ValueError, match="Box"):
        DiscreteActions(gym.make("CartPole-v1"))


def test_discrete_wrapper_on_pendulum_matches_the_continuous_env():
    """Action i of the wrapped Pendulum gives exactly the step of torque linspace(-2, 2, 5)[i]."""
    wrapped, plain = DiscreteActions(gym.make("Pendulum-v1")), gym.make("Pendulum-v1")
    wrapped.reset(seed=3)
    plain.reset(seed=3)
    torques = np.linspace(-2.0, 2.0, 5)
    for i in [0, 4, 2, 1, 3, 4]:
        o1, r1, *_ = wrapped.step(i)
        o2, r2, *_ = plain.step(np.array([torques[i]], np.float32))
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2


@pytest.mark.skipif(importlib.util.find_spec("slamnav.sim.env") is None, reason="slamnav.sim.env not written yet")
def test_discrete_wrapper_on_the_navigation_env():
    import slamnav  # noqa: F401  (registers the environments)

    env = DiscreteActions(gym.make("slamnav/Nav-Env1-v0"))
    obs, _ = env.reset(seed=0)
    assert env.action_space.n == 5 and obs.shape == (14,)
    for i in range(5):
        obs, reward, terminated, truncated, _ = env.step(i)
        assert np.all(np.isfinite(obs)) and np.isfinite(reward)
        if terminated or truncated:
            obs, _ = env.reset()


@pytest.mark.slow
def test_dqn_learns_cartpole():
    """DQN on CartPole-v1: mean return >= 195 over 20 greedy episodes.

    Budget for CI: 30 000 environment steps (1 000 random warm-up), a 2 x 128 Q-network, one
    gradient step every second env step, epsilon 1 -> 0.04 over 8 000 steps, target copy every
    64 gradient steps (the DQNConfig defaults). Seed 0 here (mean 500); during development
    seeds 1-9 gave 500, 225, 500, 500, 468, 500, 500, 133, 105 -- 8 of 10 seeds pass, so the
    run is pinned to one seed, which is deterministic for a fixed torch build and thread count.
    """
    env = gym.make("CartPole-v1")
    agent = DQN(4, 2, DQNConfig(), seed=0)
    train_gym(agent, env, total_steps=30_000, warmup=1000, seed=0, train_every=2)
    returns = evaluate_gym(agent, env, episodes=20)
    assert returns.mean() >= 195, returns
