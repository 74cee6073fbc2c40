"""Registers the navigation environments with gymnasium (called by ``import slamnav``).

Entry points are strings, so registering imports neither the simulator nor torch.
"""

import gymnasium as gym

ENV_IDS = {
    "slamnav/Nav-Env1-v0": "env1",
    "slamnav/Nav-Env2-v0": "env2",
    "slamnav/Nav-Tour-v0": "tour",
}

#: The reality-gap robot's environments (:class:`slamnav.sim2real.RealNavEnv`).
REAL_ENV_IDS = {
    "slamnav/Nav-Env1-Real-v0": "env1",
    "slamnav/Nav-Env2-Real-v0": "env2",
    "slamnav/Nav-Tour-Real-v0": "tour",
}


def register_envs() -> None:
    """Register ``slamnav/Nav-*-v0`` and ``slamnav/Nav-*-Real-v0`` (idempotent)."""
    for ids, entry in ((ENV_IDS, "slamnav.envs:nav_env"), (REAL_ENV_IDS, "slamnav.envs:real_nav_env")):
        for env_id, layout in ids.items():
            if env_id not in gym.registry:
                # The step limit is NavEnv's own ``max_steps`` (400 for evaluation), not a TimeLimit.
                gym.register(id=env_id, entry_point=entry, kwargs={"layout": layout})
