"""What a run drives, built from a :class:`~slamnav.config.TrainConfig`: the environment, the RBPF
and its hook into the environment when the config uses SLAM, the reward (with the map term of
eq. 5.11 when asked), and the DDPG agent.

Training (:mod:`slamnav.train`), evaluation (:mod:`slamnav.evaluate`) and sim-to-real
(:mod:`slamnav.sim2real`) all start here, so a trained policy is evaluated and transferred in
exactly the setting it was trained in.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import gymnasium as gym

from slamnav.config import TrainConfig
from slamnav.rewards import MapTerm, RewardMap, make_reward
from slamnav.rl.config import DDPGConfig
from slamnav.rl.ddpg import DDPG
from slamnav.sim.config import NavConfig
from slamnav.sim.env import NavEnv
from slamnav.slam.rbpf import RBPF
from slamnav.slam_loop import SlamInTheLoop


def nav_config(cfg: TrainConfig) -> NavConfig:
    """The run's :class:`NavConfig` (its ``[env]`` table, ``cfg.env``)."""
    return cfg.env


def agent_config(cfg: TrainConfig) -> DDPGConfig:
    """The run's :class:`DDPGConfig` (its ``[agent]`` table, ``cfg.agent``)."""
    return cfg.agent


@dataclass
class Setup:
    """Everything a run (or an evaluation) drives: env, SLAM hook, reward map, agent."""

    env: gym.Env
    slam: object | None
    loop: SlamInTheLoop | None
    reward_map: RewardMap | None
    agent: object


def build(cfg: TrainConfig, layout: str | None = None, max_steps: int | None = None, agent=None) -> Setup:
    """Construct the env (with ``layout``/``max_steps`` overriding the config's, for
    evaluation and transfer), the RBPF if the config uses SLAM, the reward, and the agent."""
    nav = cfg.env
    if layout is not None:
        nav = nav.replace(layout=layout)
    if max_steps is not None:
        nav = nav.replace(max_steps=max_steps)
    env = NavEnv(nav)
    slam = loop = reward_map = None
    if cfg.uses_slam:
        slam = RBPF(bounds=env.layout.bounds, resolution=cfg.slam.resolution,
                    n_particles=cfg.slam.n_particles, seed=cfg.seed,
                    **dataclasses.asdict(cfg.slam.options))
        if cfg.reward.map_term:
            reward_map = RewardMap(env.layout.bounds, cfg.slam.resolution)
        loop = SlamInTheLoop(env, slam, cfg.pose_source, reward_map, cfg.slam.refresh_threshold,
                             cfg.slam.refresh_min_cells, cfg.slam.refresh_every)
    else:
        env.set_pose_source(cfg.pose_source)
    lidar = nav.lidar()
    map_term = MapTerm(cfg.reward.map_weight, math.degrees(lidar.fov), lidar.max_range,
                       cfg.reward.certainty) if cfg.reward.map_term else None
    env.reward_fn = make_reward(cfg.reward.name, map_term, reward_map, **cfg.reward.params)
    if agent is None:
        agent = DDPG(env.observation_space.shape[0], env.action_space.low, env.action_space.high,
                     cfg.agent, seed=cfg.seed)
    return Setup(env, slam, loop, reward_map, agent)


def episode_options(cfg: TrainConfig, env) -> dict | None:
    """``reset`` options of an episode: the config's named target, if any."""
    if cfg.target:
        return {"target": env.layout.targets[cfg.target]}
    return None
