"""The reality gap: every way the "real" robot differs from the training simulator (thesis §6.3).

We have no Jackal and no YDLIDAR. The "real" robot of this package is a **second simulator**
(:class:`slamnav.sim2real.real_env.RealNavEnv`) that differs from the training one the way a
real robot differs from its model. :class:`RealityGap` holds each difference as one field;
:meth:`RealityGap.zero` turns every one of them off, and then the "real" environment is the
training environment, step for step (a test checks it bit for bit).

Body (the thesis moves from a Husarion-sized robot to a Clearpath Jackal, §6.3)

* ``length``, ``width`` — footprint in metres. The Jackal is 0.508 m × 0.430 m; that footprint
  splits the free space of ``env2`` in two and cannot pass the 0.6 m doorways of ``tour``, so the
  default is the Jackal's outline scaled by 0.59 to 0.30 m × 0.254 m (1.25 × the training robot),
  the largest Jackal-shaped robot for which all three shipped arenas stay one connected region.
  Set 0.508 × 0.430 for the true size on ``env1`` (it fits there).
* ``mass`` — kg (Jackal: 17 kg; the training robot has 2.8 kg).
* ``max_force``, ``max_torque`` — bounds of the drive joints (N, N·m): traction μ·m·g with μ≈0.6
  for 17 kg, and that force at a quarter of the track width.
  ``None`` in any of these five keeps the training robot's value.

Actuation (applied every physics substep of length Δt, in this order)

* ``velocity_lag`` — τ (s) of a first-order lag between the command u and the velocity the
  base tracks, ``v ← v + (1 − e^{−Δt/τ})(u − v)`` (0: none);
* ``max_linear_accel``, ``max_angular_accel`` — bounds on the change of that velocity,
  ``|Δv| ≤ a_max·Δt`` (m/s², rad/s²; ``inf``: none);
* ``linear_slip``, ``angular_slip`` — the fraction of the tracked velocity lost to wheel slip:
  the body moves at ``(1 − s)·v`` (a skid-steer base under-turns: 15 % by default);
* ``steering_bias`` — a curvature bias in rad per metre driven (unequal wheel radii): the body
  turns by an extra ``steering_bias × (distance driven)`` even when told to go straight.

Lidar (``lidar_model="x4"``: a YDLIDAR-X4-like scanner; ``"sim"``: the training lidar)

* ``lidar_resolution`` (°), ``lidar_min_range``, ``lidar_max_range`` (m): the raw 360° scan
  (X4: 0.33°, 0.12–10 m, so 1091 beams).
* The raw scan is cropped to the policy's field of view and range (``NavConfig.lidar_fov``,
  ``lidar_max_range``: 180°, 2 m, §6.3) and reduced to the policy's 10 directions.
  §6.3 says only that the algorithm uses "distance information from only 10 directions"; it
  does not say how the ~545 remaining beams become 10. ``beam_reduction="sector_min"``
  (default) takes the nearest return within ``sector_width`` degrees centred on each policy
  direction (the conservative reading of a laser filter; a sector with no return reads "no
  return"); ``"nearest"`` takes the raw beam closest to each direction.
* ``lidar_noise`` — Gaussian range noise (m) on every raw return; ``lidar_dropout`` — the
  probability that a raw beam returns nothing.

Odometry

* ``odom_scale`` — wheel odometry reports ``odom_scale ×`` the distance driven (wheel-radius
  calibration error); ``odom_turn_scale`` — and that factor × the angle turned (skid-steer
  odometry over-/under-estimates rotation);
* ``odom_noise`` — α1…α4 of the random odometry error (``None``: the training values).
  The odometry enters the policy's observation when the run's ``pose_source`` is ``"odom"``;
  with ``"true"`` it only shows in ``info["odom_pose"]``.

The defaults are our choice (the thesis gives none of them), sized so that the gap is visible
against the 1 cm noise of the training lidar and the ~5 cm per step of a 0.25 m/s robot.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from slamnav.validation import between, check, each, finite, ge, gt, one_of, replace, require

BEAM_REDUCTIONS = ("sector_min", "nearest")
LIDAR_MODELS = ("x4", "sim")


@dataclass(frozen=True)
class RealityGap:
    """The differences between the "real" robot and the training simulator; see the module
    docstring for the meaning and the default of every field."""

    # body
    length: float | None = 0.30
    width: float | None = 0.254
    mass: float | None = 17.0
    max_force: float | None = 100.0
    max_torque: float | None = 12.0
    # actuation
    velocity_lag: float = 0.15
    max_linear_accel: float = 1.0
    max_angular_accel: float = 4.0
    linear_slip: float = 0.05
    angular_slip: float = 0.15
    steering_bias: float = 0.1
    # lidar
    lidar_model: str = "x4"
    lidar_resolution: float = 0.33
    lidar_min_range: float = 0.12
    lidar_max_range: float = 10.0
    beam_reduction: str = "sector_min"
    sector_width: float = 20.0
    lidar_noise: float = 0.015
    lidar_dropout: float = 0.05
    # odometry
    odom_scale: float = 1.03
    odom_turn_scale: float = 0.95
    odom_noise: tuple[float, float, float, float] | None = None

    def __post_init__(self):
        body, fraction = between(0, math.inf, lo_open=True, hi_open=True), between(0, 1, hi_open=True)
        check(self, length=body, width=body, mass=body, max_force=body, max_torque=body,
              velocity_lag=between(0, math.inf, hi_open=True), max_linear_accel=gt(0), max_angular_accel=gt(0),
              linear_slip=fraction, angular_slip=fraction, steering_bias=finite(),
              lidar_model=one_of(*LIDAR_MODELS), lidar_resolution=between(0, 360, True, True),
              lidar_min_range=ge(0), lidar_max_range=gt(0), beam_reduction=one_of(*BEAM_REDUCTIONS),
              sector_width=between(0, 360, lo_open=True), lidar_noise=ge(0), lidar_dropout=fraction,
              odom_scale=body, odom_turn_scale=body, odom_noise=each(ge(0)))
        require(self, self.lidar_max_range > self.lidar_min_range, "lidar_max_range",
                f"must be > lidar_min_range ({self.lidar_min_range})")

    # -- named settings -------------------------------------------------------------------
    @classmethod
    def zero(cls) -> "RealityGap":
        """No gap at all: the "real" environment is the training environment."""
        return cls(length=None, width=None, mass=None, max_force=None, max_torque=None,
                   velocity_lag=0.0, max_linear_accel=math.inf, max_angular_accel=math.inf,
                   linear_slip=0.0, angular_slip=0.0, steering_bias=0.0, lidar_model="sim",
                   odom_scale=1.0, odom_turn_scale=1.0, odom_noise=None)

    def replace(self, **overrides) -> "RealityGap":
        return replace(self, **overrides)

    def to_dict(self) -> dict:
        """Plain values for JSON (``inf`` as the string "inf", ``None`` kept)."""
        out = {}
        for k, v in dataclasses.asdict(self).items():
            out[k] = "inf" if isinstance(v, float) and math.isinf(v) else (list(v) if isinstance(v, tuple) else v)
        return out

    # -- which parts differ ---------------------------------------------------------------
    @property
    def actuation_is_ideal(self) -> bool:
        return (self.velocity_lag == 0 and math.isinf(self.max_linear_accel)
                and math.isinf(self.max_angular_accel) and self.linear_slip == 0
                and self.angular_slip == 0 and self.steering_bias == 0)

    @property
    def odometry_is_ideal(self) -> bool:
        return self.odom_scale == 1 and self.odom_turn_scale == 1
