"""A small generic training / evaluation loop for gymnasium environments.

Used by the learning tests (CartPole, Pendulum) and ``bench/bench_ddpg.py``; the
navigation experiments have their own loop (env + SLAM + rewards) elsewhere.

Any agent with ``act(obs, explore)``, ``observe(obs, action, reward, next_obs, terminated)``,
``update() -> dict`` and ``reset_noise()`` fits (:class:`~slamnav.rl.ddpg.DDPG`,
:class:`~slamnav.rl.dqn.DQN`). Per environment step: act (uniformly random actions during
the first ``warmup`` steps), step the env, store the transition with ``terminated`` (never
``truncated``), and -- once ``t >= warmup`` -- take ``updates_per_step`` gradient steps.
At an episode's end the env is reset and the agent's noise re-drawn.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

__all__ = ["TrainLog", "train_gym", "evaluate_gym"]


@dataclass
class TrainLog:
    """Per-episode returns and lengths, and per-update mean batch Q."""

    episode_returns: list = field(default_factory=list)
    episode_lengths: list = field(default_factory=list)
    q_mean: list = field(default_factory=list)
    steps: int = 0


def train_gym(agent, env: gym.Env, total_steps: int, warmup: int = 1000, seed: int = 0,
              updates_per_step: int = 1, train_every: int = 1) -> TrainLog:
    """Train ``agent`` on ``env`` for ``total_steps`` environment steps (see the module docstring).

    ``seed`` seeds the env's first reset and its action space (for the warm-up actions).
    Gradient steps happen on every ``train_every``-th environment step after the warm-up,
    ``updates_per_step`` of them each time (DDPG in the thesis: 1 and 1).
    """
    if total_steps < 1:
        raise ValueError(f"total_steps must be >= 1, got {total_steps}")
    if warmup < 0:
        raise ValueError(f"warmup must be >= 0, got {warmup}")
    if updates_per_step < 0:
        raise ValueError(f"updates_per_step must be >= 0, got {updates_per_step}")
    if train_every < 1:
        raise ValueError(f"train_every must be >= 1, got {train_every}")
    log = TrainLog()
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    agent.reset_noise()
    ep_return, ep_len = 0.0, 0
    for t in range(total_steps):
        action = env.action_space.sample() if t < warmup else agent.act(obs, explore=True)
        next_obs, reward, terminated, truncated, _ = env.step(action)
        agent.observe(obs, action, reward, next_obs, terminated)
        obs = next_obs
        ep_return += float(reward)
        ep_len += 1
        if t >= warmup and (t - warmup) % train_every == 0:
            for _ in range(updates_per_step):
                log.q_mean.append(agent.update()["q_mean"])
        if terminated or truncated:
            log.episode_returns.append(ep_return)
            log.episode_lengths.append(ep_len)
            ep_return, ep_len = 0.0, 0
            obs, _ = env.reset()
            agent.reset_noise()
    log.steps = total_steps
    return log


def evaluate_gym(agent, env: gym.Env, episodes: int, seed: int = 10_000) -> np.ndarray:
    """Returns of ``episodes`` noise-free episodes (``act(explore=False)``), seeds ``seed, seed+1, ...``."""
    returns = []
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        done, total = False, 0.0
        while not done:
            obs, reward, terminated, truncated, _ = env.step(agent.act(obs, explore=False))
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
    return np.array(returns)
