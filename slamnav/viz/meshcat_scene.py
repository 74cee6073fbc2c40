"""3-D scenes with meshcat: the arena, obstacles, robot, lidar rays, target, trajectory, the
occupancy grid, an animated replay of an episode and the reward surface of Figs. 6.3/6.4.

A :class:`Scene` is a list of meshcat commands (:mod:`slamnav.viz.meshcat_commands`) built up
piece by piece. The same list goes three ways:

* :meth:`Scene.write` — a static HTML page for the book, built **without any server**: the
  commands are packed with MessagePack into the page, and the viewer script is one shared file
  next to the pages (``_static/meshcat/main.min.js``) or, with ``self_contained=True``, inlined
  (the viewer alone is 853 kB); see :mod:`slamnav.viz.meshcat_html`;
* :meth:`Scene.send` — a live ``meshcat.Visualizer`` (see :func:`slamnav.viz.meshcat_live.live_viewer`,
  which binds to 127.0.0.1 and always shuts its server down);
* :meth:`Scene.png` — the OpenCV top-down image of the same scene
  (:func:`slamnav.viz.scene.draw_scene`), the fallback where JavaScript is unavailable.

Example — the replay of an episode::

    scene = Scene("env1").target(target).trajectory(xy).replay(poses, ranges, angles)
    scene.write("book/_build/scenes/episode.html")   # ~80 kB for 200 steps, + the shared viewer

Geometry: meshcat's world is z-up with the arena's x and y; walls and obstacles are extruded to
``SceneStyle.wall_height`` / ``obstacle_height``; the robot is a box of the footprint
(:class:`slamnav.sim.world.RobotConfig`) with a cone on top pointing along its heading; each
lidar beam is a unit segment scaled to its range, with a point at its end when it returned
(a range that is ``inf`` or ≥ the maximum range is no return: drawn to the maximum, no point).
"""

from __future__ import annotations

import base64
import math
from dataclasses import dataclass

import cv2
import numpy as np

from slamnav.sim.layout import load_layout
from slamnav.validation import all_of, check, finite, gt
from slamnav.viz import scene as topdown
from slamnav.viz.meshcat_commands import (
    CLAMP_TO_EDGE, NEAREST_FILTER, Command, Track, box_geometry, buffer_geometry, column_major,
    cylinder_geometry, material, object_json, plane_geometry, pose_matrix, rgb_int, set_animation, set_object,
    set_property, set_transform, sphere_geometry, stable_uuid, three_object, yaw_quaternion, z_up)
from slamnav.viz.meshcat_html import PAGE_BUDGET_BYTES, embed_html, page_html, write_page
from slamnav.viz.meshcat_live import LiveViewerUnavailable, live_viewer
from slamnav.viz.meshcat_surface import RewardSurface, reward_surface, surface_commands, surface_png

__all__ = ["Scene", "SceneStyle", "RewardSurface", "reward_surface", "surface_commands", "surface_png",
           "embed_html", "page_html", "write_page", "PAGE_BUDGET_BYTES", "live_viewer",
           "LiveViewerUnavailable"]

#: The root of our objects in meshcat's scene tree (``meshcat.Visualizer``'s default path).
ROOT = "/meshcat"


@dataclass(frozen=True)
class SceneStyle:
    """Heights (metres) and sizes of the 3-D scene. Colours follow :mod:`slamnav.viz.scene`."""

    wall_height: float = 0.3
    wall_thickness: float = 0.05
    obstacle_height: float = 0.3
    robot_height: float = 0.12
    lidar_height: float = 0.15
    target_radius: float = 0.06
    hit_size: float = 0.07
    background: bool = False          # meshcat's sky gradient; off = a white page

    def __post_init__(self):
        size = all_of(gt(0), finite())
        check(self, wall_height=size, wall_thickness=size, obstacle_height=size, robot_height=size,
              lidar_height=size, target_radius=size, hit_size=size)


def _mesh(path: str, geometry: dict, color: int, intrinsic=None, opacity: float = 1.0) -> Command:
    return set_object(path, three_object(path, "Mesh", geometry, material(color=color, opacity=opacity),
                                         intrinsic=intrinsic))


