"""Chapters 1 (the task), 2 (MDPs), 3 (model-free control), 4 (DQN), 5 (DDPG) and 6 (particle
filters): the numbers their worked examples and exercise solutions state, checked against the
package; the page structure each chapter must have (objectives, algorithm boxes followed by the
reference code, exercises with hidden solutions, summary, equations that break and carry one
number, code that fits the column); the content each chapter must get right; and the source
excerpts the chapters print under their algorithm boxes."""

import ast
import math
import re
from pathlib import Path

import numpy as np
import pytest
import torch

from chapter_source import assert_course_structure
from slamnav.demos.source import excerpt, fold
from slamnav.rl import tabular
from slamnav.rl.ddpg import critic_target
from slamnav.rl.dqn import dqn_target
from slamnav.rl.mdp import GridWorldConfig, grid_world
from slamnav.rl.networks import soft_update_
from slamnav.rl.toy import chain_values, three_state_chain
from slamnav.sim.config import NavConfig
from slamnav.sim.odometry import Odometry
from slamnav.slam.resampling import effective_sample_size, systematic_resample

ROOT = Path(__file__).resolve().parents[1]
CHAPTERS = {1: "01_task.md", 2: "02_mdps.md", 3: "03_model_free.md", 4: "04_dqn.md",
            5: "05_ddpg.md", 6: "06_particle_filters.md"}
BOXES = {2: ["10", "11"], 3: ["1", "2"], 4: ["3"], 5: ["4"], 6: ["6"]}   # the thesis's algorithm numbers
THESIS_TAGS = {1: ["5.1"], 2: ["2.1", "2.8", "A.1", "A.2"], 3: ["2.9", "2.10"], 4: ["3.4"],
               5: ["3.12", "3.10", "3.13"], 6: []}


def source(ch: int) -> str:
    return (ROOT / "notebooks" / CHAPTERS[ch]).read_text(encoding="utf-8")


def code_cells(text: str) -> list[str]:
    return re.findall(r"```\{code-cell\} ipython3\n(.*?)```", text, flags=re.S)


def prose(text: str) -> str:
    return re.sub(r"```\{code-cell\}.*?```", "", text, flags=re.S)


def displays(text: str) -> list[str]:
    """Every display equation: ``$$ … $$`` blocks and amsmath environments."""
    body = prose(text)
    found = re.findall(r"\$\$(.*?)\$\$", body, flags=re.S)
    found += re.findall(r"\\begin\{(equation\*?|align\*?)\}(.*?)\\end\{\1\}", body, flags=re.S)
    return [f if isinstance(f, str) else f[1] for f in found]


# --- structure of every chapter ------------------------------------------------------------


@pytest.mark.parametrize("ch", sorted(CHAPTERS))
def test_chapter_has_objectives_summary_and_three_exercises_with_hidden_solutions(ch):
    text = source(ch)
    top = text.split("```{code-cell}")[0]
    assert "```{admonition} Learning objectives" in top, "the objectives open the chapter"
    objectives = top.split("```{admonition} Learning objectives")[1].split("```")[0]
    assert 3 <= len(re.findall(r"^- ", objectives, flags=re.M)) <= 5
    assert "Before you start" in objectives and "</book/notation>" in objectives
    assert_course_structure(text)
    kinds = " ".join(re.findall(r"^\*\((Pencil|Predict, then run|Code)[.;]", text, flags=re.M))
    assert all(k in kinds for k in ("Pencil", "Predict, then run", "Code")), kinds


@pytest.mark.parametrize("ch", sorted(BOXES))
def test_chapter_boxes_its_algorithms_in_the_thesis_numbering_with_code_after(ch):
    text = source(ch)
    titles = re.findall(r"^:::\{prf:algorithm\} (.*)$", text, flags=re.M)
    for want in BOXES[ch]:
        assert any(t.startswith(f"{want} (") for t in titles), f"no box 'Algorithm {want} (…)': {titles}"
    assert all(":nonumber:" in b.split(":::")[0] for b in text.split(":::{prf:algorithm}")[1:]), \
        "boxes carry the thesis's number in their title, not sphinx-proof's own"
    last_box = text.rindex(":::{prf:algorithm}")
    after = text[last_box:]
    assert after.index("```{code-cell}") < after.index("\n## "), "code follows the box"
    assert "show_source(" in after.split("\n## ")[0], "the code cell shows the reference code"
    assert "inspect.getsource" not in text and "getsource(" not in text


