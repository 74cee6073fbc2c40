"""Lab 6 helpers (you may use these): a small DDPG actor and a batch of states to measure on."""

from __future__ import annotations

import numpy as np
import torch

__all__ = ["make_actor", "random_states", "autocorrelation"]


def make_actor(seed=0, norm="layer", hidden=(64, 64)):
    """A DDPG actor for 10 lidar beams + 2 target coordinates -> (v in [0, 0.25], omega in [-1, 1]),
    with ``actor.perturbable()`` (False for layer-norm parameters)."""
    from slamnav.rl.networks import Actor
    return Actor(12, [0.0, -1.0], [0.25, 1.0], hidden=hidden, norm=norm,
                 generator=torch.Generator().manual_seed(seed))


def random_states(n=256, seed=0):
    """``(n, 12)`` float32 observations: beam ranges in [0.1, 3.5] m, target (distance, angle)."""
    rng = np.random.default_rng(seed)
    obs = np.concatenate([rng.uniform(0.1, 3.5, (n, 10)), rng.uniform(0, 5, (n, 1)),
                          rng.uniform(-np.pi, np.pi, (n, 1))], axis=1)
    return torch.tensor(obs, dtype=torch.float32)


def autocorrelation(x, max_lag):
    """Sample autocorrelation of a 1-D series at lags 0..max_lag."""
    x = np.asarray(x, dtype=np.float64) - np.mean(x)
    var = np.mean(x * x)
    return np.array([np.mean(x[: len(x) - k] * x[k:]) / var for k in range(max_lag + 1)])
