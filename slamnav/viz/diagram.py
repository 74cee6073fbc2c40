"""Box-and-arrow diagrams drawn with OpenCV (slamnav's data flow, in the book's appendix "How
slamnav is built").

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

__all__ = ["SLAMNAV_FLOW", "SYSTEM_DIAGRAMS", "flow_diagram", "agent_environment_loop", "actor_critic_architecture",
           "slam_training_pipeline", "sim_to_real_iteration"]

#: boxes: name -> (column, row, lines); arrows: (from, to, label[, side]), where side places the
#: label of a vertical arrow ("left" or "right" of it; default "right") or of any other arrow
#: ("above", the default, or "below" its middle, on the side of the line away from it)
SLAMNAV_FLOW = {
    "boxes": {
        "layout": (0, 0, ["layout (TOML)", "slamnav.sim.layout"]),
        "world": (1, 0, ["World (pymunk)", "slamnav.sim.world"]),
        "env": (1, 1, ["NavEnv (gymnasium)", "slamnav.sim.env"]),
        "slam": (2, 1, ["RBPF: pose, grid", "slamnav.slam"]),
        "agent": (1, 2, ["DDPG / DQN (torch)", "slamnav.rl"]),
        "rewards": (2, 2, ["rewards eq. 5.6-5.11", "slamnav.rewards"]),
        "train": (2, 3, ["train / evaluate", "slamnav.train"]),
        "metrics": (1, 3, ["metrics, checkpoints", "runs/, results/"]),
        "viz": (0, 3, ["figures, 3-D scenes", "slamnav.viz"]),
        "book": (0, 2, ["notebooks, labs, book", "notebooks/, labs/"]),
    },
    "arrows": [
        ("layout", "world", ""), ("world", "env", "pose, scan", "left"),
        ("env", "agent", "obs", "left"), ("agent", "env", "action", "right"),
        ("world", "slam", "odometry, dense scan", "above"), ("slam", "rewards", "pose, map", "right"),
        ("env", "rewards", "distance", "above"), ("rewards", "train", "reward", "right"),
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


def flow_diagram(spec: dict = SLAMNAV_FLOW, cell_w: int | None = None, cell_h: int = 104, margin: int = 16,
                 text_size: float | None = None) -> np.ndarray:
    """Render ``spec`` (see :data:`SLAMNAV_FLOW`) as a BGR image, drawn for the book's text
    column: ``cell_w`` defaults to what fits the columns in :data:`WIDTH` pixels, and every
    label is at least 12 px high (``text_size``: the first line of a box, default
    :data:`LABEL`; second lines and arrow labels use :data:`SMALL`). Two arrows between the same
    pair of boxes in opposite directions are drawn side by side."""
    boxes, arrows = spec["boxes"], spec["arrows"]
    for a, b, *_ in arrows:
        for n in (a, b):
            if n not in boxes:
                raise ValueError(f"arrow ({a!r} -> {b!r}): no box named {n!r}")
    cols = 1 + max(c for c, _, _ in boxes.values())
    rows = 1 + max(r for _, r, _ in boxes.values())
    if cell_w is None:
        cell_w = (WIDTH - 2 * margin) // cols
    first, small = text_size or LABEL, SMALL
    img = np.full((rows * cell_h + 2 * margin, cols * cell_w + 2 * margin, 3), 255, np.uint8)
    hw, hh = cell_w * 0.40, cell_h * 0.27
    centre = {n: _centre(c, r, cell_w, cell_h, margin) for n, (c, r, _) in boxes.items()}
    pairs = {(a, b) for a, b, *_ in arrows}
    for a, b, label, *side in arrows:
        ca, cb = centre[a], centre[b]
        shift = 8 if (b, a) in pairs else 0
        nx, ny = -(cb[1] - ca[1]), cb[0] - ca[0]
        norm = math.hypot(nx, ny) or 1.0
        off = (shift * nx / norm, shift * ny / norm)
        p0 = _edge_point(ca, cb, hw + 4, hh + 4)
        p1 = _edge_point(cb, ca, hw + 6, hh + 6)
        p0, p1 = (p0[0] + off[0], p0[1] + off[1]), (p1[0] + off[0], p1[1] + off[1])
        cv2.arrowedLine(img, (int(p0[0]), int(p0[1])), (int(p1[0]), int(p1[1])), ARROW, 2, cv2.LINE_AA,
                        tipLength=10 / max(8.0, math.hypot(p1[0] - p0[0], p1[1] - p0[1])))
        if label:
            side = side[0] if side else None
            mx, my = (p0[0] + p1[0]) / 2, (p0[1] + p1[1]) / 2
            if abs(p1[0] - p0[0]) < abs(p1[1] - p0[1]):         # vertical: beside the arrow
                if side == "left":
                    draw.put_text(img, label, mx - 8, my, small, LABEL_COLOR, 1, "right", "center")
                else:
                    draw.put_text(img, label, mx + 8, my, small, LABEL_COLOR, 1, "left", "center")
            else:                                               # above or below its middle, clear of the line
                below = side == "below"
                slope = (p1[1] - p0[1]) / (p1[0] - p0[0])
                ha = "center" if abs(slope) < 0.2 else ("left" if (slope > 0) != below else "right")
                dx = {"center": 0, "left": 4, "right": -4}[ha]
                draw.put_text(img, label, mx + dx, my + (6 if below else -6), small, LABEL_COLOR, 1, ha,
                              "top" if below else "bottom")
    for n, (c, r, lines) in boxes.items():
        x, y = centre[n]
        cv2.rectangle(img, (int(x - hw), int(y - hh)), (int(x + hw), int(y + hh)), BOX, -1)
        cv2.rectangle(img, (int(x - hw), int(y - hh)), (int(x + hw), int(y + hh)), EDGE, 2, cv2.LINE_AA)
        for k, line in enumerate(lines):
            dy = (k - (len(lines) - 1) / 2) * 20
            draw.put_text(img, line, x, y + dy, first if k == 0 else small,
                          TEXT if k == 0 else (90, 90, 90), 1, "center", "center")
    return img


# -- the book's system diagrams ------------------------------------------------------------
# Each is drawn for the book's 688-px text column (WIDTH wide, shown 1:1), with labels at
# least 12 px high (OpenCV's Hershey font: scale 0.5 is 14 px above the baseline, 0.45 is 12).

WIDTH = 680
LABEL, SMALL = 0.5, 0.45
FILL = {"agent": (235, 244, 250), "env": (232, 246, 235), "slam": (240, 236, 250), "reward": (225, 240, 252),
        "plain": BOX}
EDGES = {"agent": (160, 110, 50), "env": (70, 140, 60), "slam": (140, 80, 120), "reward": (40, 120, 200),
         "plain": EDGE}
LABEL_COLOR = (60, 60, 160)
JOIN = (0, 150, 240)              # the action entering the critic


def _canvas(height: int) -> np.ndarray:
    return np.full((height, WIDTH, 3), 255, np.uint8)


def _box(img, x0, y0, x1, y1, lines, kind="plain", bold_first=True) -> dict:
    """A filled box with centred lines of text; returns its geometry (for arrows)."""
    cv2.rectangle(img, (int(x0), int(y0)), (int(x1), int(y1)), FILL[kind], -1)
    cv2.rectangle(img, (int(x0), int(y0)), (int(x1), int(y1)), EDGES[kind], 2, cv2.LINE_AA)
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    step = 20
    for k, line in enumerate(lines):
        dy = (k - (len(lines) - 1) / 2) * step
        first = k == 0 and bold_first
        draw.put_text(img, line, cx, cy + dy, LABEL if first else SMALL, TEXT if first else (80, 80, 80),
                      2 if first else 1, "center", "center")
    return {"x0": x0, "y0": y0, "x1": x1, "y1": y1, "cx": cx, "cy": cy}


def _arrow(img, pts, color=ARROW, width=2) -> None:
    """A polyline through ``pts`` with an arrow head at its end."""
    pts = [(int(round(x)), int(round(y))) for x, y in pts]
    for a, b in zip(pts[:-2], pts[1:-1]):
        cv2.line(img, a, b, color, width, cv2.LINE_AA)
    a, b = pts[-2], pts[-1]
    length = max(8.0, math.hypot(b[0] - a[0], b[1] - a[1]))
    cv2.arrowedLine(img, a, b, color, width, cv2.LINE_AA, tipLength=11 / length)


def _label(img, s, x, y, ha="center", va="center", size=SMALL, color=LABEL_COLOR) -> None:
    draw.put_text(img, s, x, y, size, color, 1, ha, va)


def touches_edge(img: np.ndarray, margin: int = 3) -> bool:
    """True when something drawn reaches the image's outer ``margin`` pixels (text cut off)."""
    edge = np.concatenate([img[:margin].reshape(-1, 3), img[-margin:].reshape(-1, 3),
                           img[:, :margin].reshape(-1, 3), img[:, -margin:].reshape(-1, 3)])
    return bool((edge < 250).any())


