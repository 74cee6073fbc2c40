"""Top-down scene rasters with OpenCV: arena, obstacles, robot, lidar rays, target, trajectory,
and optionally an occupancy grid underneath.

Images are BGR ``uint8`` with north (+y) up. :class:`SceneTransform` maps world metres to
pixels, so other drawings (and tests) can find where a world point landed.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

# BGR colours of the scene (Okabe–Ito where a hue is needed).
FLOOR = (245, 245, 245)
WALL = (60, 60, 60)
OBSTACLE = (110, 110, 110)
ROBOT = (178, 114, 0)         # blue
HEADING = (255, 255, 255)
RAY = (0, 159, 230)           # orange
RAY_MISS = (200, 225, 240)
TARGET = (0, 0, 213)          # red
TRAJECTORY = (115, 158, 0)    # green
OCCUPIED, FREE_CELL, UNKNOWN = (40, 40, 40), (250, 250, 250), (200, 190, 180)


class SceneTransform:
    """World (x, y) in metres ↔ pixel (column, row), y up, with a ``margin`` in pixels."""

    def __init__(self, bounds, px_per_m: float = 80.0, margin: int = 6):
        self.bounds, self.scale, self.margin = bounds, float(px_per_m), int(margin)
        xmin, ymin, xmax, ymax = bounds
        self.width = int(round((xmax - xmin) * self.scale)) + 2 * self.margin
        self.height = int(round((ymax - ymin) * self.scale)) + 2 * self.margin

    def px(self, x, y) -> np.ndarray:
        xmin, ymin, xmax, ymax = self.bounds
        col = self.margin + (np.asarray(x) - xmin) * self.scale
        row = self.margin + (ymax - np.asarray(y)) * self.scale
        return np.stack([col, row], axis=-1)

    def ipx(self, x, y) -> np.ndarray:
        return np.round(self.px(x, y)).astype(np.int32)


def draw_grid(img: np.ndarray, tf: SceneTransform, probabilities: np.ndarray,
              occupied: float = 0.65, free: float = 0.35, classify: bool = False) -> None:
    """Paint an occupancy grid (row 0 at ymin) into the arena area: probability as grey
    (black = occupied), or with ``classify`` the three classes occupied / free / unknown."""
    p = np.asarray(probabilities, dtype=np.float64)
    if classify:
        rgb = np.empty(p.shape + (3,), np.uint8)
        rgb[:] = UNKNOWN
        rgb[p > occupied] = OCCUPIED
        rgb[p < free] = FREE_CELL
    else:
        g = np.clip(255 * (1 - p), 0, 255).astype(np.uint8)
        rgb = np.repeat(g[..., None], 3, axis=2)
    rgb = np.ascontiguousarray(rgb[::-1])              # row 0 at the top = ymax
    x0, y0 = tf.ipx(tf.bounds[0], tf.bounds[3])
    x1, y1 = tf.ipx(tf.bounds[2], tf.bounds[1])
    img[y0:y1, x0:x1] = cv2.resize(rgb, (x1 - x0, y1 - y0), interpolation=cv2.INTER_NEAREST)


def robot_polygon(pose, length: float, width: float) -> np.ndarray:
    """Footprint corners (4, 2) of a robot at ``pose`` in world coordinates."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    local = np.array([[-length / 2, -width / 2], [length / 2, -width / 2],
                      [length / 2, width / 2], [-length / 2, width / 2]])
    return local @ np.array([[c, s], [-s, c]]) + np.array([x, y])


def draw_scene(layout, pose=None, robot=None, rays=None, target=None, trajectory=None,
               grid=None, grid_classify: bool = False, px_per_m: float = 80.0,
               waypoints=None, img: np.ndarray | None = None) -> np.ndarray:
    """Draw ``layout`` top-down and return the BGR image.

    ``rays`` = (ranges, angles, max_range) in the robot frame (``inf`` = no return, drawn faint
    to max range); ``trajectory`` a sequence of (x, y); ``grid`` a probability map (row 0 at
    ymin) painted under the geometry; ``waypoints`` numbered circles.
    """
    tf = SceneTransform(layout.bounds, px_per_m)
    if img is None:
        img = np.full((tf.height, tf.width, 3), FLOOR, np.uint8)
    if grid is not None:
        draw_grid(img, tf, grid, classify=grid_classify)
    xmin, ymin, xmax, ymax = layout.bounds
    cv2.rectangle(img, tuple(tf.ipx(xmin, ymax)), tuple(tf.ipx(xmax, ymin)), WALL, 2)
    for b in layout.boxes:
        c = b.corners()
        pts = tf.ipx(c[:, 0], c[:, 1])
        if grid is None:
            cv2.fillPoly(img, [pts], OBSTACLE, cv2.LINE_AA)
        else:
            cv2.polylines(img, [pts], True, OBSTACLE, 1, cv2.LINE_AA)
    for cyl in layout.cylinders:
        ctr = tuple(tf.ipx(*cyl.center))
        r = int(round(cyl.radius * tf.scale))
        cv2.circle(img, ctr, r, OBSTACLE, -1 if grid is None else 1, cv2.LINE_AA)
    if trajectory is not None and len(trajectory) > 1:
        tr = np.asarray(trajectory, dtype=np.float64)
        cv2.polylines(img, [tf.ipx(tr[:, 0], tr[:, 1])], False, TRAJECTORY, 2, cv2.LINE_AA)
    if waypoints is not None:
        for k, (wx, wy) in enumerate(waypoints):
            ctr = tuple(tf.ipx(wx, wy))
            cv2.circle(img, ctr, max(3, int(0.08 * tf.scale)), TARGET, 1, cv2.LINE_AA)
            cv2.putText(img, str(k + 1), (ctr[0] + 6, ctr[1] - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.4,
                        TARGET, 1, cv2.LINE_AA)
    if target is not None:
        ctr = tuple(tf.ipx(*target[:2]))
        cv2.circle(img, ctr, max(3, int(0.1 * tf.scale)), TARGET, -1, cv2.LINE_AA)
        cv2.circle(img, ctr, max(2, int(0.05 * tf.scale)), (255, 255, 255), -1, cv2.LINE_AA)
    if pose is not None:
        x, y, th = pose
        if rays is not None:
            ranges, angles, max_range = rays
            o = tuple(tf.ipx(x, y))
            for r, a in zip(ranges, angles):
                hit = np.isfinite(r)
                rr = r if hit else max_range
                e = tuple(tf.ipx(x + rr * math.cos(th + a), y + rr * math.sin(th + a)))
                cv2.line(img, o, e, RAY if hit else RAY_MISS, 1, cv2.LINE_AA)
                if hit:
                    cv2.circle(img, e, 2, RAY, -1, cv2.LINE_AA)
        length, width = (robot.length, robot.width) if robot is not None else (0.24, 0.20)
        poly = robot_polygon(pose, length, width)
        cv2.fillPoly(img, [tf.ipx(poly[:, 0], poly[:, 1])], ROBOT, cv2.LINE_AA)
        tip = tf.ipx(x + 0.6 * length * math.cos(th), y + 0.6 * length * math.sin(th))
        cv2.line(img, tuple(tf.ipx(x, y)), tuple(tip), HEADING, 2, cv2.LINE_AA)
    return img
