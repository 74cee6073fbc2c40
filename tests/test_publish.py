"""The published tables and gallery: regenerated from the stored results by code, and the
table rules (n/a, not reached, no interval below 5 seeds, exp3's 0 % transfer)."""

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from slamnav.experiments import tables
from slamnav.experiments.analysis import MIN_SEEDS, evaluate_claims, reanalyze

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "results"
PUBLISHED = sorted({p.parent.parent.name for p in RESULTS.glob("*/exp*/summary.json")})


@pytest.mark.parametrize("profile", PUBLISHED)
def test_published_tables_regenerate_from_the_stored_summaries(tmp_path, profile):
    """results/PROFILE/EXPERIMENT/tables.md, results/PROFILE/sim2real/tables.md (where the
    sim-to-real has been published) and results/PROFILE/{summary,tables}.md are what the code
    makes from the stored summary.json files, byte for byte."""
    for src in [*RESULTS.glob(f"{profile}/exp*/summary.json"), *RESULTS.glob(f"{profile}/sim2real/summary.json")]:
        dst = tmp_path / src.relative_to(RESULTS)
        dst.parent.mkdir(parents=True)
        shutil.copy(src, dst)
    reanalyze(tmp_path, profile)
    made = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*.md"))
    assert made, "nothing regenerated"
    for rel in made:
        assert (RESULTS / rel).read_text() == (tmp_path / rel).read_text(), f"results/{rel} is stale"


def _runs(arm, values, metric, **extra):
    return [{"arm": arm, "seed": s, metric: v, **extra} for s, v in enumerate(values)]


def _base(arm, n, **kw):
    return [{"arm": arm, "seed": s, "episodes": 100, "episodes_to_converge": 100, "converged": False,
             "collisions": 10 + s, "training_steps": 1000, "failed_episodes": 50, "final_mean_q": 1.0,
             "final_success_ratio": 0.5, "success_ratio_blocks": [0.5], **kw} for s in range(n)]


def test_rules_n_a_censored_convergence_and_no_interval():
    res = _base("standard", 2) + _base("combined", 2)
    rows = {r["claim"]: r for r in evaluate_claims("exp1", res)}
    conv = rows["episodes to converge, combined vs standard: seeds converged by 28 % of the budget"]
    assert conv["verdict"] == "inconclusive" and conv["note"] == "2 seeds: no interval"
    assert (conv["k_a"], conv["k_b"]) == (0, 0) and tables.claim_cells(conv)[3] == "0/2 → 0/2"
    assert conv["km_median"] == {"standard": math.inf, "combined": math.inf}     # none converged: censored
    failed = rows["failed episodes, combined vs standard"]
    assert failed["note"] == "2 seeds: no interval" and math.isnan(failed["lo"])
    assert tables.claim_cells(failed)[5] == "2 seeds: no interval"
    # an arm with no runs at all
    rows = evaluate_claims("exp1", _base("standard", 3))
    assert all(r["verdict"] == "n/a" and r["note"] == "no runs" for r in rows)
    assert tables.claim_cells(rows[1])[3:5] == ["n/a", "n/a"]


def test_convergence_by_the_thesis_episode_is_a_fraction_of_seeds_not_the_budget():
    std = _base("standard", 5)
    comb = _base("combined", 5)
    for r in comb:                                            # converged at 20 % of the budget
        r |= {"converged": True, "episodes_to_converge": 20}
    rows = {r["metric"]: r for r in evaluate_claims("exp1", std + comb)}
    conv = rows["converged_by"]
    assert (conv["k_a"], conv["k_b"], conv["ours"]) == (0, 5, 1.0)
    assert conv["lo"] > 0 and conv["hi"] >= 1.0 and conv["verdict"] == "reproduced"
    assert conv["km_median"] == {"standard": math.inf, "combined": 0.2}


