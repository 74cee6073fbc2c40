"""Demonstrations that join the packages: a scripted SLAM lap through a simulated layout
(:mod:`slamnav.demos.slam_lap`: :func:`run_slam`, :func:`record_drive`, the route planner and
the pure-pursuit follower). They sit here, above :mod:`slamnav.sim` and :mod:`slamnav.slam`,
so that neither of those imports the other."""

from slamnav.demos.slam_lap import (PathFollower, SlamRun, default_waypoints, plan_route, record_drive,
                                    run_slam)

__all__ = ["run_slam", "record_drive", "SlamRun", "plan_route", "default_waypoints", "PathFollower"]
