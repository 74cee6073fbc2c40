"""Registers the navigation environments with gymnasium (called by ``import slamnav``)."""

import gymnasium as gym

ENV_IDS = {
    "slamnav/Nav-Env1-v0": "env1",
    "slamnav/Nav-Env2-v0": "env2",
    "slamnav/Nav-Tour-v0": "tour",
}


def register_envs() -> None:
    for env_id, layout in ENV_IDS.items():
        if env_id not in gym.registry:
            # The step limit is NavEnv's own ``max_steps`` (400 for evaluation), not a TimeLimit.
            gym.register(id=env_id, entry_point="slamnav.sim.env:NavEnv", kwargs={"layout": layout})
