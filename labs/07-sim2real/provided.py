"""Lab 7 helpers (you may use these): the reality-gap robot, the training simulator as a probe,
a seeking policy, and the difference model network."""

from __future__ import annotations

import numpy as np

__all__ = ["make_envs", "seek", "DifferenceModel", "observation_difference"]


def make_envs(max_steps=150, gap="default"):
    """``(real_env, probe)``: the "real" robot (slamnav's reality-gap simulator, a gymnasium env
    with ``action_space.low/high``) and ``probe(real_env, action)``, the *training* simulator's
    next observation from the real robot's current state (call it before ``real_env.step``)."""
    from slamnav.sim.env import NavConfig
    from slamnav.sim2real import RealityGap, RealNavEnv
    from slamnav.sim2real.difference import SimProbe, robot_state
    cfg = NavConfig(max_steps=max_steps)
    sim = SimProbe(cfg)
    real = RealNavEnv(cfg, gap=RealityGap() if gap == "default" else RealityGap.zero())
    return real, lambda env, action: sim.next_observation(robot_state(env), action)


def seek(obs):
    """A simple policy: turn towards the target (bearing obs[11]), drive when roughly facing it."""
    phi = float(obs[11])
    return np.array([0.2 if abs(phi) < 1.0 else 0.05, float(np.clip(1.5 * phi, -1, 1))])


def observation_difference(a, b):
    """``a - b`` for observations (..., 14) with the bearing (index 11) wrapped to [-pi, pi)."""
    from slamnav.sim2real.difference import observation_difference as diff
    return diff(a, b)


def DifferenceModel(hidden=(300, 300, 300), seed=0):
    """The difference network d(s, a) of §6.3.1.1 (16 -> hidden -> 14): ``model.net`` (the MLP,
    whose parameters you train), buffers ``model.x_mean, x_std, y_mean, y_std`` (torch float32;
    set them from your normalisation_stats), ``model.forward_standardised(x)`` (the network on
    ``(x - x_mean) / x_std``) and ``model.standardise_targets(y)`` (``(y - y_mean) / y_std``, 0
    where ``y_std`` is 0)."""
    from slamnav.sim2real.difference import DifferenceModel as Model
    return Model(hidden=hidden, seed=seed)