def test_a_clear_effect_reproduces_a_small_one_is_smaller_and_the_opposite_is_opposite():
    rng = np.random.default_rng(0)
    std = _base("env1-exp", MIN_SEEDS)
    comb = _base("env1-exp-map", MIN_SEEDS)
    key = "Env-1 r_exp: collision samples"                    # thesis −39.6 %
    for r in std:
        r["collisions"] = 1000 + rng.normal(0, 20)
    for r in comb:
        r["collisions"] = 600 + rng.normal(0, 20)
    rows = {r["claim"]: r for r in evaluate_claims("exp2", std + comb)}
    assert rows[key]["verdict"] == "reproduced"
    assert rows[key]["half_width"] < 0.396
    for r in comb:
        r["collisions"] = 900 + rng.normal(0, 5)
    rows = {r["claim"]: r for r in evaluate_claims("exp2", std + comb)}
    assert rows[key]["verdict"] == "smaller"
    for r in comb:
        r["collisions"] = 1400 + rng.normal(0, 20)
    rows = {r["claim"]: r for r in evaluate_claims("exp2", std + comb)}
    assert rows[key]["verdict"] == "opposite"
    assert "[" in tables.claim_cells(rows[key])[5]
    assert rows[key]["learned"]["env1-exp"][:2] == [0, MIN_SEEDS]   # no evaluation: none learned


def test_exp3_does_not_compare_from_scratch_with_a_transfer_that_reached_zero():
    res = [{"arm": "env1-random", "seed": s, "eval_env2_success_ratio": 0.0, "episodes": 10,
            "episodes_to_converge": 10} for s in range(5)]
    res += [{"arm": "env2-scratch", "seed": s, "success_ratio_blocks": [0.0, 0.1], "episodes": 10,
             "episodes_to_converge": 10} for s in range(5)]
    row = next(r for r in evaluate_claims("exp3", res) if r["metric"] == "scratch_reached")
    assert row["verdict"] == "n/a" and row["note"] == "no value"


def test_exp3_fine_tuning_is_paired_per_seed():
    res = [{"arm": "env1-random", "seed": s, "eval_env2_success_ratio": 0.5 + 0.1 * s, "episodes": 10,
            "episodes_to_converge": 10} for s in range(5)]
    res += [{"arm": "env2-finetune", "seed": s, "eval_success_ratio": 0.45 + 0.1 * s, "episodes": 10,
             "episodes_to_converge": 10} for s in range(5)]
    row = next(r for r in evaluate_claims("exp3", res) if r.get("paired"))
    # every seed lost exactly 5 pp: paired, the interval is that point; unpaired it would span ±20 pp
    assert row["ours"] == pytest.approx(-0.05) and row["hi"] - row["lo"] < 1e-9
    assert row["verdict"] == "opposite"


def test_an_empty_window_table_says_whether_the_arms_ran():
    assert "no runs of these arms yet" in tables.windows_markdown("T", "a", "b", [], MIN_SEEDS, ran=False)
    assert "no run is longer than one success window" in tables.windows_markdown("T", "a", "b", [], MIN_SEEDS)


def test_window_table_compares_at_equal_episodes_with_the_thesis():
    res = [{"arm": "env1-exp", "seed": s, "success_ratio_blocks": [0.0, 0.1]} for s in range(MIN_SEEDS)]
    res += [{"arm": "env1-exp-map", "seed": s, "success_ratio_blocks": [0.3, 0.5]} for s in range(MIN_SEEDS)]
    a, b, thesis = tables.THESIS_WINDOWS["exp2"]["Table 7.1 (Env-1, r_exp)"]
    rows = tables.window_rows(res, a, b, thesis, 200, MIN_SEEDS)
    assert [r["episode"] for r in rows] == [200, 400]
    assert rows[0]["thesis"] == (0.03, 0.015) and rows[0]["verdict"] == "opposite"    # thesis: B below A
    assert rows[1]["verdict"] == "larger"                                  # thesis: 13 → 21.5 %, ours +40 pp
    md = tables.windows_markdown("Table 7.1", a, b, rows, MIN_SEEDS)
    assert "| 400 | 13 % → 21.5 % |" in md and "| 200 | 3 % → 1.5 % |" in md       # as the thesis prints them


def test_quick_tables_say_they_check_the_pipeline():
    for md in RESULTS.glob("quick/*/tables.md"):
        assert "Pipeline check, not the thesis's scale" in md.read_text()
    summary = RESULTS / "quick" / "summary.md"
    if summary.exists():
        assert "Pipeline check" in summary.read_text()


