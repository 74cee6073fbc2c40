"""Chapters 7 (RBPF SLAM), 8 (reward shaping), 9 (exploration) and 11 (sim-to-real): the
numbers their text and exercise solutions state, checked against the package, and the page
structure each chapter must have (objectives, algorithm boxes, exercises with hidden solutions,
summary, equations and code that fit the column)."""

import ast
import math
import re
from pathlib import Path

import numpy as np
import pytest

from chapter_source import assert_course_structure

ROOT = Path(__file__).resolve().parents[1]
CHAPTERS = {7: "07_rbpf_slam.md", 8: "08_reward_shaping.md", 9: "09_exploration.md",
            11: "11_sim_to_real.md"}


def source(ch: int) -> str:
    return (ROOT / "notebooks" / CHAPTERS[ch]).read_text(encoding="utf-8")


def code_cells(text: str) -> list[str]:
    return re.findall(r"```\{code-cell\} ipython3\n(.*?)```", text, flags=re.S)


# --- structure of every chapter ------------------------------------------------------------


@pytest.mark.parametrize("ch", sorted(CHAPTERS))
def test_chapter_has_objectives_summary_and_three_exercises_with_hidden_solutions(ch):
    assert_course_structure(source(ch))


@pytest.mark.parametrize("ch, title", [(7, "(RBPF update"), (9, "8 ("), (11, "9 (")])
def test_chapter_boxes_its_algorithm_and_shows_the_code_after_it(ch, title):
    text = source(ch)
    m = re.search(r"^:::\{prf:algorithm\} (.*)$", text, flags=re.M)
    assert m and m.group(1).startswith(title)
    after = text[m.end():]
    assert after.index("```{code-cell}") < after.index("\n## "), "code follows the box"
    assert "inspect.getsource" not in text, "short functions are shown with show_code"


@pytest.mark.parametrize("ch", sorted(CHAPTERS))
def test_equations_carry_one_number_and_code_fits_the_column(ch):
    text = source(ch)
    assert "\\begin{equation}" not in text and "\\begin{align}" not in text
    assert not re.search(r"^\$\$ *\(", text, flags=re.M), "no MyST label after a display"
    for block in re.findall(r"\$\$(.*?)\$\$", text, flags=re.S):
        assert not ("\\tag" in block and "\\\\" in block), "a multi-line $$ cannot take a tag"
    for cell in code_cells(text):
        lines = cell.splitlines()
        assert len(lines) <= 25, lines[0]
        assert max(map(len, lines)) <= 77, max(lines, key=len)


@pytest.mark.parametrize("ch", sorted(CHAPTERS))
def test_figures_are_drawn_for_the_688_px_column(ch):
    text = source(ch)
    widths = [int(w) for w in re.findall(r"Figure\((\d+),", text)]
    widths += [int(w) for w in re.findall(r"size=\((\d+),", text)]
    assert widths and max(widths) <= 700


def test_chapter_8_keeps_gamma_for_the_discount():
    text = source(8)
    assert "\\kappa" in text and "e^{\\gamma" not in text
    assert "\\lambda^m" in text and "\\lambda_m" not in text


# --- chapter 7: the worked update and the exercises ----------------------------------------


def test_ch7_worked_update_by_hand():
    from slamnav.slam import reference as ref
    x = np.array([-0.05, 0.0, 0.05])
    poses = np.stack([x, np.zeros(3), np.zeros(3)], axis=1)
    p = np.array([[0.1, 0.6, 0.3], [0.05, 0.1, 0.05]])
    mean, cov, log_eta = ref.gaussian_proposal(np.stack([poses, poses]), np.log(p))
    assert mean[0, 0] == pytest.approx(0.01)
    assert cov[0, 0, 0] == pytest.approx(0.0009)
    assert math.exp(log_eta[0]) == pytest.approx(1.0)
    log_w = ref.proposal_log_weight(np.log(p))
    assert np.exp(log_w) == pytest.approx([1 / 3, 1 / 15])
    assert np.exp(ref.normalize_log_weights(log_w)) == pytest.approx([5 / 6, 1 / 6])
    assert ref.effective_sample_size(log_w) == pytest.approx(36 / 26)
    parents, _ = ref.selective_resample(log_w, 0.5, np.random.default_rng(0))
    assert parents is None, "n_eff 1.38 is not below N/2 = 1"