# -- pieces ---------------------------------------------------------------------------------------

def viewer_setup_commands(style: SceneStyle, bounds) -> list[Command]:
    """Hide meshcat's 20 m grid and axes, choose the background, and place the camera south of
    the arena looking down at its centre. The camera lives in a y-up frame under
    ``/Cameras/default/rotated``: world (X, Y, Z) is (X, Z, −Y) there. meshcat's orbit controls
    look at the world origin, which is the arena centre for layouts given by ``size``."""
    xmin, ymin, xmax, ymax = bounds
    cx, cy = (xmin + xmax) / 2, (ymin + ymax) / 2
    span = max(xmax - xmin, ymax - ymin)
    eye = (cx, cy - 0.55 * (ymax - ymin), 0.7 * span)
    return [set_property("/Grid", "visible", False),
            set_property("/Axes", "visible", False),
            set_property("/Background", "visible", bool(style.background)),
            set_property("/Cameras/default/rotated/<object>", "position", [eye[0], eye[2], -eye[1]])]


def arena_commands(layout, style: SceneStyle) -> list[Command]:
    """The floor, the four outer walls (just outside ``bounds``, so the free interior is exact),
    every box (extruded, rotated by its angle about z) and every cylinder."""
    xmin, ymin, xmax, ymax = layout.bounds
    w, h, t, hw = xmax - xmin, ymax - ymin, style.wall_thickness, style.wall_height
    cx, cy = (xmin + xmax) / 2, (ymin + ymax) / 2
    out = [_mesh(f"{ROOT}/arena/floor", box_geometry(w, h, 0.01), rgb_int(topdown.FLOOR)),
           set_transform(f"{ROOT}/arena/floor", pose_matrix(cx, cy, 0.0, -0.005))]
    walls = {"south": (cx, ymin - t / 2, w + 2 * t, t), "north": (cx, ymax + t / 2, w + 2 * t, t),
             "west": (xmin - t / 2, cy, t, h), "east": (xmax + t / 2, cy, t, h)}
    for name, (x, y, sx, sy) in walls.items():
        path = f"{ROOT}/arena/walls/{name}"
        out += [_mesh(path, box_geometry(sx, sy, hw), rgb_int(topdown.WALL)),
                set_transform(path, pose_matrix(x, y, 0.0, hw / 2))]
    ho = style.obstacle_height
    for i, b in enumerate(layout.boxes):
        path = f"{ROOT}/arena/boxes/{i}"
        out += [_mesh(path, box_geometry(b.size[0], b.size[1], ho), rgb_int(topdown.OBSTACLE)),
                set_transform(path, pose_matrix(b.center[0], b.center[1], b.angle, ho / 2))]
    for i, c in enumerate(layout.cylinders):
        path = f"{ROOT}/arena/cylinders/{i}"
        out += [_mesh(path, cylinder_geometry(c.radius, c.radius, ho), rgb_int(topdown.OBSTACLE), z_up()),
                set_transform(path, pose_matrix(c.center[0], c.center[1], 0.0, ho / 2))]
    return out


def robot_commands(pose, length: float, width: float, style: SceneStyle) -> list[Command]:
    """The robot node at ``pose`` (x, y, θ) with its body (length along the heading × width)
    and a cone on top pointing along +x of the robot frame (the heading)."""
    x, y, th = (float(v) for v in pose)
    hr = style.robot_height
    cone_r = 0.25 * width
    # a three.js cone points along +y; R_z(−π/2) turns +y into +x
    turn = pose_matrix(0.0, 0.0, -math.pi / 2)
    return [set_transform(f"{ROOT}/robot", pose_matrix(x, y, th)),
            _mesh(f"{ROOT}/robot/body", box_geometry(length, width, hr), rgb_int(topdown.ROBOT)),
            set_transform(f"{ROOT}/robot/body", pose_matrix(0.0, 0.0, 0.0, hr / 2)),
            _mesh(f"{ROOT}/robot/heading", cylinder_geometry(0.0, cone_r, 0.45 * length), 0xFFFFFF, turn),
            set_transform(f"{ROOT}/robot/heading", pose_matrix(0.15 * length, 0.0, 0.0, hr + cone_r))]


