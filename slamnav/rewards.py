"""Reward functions of the navigation task (thesis §5.2), composable.

A reward is any callable ``reward(step: RewardInput) -> float``; :class:`slamnav.sim.NavEnv`
takes one as its ``reward_fn``. The thesis's four variants of experiment 2 are compositions:

=====================  ==============================================================
``exp``                :class:`ExpDistanceReward` (eq. 5.6/5.7)
``diff``               :class:`DiffDistanceReward` (eq. 5.8–5.10)
``exp`` + map term     ``ShapedReward(ExpDistanceReward(), MapTerm(), reward_map)``
``diff`` + map term    ``ShapedReward(DiffDistanceReward(), MapTerm(), reward_map)``
=====================  ==============================================================

:func:`make_reward` builds them from a name and a flag, so configs choose a variant, not code.

The map term (eq. 5.11) reads a :class:`RewardMap`: a snapshot of the SLAM occupancy grid
that the SLAM-in-the-loop wrapper refreshes when the map has changed enough. Its certainty
factor is the crux: the thesis weights the term by the map posterior ∏_i p(m_i | z, x) over
all M cells. Taken literally, that product is 0.0 in floating point for any real map
(0.9^240000 at 1 cm): the term would vanish. We keep the literal form, computed in log space
(:meth:`RewardMap.log_posterior`, ``certainty="literal"`` exponentiates it and so underflows,
which the book demonstrates), and use a usable certainty by default: the geometric mean of the
per-cell posteriors max(p, 1 − p) over the *observed* cells, i.e. exp(mean log max(p, 1 − p)),
which is 0.5 for a map of coin flips and tends to 1 as the map becomes sure of itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slamnav.sim.reward_input import RewardInput  # noqa: F401  (what a reward reads; defined by the env)
from slamnav.validation import between, build, check, choose, finite, gt, one_of


def _terminal(s: RewardInput, r_reached: float, r_crashed: float, timeout_is_crash: bool):
    """The sparse cases shared by eq. 5.7 and 5.9; None when the step is not terminal."""
    if s.reached:
        return r_reached
    if s.crashed or (s.truncated and timeout_is_crash):
        return r_crashed
    return None


@dataclass(frozen=True)
class ExpDistanceReward:
    """r_exp, thesis eq. 5.6/5.7::

        r = r_reached        if d < d_min (reached),
            r_crashed        if the state is an undesirable terminal one s_ts (a crash; and, as
                             eq. 5.7 says, the step limit — when ``timeout_is_crash``),
            1 − e^{γ d}      otherwise.

    With γ > 0 the dense part is ≤ 0 and falls off exponentially with the distance d.
    The thesis gives no values for γ, r_reached, r_crashed; ours are documented defaults:
    γ = 0.3 makes the dense penalty −0.35 at 1 m and −7.7 at the arena's 7.2 m diagonal, well
    inside the terminal rewards ±50.
    """

    gamma: float = 0.3
    r_reached: float = 50.0
    r_crashed: float = -50.0
    timeout_is_crash: bool = True

    def __post_init__(self):
        check(self)

    def __call__(self, s: RewardInput) -> float:
        t = _terminal(s, self.r_reached, self.r_crashed, self.timeout_is_crash)
        return t if t is not None else 1.0 - math.exp(self.gamma * s.distance)


def heading_term(pose, target) -> float:
    """r_ω of eq. 5.10: ‖atan2(p_y − g_y, p_x − g_x) − p_θ‖₁, the angle wrapped to [−π, π).

    atan2(p − g) is the direction from the target *to* the robot, so the term is π when the
    robot faces the target and 0 when it faces straight away: it equals π − |heading error|,
    a reward for pointing at the target when λ_ω > 0.
    """
    a = math.atan2(pose[1] - target[1], pose[0] - target[0]) - pose[2]
    return abs((a + math.pi) % (2 * math.pi) - math.pi)


@dataclass(frozen=True)
class DiffDistanceReward:
    """r_diff, thesis eq. 5.8–5.10::

        r = r_reached / r_crashed                          (terminal cases as in eq. 5.7),
            λ_g (d_{t−1} − d_t) + λ_ω r_ω                   otherwise,

    positive when the step brought the robot closer. With the 0.2 s control period a full-speed
    step moves 0.05 m, so λ_g = 20 gives at most ±1 per step (our defaults; the thesis gives none).

    ``heading`` chooses r_ω. ``"literal"`` is eq. 5.10 as printed, π − |heading error| ∈ [0, π]:
    a bonus that is positive even when the robot stands still facing the target. In an episodic
    task that constant part is a reward for surviving, and it teaches the robot to stall: our
    r_diff runs with it (λ_ω = 0.1) reached 0–6 % of their targets in 300 episodes, mostly by
    timing out. The default ``"error"`` is the same term minus the constant π,
    r_ω = −|heading error| ∈ [−π, 0]: the same gradient towards facing the target, no bonus for
    staying alive.
    """

    lambda_g: float = 20.0
    lambda_w: float = 0.1
    r_reached: float = 50.0
    r_crashed: float = -50.0
    timeout_is_crash: bool = True
    heading: str = "error"

    def __post_init__(self):
        check(self, heading=one_of("error", "literal"))

    def __call__(self, s: RewardInput) -> float:
        t = _terminal(s, self.r_reached, self.r_crashed, self.timeout_is_crash)
        if t is not None:
            return t
        r_w = heading_term(s.pose, s.target) - (math.pi if self.heading == "error" else 0.0)
        return self.lambda_g * (s.prev_distance - s.distance) + self.lambda_w * r_w


class RewardMap:
    """The occupancy grid the reward reads: a snapshot refreshed by the SLAM wrapper.

    Holds the centres of the *occupied* cells (p > ``occupied``, thesis §6.1: 0.65) and the two
    certainty measures of the map. ``probabilities`` follow the SLAM convention: row 0 at ymin,
    cell (i, j) centred at (xmin + (j + ½)·res, ymin + (i + ½)·res).
    """

    def __init__(self, bounds, resolution: float, occupied: float = 0.65):
        self.bounds, self.resolution, self.occupied = tuple(bounds), float(resolution), float(occupied)
        self.cells = np.zeros((0, 2))
        self.geometric_certainty = 0.5
        self.log_posterior = 0.0
        self.refreshes = 0

    def refresh(self, probabilities: np.ndarray) -> None:
        """Rebuild from a map's occupancy probabilities (ny, nx)."""
        p = np.asarray(probabilities, dtype=np.float64)
        occupied = np.argwhere(p > self.occupied)                   # (row, column), raster order
        logs = np.log(np.maximum(p, 1.0 - p))
        observed = p != 0.5
        self.set_summary(occupied, float(logs.sum()), float(logs[observed].sum()), int(observed.sum()))

    def set_summary(self, occupied_cells, log_sure_sum: float, observed_log_sure_sum: float,
                    n_observed: int) -> None:
        """Rebuild from what :meth:`refresh` computes of the probabilities: the (row, column)
        of every occupied cell, Σ log max(p_i, 1 − p_i) over every cell (the log of eq. 5.11's
        product) and over the observed cells (p ≠ ½), and their number. The SLAM wrapper passes
        these from one compiled pass over the fast engine's map
        (:meth:`slamnav.slam.grid.OccupancyMaps.summary`)."""
        ij = np.asarray(occupied_cells).reshape(-1, 2)
        xmin, ymin = self.bounds[:2]
        self.cells = np.stack([xmin + (ij[:, 1] + 0.5) * self.resolution,
                               ymin + (ij[:, 0] + 0.5) * self.resolution], axis=1)
        self.log_posterior = float(log_sure_sum)                    # log ∏_i max(p_i, 1 − p_i)
        self.geometric_certainty = math.exp(observed_log_sure_sum / n_observed) if n_observed else 0.5
        self.refreshes += 1

    def certainty(self, mode: str) -> float:
        """``"geometric"`` (default: usable) or ``"literal"`` (exp of the log posterior: 0.0
        for any real map, by underflow)."""
        if mode == "literal":
            return math.exp(self.log_posterior)
        return self.geometric_certainty


