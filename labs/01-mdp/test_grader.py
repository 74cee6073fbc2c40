"""Grader of lab 1 (MDPs and tabular methods). Run: ``slamnav grade 01 [FILE]``.

Compares your functions with the package's reference (slamnav.rl.mdp, slamnav.rl.tabular) and
with small hand-checked cases; random draws are compared from the same generator state.
"""

import numpy as np
import pytest

from slamnav.labs.checks import ScriptedRng, close, same_draws
from slamnav.rl import tabular
from slamnav.rl.mdp import FiniteMDP, GridWorldConfig, grid_world

ROOM = ["S..#....", ".#.#.##.", ".#...#G.", "...X...."]


def random_mdp(seed, n_s=5, n_a=3):
    rng = np.random.default_rng(seed)
    P = rng.random((n_s, n_a, n_s)) ** 3
    P /= P.sum(axis=2, keepdims=True)
    R = rng.normal(size=(n_s, n_a, n_s))
    return P, R


def two_state():
    """s0 --a0--> s1 (r = 1), s0 --a1--> s0 (r = 0.5) / s1 (r = 2) with p = 0.5 each; s1 terminal
    but deliberately not absorbing, with nonzero rewards that must be ignored."""
    P = np.zeros((2, 2, 2)); R = np.zeros((2, 2, 2))
    P[0, 0, 1] = 1.0; R[0, 0, 1] = 1.0
    P[0, 1, 0] = P[0, 1, 1] = 0.5; R[0, 1, 0] = 0.5; R[0, 1, 1] = 2.0
    P[1, :, 0] = 1.0; R[1, :, 0] = 7.0
    return P, R, np.array([False, True])


# --- bellman_backup -----------------------------------------------------------------
def test_bellman_backup_hand_case(sub):
    P, R, term = two_state()
    V = np.array([10.0, 100.0])      # V at the terminal state must be read as 0
    Q = sub.bellman_backup(P, R, V, 0.9, term)
    want = np.array([[1.0, 0.5 * (0.5 + 0.9 * 10.0) + 0.5 * 2.0], [0.0, 0.0]])
    close(Q, want, "bellman_backup on the two-state example (V = [10, 100], s1 terminal)")


def test_bellman_backup_matches_reference(sub):
    for seed in range(3):
        P, R = random_mdp(seed)
        V = np.random.default_rng(seed + 10).normal(size=5)
        mdp = FiniteMDP(P=P, R=R, gamma=0.8)
        close(sub.bellman_backup(P, R, V, 0.8, np.zeros(5, bool)), mdp.q_from_v(V),
              "bellman_backup on a random 5-state MDP without terminal states")


def test_bellman_backup_ignores_terminal_values(sub):
    P, R = random_mdp(7)
    term = np.array([False, True, False, False, True])
    V = np.random.default_rng(3).normal(size=5) * 10
    want = np.einsum("ijk,ijk->ij", P, R + 0.9 * np.where(term, 0.0, V)[None, None, :])
    want[term] = 0.0
    close(sub.bellman_backup(P, R, V, 0.9, term), want,
          "bellman_backup with terminal states 1 and 4 (their V must count as 0 and their Q rows be 0)")


def test_bellman_backup_leaves_inputs_alone(sub):
    P, R = random_mdp(1)
    V = np.arange(1.0, 6.0)          # nonzero at the terminal state: zeroing V in place must show
    term = np.array([True, False, False, False, False])
    copies = [x.copy() for x in (P, R, V, term)]
    sub.bellman_backup(P, R, V, 0.9, term)
    for name, x, c in zip(("P", "R", "V", "terminal"), (P, R, V, term), copies):
        assert np.array_equal(x, c), f"bellman_backup modified its input {name}"


# --- value_iteration ------------------------------------------------------------------
def test_value_iteration_grid_world(sub):
    w = grid_world(ROOM, GridWorldConfig(slip=0.2, gamma=0.9))
    m = w.mdp
    V, policy, sweeps = sub.value_iteration(np.array(m.P), np.array(m.R), m.gamma, np.array(m.terminal), tol=1e-12)
    ref = tabular.value_iteration(m, tol=1e-13)
    close(V, ref.V, "value_iteration's V on the slippery grid world", rtol=1e-8, atol=1e-9)
    policy = np.asarray(policy)
    assert policy.shape == (m.n_states,), f"policy: expected shape ({m.n_states},), got {policy.shape}"
    free = ~np.asarray(m.terminal)
    rows = np.flatnonzero(free)
    got_q = ref.Q[rows, policy[rows].astype(int)]
    assert np.all(got_q >= ref.Q[rows].max(axis=1) - 1e-8), "value_iteration's policy is not greedy with respect to V"


