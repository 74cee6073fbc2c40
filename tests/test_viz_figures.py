"""The thesis's figure types (slamnav.viz.figures) and the `slamnav figures` command.

Most tests write small synthetic run and sweep directories with hand-chosen numbers, so every
expected value is known exactly: a figure must put its data where its axes say (``ax.to_px``)
in the colours the figure gave them. As in the plot tests, only decoded pixels are compared,
never PNG bytes or the pixels of text. The last test trains a tiny sweep (the ``tiny``
profile: 4 episodes of 30 steps instead of the thesis's 2000 × 1000, so it runs in seconds)
and checks, in a fresh interpreter, that drawing every figure type never imports matplotlib.
"""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from slamnav.rewards import ExpDistanceReward, MapTerm, RewardMap
from slamnav.viz import figures as F
from slamnav.viz import figures_data as D
from slamnav.viz import figures_cli
from slamnav.viz.plot import apply_colormap, blend

REPO = Path(__file__).resolve().parents[1]
WHITE = (255, 255, 255)


def has_color(img, px, py, color, radius=1, tol=0):
    c, r = int(round(float(px))), int(round(float(py)))
    patch = img[max(r - radius, 0): r + radius + 1, max(c - radius, 0): c + radius + 1].astype(int)
    return bool(np.any(np.all(np.abs(patch - np.asarray(color)) <= tol, axis=-1)))


def pixel(img, px, py):
    return tuple(int(v) for v in img[int(round(float(py))), int(round(float(px)))])


# --- synthetic run directories ------------------------------------------------------------------


def write_config(d: Path, name="run", layout="env1", reward="exp"):
    from slamnav.config import load_config, to_toml
    d.mkdir(parents=True, exist_ok=True)
    cfg = load_config("thesis", [f"env={layout}", f"reward={reward}", f'name="{name}"', "map_term=false"])
    (d / "config.toml").write_text(to_toml(cfg))


def write_episodes(d: Path, outcomes, steps=10):
    rows, total, crashes = ["episode,steps,total_steps,outcome,return,collisions,wall_time"], 0, 0
    for k, o in enumerate(outcomes, 1):
        total += steps
        crashes += o == "crashed"
        rows.append(f"{k},{steps},{total},{o},-1.0,{crashes},{0.1 * k:.1f}")
    (d / "episodes.csv").write_text("\n".join(rows) + "\n")


def write_csv(path: Path, header, rows):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(",".join(header) + "\n" + "".join(",".join(str(v) for v in r) + "\n" for r in rows))


def write_evaluation(d: Path, targets, outcomes, trajectories, layout="env1", suffix=""):
    per = [{"target": list(map(float, t)), "outcome": o, "actions": len(tr) - 1,
            "path_length": float(np.linalg.norm(np.diff(tr, axis=0), axis=1).sum())}
           for t, o, tr in zip(targets, outcomes, trajectories)]
    ev = {"success_ratio": sum(o == "reached" for o in outcomes) / len(outcomes), "actions_mean": 5.0,
          "actions_std": 1.0, "layout": layout, "per_target": per}
    (d / f"evaluation{suffix}.json").write_text(json.dumps(ev))
    pts = np.vstack(trajectories)
    offsets = np.cumsum([0] + [len(t) for t in trajectories])
    np.savez(d / f"evaluation{suffix}_trajectories.npz", points=pts, offsets=offsets,
             targets=np.array(targets, float), outcomes=np.array(outcomes))


TARGETS = [(-1.5, 2.5), (1.5, -1.5), (-1.2, -2.0)]


def straight(a, b, n=20):
    return np.linspace(a, b, n)


