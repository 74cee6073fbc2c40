"""The thesis's rewards on hand-computed cases (eq. 5.6–5.11)."""

import math

import numpy as np
import pytest

from slamnav.rewards import (DiffDistanceReward, ExpDistanceReward, MapTerm, RewardInput, RewardMap,
                             ShapedReward, heading_term, make_reward)


def step(d=1.0, prev=1.0, pose=(0.0, 0.0, 0.0), target=(1.0, 0.0), reached=False, crashed=False,
         truncated=False, est=None):
    return RewardInput(d, prev, np.array(pose), target, np.zeros(2), reached, crashed, truncated,
                       None if est is None else np.array(est))


def test_exp_reward_eq_5_6_and_5_7():
    r = ExpDistanceReward(gamma=0.3, r_reached=50, r_crashed=-50)
    assert r(step(d=1.0)) == pytest.approx(1 - math.exp(0.3))          # −0.3499
    assert r(step(d=0.0)) == pytest.approx(0.0)
    assert r(step(d=2.0)) < r(step(d=1.0)) < 0                          # monotone in d
    assert r(step(d=0.1, reached=True)) == 50
    assert r(step(crashed=True)) == -50
    assert r(step(truncated=True)) == -50                               # eq. 5.7: s_ts includes the limit
    assert r(step(d=1.0, truncated=True)) != ExpDistanceReward(timeout_is_crash=False)(step(d=1.0, truncated=True))
    assert ExpDistanceReward(timeout_is_crash=False)(step(d=1.0, truncated=True)) == pytest.approx(1 - math.exp(0.3))


def test_heading_term_eq_5_10():
    # robot at the origin, target 1 m along +x
    assert heading_term((0, 0, 0.0), (1, 0)) == pytest.approx(math.pi)        # facing it
    assert heading_term((0, 0, math.pi), (1, 0)) == pytest.approx(0.0)        # facing away
    assert heading_term((0, 0, math.pi / 2), (1, 0)) == pytest.approx(math.pi / 2)
    assert heading_term((0, 0, -math.pi / 2), (1, 0)) == pytest.approx(math.pi / 2)


def test_diff_reward_eq_5_8_and_5_9():
    lit = DiffDistanceReward(lambda_g=20.0, lambda_w=0.1, heading="literal")
    # 5 cm closer, facing the target: 20·0.05 + 0.1·π
    assert lit(step(d=0.95, prev=1.0)) == pytest.approx(1.0 + 0.1 * math.pi)
    # 5 cm farther, facing away: −1 + 0
    assert lit(step(d=1.05, prev=1.0, pose=(0, 0, math.pi))) == pytest.approx(-1.0)
    assert lit(step(reached=True)) == 50 and lit(step(crashed=True)) == -50
    # the default heading term is the literal one minus π: no bonus for standing still
    r = DiffDistanceReward(lambda_g=20.0, lambda_w=0.1)
    assert r(step(d=1.0, prev=1.0)) == pytest.approx(0.0)                         # still, facing it
    assert r(step(d=1.05, prev=1.0, pose=(0, 0, math.pi))) == pytest.approx(-1.0 - 0.1 * math.pi)
    assert lit(step(d=1.0, prev=1.0)) - r(step(d=1.0, prev=1.0)) == pytest.approx(0.1 * math.pi)
    with pytest.raises(ValueError, match="heading"):
        DiffDistanceReward(heading="north")


def grid_with(cells, shape=(40, 40), bounds=(-1.0, -1.0, 1.0, 1.0), p_occ=0.9, p_free=None):
    """A 5 cm probability map over ``bounds`` with the given (i, j) cells occupied."""
    p = np.full(shape, 0.5) if p_free is None else np.full(shape, p_free)
    for i, j in cells:
        p[i, j] = p_occ
    m = RewardMap(bounds, 0.05)
    m.refresh(p)
    return m, p


