"""Lab 1 -- MDPs and tabular methods (thesis §2.1-§2.3, Algorithm 2, Algorithm 10).

A finite MDP is given as arrays:

* ``P``  shape ``(S, A, S)``, float64: ``P[s, a, s2]`` = probability of landing in ``s2``
  after action ``a`` in state ``s`` (each ``P[s, a, :]`` sums to one);
* ``R``  shape ``(S, A, S)``, float64: reward of that transition;
* ``terminal`` shape ``(S,)``, bool: states that end the episode. A terminal state's value is
  0 by definition, whatever its rows of ``P`` and ``R`` hold and whatever ``V`` stores there;
* ``gamma`` the discount factor in [0, 1].

Implement the four functions below. Use numpy (and ``math``) only.
"""

from __future__ import annotations

import numpy as np


def bellman_backup(P, R, V, gamma, terminal):
    """One Bellman look-ahead of every (state, action) pair (eq. 2.8 with V).

    Returns ``Q``, a new float64 array of shape ``(S, A)``::

        Q[s, a] = sum_{s2} P[s, a, s2] * (R[s, a, s2] + gamma * V0[s2])

    where ``V0`` is ``V`` with the entries of terminal states replaced by 0 (never bootstrap
    from a terminal state), and ``Q[s, :] = 0`` for every terminal ``s``. ``P``, ``R``, ``V``
    and ``terminal`` are not modified.
    """
    ### BEGIN SOLUTION
    terminal = np.asarray(terminal, dtype=bool)
    V0 = np.where(terminal, 0.0, np.asarray(V, dtype=np.float64))
    Q = np.einsum("ijk,ijk->ij", P, R + gamma * V0[None, None, :])
    Q[terminal, :] = 0.0
    return Q
    ### END SOLUTION


def value_iteration(P, R, gamma, terminal, tol=1e-10, max_sweeps=10_000):
    """Value iteration (Algorithm 10), with synchronous sweeps.

    Start from ``V = 0`` (shape ``(S,)``, float64). One sweep computes
    ``Q = bellman_backup(P, R, V, gamma, terminal)`` and ``V_new = max_a Q[:, a]``;
    ``delta = max_s |V_new[s] - V[s]|``; then ``V = V_new``. *Synchronous*: every state's new
    value is computed from the previous sweep's ``V`` only, never from values updated earlier in
    the same sweep -- each sweep is then one application of the Bellman optimality operator, the
    gamma-contraction that bounds the error. (``slamnav.rl.tabular.value_iteration`` sweeps in
    place by default, which takes fewer sweeps; its ``sweep="synchronous"`` is this loop.) Stop after the first sweep whose
    ``delta < tol`` (strictly), or after ``max_sweeps`` sweeps, whichever comes first.

    Returns ``(V, policy, sweeps)``: the final ``V``; ``policy``, an int array of shape
    ``(S,)``, the greedy action ``argmax_a`` of ``bellman_backup`` at the final ``V`` (on ties
    the lowest action index; terminal states get action 0); and ``sweeps``, the number of
    sweeps done (an int >= 1).
    """
    ### BEGIN SOLUTION
    V = np.zeros(P.shape[0])
    sweeps = 0
    while sweeps < max_sweeps:
        V_new = bellman_backup(P, R, V, gamma, terminal).max(axis=1)
        delta = np.max(np.abs(V_new - V))
        V = V_new
        sweeps += 1
        if delta < tol:
            break
    policy = np.argmax(bellman_backup(P, R, V, gamma, terminal), axis=1)
    return V, policy, sweeps
    ### END SOLUTION


def epsilon_greedy(q_row, epsilon, rng):
    """Eq. 2.10: with probability ``epsilon`` a uniformly random action, else a greedy one.

    ``q_row`` has shape ``(A,)``; returns a Python ``int`` in ``[0, A)``.

    Draw contract (``rng`` is a ``numpy.random.Generator``), always in this order:

    1. one ``rng.random()``, always, even when epsilon is 0 or 1;
    2. if that number is ``< epsilon``: one ``rng.integers(A)``, which is the action;
    3. otherwise the greedy action. If a single action has the maximal value, return it with no
       further draw; if several tie for the maximum, one ``rng.choice(ties)`` where ``ties`` is
       the array of their indices in increasing order.
    """
    ### BEGIN SOLUTION
    q_row = np.asarray(q_row)
    if rng.random() < epsilon:
        return int(rng.integers(len(q_row)))
    ties = np.flatnonzero(q_row == q_row.max())
    if len(ties) == 1:
        return int(ties[0])
    return int(rng.choice(ties))
    ### END SOLUTION


def q_learning_update(Q, s, a, r, s2, terminated, truncated, alpha, gamma):
    """One Q-learning update (Algorithm 2), in place on ``Q`` (shape ``(S, A)``, float64).

    ``target = r`` when ``terminated`` (``s2`` is a terminal state: nothing to bootstrap),
    else ``target = r + gamma * max_a Q[s2, a]``. A *truncated* transition (the episode was cut
    by a time limit, ``s2`` is not terminal) still bootstraps: ``truncated`` does not change
    the target. Then ``Q[s, a] += alpha * (target - Q[s, a])``; no other entry changes.

    Returns the TD error ``target - Q[s, a]`` (the value before the update) as a float.
    """
    ### BEGIN SOLUTION
    target = r if terminated else r + gamma * np.max(Q[s2])
    td_error = float(target - Q[s, a])
    Q[s, a] += alpha * td_error
    return td_error
    ### END SOLUTION
