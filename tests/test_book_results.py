"""What the results chapter reads from results/ (slamnav.viz.book_results): the best stored profile
per experiment, partial sweeps checked against a recomputation, the window tables and verdict cut
out of tables.md, and the stored figures in the thesis's order with a reason for each absent one."""

import json

import numpy as np

from slamnav.experiments.analysis import MIN_SEEDS, reanalyze
from slamnav.viz import book_results as R
from slamnav.viz.figures import Planned, render
from slamnav.viz.figures_data import MissingData


def _runs(arm, n, blocks=(0.2, 0.5)):
    return [{"arm": arm, "seed": s, "episodes": 400, "episodes_to_converge": 400, "converged": False,
             "collisions": 100 + 10 * s, "training_steps": 5000 + s, "failed_episodes": 50, "final_mean_q": 1.0,
             "final_success_ratio": 0.5, "success_ratio_blocks": list(blocks), "wall_s": 60.0 + s}
            for s in range(n)]


def _store(root, profile, exp, rows):
    d = root / profile / exp
    d.mkdir(parents=True)
    (d / "summary.json").write_text(json.dumps(rows))
    return d


def test_each_experiment_shows_its_best_stored_profile(tmp_path):
    for exp in ("exp1", "exp2", "exp3"):
        _store(tmp_path, "quick", exp, _runs("standard", 2))
    _store(tmp_path, "medium", "exp2", _runs("env1-exp", 5))
    _store(tmp_path, "full", "exp3", _runs("env1-fixed", 1))
    (tmp_path / "medium" / "exp1").mkdir()                   # a sweep folder without summary.json
    picks = R.pick_profiles(tmp_path)
    assert picks == {"exp1": "quick", "exp2": "medium", "exp3": "full", "exp4": None, "sim2real": None}
    assert R.stored_profiles(tmp_path, "exp3") == ["full", "quick"]
    md = R.overview_markdown(tmp_path, picks)
    assert "| exp2 (§6.2.2, §7.2) | medium | 5 (seeds 0, 1, 2, 3, 4) | 1 of 6 | quick |" in md
    assert "| exp4 (§6.2.4, §7.4) | nothing stored |" in md
    assert "PIPELINE CHECK ONLY" in md and "| medium | a reduced scale" in md and "| full | the thesis's" in md


def test_scale_text_is_made_from_the_profile():
    assert "40 episodes of ≤ 150 steps, 3 × 64 networks, 2 seeds per arm" in R.scale_text("quick")
    assert R.scale_text("full").startswith("the thesis's scale (2000 episodes of ≤ 1000 steps, 3 × 512")


def test_a_partial_sweep_matches_its_recomputation_and_says_what_is_missing(tmp_path):
    rows = _runs("env1-exp", MIN_SEEDS) + _runs("env1-exp-map", 3, blocks=(0.3, 0.6))
    d = _store(tmp_path, "medium", "exp2", rows)
    reanalyze(tmp_path, "medium")
    s = R.load_sweep(tmp_path, "exp2", "medium")
    assert s.claims_match and s.tables_match and s.seeds == [0, 1, 2, 3, 4]
    assert s.verdict.startswith("Of 12 claims") and "| claim |" in s.claims_table and "Table 7.1" not in s.claims_table
    titles = [t for t, _ in R.window_tables(s.tables_md)]
    assert [t[:9] for t in titles] == ["Table 7.1", "Table 7.2", "Table 7.3"]
    t71 = dict(R.window_tables(s.tables_md))[titles[0]]
    assert "| 200 | 3 % → 1.5 % |" in t71 and "| 400 |" in t71 and "Table 7.2" not in t71
    claims = json.loads((d / "claims.json").read_text())
    claims[0]["ours"] = (claims[0]["ours"] or 0) + 1.0      # a stale or edited claims.json is caught
    (d / "claims.json").write_text(json.dumps(claims))
    (d / "tables.md").write_text(s.tables_md.replace("Of 12 claims", "Of 11 claims"))
    s2 = R.load_sweep(tmp_path, "exp2", "medium")
    assert not s2.claims_match and not s2.tables_match
    (d / "claims.json").unlink()
    (d / "tables.md").unlink()
    s3 = R.load_sweep(tmp_path, "exp2", "medium")
    assert not s3.claims_match and not s3.tables_match and s3.verdict == "" and s3.claims == []
    cov = R.coverage_section(tmp_path, "medium")
    assert not cov.startswith("#") and "| exp2 | env1-exp-map | 0, 1, 2 | 3, 4 |" in cov
    assert "| exp1 | standard | none | 0, 1, 2, 3, 4 |" in cov and "runs are missing" in cov