def test_map_term_eq_5_11_hand_computed():
    # two occupied cells: (20, 30) centred at (0.525, 0.025) — ahead of a robot at the origin
    # facing +x — and (20, 5) centred at (−0.725, 0.025), behind it (outside the 180° FOV)
    m, p = grid_with([(20, 30), (20, 5)])
    np.testing.assert_allclose(sorted(m.cells[:, 0]), [-0.725, 0.525])
    assert m.geometric_certainty == pytest.approx(0.9)                  # only the two observed cells
    term = MapTerm(weight=1.0, fov=180.0, max_range=2.0)
    c = math.hypot(0.525, 0.025)
    assert term((0, 0, 0.0), m) == pytest.approx(-0.9 * math.exp(-c))  # k = 1: the one in view
    # turned around, the other cell is the one in view
    c2 = math.hypot(0.725, 0.025)
    assert term((0, 0, math.pi), m) == pytest.approx(-0.9 * math.exp(-c2))
    # out of range: nothing in view, no penalty
    assert MapTerm(max_range=0.3)((0, 0, 0.0), m) == 0.0


def test_map_term_is_a_penalty_that_grows_near_obstacles():
    wall = [(i, 35) for i in range(40)]                                # a wall at x ≈ 0.775
    m, _ = grid_with(wall, p_free=0.2)
    term = MapTerm()
    far, near = term((-0.8, 0.0, 0.0), m), term((0.4, 0.0, 0.0), m)
    assert near < far < 0                                               # negative, larger near the wall
    assert abs(near) <= 1.0


def test_literal_map_posterior_underflows_and_the_default_does_not():
    p = np.full((600, 400), 0.9)                                       # a confident 1 cm map
    m = RewardMap((-2, -3, 2, 3), 0.01)
    m.refresh(p)
    assert m.log_posterior == pytest.approx(240000 * math.log(0.9))    # −25 287: fine in log space
    assert m.certainty("literal") == 0.0                                # ∏ p_i underflows to 0
    assert m.certainty("geometric") == pytest.approx(0.9)
    term_lit = MapTerm(certainty="literal")
    assert term_lit((0, 0, 0.0), m) == 0.0                              # the literal term vanishes
    assert MapTerm()((0, 0, 0.0), m) < 0


def test_geometric_certainty_grows_with_evidence():
    m = RewardMap((-1, -1, 1, 1), 0.05)
    m.refresh(np.full((40, 40), 0.5))
    assert m.certainty("geometric") == 0.5                              # nothing observed yet
    p = np.full((40, 40), 0.5)
    p[:20] = 0.6
    m.refresh(p)
    c1 = m.certainty("geometric")
    p[:20] = 0.95
    m.refresh(p)
    assert 0.5 < c1 < m.certainty("geometric") == pytest.approx(0.95)


def test_shaped_reward_adds_map_term_on_dense_steps_only():
    m, _ = grid_with([(20, 30)])
    shaped = ShapedReward(ExpDistanceReward(), MapTerm(), m)
    s = step(d=1.0)
    assert shaped(s) == pytest.approx(ExpDistanceReward()(s) + MapTerm()((0, 0, 0), m))
    assert shaped(step(reached=True)) == 50 and shaped(step(crashed=True)) == -50
    # the map term is evaluated at the believed pose (the SLAM estimate), not the true one
    s_est = step(d=1.0, est=(0.0, 0.0, math.pi))
    assert shaped(s_est) == pytest.approx(ExpDistanceReward()(s_est) + MapTerm()((0, 0, math.pi), m))


def test_make_reward_builds_the_four_variants():
    m = RewardMap((-1, -1, 1, 1), 0.05)
    assert isinstance(make_reward("exp"), ExpDistanceReward)
    assert isinstance(make_reward("diff", lambda_g=5.0), DiffDistanceReward)
    assert isinstance(make_reward("exp", MapTerm(), m).base, ExpDistanceReward)
    assert isinstance(make_reward("diff", MapTerm(), m).base, DiffDistanceReward)
    with pytest.raises(ValueError, match="reward"):
        make_reward("sparse")
    with pytest.raises(ValueError, match="RewardMap"):
        make_reward("exp", MapTerm())
    with pytest.raises(ValueError, match="certainty"):
        MapTerm(certainty="product")
