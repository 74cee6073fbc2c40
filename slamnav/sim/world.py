"""The pymunk world: static arena, a differential-drive robot, contacts.

The robot is a dynamic box (footprint and mass of a Husarion ROSbot-like platform). It is not
driven by writing its velocity — that overrides the solver and lets a fast body tunnel through
thin walls — but through a kinematic *control body* joined to it by a pivot joint (linear) and a
gear joint (angular), both with bounded force and no positional correction (pymunk's "tank"
pattern). Each physics substep the control body is given the commanded velocity along the
robot's current heading, so the robot follows (v, ω) like a differential-drive base, cannot move
sideways on its own (non-holonomic), and is stopped by the contact solver at walls whatever
the speed, because the joints can never push harder than ``max_force``.

A control period (default 0.2 s, the book's "How slamnav is built") is split into ``substeps``
physics steps; contacts between the robot and anything static are recorded with
``space.on_collision``.
"""

from __future__ import annotations

import math

import numpy as np
import pymunk

from slamnav.sim.config import RobotConfig  # noqa: F401  (re-exported)
from slamnav.sim.layout import Layout

ROBOT_TYPE, STATIC_TYPE = 1, 2


class World:
    """A pymunk space holding one layout and one robot; :meth:`step` advances one control period."""

    def __init__(self, layout: Layout, robot: RobotConfig = RobotConfig(),
                 control_period: float = 0.2, substeps: int = 5):
        if not control_period > 0:
            raise ValueError(f"world field 'control_period' must be positive, got {control_period!r}")
        if not (isinstance(substeps, int) and substeps >= 1):
            raise ValueError(f"world field 'substeps' must be a positive integer, got {substeps!r}")
        self.layout, self.robot_config = layout, robot
        self.control_period, self.substeps = control_period, substeps
        self.dt = control_period / substeps
        self.reset((0.0, 0.0, 0.0))

    def reset(self, pose) -> None:
        """Rebuild the space with the robot at rest at ``pose`` (x, y, θ). Rebuilding (rather
        than teleporting) drops every cached contact, so an episode's physics depends only on
        its own start."""
        space = pymunk.Space()
        space.gravity = (0.0, 0.0)
        space.collision_slop = 0.001          # metres; pymunk's default 0.1 is in pixels
        space.iterations = 10
        static = space.static_body
        xmin, ymin, xmax, ymax = self.layout.bounds
        t = 0.1                                # walls are thick slabs outside the arena
        shapes = [pymunk.Poly(static, [(xmin - t, ymin - t), (xmax + t, ymin - t), (xmax + t, ymin), (xmin - t, ymin)]),
                  pymunk.Poly(static, [(xmin - t, ymax), (xmax + t, ymax), (xmax + t, ymax + t), (xmin - t, ymax + t)]),
                  pymunk.Poly(static, [(xmin - t, ymin), (xmin, ymin), (xmin, ymax), (xmin - t, ymax)]),
                  pymunk.Poly(static, [(xmax, ymin), (xmax + t, ymin), (xmax + t, ymax), (xmax, ymax)])]
        shapes += [pymunk.Poly(static, [tuple(c) for c in b.corners()]) for b in self.layout.boxes]
        shapes += [pymunk.Circle(static, c.radius, c.center) for c in self.layout.cylinders]
        for s in shapes:
            s.collision_type, s.friction, s.elasticity = STATIC_TYPE, 0.6, 0.0
        space.add(*shapes)

        rc = self.robot_config
        body = pymunk.Body(rc.mass, pymunk.moment_for_box(rc.mass, (rc.length, rc.width)))
        body.position, body.angle = (float(pose[0]), float(pose[1])), float(pose[2])
        shape = pymunk.Poly.create_box(body, (rc.length, rc.width))
        shape.collision_type, shape.friction, shape.elasticity = ROBOT_TYPE, 0.6, 0.0
        control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        control.position, control.angle = body.position, body.angle
        pivot = pymunk.PivotJoint(control, body, (0, 0), (0, 0))
        gear = pymunk.GearJoint(control, body, 0.0, 1.0)
        pivot.max_bias = gear.max_bias = 0.0      # velocity control only, no position pull
        pivot.max_force, gear.max_force = rc.max_force, rc.max_torque
        space.add(body, shape, control, pivot, gear)

        self._touching = 0
        self._touched = False
        space.on_collision(ROBOT_TYPE, STATIC_TYPE, begin=self._begin, separate=self._separate)
        self.space, self.body, self.control = space, body, control

    def _begin(self, arbiter, space, data):
        self._touching += 1
        self._touched = True

    def _separate(self, arbiter, space, data):
        self._touching -= 1

    @property
    def pose(self) -> np.ndarray:
        """True pose (x, y, θ) with θ wrapped to [−π, π); a fresh array."""
        b = self.body
        x, y = b.position
        return np.array([x, y, (b.angle + math.pi) % (2 * math.pi) - math.pi])

    @property
    def in_contact(self) -> bool:
        return self._touching > 0

    def step(self, v: float, omega: float) -> bool:
        """Drive with linear ``v`` (m/s) and angular ``omega`` (rad/s) for one control period.
        Returns True if the robot touched an obstacle or wall during it."""
        self._touched = self._touching > 0
        body, control, space, dt = self.body, self.control, self.space, self.dt
        control.angular_velocity = omega
        half_turn = 0.5 * omega * dt
        for _ in range(self.substeps):
            # heading at mid-substep: the chord of the arc the robot drives during it
            a = body.angle + half_turn
            c, s = math.cos(a), math.sin(a)
            control.velocity = (v * c, v * s)
            space.step(dt)
        return self._touched

    def body_velocity(self) -> tuple[float, float, float]:
        """(forward, lateral, angular) velocity in the robot's own frame."""
        b = self.body
        c, s = math.cos(b.angle), math.sin(b.angle)
        vx, vy = b.velocity
        return (c * vx + s * vy, -s * vx + c * vy, b.angular_velocity)
