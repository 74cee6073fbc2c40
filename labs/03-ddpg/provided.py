"""Lab 3 helpers (you may use these): networks, the tensors a soft update moves, a batch type,
and a DDPG agent around your functions for the experiments."""

from __future__ import annotations

import copy
from typing import NamedTuple

import numpy as np
import torch

__all__ = ["LabBatch", "make_networks", "soft_tensors", "StudentDDPG", "train_pendulum"]


class LabBatch(NamedTuple):
    """A mini-batch: ``obs (B, O)``, ``action (B, A)``, ``reward (B, 1)``, ``next_obs (B, O)``,
    ``terminated (B, 1)``, ``truncated (B, 1)`` (floats, 1.0 = true)."""

    obs: torch.Tensor
    action: torch.Tensor
    reward: torch.Tensor
    next_obs: torch.Tensor
    terminated: torch.Tensor
    truncated: torch.Tensor


def soft_tensors(net):
    """What a soft target update moves: ``net``'s parameters, then its floating-point buffers
    (batch-norm running statistics), in a fixed order. Use it for both networks of a pair."""
    return [*net.parameters(), *(b for b in net.buffers() if b.is_floating_point())]


def make_networks(obs_dim, action_low, action_high, hidden=(64, 64), seed=0, norm="none"):
    """``(actor, critic, actor_target, critic_target)`` of §5.1 with the targets initialised equal
    to the online networks (targets without gradients, in eval mode)."""
    from slamnav.rl.networks import Actor, Critic
    g = torch.Generator().manual_seed(seed)
    actor = Actor(obs_dim, action_low, action_high, hidden, norm, generator=g)
    critic = Critic(obs_dim, len(action_low), hidden, 1, norm, generator=g)
    targets = [copy.deepcopy(n).requires_grad_(False).eval() for n in (actor, critic)]
    return actor, critic, targets[0], targets[1]


class StudentDDPG:
    """Algorithm 4's plumbing (replay buffer, Adam, OU noise) around your ``ddpg_update``."""

    def __init__(self, student, obs_dim, action_low, action_high, seed=0, gamma=0.99, tau=5e-3, batch=64):
        from slamnav.rl.noise import OrnsteinUhlenbeckNoise
        from slamnav.rl.replay import ReplayBuffer
        self.s, self.gamma, self.tau = student, gamma, tau
        self.low, self.high = np.asarray(action_low, np.float32), np.asarray(action_high, np.float32)
        self.actor, self.critic, self.actor_t, self.critic_t = make_networks(obs_dim, action_low, action_high,
                                                                             (64, 64), seed)
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=1e-3)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=1e-3)
        self.replay = ReplayBuffer(obs_dim, len(action_low), 100_000, batch, np.random.default_rng(seed))
        self.noise = OrnsteinUhlenbeckNoise(len(action_low), np.random.default_rng(seed + 1), sigma=0.3)

    def act(self, obs, explore=True):
        with torch.no_grad():
            a = self.actor(torch.as_tensor(np.asarray(obs, np.float32))[None])[0].numpy()
        if explore:
            a = a + self.noise.sample() * (self.high - self.low) / 2
        return np.clip(a, self.low, self.high).astype(np.float32)

    def observe(self, obs, action, reward, next_obs, terminated):
        self.replay.add(obs, action, reward, next_obs, terminated)

    def update(self):
        b = self.replay.sample()
        batch = LabBatch(b.obs, b.action, b.reward, b.next_obs, b.terminated, torch.zeros_like(b.terminated))
        return self.s.ddpg_update(self.actor, self.critic, self.actor_t, self.critic_t, self.actor_opt,
                                  self.critic_opt, batch, self.gamma, self.tau)

    def reset_noise(self):
        self.noise.reset()


def train_pendulum(student, steps=4000, seed=0):
    """Train :class:`StudentDDPG` on Pendulum-v1 (returns near -150 are good, about -1200 random).
    Returns ``(agent, episode_returns, greedy_returns)``."""
    import gymnasium as gym
    from slamnav.rl.loop import evaluate_gym, train_gym
    torch.manual_seed(seed)
    env = gym.make("Pendulum-v1")
    agent = StudentDDPG(student, 3, env.action_space.low, env.action_space.high, seed=seed)
    log = train_gym(agent, env, steps, warmup=500, seed=seed)
    return agent, np.array(log.episode_returns), evaluate_gym(agent, gym.make("Pendulum-v1"), 3)