@pytest.mark.parametrize("ch", sorted(CHAPTERS))
def test_equations_carry_one_number_break_and_code_fits_the_column(ch):
    text = source(ch)
    assert "\\begin{equation}" not in text and "\\begin{align}" not in text
    assert not re.search(r"^\$\$ *\(", text, flags=re.M), "no MyST label after a display"
    for block in re.findall(r"\$\$(.*?)\$\$", prose(text), flags=re.S):
        assert not ("\\tag" in block and "\\\\" in block), "a multi-line $$ cannot take a tag"
    tags = [t for d in displays(text) for t in re.findall(r"\\tag\{([^}]*)\}", d)]
    assert sorted(tags) == sorted(THESIS_TAGS[ch]), "thesis numbers, each once"
    for d in displays(text):
        longest = max(len(line) for line in d.strip().splitlines())
        assert longest <= 110, f"a display line of {longest} characters: break it"
    for cell in code_cells(text):
        lines = [ln for ln in cell.splitlines() if not ln.startswith(":")]
        # the page's code column holds about 77 characters at 1280 px
        assert all(len(ln) <= 76 for ln in lines), max(lines, key=len)
        assert len([ln for ln in lines if ln.strip()]) <= 25


@pytest.mark.parametrize("ch", sorted(CHAPTERS))
def test_figures_are_drawn_for_the_column(ch):
    """Every explicit figure size and panel row the chapter asks for fits the 688-px column:
    ``Figure(w, …)`` and ``width=`` at most 700 px; scenes at most 4 m × 60 px/m per panel."""
    for cell in code_cells(source(ch)):
        for w in re.findall(r"Figure\((\d+)", cell) + re.findall(r"width=(\d+)", cell):
            assert int(w) <= 700, f"a figure {w} px wide in: {cell[:60]}"
        if "cols=2" in cell:
            assert all(int(w) <= 340 for w in re.findall(r"width=(\d+)", cell)), cell[:60]


def test_the_3d_scene_is_shown_without_the_iframe_warning():
    text = source(1)
    assert "HTML(scene_iframe" not in text, "IPython warns when HTML() holds an <iframe>"
    assert 'display({"text/html": html}, raw=True)' in text


def test_symbols_follow_the_notation_page():
    # odometry noise is beta (alpha is a step size); d is the distance to the target only
    assert "\\alpha_1 \\delta" not in source(1) and "\\beta_1 \\delta" in source(1)
    eq51 = [d for d in displays(source(1)) if "\\tag{5.1}" in d][0]
    assert "x_t" not in eq51 and "p_t" not in eq51, "x_t is the pose, p_t the position"
    assert "(1 - d_i)" not in source(5) and "\\text{done}_i" in source(5)
    assert "d_{\\text{hit}}" not in source(6) and "\\varepsilon" not in source(6)
    assert "\\Delta_{\\text{tol}}" in source(2)


# --- content each chapter must get right -------------------------------------------------------


def test_ddpg_chapter_says_which_actor_the_target_uses_and_matches_its_run():
    text = source(5)
    eq310 = text.split("\\tag{3.10}")[0].rsplit("$$", 1)[1]
    assert "\\pi'(s_{t+1}" in eq310, "eq. 3.10 as the code computes it: the target actor"
    assert "the *online* actor" in text and "Lillicrap" in text
    assert "levels off near" not in text, "the mean batch Q of this run does not level off"
    assert "about −150 (balanced)" not in text and "(balanced)" not in text
    assert "per episode" in text and "does not level off" in text
    assert "episodes.csv\").read_text()" not in text, "no raw CSV on the page"


def test_ddpg_reference_update_bootstraps_from_the_target_actor():
    src = excerpt(__import__("slamnav.rl.ddpg", fromlist=["DDPG"]).DDPG.reference_update)
    assert "self.critic_target(s_next, self.actor_target(s_next))" in src.replace("\n", " ")\
        .replace("  ", " ") or "self.actor_target(s_next)" in src


def test_policy_iteration_box_loops_until_stable():
    box = source(2).split("11 (Policy iteration)")[1].split(":::")[0]
    assert "**until** $\\textit{stable}$" in box


# --- numbers stated in the text and the solutions ---------------------------------------------


