"""Tests to run while you work: ``pytest labs/01-mdp/test_visible.py``. The grader
(test_grader.py, ``slamnav grade 01``) checks more cases."""

import numpy as np


def test_bellman_backup_shape(sub):
    P = np.full((3, 2, 3), 1 / 3); R = np.ones((3, 2, 3))
    Q = sub.bellman_backup(P, R, np.zeros(3), 0.9, np.zeros(3, bool))
    assert np.asarray(Q).shape == (3, 2)
    assert np.allclose(Q, 1.0)


def test_value_iteration_geometric(sub):
    P = np.ones((1, 1, 1)); R = np.ones((1, 1, 1))
    V, policy, sweeps = sub.value_iteration(P, R, 0.5, np.zeros(1, bool), tol=1e-12)
    assert abs(V[0] - 2.0) < 1e-9          # 1 + 0.5 + 0.25 + ... = 2


def test_epsilon_greedy_greedy_when_epsilon_zero(sub):
    rng = np.random.default_rng(0)
    assert all(sub.epsilon_greedy(np.array([0.0, 2.0, 1.0]), 0.0, rng) == 1 for _ in range(20))


def test_q_learning_update_terminal(sub):
    Q = np.ones((2, 2))
    sub.q_learning_update(Q, 0, 1, 3.0, 1, True, False, 0.5, 0.9)
    assert Q[0, 1] == 2.0                  # 1 + 0.5 (3 - 1)