def _beam_lengths(ranges, max_range: float) -> tuple[np.ndarray, np.ndarray]:
    """Drawn length and hit flag per beam: a range that is ``inf`` or ≥ ``max_range`` is no return,
    drawn to ``max_range`` without an end point."""
    r = np.asarray(ranges, dtype=np.float64)
    hit = np.isfinite(r) & (r < max_range)
    return np.maximum(np.where(hit, r, max_range), 1e-3), hit


def lidar_object(path: str, angles, lengths, hit, style: SceneStyle) -> dict:
    """One three.js group with a child per beam: ``beam_i`` is a unit segment along +x, rotated
    by angle i and scaled along x by its length, and its child ``hit_i`` a point at the segment's
    end, visible when the beam returned. One object (not one per beam) keeps pages small; an
    animation reaches the children by name (``beam_3.scale``, ``hit_3.visible``)."""
    seg = {**buffer_geometry([[0, 0, 0], [1, 0, 0]]), "uuid": stable_uuid(path, "segment")}
    end = {**buffer_geometry([[1, 0, 0]], colors=[np.array(topdown.RAY[::-1]) / 255.0]),
           "uuid": stable_uuid(path, "end")}
    line = {**material("LineBasicMaterial", rgb_int(topdown.RAY)), "uuid": stable_uuid(path, "line")}
    dot = {**material("PointsMaterial", 0xFFFFFF, vertex_colors=True, size=style.hit_size),
           "uuid": stable_uuid(path, "dot")}
    beams = []
    for i, a in enumerate(np.asarray(angles, dtype=np.float64)):
        hit_point = {"uuid": stable_uuid(path, f"hit_{i}"), "type": "Points", "name": f"hit_{i}",
                     "geometry": end["uuid"], "material": dot["uuid"], "visible": bool(hit[i])}
        beams.append({"uuid": stable_uuid(path, f"beam_{i}"), "type": "LineSegments", "name": f"beam_{i}",
                      "geometry": seg["uuid"], "material": line["uuid"],
                      "matrix": column_major(pose_matrix(0.0, 0.0, a, scale=(lengths[i], 1.0, 1.0))),
                      "children": [hit_point]})
    root = {"uuid": stable_uuid(path, "object"), "type": "Group", "children": beams}
    return object_json(root, [seg, end], [line, dot])


def rays_commands(ranges, angles, max_range: float, style: SceneStyle) -> list[Command]:
    """Lidar beams in the robot frame at ``lidar_height`` (see :func:`lidar_object`)."""
    length, hit = _beam_lengths(ranges, max_range)
    path = f"{ROOT}/robot/lidar"
    return [set_object(path, lidar_object(path, angles, length, hit, style)),
            set_transform(path, pose_matrix(0.0, 0.0, 0.0, style.lidar_height))]


def target_commands(target, reach: float | None, style: SceneStyle) -> list[Command]:
    """A sphere at the target and, when ``reach`` is given, a translucent disc of that radius
    (the episode ends when the robot's centre enters it)."""
    tx, ty = float(target[0]), float(target[1])
    r = style.target_radius
    out = [set_transform(f"{ROOT}/target", pose_matrix(tx, ty)),
           _mesh(f"{ROOT}/target/marker", sphere_geometry(r), rgb_int(topdown.TARGET)),
           set_transform(f"{ROOT}/target/marker", pose_matrix(0.0, 0.0, 0.0, r))]
    if reach is not None:
        out += [_mesh(f"{ROOT}/target/reach", cylinder_geometry(reach, reach, 0.004), rgb_int(topdown.TARGET),
                      z_up(), opacity=0.3),
                set_transform(f"{ROOT}/target/reach", pose_matrix(0.0, 0.0, 0.0, 0.003))]
    return out


