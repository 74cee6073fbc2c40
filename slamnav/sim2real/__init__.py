"""Sim-to-real (thesis §6.3, Algorithm 9, §7.5) against a reality-gap simulator.

"Real" in this package means :class:`RealNavEnv`, a second simulator that differs from the
training one the way a real robot does (:class:`RealityGap`) — not hardware. Importing the
package registers ``slamnav/Nav-Env1-Real-v0``, ``slamnav/Nav-Env2-Real-v0`` and
``slamnav/Nav-Tour-Real-v0``.
"""

from slamnav.sim2real.gap import RealityGap
from slamnav.sim2real.real_env import (REAL_ENV_IDS, BiasedOdometry, RealNavEnv, RealWorld, X4Scanner,
                                       register_real_envs)

register_real_envs()

__all__ = ["RealityGap", "RealNavEnv", "RealWorld", "X4Scanner", "BiasedOdometry", "REAL_ENV_IDS",
           "register_real_envs"]
