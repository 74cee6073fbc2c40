"""Lab 2 helpers (you may use these): a DQN agent built around your functions, and CartPole."""

from __future__ import annotations

import copy

import numpy as np
import torch

__all__ = ["StudentDQN", "train_cartpole", "one_update"]


class StudentDQN:
    """The agent plumbing of Algorithm 3 (networks, replay buffer, Adam, the periodic target
    copy), calling your ``dqn_update`` and ``linear_epsilon``. Same interface as slamnav's agents."""

    def __init__(self, student, obs_dim, n_actions, seed=0, double=False, lr=2.3e-3, gamma=0.99,
                 target_every=64, eps=(1.0, 0.04, 8000)):
        from slamnav.rl.networks import QNetwork
        from slamnav.rl.replay import ReplayBuffer
        self.s, self.double, self.gamma, self.target_every, self.eps = student, double, gamma, target_every, eps
        self.q = QNetwork(obs_dim, n_actions, (128, 128), generator=torch.Generator().manual_seed(seed))
        self.q_target = copy.deepcopy(self.q).requires_grad_(False)
        self.opt = torch.optim.Adam(self.q.parameters(), lr=lr)
        self.replay = ReplayBuffer(obs_dim, 1, 100_000, 64, np.random.default_rng(seed))
        self.rng, self.n_actions, self.steps, self.updates = np.random.default_rng(seed + 1), n_actions, 0, 0

    def act(self, obs, explore=True):
        if explore and self.rng.random() < self.s.linear_epsilon(self.steps, *self.eps):
            return int(self.rng.integers(self.n_actions))
        with torch.no_grad():
            return int(self.q(torch.as_tensor(np.asarray(obs, np.float32))[None]).argmax())

    def observe(self, obs, action, reward, next_obs, terminated):
        self.replay.add(obs, float(action), reward, next_obs, terminated)
        self.steps += 1

    def update(self):
        out = self.s.dqn_update(self.q, self.q_target, self.opt, self.replay.sample(), self.gamma, 1.0,
                                self.double, 10.0)
        self.updates += 1
        if self.updates % self.target_every == 0:
            self.q_target.load_state_dict(self.q.state_dict())
        return out

    def reset_noise(self):
        pass


def train_cartpole(student, steps=6000, seed=0, double=False):
    """Train :class:`StudentDQN` on CartPole-v1 (one update every second step after 1000 random
    steps); returns ``(agent, episode_returns, greedy_returns)`` (10 greedy evaluation episodes).
    The training log is ``agent.log``: ``episode_returns``, ``episode_lengths`` and ``q_mean``, the
    mean batch Q that your ``dqn_update`` returned at each update (compare it with the returns)."""
    import gymnasium as gym
    from slamnav.rl.loop import evaluate_gym, train_gym
    torch.manual_seed(seed)
    agent = StudentDQN(student, 4, 2, seed=seed, double=double)
    agent.log = train_gym(agent, gym.make("CartPole-v1"), steps, warmup=1000, seed=seed, train_every=2)
    return agent, np.array(agent.log.episode_returns), evaluate_gym(agent, gym.make("CartPole-v1"), 10)


def one_update(student, seed=0, batch_size=64):
    """One call of your ``dqn_update`` on a fresh CartPole-sized agent (4 observations, 2 actions)
    whose replay buffer holds ``batch_size`` random transitions. Returns ``(out, change)``: the dict
    your function returned and, per online-network parameter, the largest absolute change the
    optimizer step made (all zero means no step was taken; the target network must stay as it was,
    which ``change["target"]`` reports)."""
    agent = StudentDQN(student, 4, 2, seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(batch_size):
        obs = rng.normal(size=4)
        agent.observe(obs, int(rng.integers(2)), float(rng.normal()), obs + 0.1 * rng.normal(size=4),
                      bool(rng.random() < 0.1))
    agent.replay.batch_size = batch_size
    before = copy.deepcopy(agent.q.state_dict())
    target_before = copy.deepcopy(agent.q_target.state_dict())
    out = agent.update()
    change = {k: float((v - before[k]).abs().max()) for k, v in agent.q.state_dict().items()}
    change["target"] = max(float((v - target_before[k]).abs().max()) for k, v in agent.q_target.state_dict().items())
    return out, change
