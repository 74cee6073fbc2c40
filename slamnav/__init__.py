"""slamnav — continuous-control robot navigation with DDPG and RBPF-SLAM reward shaping.

Importing the package registers the gymnasium environments ``slamnav/Nav-Env1-v0``,
``slamnav/Nav-Env2-v0`` and ``slamnav/Nav-Tour-v0``.
"""

__version__ = "0.1.0"

from slamnav.run_profile import profile, sized  # noqa: E402,F401  (the notebooks' quick/full switch)

from slamnav.sim.registration import register_envs as _register_envs

_register_envs()

import slamnav.sim2real  # noqa: E402,F401  (registers slamnav/Nav-*-Real-v0)
