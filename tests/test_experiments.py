"""The thesis experiments as sweeps: end to end in the tiny profile, resumable, backend-independent."""

import json
import os

import pytest

from slamnav.experiments.analysis import CLAIMS, analyze
from slamnav.experiments.verdicts import WORDS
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
    assert "| claim | thesis: A → B | thesis | ours: A → B | ours | 95 % CI | seeds | power | verdict |" in md
    assert "Pipeline check, not the thesis's scale" in md
    assert len((out / "tables.csv").read_text().splitlines()) == len(rows) + 1
    assert len(json.loads((out / "summary.json").read_text())) == len(results)
    for r in rows:
        assert r["verdict"] in WORDS
        # tiny: 2 seeds, never an interval, so never a verdict but "inconclusive"
        assert r["verdict"] in ("n/a", "inconclusive") and (r["verdict"] == "n/a" or r["note"] == "2 seeds: no interval")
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


def test_a_run_with_another_arms_config_is_copied_not_retrained(tmp_path, capsys):
    """exp4's OU arm is exp2's env1-exp-map but for its name: with that run finished under the same
    root, the sweep copies it (checkpoint included) and only evaluates; the copy equals what
    training it would give (trained alone in another root), every column but the clock."""
    import csv
    from slamnav.config import load_config
    from slamnav.experiments.sweep import run_dir, sweep
    sweep("exp2", "tiny", [0], root=tmp_path / "a", arms=["env1-exp-map"])
    capsys.readouterr()
    sweep("exp4", "tiny", [0], root=tmp_path / "a", arms=["ou", "param"])
    out = capsys.readouterr().out
    ou, param = run_dir(tmp_path / "a", "exp4", "tiny", "ou", 0), run_dir(tmp_path / "a", "exp4", "tiny", "param", 0)
    assert f"{ou}: the same config as" in out and str(param) not in out
    assert load_config(ou / "config.toml").name == "exp4-ou" and (ou / "evaluation.json").exists()
    assert (ou / "checkpoint" / "state.pt").exists()
    sweep("exp4", "tiny", [0], root=tmp_path / "b", arms=["ou"])               # trained for real
    alone = run_dir(tmp_path / "b", "exp4", "tiny", "ou", 0)

    def rows(d, name):
        with open(d / name) as f:
            return [{k: v for k, v in r.items() if k != "wall_time"} for r in csv.DictReader(f)]
    assert rows(ou, "episodes.csv") == rows(alone, "episodes.csv")
    assert (ou / "config.toml").read_text() == (alone / "config.toml").read_text()
    assert json.loads((ou / "evaluation.json").read_text())["success_ratio"] == \
        json.loads((alone / "evaluation.json").read_text())["success_ratio"]


def test_which_arms_train_the_same_run():
    """Under every profile, exp4's ou and exp3's env1-fixed train exp2's env1-exp-map run (an
    explicit default is no difference); exp3's random-start arm and exp4's param arm do not."""
    from slamnav.config import load_config
    from slamnav.experiments.definitions import EXPERIMENTS, PROFILES, arm_overrides
    from slamnav.experiments.sweep import same_run

    def cfg(exp, arm, prof):
        return load_config("thesis", arm_overrides(EXPERIMENTS[exp].arm(arm), PROFILES[prof], 0, f"{exp}-{arm}"))
    for prof in ("medium", "full"):
        base = cfg("exp2", "env1-exp-map", prof)
        assert same_run(cfg("exp4", "ou", prof), base) and same_run(cfg("exp3", "env1-fixed", prof), base)
        assert not same_run(cfg("exp3", "env1-random", prof), base) and not same_run(cfg("exp4", "param", prof), base)
    assert not same_run(cfg("exp2", "env1-exp-map", "medium"), cfg("exp2", "env1-exp-map", "full"))


def test_sweep_names_an_arm_the_experiment_does_not_have(tmp_path):
    """``--arms`` (or ``arms=``) with a name the experiment lacks is an error naming it and the
    experiment's arms, before anything runs."""
    from slamnav.experiments.sweep import sweep
    with pytest.raises(ValueError, match=r"nope not an arm of exp2; its arms: env1-exp, env1-exp-map"):
        sweep("exp2", "tiny", [0], root=tmp_path, arms=["env1-exp", "nope"])
    assert not any(tmp_path.iterdir())