def test_value_iteration_sweeps_synchronously(sub):
    # every state is backed up from the previous sweep's V (the package's default sweeps in place
    # and needs 39 sweeps here; synchronous sweeps need 54)
    m = grid_world(ROOM, GridWorldConfig(slip=0.2, gamma=0.9)).mdp
    ref = tabular.value_iteration(m, tol=1e-12, sweep="synchronous")
    in_place = tabular.value_iteration(m, tol=1e-12)
    n_sync, n_in_place = len(ref.log["delta"]), len(in_place.log["delta"])
    assert n_sync != n_in_place, "grader precondition: the two sweep orders need different numbers of sweeps"
    V, _, sweeps = sub.value_iteration(np.array(m.P), np.array(m.R), m.gamma, np.array(m.terminal), tol=1e-12)
    assert int(sweeps) == n_sync, (
        f"value_iteration on the slippery grid world (tol 1e-12) should take {n_sync} synchronous sweeps, got {sweeps}"
        + (" -- that is the in-place count: compute each sweep's V_new from the previous V only" if int(sweeps) == n_in_place else ""))
    loose = tabular.value_iteration(m, tol=1e-3, sweep="synchronous")
    V, _, _ = sub.value_iteration(np.array(m.P), np.array(m.R), m.gamma, np.array(m.terminal), tol=1e-3)
    close(V, loose.V, "V after stopping at tol = 1e-3 (synchronous sweeps: V_new from the previous V only)")


def test_value_iteration_terminal_states_get_action_0(sub):
    # state 1 is terminal, and its (ignored) rows favour action 1: its policy entry must still be 0
    P = np.zeros((2, 2, 2)); R = np.zeros((2, 2, 2))
    P[0, 0, 1] = P[0, 1, 0] = 1.0; R[0, 0, 1] = 1.0
    P[1, 0, 0] = P[1, 1, 1] = 1.0; R[1, 1, 1] = 9.0
    V, policy, _ = sub.value_iteration(P, R, 0.9, np.array([False, True]))
    policy = np.asarray(policy)
    assert int(policy[1]) == 0, (f"a terminal state gets action 0 (its Q row is all 0), got action {policy[1]} "
                                 "for terminal state 1 (its P and R rows must be ignored)")
    assert int(policy[0]) == 0, f"state 0: action 0 reaches the goal with reward 1, got action {policy[0]}"


def test_value_iteration_sweep_count_and_strict_tol(sub):
    # one state, a self-loop with reward 1 and gamma 0.5: V_k = 2 (1 - 0.5^k), delta_k = 0.5^(k-1)
    P = np.ones((1, 1, 1)); R = np.ones((1, 1, 1)); term = np.zeros(1, bool)
    V, _, sweeps = sub.value_iteration(P, R, 0.5, term, tol=1e-3)
    assert int(sweeps) == 11, f"with tol = 1e-3 the loop should stop after 11 sweeps (delta_11 = 0.5^10), got {sweeps}"
    close(V, [2.0 * (1 - 0.5 ** 11)], "V after those 11 sweeps (start from V = 0)")
    _, _, sweeps = sub.value_iteration(P, R, 0.5, term, tol=0.5 ** 10)
    assert int(sweeps) == 12, (f"with tol = 0.5^10 the 11th sweep's delta equals tol, which is not < tol: "
                               f"expected 12 sweeps, got {sweeps}")
    # the same with reward -1: V decreases, and delta is the *absolute* change (a signed max would stop at once)
    V, _, sweeps = sub.value_iteration(P, -R, 0.5, term, tol=1e-3)
    assert int(sweeps) == 11, f"with reward -1 and tol = 1e-3 the loop should stop after 11 sweeps (delta = |V_new - V|), got {sweeps}"
    close(V, [-2.0 * (1 - 0.5 ** 11)], "V after 11 sweeps with reward -1")
    _, _, sweeps = sub.value_iteration(P, R, 0.5, term, tol=1e-300, max_sweeps=5)
    assert int(sweeps) == 5, f"max_sweeps = 5 should stop the loop after 5 sweeps, got {sweeps}"


def test_value_iteration_terminal_and_ties(sub):
    # s0: a0 and a2 both go to the terminal goal with reward 1 (a tie), a1 stays with reward 0
    P = np.zeros((2, 3, 2)); R = np.zeros((2, 3, 2))
    P[0, 0, 1] = P[0, 2, 1] = 1.0; R[0, 0, 1] = R[0, 2, 1] = 1.0
    P[0, 1, 0] = 1.0
    P[1, :, 1] = 1.0; R[1, :, 1] = 5.0            # a terminal state whose rows are not zero
    V, policy, _ = sub.value_iteration(P, R, 0.9, np.array([False, True]))
    close(V, [1.0, 0.0], "value_iteration's V (the terminal state's value is 0)")
    assert int(np.asarray(policy)[0]) == 0, f"actions 0 and 2 tie in state 0: the policy must pick the lowest index 0, got {policy[0]}"


