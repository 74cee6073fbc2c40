"""Tests to run while you work: ``pytest labs/01-mdp/test_visible.py``. Each case is small enough
to check by hand; the grader (test_grader.py, ``slamnav grade 01``) checks more, and compares with
the package's reference on larger worlds."""

import numpy as np

from slamnav.labs.checks import ScriptedRng


def two_state():
    """s0 --a0--> s1 (reward 1); s0 --a1--> s0 (reward 0.5); s1 is terminal, and its rows (back to
    s0 with reward 7) must be ignored."""
    P = np.zeros((2, 2, 2)); R = np.zeros((2, 2, 2))
    P[0, 0, 1] = 1.0; R[0, 0, 1] = 1.0
    P[0, 1, 0] = 1.0; R[0, 1, 0] = 0.5
    P[1, :, 0] = 1.0; R[1, :, 0] = 7.0
    return P, R, np.array([False, True])


# --- bellman_backup
def test_bellman_backup_by_hand(sub):
    P, R, term = two_state()
    V = np.array([10.0, 100.0])
    Q = sub.bellman_backup(P, R, V, 0.9, term)
    # Q[0, 0] = 1 + 0.9 * 0 (s1 is terminal: its V counts as 0); Q[0, 1] = 0.5 + 0.9 * 10; Q[1, :] = 0
    assert np.allclose(Q, [[1.0, 9.5], [0.0, 0.0]]), f"expected [[1, 9.5], [0, 0]], got {np.asarray(Q).tolist()}"
    assert V.tolist() == [10.0, 100.0], "bellman_backup must not modify V"


# --- value_iteration
def test_value_iteration_counts_sweeps(sub):
    # one state looping on itself with reward 1, gamma 0.5: V_k = 2 (1 - 0.5^k), delta_k = 0.5^(k - 1)
    P = np.ones((1, 1, 1)); R = np.ones((1, 1, 1)); term = np.zeros(1, bool)
    V, policy, sweeps = sub.value_iteration(P, R, 0.5, term, tol=1e-3)
    assert sweeps == 11 and abs(V[0] - 2 * (1 - 0.5 ** 11)) < 1e-12, f"expected 11 sweeps and V = 1.999, got {sweeps}, {V}"
    _, _, sweeps = sub.value_iteration(P, R, 0.5, term, tol=0.5 ** 10)
    assert sweeps == 12, f"delta_11 = tol is not < tol: expected 12 sweeps, got {sweeps}"
    _, _, sweeps = sub.value_iteration(P, -R, 0.5, term, tol=1e-3)
    assert sweeps == 11, f"with reward -1 delta is |V_new - V|: expected 11 sweeps, got {sweeps}"
    _, _, sweeps = sub.value_iteration(P, R, 0.5, term, tol=1e-300, max_sweeps=5)
    assert sweeps == 5, f"max_sweeps = 5: expected 5 sweeps, got {sweeps}"


def test_value_iteration_is_synchronous(sub):
    # s1 -> s0 -> s2 (terminal, reward 1 on arrival). Synchronous sweeps: V = [1, 0], [1, 0.9], then
    # no change: 3 sweeps. An in-place sweep (s0 first) would reach [1, 0.9] in its first sweep.
    P = np.zeros((3, 2, 3)); R = np.zeros((3, 2, 3))
    P[0, :, 2] = 1.0; R[0, :, 2] = 1.0
    P[1, :, 0] = 1.0
    P[2, 0, 2] = P[2, 1, 2] = 1.0; R[2, 1, 2] = 9.0       # the terminal state's rows favour action 1: ignored
    V, policy, sweeps = sub.value_iteration(P, R, 0.9, np.array([False, False, True]), tol=1e-9)
    assert sweeps == 3, f"synchronous sweeps need 3 here (in-place ones 2), got {sweeps}"
    assert np.allclose(V, [1.0, 0.9, 0.0]), f"expected V = [1, 0.9, 0], got {np.asarray(V).tolist()}"
    assert np.asarray(policy).tolist() == [0, 0, 0], f"ties go to action 0, and so does the terminal state: got {policy}"


# --- epsilon_greedy
def test_epsilon_greedy_draws(sub):
    q = np.array([0.0, 5.0, 1.0])
    rng, twin = np.random.default_rng(0), np.random.default_rng(0)
    assert sub.epsilon_greedy(q, 0.0, rng) == 1
    twin.random()                                   # one rng.random() is drawn even at epsilon = 0
    assert rng.bit_generator.state == twin.bit_generator.state, "epsilon = 0 still draws one rng.random()"
    assert sub.epsilon_greedy(q, 0.25, ScriptedRng(random=[0.25])) == 1, "0.25 is not < epsilon = 0.25: greedy"
    assert sub.epsilon_greedy(q, 0.5, ScriptedRng(random=[0.1], integers=[2])) == 2, "explore: the action is rng.integers(3)"
    a = sub.epsilon_greedy(np.array([3.0, 1.0, 3.0]), 0.1, ScriptedRng(random=[0.9], choice=lambda ties: ties[-1]))
    assert a == 2, f"a tie between actions 0 and 2 is broken by rng.choice([0, 2]) (here: its last element), got {a}"
    assert type(a) is int, f"return a Python int, got {type(a).__name__}"


# --- q_learning_update
def test_q_learning_update_by_hand(sub):
    Q = np.array([[1.0, 2.0], [4.0, -1.0]])
    td = sub.q_learning_update(Q, 0, 1, 0.5, 1, False, False, 0.5, 0.9)
    # target = 0.5 + 0.9 * max Q[1] = 4.1; TD error = 4.1 - 2 = 2.1 (before the update); Q[0, 1] = 2 + 0.5 * 2.1
    assert abs(td - 2.1) < 1e-12 and np.allclose(Q, [[1.0, 3.05], [4.0, -1.0]]), f"got td = {td}, Q = {Q.tolist()}"
    Q = np.ones((2, 2))
    sub.q_learning_update(Q, 0, 1, 3.0, 1, True, False, 0.5, 0.9)
    assert Q[0, 1] == 2.0, f"terminated: target = r = 3, Q[0, 1] = 1 + 0.5 (3 - 1) = 2, got {Q[0, 1]}"
    Q = np.ones((2, 2))
    sub.q_learning_update(Q, 0, 1, 3.0, 1, False, True, 0.5, 0.9)
    assert abs(Q[0, 1] - 2.45) < 1e-12, f"truncated still bootstraps: 1 + 0.5 (3 + 0.9 - 1) = 2.45, got {Q[0, 1]}"
