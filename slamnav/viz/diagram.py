"""Box-and-arrow diagrams drawn with OpenCV (book chapter 12: slamnav's data flow).

A diagram is data: boxes ``name -> (column, row, label lines)`` on a grid, and arrows
``(from, to, label)``. :data:`SLAMNAV_FLOW` is the package's own data flow (the design notes'
"one direction of data flow"): the simulator produces observations and scans, the SLAM filter
turns scans and odometry into a pose estimate and a map, the rewards read both, the agent
learns from the rewards, and the metrics feed the figures and the book.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from slamnav.viz import plot_draw as draw

__all__ = ["SLAMNAV_FLOW", "flow_diagram"]

#: boxes: name -> (column, row, lines); arrows: (from, to, label)
SLAMNAV_FLOW = {
    "boxes": {
        "layout": (0, 0, ["layout (TOML)", "slamnav.sim.layout"]),
        "world": (1, 0, ["World (pymunk)", "slamnav.sim.world"]),
        "env": (2, 0, ["NavEnv (gymnasium)", "slamnav.sim.env"]),
        "agent": (3, 0, ["DDPG / DQN (torch)", "slamnav.rl"]),
        "slam": (1, 1, ["RBPF: pose, grid", "slamnav.slam"]),
        "rewards": (2, 1, ["rewards eq. 5.6-5.11", "slamnav.rewards"]),
        "train": (3, 1, ["train / evaluate", "slamnav.train"]),
        "metrics": (3, 2, ["metrics, checkpoints", "runs/, results/"]),
        "viz": (2, 2, ["figures, 3-D scenes", "slamnav.viz"]),
        "book": (1, 2, ["notebooks, labs, book", "notebooks/, labs/"]),
    },
    "arrows": [
        ("layout", "world", ""), ("world", "env", "pose, scan"), ("env", "agent", "obs"),
        ("agent", "env", "action"), ("world", "slam", "odometry, dense scan"),
        ("slam", "rewards", "pose, map"), ("env", "rewards", "distance"), ("rewards", "train", "reward"),
        ("agent", "train", ""), ("train", "metrics", ""), ("metrics", "viz", ""), ("viz", "book", ""),
    ],
}

BOX, EDGE, TEXT, ARROW = (250, 244, 235), (150, 110, 60), (30, 30, 30), (90, 90, 90)


def _centre(col, row, cell_w, cell_h, margin):
    return margin + col * cell_w + cell_w / 2, margin + row * cell_h + cell_h / 2


def _edge_point(c, other, half_w, half_h):
    """Where the segment from box centre ``c`` towards ``other`` leaves the box."""
    dx, dy = other[0] - c[0], other[1] - c[1]
    if dx == 0 and dy == 0:
        return c
    t = min(half_w / abs(dx) if dx else math.inf, half_h / abs(dy) if dy else math.inf)
    return c[0] + t * dx, c[1] + t * dy


def flow_diagram(spec: dict = SLAMNAV_FLOW, cell_w: int = 230, cell_h: int = 130, margin: int = 20,
                 text_size: float = 0.45) -> np.ndarray:
    """Render ``spec`` (see :data:`SLAMNAV_FLOW`) as a BGR image. Two arrows between the same
    pair of boxes in opposite directions are drawn side by side."""
    boxes, arrows = spec["boxes"], spec["arrows"]
    for a, b, _ in arrows:
        for n in (a, b):
            if n not in boxes:
                raise ValueError(f"arrow ({a!r} -> {b!r}): no box named {n!r}")
    cols = 1 + max(c for c, _, _ in boxes.values())
    rows = 1 + max(r for _, r, _ in boxes.values())
    img = np.full((rows * cell_h + 2 * margin, cols * cell_w + 2 * margin, 3), 255, np.uint8)
    hw, hh = cell_w * 0.36, cell_h * 0.24
    centre = {n: _centre(c, r, cell_w, cell_h, margin) for n, (c, r, _) in boxes.items()}
    pairs = {(a, b) for a, b, _ in arrows}
    for a, b, label in arrows:
        ca, cb = centre[a], centre[b]
        shift = 8 if (b, a) in pairs else 0
        nx, ny = -(cb[1] - ca[1]), cb[0] - ca[0]
        norm = math.hypot(nx, ny) or 1.0
        off = (shift * nx / norm, shift * ny / norm)
        p0 = _edge_point(ca, cb, hw + 4, hh + 4)
        p1 = _edge_point(cb, ca, hw + 6, hh + 6)
        p0, p1 = (p0[0] + off[0], p0[1] + off[1]), (p1[0] + off[0], p1[1] + off[1])
        cv2.arrowedLine(img, (int(p0[0]), int(p0[1])), (int(p1[0]), int(p1[1])), ARROW, 2, cv2.LINE_AA,
                        tipLength=12 / max(8.0, math.hypot(p1[0] - p0[0], p1[1] - p0[1])))
        if label:
            mx, my = (p0[0] + p1[0]) / 2 + 2.2 * off[0], (p0[1] + p1[1]) / 2 + 2.2 * off[1]
            if abs(p1[0] - p0[0]) < abs(p1[1] - p0[1]):         # vertical: beside the arrow
                draw.put_text(img, label, mx + 8, my, text_size * 0.85, (60, 60, 160), 1, "left", "center")
            else:
                draw.put_text(img, label, mx, my - 4, text_size * 0.85, (60, 60, 160), 1, "center", "bottom")
    for n, (c, r, lines) in boxes.items():
        x, y = centre[n]
        cv2.rectangle(img, (int(x - hw), int(y - hh)), (int(x + hw), int(y + hh)), BOX, -1)
        cv2.rectangle(img, (int(x - hw), int(y - hh)), (int(x + hw), int(y + hh)), EDGE, 2, cv2.LINE_AA)
        for k, line in enumerate(lines):
            dy = (k - (len(lines) - 1) / 2) * 20
            draw.put_text(img, line, x, y + dy, text_size * (1.0 if k == 0 else 0.85),
                          TEXT if k == 0 else (90, 90, 90), 1, "center", "center")
    return img
