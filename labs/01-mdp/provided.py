"""Lab 1 helpers (you may use these): a grid-world MDP and a Q-learning episode loop."""

from __future__ import annotations

import numpy as np

__all__ = ["ROOM", "grid_world_arrays", "render_policy", "run_q_learning"]

#: A small room: S start, G goal (terminal, +1), X hazard (terminal, -1), # wall.
ROOM = ("S..#....",
        ".#.#.##.",
        ".#...#G.",
        "...X....")


def _world(layout, slip, gamma):
    from slamnav.rl.mdp import GridWorldConfig, grid_world
    return grid_world(list(layout), GridWorldConfig(slip=slip, gamma=gamma))


def grid_world_arrays(layout=ROOM, slip=0.1, gamma=0.95):
    """``(P, R, gamma, terminal, start_state)`` of a grid world (see slamnav.rl.mdp.grid_world)."""
    w = _world(layout, slip, gamma)
    return np.array(w.mdp.P), np.array(w.mdp.R), w.mdp.gamma, np.array(w.mdp.terminal), w.start_state


def render_policy(policy, layout=ROOM, slip=0.1, gamma=0.95):
    """The layout with an arrow (^ > v <) of ``policy`` on each free cell."""
    return _world(layout, slip, gamma).render_policy(np.asarray(policy))


def run_q_learning(update, choose, layout=ROOM, slip=0.1, gamma=0.95, n_episodes=200,
                   alpha=0.1, epsilon=0.1, max_steps=200, seed=0):
    """Q-learning on a grid world with your ``update`` (q_learning_update) and ``choose``
    (epsilon_greedy). The draws follow slamnav.rl.tabular.q_learning exactly: per episode the
    start state, then per step the transition and the next action (chosen before the update).
    Returns ``(Q, returns)``, returns being the undiscounted return of each episode."""
    mdp = _world(layout, slip, gamma).mdp
    rng = np.random.default_rng(seed)
    Q = np.zeros((mdp.n_states, mdp.n_actions))
    returns = []
    for _ in range(n_episodes):
        s = mdp.sample_start(rng)
        a = choose(Q[s], epsilon, rng)
        total = 0.0
        for step in range(1, max_steps + 1):
            s2, r, done = mdp.sample_step(s, a, rng)
            total += r
            a2 = choose(Q[s2], epsilon, rng)
            update(Q, s, a, r, s2, done, (step == max_steps) and not done, alpha, mdp.gamma)
            s, a = s2, a2
            if done:
                break
        returns.append(total)
    return Q, np.array(returns)
