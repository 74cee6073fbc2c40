"""The thesis experiments as sweeps: end to end in the tiny profile, resumable, backend-independent."""

import json
import os

import pytest

from slamnav.experiments.analysis import CLAIMS, analyze
from slamnav.experiments.definitions import EXPERIMENTS, PROFILES, arm_overrides, parse_seeds
from slamnav.experiments.sweep import run_dir, sweep


@pytest.mark.parametrize("name", sorted(EXPERIMENTS))
def test_each_experiment_runs_end_to_end_and_writes_its_tables(tmp_path, name):
    results = sweep(name, "tiny", root=tmp_path)
    exp = EXPERIMENTS[name]
    assert len(results) == len(exp.arms) * len(PROFILES["tiny"].seeds)
    rows = analyze(name, results, tmp_path / "tiny" / name, "tiny")
    assert [r["claim"] for r in rows] == [c.claim for c in CLAIMS[name]]
    out = tmp_path / "tiny" / name
    md = (out / "tables.md").read_text()
    assert "| claim | thesis: A → B | thesis: change | ours: A → B | ours: change | 95 % CI | seeds | verdict |" in md
    assert "Pipeline check, not the thesis's scale" in md
    assert len((out / "tables.csv").read_text().splitlines()) == len(rows) + 1
    assert len(json.loads((out / "summary.json").read_text())) == len(results)
    for r in rows:
        assert r["verdict"] in ("agrees", "disagrees", "inconclusive", "n/a")
        assert r["verdict"] == "n/a" or r["note"] in ("2 seeds: no interval", "not reached") \
            or r["note"].startswith("2 seeds: no interval")             # tiny: 2 seeds, never an interval
    for arm in exp.arms:                       # every run trained and was evaluated
        d = run_dir(tmp_path, name, "tiny", arm.name, 0)
        assert (d / "evaluation.json").exists()
        for lay in arm.evaluate_on:
            assert (d / f"evaluation_{lay}.json").exists()
        if arm.tour:
            assert (d / "tour.json").exists()


def mtimes(root):
    return {p: p.stat().st_mtime_ns for p in root.rglob("episodes.csv")}


def test_interrupted_sweep_completes_only_what_was_missing(tmp_path):
    from slamnav.config import load_config
    from slamnav.train import Trainer
    sweep("exp1", "tiny", [0, 1], root=tmp_path, arms=["standard"])            # part of the sweep
    done = mtimes(tmp_path)
    assert len(done) == 2
    # an interrupted run: two of its four episodes, then "killed"
    arm, prof = EXPERIMENTS["exp1"].arm("combined"), PROFILES["tiny"]
    d = run_dir(tmp_path, "exp1", "tiny", "combined", 0)
    cfg = load_config("thesis", arm_overrides(arm, prof, 0, "exp1-combined"))
    Trainer(cfg, d).run(progress_bar=False, stop_after=2)
    assert not json.loads((d / "status.json").read_text())["finished"]
    results = sweep("exp1", "tiny", [0, 1], root=tmp_path)
    after = mtimes(tmp_path)
    for p, t in done.items():
        assert after[p] == t, f"{p} was re-run"                                 # finished: skipped
    assert json.loads((d / "status.json").read_text())["finished"]              # resumed
    assert (run_dir(tmp_path, "exp1", "tiny", "combined", 1) / "evaluation.json").exists()   # new
    assert len(results) == 4
    # the resumed run equals one that was never interrupted
    fresh = tmp_path / "fresh"
    Trainer(cfg, fresh).run(progress_bar=False)
    strip = lambda p: [l.rsplit(",", 1)[0] for l in p.read_text().splitlines()]   # noqa: E731 (wall_time)
    assert strip(d / "episodes.csv") == strip(fresh / "episodes.csv")


def test_local_and_ray_backends_give_identical_metrics(tmp_path):
    ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'slamnav[ray]')")
    assert ray
    # the combined arm: SLAM, the map term and DDPG all run inside the workers
    local = sweep("exp1", "tiny", [0, 1], workers=2, backend="local", root=tmp_path / "local", arms=["combined"])
    remote = sweep("exp1", "tiny", [0, 1], workers=2, backend="ray", root=tmp_path / "ray", arms=["combined"])
    assert len(local) == 2
    # NaN (e.g. actions to reach when nothing was reached) compares equal as JSON text; the
    # training clock (wall_s) is the one metric that is not a function of the seed
    assert all(r["wall_s"] > 0 for r in local + remote)
    same = [[{k: v for k, v in r.items() if k != "wall_s"} for r in rs] for rs in (local, remote)]
    assert json.dumps(same[0], sort_keys=True) == json.dumps(same[1], sort_keys=True)


def test_seed_lists_and_bad_names():
    assert parse_seeds("0-9") == list(range(10))
    assert parse_seeds("0,3,5") == [0, 3, 5] and parse_seeds("2") == [2]
    with pytest.raises(ValueError, match="seeds"):
        parse_seeds("a-b")
    with pytest.raises(ValueError, match="experiment"):
        sweep("exp9")
    with pytest.raises(ValueError, match="profile"):
        sweep("exp1", "huge")


def test_profiles_change_sizes_not_logic():
    """Every override a profile makes is a size: episodes, step limits, widths, counts."""
    size_keys = {"env.max_steps", "warmup_steps", "checkpoint_every", "q_log_every", "agent.hidden",
                 "agent.batch_size", "agent.buffer_size", "slam.n_particles", "evaluation.targets",
                 "evaluation.max_steps"}
    for prof in PROFILES.values():
        assert {o.split("=")[0] for o in prof.overrides} <= size_keys


def test_cli_reproduce_rejects_unknown_experiment(tmp_path):
    import subprocess
    import sys
    r = subprocess.run([sys.executable, "-m", "slamnav.cli", "reproduce", "exp9", "--root", str(tmp_path)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "exp9" in r.stderr


def test_sweep_eta_counts_only_work_done_in_this_sweep(monkeypatch):
    """A run resumed from a checkpoint at episode 500 of 1000 must not make the ETA look short at the
    start and then grow: the rate comes from the episodes trained since the sweep began."""
    from slamnav.experiments import sweep as sw
    clock = [0.0]
    monkeypatch.setattr(sw.time, "monotonic", lambda: clock[0])
    prog = sw.SweepProgress("exp1", "medium", total=1, quiet=True)
    prog.episode(("combined", 1), 501, 1000)             # the first episode after the resume
    clock[0] = 100.0
    prog.episode(("combined", 1), 601, 1000)             # 100 episodes in 100 s: 399 left, 399 s
    assert prog.text().endswith("ETA 6 min 39 s"), prog.text()
