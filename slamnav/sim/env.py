"""``NavEnv``: the thesis's navigation task as a gymnasium environment (thesis §5.1, §5.2.1).

Observation (``Box(14,)``, float32), eq. 5.1::

    [r_0 … r_9,  d,  φ,  v_{t−1},  ω_{t−1}]

ten lidar ranges over a 180° field of view (0.2–2 m; "no return" reads as the maximum range),
the target's distance d and bearing φ in the robot frame, and the last executed action.
Action (``Box([0, −1], [0.25, 1])``): linear velocity v in m/s (no reverse) and angular
velocity ω in rad/s; out-of-range actions are clipped. One step is one control period.

An episode ends when the robot reaches the target (d < 0.2 m), crashes (contact with an
obstacle or wall, or — if ``crash_range`` is set — a dense-scan range below it), or, truncated,
at the step limit (1000 in training, 400 for evaluation).

Two things are pluggable, for the SLAM and training code built on top:

* **pose source** — which pose the target's polar coordinates in the observation come from:
  ``"true"`` (the simulator's), ``"odom"`` (drifting wheel odometry) or any callable
  ``f(env) -> (x, y, θ)`` set with :meth:`NavEnv.set_pose_source` (the SLAM estimate);
* **reward** — any callable of a :class:`~slamnav.sim.reward_input.RewardInput` (``reward_fn``);
  the environments made by ``gym.make("slamnav/Nav-…")`` (:mod:`slamnav.envs`) come with r_exp of
  eq. 5.6/5.7, and :func:`slamnav.build.build` attaches the config's reward. A bare
  ``NavEnv(...)`` is the simulator alone: without a ``reward_fn`` every reward is 0.0;
* **renderer** — ``f(env) -> RGB image`` for ``render_mode="rgb_array"`` (the registered
  environments pass :func:`slamnav.envs.draw_env`), so the simulator does not import the figures.

Randomness: ``reset(seed=…)`` seeds gymnasium's ``np_random``; each episode then spawns three
independent generators from it (policy lidar noise, dense lidar noise, odometry noise), so
whether or not a caller asks for the dense scan never changes what the policy sees.
"""

from __future__ import annotations

import dataclasses
import math

import gymnasium as gym
import numpy as np

from slamnav.sim.config import NavConfig, RobotConfig  # noqa: F401  (re-exported)
from slamnav.sim.free_space import FreeSpace
from slamnav.sim.layout import load_layout
from slamnav.sim.lidar import Lidar
from slamnav.sim.odometry import Odometry, wrap
from slamnav.sim.reward_input import RewardInput
from slamnav.sim.world import World