def agent_environment_loop() -> np.ndarray:
    """The reinforcement-learning loop of chapter 2 for the robot: the agent (the DDPG actor)
    sends an action, the environment (simulator and task) answers with the next state and a
    reward."""
    img = _canvas(270)
    agent = _box(img, 200, 18, 480, 88, ["Agent", "policy: state -> action"], "agent")
    env = _box(img, 200, 170, 480, 240, ["Environment", "robot, arena, lidar, target"], "env")
    _arrow(img, [(agent["x1"], agent["cy"]), (560, agent["cy"]), (560, env["cy"]), (env["x1"], env["cy"])])
    _label(img, "action a_t", 572, 118, "left")
    _label(img, "(v, omega)", 572, 140, "left")
    _arrow(img, [(env["x0"], env["cy"]), (140, env["cy"]), (140, agent["cy"]), (agent["x0"], agent["cy"])])
    _label(img, "state s_t+1", 128, 118, "right")
    _label(img, "reward r_t+1", 128, 140, "right")
    _label(img, "one step: 0.2 s of robot time", WIDTH / 2, 258, color=(90, 90, 90))
    return img


def _network_row(img, xs, top, w, output, role):
    """One network drawn left to right: the 14-D state, three 512-unit ReLU layers, ``output``;
    arrows between consecutive boxes. Returns the boxes."""
    labels = [["state s", "14 inputs"], ["512", "ReLU"], ["512", "ReLU"], ["512", "ReLU"], output]
    boxes = [_box(img, x, top, x + w, top + 70, lab, "env" if k == 0 else role)
             for k, (x, lab) in enumerate(zip(xs, labels))]
    for a, b in zip(boxes[:-1], boxes[1:]):
        _arrow(img, [(a["x1"], a["cy"]), (b["x0"], b["cy"])])
    return boxes


