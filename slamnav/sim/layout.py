"""Arena layouts as data.

A layout is a TOML file: the arena's size, its obstacles (boxes, cylinders, thin interior walls),
the default start pose(s), and optionally a waypoint list and named targets. It is validated on
load into a frozen :class:`Layout`; a broken file raises :class:`LayoutError`, whose message names
the file and the field.

Coordinates are metres in a world frame with x to the right and y up; headings are given in
degrees in the file (counter-clockwise from +x) and held in radians in memory. ``size = [W, H]``
puts the arena's centre at the origin, so ``env1``/``env2`` have bounds ``(-2, -3, 2, 3)``
(the thesis's Fig. 6.3 puts its example target at (−1.6, 0.65) in the same frame).

Schema (every key but ``name`` and ``size``/``bounds`` is optional)::

    name = "env1"
    description = "free text"
    size = [4.0, 6.0]                 # or bounds = [xmin, ymin, xmax, ymax]
    start_poses = [[0.0, -2.2, 90.0]] # x, y, heading (deg); the first is the default
    waypoints = [[x, y], ...]         # the waypoint tour (Fig. 7.13)
    [targets]                         # named fixed targets, e.g. experiment 1's
    exp1 = [0.0, 0.2]
    [[boxes]]                         # a cuboid obstacle
    center = [0.0, -0.5]
    size = [1.2, 0.4]                 # extent along its own x and y before rotation
    angle = 0.0                       # degrees, counter-clockwise
    [[cylinders]]
    center = [1.0, 1.0]
    radius = 0.25
    [[walls]]                         # a thin interior wall from one point to another
    from = [-1.0, 0.0]
    to = [1.0, 0.0]
    thickness = 0.05

The geometry is kept in two arrays that the lidar and the free-space raster both use:
``segments`` (S, 4) — every box edge and the four arena walls — and ``circles`` (C, 3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from slamnav.validation import read_toml

#: Radius of the circle that encloses the robot's footprint, used for validating start poses
#: and waypoints (the footprint itself is defined in :mod:`slamnav.sim.world`).
ROBOT_RADIUS = 0.16

_TOP_KEYS = {"name", "description", "size", "bounds", "start_poses", "waypoints", "targets",
             "boxes", "cylinders", "walls"}


class LayoutError(ValueError):
    """A layout file is malformed; the message names the file and the field."""


@dataclass(frozen=True)
class Box:
    """A rotated rectangle: centre (x, y), size (along its own x, y) and angle in radians.
    ``wall`` marks a thin interior wall of the TOML's ``[[walls]]`` (geometrically a box)."""

    center: tuple[float, float]
    size: tuple[float, float]
    angle: float = 0.0
    wall: bool = False

    def corners(self) -> np.ndarray:
        """The four corners, counter-clockwise, as a (4, 2) array."""
        hx, hy = self.size[0] / 2, self.size[1] / 2
        local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
        c, s = math.cos(self.angle), math.sin(self.angle)
        return local @ np.array([[c, s], [-s, c]]) + np.asarray(self.center)


@dataclass(frozen=True)
class Cylinder:
    center: tuple[float, float]
    radius: float


