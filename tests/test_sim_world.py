"""The pymunk world: no tunnelling, non-holonomic motion, turning on the spot."""

import math

import numpy as np
import pytest

from slamnav.sim import RobotConfig, World, load_layout
from slamnav.viz.scene import robot_polygon


def substep_travel(world) -> float:
    """How far any point of the footprint can move in one physics substep at full command:
    (v_max + ω_max·r)·dt. Contacts are detected between substeps, so a fast impact may overlap
    by up to this much for one substep before the solver pushes the robot out; tunnelling would
    be an overlap of the robot's whole width."""
    return (0.25 + 1.0 * world.robot_config.radius) * world.dt


def footprint_penetration(layout, pose, robot: RobotConfig) -> float:
    """Deepest intrusion (m) of the robot's footprint into any obstacle or wall (0 if none):
    points along the footprint's outline must be free, and no obstacle corner may lie inside it."""
    poly = robot_polygon(pose, robot.length, robot.width)
    t = np.linspace(0, 1, 8, endpoint=False)[:, None]
    outline = np.vstack([poly[k] + t * (poly[(k + 1) % 4] - poly[k]) for k in range(4)])
    depth = max(0.0, -float(layout.clearance(outline).min()))
    c, s = math.cos(pose[2]), math.sin(pose[2])
    for b in layout.boxes:
        for corner in b.corners():
            dx, dy = corner[0] - pose[0], corner[1] - pose[1]
            lx, ly = abs(c * dx + s * dy) - robot.length / 2, abs(-s * dx + c * dy) - robot.width / 2
            if lx < 0 and ly < 0:
                depth = max(depth, min(-lx, -ly))
    return depth


@pytest.mark.parametrize("name", ["env1", "env2", "tour"])
def test_full_speed_into_every_wall_and_obstacle_never_tunnels(name):
    layout = load_layout(name)
    world = World(layout)
    rc = world.robot_config
    rng = np.random.default_rng(0)
    goals = [b.center for b in layout.boxes] + [c.center for c in layout.cylinders]
    xmin, ymin, xmax, ymax = layout.bounds
    goals += [((xmin + xmax) / 2, ymin - 1), ((xmin + xmax) / 2, ymax + 1),
              (xmin - 1, (ymin + ymax) / 2), (xmax + 1, (ymin + ymax) / 2)]
    worst, steps = 0.0, 0
    for gx, gy in goals:
        start = layout.start_poses[0]
        world.reset(start)
        for k in range(150):
            x, y, th = world.pose
            bearing = math.atan2(gy - y, gx - x) - th
            bearing = (bearing + math.pi) % (2 * math.pi) - math.pi
            omega = float(np.clip(3 * bearing, -1, 1)) + rng.uniform(-0.3, 0.3)   # aim, with jitter
            world.step(0.25, float(np.clip(omega, -1, 1)))
            worst = max(worst, footprint_penetration(layout, world.pose, rc))
            steps += 1
    assert steps >= len(goals) * 150 >= 1000
    assert worst < substep_travel(world), f"footprint penetrated {worst:.4f} m into an obstacle"


def test_random_driving_stays_in_free_space_for_thousands_of_steps():
    layout = load_layout("env2")
    world = World(layout)
    rng = np.random.default_rng(1)
    depth = []
    world.reset(layout.start_poses[0])
    for k in range(3000):
        world.step(0.25 * (rng.random() > 0.1), rng.uniform(-1, 1))
        depth.append(footprint_penetration(layout, world.pose, world.robot_config))
        assert layout.clearance(world.pose[:2]) > world.robot_config.width / 2 - substep_travel(world)
    depth = np.array(depth)
    assert depth.max() < substep_travel(world)
    assert np.median(depth[depth > 0]) < 0.005      # resting contacts overlap by millimetres


def test_robot_tracks_commands_and_has_no_lateral_velocity():
    world = World(load_layout("env1"))
    world.reset((0.0, -2.3, math.pi / 2))
    for _ in range(5):                         # accelerate
        world.step(0.2, 0.3)
    lateral = []
    p0 = world.pose
    for _ in range(10):                        # 2 s of an arc: v = 0.2, ω = 0.3
        world.step(0.2, 0.3)
        fwd, lat, ang = world.body_velocity()
        lateral.append(abs(lat))
        assert fwd == pytest.approx(0.2, abs=0.01) and ang == pytest.approx(0.3, abs=0.01)
    # velocity is set once per 40 ms substep along the mid-substep heading, so the body frame
    # sees at most v·sin(ω·dt/2) ≈ 1 mm/s of sideways motion (1 % of v) from the discretisation
    assert max(lateral) < 0.01 * 0.2
    p1 = world.pose
    dth = (p1[2] - p0[2] + math.pi) % (2 * math.pi) - math.pi
    assert dth == pytest.approx(0.3 * 2.0, abs=0.02)
    chord = 2 * (0.2 / 0.3) * math.sin(0.3 * 2.0 / 2)          # arc of radius v/ω
    assert math.hypot(p1[0] - p0[0], p1[1] - p0[1]) == pytest.approx(chord, abs=0.01)


def test_turns_on_the_spot_with_zero_linear_velocity():
    world = World(load_layout("env1"))
    world.reset((0.0, -2.0, 0.0))
    for _ in range(10):
        world.step(0.0, 1.0)
    x, y, th = world.pose
    assert math.hypot(x - 0.0, y + 2.0) < 1e-3
    assert th == pytest.approx(2.0, abs=0.05)          # 10 × 0.2 s at 1 rad/s


def test_contact_is_reported():
    world = World(load_layout("env1"))
    world.reset((0.0, -2.3, math.pi / 2))            # frontal box 1.6 m ahead
    touched = [world.step(0.25, 0.0) for _ in range(40)]
    first = touched.index(True)
    # the front face is 1.6 − 0.12 m away: at 0.05 m per step the bumper arrives at step ≈ 30
    assert 27 <= first <= 32 and all(touched[first:])
    assert world.in_contact


def test_bad_world_settings_raise():
    with pytest.raises(ValueError, match="substeps"):
        World(load_layout("env1"), substeps=0)
    with pytest.raises(ValueError, match="mass"):
        RobotConfig(mass=-1)