def actor_critic_architecture() -> np.ndarray:
    """The thesis's networks (§5.1): the actor maps the 14-D state through three 512-unit ReLU
    layers to (v, w); the critic takes the state, and the action joins at its second layer."""
    img = _canvas(330)
    w, gap, top = 104, 22, 40
    xs = [12 + i * (w + gap) for i in range(5)]
    _label(img, "Actor  pi(s)", xs[0], 18, "left", size=LABEL, color=TEXT)
    actor = _network_row(img, xs, top, w, ["action a", "v, omega"], "agent")
    _label(img, "v = 0.25 sigmoid(.) m/s, omega = tanh(.) rad/s", xs[1], top + 90, "left", color=(90, 90, 90))
    ctop = 200
    _label(img, "Critic  Q(s, a)", xs[0], ctop - 22, "left", size=LABEL, color=TEXT)
    critic = _network_row(img, xs, ctop, w, ["Q(s, a)", "1, linear"], "reward")
    # the action enters the critic's second layer
    mid = (actor[4]["cy"] + critic[2]["cy"]) / 2
    _arrow(img, [(actor[4]["cx"], actor[4]["y1"]), (actor[4]["cx"], mid + 10), (critic[2]["cx"] - 30, mid + 10),
                 (critic[2]["cx"] - 30, critic[2]["y0"])], color=JOIN)
    _label(img, "a joins the critic at its second layer", critic[2]["cx"] - 22, mid - 6, "left", color=JOIN)
    _label(img, "the critic's gradient with respect to a trains the actor (eq. 3.12)", WIDTH / 2, 312,
           color=(90, 90, 90))
    return img


