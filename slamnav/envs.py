"""The registered environments: the simulator with the thesis's default reward and a renderer.

``gym.make("slamnav/Nav-Env1-v0", **fields)`` calls :func:`nav_env`; ``…-Real-v0`` calls
:func:`real_nav_env`. They add what the simulator itself does not import (dependencies run
layout → world → env → reward → figures): r_exp of eq. 5.6/5.7 as the reward unless
``reward_fn`` is given, and :func:`draw_env` as the ``rgb_array`` renderer.
"""

from __future__ import annotations

from slamnav.rewards import ExpDistanceReward
from slamnav.sim.env import NavEnv
from slamnav.sim2real.real_env import RealNavEnv
from slamnav.viz.scene import draw_scene


def draw_env(env: NavEnv):
    """The top-down RGB picture of ``env`` now: arena, robot, its lidar rays, target, trajectory."""
    return draw_scene(env.layout, pose=env.world.pose, robot=env.config.robot,
                      rays=(env.ranges, env.lidar.angles, env.config.lidar_max_range),
                      target=env.target, trajectory=env.trajectory)


def nav_env(reward_fn=None, renderer=None, **kwargs) -> NavEnv:
    """A :class:`NavEnv` with r_exp and :func:`draw_env` unless told otherwise."""
    return NavEnv(reward_fn=ExpDistanceReward() if reward_fn is None else reward_fn,
                  renderer=draw_env if renderer is None else renderer, **kwargs)


def real_nav_env(reward_fn=None, renderer=None, **kwargs) -> RealNavEnv:
    """A :class:`RealNavEnv` (the reality-gap robot) with r_exp and :func:`draw_env`."""
    return RealNavEnv(reward_fn=ExpDistanceReward() if reward_fn is None else reward_fn,
                      renderer=draw_env if renderer is None else renderer, **kwargs)


nav_env.metadata = NavEnv.metadata                  # gym.make reads the render modes from the creator
real_nav_env.metadata = RealNavEnv.metadata
