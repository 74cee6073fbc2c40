"""The "real" robot: a reality-gap simulator standing in for the thesis's Jackal (§6.3, §7.5).

This is **not hardware**. :class:`RealNavEnv` is :class:`~slamnav.sim.NavEnv` with three parts
swapped for ones that differ from the training simulator the way a real robot does, each
difference a field of :class:`~slamnav.sim2real.gap.RealityGap`:

* :class:`RealWorld` — the same pymunk arena, a Jackal-like body, and a drive that tracks its
  commands with a lag, bounded accelerations, wheel slip and a steering bias;
* :class:`X4Scanner` — a YDLIDAR-X4-like 360° scan, cropped to the policy's 180° and 2 m and
  reduced to its 10 directions, with its own noise and dropout;
* :class:`BiasedOdometry` — wheel odometry with scale errors on distance and rotation.

With :meth:`RealityGap.zero` every part is the training one, so the environment is the
training environment step for step (same observations, poses, rewards for the same seed and
actions). The observation, action, reward and termination are NavEnv's (thesis eq. 5.1).

Registered as ``slamnav/Nav-Env1-Real-v0``, ``slamnav/Nav-Env2-Real-v0`` and
``slamnav/Nav-Tour-Real-v0``; ``gym.make(id, gap=RealityGap(...), **navconfig_fields)``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from slamnav.sim.env import NavConfig, NavEnv
from slamnav.sim.lidar import LidarConfig, RayCaster, sensor_model
from slamnav.sim.registration import REAL_ENV_IDS, register_envs
from slamnav.sim.odometry import Odometry, decompose, wrap
from slamnav.sim.world import RobotConfig, World
from slamnav.sim2real.gap import RealityGap



def real_robot(robot: RobotConfig, gap: RealityGap) -> RobotConfig:
    """The training robot with the gap's body fields (those that are not ``None``) put in."""
    body = {k: getattr(gap, k) for k in ("length", "width", "mass", "max_force", "max_torque")
            if getattr(gap, k) is not None}
    return dataclasses.replace(robot, **body) if body else robot


class RealWorld(World):
    """:class:`~slamnav.sim.world.World` whose drive differs from the ideal one.

    The training world gives the control body the commanded (u_v, u_ω) in every substep. Here
    the base *tracks* a velocity (v, ω) that follows the command, substep by substep (Δt):

        first-order lag      v* = v + (1 − e^{−Δt/τ}) (u_v − v)            (τ = velocity_lag)
        acceleration bound   v ← v + clip(v* − v, −a_max Δt, a_max Δt)
        (the same for ω with max_angular_accel), then the body is driven at

        v_body = (1 − s_v) v,     ω_body = (1 − s_ω) ω + b · v_body

    (s = wheel slip, b = steering bias in rad per metre driven). The tracked (v, ω) is the
    drive's internal state: it starts at rest at every reset and carries over between control
    periods. When the gap has no actuation difference, :meth:`step` is the training world's.
    """

    def __init__(self, layout, robot: RobotConfig, control_period: float, substeps: int, gap: RealityGap):
        self.gap = gap
        self.tracked = (0.0, 0.0)
        super().__init__(layout, robot, control_period, substeps)

    def reset(self, pose) -> None:
        super().reset(pose)
        self.tracked = (0.0, 0.0)

    def step(self, v: float, omega: float) -> bool:
        gap = self.gap
        if gap.actuation_is_ideal:
            return super().step(v, omega)
        self._touched = self._touching > 0
        body, control, space, dt = self.body, self.control, self.space, self.dt
        gain = 1.0 - math.exp(-dt / gap.velocity_lag) if gap.velocity_lag > 0 else 1.0
        dv_max, dw_max = gap.max_linear_accel * dt, gap.max_angular_accel * dt
        keep_v, keep_w = 1.0 - gap.linear_slip, 1.0 - gap.angular_slip
        tv, tw = self.tracked
        for _ in range(self.substeps):
            tv += min(max(gain * (v - tv), -dv_max), dv_max)
            tw += min(max(gain * (omega - tw), -dw_max), dw_max)
            vb = keep_v * tv
            wb = keep_w * tw + gap.steering_bias * vb
            control.angular_velocity = wb
            a = body.angle + 0.5 * wb * dt          # heading at mid-substep, as in World.step
            control.velocity = (vb * math.cos(a), vb * math.sin(a))
            space.step(dt)
        self.tracked = (tv, tw)
        return self._touched


