"""A navigation run's schedule around Algorithm 4 (:func:`slamnav.rl.loop.run_episode`): the
warm-up of uniformly random actions, one update per step after it, and the mean batch Q logged
every ``q_log_every`` steps (Fig. 7.3)."""

from __future__ import annotations

import numpy as np

from slamnav.config import TrainConfig
from slamnav.rl.loop import Hooks
from slamnav.run_log import Progress

__all__ = ["RunHooks"]


class RunHooks(Hooks):
    """``warmup_steps`` uniformly random actions (from the run's own generator), then one update
    per step once the replay buffer holds a batch; the mean batch Q is averaged over every
    ``q_log_every`` steps into q_values.csv."""

    def __init__(self, cfg: TrainConfig, progress: Progress, env, agent, warm_rng: np.random.Generator):
        self.cfg, self.p, self.agent, self.rng = cfg, progress, agent, warm_rng
        self.low, self.high = env.action_space.low.astype(np.float64), env.action_space.high.astype(np.float64)

    def warming_up(self, t: int) -> bool:
        return t < self.cfg.warmup_steps

    def warmup_action(self):
        return self.rng.uniform(self.low, self.high).astype(np.float32)

    def updates_due(self, t: int) -> int:
        return int(t > self.cfg.warmup_steps and len(self.agent.replay) >= self.agent.config.batch_size)

    def on_update(self, info: dict) -> None:
        self.p.q_sum += info["q_mean"]
        self.p.q_count += 1

    def on_step(self, t: int) -> None:
        p = self.p
        p.total_steps = t
        if t % self.cfg.q_log_every == 0 and p.q_count:
            p.q_rows.append([t, p.q_sum / p.q_count])
            p.q_sum, p.q_count = 0.0, 0