def test_ch1_noise_per_step_and_after_100_straight_steps():
    b1, b2, b3, b4 = NavConfig().odom_noise
    assert (b1, b2, b3, b4) == (0.05, 0.02, 0.05, 0.02)
    assert math.sqrt(b3) * 0.05 == pytest.approx(0.0112, abs=5e-5)
    assert math.sqrt(b2) * 0.05 == pytest.approx(0.00707, abs=5e-6)
    assert math.sqrt(200 * b2) * 0.05 == pytest.approx(0.1)
    heading, distance = [], []
    for seed in range(600):
        odo = Odometry((b1, b2, b3, b4), np.random.default_rng(seed))
        odo.reset((0.0, 0.0, 0.0))
        for k in range(100):
            pose = odo.update(np.array([0.05 * k, 0.0, 0.0]), np.array([0.05 * (k + 1), 0.0, 0.0]))
        heading.append(pose[2])
        distance.append(math.hypot(pose[0], pose[1]))
    assert np.std(heading) == pytest.approx(0.1, rel=0.1)
    assert np.std(distance) == pytest.approx(0.112, rel=0.1)


def test_ch2_corridor_by_hand_and_the_slippery_exercise():
    chain = three_state_chain(gamma=0.9, step_cost=0.1)
    V = np.zeros(3)
    sweeps = []
    for _ in range(3):
        for s in (0, 1):
            V[s] = max(chain.P[s, a] @ (chain.R[s, a] + chain.gamma * V) for a in (0, 1))
        sweeps.append(V[:2].copy())
    np.testing.assert_allclose(sweeps, [[-0.1, 1.0], [0.8, 1.0], [0.8, 1.0]])
    r = tabular.value_iteration(three_state_chain(slip=0.2))
    np.testing.assert_allclose(r.V[:2], [0.713, 0.951], atol=5e-4)
    np.testing.assert_allclose(r.V[:2], chain_values(slip=0.2))
    assert r.policy[:2].tolist() == [1, 1], "always right, as the exercise assumes"


def test_ch2_slip_prediction():
    room = ["S..#....", ".#.#.##.", ".#...#G.", "...X...."]
    out = {}
    for slip in (0.1, 0.3, 0.5):
        w = grid_world(room, GridWorldConfig(slip=slip, gamma=0.95))
        r = tabular.value_iteration(w.mdp)
        out[slip] = (r.V[w.start_state], len(r.log["delta"]), w.render_policy(r.policy).split("\n"))
    assert out[0.1][0] > 0 > out[0.3][0] > out[0.5][0]
    assert out[0.1][1] < out[0.3][1] < out[0.5][1], "more slip, more sweeps"
    assert out[0.1][2][2][3] == ">" and out[0.5][2][2][3] == "^", "above the hazard"


def test_ch3_one_transition_and_the_cliff_value():
    assert 0.5 * (-0.01 + 0.99 * 0.2) == pytest.approx(0.094)
    assert 0.5 * (-0.01 + 0.99 * 0.5) == pytest.approx(0.2425)
    world = grid_world(["........"] * 3 + ["SXXXXXXG"],
                       GridWorldConfig(gamma=0.99, reward_step=-0.01, reward_crashed=-1.0))
    v = tabular.value_iteration(world.mdp).V[world.start_state]
    assert v == pytest.approx(2 * 0.99 ** 8 - 1) and v == pytest.approx(0.845, abs=5e-4)


def test_ch3_epsilon_greedy_shares():
    row, rng = np.array([0.3, 0.7, 0.7, 0.1]), np.random.default_rng(0)
    counts = np.bincount([tabular.epsilon_greedy(row, 0.2, rng) for _ in range(20000)], minlength=4)
    np.testing.assert_allclose(counts / 20000, [0.05, 0.45, 0.45, 0.05], atol=0.015)


def test_ch4_targets_bound_and_huber_gradient():
    y = dqn_target(torch.tensor([[1.0], [1.0]]), torch.tensor([[0.0], [1.0]]),
                   torch.tensor([[2.0, 3.5], [2.0, 3.5]]), gamma=0.99)
    np.testing.assert_allclose(y.flatten().numpy(), [4.465, 1.0], rtol=1e-6)
    assert (4.0 - 4.465) ** 2 == pytest.approx(0.216, abs=5e-4)
    assert (1 - 0.99 ** 20) / (1 - 0.99) == pytest.approx(18.2, abs=0.05)
    q = torch.tensor([10.0], requires_grad=True)
    torch.nn.functional.huber_loss(q, torch.tensor([5.0]), delta=1.0).backward()
    assert q.grad.item() == pytest.approx(1.0)


