"""Finite MDPs and tabular methods (thesis ch. 2, Appendix A): hand-solved cases and learning."""

import numpy as np
import pytest

from slamnav.rl import (
    FiniteMDP,
    GridWorldConfig,
    LinearSchedule,
    epsilon_greedy,
    grid_world,
    mc_control,
    policy_evaluation,
    policy_iteration,
    q_learning,
    rollout,
    sarsa,
    value_iteration,
)


def three_state_mdp(gamma=0.9):
    """Hand-solved MDP. States 0, 1 and the terminal 2; actions 0, 1.

    s0, a0: to s1 w.p. 0.8, stay w.p. 0.2, reward 0.   s0, a1: to s2, reward 1.
    s1, a0: to s2, reward 2.                              s1, a1: to s0, reward 0.
    Optimal: V1 = 2 (take the 2 now); V0 = 0.9 (0.8 V1 + 0.2 V0)  =>  V0 = 1.44 / 0.82.
    """
    P = np.zeros((3, 2, 3))
    R = np.zeros((3, 2, 3))
    P[0, 0, 1], P[0, 0, 0] = 0.8, 0.2
    P[0, 1, 2], R[0, 1, 2] = 1.0, 1.0
    P[1, 0, 2], R[1, 0, 2] = 1.0, 2.0
    P[1, 1, 0] = 1.0
    P[2, :, 2] = 1.0
    return FiniteMDP(P=P, R=R, gamma=gamma, terminal=[False, False, True])


V_STAR = np.array([1.44 / 0.82, 2.0, 0.0])


def test_value_iteration_matches_hand_solution():
    res = value_iteration(three_state_mdp())
    np.testing.assert_allclose(res.V, V_STAR, atol=1e-8)
    np.testing.assert_array_equal(res.policy[:2], [0, 0])
    # Q*(s0, a1) = 1 and Q*(s1, a1) = 0.9 V*(s0)
    np.testing.assert_allclose([res.Q[0, 1], res.Q[1, 1]], [1.0, 0.9 * V_STAR[0]], atol=1e-8)
    assert res.log["delta"][-1] < 1e-10 and len(res.log["delta"]) > 5


def test_policy_iteration_matches_value_iteration_and_hand_solution():
    mdp = three_state_mdp()
    pi = policy_iteration(mdp, initial_policy=np.array([1, 1, 0]))
    vi = value_iteration(mdp)
    np.testing.assert_allclose(pi.V, V_STAR, atol=1e-8)
    np.testing.assert_allclose(pi.V, vi.V, atol=1e-8)
    np.testing.assert_array_equal(pi.policy[:2], vi.policy[:2])
    assert pi.log["policy_changes"][0] >= 1 and pi.log["policy_changes"][-1] == 0


def test_value_and_policy_iteration_agree_on_a_slippery_grid():
    world = grid_world(["S..#....", ".#.#.##.", "...X..#G", "........"], GridWorldConfig(slip=0.2))
    vi, pi = value_iteration(world.mdp), policy_iteration(world.mdp)
    np.testing.assert_allclose(vi.V, pi.V, atol=1e-7)
    free = ~world.mdp.terminal
    # Where the optimal action is unique, both pick it.
    q_sorted = np.sort(vi.Q, axis=1)
    unique = free & (q_sorted[:, -1] - q_sorted[:, -2] > 1e-6)
    np.testing.assert_array_equal(vi.policy[unique], pi.policy[unique])
    assert vi.V[world.state_of[(3, 7)]] > 0.5 > vi.V[world.start_state]  # next to the goal vs far away


def test_policy_evaluation_hand_case():
    # Always take a1: V0 = 1 (end with reward 1), V1 = 0.9 * V0.
    V, _ = policy_evaluation(three_state_mdp(), np.array([1, 1, 0]))
    np.testing.assert_allclose(V, [1.0, 0.9, 0.0], atol=1e-9)
    # A stochastic policy: 50/50 in s1 between a0 (2) and a1 (back to s0), a1 in s0.
    pi = np.array([[0.0, 1.0], [0.5, 0.5], [1.0, 0.0]])
    V, _ = policy_evaluation(three_state_mdp(), pi)
    np.testing.assert_allclose(V[1], 0.5 * 2 + 0.5 * 0.9 * 1.0, atol=1e-9)


def test_finite_mdp_validation_names_the_field():
    P = np.full((2, 1, 2), 0.4)
    with pytest.raises(ValueError, match="P"):
        FiniteMDP(P=P, R=np.zeros((2, 1)), gamma=0.9)
    with pytest.raises(ValueError, match="gamma"):
        FiniteMDP(P=np.ones((1, 1, 1)), R=np.zeros((1, 1)), gamma=1.5)
    with pytest.raises(ValueError, match="terminal"):
        FiniteMDP(P=np.ones((1, 1, 1)), R=np.ones((1, 1)), gamma=0.9, terminal=[True])


