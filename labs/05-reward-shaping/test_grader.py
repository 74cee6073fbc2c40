"""Grader of lab 5 (reward shaping). Run: ``slamnav grade 05 [FILE]``.

Compares your functions with the package's rewards (slamnav.rewards: ExpDistanceReward,
DiffDistanceReward, heading_term, RewardMap, MapTerm, ShapedReward) and hand-checked cases.
"""

import math

import numpy as np
from slamnav import rewards as ref
from slamnav.labs.checks import close, raises

FLAGS = [(False, False, False), (True, False, False), (False, True, False), (False, False, True), (True, True, False)]


def step(distance=1.0, prev=1.1, pose=(0.0, 0.0, 0.0), target=(1.0, 0.0), flags=(False, False, False), est=None):
    r, c, t = flags
    return ref.RewardInput(distance=distance, prev_distance=prev, pose=np.array(pose), target=target,
                           action=np.zeros(2), reached=r, crashed=c, truncated=t,
                           est_pose=None if est is None else np.array(est))


# --- r_exp ----------------------------------------------------------------------------
def test_r_exp_hand_cases(sub):
    close(sub.r_exp(1.0, False, False, False), 1 - math.exp(0.3), "r_exp(d = 1) with gamma = 0.3")
    close(sub.r_exp(2.0, False, False, False, gamma=0.5), 1 - math.exp(1.0), "r_exp(d = 2, gamma = 0.5)")
    close(sub.r_exp(1.0, True, False, False), 50.0, "r_exp of a reached step")
    close(sub.r_exp(1.0, False, True, False, r_crashed=-7.0), -7.0, "r_exp of a crash (r_crashed = -7)")


def test_r_exp_truncation(sub):
    close(sub.r_exp(1.0, False, False, True), -50.0,
          "r_exp of a truncated step (eq. 5.7 counts the step limit as an undesirable terminal state)")
    close(sub.r_exp(1.0, False, False, True, timeout_is_crash=False), 1 - math.exp(0.3),
          "r_exp of a truncated step with timeout_is_crash = False (the dense reward)")
    close(sub.r_exp(1.0, True, True, False), 50.0, "r_exp with both reached and crashed set (reached wins)")


def test_r_exp_matches_reference(sub):
    rng = np.random.default_rng(0)
    for k in range(30):
        d, g = rng.uniform(0, 7), rng.uniform(0.05, 1.0)
        flags, tic = FLAGS[k % 5], bool(k % 3)
        want = ref.ExpDistanceReward(gamma=g, r_reached=10.0, r_crashed=-20.0, timeout_is_crash=tic)(step(d, flags=flags))
        got = sub.r_exp(d, *flags, gamma=g, r_reached=10.0, r_crashed=-20.0, timeout_is_crash=tic)
        close(got, want, f"r_exp(distance={d:.3f}, reached/crashed/truncated={flags}, gamma={g:.3f}, timeout_is_crash={tic})")


# --- heading_term -----------------------------------------------------------------------
def test_heading_term_hand_cases(sub):
    close(sub.heading_term((1.0, 0.0, math.pi), (0.0, 0.0)), math.pi, "heading_term when the robot faces the target")
    close(sub.heading_term((1.0, 0.0, 0.0), (0.0, 0.0)), 0.0, "heading_term when the robot faces straight away")
    close(sub.heading_term((0.0, 2.0, 0.0), (0.0, 0.0)), math.pi / 2, "heading_term with the target at the robot's right")


def test_heading_term_wraps_the_angle(sub):
    # atan2(0, -1) = pi; theta = -pi + 0.1: the raw difference 2 pi - 0.1 wraps to -0.1
    close(sub.heading_term((-1.0, 0.0, -math.pi + 0.1), (0.0, 0.0)), 0.1,
          "heading_term for atan2 = pi, theta = -pi + 0.1 (the difference must be wrapped to [-pi, pi))",
          rtol=1e-9, atol=1e-12)
    close(sub.heading_term((0.0, -1.0, 3 * math.pi / 2 + 4 * math.pi), (0.0, 0.0)), 0.0,
          "heading_term with theta = 3 pi / 2 + 4 pi, robot below the target facing down", atol=1e-9)


def test_heading_term_matches_reference(sub):
    rng = np.random.default_rng(1)
    for _ in range(200):
        pose = (rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-10, 10))
        target = (rng.uniform(-3, 3), rng.uniform(-3, 3))
        close(sub.heading_term(pose, target), ref.heading_term(pose, target),
              f"heading_term(pose={np.round(pose, 3).tolist()}, target={np.round(target, 3).tolist()})", atol=1e-9)