def make_run(d: Path, name="run", outcomes=None, q=None, success=None, tour=True, sim2real=True,
             reward="exp", eval_outcomes=("reached", "crashed", "reached"), bend=0.0):
    """A complete synthetic run directory (every file the figures read)."""
    write_config(d, name, reward=reward)
    write_episodes(d, outcomes or ["crashed", "timeout", "reached", "reached"])
    write_csv(d / "q_values.csv", ["total_steps", "mean_q"], q or [(10, -1.0), (20, -0.5), (30, 0.5)])
    write_csv(d / "success_ratio.csv", ["episode", "success_ratio"], success or [(2, 0.0), (4, 1.0)])
    start = np.array([0.0, -2.3])
    trajs = [straight(start, np.array(t) + [bend, 0.0]) for t in TARGETS]
    write_evaluation(d, TARGETS, list(eval_outcomes), trajs)
    if tour:
        (d / "tour_tour.json").write_text(json.dumps({"completed": False, "waypoints": 10, "reached": 1,
                                                      "failed_at": 2, "failure": "crashed",
                                                      "distance": 2.5, "actions": 40, "layout": "tour"}))
        np.save(d / "tour_tour_trajectory.npy", np.array([[-2.2, -2.2], [-2.2, -0.8], [-1.5, -1.5], [-1.0, -2.0]]))
    if sim2real:
        write_csv(d / "sim2real" / "losses.csv", ["iteration", "epoch", "train_loss", "val_loss"],
                  [(i, e, 1.0 / (e + 1) + i, 1.2 / (e + 1) + i) for i in range(2) for e in range(3)])
        write_csv(d / "sim2real" / "iterations.csv", ["iteration", "mismatch", "success_ratio"],
                  [(0, 0.3, 0.5), (1, 0.1, 0.8)])
        sim = [straight([0, 0], end) for end in ([1, 1], [-1, 1], [1, 0.5], [-1, 0.5])]
        real = [s + [0.1, 0.0] for s in sim]
        np.savez(d / "sim2real" / "trajectories.npz", real_points=np.vstack(real),
                 real_offsets=np.cumsum([0] + [len(r) for r in real]), sim_points=np.vstack(sim),
                 sim_offsets=np.cumsum([0] + [len(s) for s in sim]),
                 targets=np.array([[1, 1], [-1, 1], [1, 0.5], [-1, 0.5]], float), iteration=np.array([0, 0, 2, 2]))
    return d


# --- the statistics -----------------------------------------------------------------------------


def test_rolling_ratio_hand_computed():
    np.testing.assert_allclose(D.rolling_ratio([1, 0, 1, 1, 0], 2), [1, 0.5, 0.5, 1, 0.5])
    np.testing.assert_allclose(D.rolling_ratio([1, 0, 1, 1, 0], 10), [1, 0.5, 2 / 3, 0.75, 0.6])
    assert D.default_window(2000) == 50 and D.default_window(40) == 4 and D.default_window(4) == 1
    with pytest.raises(ValueError, match="window"):
        D.rolling_ratio([1], 0)


def test_seed_interval_is_the_t_interval_of_the_mean():
    values = np.array([[1.0, 2.0, np.nan], [3.0, 2.0, np.nan], [5.0, np.nan, np.nan]])
    mean, lo, hi, n = D.seed_interval(values)
    half = 4.302652729911275 * 2.0 / math.sqrt(3)     # t_{0.975, 2} · s / √n with s = 2
    assert n.tolist() == [3, 2, 0]
    assert mean[0] == pytest.approx(3.0) and hi[0] - mean[0] == pytest.approx(half)
    assert mean[1] == lo[1] == hi[1] == 2.0           # s = 0: no spread
    assert math.isnan(mean[2])
    m1, lo1, hi1, _ = D.seed_interval([[7.0, 8.0]])    # one seed: the interval is the mean itself
    assert m1.tolist() == lo1.tolist() == hi1.tolist() == [7.0, 8.0]


def test_common_grid_aligns_seeds_at_equal_steps():
    grid, v = D.on_common_grid([np.array([100, 200, 300]), np.array([100, 200])],
                               [np.array([1.0, 2.0, 3.0]), np.array([3.0, 4.0])])
    assert grid.tolist() == [100, 200, 300]
    np.testing.assert_array_equal(v[1], [3.0, 4.0, np.nan])


# --- training figures ---------------------------------------------------------------------------


def test_crash_ratio_band_encloses_the_mean_of_the_seeds(tmp_path):
    # window 4 over period-4 patterns: after episode 4 each seed's ratio is constant
    half_crash, three_q = ["crashed", "reached"] * 10, ["crashed", "crashed", "crashed", "reached"] * 5
    runs = {"B": [], "A": []}
    for k, pattern in enumerate([half_crash, half_crash, half_crash, half_crash, three_q]):   # 5 seeds: a band
        d = tmp_path / f"B{k}"
        d.mkdir()
        write_episodes(d, pattern)
        runs["B"].append(d)
    for k in range(2):
        d = tmp_path / f"A{k}"
        d.mkdir()
        write_episodes(d, ["reached"] * 20)
        runs["A"].append(d)
    fig = F.crash_ratio_figure(runs, window=4)
    ax = fig.ax
    img = fig.to_array()
    mean = (0.5 * 4 + 0.75) / 5                                  # 0.55
    half = 2.7764451051977987 * math.sqrt(0.0125) / math.sqrt(5)  # t_{0.975,4} · s / √5, s² = 0.05 / 4
    lines = [s for s in ax.series if s.label]
    colors = {s.label.split()[0]: s.color for s in lines}
    assert len(set(colors.values())) == 2                       # no two arms share a colour
    fill = blend(colors["B"], WHITE, fig.style.band_alpha)
    for ep in (9, 13, 17):                                      # off the vertical grid lines
        assert has_color(img, *ax.to_px(ep, mean), colors["B"], radius=2)
        for y in (mean - 0.8 * half, mean + 0.8 * half):        # inside the band, off the line
            assert np.all(np.abs(np.array(pixel(img, *ax.to_px(ep, y))) - fill) <= 3)
        assert pixel(img, *ax.to_px(ep, mean + half + 0.1)) == WHITE   # outside it: background
        assert has_color(img, *ax.to_px(ep, 0.0), colors["A"], radius=2)  # arm A never crashed
    # the legend names both arms with their seed counts
    assert sorted(s.label for s in lines) == ["A (2 seeds)", "B (5 seeds)"]
    assert "band: 95 % t-interval of the mean over seeds (B)" in fig.caption
    assert "thin lines: each seed (A)" in fig.caption