def test_gallery_lists_every_png_with_its_caption(tmp_path):
    from slamnav.viz.gallery import write_gallery
    d = tmp_path / "quick" / "exp1" / "figures"
    d.mkdir(parents=True)
    for name in ("a.png", "b.png"):
        (d / name).write_bytes(b"\x89PNG")
    (d / "captions.json").write_text(json.dumps({"a.png": "Crash ratio; 2 seeds per arm; thin lines: each seed"}))
    page = write_gallery(tmp_path, "quick").read_text()
    assert page.count("<figure") == 2
    assert "exp1/figures/a.png" in page and "thin lines: each seed" in page
    assert "no caption stored" in page                                    # b.png has none: said so
    for png in RESULTS.glob("*/exp*/figures/*.png"):                      # the published galleries
        profile = png.parent.parent.parent.name
        index = RESULTS / profile / "index.html"
        if index.exists():
            assert f"figures/{png.name}" in index.read_text(), f"{png} missing from {index}"


def test_skip_done_from_copies_finished_runs_instead_of_rerunning(tmp_path):
    from slamnav.experiments.sweep import adopt_finished, run_dir, sweep
    sweep("exp1", "tiny", [0], root=tmp_path / "a", arms=["standard"])
    published = tmp_path / "published"
    src = run_dir(tmp_path / "a", "exp1", "tiny", "standard", 0)
    dst = run_dir(published, "exp1", "tiny", "standard", 0)
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("checkpoint"))
    copied = adopt_finished(published, tmp_path / "b", "exp1", "tiny", [0])
    assert copied == [run_dir(tmp_path / "b", "exp1", "tiny", "standard", 0)]
    assert not (copied[0] / "checkpoint").exists()
    before = (copied[0] / "episodes.csv").stat().st_mtime_ns
    res = sweep("exp1", "tiny", [0], root=tmp_path / "b", arms=["standard"], skip_done_from=published)
    assert (copied[0] / "episodes.csv").stat().st_mtime_ns == before          # not re-run
    assert res[0]["arm"] == "standard" and res[0]["episodes"] == 4
    # the profile's own directory (results/medium) names the same campaign as its root (results)
    res = sweep("exp1", "tiny", [0], root=tmp_path / "c", arms=["standard"], skip_done_from=published / "tiny")
    assert res[0]["episodes"] == 4 and (run_dir(tmp_path / "c", "exp1", "tiny", "standard", 0) / "episodes.csv").read_text() \
        == (dst / "episodes.csv").read_text()
    with pytest.raises(ValueError, match="skip-done-from"):
        sweep("exp1", "tiny", [0], root=tmp_path / "b", skip_done_from=tmp_path / "nope")


def test_diagnosis_table_regenerates_from_the_stored_probe_runs(tmp_path):
    from slamnav.studies.diagnosis import write_table
    runs = RESULTS / "diagnosis" / "runs"
    if not runs.is_dir():
        pytest.skip("no diagnosis probes published")
    write_table(runs, tmp_path)
    for name in ("diagnosis.md", "diagnosis.csv"):
        assert (RESULTS / "diagnosis" / name).read_text() == (tmp_path / name).read_text(), name


def test_reproduce_writes_figures_summary_and_gallery(tmp_path):
    from slamnav.cli import main
    assert main(["reproduce", "exp1", "--profile", "tiny", "--root", str(tmp_path)]) == 0
    pngs = sorted((tmp_path / "tiny" / "exp1" / "figures").glob("*.png"))
    assert pngs
    summary = (tmp_path / "tiny" / "summary.md").read_text()
    assert "exp1" in summary and "Pipeline check" in summary
    page = (tmp_path / "tiny" / "index.html").read_text()
    caps = json.loads((tmp_path / "tiny" / "exp1" / "figures" / "captions.json").read_text())
    for png in pngs:
        assert f"figures/{png.name}" in page and png.name in caps


