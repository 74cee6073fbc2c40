"""Layouts as data: the shipped arenas, their geometry, and the errors of broken files."""

import math
import subprocess
import sys

import numpy as np
import pytest

from slamnav.sim import LayoutError, available_layouts, load_layout
from slamnav.sim.layout import ROBOT_RADIUS


def test_shipped_layouts_load():
    assert {"env1", "env2", "tour"} <= set(available_layouts())
    for name in ("env1", "env2"):
        lay = load_layout(name)
        assert lay.bounds == (-2.0, -3.0, 2.0, 3.0)          # 4 m × 6 m, centred
        assert lay.size == (4.0, 6.0)


def test_env1_frontal_obstacle_and_exp1_target():
    lay = load_layout("env1")
    assert len(lay.boxes) == 3 and not lay.cylinders
    x, y, th = lay.start_poses[0]
    # a ray straight ahead of the start pose hits the frontal box's near face
    r = lay.cast(x, y, th, np.array([0.0]), 10.0)[0]
    front = lay.boxes[0]
    near_face = front.center[1] - front.size[1] / 2
    assert r == pytest.approx(near_face - y)
    # experiment 1's target: 0.5 m behind the frontal obstacle, on the same line
    tx, ty = lay.targets["exp1"]
    far_face = front.center[1] + front.size[1] / 2
    assert tx == pytest.approx(x) and ty - far_face == pytest.approx(0.5)
    assert lay.is_free(tx, ty, ROBOT_RADIUS)


def test_env2_mixes_rotated_boxes_and_cylinders():
    lay = load_layout("env2")
    assert len(lay.boxes) + len(lay.cylinders) >= 5
    assert len(lay.cylinders) >= 2
    assert sum(abs(b.angle) > 1e-6 for b in lay.boxes) >= 2


def test_tour_has_ten_free_waypoints_and_narrow_passages():
    lay = load_layout("tour")
    assert len(lay.waypoints) == 10
    assert all(lay.is_free(x, y, ROBOT_RADIUS) for x, y in lay.waypoints)
    # a doorway: free for the robot at its centre, but less than 3 robot diameters wide
    assert lay.is_free(0.0, -1.5, ROBOT_RADIUS)
    assert not lay.is_free(0.0, -1.5 + 0.3 + 0.01, 0.0) and not lay.is_free(0.0, -1.5 - 0.3 - 0.01, 0.0)


def test_clearance_is_a_signed_distance():
    lay = load_layout("env1")
    front = lay.boxes[0]                                   # centre (0, -0.5), 1.2 × 0.4
    pts = np.array([[0.0, -0.5], [0.0, 0.0], [1.0, -0.5], [0.0, -2.9]])
    d = lay.clearance(pts)
    assert d[0] == pytest.approx(-0.2)                     # inside: minus the distance to a face
    assert d[1] == pytest.approx(0.3)                      # 0.3 m above the top face
    assert d[2] == pytest.approx(0.4)                      # 0.4 m right of the right face
    assert d[3] == pytest.approx(0.1)                      # 0.1 m from the bottom wall
    assert lay.is_free(0.0, 0.0) and not lay.is_free(0.0, -0.5)
    assert not lay.is_free(0.0, 0.0, clearance=0.35)


def test_occupancy_raster_convention():
    lay = load_layout("env1")
    res = 0.05
    occ = lay.occupancy_raster(res)
    assert occ.shape == (120, 80)                          # (ny, nx), row 0 at ymin
    assert occ[0].all() and occ[-1].all() and occ[:, 0].all() and occ[:, -1].all()   # walls
    i, j = int((-0.5 + 3) / res), int((0 + 2) / res)       # centre of the frontal box
    assert occ[i, j]
    i, j = int((0.2 + 3) / res), int((0 + 2) / res)        # the exp-1 target cell
    assert not occ[i, j]
    # occupied area ≈ obstacle area + wall ring
    area = occ.sum() * res * res
    boxes = sum(b.size[0] * b.size[1] for b in lay.boxes)
    assert boxes < area < boxes + 2 * (4 + 6) * res + 1.0


BROKEN = [
    ("name = 'x'\n", "size"),
    ("name = 'x'\nsize = [4.0]\n", "size"),
    ("name = 'x'\nsize = [4.0, 6.0]\ncolour = 3\n", "top level"),
    ("name = 'x'\nsize = [4, 6]\n[[boxes]]\ncenter = [5.0, 0.0]\nsize = [1.0, 1.0]\n", "boxes[0]"),
    ("name = 'x'\nsize = [4, 6]\n[[boxes]]\ncenter = [0.0, 0.0]\nsize = [1.0, -1.0]\n", "boxes[0].size"),
    ("name = 'x'\nsize = [4, 6]\n[[cylinders]]\ncenter = [0.0, 0.0]\nradius = 0\n", "cylinders[0].radius"),
    ("name = 'x'\nsize = [4, 6]\n[[boxes]]\ncenter = [0.0, 0.0]\nsize = [1.0, 1.0]\n"
     "start_poses = [[0.0, 0.0, 0.0]]\n", "boxes[0]"),        # TOML puts start_poses inside the box table
    ("name = 'x'\nsize = [4, 6]\nstart_poses = [[0.0, 0.0, 0.0]]\n[[boxes]]\ncenter = [0.0, 0.0]\n"
     "size = [1.0, 1.0]\n", "start_poses[0]"),
    ("name = 'x'\nsize = [4, 6]\nwaypoints = [[1.95, 0.0]]\n", "waypoints[0]"),
    ("name = 'x'\nsize = [4, 6]\n[targets]\na = [9.0, 0.0]\n", "targets.a"),
    ("name = 'x'\nsize = [4, 6\n", "not valid TOML"),
]


@pytest.mark.parametrize("text,field", BROKEN)
def test_broken_layout_names_file_and_field(tmp_path, text, field):
    path = tmp_path / "broken.toml"
    path.write_text(text)
    with pytest.raises(LayoutError) as e:
        load_layout(path)
    assert str(path) in str(e.value) and field in str(e.value)


def test_unknown_layout_name_lists_shipped_ones():
    with pytest.raises(LayoutError, match="env1"):
        load_layout("nope")


def test_cli_validates_layouts(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'bad'\nsize = [4, 6]\n[[cylinders]]\ncenter = [0, 0]\nradius = -1\n")
    ok = subprocess.run([sys.executable, "-m", "slamnav.cli", "layouts"], capture_output=True, text=True)
    assert ok.returncode == 0 and "env2" in ok.stdout
    res = subprocess.run([sys.executable, "-m", "slamnav.cli", "layouts", str(bad)], capture_output=True, text=True)
    assert res.returncode == 2 and "cylinders[0].radius" in res.stderr