def test_ch7_exercise_neff():
    from slamnav.slam import reference as ref
    with np.errstate(divide="ignore"):
        a = ref.effective_sample_size(np.log([0.5, 0.25, 0.25, 0.0]))
    b = ref.effective_sample_size(np.log([0.7, 0.1, 0.1, 0.1]))
    assert a == pytest.approx(1 / 0.375) and a >= 2
    assert b == pytest.approx(1 / 0.52) and b < 2


def test_ch7_exercise_proposal():
    from slamnav.slam import reference as ref
    x = np.array([-0.05, 0.0, 0.05])
    poses = np.stack([x, np.zeros(3), np.zeros(3)], axis=1)[None]
    for scale in (1.0, 2.0):
        mean, cov, _ = ref.gaussian_proposal(poses, np.log(scale * np.array([[0.1, 0.6, 0.3]])))
        assert mean[0, 0] == pytest.approx(0.01) and cov[0, 0, 0] == pytest.approx(0.0009)
    log_w = ref.proposal_log_weight(np.log([[0.2, 1.2, 0.6], [0.05, 0.1, 0.05]]))
    assert np.exp(ref.normalize_log_weights(log_w))[0] == pytest.approx(10 / 11)
    mean, cov, _ = ref.gaussian_proposal(poses, np.log([[0.3, 0.3, 0.3]]))
    assert mean[0, 0] == pytest.approx(0.0, abs=1e-12)
    assert cov[0, 0, 0] == pytest.approx(2 * 0.05 ** 2 / 3)


# --- chapter 8: the sweep point, the step by hand, the returns -----------------------------


def test_ch8_heading_sweep_point_is_free_and_04_m_from_the_frontal_obstacle():
    from slamnav.sim import load_layout
    from slamnav.teaching import HEADING_SWEEP_POINT
    env1 = load_layout("env1")
    x, y = HEADING_SWEEP_POINT
    assert env1.is_free(x, y)
    assert float(env1.clearance(np.array([x, y]))) == pytest.approx(0.4)
    front = min(env1.boxes, key=lambda b: math.hypot(b.center[0] - x, b.center[1] - y))
    assert tuple(front.center) == (0.0, -0.5), "the nearest obstacle is the frontal box"
    near_face = front.center[1] - front.size[1] / 2
    assert abs(front.center[0] - x) < front.size[0] / 2 and near_face - y == pytest.approx(0.4)
    text = source(8)
    assert "HEADING_SWEEP_POINT" in text and "(0.0, -0.6)" not in text


def test_ch8_one_step_by_hand():
    import slamnav.rewards as R
    from slamnav.teaching import step_input
    s = step_input(0.95, 1.0, pose=(0.05, 0.0, 0.0), target=(1.0, 0.0))
    assert R.ExpDistanceReward()(s) == pytest.approx(1 - math.exp(0.3 * 0.95))
    assert round(R.ExpDistanceReward()(s), 3) == -0.330
    assert R.DiffDistanceReward()(s) == pytest.approx(1.0)
    rm = R.RewardMap(bounds=(0.25, -0.25, 1.25, 0.25), resolution=0.5)
    rm.refresh(np.array([[0.9, 0.9]]))
    assert rm.cells.tolist() == [[0.5, 0.0], [1.0, 0.0]]
    r_map = R.MapTerm()(np.array([0.0, 0.0, 0.0]), rm)
    assert r_map == pytest.approx(-0.9 * (math.exp(-0.5) + math.exp(-1.0)) / 2)
    assert round(r_map, 3) == -0.438


def test_ch8_stand_still_and_drive_returns():
    import slamnav.rewards as R
    from slamnav.teaching import discounted_return
    stand = np.full(1001, 3.0)
    drive = np.append(np.arange(3.0, 0.2, -0.05), 0.15)
    g = 0.99
    exp_stand = discounted_return(R.ExpDistanceReward(), stand, "timeout")
    lit_stand = discounted_return(R.DiffDistanceReward(heading="literal"), stand, "timeout")
    assert exp_stand == pytest.approx((1 - math.exp(0.9)) * (1 - g ** 999) / (1 - g) - 50 * g ** 999)
    assert lit_stand == pytest.approx(0.1 * math.pi * (1 - g ** 999) / (1 - g) - 50 * g ** 999)
    assert round(exp_stand) == -146 and round(lit_stand) == 31
    assert round(discounted_return(R.DiffDistanceReward(heading="literal"), drive, "reached")) == 85
    assert abs(discounted_return(R.DiffDistanceReward(), stand, "timeout")) < 0.01
    with pytest.raises(ValueError, match="outcome"):
        discounted_return(R.ExpDistanceReward(), stand, "crash")


