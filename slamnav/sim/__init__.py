"""The 2-D navigation simulator: layouts, pymunk world, lidar, odometry and ``NavEnv``.

The names below are imported on first use (PEP 562), so ``import slamnav.sim.layout`` (reading a
TOML layout) and ``from slamnav.sim import NavConfig`` (the settings, :mod:`slamnav.sim.config`)
import neither numba, pymunk nor gymnasium.
"""

import importlib

_WHERE = {
    "Box": "layout", "Cylinder": "layout", "Layout": "layout", "LayoutError": "layout",
    "available_layouts": "layout", "load_layout": "layout",
    "Lidar": "lidar", "LidarConfig": "lidar", "cast_rays": "lidar",
    "Odometry": "odometry", "World": "world", "NavEnv": "env",
    "NavConfig": "config", "RobotConfig": "config",
}

__all__ = list(_WHERE)


def __getattr__(name):
    if name in _WHERE:
        return getattr(importlib.import_module(f"slamnav.sim.{_WHERE[name]}"), name)
    raise AttributeError(f"module 'slamnav.sim' has no attribute {name!r}")
