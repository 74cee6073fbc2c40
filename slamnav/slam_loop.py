"""SLAM in the loop: the RBPF runs inside the navigation environment (thesis §5.2.2, §6.1).

:class:`SlamInTheLoop` hooks an :class:`~slamnav.slam.RBPF` into a :class:`~slamnav.sim.NavEnv`:

* after every physics step (before the observation and the reward are formed) the filter
  receives the odometry pose and the dense scan, so the target's polar coordinates in the
  observation can come from the SLAM estimate (``pose_source="slam"``, as in the thesis) and
  the map term reads this step's map;
* at every reset the robot is teleported to a known start pose: the filter is *relocalised*
  there and keeps its maps, so the map grows across episodes while the robot trains;
* the :class:`~slamnav.rewards.RewardMap` the reward reads is rebuilt only when the map has
  changed enough — when at least ``refresh_min_cells`` cells moved their probability by more
  than ``refresh_threshold`` (thesis §6.1: 0.25) since the last rebuild (a training config
  sets the count from an area, :data:`slamnav.config.REFRESH_MIN_AREA`) — or every
  ``refresh_every`` steps when that is set. Rebuilding costs a pass over the map; checking is
  done only after the filter integrated a scan (the map cannot change otherwise).
"""

from __future__ import annotations

import numpy as np

from slamnav.rewards import RewardMap
from slamnav.slam.grid import units_summary


class SlamInTheLoop:
    """Attach ``slam`` to ``env`` (a NavEnv or a wrapper of one). ``pose_source`` is
    ``"slam"``, ``"odom"`` or ``"true"``; ``reward_map`` (optional) is refreshed from the
    filter's map."""

    def __init__(self, env, slam, pose_source: str = "slam", reward_map: RewardMap | None = None,
                 refresh_threshold: float = 0.25, refresh_min_cells: int = 10, refresh_every: int = 0):
        self.env, self.slam, self.reward_map = env.unwrapped, slam, reward_map
        self.refresh_threshold, self.refresh_min_cells = float(refresh_threshold), int(refresh_min_cells)
        self.refresh_every = int(refresh_every)
        self._ref = None                   # the probabilities the reward map was built from
        self._since_refresh = 0
        self.integrations = 0
        u = self.env
        u.reset_hooks.append(self._on_reset)
        u.step_hooks.append(self._on_step)
        u.set_pose_source((lambda e: self.slam.pose) if pose_source == "slam" else pose_source)

    def _on_reset(self, env) -> None:
        # a known teleport; the maps stay. The odometry pose read at the same moment anchors
        # the filter at once, so no motion before the next update is lost.
        self.slam.relocalize(env.world.pose, odom_pose=env.odometry.pose)
        self._feed(env)

    def _on_step(self, env) -> None:
        self._since_refresh += 1
        self._feed(env)
        if self.reward_map is not None and self.refresh_every and self._since_refresh >= self.refresh_every:
            self.refresh()

    def _feed(self, env) -> None:
        # the dense scan is cast only when the filter processes it; otherwise only its noise
        # is drawn, so the run is the one that casting every scan gives
        if self.slam.update_lazy(env.odometry.pose, env.dense_scan):
            self.integrations += 1
            if self.reward_map is not None and not self.refresh_every:
                self.maybe_refresh()
        else:
            env.skip_dense_scan()

    def changed_cells(self) -> int:
        """Cells of the filter's map that moved by more than ``refresh_threshold`` since the
        reward map was last rebuilt (all of them before the first rebuild)."""
        if self._ref is None:
            return self.slam.geometry.nx * self.slam.geometry.ny
        return self.slam.changed_cells(self._ref, self.refresh_threshold)

    def maybe_refresh(self) -> bool:
        if self.changed_cells() >= self.refresh_min_cells:
            self.refresh()
            return True
        return False

    def refresh(self, p: np.ndarray | None = None) -> None:
        """Rebuild the reward map from the filter's map (or from the probabilities ``p``).
        On the fast engine the map is read in one compiled pass and kept, for the next
        :meth:`changed_cells`, as int16 units (:meth:`slamnav.slam.RBPF.map_summary`)."""
        summary = self.slam.map_summary(self.reward_map.occupied) if p is None else None
        if summary is None:
            p = self.slam.probabilities() if p is None else p
            self.reward_map.refresh(p)
            self._ref = np.array(p, copy=True)
        else:
            self.reward_map.set_summary(*summary)
            self._ref = self.slam.map_snapshot()
        self._since_refresh = 0

    # -- checkpoints ------------------------------------------------------------------------
    def state_dict(self) -> dict:
        return {"ref": None if self._ref is None else self._ref.copy(),
                "since_refresh": self._since_refresh, "integrations": self.integrations}

    def load_state_dict(self, state: dict) -> None:
        self._ref = None if state["ref"] is None else np.asarray(state["ref"])
        self._since_refresh = int(state["since_refresh"])
        self.integrations = int(state["integrations"])
        if self.reward_map is not None and self._ref is not None:
            if self._ref.dtype == np.int16:          # a fast engine's snapshot
                self.reward_map.set_summary(*units_summary(self._ref, self.reward_map.occupied))
            else:
                self.reward_map.refresh(self._ref)