def trajectory_commands(trajectory) -> list[Command]:
    """The path driven, a polyline 1 cm above the floor."""
    xy = np.asarray(trajectory, dtype=np.float64).reshape(-1, 2)
    pts = np.column_stack([xy, np.full(len(xy), 0.01)])
    path = f"{ROOT}/trajectory"
    return [set_object(path, three_object(path, "Line", buffer_geometry(pts),
                                          material("LineBasicMaterial", rgb_int(topdown.TRAJECTORY))))]


def grid_image(probabilities, classify: bool = False, occupied: float = 0.65, free: float = 0.35,
               max_side: int = 300) -> np.ndarray:
    """The occupancy grid (row 0 at ymin) as a BGR image with row 0 at **ymax**, the way a
    texture is laid on the floor: probability as grey (black = occupied) or the three classes.
    Grids larger than ``max_side`` cells are averaged down by an integer factor to keep pages small."""
    p = np.asarray(probabilities, dtype=np.float64)
    if p.ndim != 2:
        raise ValueError(f"occupancy grid must be a 2-D probability array, got shape {p.shape}")
    k = max(1, math.ceil(max(p.shape) / max_side))
    if k > 1:
        ny, nx = p.shape[0] // k * k, p.shape[1] // k * k
        p = p[:ny, :nx].reshape(ny // k, k, nx // k, k).mean(axis=(1, 3))
    img = np.zeros(p.shape + (3,), np.uint8)
    topdown.draw_grid(img, _UnitTransform(p.shape), p, occupied, free, classify)
    return img


class _UnitTransform:
    """One pixel per cell: lets :func:`slamnav.viz.scene.draw_grid` paint the raw grid image."""

    def __init__(self, shape):
        self.bounds = (0, 0, shape[1], shape[0])

    def ipx(self, x, y):
        return np.array([x, self.bounds[3] - y], dtype=np.int32)


def grid_commands(probabilities, bounds, classify: bool = False, max_side: int = 300) -> list[Command]:
    """The occupancy grid as a textured plane over the floor (nearest-neighbour filtering, so
    cells stay square). The texture is a PNG in a ``data:`` URL: nothing is fetched."""
    xmin, ymin, xmax, ymax = bounds
    ok, png = cv2.imencode(".png", grid_image(probabilities, classify, max_side=max_side))
    if not ok:
        raise RuntimeError("OpenCV could not encode the occupancy grid as PNG")
    url = "data:image/png;base64," + base64.b64encode(png.tobytes()).decode("ascii")
    path = f"{ROOT}/grid"
    texture = {"wrap": [CLAMP_TO_EDGE, CLAMP_TO_EDGE], "repeat": [1, 1], "magFilter": NEAREST_FILTER,
               "minFilter": NEAREST_FILTER, "flipY": True}
    obj = three_object(path, "Mesh", plane_geometry(xmax - xmin, ymax - ymin),
                       material("MeshBasicMaterial", 0xFFFFFF), texture=texture, image_url=url)
    return [set_object(path, obj),
            set_transform(path, pose_matrix((xmin + xmax) / 2, (ymin + ymax) / 2, 0.0, 0.001))]


def replay_commands(poses, ranges=None, max_range: float = 2.0, fps: float = 5.0,
                    loop: bool = True, every: int = 1) -> list[Command]:
    """An animation of the robot through ``poses`` (T, 3), one frame per control step, and of
    its beams when ``ranges`` (T, n) are given (the robot and rays must already be in the scene).

    Tracks: the robot node's position and quaternion (the heading unwrapped first, so the
    interpolation between frames never takes the long way round), each beam's scale along x,
    and each beam end point's visibility. ``fps = 1 / control_period`` plays in real time.
    ``every = k`` keeps every k-th step (and the last) as a key frame — the times stay step
    numbers, so playback speed is unchanged and the viewer interpolates between keys — for
    long episodes: each key costs ~250 bytes of page with 10 beams."""
    if not (isinstance(every, int) and every >= 1):
        raise ValueError(f"replay field 'every' must be a positive integer, got {every!r}")
    p = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    keep = np.unique(np.r_[np.arange(0, len(p), every), len(p) - 1])
    frames = keep.astype(np.float64)
    unwrapped = np.unwrap(p[:, 2])[keep]
    p = p[keep]
    position = np.column_stack([p[:, 0], p[:, 1], np.zeros(len(p))])
    tracks = {f"{ROOT}/robot": [Track("position", "vector3", frames, position),
                                Track("quaternion", "quaternion", frames, yaw_quaternion(unwrapped))]}
    if ranges is not None:
        r = np.asarray(ranges, dtype=np.float64)
        if r.ndim != 2 or len(r) != len(np.asarray(poses).reshape(-1, 3)):
            raise ValueError(f"ranges must be (T, n) with one row per pose, got shape {r.shape}")
        r = r[keep]
        length, hit = _beam_lengths(r, max_range)
        ones = np.ones(len(p))
        lidar = tracks[f"{ROOT}/robot/lidar"] = []
        for i in range(r.shape[1]):
            lidar.append(Track("scale", "vector3", frames, np.column_stack([length[:, i], ones, ones]),
                               node=f"beam_{i}"))
            # visibility is a step function: keep only the frames where it changes
            changes = np.flatnonzero(np.r_[True, hit[1:, i] != hit[:-1, i]])
            lidar.append(Track("visible", "bool", frames[changes], hit[changes, i], node=f"hit_{i}"))
    return [set_animation(tracks, fps=fps, loop=loop)]


# -- the scene ---------------------------------------------------------------------------------

class Scene:
    """A meshcat scene of one layout, built by chaining the methods below; each adds commands
    and remembers what it drew, so :meth:`png` can draw the same scene top-down."""

    def __init__(self, layout, style: SceneStyle | None = None, arena: bool = True):
        self.layout = load_layout(layout)
        self.style = style or SceneStyle()
        self.commands: list[Command] = viewer_setup_commands(self.style, self.layout.bounds)
        if arena:
            self.commands += arena_commands(self.layout, self.style)
        self._robot_size = (0.24, 0.20)
        self._pose = self._rays = self._target = self._trajectory = self._grid = None
        self._grid_classify = False

    @classmethod
    def from_env(cls, env, style: SceneStyle | None = None) -> "Scene":
        """The current state of a :class:`slamnav.sim.env.NavEnv` (or a wrapper of one): the
        robot with the policy's lidar beams (from the observation: no return reads as the
        maximum range), the target with its reach disc, and the trajectory so far."""
        u = getattr(env, "unwrapped", env)
        cfg = u.config
        ranges = u.observation()[:cfg.lidar_beams]
        return (cls(u.layout, style).trajectory(u.trajectory).target(u.target, cfg.reach_distance)
                .robot(u.world.pose, cfg.robot).rays(ranges, u.lidar.angles, cfg.lidar_max_range))

    def robot(self, pose, robot=None) -> "Scene":
        """The robot at ``pose``; ``robot`` a :class:`~slamnav.sim.world.RobotConfig` (default footprint)."""
        if robot is not None:
            self._robot_size = (float(robot.length), float(robot.width))
        self._pose = tuple(float(v) for v in pose)
        self.commands += robot_commands(self._pose, *self._robot_size, self.style)
        return self

    def rays(self, ranges, angles, max_range: float = 2.0) -> "Scene":
        """Lidar beams (robot frame; ``inf`` = no return) on the robot, which must be placed first."""
        if self._pose is None:
            raise ValueError("place the robot (Scene.robot) before its rays")
        self.commands += rays_commands(ranges, angles, max_range, self.style)
        self._rays = self._topdown_rays(ranges, angles, max_range)
        return self

    @staticmethod
    def _topdown_rays(ranges, angles, max_range):
        """Rays as :func:`~slamnav.viz.scene.draw_scene` takes them (``inf`` = no return)."""
        length, hit = _beam_lengths(ranges, max_range)
        return np.where(hit, length, np.inf), np.asarray(angles, dtype=np.float64), float(max_range)

    def target(self, target, reach: float | None = 0.2) -> "Scene":
        self._target = (float(target[0]), float(target[1]))
        self.commands += target_commands(self._target, reach, self.style)
        return self

    def trajectory(self, trajectory) -> "Scene":
        self._trajectory = np.asarray(trajectory, dtype=np.float64).reshape(-1, 2)
        self.commands += trajectory_commands(self._trajectory)
        return self

    def grid(self, probabilities, classify: bool = False, max_side: int = 300) -> "Scene":
        """The occupancy grid (row 0 at ymin), covering the layout's bounds."""
        self._grid, self._grid_classify = np.asarray(probabilities, dtype=np.float64), classify
        self.commands += grid_commands(self._grid, self.layout.bounds, classify, max_side)
        return self

    def replay(self, poses, ranges=None, angles=None, max_range: float = 2.0, fps: float = 5.0,
               loop: bool = True, robot=None, every: int = 1) -> "Scene":
        """An animated episode: poses (T, 3) and optionally per-frame lidar ranges (T, n) at
        ``angles`` (n,); see :func:`replay_commands` for ``fps`` and ``every``. The robot (and
        rays) start at frame 0; the PNG shows the last frame."""
        p = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
        if len(p) == 0:
            raise ValueError("replay needs at least one pose")
        self.robot(p[0], robot)
        if ranges is not None:
            if angles is None:
                raise ValueError("per-frame ranges need the beam angles")
            r = np.asarray(ranges, dtype=np.float64)
            self.rays(r[0], angles, max_range)
            self._rays = self._topdown_rays(r[-1], angles, max_range)
        self.commands += replay_commands(p, ranges, max_range, fps, loop, every)
        self._pose = tuple(p[-1])
        return self

    def surface(self, surface: RewardSurface, z_scale: float = 1.0, z_offset: float | None = None,
                mark_target: bool = True) -> "Scene":
        """The reward surface as a height-coloured mesh, height = z_offset + z_scale · R. The
        default offset centres the surface's height range on z = 0, where meshcat's orbit
        controls look; ``mark_target`` puts a sphere on the surface at the target."""
        if z_offset is None:
            z_offset = -z_scale * float(surface.values.min() + surface.values.max()) / 2
        self.commands += surface_commands(surface, f"{ROOT}/reward_surface", z_scale, z_offset)
        if mark_target:
            path, r = f"{ROOT}/reward_surface_target", self.style.target_radius
            z = z_offset + z_scale * surface.at(*surface.target)
            self.commands += [_mesh(path, sphere_geometry(r), rgb_int(topdown.TARGET)),
                              set_transform(path, pose_matrix(*surface.target, 0.0, z + r))]
        return self

    # -- outputs ---------------------------------------------------------------------------
    def send(self, vis) -> None:
        """Send every command to a live ``meshcat.Visualizer`` (or anything with ``window.send``)."""
        for cmd in self.commands:
            vis.window.send(cmd)

    def html(self, script_src: str | None = None, title: str = "slamnav scene") -> str:
        """The page as a string: the viewer from ``script_src``, or inlined when it is None."""
        return page_html(self.commands, script_src=script_src, title=title)

    def write(self, path, static_dir=None, self_contained: bool = False, title: str = "slamnav scene"):
        """Write the page (see :func:`slamnav.viz.meshcat_html.write_page`); returns its path."""
        return write_page(path, self.commands, static_dir=static_dir, self_contained=self_contained, title=title)

    def png(self, px_per_m: float = 80.0) -> np.ndarray:
        """The top-down OpenCV image (BGR) of what this scene shows: the fallback for readers
        without JavaScript. A replay is drawn at its last frame."""
        robot = _Footprint(*self._robot_size)
        return topdown.draw_scene(self.layout, pose=self._pose, robot=robot, rays=self._rays,
                                  target=self._target, trajectory=self._trajectory, grid=self._grid,
                                  grid_classify=self._grid_classify, px_per_m=px_per_m)


@dataclass(frozen=True)
class _Footprint:
    length: float
    width: float
