"""The scripted SLAM lap: run the RBPF along a trajectory driven in a layout, and score it.

This lives outside :mod:`slamnav.slam` because it drives the simulator (the filter itself
never imports :mod:`slamnav.sim`). :func:`run_slam` is the one function the notebooks, the
tests and the benchmark call: it
drives the simulated robot (``NavEnv``) with a scripted controller, feeds the filter the
noisy odometry pose and the dense scan after every control step, and returns the true,
odometry and estimated trajectories, the final map and the errors
(:mod:`slamnav.slam.metrics`).

The scripted drive: :func:`plan_route` joins waypoints by shortest 8-connected paths through
the layout's free-space raster (cells whose centre is farther than ``clearance`` from every
obstacle — breadth-first search, so any layout works), and :class:`PathFollower` tracks the
route with pure pursuit on the *true* pose (the point is to test the filter, not the
controller): steer towards the route point ``lookahead`` metres ahead, ω = k·(bearing
error), clipped to ±1 rad/s, and v = v_max·cos²(error), turning on the spot when the error
exceeds 0.8 rad.
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from slamnav.sim.env import NavEnv
from slamnav.slam.metrics import MapQuality, map_quality, pose_errors
from slamnav.slam.motion import wrap
from slamnav.slam.rbpf import RBPF


def _nearest_free(free: np.ndarray, i: int, j: int) -> tuple[int, int]:
    if free[i, j]:
        return i, j
    ii, jj = np.nonzero(free)
    if ii.size == 0:
        raise ValueError("the layout has no free cell for the robot at this clearance")
    k = int(np.argmin((ii - i) ** 2 + (jj - j) ** 2))
    return int(ii[k]), int(jj[k])


def _bfs(free: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> list[tuple[int, int]]:
    ny, nx = free.shape
    prev = -np.ones(free.size, dtype=np.int64)
    s, g = start[0] * nx + start[1], goal[0] * nx + goal[1]
    prev[s] = s
    queue = deque([s])
    steps = [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (-1, 1), (1, -1), (1, 1)]
    while queue:
        c = queue.popleft()
        if c == g:
            break
        ci, cj = divmod(c, nx)
        for di, dj in steps:
            ni, nj = ci + di, cj + dj
            if 0 <= ni < ny and 0 <= nj < nx and free[ni, nj]:
                # a diagonal step must not cut the corner of an obstacle
                if di and dj and not (free[ci + di, cj] and free[ci, cj + dj]):
                    continue
                k = ni * nx + nj
                if prev[k] < 0:
                    prev[k] = c
                    queue.append(k)
    if prev[g] < 0:
        raise ValueError(f"no collision-free route from cell {start} to cell {goal}")
    path = [g]
    while path[-1] != s:
        path.append(int(prev[path[-1]]))
    return [divmod(c, nx) for c in reversed(path)]


def plan_route(layout, waypoints, start=None, clearance: float = 0.25, resolution: float = 0.05) -> np.ndarray:
    """A collision-free polyline (M, 2) from ``start`` (default: the first waypoint) through
    every waypoint in turn, on the layout's free-space raster (module docstring). A waypoint
    inside the clearance margin is moved to the nearest free cell."""
    free = layout.clearance_raster(resolution) > clearance
    xs, ys = layout.cell_centers(resolution)
    xmin, ymin = layout.bounds[:2]
    pts = [tuple(start[:2])] if start is not None else []
    pts += [tuple(w[:2]) for w in waypoints]
    if len(pts) < 2:
        raise ValueError("plan_route needs a start and at least one waypoint")
    cells = []
    for x, y in pts:
        i = int(np.clip((y - ymin) // resolution, 0, free.shape[0] - 1))
        j = int(np.clip((x - xmin) // resolution, 0, free.shape[1] - 1))
        cells.append(_nearest_free(free, i, j))
    route = [cells[0]]
    for a, b in zip(cells[:-1], cells[1:]):
        route += _bfs(free, a, b)[1:]
    route = np.array(route)
    return np.stack([xs[route[:, 1]], ys[route[:, 0]]], axis=1)


def default_waypoints(layout, inset: float = 0.6) -> list[tuple[float, float]]:
    """The layout's own waypoint tour if it has one; otherwise a lap of the arena: its four
    corners ``inset`` metres in, counter-clockwise from the one nearest the start, and back."""
    if layout.waypoints:
        return [tuple(w) for w in layout.waypoints]
    xmin, ymin, xmax, ymax = layout.bounds
    corners = [(xmin + inset, ymin + inset), (xmax - inset, ymin + inset),
               (xmax - inset, ymax - inset), (xmin + inset, ymax - inset)]
    sx, sy = layout.start_poses[0][:2]
    k = int(np.argmin([math.hypot(cx - sx, cy - sy) for cx, cy in corners]))
    lap = corners[k:] + corners[:k]
    return lap + [lap[0], (sx, sy)]


class PathFollower:
    """Pure pursuit along a polyline (module docstring). Call with the pose, get (v, ω)."""

    def __init__(self, path: np.ndarray, lookahead: float = 0.3, speed: float = 0.2,
                 gain: float = 2.0, max_omega: float = 1.0, goal_tolerance: float = 0.1):
        self.path = np.asarray(path, dtype=np.float64)
        self.lookahead, self.speed, self.gain = lookahead, speed, gain
        self.max_omega, self.goal_tolerance = max_omega, goal_tolerance
        self.index = 0
        self.done = False

    def __call__(self, pose) -> np.ndarray:
        x, y, th = pose
        p = self.path
        # advance along the path while the next point is within the look-ahead distance
        while self.index < len(p) - 1 and math.hypot(p[self.index, 0] - x, p[self.index, 1] - y) < self.lookahead:
            self.index += 1
        gx, gy = p[self.index]
        if self.index == len(p) - 1 and math.hypot(gx - x, gy - y) < self.goal_tolerance:
            self.done = True
            return np.zeros(2)
        err = float(wrap(math.atan2(gy - y, gx - x) - th))
        w = float(np.clip(self.gain * err, -self.max_omega, self.max_omega))
        v = 0.0 if abs(err) > 0.8 else self.speed * math.cos(err) ** 2
        return np.array([v, w])


@dataclass
class SlamRun:
    """What :func:`run_slam` returns. Trajectories are (T + 1, 3): the start, then one row
    per control step."""

    true: np.ndarray
    odom: np.ndarray
    estimate: np.ndarray
    processed: np.ndarray            # (T + 1,) bool: scan integrated at this step
    slam: RBPF
    layout: object
    collisions: int = 0
    map_quality: MapQuality | None = None
    seconds_in_slam: float = 0.0
    extra: dict = field(default_factory=dict)

    @property
    def slam_errors(self):
        """(position error m, heading error rad) of the estimate at every step."""
        return pose_errors(self.estimate, self.true)

    @property
    def odom_errors(self):
        """(position error m, heading error rad) of the raw odometry at every step."""
        return pose_errors(self.odom, self.true)

    def summary(self) -> dict:
        se, sh = self.slam_errors
        oe, oh = self.odom_errors
        out = {"steps": len(self.true) - 1, "scans": int(self.processed.sum()),
               "slam_final_m": float(se[-1]), "slam_mean_m": float(se.mean()), "slam_max_m": float(se.max()),
               "slam_final_rad": float(sh[-1]), "slam_mean_rad": float(sh.mean()),
               "odom_final_m": float(oe[-1]), "odom_mean_m": float(oe.mean()), "odom_max_m": float(oe.max()),
               "odom_final_rad": float(oh[-1]), "odom_mean_rad": float(oh.mean()),
               "collisions": self.collisions, "resamples": self.slam.n_resamples,
               "ms_per_step": 1e3 * self.seconds_in_slam / max(1, len(self.true) - 1)}
        if self.map_quality is not None:
            out.update({f"map_{k}": v for k, v in self.map_quality.as_dict().items()})
        return out


def run_slam(layout="env2", *, waypoints=None, n_particles: int = 30, resolution: float = 0.05,
             seed: int = 0, odom_noise=None, max_steps: int = 2000, slam: RBPF | None = None,
             slam_options: dict | None = None, env_options: dict | None = None,
             clearance: float = 0.25, speed: float = 0.2, tolerance: int = 1) -> SlamRun:
    """Drive ``layout`` along ``waypoints`` (default :func:`default_waypoints`) for at most
    ``max_steps`` control steps, running the RBPF on the noisy odometry and the dense scan.

    ``odom_noise`` (α1…α4) sets the simulator's odometry noise and, unless
    ``slam_options`` says otherwise, the filter's motion model. ``slam`` may be a ready
    filter (else one is built: ``RBPF(layout.bounds, resolution, n_particles, seed)``).
    The final map is scored against ``layout.occupancy_raster`` with a matching tolerance of
    ``tolerance`` cells."""
    env_options = dict(env_options or {})
    if odom_noise is not None:
        env_options["odom_noise"] = tuple(odom_noise)
    env_options.setdefault("max_steps", max_steps + 1)
    env = NavEnv(layout=layout, **env_options)
    lay = env.layout
    _, info = env.reset(seed=seed)
    if slam is None:
        opts = dict(slam_options or {})
        opts.setdefault("alphas", env.config.odom_noise)
        opts.setdefault("max_range", env.config.dense_max_range)
        slam = RBPF(bounds=lay.bounds, resolution=resolution, n_particles=n_particles, seed=seed, **opts)
    route = plan_route(lay, waypoints if waypoints is not None else default_waypoints(lay),
                       start=info["pose"], clearance=clearance)
    follow = PathFollower(route, speed=speed)

    true, odom, est, proc = [], [], [], []
    collisions = 0
    t_slam = 0.0
    ranges, angles = env.dense_scan()
    t0 = time.perf_counter()
    proc.append(slam.update(info["odom_pose"], ranges, angles))
    t_slam += time.perf_counter() - t0
    true.append(info["pose"]); odom.append(info["odom_pose"]); est.append(slam.pose)
    for _ in range(max_steps):
        if follow.done:
            break
        _, _, _, _, info = env.step(follow(info["pose"]))
        collisions += bool(info["collision"])
        ranges, angles = env.dense_scan()
        t0 = time.perf_counter()
        proc.append(slam.update(info["odom_pose"], ranges, angles))
        t_slam += time.perf_counter() - t0
        true.append(info["pose"]); odom.append(info["odom_pose"]); est.append(slam.pose)
    quality = map_quality(slam.probabilities(), lay.occupancy_raster(slam.geometry.resolution),
                          slam.options.occupied_threshold, slam.options.free_threshold, tolerance)
    return SlamRun(np.array(true), np.array(odom), np.array(est), np.array(proc), slam, lay,
                   collisions, quality, t_slam, {"route": route, "finished": follow.done})


def record_drive(layout="env2", steps: int = 240, seed: int = 0, **env_options):
    """Drive ``layout``'s default lap (:func:`default_waypoints`, :class:`PathFollower`) for at
    most ``steps`` control steps and record what a filter would be fed, to replay it to
    several filters. Returns (env, frames, angles): frames are (odometry pose, true pose,
    dense ranges) per step, the start first; ``angles`` the dense scan's beam angles."""
    env_options.setdefault("max_steps", steps + 1)
    env = NavEnv(layout=layout, **env_options)
    _, info = env.reset(seed=seed)
    follow = PathFollower(plan_route(env.layout, default_waypoints(env.layout), start=info["pose"]))
    r, angles = env.dense_scan()
    frames = [(np.array(info["odom_pose"]), np.array(info["pose"]), r.copy())]
    for _ in range(steps):
        if follow.done:
            break
        _, _, _, _, info = env.step(follow(info["pose"]))
        r, angles = env.dense_scan()
        frames.append((np.array(info["odom_pose"]), np.array(info["pose"]), r.copy()))
    return env, frames, angles