# --- epsilon_greedy ---------------------------------------------------------------------
def test_epsilon_greedy_matches_reference_draws(sub):
    rows = [np.array([0.0, 0.0, 0.0, 0.0]), np.array([1.0, 3.0, 3.0, -1.0]), np.array([0.5, -2.0, 0.1]),
            np.array([-1.0, -1.0]), np.array([2.0])]
    for seed in range(40):
        q = rows[seed % len(rows)]
        eps = (0.0, 0.3, 1.0, 0.7)[seed % 4]
        r1, r2 = np.random.default_rng(seed), np.random.default_rng(seed)
        for _ in range(5):
            got, want = sub.epsilon_greedy(q, eps, r1), tabular.epsilon_greedy(q, eps, r2)
            assert got == want, f"epsilon_greedy(q_row={q.tolist()}, epsilon={eps}) chose {got}, expected {want} from the same generator"
        same_draws(r1, r2, f"epsilon_greedy(q_row={q.tolist()}, epsilon={eps})")


def test_epsilon_greedy_returns_python_int(sub):
    a = sub.epsilon_greedy(np.array([0.0, 1.0]), 0.0, np.random.default_rng(0))
    assert type(a) is int, f"epsilon_greedy should return a Python int, got {type(a).__name__}"


def test_epsilon_greedy_boundaries(sub):
    rng = ScriptedRng(random=[0.0])
    assert sub.epsilon_greedy(np.array([0.0, 5.0, 1.0]), 0.0, rng) == 1, (
        "with epsilon = 0 the action is always greedy, even when rng.random() returns exactly 0.0")
    rng = ScriptedRng(random=[0.25])
    assert sub.epsilon_greedy(np.array([0.0, 5.0, 1.0]), 0.25, rng) == 1, (
        "rng.random() = 0.25 with epsilon = 0.25 is not < epsilon: the action must be the greedy one")
    rng = ScriptedRng(random=[0.999], integers=[2])
    assert sub.epsilon_greedy(np.array([0.0, 5.0, 1.0]), 1.0, rng) == 2, (
        "with epsilon = 1 the action must be the one drawn by rng.integers(A)")
    rng = ScriptedRng(random=[0.9], choice=lambda a: np.asarray(a)[-1])
    got = sub.epsilon_greedy(np.array([3.0, 1.0, 3.0, 3.0]), 0.1, rng)
    assert rng.calls == ["random", "choice"], f"a greedy step with tied maxima draws rng.random() then rng.choice(ties); you called {rng.calls}"
    assert got == 3, f"rng.choice over the tied actions [0, 2, 3] returned its last element 3, yet you returned {got}"


# --- q_learning_update --------------------------------------------------------------------
def _q():
    return np.array([[1.0, 2.0, -1.0], [0.5, 4.0, 3.0], [-2.0, -3.0, -1.0]])


def test_q_learning_update_bootstraps(sub):
    Q = _q()
    td = sub.q_learning_update(Q, 0, 2, 1.5, 1, False, False, 0.5, 0.9)
    want_td = 1.5 + 0.9 * 4.0 - (-1.0)
    close(td, want_td, "the TD error returned for a non-terminal transition (target = r + gamma max Q[s2])")
    want = _q(); want[0, 2] += 0.5 * want_td
    close(Q, want, "Q after one update of Q[0, 2] (only that entry changes)")


def test_q_learning_update_terminal(sub):
    Q = _q()
    td = sub.q_learning_update(Q, 1, 0, -2.0, 2, True, False, 0.25, 0.9)
    close(td, -2.0 - 0.5, "the TD error of a terminal transition (target = r, no bootstrap)")
    want = _q(); want[1, 0] += 0.25 * (-2.5)
    close(Q, want, "Q after an update with terminated = True")


def test_q_learning_update_truncated_still_bootstraps(sub):
    Q = _q()
    td = sub.q_learning_update(Q, 2, 1, 0.0, 0, False, True, 1.0, 0.5)
    close(td, 0.5 * 2.0 - (-3.0), "the TD error of a truncated transition (a time limit: it still bootstraps)")
    want = _q(); want[2, 1] = 1.0
    close(Q, want, "Q after an update with truncated = True, alpha = 1")


def test_q_learning_matches_reference_run(sub):
    def run(student):                    # runs beside your code: the loop makes thousands of calls
        from provided import run_q_learning
        return run_q_learning(student.q_learning_update, student.epsilon_greedy, n_episodes=60, seed=3,
                              max_steps=40, alpha=0.3, epsilon=0.2)[0]
    Q = sub.run(run)
    ref = tabular.q_learning(grid_world(ROOM, GridWorldConfig(slip=0.1, gamma=0.95)).mdp, 60,
                             np.random.default_rng(3), alpha=0.3, epsilon=0.2, max_steps=40)
    close(Q, ref.Q, "the Q table after 60 episodes of Q-learning with your functions (same seed as the reference)",
          rtol=1e-9, atol=1e-12)