# --- r_diff -------------------------------------------------------------------------------
def test_r_diff_hand_case(sub):
    # 0.05 m closer, robot facing the target: lambda_g * 0.05 = 1; r_w = pi - pi = 0 ("error")
    close(sub.r_diff(0.95, 1.0, (1.0, 0.0, math.pi), (0.0, 0.0), False, False, False), 1.0,
          "r_diff for a step 0.05 m closer, facing the target (lambda_g = 20, heading = 'error')")
    close(sub.r_diff(1.0, 1.0, (1.0, 0.0, 0.0), (0.0, 0.0), False, False, False), -0.1 * math.pi,
          "r_diff for a step that stays at the same distance, facing away (r_w = -pi)")
    close(sub.r_diff(1.0, 1.0, (1.0, 0.0, 0.0), (0.0, 0.0), False, False, False, heading="literal"), 0.0,
          "r_diff with heading = 'literal', facing away (r_w = 0)")


def test_r_diff_matches_reference(sub):
    rng = np.random.default_rng(2)
    for k in range(40):
        d, prev = rng.uniform(0, 5), rng.uniform(0, 5)
        pose, target = (rng.uniform(-2, 2), rng.uniform(-3, 3), rng.uniform(-4, 4)), (rng.uniform(-2, 2), rng.uniform(-3, 3))
        flags, heading, tic = FLAGS[k % 5], ("error", "literal")[k % 2], k % 3 != 1
        lg, lw = rng.uniform(1, 30), rng.uniform(0, 1)
        want = ref.DiffDistanceReward(lambda_g=lg, lambda_w=lw, heading=heading, timeout_is_crash=tic)(
            step(d, prev, pose, target, flags))
        got = sub.r_diff(d, prev, pose, target, *flags, lambda_g=lg, lambda_w=lw, heading=heading, timeout_is_crash=tic)
        close(got, want, f"r_diff(distance={d:.3f}, prev_distance={prev:.3f}, flags={flags}, heading={heading!r}, "
              f"timeout_is_crash={tic})", atol=1e-9)


def test_r_diff_rejects_unknown_heading(sub):
    raises(ValueError, lambda: sub.r_diff(1.0, 1.0, (0.0, 0.0, 0.0), (1.0, 0.0), False, False, False, heading="north"),
           "r_diff with heading = 'north'")


# --- map_certainty -------------------------------------------------------------------------
def test_map_certainty_hand_case(sub):
    p = np.array([[0.9, 0.5], [0.2, 0.5]])
    close(sub.map_certainty(p), math.sqrt(0.9 * 0.8),
          "geometric certainty of [[0.9, 0.5], [0.2, 0.5]] (mean over the two observed cells of log max(p, 1 - p))")
    close(sub.map_certainty(p, "literal"), 0.9 * 0.5 * 0.8 * 0.5,
          "literal certainty of [[0.9, 0.5], [0.2, 0.5]] (the product over all cells)")
    close(sub.map_certainty(np.full((3, 4), 0.5)), 0.5, "geometric certainty of a map with no observed cell")


def test_map_certainty_matches_reference(sub):
    from provided import arena_grid
    for seed, known in ((0, 0.9), (1, 0.7)):
        p, bounds, res = arena_grid(known=known, seed=seed)
        rm = ref.RewardMap(bounds, res)
        rm.refresh(p)
        close(sub.map_certainty(p), rm.certainty("geometric"), f"geometric certainty of the env1 grid (known = {known})")
        lit = sub.map_certainty(p, "literal")
        assert lit == rm.certainty("literal") == 0.0, f"the literal product over {p.size} cells underflows to 0.0, got {lit}"


# --- map_term ---------------------------------------------------------------------------------
def test_map_term_hand_case(sub):
    cells = np.array([[1.0, 0.0], [0.5, 0.5], [-1.0, 0.0], [3.0, 0.0]])   # ahead, ahead-left, behind, too far
    want = -2.0 * 0.8 * (math.exp(-1.0) + math.exp(-math.hypot(0.5, 0.5))) / 2
    close(sub.map_term((0.0, 0.0, 0.0), cells, 0.8, weight=2.0), want,
          "map_term at the origin facing +x: two of four cells in view (weight 2, certainty 0.8)")


def test_map_term_bounds_are_inclusive(sub):
    cells = np.array([[2.0, 0.0], [0.0, -1.0]])     # exactly max_range ahead; exactly 90 degrees to the right
    want = -(math.exp(-2.0) + math.exp(-1.0)) / 2
    close(sub.map_term((0.0, 0.0, 0.0), cells, 1.0), want,
          "map_term with one cell at exactly max_range = 2 and one at a bearing of exactly fov/2 = 90 degrees "
          "(both in view)")