@dataclass(frozen=True)
class Layout:
    """A validated arena. Build it with :func:`load_layout`."""

    name: str
    bounds: tuple[float, float, float, float]
    boxes: tuple[Box, ...] = ()
    cylinders: tuple[Cylinder, ...] = ()
    start_poses: tuple[tuple[float, float, float], ...] = ((0.0, 0.0, 0.0),)
    waypoints: tuple[tuple[float, float], ...] = ()
    targets: dict = field(default_factory=dict)
    description: str = ""
    source: str = "<memory>"

    @property
    def walls(self) -> tuple[Box, ...]:
        """The thin interior walls (``[[walls]]``); they are also in ``boxes``."""
        return tuple(b for b in self.boxes if b.wall)

    # -- geometry -------------------------------------------------------------------------
    @property
    def size(self) -> tuple[float, float]:
        xmin, ymin, xmax, ymax = self.bounds
        return (xmax - xmin, ymax - ymin)

    @property
    def segments(self) -> np.ndarray:
        """(S, 4) array of segments (x0, y0, x1, y1): the arena walls, then every box edge."""
        cached = self.__dict__.get("_segments")
        if cached is None:
            xmin, ymin, xmax, ymax = self.bounds
            corners = [np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]])]
            corners += [b.corners() for b in self.boxes]
            segs = [np.hstack([c, np.roll(c, -1, axis=0)]) for c in corners]
            cached = np.ascontiguousarray(np.vstack(segs), dtype=np.float64)
            object.__setattr__(self, "_segments", cached)
        return cached

    @property
    def circles(self) -> np.ndarray:
        """(C, 3) array of cylinders (x, y, r)."""
        cached = self.__dict__.get("_circles")
        if cached is None:
            cached = np.array([[*c.center, c.radius] for c in self.cylinders],
                              dtype=np.float64).reshape(-1, 3)
            object.__setattr__(self, "_circles", cached)
        return cached

    def clearance(self, xy: np.ndarray) -> np.ndarray:
        """Distance from each point of ``xy`` (..., 2) to the nearest obstacle or wall.

        Negative inside an obstacle or outside the arena. This signed distance is what
        :meth:`is_free`, :meth:`occupancy_raster` and the target sampler share.
        """
        xy = np.asarray(xy, dtype=np.float64)
        x, y = xy[..., 0], xy[..., 1]
        xmin, ymin, xmax, ymax = self.bounds
        d = np.minimum.reduce([x - xmin, xmax - x, y - ymin, ymax - y])
        for b in self.boxes:
            c, s = math.cos(b.angle), math.sin(b.angle)
            dx, dy = x - b.center[0], y - b.center[1]
            lx, ly = np.abs(c * dx + s * dy) - b.size[0] / 2, np.abs(-s * dx + c * dy) - b.size[1] / 2
            outside = np.hypot(np.maximum(lx, 0), np.maximum(ly, 0))
            inside = np.minimum(np.maximum(lx, ly), 0)
            d = np.minimum(d, outside + inside)
        for cyl in self.cylinders:
            d = np.minimum(d, np.hypot(x - cyl.center[0], y - cyl.center[1]) - cyl.radius)
        return d

    def is_free(self, x: float, y: float, clearance: float = 0.0) -> bool:
        """True when (x, y) lies inside the arena and farther than ``clearance`` from every
        obstacle and wall."""
        return bool(self.clearance(np.array([x, y]))[()] > clearance)

    def cell_centers(self, resolution: float) -> tuple[np.ndarray, np.ndarray]:
        """Cell-centre coordinates (xs, ys) of the raster at ``resolution``; row 0 at ymin."""
        xmin, ymin, xmax, ymax = self.bounds
        nx, ny = int(round((xmax - xmin) / resolution)), int(round((ymax - ymin) / resolution))
        return xmin + (np.arange(nx) + 0.5) * resolution, ymin + (np.arange(ny) + 0.5) * resolution

    def clearance_raster(self, resolution: float) -> np.ndarray:
        """Signed clearance at every cell centre, shape (ny, nx), row 0 at ymin."""
        key = ("_clear", float(resolution))
        cached = self.__dict__.get(key)
        if cached is None:
            xs, ys = self.cell_centers(resolution)
            gx, gy = np.meshgrid(xs, ys)
            cached = self.clearance(np.stack([gx, gy], axis=-1))
            cached.setflags(write=False)
            self.__dict__[key] = cached
        return cached

    def occupancy_raster(self, resolution: float) -> np.ndarray:
        """Ground-truth occupancy, bool (ny, nx), True where a cell touches an obstacle or wall.

        Row 0 is at ymin, column 0 at xmin; cell (i, j) has centre
        (xmin + (j + 0.5)·res, ymin + (i + 0.5)·res). A cell counts as occupied when its centre
        is within half a cell of an obstacle, so the arena's outer walls appear as the border ring.
        """
        return self.clearance_raster(resolution) <= resolution / 2

    def cast(self, x: float, y: float, theta: float, angles: np.ndarray, max_range: float) -> np.ndarray:
        """Range along each ray at world heading ``theta + angles``; ``np.inf`` = no hit within
        ``max_range``. Noise-free; see :class:`slamnav.sim.lidar.Lidar` for the sensor."""
        caster = self.__dict__.get("_caster")
        if caster is None:
            from slamnav.sim.lidar import RayCaster        # here, not at the top: loading a layout needs no numba
            caster = self.__dict__["_caster"] = RayCaster(self.segments, self.circles)
        return caster.cast(x, y, theta + np.asarray(angles), max_range)


