"""Finite Markov decision processes and a navigation-flavoured grid world (thesis §2.1, eq. 2.1).

A finite MDP is the tuple of eq. 2.1, ``M = (S, A, P(s'|s, a), R(s, a), gamma)``:

* ``P[s, a, s2]``  probability of moving to ``s2`` after taking ``a`` in ``s``
  (every row ``P[s, a, :]`` sums to one -- the Markov property, eq. 2.2, is built in
  because the next state depends on ``(s, a)`` only);
* ``R[s, a, s2]``  reward received on that transition, so the expected immediate reward
  is ``r(s, a) = sum_s2 P[s, a, s2] R[s, a, s2]``;
* ``gamma``        discount factor in [0, 1];
* ``terminal[s]``  absorbing states that end an episode (their rows must self-loop with
  zero reward, so that their value is 0 and dynamic programming needs no special case);
* ``start[s]``     initial-state distribution, used by the model-free learners.

:func:`grid_world` builds such an MDP from a picture of a room, so that the tabular
chapter looks like the navigation task: free cells, walls, a goal (``reached``) and
hazard cells (``crashed``), with an optional slip probability that makes moves noisy.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from slamnav.validation import between, check, finite

__all__ = ["FiniteMDP", "GridWorld", "GridWorldConfig", "grid_world", "ACTIONS", "ACTION_NAMES"]


@dataclass(frozen=True, eq=False)
class FiniteMDP:
    """A finite MDP ``(S, A, P, R, gamma)`` of eq. 2.1 with terminal and start states.

    ``R`` may be given as ``(S, A)`` (reward depends on state and action only) or
    ``(S, A, S)``; it is stored as ``(S, A, S)``.
    """

    P: np.ndarray
    R: np.ndarray
    gamma: float
    terminal: np.ndarray | None = None
    start: np.ndarray | None = None

    def __post_init__(self) -> None:
        P = np.asarray(self.P, dtype=np.float64)
        if P.ndim != 3 or P.shape[0] != P.shape[2] or P.shape[0] == 0 or P.shape[1] == 0:
            raise ValueError(f"P must have shape (S, A, S), got {P.shape}")
        n_s, n_a, _ = P.shape
        if np.any(P < 0) or not np.allclose(P.sum(axis=2), 1.0, atol=1e-9):
            raise ValueError("P: every row P[s, a, :] must be a probability distribution")
        R = np.asarray(self.R, dtype=np.float64)
        if R.shape == (n_s, n_a):
            R = np.broadcast_to(R[:, :, None], (n_s, n_a, n_s)).copy()
        if R.shape != (n_s, n_a, n_s):
            raise ValueError(f"R must have shape (S, A) or (S, A, S) = {(n_s, n_a, n_s)}, got {R.shape}")
        if not np.all(np.isfinite(R)):
            raise ValueError("R must be finite")
        if not (0.0 <= float(self.gamma) <= 1.0):
            raise ValueError(f"gamma must lie in [0, 1], got {self.gamma}")
        terminal = np.zeros(n_s, bool) if self.terminal is None else np.asarray(self.terminal, bool)
        if terminal.shape != (n_s,):
            raise ValueError(f"terminal must have shape ({n_s},), got {terminal.shape}")
        for s in np.flatnonzero(terminal):
            if not (np.allclose(P[s, :, s], 1.0) and np.allclose(R[s], 0.0)):
                raise ValueError(f"terminal: state {s} must be absorbing with zero reward")
        if self.start is None:
            start = np.where(terminal, 0.0, 1.0)
            start = start / start.sum() if start.sum() > 0 else np.full(n_s, 1.0 / n_s)
        else:
            start = np.asarray(self.start, dtype=np.float64)
        if start.shape != (n_s,) or np.any(start < 0) or not np.isclose(start.sum(), 1.0):
            raise ValueError("start must be a probability distribution over the states")
        for name, value in (("P", P), ("R", R), ("terminal", terminal), ("start", start)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "gamma", float(self.gamma))
        # Cumulative rows for O(log S) sampling in sample_step.
        cdf = np.cumsum(P, axis=2)
        cdf[:, :, -1] = 1.0
        cdf.setflags(write=False)
        object.__setattr__(self, "_cdf", cdf)

    @property
    def n_states(self) -> int:
        return self.P.shape[0]

    @property
    def n_actions(self) -> int:
        return self.P.shape[1]

    def q_from_v(self, V: np.ndarray) -> np.ndarray:
        """One-step look-ahead ``Q(s, a) = sum_s2 P (R + gamma V(s2))`` (eq. 2.8 with V)."""
        return np.einsum("ijk,ijk->ij", self.P, self.R + self.gamma * V[None, None, :])

    # --- sampling, for the model-free learners -------------------------------------
    def sample_start(self, rng: np.random.Generator) -> int:
        return int(rng.choice(self.n_states, p=self.start))

    def sample_step(self, s: int, a: int, rng: np.random.Generator) -> tuple[int, float, bool]:
        """Draw ``s2 ~ P[s, a, :]``; return ``(s2, R[s, a, s2], terminal[s2])``."""
        s2 = int(np.searchsorted(self._cdf[s, a], rng.random(), side="right"))
        return s2, float(self.R[s, a, s2]), bool(self.terminal[s2])


# --- grid world -------------------------------------------------------------------
#: Moves as (row, column) offsets, in action-index order.
ACTIONS = np.array([(-1, 0), (0, 1), (1, 0), (0, -1)])
ACTION_NAMES = ("up", "right", "down", "left")


@dataclass(frozen=True)
class GridWorldConfig:
    """Rewards and noise of :func:`grid_world` (the tabular analogue of eq. 5.7).

    A move into the goal earns ``reward_reached``, into a hazard ``reward_crashed``,
    anywhere else ``reward_step``. Bumping into a wall or the border leaves the agent
    where it was (and still costs ``reward_step``). With probability ``slip`` the move
    goes to one of the two perpendicular directions instead (half each).
    """

    reward_step: float = -0.04
    reward_reached: float = 1.0
    reward_crashed: float = -1.0
    slip: float = 0.0
    gamma: float = 0.95

    def __post_init__(self) -> None:
        check(self, reward_step=finite(), reward_reached=finite(), reward_crashed=finite(), slip=between(0, 1),
              gamma=between(0, 1))


@dataclass(frozen=True, eq=False)
class GridWorld:
    """A grid-world MDP plus the map that made it.

    ``cells[i] = (row, col)`` of state ``i``; ``state_of[(row, col)]`` is the inverse.
    Walls are not states.
    """

    mdp: FiniteMDP
    layout: tuple[str, ...]
    cells: tuple[tuple[int, int], ...]
    state_of: dict = field(repr=False)
    goal: int
    start_state: int

    def render_policy(self, policy: np.ndarray) -> str:
        """The layout with each free cell replaced by an arrow of ``policy`` (for the book)."""
        arrows = "^>v<"
        rows = [list(r) for r in self.layout]
        for s, (r, c) in enumerate(self.cells):
            if rows[r][c] in ".S":
                rows[r][c] = arrows[int(policy[s])]
        return "\n".join("".join(r) for r in rows)


def grid_world(layout: list[str] | tuple[str, ...], config: GridWorldConfig | None = None) -> GridWorld:
    """Build a grid-world MDP from a text picture.

    Characters: ``.`` free, ``#`` wall, ``S`` start (free; exactly one), ``G`` goal
    (terminal; exactly one), ``X`` hazard (terminal, the "crash"). Example::

        grid_world(["S..#....",
                    ".#.#.##.",
                    ".#...#G.",
                    "...X...."])

    Episodes start in ``S``. Four actions (up, right, down, left) as in :data:`ACTIONS`.
    """
    cfg = config or GridWorldConfig()
    layout = tuple(str(r) for r in layout)
    if not layout or len({len(r) for r in layout}) != 1:
        raise ValueError("layout must be a non-empty list of equally long strings")
    bad = set("".join(layout)) - set(".#SGX")
    if bad:
        raise ValueError(f"layout: unknown characters {sorted(bad)}; use . # S G X")
    text = "".join(layout)
    if text.count("S") != 1 or text.count("G") != 1:
        raise ValueError("layout must contain exactly one S (start) and one G (goal)")
    n_rows, n_cols = len(layout), len(layout[0])
    cells = tuple((r, c) for r in range(n_rows) for c in range(n_cols) if layout[r][c] != "#")
    state_of = {cell: i for i, cell in enumerate(cells)}
    n_s, n_a = len(cells), len(ACTIONS)
    kind = [layout[r][c] for r, c in cells]
    terminal = np.array([k in "GX" for k in kind])

    def land(r: int, c: int, move: int) -> int:
        dr, dc = ACTIONS[move]
        rr, cc = r + dr, c + dc
        if 0 <= rr < n_rows and 0 <= cc < n_cols and layout[rr][cc] != "#":
            return state_of[(rr, cc)]
        return state_of[(r, c)]

    reward_of_entering = np.array(
        [cfg.reward_reached if k == "G" else cfg.reward_crashed if k == "X" else cfg.reward_step for k in kind]
    )
    P = np.zeros((n_s, n_a, n_s))
    R = np.zeros((n_s, n_a, n_s))
    for s, (r, c) in enumerate(cells):
        if terminal[s]:
            P[s, :, s] = 1.0  # absorbing, zero reward
            continue
        for a in range(n_a):
            outcomes = [(a, 1.0 - cfg.slip), ((a + 1) % 4, cfg.slip / 2), ((a + 3) % 4, cfg.slip / 2)]
            for move, p in outcomes:
                if p > 0:
                    P[s, a, land(r, c, move)] += p
            R[s, a, :] = reward_of_entering
    start = np.zeros(n_s)
    start_state = state_of[next((r, c) for r, c in cells if layout[r][c] == "S")]
    start[start_state] = 1.0
    goal = state_of[next((r, c) for r, c in cells if layout[r][c] == "G")]
    mdp = FiniteMDP(P=P, R=R, gamma=cfg.gamma, terminal=terminal, start=start)
    return GridWorld(mdp=mdp, layout=layout, cells=cells, state_of=state_of, goal=goal, start_state=start_state)