def test_figures_in_thesis_order_with_captions_and_a_reason_for_each_absent_one(tmp_path):
    d = _store(tmp_path, "medium", "exp2", _runs("env1-exp", 2) + _runs("env1-exp-map", 2))
    figs = d / "figures"
    figs.mkdir()
    for name in ("table7_1_success_ratio", "fig7_5_crash_ratio", "fig7_4_collisions_steps", "all_arms_mean_q",
                 "zz_extra", "all_arms_crash_ratio", "fig7_11_trajectories"):
        (figs / f"{name}.png").write_bytes(b"\x89PNG")
    (figs / "captions.json").write_text(json.dumps({"fig7_5_crash_ratio.png": "Fig. 7.5: Crash ratio."}))
    (figs / "skipped.json").write_text(json.dumps({"fig7_10_evaluation_targets.png": "no evaluation.json in X"}))
    entries = R.figure_entries(d, "exp2")
    shown = [e.name for e in entries if e.path]
    assert shown == ["fig7_4_collisions_steps", "table7_1_success_ratio", "fig7_5_crash_ratio",
                     "fig7_11_trajectories", "all_arms_crash_ratio", "all_arms_mean_q", "zz_extra"]
    by = {e.name: e for e in entries}
    assert by["fig7_5_crash_ratio"].caption == "Fig. 7.5: Crash ratio." and by["fig7_4_collisions_steps"].caption == ""
    assert by["fig7_6_crash_ratio"].missing == "no runs of arm(s) env1-diff, env1-diff-map stored yet"
    assert by["fig6_5_reward_manifold_env2"].missing == "no runs of arm(s) env2-exp stored yet"
    assert by["fig7_10_evaluation_targets"].missing == "no evaluation.json in X"          # publish's own reason
    assert "checkpoint" in by["fig6_4_reward_manifold_slam_env1"].missing
    assert "re-run python -m slamnav.viz.publish" in by["fig7_3_mean_q"].missing
    assert all(bool(e.path) != bool(e.missing) for e in entries)
    order = [e.thesis for e in entries if e.thesis]
    assert order.index("Fig. 7.4") < order.index("Table 7.1") < order.index("Fig. 7.5") < order.index("Fig. 7.10")
    assert R.figure_entries(tmp_path / "medium" / "exp4", "exp4")[0].missing.startswith("no runs of arm(s) ou")


def test_render_records_why_a_figure_was_not_drawn(tmp_path):
    def missing():
        raise MissingData("no runs of arm(s) b in this sweep")
    img = np.full((20, 30, 3), 200, np.uint8)
    render([Planned("a", "Fig. 7.1", "a figure", lambda: img), Planned("b", "Fig. 7.2", "b", missing)], tmp_path)
    assert json.loads((tmp_path / "skipped.json").read_text()) == {"b.png": "no runs of arm(s) b in this sweep"}
    render([Planned("b", "Fig. 7.2", "b", lambda: img)], tmp_path)                # drawn now: reason dropped
    assert json.loads((tmp_path / "skipped.json").read_text()) == {}
    assert {p.name for p in tmp_path.glob("*.png")} == {"a.png", "b.png"}


def test_markdown_tables_become_html_tables_one_each():
    md = "intro\n\n| a | b |\n|---|---|\n| **x** | <y> |\n\nnote\n\n| c |\n|:-:|\n| `z` |\n"
    out = R.markdown_table_html(md)
    assert out.count("<table") == 2 and "<th>a</th><th>b</th>" in out and "<td>x</td><td>&lt;y&gt;</td>" in out
    assert "<td>z</td>" in out and "intro" not in out and "---" not in out
    assert R.markdown_table_html("no table here") == ""
    assert R.section("# A\n\n## Verdict\n\ntext\n### sub\nmore\n## Next\nx", "Verdict") == "text\n### sub\nmore"


def _s2r_rows(n):
    rows = []
    for s in range(n):
        r = {"seed": s, "wall_s": 300.0, "iterations": 3}
        for k in range(4):
            r |= {f"sim_success_{k}": 0.8, f"real_success_{k}": 0.6 + 0.05 * k + 0.01 * s,
                  f"mismatch_{k}": 0.5 - 0.1 * k, f"mismatch_reference_{k}": 0.6 - 0.1 * k}
            if k:
                r |= {f"val_mse_sim_{k}": 0.02, f"val_mse_corrected_{k}": 0.01, f"reduction_{k}": 0.5}
        rows.append(r)
    return rows


def test_the_sim2real_study_is_picked_checked_and_its_figures_listed(tmp_path):
    from slamnav.experiments import sim2real_tables
    rows = _s2r_rows(3)
    d = _store(tmp_path, "medium", R.SIM2REAL, rows)
    sim2real_tables.analyze(rows, d, "medium")
    assert R.pick_profiles(tmp_path)[R.SIM2REAL] == "medium"
    s = R.load_sweep(tmp_path, R.SIM2REAL, "medium")
    assert s.claims_match and s.tables_match and s.seeds == [0, 1, 2] and "reality-gap" in s.verdict
    assert "| claim |" in R.section(s.tables_md, "Claims") and "iteration 3" in R.section(s.tables_md, "Per iteration")
    assert "| sim2real (§7.5) | medium | 3 (seeds 0, 1, 2) | Algorithm 9 on exp2 env1-exp-map | — |" in \
        R.overview_markdown(tmp_path, R.pick_profiles(tmp_path))
    assert "| sim2real |" in R.coverage_section(tmp_path, "medium")
    assert R.sim2real_figure_entries(d) == ([], [])
    for seed in (2, 1):
        (d / "figures" / f"seed{seed}").mkdir(parents=True)
    (d / "figures" / "seed1" / "sim2real_losses.png").write_bytes(b"\x89PNG")
    (d / "figures" / "seed1" / "skipped.json").write_text(json.dumps({"sim2real_trajectories_before.png": "why"}))
    entries, seeds = R.sim2real_figure_entries(d)
    assert seeds == [1, 2] and [e.thesis for e in entries] == ["Fig. 7.16", "Fig. 7.17", "Fig. 7.18", "§7.5"]
    assert entries[0].missing == "why" and entries[1].path.name == "sim2real_losses.png" and entries[2].missing