def test_map_term_wraps_the_bearing(sub):
    # facing theta = 3.0 rad; the cell's bearing atan2(-0.2, -1) - 3.0 wraps to about +0.34 rad: in view
    close(sub.map_term((0.0, 0.0, 3.0), np.array([[-1.0, -0.2]]), 1.0), -math.exp(-math.hypot(1.0, 0.2)),
          "map_term facing theta = 3.0 with a cell just to its left behind the +-pi seam (the bearing must be wrapped)")


def test_map_term_nothing_in_view(sub):
    close(sub.map_term((0.0, 0.0, 0.0), np.zeros((0, 2)), 1.0), 0.0, "map_term with no occupied cells")
    close(sub.map_term((0.0, 0.0, 0.0), np.array([[-1.0, 0.0]]), 1.0), 0.0, "map_term with the only cell behind")


def test_map_term_matches_reference(sub):
    from provided import arena_grid, occupied_cells
    p, bounds, res = arena_grid()
    rm = ref.RewardMap(bounds, res)
    rm.refresh(p)
    cells, cert = occupied_cells(p, bounds, res), rm.certainty("geometric")
    rng = np.random.default_rng(3)
    nonzero = zero = 0
    for k in range(40):
        pose = (rng.uniform(-1.9, 1.9), rng.uniform(-2.9, 2.9), rng.uniform(-math.pi, math.pi))
        fov, rmax, w = (180.0, 90.0, 270.0, 360.0)[k % 4], (2.0, 0.5, 1.0)[k % 3], (1.0, 0.3)[k % 2]
        want = ref.MapTerm(weight=w, fov=fov, max_range=rmax)(pose, rm)
        nonzero += want != 0.0
        zero += want == 0.0
        close(sub.map_term(pose, cells, cert, weight=w, fov=fov, max_range=rmax), want,
              f"map_term(pose={np.round(pose, 3).tolist()}, fov={fov}, max_range={rmax}, weight={w}) on the env1 grid",
              atol=1e-12)
    assert nonzero > 20 and zero > 0, "grader precondition: the scenario must see obstacles in most poses, not all"


# --- shaped_reward ------------------------------------------------------------------------------
def test_shaped_reward_terminal_steps_keep_the_base(sub):
    cells = np.array([[1.0, 0.0]])
    for flags in FLAGS[1:4]:
        close(sub.shaped_reward(50.0, (0.0, 0.0, 0.0), None, cells, 1.0, *flags), 50.0,
              f"shaped_reward on a step with reached/crashed/truncated = {flags} (no map term on terminal steps)")


def test_shaped_reward_uses_the_estimated_pose(sub):
    cells = np.array([[1.0, 0.0]])
    got = sub.shaped_reward(-1.0, (0.0, 0.0, math.pi), (0.0, 0.0, 0.0), cells, 1.0, False, False, False)
    close(got, -1.0 - math.exp(-1.0), "shaped_reward must read the map from est_pose (facing the cell) "
          "rather than the true pose (facing away)")
    got = sub.shaped_reward(-1.0, (0.0, 0.0, 0.0), None, cells, 0.5, False, False, False, weight=2.0)
    close(got, -1.0 - math.exp(-1.0), "shaped_reward with est_pose = None (the true pose), weight 2, certainty 0.5")


def test_shaped_reward_matches_reference(sub):
    from provided import arena_grid, occupied_cells
    p, bounds, res = arena_grid(seed=4)
    rm = ref.RewardMap(bounds, res)
    rm.refresh(p)
    cells, cert = occupied_cells(p, bounds, res), rm.certainty("geometric")
    rng = np.random.default_rng(5)
    shaped = ref.ShapedReward(ref.ExpDistanceReward(), ref.MapTerm(weight=1.5), rm)
    for k in range(30):
        pose = np.array([rng.uniform(-1.9, 1.9), rng.uniform(-2.9, 2.9), rng.uniform(-3, 3)])
        est = pose + rng.normal(0, 0.2, 3) if k % 2 else None
        s = step(rng.uniform(0, 5), 1.0, pose, (0.0, 0.0), FLAGS[k % 4], est)
        base = ref.ExpDistanceReward()(s)
        close(sub.shaped_reward(base, pose, est, cells, cert, *FLAGS[k % 4], weight=1.5), shaped(s),
              f"shaped_reward (r_exp base, weight 1.5) at pose {np.round(pose, 3).tolist()}, flags {FLAGS[k % 4]}, "
              f"est_pose {'given' if est is not None else 'None'}", atol=1e-12)