def test_coverage_lists_missing_seeds_and_estimates_their_time_from_measured_runs():
    from slamnav.experiments.coverage import coverage, coverage_markdown
    runs = {"exp2": [{"arm": "env1-exp", "seed": s, "wall_s": 100.0 + 10 * s} for s in range(3)]
            + [{"arm": "env1-exp-map", "seed": 0, "wall_s": 400.0}]}
    rows = {(r["experiment"], r["arm"]): r for r in coverage("medium", runs)}
    std = rows["exp2", "env1-exp"]
    assert std["done"] == [0, 1, 2] and std["missing"] == [3, 4]
    assert std["run_s"] == 110.0 and std["est_s"] == 220.0 and std["basis"] == "this arm"
    # an arm that has not run: the same pose source and noise (true pose, OU) stands in
    diff = rows["exp2", "env1-diff"]
    assert diff["done"] == [] and diff["missing"] == [0, 1, 2, 3, 4] and diff["est_s"] == 5 * 110.0
    assert "same pose source" in diff["basis"]
    # SLAM arms elsewhere take the SLAM arm's time; exp3's fine-tuning its share of the episodes
    assert rows["exp3", "env2-finetune"]["est_s"] == pytest.approx(5 * 400.0 * 0.15)
    # parameter noise has not been measured anywhere: said so, not guessed
    assert rows["exp4", "param"]["est_s"] is None and rows["exp4", "param"]["basis"] == "not measured"
    md = coverage_markdown("medium", list(rows.values()))
    assert "| exp2 | env1-exp | 0, 1, 2 | 3, 4 | 2 min | 4 min |" in md
    assert "| exp2 | env1-diff | none | 0, 1, 2, 3, 4 | — | ≈ 9 min |" in md and "\n≈: no run of the arm" in md
    assert "runs of arms whose cost has not been measured yet" in md
    assert "--skip-done-from results/medium" in md
    full = {"exp1": [{"arm": a, "seed": s, "wall_s": 1.0} for a in ("standard", "combined") for s in (0, 1)]}
    assert "Every arm" not in coverage_markdown("quick", coverage("quick", full))        # exp2–4 missing
    every = {n: [{"arm": a.name, "seed": s, "wall_s": 1.0} for a in e.arms for s in (0, 1)]
             for n, e in __import__("slamnav.experiments.definitions", fromlist=["EXPERIMENTS"]).EXPERIMENTS.items()}
    assert "| sim2real | Algorithm 9 (M = 3) on exp2 env1-exp-map | none | 0, 1 | — | not measured |" in \
        coverage_markdown("quick", coverage("quick", every))
    every["sim2real"] = [{"seed": s, "wall_s": 360.0} for s in (0, 1)]
    assert "Every arm of every experiment has all of the profile's seeds (0, 1)" in \
        coverage_markdown("quick", coverage("quick", every))


def test_per_seed_table_shows_what_the_iqm_hides():
    from slamnav.experiments.definitions import EXPERIMENTS
    res = [{"arm": "env1-exp", "seed": s, "eval_success_ratio": v, "final_success_ratio": v, "training_steps": 1000,
            "collisions": 10} for s, v in enumerate([0.9, 0.0, 0.8])]
    md = tables.per_seed_markdown(EXPERIMENTS["exp2"], res)
    assert "| env1-exp | 0, 1, 2 | 2/3 | 90 %, 0 %, 80 % |" in md
    assert "| env2-exp-map | none | n/a |" in md


def test_exp1_learned_reads_its_training_task_not_the_random_target_evaluation():
    """exp1 trains on one fixed target; its evaluation is 100 random targets. A seed that reaches
    the fixed target in 90 % of its last window but 10 % of the random targets has learned exp1."""
    from slamnav.experiments.definitions import EXPERIMENTS, Experiment
    res = [{"arm": "standard", "seed": s, "eval_success_ratio": e, "final_success_ratio": f, "training_steps": 1,
            "collisions": 1} for s, (e, f) in enumerate([(0.1, 0.9), (0.6, 0.01)])]
    md = tables.per_seed_markdown(EXPERIMENTS["exp1"], res)
    assert "| standard | 0, 1 | 1/2 | 10 %, 60 % | 90 %, 1 % |" in md and "last training window" in md
    with pytest.raises(Exception, match="learned_on"):
        Experiment("x", "t", "§", (), learned_on="eval")


