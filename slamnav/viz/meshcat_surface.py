"""The reward surface of thesis Figs. 6.3–6.5: the dense reward over the arena's positions for
one fixed target, as numbers (:func:`reward_surface`), as a height-coloured 3-D mesh
(:func:`surface_commands`, for :class:`slamnav.viz.meshcat_scene.Scene`) and as a flat
colour image (:func:`surface_png`, the fallback).

At each grid position p = (x, y) with distance d = ‖p − g‖ to the target g::

    R(p) = r_dense(d)  +  r_map(p, θ)          (the second term only with a map term)

where r_dense is the reward's non-terminal case — for :class:`slamnav.rewards.ExpDistanceReward`
``1 − e^{γ d}`` (eq. 5.6), Fig. 6.3 — and r_map is :class:`slamnav.rewards.MapTerm` (eq. 5.11)
read from a :class:`slamnav.rewards.RewardMap` (Fig. 6.4, and 6.5 on Env-2). The terminal rewards
(reached / crashed) are left out, as in the thesis's figures: they are spikes, not a manifold.
The very callables the environment uses are evaluated, so the surface is what training sees.

The map term looks through the lidar's field of view, so it depends on the heading θ; a surface
over positions has none. ``heading=None`` (default) evaluates the term with a 360° field of
view (every known occupied cell within range counts, whichever way the robot faces);
``heading="target"`` faces the target from every position; a number fixes θ.
The thesis notes r_diff (eq. 5.8) has no such surface, as it depends on the previous step too.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import cv2
import numpy as np

from slamnav.rewards import ExpDistanceReward, RewardInput
from slamnav.viz.meshcat_commands import Command, buffer_geometry, material, set_object, three_object


@dataclass(frozen=True)
class RewardSurface:
    """Reward ``values`` (ny, nx) at grid points ``xs`` (nx,) × ``ys`` (ny,), row 0 at ymin."""

    xs: np.ndarray
    ys: np.ndarray
    values: np.ndarray
    target: tuple[float, float]

    def at(self, x: float, y: float) -> float:
        """The value at the grid point nearest (x, y)."""
        return float(self.values[int(np.argmin(np.abs(self.ys - y))), int(np.argmin(np.abs(self.xs - x)))])


def reward_surface(bounds, target, reward=None, resolution: float = 0.1, map_term=None,
                   reward_map=None, heading: float | str | None = None) -> RewardSurface:
    """Evaluate R(p) (module docstring) on a grid of spacing ``resolution`` that includes the
    corners of ``bounds`` (a (xmin, ymin, xmax, ymax) tuple or a layout). ``reward`` defaults to
    :class:`~slamnav.rewards.ExpDistanceReward`; ``map_term`` needs ``reward_map``."""
    bounds = tuple(getattr(bounds, "bounds", bounds))
    if not (isinstance(resolution, (int, float)) and resolution > 0):
        raise ValueError(f"reward surface field 'resolution' must be a positive number, got {resolution!r}")
    if map_term is not None and reward_map is None:
        raise ValueError("a map term needs the RewardMap it reads (reward_map=...)")
    if not (heading is None or heading == "target" or isinstance(heading, (int, float))):
        raise ValueError(f"heading must be None, 'target' or an angle in radians, got {heading!r}")
    reward = reward if reward is not None else ExpDistanceReward()
    if map_term is not None and heading is None:
        map_term = dataclasses.replace(map_term, fov=360.0)
    xmin, ymin, xmax, ymax = bounds
    xs = xmin + resolution * np.arange(int(round((xmax - xmin) / resolution)) + 1)
    ys = ymin + resolution * np.arange(int(round((ymax - ymin) / resolution)) + 1)
    gx, gy = float(target[0]), float(target[1])
    values = np.empty((len(ys), len(xs)))
    no_action = np.zeros(2)
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            th = math.atan2(gy - y, gx - x) if heading == "target" else float(heading or 0.0)
            pose = np.array([x, y, th])
            d = math.hypot(gx - x, gy - y)
            r = reward(RewardInput(d, d, pose, (gx, gy), no_action, False, False, False))
            if map_term is not None:
                r += map_term(pose, reward_map)
            values[i, j] = r
    return RewardSurface(xs, ys, values, (gx, gy))


def surface_colors(values: np.ndarray, colormap: int = cv2.COLORMAP_VIRIDIS) -> np.ndarray:
    """RGB in [0, 1] per value, lowest value → the colormap's start, highest → its end."""
    v = np.asarray(values, dtype=np.float64)
    span = float(v.max() - v.min())
    u8 = np.round(255 * (v - v.min()) / span if span > 0 else np.zeros_like(v)).astype(np.uint8)
    bgr = cv2.applyColorMap(u8.reshape(-1, 1), colormap).reshape(v.shape + (3,))
    return bgr[..., ::-1] / 255.0


def surface_mesh(surface: RewardSurface, z_scale: float = 1.0, z_offset: float = 0.0):
    """Vertices (ny·nx, 3) with height ``z_offset + z_scale · R`` (vertex k = row i, column j at
    k = i·nx + j), two counter-clockwise triangles per grid cell, and per-vertex colours."""
    ny, nx = surface.values.shape
    gx, gy = np.meshgrid(surface.xs, surface.ys)
    vertices = np.column_stack([gx.ravel(), gy.ravel(), z_offset + z_scale * surface.values.ravel()])
    k = (np.arange(ny - 1)[:, None] * nx + np.arange(nx - 1)[None, :]).ravel()
    faces = np.concatenate([np.stack([k, k + 1, k + nx + 1], 1), np.stack([k, k + nx + 1, k + nx], 1)])
    return vertices, faces, surface_colors(surface.values).reshape(-1, 3)


def surface_commands(surface: RewardSurface, path: str = "/meshcat/reward_surface", z_scale: float = 1.0,
                     z_offset: float = 0.0) -> list[Command]:
    """The surface as one lit triangle mesh coloured by height (viridis: dark = low reward)."""
    vertices, faces, colors = surface_mesh(surface, z_scale, z_offset)
    geometry = buffer_geometry(vertices, colors, faces)
    return [set_object(path, three_object(path, "Mesh", geometry, material(vertex_colors=True)))]


def surface_png(surface: RewardSurface, px_per_cell: int = 4) -> np.ndarray:
    """The surface as a flat BGR image (north up), the fallback where 3-D is unavailable."""
    rgb = surface_colors(surface.values)[::-1]
    img = np.ascontiguousarray(np.round(255 * rgb[..., ::-1]).astype(np.uint8))
    return cv2.resize(img, None, fx=px_per_cell, fy=px_per_cell, interpolation=cv2.INTER_NEAREST)
