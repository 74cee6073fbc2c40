"""The simulator's settings as frozen dataclasses: :class:`NavConfig` (every setting of
:class:`~slamnav.sim.env.NavEnv`) and :class:`RobotConfig` (the robot's footprint, mass and
actuation limits).

This module imports only numpy (through :mod:`slamnav.sim.layout`) and :mod:`slamnav.validation`,
so a training config's ``[env]`` table is read and validated without importing pymunk, numba or
gymnasium.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from slamnav.sim.layout import Layout
from slamnav.validation import between, check, each, ge, gt, one_of, replace

if TYPE_CHECKING:
    from slamnav.sim.lidar import LidarConfig

__all__ = ["NavConfig", "RobotConfig"]


@dataclass(frozen=True)
class RobotConfig:
    """Footprint (length along the heading × width), mass and actuation limits."""

    length: float = 0.24
    width: float = 0.20
    mass: float = 2.8
    max_force: float = 60.0      # N, the pivot joint's bound (≈ 2 g for 2.8 kg)
    max_torque: float = 6.0      # N·m, the gear joint's bound

    def __post_init__(self):
        check(self, length=gt(0), width=gt(0), mass=gt(0), max_force=gt(0), max_torque=gt(0))

    @property
    def radius(self) -> float:
        """Radius of the circle enclosing the footprint."""
        return math.hypot(self.length, self.width) / 2



@dataclass(frozen=True)
class NavConfig:
    """Every setting of :class:`NavEnv`; ``gym.make(id, **overrides)`` replaces fields by name.

    Angles are in degrees here (they are read from TOML configs); the environment converts.
    Choices the thesis leaves open are documented in the book's appendices: the control
    period (0.2 s), the substeps (5 × 40 ms: at 0.25 m/s the robot moves 1 cm per substep,
    a tenth of its half-width), the crash rule (contact) and the odometry noise.
    """

    layout: str | Layout = "env1"     # a shipped name, a .toml path, or a Layout
    control_period: float = 0.2
    v_max: float = 0.25                  # m/s: the action box v in [0, v_max] (thesis §5)
    w_max: float = 1.0                   # rad/s: omega in [-w_max, w_max]
    substeps: int = 5
    max_steps: int = 1000
    reach_distance: float = 0.2
    crash_range: float | None = None
    random_start: bool = False
    min_target_distance: float = 0.4
    target_margin: float = 0.04          # extra clearance beyond the robot's radius for targets/starts
    lidar_beams: int = 10
    lidar_fov: float = 180.0
    lidar_min_range: float = 0.2
    lidar_max_range: float = 2.0
    lidar_noise: float = 0.01
    lidar_dropout: float = 0.0
    dense_beams: int = 180
    dense_fov: float = 180.0
    dense_max_range: float = 2.0
    odom_noise: tuple[float, float, float, float] = (0.05, 0.02, 0.05, 0.02)
    pose_source: str = "true"
    robot: RobotConfig = field(default_factory=RobotConfig)

    def __post_init__(self):
        positive, count, nonneg = gt(0), ge(1), ge(0)
        check(self, control_period=positive, v_max=positive, w_max=positive, substeps=count, max_steps=count, reach_distance=positive,
              crash_range=positive, min_target_distance=nonneg, target_margin=nonneg, lidar_beams=count,
              lidar_fov=positive, lidar_min_range=nonneg, lidar_max_range=positive, lidar_noise=nonneg,
              lidar_dropout=between(0, 1, hi_open=True), dense_beams=count, dense_fov=positive,
              dense_max_range=positive, odom_noise=each(ge(0)),
              pose_source=one_of("true", "odom"))

    def replace(self, **overrides) -> "NavConfig":
        return replace(self, **overrides)

    def lidar(self) -> "LidarConfig":
        from slamnav.sim.lidar import LidarConfig          # numba: the lidar itself is heavy
        return LidarConfig(self.lidar_beams, math.radians(self.lidar_fov), self.lidar_min_range,
                           self.lidar_max_range, self.lidar_noise, self.lidar_dropout)

    def dense_lidar(self) -> "LidarConfig":
        from slamnav.sim.lidar import LidarConfig
        return LidarConfig(self.dense_beams, math.radians(self.dense_fov), self.lidar_min_range,
                           self.dense_max_range, self.lidar_noise, self.lidar_dropout)
