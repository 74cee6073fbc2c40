"""``slamnav reproduce sim2real``: Algorithm 9 per seed on exp2's env1-exp-map policy (tiny
sizes), skipping finished seeds; the missing-source error; tables regenerated from the stored
summary; publishing copies the small files only."""

import json
import shutil

import pytest

from slamnav.cli import main
from slamnav.experiments import sim2real_sweep as s2r
from slamnav.experiments.sweep import run_dir, sweep


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """A tiny root with exp2's env1-exp-map seed 0 trained and the sim2real of seed 0 run once."""
    root = tmp_path_factory.mktemp("root")
    sweep("exp2", "tiny", [0], root=root, arms=["env1-exp-map"])
    assert main(["reproduce", "sim2real", "--profile", "tiny", "--seeds", "0", "--out", str(root), "--quiet"]) == 0
    return root


def test_sweep_writes_each_seed_beside_an_untouched_source_and_skips_it_when_finished(campaign, capsys):
    d = s2r.seed_dir(campaign, "tiny", 0)
    assert d == campaign / "tiny" / "sim2real" / "seed0" and s2r.finished(d)
    src = run_dir(campaign, "exp2", "tiny", "env1-exp-map", 0)
    assert not (src / "sim2real").exists()
    m = json.loads((d / "metrics.json").read_text())
    assert m["iterations_done"] == 3 and m["run_dir"] == str(src) and m["wall_s"] > 0
    rows = json.loads((campaign / "tiny" / "sim2real" / "summary.json").read_text())
    assert [r["seed"] for r in rows] == [0] and rows[0]["real_success_3"] == m["real_success_after"]
    stamp = (d / "metrics.json").stat().st_mtime_ns
    res = s2r.sweep("tiny", [0], root=campaign, quiet=True)
    assert res[0]["skipped"] and (d / "metrics.json").stat().st_mtime_ns == stamp
    md = (campaign / "tiny" / "sim2real" / "tables.md").read_text()
    assert "not hardware" in md and "1 seed: no interval" in md and "(a) direct transfer" in md