def test_grid_world_transitions_slip_and_walls():
    world = grid_world(["S.#", "..G"], GridWorldConfig(slip=0.2, reward_step=-0.1))
    P, s = world.mdp.P, world.state_of[(1, 1)]
    up, right, down, left = range(4)
    # From (1,1) "up" lands at (0,1) w.p. 0.8; slips right (goal) / left (1,0) w.p. 0.1 each.
    assert P[s, up, world.state_of[(0, 1)]] == pytest.approx(0.8)
    assert P[s, up, world.goal] == pytest.approx(0.1)
    assert P[s, up, world.state_of[(1, 0)]] == pytest.approx(0.1)
    # From (0,1) "right" hits the wall and stays w.p. 0.8; slipping up hits the border.
    t = world.state_of[(0, 1)]
    assert P[t, right, t] == pytest.approx(0.9)
    assert world.mdp.R[s, right, world.goal] == 1.0 and world.mdp.R[s, left, world.state_of[(1, 0)]] == -0.1
    assert world.mdp.terminal[world.goal] and P[world.goal, :, world.goal].tolist() == [1.0] * 4
    with pytest.raises(ValueError, match="exactly one S"):
        grid_world(["..G"])


# A room with walls, a goal and a hazard ("crash") cell off the shortest paths. (With the
# hazard beside the shortest path, SARSA learns the detour that keeps clear of it while
# exploring -- the cliff-walking effect -- and the greedy values differ.)
ROOM = [
    "S...#.X.",
    ".##.#.#.",
    "......#G",
    ".#....#.",
    "...##...",
]


def _optimal(world):
    return value_iteration(world.mdp)


def _value_from_start(world, policy):
    V, _ = policy_evaluation(world.mdp, policy)
    return V[world.start_state]


@pytest.mark.parametrize("learner", [q_learning, sarsa])
def test_td_control_reaches_the_optimal_policy(learner):
    """Q-learning (Algorithm 2) and SARSA (Algorithm 1) with a decaying epsilon find a
    policy whose value from the start equals the optimum of value iteration."""
    world = grid_world(ROOM)
    opt = _optimal(world)
    res = learner(world.mdp, 1500, np.random.default_rng(0), alpha=0.5,
                  epsilon=LinearSchedule(1.0, 0.0, 1200), max_steps=100)
    assert _value_from_start(world, res.policy) == pytest.approx(opt.V[world.start_state], abs=1e-9)
    path = rollout(world.mdp, res.policy, np.random.default_rng(1))
    assert path[-1] == world.goal
    assert len(res.log["return"]) == 1500 and res.log["epsilon"][-1] == 0.0


@pytest.mark.parametrize("first_visit", [True, False])
def test_mc_control_reaches_the_optimal_policy(first_visit):
    world = grid_world(["S..#", ".#..", "...G"])
    opt = _optimal(world)
    res = mc_control(world.mdp, 1500, np.random.default_rng(0), epsilon=LinearSchedule(1.0, 0.0, 1200),
                     first_visit=first_visit, max_steps=60)
    assert _value_from_start(world, res.policy) == pytest.approx(opt.V[world.start_state], abs=1e-9)


def test_first_visit_versus_every_visit_on_one_episode():
    """One state that loops on itself w.p. 0.9 (reward 1 per step, gamma 1). An episode of
    length L has returns L, L-1, ..., 1: first-visit MC estimates L, every-visit the mean
    (L + 1) / 2 (Sutton & Barto, Exercise 5.5)."""
    P = np.zeros((2, 1, 2))
    P[0, 0] = [0.9, 0.1]
    P[1, 0, 1] = 1.0
    R = np.zeros((2, 1, 2))
    R[0, 0, :] = 1.0
    mdp = FiniteMDP(P=P, R=R, gamma=1.0, terminal=[False, True], start=[1.0, 0.0])
    for first_visit, expected in ((True, lambda L: L), (False, lambda L: (L + 1) / 2)):
        res = mc_control(mdp, 1, np.random.default_rng(7), epsilon=0.0, first_visit=first_visit, max_steps=1000)
        L = int(res.log["length"][0])
        assert L > 3  # this seed gives a long enough episode to tell the two apart
        assert res.Q[0, 0] == pytest.approx(expected(L))


def test_epsilon_greedy_frequencies_and_tie_breaking():
    rng = np.random.default_rng(0)
    q = np.array([0.0, 1.0, 0.5, -1.0])
    picks = np.array([epsilon_greedy(q, 0.3, rng) for _ in range(20000)])
    # P(greedy) = 1 - eps + eps / |A| = 0.775; each other action eps / |A| = 0.075.
    assert np.mean(picks == 1) == pytest.approx(0.775, abs=0.01)
    assert np.mean(picks == 3) == pytest.approx(0.075, abs=0.006)
    ties = np.array([epsilon_greedy(np.zeros(3), 0.0, rng) for _ in range(3000)])
    assert set(np.unique(ties)) == {0, 1, 2}