def slam_training_pipeline() -> np.ndarray:
    """One training step of the thesis's method: the simulator's odometry and dense scan feed
    the RBPF; its map and pose give the map term (eq. 5.11), which joins the distance reward;
    DDPG learns from the sum, and its action drives the robot."""
    img = _canvas(330)
    env = _box(img, 12, 20, 222, 100, ["Environment", "simulator + task"], "env")
    agent = _box(img, 458, 20, 668, 100, ["DDPG", "actor, critic, replay"], "agent")
    slam = _box(img, 12, 215, 222, 295, ["RBPF SLAM", "a map per particle"], "slam")
    mapterm = _box(img, 262, 215, 418, 295, ["map term", "eq. 5.11"], "reward")
    reward = _box(img, 458, 215, 668, 295, ["reward r_t", "distance + map"], "reward")
    _arrow(img, [(env["x1"], env["cy"] - 14), (agent["x0"], agent["cy"] - 14)])
    _label(img, "state s_t: 10 beams, target", (env["x1"] + agent["x0"]) / 2, env["cy"] - 26)
    _arrow(img, [(agent["x0"], agent["cy"] + 14), (env["x1"], env["cy"] + 14)])
    _label(img, "action a_t", (env["x1"] + agent["x0"]) / 2, env["cy"] + 30)
    _arrow(img, [(env["cx"], env["y1"]), (env["cx"], slam["y0"])])
    _label(img, "odometry,", env["cx"] + 10, 138, "left")
    _label(img, "180-beam scan", env["cx"] + 10, 158, "left")
    _arrow(img, [(slam["x1"], slam["cy"]), (mapterm["x0"], mapterm["cy"])])
    _label(img, "map, pose", (slam["x1"] + mapterm["x0"]) / 2 + 8, slam["y0"] - 14)
    _arrow(img, [(mapterm["x1"], mapterm["cy"]), (reward["x0"], reward["cy"])])
    _arrow(img, [(env["x1"] - 22, env["y1"]), (env["x1"] - 22, 180), (reward["cx"] - 45, 180),
                 (reward["cx"] - 45, reward["y0"])])
    _label(img, "distance d_t, crash", (env["x1"] + reward["cx"]) / 2 - 20, 166)
    _arrow(img, [(reward["cx"] + 20, reward["y0"]), (reward["cx"] + 20, agent["y1"])])
    _label(img, "r_t", reward["cx"] + 30, 150, "left")
    _label(img, "the map the robot builds while it learns shapes the reward it learns from",
           WIDTH / 2, 316, color=(90, 90, 90))
    return img


def sim_to_real_iteration() -> np.ndarray:
    """Algorithm 9: train in simulation, run on the (here: simulated) real robot, replay the same
    states and actions in the simulator, fit the difference model to the gap, fine-tune in the
    corrected simulator starting from the previous policy, and run again."""
    img = _canvas(300)
    w, h = 200, 76
    c = [12, 240, 468]
    r = [24, 186]
    start = _box(img, c[0], r[0], c[0] + w, r[0] + h, ["train policy 0", "in the simulator"], "env")
    real = _box(img, c[1], r[0], c[1] + w, r[0] + h, ["run policy j", "on the real robot"], "agent")
    replay = _box(img, c[2], r[0], c[2] + w, r[0] + h, ["replay its (s, a)", "in the simulator"], "env")
    fit = _box(img, c[2], r[1], c[2] + w, r[1] + h, ["fit D(s, a)", "s_real - s_sim"], "reward")
    tune = _box(img, c[1], r[1], c[1] + w, r[1] + h, ["fine-tune policy", "in simulator + D"], "agent")
    _arrow(img, [(start["x1"], start["cy"]), (real["x0"], real["cy"])])
    _arrow(img, [(real["x1"], real["cy"]), (replay["x0"], replay["cy"])])
    _arrow(img, [(replay["cx"], replay["y1"]), (fit["cx"], fit["y0"])])
    _label(img, "next states:", replay["cx"] + 10, 128, "left")
    _label(img, "real and sim", replay["cx"] + 10, 148, "left")
    _arrow(img, [(fit["x0"], fit["cy"]), (tune["x1"], tune["cy"])])
    _arrow(img, [(tune["cx"], tune["y0"]), (real["cx"], real["y1"])])
    _label(img, "j <- j + 1", tune["cx"] - 10, 138, "right")
    _label(img, "weights start", c[0] + w / 2, r[1] + 24, color=(90, 90, 90))
    _label(img, "from policy j", c[0] + w / 2, r[1] + 46, color=(90, 90, 90))
    _arrow(img, [(c[0] + w / 2 + 70, r[1] + 36), (tune["x0"], tune["cy"])], color=(150, 150, 150), width=1)
    _label(img, "the real robot only drives; all training happens in the simulator", WIDTH / 2, 286,
           color=(90, 90, 90))
    return img


#: The book's system diagrams by name (book/intro.md draws the first four, the appendix "How
#: slamnav is built" the data flow; tests/test_viz_diagram.py checks them all).
SYSTEM_DIAGRAMS = {
    "agent-environment loop": agent_environment_loop,
    "actor-critic architecture": actor_critic_architecture,
    "SLAM in the training loop": slam_training_pipeline,
    "sim-to-real iteration": sim_to_real_iteration,
    "slamnav data flow": flow_diagram,
}
