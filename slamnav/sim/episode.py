"""Record one episode of :class:`slamnav.sim.env.NavEnv`, and a scripted policy that reads only
the 14-D observation (book chapter 1: what the learner sees, and an episode to replay).

:func:`seek_target` is a hand-written reactive rule, *not* a learned policy: turn towards the
target bearing (observation entry 11), and away from the side whose beams are shorter when
something is close ahead; slow down as the nearest frontal beam shortens. It shows what the
ten beams and the polar target carry, and it fails where a reactive rule must (dead ends,
targets behind an obstacle's far face) — the gap reinforcement learning is meant to close.

:func:`record_episode` runs any ``policy(obs) -> (v, ω)`` and keeps, per step, the true pose,
the odometry pose, the policy's ten ranges and (optionally) the dense scan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Episode", "record_episode", "seek_target"]


def seek_target(obs, n_beams: int = 10, max_range: float = 2.0, v_max: float = 0.25,
                caution: float = 0.6, gain: float = 1.5) -> tuple[float, float]:
    """A reactive (v, ω) from the observation of eq. 5.1: ``obs[:n]`` ranges right to left over
    180°, ``obs[n]`` the target distance, ``obs[n+1]`` its bearing (radians, left positive)."""
    obs = np.asarray(obs, dtype=np.float64)
    ranges, bearing = np.minimum(obs[:n_beams], max_range), float(obs[n_beams + 1])
    mid = n_beams // 2
    front = float(ranges[mid - 2: mid + 2].min())             # the four beams nearest straight ahead
    w = gain * bearing
    if front < caution:                                       # obstacle ahead: turn to the freer side
        left, right = float(ranges[mid:].mean()), float(ranges[:mid].mean())
        w = 1.0 if left >= right else -1.0
    v = v_max * max(0.0, min(1.0, (front - 0.25) / caution)) * max(0.0, math.cos(bearing)) ** 2
    return v, float(np.clip(w, -1.0, 1.0))


@dataclass
class Episode:
    """One recorded episode (T+1 poses for T steps; ``ranges[k]`` is the scan seen at pose k)."""

    poses: np.ndarray          # (T+1, 3) true (x, y, θ)
    odom: np.ndarray           # (T+1, 3) odometry estimate
    ranges: np.ndarray         # (T+1, n) the policy's lidar (no return reads max range)
    angles: np.ndarray         # (n,) beam angles, robot frame
    actions: np.ndarray        # (T, 2) (v, ω) as executed
    rewards: np.ndarray        # (T,)
    target: tuple[float, float]
    outcome: str               # "reached", "crashed" or "truncated"
    dense: list | None = None  # per pose (ranges, angles) of the dense scan, when asked for

    @property
    def steps(self) -> int:
        return len(self.actions)

    def odometry_error(self) -> np.ndarray:
        """Position error ‖odom − true‖ per pose, metres."""
        return np.hypot(*(self.odom[:, :2] - self.poses[:, :2]).T)


def record_episode(env, policy=seek_target, seed: int = 0, options: dict | None = None,
                   max_steps: int | None = None, dense: bool = False) -> Episode:
    """Run ``policy`` in ``env`` (a NavEnv or a gymnasium wrapper of one) from ``reset(seed)``."""
    u = getattr(env, "unwrapped", env)
    obs, info = env.reset(seed=seed, options=options)
    n = u.config.lidar_beams
    limit = u.config.max_steps if max_steps is None else int(max_steps)
    if limit < 1:
        raise ValueError(f"max_steps must be >= 1, got {max_steps!r}")
    poses, odom, ranges = [info["pose"].copy()], [info["odom_pose"].copy()], [obs[:n].copy()]
    scans = [u.dense_scan()] if dense else None
    actions, rewards, outcome = [], [], "truncated"
    for _ in range(limit):
        a = policy(obs)
        obs, r, term, trunc, info = env.step(a)
        actions.append(obs[n + 2: n + 4].astype(np.float64))   # (v, ω) as executed, after clipping
        rewards.append(r)
        poses.append(info["pose"].copy())
        odom.append(info["odom_pose"].copy())
        ranges.append(obs[:n].copy())
        if dense:
            scans.append(u.dense_scan())
        if term or trunc:
            outcome = "reached" if info["reached"] else "crashed" if info["crashed"] else "truncated"
            break
    return Episode(np.array(poses), np.array(odom), np.array(ranges), u.lidar.angles.copy(),
                   np.array(actions, dtype=np.float64).reshape(-1, 2), np.array(rewards), tuple(u.target),
                   outcome, scans)