def test_ch8_literal_certainty_silences_the_map_term():
    import slamnav.rewards as R
    from slamnav.sim import load_layout
    from slamnav.teaching import HEADING_SWEEP_POINT
    from slamnav.viz.figures_maps import probabilities_from_layout
    env1 = load_layout("env1")
    rm = R.RewardMap(env1.bounds, 0.05)
    rm.refresh(probabilities_from_layout(env1, resolution=0.05))
    pose = np.array([*HEADING_SWEEP_POINT, math.pi / 2])
    assert R.MapTerm(certainty="literal")(pose, rm) == 0.0
    assert R.MapTerm()(pose, rm) < -0.1


def test_ch8_steeper_decay_widens_the_bowl():
    import slamnav.rewards as R
    from slamnav.viz.figures_maps import reward_manifold
    spans = []
    for kappa in (0.3, 0.6):
        v, _ = reward_manifold("env1", reward=R.ExpDistanceReward(gamma=kappa), step=0.25)
        spans.append(np.nanmax(v) - np.nanmin(v))
    assert spans[1] > 2 * spans[0]


def test_ch8_figures_take_a_size_and_draw_the_surface_with_axes():
    from slamnav.sim import load_layout
    from slamnav.viz import figures_maps as FM
    from slamnav.viz.meshcat_surface import reward_surface
    fig = FM.reward_manifold_figure("env1", panels=("plain", "shaped"), size=(680, 480), step=0.25)
    assert fig.to_array().shape[:2] == (480, 680) and len(fig.values) == 2
    assert len(FM.reward_manifold_figure("env1", step=0.25).values) == 3, "default unchanged"
    with pytest.raises(ValueError, match="panels"):
        FM.reward_manifold_figure("env1", panels=("nope",), step=0.25)
    env1 = load_layout("env1")
    surface = reward_surface(env1, FM.THESIS_TARGET, resolution=0.25)
    img = FM.surface_figure(surface, env1, size=(520, 600)).to_array()
    assert img.shape[:2] == (600, 520)
    colours = np.unique(img.reshape(-1, 3), axis=0)
    assert len(colours) > 50, "a heatmap with a colour bar, not a flat image"


# --- chapter 9 ------------------------------------------------------------------------------


def test_ch9_ou_by_hand_and_stationary_std():
    from slamnav.rl import noise as N
    ou = N.OrnsteinUhlenbeckNoise(1, np.random.default_rng(0), sigma=0.0, theta=0.15)
    ou.x[:] = 1.0
    xs = [ou.sample()[0] for _ in range(7)]
    assert xs[0] == pytest.approx(math.exp(-0.15)) and round(xs[0], 3) == 0.861
    assert round(xs[1], 3) == 0.741
    for dt in (1.0, 0.2, 3.0):
        ou = N.OrnsteinUhlenbeckNoise(1, np.random.default_rng(0), sigma=0.2, theta=0.15, dt=dt)
        assert ou.stationary_std == pytest.approx(0.2 / math.sqrt(0.3))
    assert round(0.2 / math.sqrt(0.3), 3) == 0.365
    # the Euler step's variance, as the solution derives it: sigma^2 dt / (1 - (1 - nu dt)^2)
    dt = 2.0
    euler = N.OrnsteinUhlenbeckNoise(1, np.random.default_rng(1), sigma=0.2, theta=0.15, dt=dt,
                                     discretisation="euler")
    x = np.array([euler.sample()[0] for _ in range(40_000)])
    v = 0.04 * dt / (1 - (1 - 0.15 * dt) ** 2)
    assert x[500:].var() == pytest.approx(v, rel=0.08)