# -- loading and validation ---------------------------------------------------------------

def _fail(src: str, fld: str, msg: str):
    raise LayoutError(f"{src}: field '{fld}': {msg}")


def _vec(src, fld, value, n):
    if (not isinstance(value, (list, tuple)) or len(value) != n
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)):
        _fail(src, fld, f"expected a list of {n} numbers, got {value!r}")
    out = tuple(float(v) for v in value)
    if not all(math.isfinite(v) for v in out):
        _fail(src, fld, f"values must be finite, got {value!r}")
    return out


def _positive(src, fld, value):
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not value > 0:
        _fail(src, fld, f"expected a positive number, got {value!r}")
    return float(value)


def _table_list(src, data, key):
    items = data.get(key, [])
    if not isinstance(items, list) or not all(isinstance(i, dict) for i in items):
        _fail(src, key, "expected an array of tables ([[%s]])" % key)
    return items


def _check_keys(src, fld, table, allowed):
    extra = set(table) - set(allowed)
    if extra:
        _fail(src, fld, f"unknown key(s) {sorted(extra)}; allowed: {sorted(allowed)}")


def layout_from_dict(data: dict, source: str = "<memory>") -> Layout:
    """Validate a parsed TOML table into a :class:`Layout` (see the module docstring)."""
    src = source
    _check_keys(src, "<top level>", data, _TOP_KEYS)
    name = data.get("name")
    if not isinstance(name, str) or not name:
        _fail(src, "name", "expected a non-empty string")
    if ("size" in data) == ("bounds" in data):
        _fail(src, "size", "give exactly one of 'size' = [W, H] or 'bounds' = [xmin, ymin, xmax, ymax]")
    if "size" in data:
        w, h = _vec(src, "size", data["size"], 2)
        if w <= 0 or h <= 0:
            _fail(src, "size", f"width and height must be positive, got {data['size']!r}")
        bounds = (-w / 2, -h / 2, w / 2, h / 2)
    else:
        bounds = _vec(src, "bounds", data["bounds"], 4)
        if not (bounds[2] > bounds[0] and bounds[3] > bounds[1]):
            _fail(src, "bounds", "need xmax > xmin and ymax > ymin")
    xmin, ymin, xmax, ymax = bounds

    def inside(pts):
        pts = np.asarray(pts)
        return bool(np.all((pts[:, 0] >= xmin - 1e-9) & (pts[:, 0] <= xmax + 1e-9)
                           & (pts[:, 1] >= ymin - 1e-9) & (pts[:, 1] <= ymax + 1e-9)))

    boxes = []
    for i, b in enumerate(_table_list(src, data, "boxes")):
        fld = f"boxes[{i}]"
        _check_keys(src, fld, b, {"center", "size", "angle"})
        if "center" not in b or "size" not in b:
            _fail(src, fld, "needs 'center' and 'size'")
        size = _vec(src, f"{fld}.size", b["size"], 2)
        if min(size) <= 0:
            _fail(src, f"{fld}.size", f"must be positive, got {b['size']!r}")
        angle = b.get("angle", 0.0)
        if not isinstance(angle, (int, float)) or isinstance(angle, bool):
            _fail(src, f"{fld}.angle", f"expected degrees as a number, got {angle!r}")
        box = Box(_vec(src, f"{fld}.center", b["center"], 2), size, math.radians(angle))
        if not inside(box.corners()):
            _fail(src, fld, f"box {b!r} is not inside the arena bounds {bounds}")
        boxes.append(box)
    for i, wdef in enumerate(_table_list(src, data, "walls")):
        fld = f"walls[{i}]"
        _check_keys(src, fld, wdef, {"from", "to", "thickness"})
        if "from" not in wdef or "to" not in wdef:
            _fail(src, fld, "needs 'from' and 'to'")
        p0 = np.array(_vec(src, f"{fld}.from", wdef["from"], 2))
        p1 = np.array(_vec(src, f"{fld}.to", wdef["to"], 2))
        thick = _positive(src, f"{fld}.thickness", wdef.get("thickness", 0.05))
        length = float(np.hypot(*(p1 - p0)))
        if length <= 0:
            _fail(src, fld, "'from' and 'to' are the same point")
        box = Box(tuple((p0 + p1) / 2), (length, thick), math.atan2(*(p1 - p0)[::-1]), wall=True)
        if not inside(box.corners()):
            _fail(src, fld, f"wall {wdef!r} is not inside the arena bounds {bounds}")
        boxes.append(box)
    cylinders = []
    for i, c in enumerate(_table_list(src, data, "cylinders")):
        fld = f"cylinders[{i}]"
        _check_keys(src, fld, c, {"center", "radius"})
        if "center" not in c or "radius" not in c:
            _fail(src, fld, "needs 'center' and 'radius'")
        cyl = Cylinder(_vec(src, f"{fld}.center", c["center"], 2), _positive(src, f"{fld}.radius", c["radius"]))
        cx, cy, r = *cyl.center, cyl.radius
        if not inside([[cx - r, cy - r], [cx + r, cy + r]]):
            _fail(src, fld, f"cylinder {c!r} is not inside the arena bounds {bounds}")
        cylinders.append(cyl)

    layout = Layout(name=name, bounds=bounds, boxes=tuple(boxes), cylinders=tuple(cylinders),
                    description=str(data.get("description", "")), source=src)

    starts = data.get("start_poses", [[(xmin + xmax) / 2, (ymin + ymax) / 2, 0.0]])
    if not isinstance(starts, list) or not starts:
        _fail(src, "start_poses", "expected a non-empty list of [x, y, heading_deg]")
    poses = []
    for i, p in enumerate(starts):
        x, y, deg = _vec(src, f"start_poses[{i}]", p, 3)
        if not layout.is_free(x, y, ROBOT_RADIUS):
            _fail(src, f"start_poses[{i}]", f"({x}, {y}) is not free for the robot "
                  f"(needs {ROBOT_RADIUS} m clearance from obstacles and walls)")
        poses.append((x, y, math.radians(deg)))
    waypoints = []
    wps = data.get("waypoints", [])
    if not isinstance(wps, list):
        _fail(src, "waypoints", "expected a list of [x, y]")
    for i, p in enumerate(wps):
        x, y = _vec(src, f"waypoints[{i}]", p, 2)
        if not layout.is_free(x, y, ROBOT_RADIUS):
            _fail(src, f"waypoints[{i}]", f"({x}, {y}) is not free for the robot")
        waypoints.append((x, y))
    targets = {}
    tdef = data.get("targets", {})
    if not isinstance(tdef, dict):
        _fail(src, "targets", "expected a table of name = [x, y]")
    for k, p in tdef.items():
        x, y = _vec(src, f"targets.{k}", p, 2)
        if not layout.is_free(x, y, ROBOT_RADIUS):
            _fail(src, f"targets.{k}", f"({x}, {y}) is not free for the robot")
        targets[k] = (x, y)
    return Layout(name=name, bounds=bounds, boxes=tuple(boxes), cylinders=tuple(cylinders),
                  start_poses=tuple(poses), waypoints=tuple(waypoints), targets=targets,
                  description=str(data.get("description", "")), source=src)


def available_layouts() -> list[str]:
    """Names of the layouts shipped with the package."""
    folder = resources.files("slamnav.sim") / "layouts"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def load_layout(name_or_path: str | Path) -> Layout:
    """Load a shipped layout by name (``"env1"``, ``"env2"``, ``"tour"``) or any TOML file by path."""
    if isinstance(name_or_path, Layout):
        return name_or_path
    text_path = str(name_or_path)
    path = Path(text_path)
    if not (text_path.endswith(".toml") or path.exists()):
        folder = resources.files("slamnav.sim") / "layouts"
        path = Path(str(folder / f"{text_path}.toml"))
        if not path.exists():
            raise LayoutError(f"unknown layout {text_path!r}; shipped layouts: {available_layouts()} "
                              "(or give the path of a .toml file)")
    data = read_toml(path, LayoutError, what="layout file")
    return layout_from_dict(data, source=str(path))
