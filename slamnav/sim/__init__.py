"""The 2-D navigation simulator: layouts, pymunk world, lidar, odometry and ``NavEnv``."""

from slamnav.sim.layout import Box, Cylinder, Layout, LayoutError, available_layouts, load_layout
from slamnav.sim.lidar import Lidar, LidarConfig, cast_rays
from slamnav.sim.odometry import Odometry
from slamnav.sim.world import RobotConfig, World
from slamnav.sim.env import NavConfig, NavEnv

__all__ = ["Box", "Cylinder", "Layout", "LayoutError", "available_layouts", "load_layout",
           "Lidar", "LidarConfig", "cast_rays", "Odometry", "RobotConfig", "World",
           "NavConfig", "NavEnv"]