def test_ch5_gradient_steps_soft_update_half_life_and_masked_target():
    theta = 0.0
    for want in (0.4, 0.72, 0.976):
        theta += 0.1 * (-2 * (theta - 2.0))
        assert theta == pytest.approx(want)
    for tau, k in ((1e-3, 693), (5e-3, 138)):
        assert math.log(2) / -math.log(1 - tau) == pytest.approx(k, abs=0.5)
        target, online = [torch.zeros(1)], [torch.ones(1)]
        for _ in range(k):
            soft_update_(target, online, tau)
        assert target[0].item() == pytest.approx(0.5, abs=2e-3)
    y = critic_target(torch.tensor([[-1.0], [-1.0]]), torch.tensor([[1.0], [0.0]]),
                      torch.tensor([[-50.0], [-50.0]]), 0.99)
    np.testing.assert_allclose(y.flatten().numpy(), [-1.0, -50.5])


class _FixedU:
    """A generator stand-in whose ``random()`` returns ``u`` (systematic resampling draws once)."""

    def __init__(self, u):
        self.u = u

    def random(self):
        return self.u


def test_ch6_four_particles_and_the_neff_exercise():
    w = np.array([0.1, 0.2, 0.6, 0.1])
    assert effective_sample_size(np.log(w)) == pytest.approx(2.38, abs=5e-3)
    assert systematic_resample(w, _FixedU(0.5)).tolist() == [1, 2, 2, 2]
    assert effective_sample_size(np.log([0.7, 0.1, 0.1, 0.1])) == pytest.approx(1.92, abs=5e-3)
    assert effective_sample_size(np.log(np.full(4, 0.25))) == pytest.approx(4.0)
    assert effective_sample_size(np.log([1.0, 1e-300, 1e-300, 1e-300])) == pytest.approx(1.0)


def test_ch6_systematic_resampling_solution_matches_the_package():
    def mine(weights, rng):
        n = len(weights)
        pointers = (rng.random() + np.arange(n)) / n
        cumulative = np.cumsum(weights)
        cumulative[-1] = 1.0
        return np.searchsorted(cumulative, pointers, side="right")

    for seed in range(20):
        weights = np.random.default_rng(seed).dirichlet(np.ones(50))
        assert np.array_equal(mine(weights, np.random.default_rng(seed + 100)),
                              systematic_resample(weights, np.random.default_rng(seed + 100)))


# --- the excerpts under the boxes --------------------------------------------------------------


def _shown(ch: int) -> list[tuple]:
    return re.findall(r'show_source\(([\w.]+)(?:, first="([^"]*)")?(?:,\s*last="([^"]*)")?\)',
                      source(ch))


@pytest.mark.parametrize("ch", sorted(BOXES))
def test_every_excerpt_a_chapter_prints_fits_the_column_and_has_no_docstring(ch):
    import slamnav.rl.ddpg  # noqa: F401  (the names the chapters pass)
    from slamnav.rl.dqn import DQN
    from slamnav.rl.ddpg import DDPG
    from slamnav.slam import reference as ref
    from slamnav.slam.mcl import MCL
    names = {"tabular": tabular, "DQN": DQN, "DDPG": DDPG, "ref": ref, "MCLClass": MCL}
    shown = _shown(ch)
    assert shown
    for name, first, last in shown:
        head, *rest = name.split(".")
        obj = names[head]
        for part in rest:
            obj = getattr(obj, part)
        text = excerpt(obj, first=first or None, last=last or None)
        lines = text.splitlines()
        assert len(lines) <= 30, f"{name}: {len(lines)} lines"
        assert '"""' not in text
        # folded at 76 columns where Python allows a break; an output wraps on the page,
        # so a line that cannot break may run a little longer
        assert max(map(len, lines)) <= 88, max(lines, key=len)


def test_fold_keeps_code_valid_and_moves_long_comments():
    src = ("def f(a, b):\n"
           "    x = some_function(a, another_function(b, 3), keyword_argument=12345, more=678)  # a comment\n"
           "    # " + "word " * 30 + "\n"
           "    return x\n")
    out = fold(src, 60)
    ast.parse(out)
    assert all(len(ln) <= 60 for ln in out.splitlines())
    assert "# a comment" in out and "word" in out


def test_excerpt_selects_lines_and_names_its_source():
    text = excerpt(tabular.sarsa, first="for steps in", last="break")
    assert text.startswith("# from slamnav.rl.tabular.sarsa\nfor steps in")
    assert text.rstrip().endswith("break") and "Q[s2, a2]" in text
    with pytest.raises(ValueError, match="first: no line"):
        excerpt(tabular.sarsa, first="no such line")


def test_three_state_chain_rejects_a_bad_slip():
    with pytest.raises(ValueError, match="slip"):
        three_state_chain(slip=1.0)
