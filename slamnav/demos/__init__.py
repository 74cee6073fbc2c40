"""Demonstrations that join the packages: a scripted SLAM lap through a simulated layout
(:mod:`slamnav.demos.slam_lap`: :func:`run_slam`, :func:`record_drive`, the route planner and
the pure-pursuit follower), and :mod:`slamnav.demos.source`, the short source excerpts the
book shows under its algorithm boxes. They sit here, above :mod:`slamnav.sim` and
:mod:`slamnav.slam`, so that neither of those imports the other. The lap's names load on
first use, so ``slamnav.demos.source`` does not pull in the simulator and the filters."""

from importlib import import_module

__all__ = ["run_slam", "record_drive", "SlamRun", "plan_route", "default_waypoints", "PathFollower"]


def __getattr__(name: str):
    if name in __all__:
        return getattr(import_module("slamnav.demos.slam_lap"), name)
    raise AttributeError(f"module 'slamnav.demos' has no attribute {name!r}")