def test_the_same_configuration_and_seed_trained_the_same_run_in_two_experiments():
    """exp4's OU arm and exp3's fixed-start arm are exp2's env1-exp-map configuration (noise = "ou"
    and random_start = false are the defaults); the medium campaign trained all three, in
    different processes and sweeps. Every stored episode is the
    same (outcome, steps, return, collisions): the runs are deterministic end to end, SLAM
    included. Only the wall-clock column may differ."""
    import csv
    root = Path(__file__).resolve().parents[1] / "results" / "medium"
    pairs = [(root / "exp2" / "env1-exp-map" / f"seed{s}", root / twin / f"seed{s}")
             for twin in ("exp4/ou", "exp3/env1-fixed") for s in range(5)]
    pairs = [(a, b) for a, b in pairs if (a / "episodes.csv").exists() and (b / "episodes.csv").exists()]
    if not pairs:
        pytest.skip("results/medium holds no seed of both exp2/env1-exp-map and exp4/ou")

    def rows(d):
        with open(d / "episodes.csv") as f:
            return [{k: v for k, v in r.items() if k != "wall_time"} for r in csv.DictReader(f)]
    for a, b in pairs:
        assert rows(a) == rows(b), f"{a} and {b} differ"


def test_publish_stores_the_slam_map_so_fig_6_4_draws_without_a_checkpoint(tmp_path):
    """results/ holds no checkpoints; publishing writes a SLAM run's last map (slam_map.npz, a few
    KB), and Fig. 6.4 over the SLAM map is then drawn from the published files alone."""
    from slamnav.experiments.sweep import run_dir, sweep
    from slamnav.viz import figures_data as D
    from slamnav.viz.publish import publish
    sweep("exp2", "tiny", [0], root=tmp_path / "runs", arms=["env1-exp-map", "env1-exp"])
    publish(tmp_path / "runs", tmp_path / "results", "tiny")
    src = run_dir(tmp_path / "runs", "exp2", "tiny", "env1-exp-map", 0)
    pub = run_dir(tmp_path / "results", "exp2", "tiny", "env1-exp-map", 0)
    assert not (pub / "checkpoint").exists() and (pub / D.SLAM_MAP).stat().st_size < 20_000
    (p0, r0), (p1, r1) = D.read_slam_map(src), D.read_slam_map(pub)
    assert r0 == r1 and np.allclose(p0, p1, atol=1e-6) and p0.shape == p1.shape
    assert not (run_dir(tmp_path / "results", "exp2", "tiny", "env1-exp", 0) / D.SLAM_MAP).exists()  # no filter
    figs = tmp_path / "results" / "tiny" / "exp2" / "figures"
    assert any(f.name.startswith("fig6_4_reward_manifold_slam") for f in figs.glob("*.png"))
    skipped = json.loads((figs / "skipped.json").read_text()) if (figs / "skipped.json").exists() else {}
    assert not any("slam" in k for k in skipped), skipped


def test_publishing_a_root_with_only_new_seeds_keeps_the_published_ones(tmp_path):
    """A campaign extended in another sweep root (seeds 1.. of some arms) adds its runs to
    results/: the runs already published stay in summary.json and the tables."""
    from slamnav.experiments.sweep import sweep
    from slamnav.viz.publish import publish
    sweep("exp2", "tiny", [0], root=tmp_path / "runs", arms=["env1-exp"])
    publish(tmp_path / "runs", tmp_path / "results", "tiny")
    sweep("exp2", "tiny", [1], root=tmp_path / "more", arms=["env1-exp"])
    publish(tmp_path / "more", tmp_path / "results", "tiny")
    rows = json.loads((tmp_path / "results" / "tiny" / "exp2" / "summary.json").read_text())
    assert sorted((r["arm"], r["seed"]) for r in rows) == [("env1-exp", 0), ("env1-exp", 1)]


def test_a_fraction_of_seeds_is_a_fraction_not_an_iqm():
    """One standard seed of five completed the tour: the claim says 20 %, not the IQM's 0 %."""
    res = [r | {"tour_completed": float(r["seed"] == 1)} for r in _base("env1-random-standard", 5)]
    res += [r | {"tour_completed": float(r["seed"] in (1, 3, 4))} for r in _base("env1-random", 5)]
    rows = {r["claim"]: r for r in evaluate_claims("exp3", res)}
    assert rows["waypoint tour completed (fraction of seeds), standard"]["ours"] == pytest.approx(0.2)
    assert rows["waypoint tour completed (fraction of seeds), combined"]["ours"] == pytest.approx(0.6)
