"""Toy MDPs small enough to solve with a pencil, for the book's first worked examples.

:func:`three_state_chain` is a corridor ``A - B - G``: the goal ``G`` is terminal, entering it
pays ``+1``, every other move costs ``step_cost``. Action 0 is *left* (from ``A``: stay), action
1 is *right*; with ``slip > 0`` a move stays where it is with that probability. Its values
solve two linear equations (chapter 2's exercise), and value iteration reaches them in two
sweeps when ``slip = 0``.
"""

from __future__ import annotations

import numpy as np

from slamnav.rl.mdp import FiniteMDP

STATE_NAMES = ("A", "B", "G")
ACTION_NAMES = ("left", "right")


def three_state_chain(gamma: float = 0.9, step_cost: float = 0.1, slip: float = 0.0) -> FiniteMDP:
    """The corridor ``A - B - G`` as a :class:`~slamnav.rl.mdp.FiniteMDP` (start ``A``)."""
    if not 0.0 <= slip < 1.0:
        raise ValueError(f"slip: must lie in [0, 1), got {slip}")
    A, B, G = 0, 1, 2
    P = np.zeros((3, 2, 3))
    for s, (left, right) in {A: (A, B), B: (A, G), G: (G, G)}.items():
        for a, s2 in ((0, left), (1, right)):
            P[s, a, s2] += 1.0 - slip
            P[s, a, s] += slip
    R = np.full((3, 2, 3), -step_cost)
    R[:, :, G] = 1.0
    R[G] = 0.0                                   # the terminal state is absorbing, reward 0
    return FiniteMDP(P=P, R=R, gamma=gamma, terminal=np.array([False, False, True]),
                     start=np.array([1.0, 0.0, 0.0]))


def chain_values(gamma: float = 0.9, step_cost: float = 0.1, slip: float = 0.0) -> tuple[float, float]:
    """``(V*(A), V*(B))`` of :func:`three_state_chain` in closed form (always move right).

    ``V(B) = (1-slip)·1 + slip·(-c + γ V(B))`` and
    ``V(A) = (1-slip)·(-c + γ V(B)) + slip·(-c + γ V(A))``.
    """
    c, p = step_cost, slip
    vb = ((1 - p) - p * c) / (1 - p * gamma)
    va = ((1 - p) * (-c + gamma * vb) - p * c) / (1 - p * gamma)
    return va, vb