def test_collision_bars_have_the_mean_height_and_the_t_error(tmp_path):
    summary = [{"arm": "std", "seed": s, "collisions": c, "training_steps": 1000 * (s + 1)}
               for s, c in enumerate([10, 12, 14, 12, 12])]                  # 5 seeds: t error bars
    summary += [{"arm": "slam", "seed": s, "collisions": 6, "training_steps": 500} for s in range(5)]
    fig = F.collision_bars_figure(summary, ["std", "slam", "absent"])
    assert fig.notes == ["absent: no runs in summary.json"]
    ax = fig[0]
    img = fig.to_array()
    bars = {b.label: b for b in ax.series if b.label}
    _, base = ax.to_px(0, 0)
    for arm, value in (("std", 12.0), ("slam", 6.0)):
        b = bars[arm]
        px, ptop = ax.to_px(b.centers[0], value)
        rows = np.flatnonzero(np.all(img[:, int(round(px)) + 3] == b.color, axis=-1))
        assert abs(rows.min() - ptop) <= 1 and abs(rows.max() - base) <= 1
    half = 2.7764451051977987 * math.sqrt(2) / math.sqrt(5)
    assert bars["std"].errors[0] == pytest.approx(half)
    assert has_color(img, *ax.to_px(bars["std"].centers[0], 12 + half), fig.style.text_color, tol=40)
    assert math.isclose(fig[1].series[0].values[0], 3000.0)       # training steps: mean of 1000 … 5000