def test_missing_source_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys):
    assert main(["reproduce", "sim2real", "--profile", "tiny", "--seeds", "3", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "seed3" in err and "slamnav sweep exp2 --profile tiny --seeds 3" in err
    assert list(tmp_path.iterdir()) == []


def test_tables_regenerate_from_the_stored_summary_and_publish_copies_small_files_only(campaign, tmp_path):
    from slamnav.experiments.analysis import reanalyze
    from slamnav.viz.publish import publish
    dst = tmp_path / "results"
    publish(campaign, dst, "tiny")
    pub = s2r.seed_dir(dst, "tiny", 0)
    names = {p.relative_to(pub).as_posix() for p in pub.rglob("*") if p.is_file()}
    assert {"metrics.json", "iterations.csv", "losses.csv", "trajectories_iter0.npz", "trajectories_iter3.npz",
            "transitions.npz", "iter1/episodes.csv", "iter3/config.toml"} <= names
    assert not any(n.endswith(".pt") or "checkpoint" in n for n in names)
    # Figs. 7.16–7.18 drawn per seed from the published files, with captions, in the gallery
    figs = dst / "tiny" / "sim2real" / "figures" / "seed0"
    assert {"sim2real_losses.png", "sim2real_trajectories_before.png", "sim2real_trajectories_after.png"} <= \
        {p.name for p in figs.glob("*.png")}
    caps = json.loads((figs / "captions.json").read_text())
    assert caps["sim2real_trajectories_after.png"].startswith("Fig. 7.18:")
    assert "sim2real/figures/seed0/sim2real_losses.png" in (dst / "tiny" / "index.html").read_text()
    # every .md regenerates byte for byte from the stored summaries alone
    fresh = tmp_path / "fresh"
    for src in dst.glob("tiny/*/summary.json"):
        (fresh / src.relative_to(dst)).parent.mkdir(parents=True)
        shutil.copy(src, fresh / src.relative_to(dst))
    rows = reanalyze(fresh, "tiny")
    assert "sim2real" in rows and len(rows["sim2real"]) == 5
    for rel in ("tiny/sim2real/tables.md", "tiny/summary.md"):
        assert (fresh / rel).read_text() == (dst / rel).read_text()
    summary = (dst / "tiny" / "summary.md").read_text()
    assert "## sim2real" in summary and "| sim2real | Algorithm 9" in summary
    # a published seed is adopted by --skip-done-from instead of re-run (no source needed)
    other = tmp_path / "other"
    res = s2r.sweep("tiny", [0], root=other, skip_done_from=dst / "tiny", quiet=True)
    assert res[0]["skipped"] and s2r.finished(s2r.seed_dir(other, "tiny", 0))


def test_claim_rules():
    from slamnav.experiments.sim2real_tables import evaluate_claims
    rows = [{"seed": s, "iterations": 1, "sim_success_0": 0.9, "real_success_0": 0.88 + 0.01 * s,
             "real_success_1": 0.5, "mismatch_reference_0": 0.2 + 0.01 * s, "mismatch_reference_1": 0.1,
             "mismatch_0": 0.2, "mismatch_1": 0.3 + 0.01 * s, "val_mse_sim_1": 0.05, "val_mse_corrected_1": 0.02}
            for s in range(5)]
    v = {r["claim"][:4]: r["verdict"] for r in evaluate_claims(rows, reps=500)}
    assert v == {"(a) ": "equivalent", "(b1)": "reproduced", "(b2)": "opposite", "(b3)": "differs",
                 "(b4)": "reproduced"}
    assert {r["verdict"] for r in evaluate_claims(rows[:4], reps=500)} == {"inconclusive"}


def test_medium_profile_keeps_the_thesis_sizes():
    """§6.3.1.1 / §7.5: 2000 transitions per iteration, 3:1, 3 × 300; M = 3 in the sweep."""
    from slamnav.sim2real.profiles import MEDIUM_SIZING, PROFILES
    med = PROFILES["medium"]
    assert (med.transitions, med.val_fraction, med.hidden, s2r.ITERATIONS) == (2000, 0.25, (300, 300, 300), 3)
    assert (med.eval_targets, med.eval_max_steps) == (100, 400) and "Measured" in MEDIUM_SIZING


def test_noise_probe_runs_keeps_small_files_skips_finished_and_tabulates(campaign, tmp_path):
    """The fine-tuning-noise probe: Algorithm 9 with ``finetune_noise_scale`` on the sweep's
    source policy, only the small files kept, a finished (scale, seed) skipped, and a table with
    the campaign's own seed as scale 1."""
    from slamnav.studies import sim2real_noise as probe
    out = tmp_path / "probe"
    probe.run(campaign, [0.5], [0], out, log=lambda m: None, profile="tiny")
    d = probe.probe_dir(out, 0.5, 0)
    assert sorted(p.name for p in d.iterdir()) == sorted(probe.KEEP) and sorted(p.name for p in out.iterdir()) == ["scale0.5"]
    m = json.loads((d / "metrics.json").read_text())
    assert m["overrides"] == ["finetune_noise_scale=0.5"] and m["config"]["finetune_noise_scale"] == 0.5
    stamp = (d / "metrics.json").stat().st_mtime_ns
    probe.run(campaign, [0.5], [0], out, log=lambda m: None, profile="tiny")
    assert (d / "metrics.json").stat().st_mtime_ns == stamp
    md = probe.write_table(out, campaign / "tiny" / "sim2real")
    assert [r["scale"] for r in probe.collect(out, campaign / "tiny" / "sim2real")] == [1.0, 0.5]
    assert "| 0.5 | 0 |" in md and "| 1 | 0 |" in md
    assert probe.main(["table", "--out", str(tmp_path / "none")]) == 2


def test_stored_noise_probe_table_regenerates():
    from pathlib import Path
    from slamnav.studies import sim2real_noise as probe
    out = Path(__file__).resolve().parents[1] / "results" / "diagnosis" / "sim2real_noise"
    stored = (out / "sim2real_noise.md").read_text()
    assert probe.markdown(probe.collect(out, out.parents[1] / "medium" / "sim2real")) == stored
