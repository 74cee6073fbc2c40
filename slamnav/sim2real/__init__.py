"""Sim-to-real (thesis §6.3, Algorithm 9, §7.5) against a reality-gap simulator.

"Real" in this package means :class:`RealNavEnv`, a second simulator that differs from the
training one the way a real robot does (:class:`RealityGap`) — not hardware. ``import slamnav``
registers ``slamnav/Nav-Env1-Real-v0``, ``slamnav/Nav-Env2-Real-v0`` and
``slamnav/Nav-Tour-Real-v0`` (:mod:`slamnav.sim.registration`). The names below are imported on
first use, so the CLI can describe ``slamnav sim2real`` without importing torch.
"""

import importlib

_WHERE = {
    "RealityGap": "gap", "RealNavEnv": "real_env", "RealWorld": "real_env", "X4Scanner": "real_env",
    "BiasedOdometry": "real_env", "REAL_ENV_IDS": "real_env", "register_real_envs": "real_env",
}

__all__ = list(_WHERE)


def __getattr__(name):
    if name in _WHERE:
        return getattr(importlib.import_module(f"slamnav.sim2real.{_WHERE[name]}"), name)
    raise AttributeError(f"module 'slamnav.sim2real' has no attribute {name!r}")