def test_mean_q_line_follows_the_seed_mean_at_each_logged_step(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    write_csv(a / "q_values.csv", ["total_steps", "mean_q"], [(100, 1.0), (200, 2.0), (300, 3.0)])
    write_csv(b / "q_values.csv", ["total_steps", "mean_q"], [(100, 3.0), (200, 4.0)])
    fig = F.mean_q_figure({"arm": [a, b]})
    ax = fig.ax
    img = fig.to_array()
    color = ax.series[-1].color
    for x, y in ((100, 2.0), (150, 2.5), (200, 3.0), (300, 3.0)):     # means: 2, 3; then seed a alone
        assert has_color(img, *ax.to_px(x, y), color, radius=1)


def test_success_ratio_bars_per_window(tmp_path):
    runs = {}
    for arm, ratios in (("RL", [(0.2, 0.4), (0.4, 0.6)]), ("RL+SLAM", [(0.5, 0.9), (0.5, 0.9)])):
        runs[arm] = []
        for k, (r1, r2) in enumerate(ratios):
            d = tmp_path / f"{arm}{k}"
            write_csv(d / "success_ratio.csv", ["episode", "success_ratio"], [(200, r1), (400, r2)])
            runs[arm].append(d)
    fig = F.success_ratio_figure(runs)
    ax = fig.ax
    img = fig.to_array()
    assert [lab for lab in ax.layout().xlabels] == ["200", "400"]
    bars = {b.label: b for b in ax.series if b.label}
    np.testing.assert_allclose(bars["RL"].values, [0.3, 0.5])
    np.testing.assert_allclose(bars["RL+SLAM"].values, [0.5, 0.9])
    assert np.isnan(bars["RL"].errors).all()                       # 2 seeds: no error bar, ...
    for b in bars.values():
        for xc, v in zip(b.centers, b.values):
            px, ptop = ax.to_px(xc, v)
            rows = np.flatnonzero(np.all(img[:, int(round(px)) + 8] == b.color, axis=-1))   # beside the dots
            assert abs(rows.min() - ptop) <= 1
    dark = (40, 40, 40)                                               # ... a dot per seed instead
    for xc, (s1, s2) in zip(bars["RL"].centers, [(0.2, 0.4), (0.4, 0.6)]):
        for v in (s1, s2):
            assert has_color(img, *ax.to_px(xc, v), dark, radius=1, tol=10)
    assert "dots: each seed" in fig.caption and "2 seeds per arm" in fig.caption


def test_loss_figure_draws_both_losses_and_marks_iterations(tmp_path):
    make_run(tmp_path / "r", tour=False)
    fig = F.loss_figure(tmp_path / "r")
    ax = fig.ax
    img = fig.to_array()
    train, val = [s for s in ax.series if s.label]
    assert (train.label, val.label) == ("train", "validation")
    # row 5 (1-based) is iteration 1, epoch 1: train 1/2 + 1, val 1.2/2 + 1
    assert has_color(img, *ax.to_px(5, 1.5), train.color) and has_color(img, *ax.to_px(5, 1.6), val.color)
    vlines = [s for s in ax.series if type(s).__name__ == "RefLine"]
    assert [v.value for v in vlines] == [3.5]
    fig2 = F.sim2real_iterations_figure(tmp_path / "r")
    img2 = fig2.to_array()
    assert has_color(img2, *fig2[1].to_px(1, 0.8), fig2[1].series[0].color)


# --- reward manifolds -------------------------------------------------------------------------


def test_reward_manifold_matches_eq_5_6_and_5_11_by_hand():
    from slamnav.sim import load_layout
    lay = load_layout("env1")
    p = F.probabilities_from_layout(lay, 0.1)
    term = MapTerm(weight=2.0, fov=360.0, max_range=1.5)
    plain, extent = F.reward_manifold(lay, F.THESIS_TARGET, ExpDistanceReward(gamma=0.5), step=0.25)
    shaped, _ = F.reward_manifold(lay, F.THESIS_TARGET, ExpDistanceReward(gamma=0.5), term, p, resolution=0.1,
                                  step=0.25)
    assert extent == (-2.0, 2.0, -3.0, 3.0) and plain.shape == (24, 16)
    xs, ys = lay.cell_centers(0.25)
    occ_i, occ_j = np.nonzero(lay.occupancy_raster(0.1))
    cells = np.c_[-2.0 + (occ_j + 0.5) * 0.1, -3.0 + (occ_i + 0.5) * 0.1]
    for i, j in ((3, 2), (14, 4), (20, 12), (9, 1)):
        x, y = xs[j], ys[i]
        d = math.hypot(x - F.THESIS_TARGET[0], y - F.THESIS_TARGET[1])
        assert plain[i, j] == pytest.approx(1 - math.exp(0.5 * d))
        c = np.hypot(cells[:, 0] - x, cells[:, 1] - y)
        seen = c <= 1.5
        assert shaped[i, j] == pytest.approx(1 - math.exp(0.5 * d) - 2.0 * 0.9 * np.exp(-c[seen]).mean())
    # inside the frontal box (centre (0, -0.5)) there is no robot position: NaN
    i_box, j_box = int(np.argmin(abs(ys + 0.5))), int(np.argmin(abs(xs - 0.125)))
    assert np.isnan(plain[i_box, j_box]) and np.isnan(shaped[i_box, j_box])


def test_reward_manifold_figure_colours_each_cell_by_its_value():
    fig = F.reward_manifold_figure("env1", step=0.25)
    plain, term, shaped = fig.values
    np.testing.assert_allclose(shaped, plain + term)
    assert np.nanmax(term) < 0                        # the map term is a penalty everywhere
    finite = np.concatenate([plain[np.isfinite(plain)], shaped[np.isfinite(shaped)]])
    vmin, vmax = finite.min(), finite.max()           # panels 1 and 3 share one scale
    img = fig.to_array()
    from slamnav.sim import load_layout
    xs, ys = load_layout("env1").cell_centers(0.25)
    for ax, values in ((fig[0], plain), (fig[2], shaped)):
        for i, j in ((2, 3), (12, 10), (20, 5)):
            expected = apply_colormap(values[i, j], vmin, vmax, "viridis")
            assert np.all(np.abs(np.array(pixel(img, *ax.to_px(xs[j], ys[i]))) - expected) <= 1)
    # the target is the brightest spot of r_exp; the map term lowers the reward near obstacles
    i_t, j_t = np.unravel_index(np.nanargmax(plain), plain.shape)
    assert math.hypot(xs[j_t] + 1.6, ys[i_t] - 0.65) < 0.25
    below_box = term[np.argmin(abs(ys + 0.875)), np.argmin(abs(xs - 0.125))]   # 0.175 m from the box
    open_floor = term[np.argmin(abs(ys - 0.125)), np.argmin(abs(xs + 0.875))]  # ≥ 0.5 m from all
    assert below_box < open_floor - 0.1


def test_revealed_maps_grow_in_extent_and_certainty():
    grids = F.revealed_probabilities("env1", 0.1, stages=4)
    certs, known = [], []
    for g in grids:
        rm = RewardMap((-2, -3, 2, 3), 0.1)
        rm.refresh(g)
        certs.append(rm.certainty("geometric"))
        known.append(int((g != 0.5).sum()))
    np.testing.assert_allclose(certs, [0.75, 0.8, 0.85, 0.9])
    assert known == sorted(known) and known[-1] == grids[-1].size and known[0] < grids[0].size / 4
    np.testing.assert_allclose(grids[-1], F.probabilities_from_layout("env1", 0.1), rtol=0, atol=1e-12)
    fig = F.reward_evolution_figure("env1", step=0.25)
    assert len(fig.axes) == 8 and all("certainty" in ax.title for ax in fig.axes)
    terms = fig.values[4:]
    # the first stage knows nothing far from the start: no penalty at the top of the arena
    assert terms[0][-2, 8] == 0.0 and terms[-1][-2, 8] < 0


# --- maps: targets, trajectories, tour, sim vs real -----------------------------------------------


def test_evaluation_targets_drawn_green_when_reached_red_when_failed(tmp_path):
    d = make_run(tmp_path / "r", tour=False, sim2real=False)
    fig = F.evaluation_targets_figure({"run": d})
    ax = fig.ax
    img = fig.to_array()
    for (x, y), outcome in zip(TARGETS, ["reached", "crashed", "reached"]):
        want = F.REACHED if outcome == "reached" else F.FAILED
        other = F.FAILED if outcome == "reached" else F.REACHED
        assert pixel(img, *ax.to_px(x, y)) == want
        assert not has_color(img, *ax.to_px(x, y), other, radius=3, tol=10)
    assert ax.title == "run: 67% of 3"
    # the arena is under the markers: the frontal obstacle's grey at its centre
    from slamnav.viz.scene import OBSTACLE
    assert has_color(img, *ax.to_px(0.0, -0.5), OBSTACLE, tol=2)


def test_trajectories_of_two_approaches_to_the_same_targets(tmp_path):
    a = make_run(tmp_path / "a", tour=False, sim2real=False, eval_outcomes=("reached", "crashed", "reached"))
    b = make_run(tmp_path / "b", tour=False, sim2real=False, eval_outcomes=("crashed", "reached", "reached"),
                 bend=0.3)
    fig = F.trajectories_figure({"standard": a, "combined": b}, n_targets=2)
    # target 3 is the only one both reached, so it comes first; then target 1
    assert [ax.title.split()[1] for ax in fig.axes] == ["3", "1"]
    img = fig.to_array()
    ax = fig[0]
    colors = [s.color for s in ax.series if s.label]
    assert len(set(colors)) == 2
    start = np.array([0.0, -2.3])
    for color, end in zip(colors, (np.array(TARGETS[2]), np.array(TARGETS[2]) + [0.3, 0])):
        mid = (start + end) / 2
        assert has_color(img, *ax.to_px(*mid), color, radius=1)
    assert has_color(img, *ax.to_px(*TARGETS[2]), (0, 0, 0), radius=1)
    # different target lists cannot be compared
    c = make_run(tmp_path / "c", tour=False, sim2real=False)
    ev = json.loads((c / "evaluation.json").read_text())
    np.savez(c / "evaluation_trajectories.npz", points=np.zeros((4, 2)), offsets=[0, 2, 4],
             targets=np.array([[1.0, 1.0], [0.5, 0.5]]), outcomes=np.array(["reached", "reached"]))
    assert ev["per_target"]
    with pytest.raises(D.FigureDataError, match="other targets"):
        F.trajectories_figure({"standard": a, "other": c})


def test_tour_figure_shows_path_waypoints_and_where_it_stopped(tmp_path):
    d = make_run(tmp_path / "r", sim2real=False)
    fig = F.tour_figure({"combined": d})
    ax = fig.ax
    img = fig.to_array()
    path = ax.series[1]
    assert has_color(img, *ax.to_px(-2.2, -1.5), path.color)           # on the first leg
    assert has_color(img, *ax.to_px(-1.0, -2.0), (0, 0, 0), radius=1)  # the cross where it stopped
    from slamnav.sim import load_layout
    from slamnav.viz.scene import TARGET
    for wx, wy in load_layout("tour").waypoints[2:5]:                 # numbered waypoint circles
        px, py = ax.to_px(wx, wy)
        ring = [has_color(img, px + dx, py + dy, TARGET, radius=1, tol=60) for dx, dy in
                ((3, 0), (-3, 0), (0, 3), (0, -3))]
        assert sum(ring) >= 2
    assert "failed at waypoint 2" in ax.title


def test_sim_vs_real_before_and_after(tmp_path):
    d = make_run(tmp_path / "r", tour=False)
    before = F.sim_vs_real_figure(d, "first")
    after = F.sim_vs_real_figure(d, "last")
    assert [ax.title for ax in before.axes] == ["target 1, iteration 0", "target 2, iteration 0"]
    assert [ax.title for ax in after.axes] == ["target 1, iteration 2", "target 2, iteration 2"]
    ax = after[0]                                     # sim (0,0)->(1,0.5), real shifted by +0.1 in x
    img = after.to_array()
    sim, real = [s for s in ax.series if s.label]
    assert (sim.label, real.label) == ("simulated", "real")
    assert has_color(img, *ax.to_px(0.5, 0.25), sim.color)
    assert has_color(img, *ax.to_px(0.6, 0.25), real.color)
    assert has_color(img, *ax.to_px(1.0, 0.5), (0, 0, 0), radius=1)


def test_sim_vs_real_from_the_sim2real_modules_per_iteration_files(tmp_path):
    """The files slamnav.sim2real writes (one trajectories_iterK.npz per iteration, written
    here with its own save_paired): Fig. 7.16 pairs π_0 in both simulators, Fig. 7.18 the real
    robot after the last iteration with the reference path (π_0 in the simulator)."""
    from slamnav.sim2real.transfer import save_paired
    d = tmp_path / "r"
    write_config(d)
    s2r = d / "sim2real"
    s2r.mkdir()
    (s2r / "metrics.json").write_text(json.dumps({"layout": "env1"}))

    def eps(points_list):
        return [{"target": [1.5, 0.0], "trajectory": np.asarray(p, float), "outcome": "reached"} for p in points_list]
    ref = eps([straight([0, -2.3], [1.5, 0.0])])
    save_paired(s2r / "trajectories_iter0.npz", ref, eps([straight([0.3, -2.3], [1.5, 0.0])]), ref)
    save_paired(s2r / "trajectories_iter3.npz", eps([straight([-0.5, -2.3], [1.5, 0.0])]),
                eps([straight([0.6, -2.3], [1.5, 0.0])]), ref)
    assert D.sim2real_iterations(d) == [0, 3] and D.sim2real_staged(d)
    before, after = F.sim_vs_real_figure(d, "first"), F.sim_vs_real_figure(d, "last")
    assert before[0].title == "target 1, iteration 0" and after[0].title == "target 1, iteration 3"
    for fig, sim_mid, real_mid in ((before, (0.75, -1.15), (0.9, -1.15)), (after, (0.75, -1.15), (1.05, -1.15))):
        ax = fig.ax
        img = fig.to_array()
        sim, real = [s for s in ax.series if s.label]
        assert has_color(img, *ax.to_px(*sim_mid), sim.color, radius=1)
        assert has_color(img, *ax.to_px(*real_mid), real.color, radius=1)
    assert [s.label for s in after.ax.series if s.label][0] == "simulated, policy 0"
    # π_3 in the simulator, (-0.5, -2.3) -> target, is not what Fig. 7.18 draws
    sim = [s for s in after.ax.series if s.label][0]
    assert not has_color(after.to_array(), *after.ax.to_px(0.5, -1.15), sim.color, radius=2, tol=30)


def test_missing_and_malformed_data_are_told_apart(tmp_path):
    d = tmp_path / "r"
    d.mkdir()
    with pytest.raises(D.MissingData, match="episodes.csv"):
        F.crash_ratio_figure({"r": [d]})
    (d / "episodes.csv").write_text("episode,steps\n1,3\n")
    with pytest.raises(D.FigureDataError, match="missing column"):
        F.crash_ratio_figure({"r": [d]})
    write_csv(d / "q_values.csv", ["total_steps", "mean_q"], [(10, "abc")])
    with pytest.raises(D.FigureDataError, match="q_values.csv"):
        F.mean_q_figure({"r": [d]})


# --- the command ------------------------------------------------------------------------------


def cli(argv):
    import argparse
    p = argparse.ArgumentParser(prog="slamnav")
    figures_cli.add_parser(p.add_subparsers(dest="command", required=True))
    args = p.parse_args(argv)
    return args.func(args)


RUN_PNGS = {"crash_ratio", "mean_q", "success_ratio", "evaluation_targets", "evaluation_trajectories", "tour",
            "reward_manifold_env1", "reward_evolution_env1", "sim2real_losses", "sim2real_iterations",
            "sim2real_trajectories_before", "sim2real_trajectories_after"}


def test_cli_on_a_run_dir_writes_every_figure(tmp_path, capsys):
    d = make_run(tmp_path / "run")
    assert cli(["figures", str(d), "--out", str(tmp_path / "out")]) == 0
    written = {p.stem for p in (tmp_path / "out").glob("*.png")}
    assert written == RUN_PNGS
    assert not list((tmp_path / "out").glob(".tmp-*"))           # atomic writes leave nothing behind
    out = capsys.readouterr().out
    assert "12 written" in out and "1 skipped" in out
    assert "skipped reward_manifold_slam_env1" in out and "no checkpoint" in out   # a SLAM map needs a run
    # an r_diff run has no manifold: skipped with the reason, the rest still written
    d2 = make_run(tmp_path / "diff", reward="diff", tour=False, sim2real=False)
    assert cli(["figures", str(d2)]) == 0
    out = capsys.readouterr().out
    assert {p.stem for p in (d2 / "figures").glob("*.png")} == {
        "crash_ratio", "mean_q", "success_ratio", "evaluation_targets", "evaluation_trajectories"}
    assert "skipped reward_manifold_env1" in out and "previous step" in out
    assert "skipped tour" in out and "--tour" in out


def test_cli_on_a_sweep_dir_writes_the_thesis_figures(tmp_path, capsys):
    sweep = tmp_path / "runs" / "tiny" / "exp2"
    summary = []
    for arm, n_crash in (("env1-exp", 2), ("env1-exp-map", 1), ("env2-exp", 3)):
        for seed in (0, 1):
            make_run(sweep / arm / f"seed{seed}", f"exp2-{arm}", tour=False, sim2real=False,
                     outcomes=["crashed"] * n_crash + ["reached"] * 4)
            summary.append({"arm": arm, "seed": seed, "collisions": n_crash, "training_steps": 60,
                            "failed_episodes": n_crash})
    (sweep / "summary.json").write_text(json.dumps(summary))
    assert cli(["figures", str(sweep)]) == 0
    out = capsys.readouterr().out
    written = {p.stem for p in (sweep / "figures").glob("*.png")}
    expected = {"fig6_3_reward_manifold_env1", "fig6_4_reward_evolution_env1", "fig6_5_reward_manifold_env2",
                "fig7_3_mean_q", "fig7_4_collisions_steps", "fig7_5_crash_ratio", "table7_1_success_ratio",
                "fig7_8_collisions_steps", "fig7_9_crash_ratio", "table7_3_success_ratio",
                "fig7_10_evaluation_targets", "fig7_11_trajectories", "all_arms_crash_ratio",
                "all_arms_collisions_steps", "all_arms_mean_q", "all_arms_success_ratio"}
    assert written == expected
    # the r_diff arms of exp2 were not run: their figures are skipped, naming the arms
    for name in ("fig7_6_crash_ratio", "fig7_7_collisions_steps", "table7_2_success_ratio"):
        assert f"skipped {name}" in out
    assert "no runs of arm(s) env1-diff, env1-diff-map" in out
    assert "skipped fig6_4_reward_manifold_slam_env1" in out          # synthetic runs have no checkpoint
    assert "drawn without env2-exp-map" in out


def test_cli_bad_input_exits_2_naming_the_problem(tmp_path, capsys):
    assert cli(["figures", str(tmp_path / "nope")]) == 2
    assert "no such directory" in capsys.readouterr().err
    (tmp_path / "runs" / "tiny" / "exp2").mkdir(parents=True)
    (tmp_path / "runs" / "tiny" / "exp2" / "summary.json").write_text("[]")
    assert cli(["figures", str(tmp_path / "runs")]) == 2
    err = capsys.readouterr().err
    assert "neither a run directory" in err and str(tmp_path / "runs" / "tiny" / "exp2") in err
    d = make_run(tmp_path / "bad", tour=False, sim2real=False)
    (d / "episodes.csv").write_text("episode,steps\n1,3\n")
    assert cli(["figures", str(d)]) == 2
    err = capsys.readouterr().err
    assert "episodes.csv" in err and "missing column" in err
    (d / "config.toml").write_text("seed = 'zero'\n")                # the wrong type for a field
    assert cli(["figures", str(d)]) == 2
    assert "config.toml" in capsys.readouterr().err
    (tmp_path / "summary.json").write_text('{"not": "a list"}')
    assert cli(["figures", str(tmp_path)]) == 2
    assert "summary.json" in capsys.readouterr().err


END_TO_END = r"""
import json, subprocess, sys
from pathlib import Path
import numpy as np
from slamnav.experiments.analysis import analyze
from slamnav.experiments.sweep import sweep
root = Path(sys.argv[1])
for exp, arms, seeds in (("exp2", ["env1-exp", "env1-exp-map"], [0, 1]), ("exp3", ["env1-random-standard"], [0])):
    analyze(exp, sweep(exp, "tiny", seeds, root=root, arms=arms), root / "tiny" / exp, "tiny")
run = root / "tiny" / "exp2" / "env1-exp" / "seed0"
s2r = run / "sim2real"
s2r.mkdir()
(s2r / "losses.csv").write_text("iteration,epoch,train_loss,val_loss\n0,0,1.0,1.2\n0,1,0.5,0.7\n")
(s2r / "iterations.csv").write_text("iteration,mismatch,success_ratio\n0,0.3,0.5\n")
pts = np.array([[0.0, -2.3], [0.0, -1.5]])
np.savez(s2r / "trajectories.npz", real_points=pts + 0.1, real_offsets=[0, 2], sim_points=pts,
         sim_offsets=[0, 2], targets=[[0.0, -1.5]], layout="env1")
from slamnav.viz import figures_cli
import argparse
p = argparse.ArgumentParser(); figures_cli.add_parser(p.add_subparsers(dest="c"))
written = set()
for d in (root / "tiny" / "exp2", root / "tiny" / "exp3", run):
    a = p.parse_args(["figures", str(d), "--out", str(root / "figs" / d.name)])
    assert a.func(a) == 0
    written |= {q.stem for q in (root / "figs" / d.name).glob("*.png")}
print(json.dumps({"written": sorted(written), "matplotlib": "matplotlib" in sys.modules}))
"""


def test_every_figure_type_from_a_tiny_sweep_without_matplotlib(tmp_path):
    """Trains the ``tiny`` profile (4 episodes × 30 steps, 16-unit networks, 3 particles; the
    thesis trains 2000 × 1000 with 512 units and 30 particles) for exp2's env1 arms without and
    with SLAM and the map term, and exp3's tour arm, then draws every figure type (the
    sim-to-real files are synthetic: training them is the sim2real tests' business)."""
    env = dict(os.environ, PYTHONPATH=str(REPO))
    r = subprocess.run([sys.executable, "-c", END_TO_END, str(tmp_path)], capture_output=True, text=True,
                       env=env, cwd=REPO, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    res = json.loads(r.stdout.strip().splitlines()[-1])
    assert res["matplotlib"] is False
    kinds = {"fig6_3_reward_manifold_env1", "fig6_4_reward_evolution_env1", "fig6_4_reward_manifold_slam_env1",
             "fig7_5_crash_ratio",
             "fig7_4_collisions_steps", "fig7_3_mean_q", "table7_1_success_ratio", "fig7_10_evaluation_targets",
             "fig7_11_trajectories", "fig7_13_tour", "sim2real_losses", "sim2real_trajectories"}
    assert kinds <= set(res["written"]), kinds - set(res["written"])


# --- few seeds, many arms, coinciding series ----------------------------------------------------


def _crash_runs(tmp_path, arms: dict):
    runs = {}
    for arm, patterns in arms.items():
        runs[arm] = []
        for k, p in enumerate(patterns):
            d = tmp_path / f"{arm}{k}"
            d.mkdir()
            write_episodes(d, p)
            runs[arm].append(d)
    return runs


def test_few_seeds_draw_each_seed_as_a_thin_line_not_a_band(tmp_path):
    low, high = ["reached"] * 20, ["crashed", "reached"] * 10          # seed ratios 0 and 0.5
    fig = F.crash_ratio_figure(_crash_runs(tmp_path, {"A": [low, high]}), window=4)
    ax, img = fig.ax, fig.to_array()
    assert not [s for s in ax.series if type(s).__name__ == "Band"]
    mean_color = next(s.color for s in ax.series if s.label)
    from slamnav.viz.figures_training import seed_lines_color
    thin = seed_lines_color(mean_color)
    for ep in (9, 13, 17):
        assert has_color(img, *ax.to_px(ep, 0.5), thin, radius=1, tol=16)  # seed 2 (antialiased)
        assert has_color(img, *ax.to_px(ep, 0.25), mean_color, radius=2)  # the mean between them
    assert "thin lines: each seed" in fig.caption and "2 seeds per arm" in fig.caption
    # curves start where the 4-episode window is full
    first = min(float(s.xs[0]) for s in ax.series)
    assert first == 4.0


def test_more_than_three_arms_get_a_panel_each_and_every_arm_is_visible(tmp_path):
    same = ["crashed", "reached"] * 10
    runs = _crash_runs(tmp_path, {f"arm{k}": [same, same] for k in range(6)})     # six identical arms
    fig = F.crash_ratio_figure(runs, window=4)
    img = fig.to_array()
    assert len(fig.axes) == 6
    for ax in fig.axes:
        color = next(s.color for s in ax.series if s.label)
        assert np.any(np.all(img == np.asarray(color), axis=-1)), f"{ax.title} is hidden"


def test_two_identical_series_in_one_panel_are_both_visible(tmp_path):
    same = ["crashed", "reached", "reached", "reached"] * 5
    fig = F.crash_ratio_figure(_crash_runs(tmp_path, {"A": [same], "B": [same]}), window=4)
    ax, img = fig.ax, fig.to_array()
    lines = [s for s in ax.series if s.label]
    assert [s.style for s in lines] == ["-", "--"]
    for s in lines:                                         # both colours reach the canvas
        assert np.any(np.all(img == np.asarray(s.color), axis=-1)), s.label
    assert "B coincides with A (drawn dashed)" in fig.caption