class X4Scanner:
    """A YDLIDAR-X4-like lidar seen through the policy's 10-beam interface (thesis §6.3).

    Raw scan: ``n = round(360° / lidar_resolution)`` beams at robot-frame angles
    ``−π + k·2π/n`` (1091 at 0.33°), each the distance to the first hit up to
    ``lidar_max_range`` plus N(0, lidar_noise²), lost with probability ``lidar_dropout``
    (``inf`` = no return), closer returns than ``lidar_min_range`` reported as that range
    (the convention of :mod:`slamnav.sim.lidar`).

    Policy view: the beams within the policy's field of view ``policy.fov`` (180°) are kept,
    returns beyond ``policy.max_range`` (2 m) become "no return", and each policy direction
    θ_k (``policy.angles``: −90°, −70°, …, 90°) reads

        sector_min:  r_k = min { r_j : |φ_j − θ_k| ≤ sector_width / 2 }   (inf if none returns)
        nearest:     r_k = r_j  with  j = argmin_j |φ_j − θ_k|

    Only the kept beams are cast (the rear half of the scan never reaches the policy);
    :meth:`raw_scan` casts the whole circle.
    """

    def __init__(self, gap: RealityGap, policy: LidarConfig, segments: np.ndarray, circles: np.ndarray):
        self.gap, self.policy = gap, policy
        n = int(round(360.0 / gap.lidar_resolution))
        self.raw_angles = -math.pi + np.arange(n) * (2 * math.pi / n)
        keep = np.abs(self.raw_angles) <= policy.fov / 2 + 1e-12
        self.crop_angles = self.raw_angles[keep]
        self.angles = policy.angles
        diff = np.abs(wrap(self.crop_angles[None, :] - self.angles[:, None]))
        nearest = np.argmin(diff, axis=1)
        if gap.beam_reduction == "sector_min":
            mask = diff <= math.radians(gap.sector_width) / 2 + 1e-12
            mask[np.arange(len(self.angles)), nearest] = True   # a sector never holds no beam
        else:
            mask = np.zeros_like(diff, dtype=bool)
            mask[np.arange(len(self.angles)), nearest] = True
        self.sectors = mask                                       # (policy beams, kept raw beams)
        self.caster = RayCaster(segments, circles)

    def _measure(self, x, y, theta, angles, rng) -> np.ndarray:
        g = self.gap
        r = self.caster.cast(x, y, theta + angles, g.lidar_max_range)
        return sensor_model(r, rng, g.lidar_noise, g.lidar_dropout, g.lidar_min_range, g.lidar_max_range)

    def raw_scan(self, x: float, y: float, theta: float, rng: np.random.Generator | None = None) -> np.ndarray:
        """The full 360° scan at :attr:`raw_angles` (``inf`` = no return)."""
        return self._measure(x, y, theta, self.raw_angles, rng)

    def reduce(self, cropped: np.ndarray) -> np.ndarray:
        """The policy's ranges from a scan at :attr:`crop_angles` (range crop, then sectors)."""
        r = np.where(cropped > self.policy.max_range, np.inf, cropped)
        return np.where(self.sectors, r[None, :], np.inf).min(axis=1)

    def scan(self, x: float, y: float, theta: float, rng: np.random.Generator | None = None) -> np.ndarray:
        """The policy's ranges (one per :attr:`angles`; ``inf`` = no return within 2 m)."""
        return self.reduce(self._measure(x, y, theta, self.crop_angles, rng))


class BiasedOdometry(Odometry):
    """Odometry that mis-measures the motion before adding the random α-noise.

    The true increment (δrot1, δtrans, δrot2) (see :mod:`slamnav.sim.odometry`) is read as
    (k_θ δrot1, k_s δtrans, k_θ δrot2) with k_s = ``odom_scale``, k_θ = ``odom_turn_scale``;
    then the usual noisy update runs on that biased increment.
    """

    def __init__(self, alphas, rng: np.random.Generator | None, scale: float, turn_scale: float):
        super().__init__(alphas, rng)
        self.scale, self.turn_scale = float(scale), float(turn_scale)

    def update(self, prev_true: np.ndarray, cur_true: np.ndarray) -> np.ndarray:
        rot1, trans, rot2 = decompose(prev_true, cur_true)
        rot1, trans, rot2 = self.turn_scale * rot1, self.scale * trans, self.turn_scale * rot2
        x, y, th = (float(v) for v in prev_true)
        biased = np.array([x + trans * math.cos(th + rot1), y + trans * math.sin(th + rot1), th + rot1 + rot2])
        return super().update(prev_true, biased)


class RealNavEnv(NavEnv):
    """NavEnv on the "real" robot of ``gap`` (default :class:`RealityGap`); see the module
    docstring. ``config``/``overrides`` are the *training* NavConfig: the gap replaces the
    robot's body (and, if set, the odometry noise); ``self.training_config`` keeps the original.

    The dense scan (:meth:`dense_scan`, used by SLAM and by ``crash_range``) stays the training
    model's ray cast at the true pose.
    """

    def __init__(self, config: NavConfig | None = None, gap: RealityGap | None = None,
                 render_mode: str | None = None, reward_fn=None, renderer=None, **overrides):
        gap = RealityGap() if gap is None else gap
        if not isinstance(gap, RealityGap):
            raise ValueError(f"RealNavEnv field 'gap' must be a slamnav.sim2real.RealityGap, got {gap!r}")
        training = (config or NavConfig()).replace(**overrides)
        real = training.replace(robot=real_robot(training.robot, gap),
                                odom_noise=gap.odom_noise if gap.odom_noise is not None else training.odom_noise)
        super().__init__(real, render_mode=render_mode, reward_fn=reward_fn, renderer=renderer)
        self.gap, self.training_config = gap, training
        self.world = RealWorld(self.layout, real.robot, real.control_period, real.substeps, gap)
        if gap.lidar_model == "x4":
            self.lidar = X4Scanner(gap, real.lidar(), self.layout.segments, self.layout.circles)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = super().reset(seed=seed, options=options)
        if not self.gap.odometry_is_ideal:
            plain = self.odometry                   # fresh at the start pose, with its seeded RNG
            self.odometry = BiasedOdometry(plain.alphas, plain.rng, self.gap.odom_scale, self.gap.odom_turn_scale)
            self.odometry.reset(plain.pose)
        return obs, info


def register_real_envs() -> None:
    """Register ``slamnav/Nav-*-Real-v0`` (idempotent; ``import slamnav`` has done it)."""
    register_envs()