@dataclass(frozen=True)
class MapTerm:
    """The map-dependent term, thesis eq. 5.11, entering as a penalty::

        r_map = −λ_m · certainty · (1/k) Σ_{i=1..k} e^{−c_i}

    over the k occupied cells inside the lidar's field of view (``fov`` degrees centred on the
    heading) and range (``max_range``), c_i being the distance from the robot to cell i; 0 when
    no occupied cell is in view. The mean of e^{−c} lies in (0, 1], so |r_map| ≤ λ_m and it grows
    as the robot nears what the map knows to be an obstacle. The thesis calls the term a
    negative dense reward; its sign is ours to make explicit (λ_m > 0 is a penalty).
    """

    weight: float = 1.0
    fov: float = 180.0
    max_range: float = 2.0
    certainty: str = "geometric"

    def __post_init__(self):
        check(self, weight=finite(), fov=between(0, 360, lo_open=True), max_range=gt(0),
              certainty=one_of("geometric", "literal"))

    def __call__(self, pose, reward_map: RewardMap) -> float:
        cells = reward_map.cells
        if len(cells) == 0:
            return 0.0
        dx, dy = cells[:, 0] - pose[0], cells[:, 1] - pose[1]
        c = np.hypot(dx, dy)
        near = np.flatnonzero(c <= self.max_range)          # the bearing only where it can count
        bearing = (np.arctan2(dy[near], dx[near]) - pose[2] + math.pi) % (2 * math.pi) - math.pi
        seen = near[np.abs(bearing) <= math.radians(self.fov) / 2]
        k = int(seen.size)
        if k == 0:
            return 0.0
        certainty = reward_map.certainty(self.certainty)
        return -self.weight * certainty * float(np.exp(-c[seen]).sum()) / k


@dataclass(frozen=True)
class ShapedReward:
    """A base reward plus the map term on non-terminal steps (eq. 5.11 "added to both rewards";
    the sparse terminal rewards stay as they are). The map term uses the pose the robot
    believes (``est_pose``, its SLAM estimate) because that is the frame the map lives in."""

    base: object
    map_term: MapTerm
    reward_map: RewardMap

    def __call__(self, s: RewardInput) -> float:
        r = self.base(s)
        if s.reached or s.crashed or s.truncated:
            return r
        pose = s.pose if s.est_pose is None else s.est_pose
        return r + self.map_term(pose, self.reward_map)


def make_reward(name: str, map_term: MapTerm | None = None, reward_map: RewardMap | None = None, **params):
    """The reward variant ``name`` ("exp" or "diff") with its constants ``params``, shaped with
    ``map_term`` over ``reward_map`` when both are given."""
    kinds = {"exp": ExpDistanceReward, "diff": DiffDistanceReward}
    base = build(choose(kinds, name, "reward"), params)
    if map_term is None:
        return base
    if reward_map is None:
        raise ValueError("a map term needs a RewardMap to read (the SLAM wrapper provides one)")
    return ShapedReward(base, map_term, reward_map)