def test_ch9_printed_distance_is_rms_over_sqrt2_and_settles_sigma_higher():
    import dataclasses
    import torch
    from slamnav.rl import noise as N
    from slamnav.rl.ddpg import DDPG, DDPGConfig
    a, b = torch.tensor([[0.1, 0.2], [0.3, -0.1]]), torch.zeros(2, 2)
    assert N.action_distance(a, b, "rms") / N.action_distance(a, b, "thesis") == pytest.approx(
        math.sqrt(2))
    torch.set_num_threads(1)
    settled = {}
    for form in ("rms", "thesis"):
        pn = dataclasses.replace(DDPGConfig().param_noise, distance_form=form)
        cfg = DDPGConfig(hidden=(64, 64, 64), actor_norm="layer", noise="param",
                         buffer_size=1000, param_noise=pn)
        agent, rng = DDPG(14, (0.0, -1.0), (0.25, 1.0), cfg, seed=0), np.random.default_rng(0)
        for _ in range(500):
            s = np.concatenate([rng.uniform(0.2, 2.0, 10), [rng.uniform(0, 7),
                                rng.uniform(-np.pi, np.pi)], rng.uniform((0, -1), (0.25, 1))])
            s = s.astype(np.float32)
            agent.observe(s, agent.act(s), 0.0, s, False)
        settled[form] = [agent.adapt_param_noise()["param_sigma"] for _ in range(400)][-1]
    assert settled["thesis"] > settled["rms"]


# --- chapter 11 -----------------------------------------------------------------------------


def test_ch11_difference_by_hand():
    diff = np.array([-0.04, -0.06, -0.05])
    before, after = np.mean(diff ** 2), np.mean((diff - diff.mean()) ** 2)
    assert diff.mean() == pytest.approx(-0.05)
    assert before == pytest.approx(0.0025667, abs=1e-6) and after == pytest.approx(0.0000667, abs=1e-6)
    assert round(100 * (1 - after / before)) == 97


def test_ch11_trajectory_distance_exercise():
    from slamnav.sim2real.transfer import trajectory_distance
    x = np.linspace(0, 1, 11)
    P, Q = np.c_[x, 0 * x], np.c_[x, 0 * x + 0.1]
    assert trajectory_distance(P, Q) == pytest.approx(0.1)
    assert trajectory_distance(P, Q[:6]) > 0.1


def test_ch11_zero_gap_twin_repeats_the_training_episode():
    import gymnasium as gym
    from slamnav.sim.episode import record_episode, seek_target
    from slamnav.sim2real.gap import RealityGap
    from slamnav.sim2real.transfer import trajectory_distance
    sim = gym.make("slamnav/Nav-Env1-v0")
    twin = gym.make("slamnav/Nav-Env1-Real-v0", gap=RealityGap.zero())
    a = record_episode(sim, seek_target, seed=0, options={"target": (1.5, 2.5)})
    b = record_episode(twin, seek_target, seed=0, options={"target": (1.5, 2.5)})
    assert (a.outcome, a.steps) == (b.outcome, b.steps)
    assert trajectory_distance(a.poses[:, :2], b.poses[:, :2]) == pytest.approx(0.0, abs=1e-9)


# --- the teaching helpers -------------------------------------------------------------------


def test_show_code_strips_the_docstring_and_wraps_at_the_width():
    from slamnav.slam.rbpf import RBPF
    from slamnav.teaching import code_of
    text = code_of(RBPF._resample, width=70)
    assert '"""' not in text and "def _resample" in text
    assert max(map(len, text.splitlines())) <= 70
    ast.parse(text)                      # the folded code still runs as written
    assert '"""' in code_of(RBPF._resample, docstring=True)


def test_fold_breaks_after_a_bracket_where_no_comma_fits_and_rejoins_long_statements():
    from slamnav.demos.source import fold
    src = ("def f():\n"
           "    result_name, other = some_object.method_name(first_argument, second,\n"
           "                                                 third_argument)\n")
    text = fold(src, 60)
    assert text.splitlines()[1].endswith("some_object.method_name(")
    assert text.splitlines()[2] == "        first_argument, second, third_argument)"
    assert max(map(len, text.splitlines())) <= 60 and ast.parse(text)
    kept = "def g():\n    x = h(a,  # a comment keeps the author's lines\n          b)\n"
    assert fold(kept, 60) == kept