class NavEnv(gym.Env):
    """Differential-drive robot, sparse lidar, a target to reach. See the module docstring."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 5}

    def __init__(self, config: NavConfig | None = None, render_mode: str | None = None,
                 reward_fn=None, renderer=None, **overrides):
        cfg = (config or NavConfig()).replace(**overrides)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if render_mode is not None and renderer is None:
            raise ValueError("render_mode='rgb_array' needs renderer=f(env) -> image (e.g. slamnav.envs.draw_env; "
                             "gym.make('slamnav/Nav-Env1-v0', render_mode='rgb_array') passes it)")
        self.config, self.render_mode, self.renderer = cfg, render_mode, renderer
        self.layout = load_layout(cfg.layout)
        self.reward_fn = reward_fn
        self.metadata = {**self.metadata, "render_fps": 1.0 / cfg.control_period}
        self.world = World(self.layout, cfg.robot, cfg.control_period, cfg.substeps)
        self.lidar = Lidar(cfg.lidar(), self.layout.segments, self.layout.circles)
        self.dense_lidar = Lidar(cfg.dense_lidar(), self.layout.segments, self.layout.circles)
        self.free_space = FreeSpace(self.layout, cfg.robot.radius + cfg.target_margin)
        self._pose_source = cfg.pose_source

        xmin, ymin, xmax, ymax = self.layout.bounds
        diag = math.hypot(xmax - xmin, ymax - ymin)
        n = cfg.lidar_beams
        low = np.concatenate([np.zeros(n), [0.0, -math.pi, 0.0, -cfg.w_max]]).astype(np.float32)
        high = np.concatenate([np.full(n, cfg.lidar_max_range), [diag, math.pi, cfg.v_max, cfg.w_max]]).astype(np.float32)
        self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        self.action_space = gym.spaces.Box(np.array([0.0, -cfg.w_max], np.float32),
                                           np.array([cfg.v_max, cfg.w_max], np.float32), dtype=np.float32)
        self._obs = np.zeros(n + 4, dtype=np.float32)
        self.target = (0.0, 0.0)
        self.odometry = Odometry(cfg.odom_noise)
        self._ranges = np.zeros(n)
        self._dense = self._dense_draws = None
        self.trajectory: list[tuple[float, float]] = []
        self.steps = 0
        #: callables ``f(env)`` run after each reset and each physics step, before the
        #: observation and reward are formed (the SLAM wrapper updates its filter here, so the
        #: pose source and the map term see this step's estimate).
        self.reset_hooks: list = []
        self.step_hooks: list = []

    # -- pose source ------------------------------------------------------------------------
    def set_pose_source(self, source) -> None:
        """``"true"``, ``"odom"``, or a callable ``f(env) -> (x, y, θ)`` (e.g. the SLAM estimate)."""
        if not (callable(source) or source in ("true", "odom")):
            raise ValueError(f"pose source must be 'true', 'odom' or a callable, got {source!r}")
        self._pose_source = source

    def estimated_pose(self, true_pose: np.ndarray | None = None) -> np.ndarray:
        """The pose the agent and the reward are given: per the pose source, the true pose
        (``true_pose`` if passed, saving a copy), the odometry, or the callable's estimate."""
        s = self._pose_source
        if s == "true":
            return self.world.pose if true_pose is None else true_pose
        if s == "odom":
            return self.odometry.pose
        return np.asarray(s(self), dtype=np.float64)

    def target_polar(self, pose) -> tuple[float, float]:
        """Distance and bearing of the target seen from ``pose`` (bearing in [−π, π))."""
        x, y, th = (float(v) for v in pose)
        dx, dy = self.target[0] - x, self.target[1] - y
        return math.hypot(dx, dy), (math.atan2(dy, dx) - th + math.pi) % (2 * math.pi) - math.pi

    def observation(self, pose=None) -> np.ndarray:
        """The 14-D observation, with the target seen from ``pose`` (default: the pose source)."""
        obs = self._obs
        n = self.config.lidar_beams
        np.minimum(self._ranges, self.config.lidar_max_range, out=obs[:n], casting="unsafe")
        d, phi = self.target_polar(self.estimated_pose() if pose is None else pose)
        obs[n], obs[n + 1] = d, phi
        obs[n + 2], obs[n + 3] = self._last_action
        return obs.copy()

    # -- gymnasium API ------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"target", "start_pose"}
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; known: 'target', 'start_pose'")
        rng = self.np_random
        self._rng_lidar, self._rng_dense, rng_odom = (np.random.default_rng(s) for s in rng.integers(0, 2**63, 3))
        cfg = self.config
        if options.get("start_pose") is not None:
            start = np.asarray(options["start_pose"], dtype=np.float64)
            if start.shape != (3,) or not self.layout.is_free(start[0], start[1], cfg.robot.radius):
                raise ValueError(f"options['start_pose'] = {options['start_pose']!r} must be (x, y, θ) "
                                 f"with (x, y) free for the robot in layout {self.layout.name!r}")
        elif cfg.random_start:
            x, y = self.free_space.sample(rng)
            start = np.array([x, y, rng.uniform(-math.pi, math.pi)])
        else:
            start = np.array(self.layout.start_poses[0])
        if options.get("target") is not None:
            t = tuple(float(v) for v in options["target"])
            if len(t) != 2 or not self.layout.is_free(*t):
                raise ValueError(f"options['target'] = {options['target']!r} must be a free (x, y) "
                                 f"inside layout {self.layout.name!r} with bounds {self.layout.bounds}")
            self.target = t
        else:
            comp = self.free_space.component(*start[:2])
            self.target = self.free_space.sample(rng, comp or None, avoid=start, min_distance=cfg.min_target_distance)
        self.world.reset(start)
        self.odometry = Odometry(cfg.odom_noise, rng_odom)
        self.odometry.reset(start)
        self.steps = 0
        self._last_action = (0.0, 0.0)
        self._dense = self._dense_draws = None
        pose = self._pose = self.world.pose
        self._ranges = self.lidar.scan(*pose, self._rng_lidar)
        self.trajectory = [(pose[0], pose[1])]
        self._distance = self.target_polar(pose)[0]
        for hook in self.reset_hooks:
            hook(self)
        return self.observation(), self._info(pose, False, False, False)

    def step(self, action):
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (2,) or not np.all(np.isfinite(a)):
            raise ValueError(f"action must be a finite (v, ω) pair, got {action!r}")
        cfg = self.config
        v = min(max(float(a[0]), 0.0), cfg.v_max)
        w = min(max(float(a[1]), -cfg.w_max), cfg.w_max)
        prev = self._pose
        touched = self.world.step(v, w)
        pose = self._pose = self.world.pose
        self.odometry.update(prev, pose)
        self.steps += 1
        for hook in self.step_hooks:
            hook(self)
        self._last_action = (v, w)
        self._dense = self._dense_draws = None
        x, y, th = pose.tolist()
        self._ranges = self.lidar.scan(x, y, th, self._rng_lidar)
        self.trajectory.append((x, y))

        prev_d = self._distance
        d = self._distance = self.target_polar(pose)[0]
        reached = d < cfg.reach_distance
        crashed = not reached and (touched or (cfg.crash_range is not None
                                               and float(np.min(self.dense_scan()[0])) < cfg.crash_range))
        terminated = reached or crashed
        truncated = not terminated and self.steps >= cfg.max_steps
        est = self.estimated_pose(pose)
        reward = 0.0 if self.reward_fn is None else float(self.reward_fn(
            RewardInput(d, prev_d, pose, self.target, np.array([v, w]), reached, crashed, truncated, est)))
        obs = self.observation(est)
        return obs, reward, terminated, truncated, self._info(pose, touched, reached, crashed)

    def _info(self, pose, collision, reached, crashed) -> dict:
        return {"pose": pose, "odom_pose": self.odometry.pose.copy(), "collision": bool(collision),
                "reached": bool(reached), "crashed": bool(crashed), "distance": self._distance,
                "target": self.target, "steps": self.steps}

    @property
    def ranges(self) -> np.ndarray:
        """The policy lidar's last scan (metres; ``np.inf`` = no return)."""
        return self._ranges

    def dense_scan(self) -> tuple[np.ndarray, np.ndarray]:
        """The dense scan at the current true pose: (ranges, angles), robot frame, angles
        ascending; ``np.inf`` = no return (see :mod:`slamnav.sim.lidar`). Computed once per step."""
        if self._dense is None:
            self._dense = self.dense_lidar.scan(*self._pose, self._rng_dense, self._dense_draws)
        return self._dense, self.dense_lidar.angles

    def skip_dense_scan(self) -> None:
        """Draw this step's dense-scan noise without casting the scan, for a caller that does
        not need it (SLAM moved less than its thresholds): the dense lidar's generator moves on
        as :meth:`dense_scan` would move it, so a run is the same whether or not the scan is
        read, and a :meth:`dense_scan` later in the same step still returns the scan with this
        noise."""
        if self._dense is None and self._dense_draws is None:
            self._dense_draws = self.dense_lidar.noise_draws(self._rng_dense)

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return self.renderer(self)
