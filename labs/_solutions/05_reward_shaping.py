"""Lab 5 -- Reward shaping (thesis §5.2, eq. 5.5-5.11).

A step of the navigation task ends in one of four ways, given to the rewards as flags:
``reached`` (the robot came within d_min of the target), ``crashed`` (it came too close to an
obstacle), ``truncated`` (the step limit T was hit, neither of the above) or none (the episode
goes on). At most one of reached/crashed is true; when both are, ``reached`` wins.

Poses are ``(x, y, theta)`` with theta in radians; targets ``(x, y)``; distances in metres.
Every function returns a Python ``float``. Use numpy and ``math`` only.
"""

from __future__ import annotations

import math

import numpy as np


def _wrap(a):
    """An angle wrapped to [-pi, pi): ``(a + pi) % (2 pi) - pi``."""
    return (a + math.pi) % (2 * math.pi) - math.pi


def r_exp(distance, reached, crashed, truncated, gamma=0.3, r_reached=50.0, r_crashed=-50.0,
          timeout_is_crash=True):
    """The exponential distance reward, eq. 5.6/5.7.

    * ``reached``                                   -> ``r_reached``;
    * else ``crashed``, or ``truncated`` when ``timeout_is_crash`` (eq. 5.7 counts running out
      of steps as an undesirable terminal state s_ts)  -> ``r_crashed``;
    * otherwise (including a truncated step when ``timeout_is_crash`` is False)
      ``1 - exp(gamma * distance)``.
    """
    ### BEGIN SOLUTION
    if reached:
        return float(r_reached)
    if crashed or (truncated and timeout_is_crash):
        return float(r_crashed)
    return 1.0 - math.exp(gamma * distance)
    ### END SOLUTION


def heading_term(pose, target):
    """r_omega of eq. 5.10: ``| wrap(atan2(p_y - g_y, p_x - g_x) - p_theta) |``.

    ``wrap`` maps an angle to [-pi, pi) as ``(a + pi) % (2 pi) - pi``, so the result lies in
    [0, pi]. Note the direction: atan2 of (robot - target) points from the target *to* the
    robot, so the term is pi when the robot faces the target and 0 when it faces away.
    """
    ### BEGIN SOLUTION
    a = math.atan2(pose[1] - target[1], pose[0] - target[0]) - pose[2]
    return abs(_wrap(a))
    ### END SOLUTION


def r_diff(distance, prev_distance, pose, target, reached, crashed, truncated, lambda_g=20.0,
           lambda_w=0.1, heading="error", r_reached=50.0, r_crashed=-50.0, timeout_is_crash=True):
    """The distance-difference reward, eq. 5.8-5.10.

    The terminal cases are those of :func:`r_exp` (same flags, same precedence). Otherwise
    ``lambda_g * (prev_distance - distance) + lambda_w * r_w`` (positive when the step brought
    the robot closer), where ``r_w`` is

    * ``heading == "literal"``: ``heading_term(pose, target)`` (eq. 5.10 as printed, in [0, pi]);
    * ``heading == "error"``:   ``heading_term(pose, target) - pi`` (in [-pi, 0]: minus the
      heading error, without the constant bonus for staying alive).

    Any other ``heading`` raises ``ValueError``.
    """
    ### BEGIN SOLUTION
    if heading not in ("error", "literal"):
        raise ValueError(f"heading must be 'error' or 'literal', got {heading!r}")
    if reached:
        return float(r_reached)
    if crashed or (truncated and timeout_is_crash):
        return float(r_crashed)
    r_w = heading_term(pose, target) - (math.pi if heading == "error" else 0.0)
    return lambda_g * (prev_distance - distance) + lambda_w * r_w
    ### END SOLUTION


def map_certainty(probabilities, mode="geometric"):
    """How sure the map is of itself: the weight of the map term in eq. 5.11.

    ``probabilities`` is the occupancy grid, any shape, values in (0, 1); 0.5 means unknown.
    Each cell's posterior of its most likely state is ``q_i = max(p_i, 1 - p_i)``.

    * ``mode == "literal"``:   the thesis's product over all M cells, ``prod_i q_i``, computed
      as ``exp(sum_i log q_i)`` (it underflows to 0.0 for any real map: see the lab);
    * ``mode == "geometric"``: the geometric mean over the *observed* cells (``p_i != 0.5``),
      ``exp(mean_i log q_i)``; 0.5 when no cell is observed.
    """
    ### BEGIN SOLUTION
    p = np.asarray(probabilities, dtype=np.float64)
    logs = np.log(np.maximum(p, 1.0 - p))
    if mode == "literal":
        return float(math.exp(logs.sum()))
    observed = p != 0.5
    if not observed.any():
        return 0.5
    return float(np.exp(logs[observed].mean()))
    ### END SOLUTION


def map_term(pose, occupied_cells, certainty, weight=1.0, fov=180.0, max_range=2.0):
    """The map-dependent term of eq. 5.11, as a penalty::

        r_map = -weight * certainty * (1/k) * sum_{i in view} exp(-c_i)

    ``occupied_cells`` has shape ``(n, 2)``: the (x, y) centres of the occupied cells. Cell i
    is *in view* when its distance ``c_i = hypot(x_i - x, y_i - y) <= max_range`` and its
    bearing ``|wrap(atan2(y_i - y, x_i - x) - theta)| <= radians(fov) / 2`` (``fov`` in degrees,
    centred on the heading; both bounds inclusive). ``k`` is the number of cells in view;
    the term is 0.0 when k = 0 (or n = 0).
    """
    ### BEGIN SOLUTION
    cells = np.asarray(occupied_cells, dtype=np.float64).reshape(-1, 2)
    if len(cells) == 0:
        return 0.0
    dx, dy = cells[:, 0] - pose[0], cells[:, 1] - pose[1]
    c = np.hypot(dx, dy)
    bearing = _wrap(np.arctan2(dy, dx) - pose[2])
    seen = (c <= max_range) & (np.abs(bearing) <= math.radians(fov) / 2)
    k = int(seen.sum())
    if k == 0:
        return 0.0
    return float(-weight * certainty * np.exp(-c[seen]).sum() / k)
    ### END SOLUTION


def shaped_reward(base, pose, est_pose, occupied_cells, certainty, reached, crashed, truncated,
                  weight=1.0, fov=180.0, max_range=2.0):
    """A base reward (r_exp or r_diff, already computed) plus the map term (eq. 5.11 is "added
    to both rewards").

    On a step that ends the episode (``reached``, ``crashed`` or ``truncated``) the result is
    ``base`` alone: the sparse terminal rewards stay as they are. Otherwise it is
    ``base + map_term(p, occupied_cells, certainty, weight, fov, max_range)`` where ``p`` is
    ``est_pose`` -- the pose the robot believes, in which frame the map lives -- or the true
    ``pose`` when ``est_pose`` is None.
    """
    ### BEGIN SOLUTION
    if reached or crashed or truncated:
        return float(base)
    p = pose if est_pose is None else est_pose
    return float(base) + map_term(p, occupied_cells, certainty, weight, fov, max_range)
    ### END SOLUTION
