"""Algorithm 4's episode loop, shared by every trainer, and a gymnasium train/evaluate pair.

:func:`run_episode` is the inner loop of Algorithm 4 (thesis §3.4), the same for the
navigation runs (:class:`slamnav.train.Trainer`) and for gymnasium environments
(:func:`train_gym`, used by the learning tests and bench/bench_ddpg.py): receive ``s_1``,
reset the exploration noise, then per step act, execute, store the transition and update.
Everything a trainer decides around it -- the warm-up actions, when and how often to update,
what to log, when to stop -- comes from a :class:`Hooks` object; logging, progress bars and
checkpoints run between episodes in the trainer's own (short) episode loop.

Any agent with ``act(obs, explore)``, ``observe(obs, action, reward, next_obs, terminated)``,
``update() -> dict`` and ``reset_noise()`` fits (:class:`~slamnav.rl.ddpg.DDPG`,
:class:`~slamnav.rl.dqn.DQN`). The transition is stored with ``terminated`` (never
``truncated``: a time limit still bootstraps).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

__all__ = ["Episode", "Hooks", "TrainLog", "run_episode", "train_gym", "evaluate_gym"]


class Hooks:
    """What a trainer decides around :func:`run_episode`; ``t`` counts the environment steps
    taken so far over the whole run. The defaults: never warm up, one update per step, no
    step budget, no logging."""

    def warming_up(self, t: int) -> bool:
        """Before step ``t + 1``: take a random warm-up action instead of the policy's?"""
        return False

    def warmup_action(self):
        raise NotImplementedError("a Hooks that warms up must say how to draw a warm-up action")

    def updates_due(self, t: int) -> int:
        """After step ``t``: how many gradient steps to take now."""
        return 1

    def on_update(self, info: dict) -> None:
        """Called with what every ``agent.update()`` returned."""

    def on_step(self, t: int) -> None:
        """Called after step ``t`` and its updates."""

    def out_of_steps(self, t: int) -> bool:
        """Stop before taking step ``t + 1`` (the run's step budget is spent)?"""
        return False


@dataclass
class Episode:
    """What one episode produced: its steps and undiscounted return, the last step's ``info``,
    and ``done`` -- False when the step budget ran out before the episode ended."""

    steps: int = 0
    ret: float = 0.0
    info: dict = field(default_factory=dict)
    done: bool = False


def run_episode(env: gym.Env, agent, hooks: Hooks, t: int = 0, reset_seed: int | None = None,
                reset_options: dict | None = None) -> Episode:
    """One episode of Algorithm 4 from run step ``t``: the thesis's inner loop, nothing else."""
    obs, info = env.reset(seed=reset_seed, options=reset_options)  # receive the initial state s_1
    agent.reset_noise()  # a fresh exploration process N (OU to its mean, or a new perturbation)
    ep = Episode()
    while not hooks.out_of_steps(t):
        # a_t = clip(pi(s_t) + N_t, low, high), or a uniformly random action during warm-up
        action = hooks.warmup_action() if hooks.warming_up(t) else agent.act(obs, explore=True)
        next_obs, reward, terminated, truncated, info = env.step(action)  # execute a_t, observe r_t, s_{t+1}
        agent.observe(obs, action, reward, next_obs, terminated)  # store (s_t, a_t, r_t, s_{t+1}, d_t) in R
        obs, t = next_obs, t + 1
        ep.steps, ep.ret = ep.steps + 1, ep.ret + float(reward)
        for _ in range(hooks.updates_due(t)):  # sample a mini-batch; update critic, actor and targets
            hooks.on_update(agent.update())
        hooks.on_step(t)
        if terminated or truncated:
            ep.done = True
            break
    ep.info = info
    return ep


@dataclass
class TrainLog:
    """Per-episode returns and lengths, and per-update mean batch Q."""

    episode_returns: list = field(default_factory=list)
    episode_lengths: list = field(default_factory=list)
    q_mean: list = field(default_factory=list)
    steps: int = 0


class _GymHooks(Hooks):
    """:func:`train_gym`'s schedule: ``warmup`` random steps, then ``updates_per_step`` updates on
    every ``train_every``-th step; stop after ``total_steps``."""

    def __init__(self, env, log, total_steps, warmup, updates_per_step, train_every):
        self.env, self.log, self.total = env, log, total_steps
        self.warmup, self.per_step, self.every = warmup, updates_per_step, train_every

    def warming_up(self, t):
        return t < self.warmup

    def warmup_action(self):
        return self.env.action_space.sample()

    def updates_due(self, t):
        k = t - 1 - self.warmup  # steps since the warm-up, not counting this one
        return self.per_step if k >= 0 and k % self.every == 0 else 0

    def on_update(self, info):
        self.log.q_mean.append(info["q_mean"])

    def out_of_steps(self, t):
        return t >= self.total


def train_gym(agent, env: gym.Env, total_steps: int, warmup: int = 1000, seed: int = 0,
              updates_per_step: int = 1, train_every: int = 1) -> TrainLog:
    """Train ``agent`` on ``env`` for ``total_steps`` environment steps with :func:`run_episode`.

    ``seed`` seeds the env's first reset and its action space (for the warm-up actions, which
    are uniformly random for the first ``warmup`` steps). Gradient steps happen on every
    ``train_every``-th environment step after the warm-up, ``updates_per_step`` of them each
    time (DDPG in the thesis: 1 and 1). An episode cut by the step budget is not logged.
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
    hooks = _GymHooks(env, log, total_steps, warmup, updates_per_step, train_every)
    env.action_space.seed(seed)
    t, first = 0, True
    while t < total_steps:
        ep = run_episode(env, agent, hooks, t, reset_seed=seed if first else None)
        t, first = t + ep.steps, False
        if ep.done:
            log.episode_returns.append(ep.ret)
            log.episode_lengths.append(ep.steps)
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
