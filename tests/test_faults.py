"""Faults and bad input on the commands a new user runs first: every one exits with a clear
message naming what was wrong, and nothing already written is lost or changed."""

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from slamnav.config import load_config
from slamnav.train import CHECKPOINT, PREVIOUS, Trainer, load_latest

TINY = ["max_steps=40", "warmup_steps=30", "q_log_every=20", "success_window=2",
        "agent.hidden=[16, 16, 16]", "agent.batch_size=16", "agent.buffer_size=2000",
        "slam.n_particles=3", "evaluation.targets=3", "evaluation.max_steps=30"]
SETS = [x for s in TINY for x in ("--set", s)]


def cli(*args, cwd=None, **kw):
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]), OMP_NUM_THREADS="1")
    return subprocess.run([sys.executable, "-m", "slamnav.cli", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd, env=env, **kw)


def snapshot(d: Path) -> dict:
    """Every file under ``d`` with its content hash and mtime."""
    return {str(p.relative_to(d)): (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
            for p in sorted(d.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A finished 4-episode run with two checkpoints (state.pt and previous.pt)."""
    d = tmp_path_factory.mktemp("run") / "demo"
    cfg = load_config("quick", TINY + ["episodes=4", "checkpoint_every=2"])
    Trainer(cfg, d).run(progress_bar=False)
    assert (d / CHECKPOINT).exists() and (d / PREVIOUS).exists()
    return d


def copy_run(src: Path, dst: Path) -> Path:
    import shutil
    shutil.copytree(src, dst)
    return dst


@pytest.mark.parametrize("damage", ["truncated", "empty", "garbage"])
def test_unreadable_checkpoint_falls_back_to_the_previous_one(trained, tmp_path, damage):
    d = copy_run(trained, tmp_path / "demo")
    ck = d / CHECKPOINT
    good = ck.read_bytes()
    ck.write_bytes({"truncated": good[:len(good) // 3], "empty": b"", "garbage": b"\x00garbage" * 50}[damage])
    bad = ck.read_bytes()
    r = cli("train", d / "config.toml", "--out", d, "--resume", "--quiet", "--set", "episodes=6")
    assert r.returncode == 0, r.stderr
    assert "warning:" in r.stderr and "checkpoint/state.pt is not a readable checkpoint" in r.stderr
    assert "previous.pt instead" in r.stderr and "Traceback" not in r.stderr
    assert (d / "checkpoint" / "state.pt.unreadable").read_bytes() == bad        # kept, not deleted
    assert json.loads((d / "status.json").read_text())["episodes_done"] == 6
    load_latest(d)                                                           # the new one loads


def test_no_readable_checkpoint_says_so_and_changes_nothing(trained, tmp_path):
    d = copy_run(trained, tmp_path / "demo")
    (d / CHECKPOINT).write_bytes(b"")
    (d / PREVIOUS).write_bytes(b"not a checkpoint")
    before = snapshot(d)
    r = cli("train", d / "config.toml", "--out", d, "--resume", "--quiet", "--set", "episodes=6")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "state.pt is not a readable checkpoint" in r.stderr and "previous.pt" in r.stderr
    assert "to start the run again" in r.stderr and "without --resume" in r.stderr
    assert snapshot(d) == before


def test_a_checkpoint_that_does_not_load_back_is_never_rotated_in(trained, tmp_path, monkeypatch):
    import slamnav.checkpoints as T
    d = copy_run(trained, tmp_path / "demo")
    before = snapshot(d / "checkpoint")
    monkeypatch.setattr(T, "read_training_checkpoint", lambda path: (_ for _ in ()).throw(RuntimeError("bad zip")))
    with pytest.raises(T.RunError, match="does not load back"):
        T.save_rotating({"agent": {}, "progress": {}}, d)
    assert snapshot(d / "checkpoint") == before


def test_resume_with_a_different_config_names_the_fields(trained, tmp_path):
    d = copy_run(trained, tmp_path / "demo")
    before = snapshot(d)
    r = cli("train", "quick", "--out", d, "--resume", "--quiet", *SETS, "--set", "episodes=4",
            "--set", "agent.hidden=[32, 32]", "--set", "seed=5")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "agent.hidden: [16, 16, 16] in the run, [32, 32] now" in r.stderr
    assert "seed: 0 in the run, 5 now" in r.stderr and "checkpoint_every" in r.stderr   # quick.toml's 10 vs 2
    assert snapshot(d) == before


def test_resume_with_more_episodes_extends_the_run_and_its_config(trained, tmp_path):
    d = copy_run(trained, tmp_path / "demo")
    r = cli("train", d / "config.toml", "--out", d, "--resume", "--quiet", "--set", "episodes=7")
    assert r.returncode == 0, r.stderr
    assert "episodes = 7" in (d / "config.toml").read_text()
    assert len((d / "episodes.csv").read_text().splitlines()) == 8
    before = snapshot(d)
    r = cli("train", d / "config.toml", "--out", d, "--resume", "--quiet", "--set", "episodes=3")
    assert r.returncode == 2 and "episodes=3" in r.stderr and "already done 7" in r.stderr
    assert snapshot(d) == before


def test_failed_init_from_leaves_no_run_directory(tmp_path):
    r = cli("train", "quick", "--out", tmp_path / "new", "--quiet", *SETS, "--set", "init_from=/nope")
    assert r.returncode == 2 and "init_from" in r.stderr and "/nope" in r.stderr
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "new").exists()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_during_training_checkpoints_and_prints_the_resume_command(tmp_path, sig):
    d = tmp_path / "demo"
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]), OMP_NUM_THREADS="1")
    proc = subprocess.Popen([sys.executable, "-m", "slamnav.cli", "train", "quick", "--out", str(d), "--quiet",
                             *SETS, "--set", "episodes=500", "--set", "checkpoint_every=100"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 120
    while not (d / "config.toml").exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.1)
    time.sleep(1.0)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    cmd = f"slamnav train {d / 'config.toml'} --out {d} --resume"
    assert cmd in err and signal.Signals(sig).name in err
    done = json.loads((d / "status.json").read_text())["episodes_done"]
    assert 0 < done < 500 and load_latest(d)["progress"]["episode"] == done
    r = cli("train", d / "config.toml", "--out", d, "--resume", "--quiet", "--set", f"episodes={done + 1}")
    assert r.returncode == 0, r.stderr                    # the printed command (shortened) resumes it
    assert json.loads((d / "status.json").read_text())["episodes_done"] == done + 1


@pytest.mark.parametrize("n", ["0", "-3"])
def test_evaluate_with_a_bad_target_count_exits_2_and_touches_nothing(trained, n):
    before = snapshot(trained)
    r = cli("evaluate", trained, "--targets", n)
    assert r.returncode == 2 and "--targets" in r.stderr and n in r.stderr and "Traceback" not in r.stderr
    assert snapshot(trained) == before


def test_reevaluating_with_other_settings_keeps_the_first_evaluation_and_json_is_strict(trained, tmp_path):
    d = copy_run(trained, tmp_path / "demo")
    assert cli("evaluate", d).returncode == 0
    first = (d / "evaluation.json").read_bytes()
    r = cli("evaluate", d, "--targets", "2")
    assert r.returncode == 0, r.stderr
    assert (d / "evaluation.json").read_bytes() == first
    other = json.loads((d / "targets2" / "evaluation.json").read_text())
    assert other["n_targets"] == 2 and (d / "targets2" / "evaluation_trajectories.npz").exists()
    for text in (first.decode(), (d / "targets2" / "evaluation.json").read_text(), r.stdout):
        assert "NaN" not in text and "Infinity" not in text
        json.loads(text, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))
    ev = json.loads(first)
    if ev["reached"] == 0:                              # nothing reached: no mean → null, not NaN
        assert ev["actions_mean"] is None


def test_sweep_reports_one_line_per_finished_run(tmp_path):
    r = cli("sweep", "exp1", "--profile", "tiny", "--seeds", "0", "--root", tmp_path / "runs")
    assert r.returncode == 0, r.stderr
    lines = [l for l in r.stderr.splitlines() if "] " in l and "runs done" in l]
    assert [l.split("]")[0].split("[")[1] for l in lines] == ["1/2", "2/2"]
    assert {"standard seed0", "combined seed0"} == {l.split("] ")[1].split(" trained")[0] for l in lines}
    again = cli("sweep", "exp1", "--profile", "tiny", "--seeds", "0", "--root", tmp_path / "runs")
    assert again.stderr.count("already finished;") == 2


@pytest.mark.parametrize("to_group", [True, False])
def test_signal_during_a_sweep_checkpoints_every_running_run(tmp_path, to_group):
    """Ctrl-C reaches the whole process group; ``kill PID`` (SIGTERM) only the parent, which
    passes it on to its workers. Either way: every started run has a checkpoint, exit 130, the
    exact command to resume, no traceback."""
    root = tmp_path / "R"
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]), OMP_NUM_THREADS="1")
    args = ["sweep", "exp1", "--profile", "quick", "--seeds", "0", "--workers", "2", "--root", str(root)]
    proc = subprocess.Popen([sys.executable, "-m", "slamnav.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, start_new_session=True)
    deadline = time.monotonic() + 180
    while not list(root.rglob("config.toml")) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
    time.sleep(1.0)
    if to_group:
        os.killpg(proc.pid, signal.SIGINT)
    else:
        proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=180)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "resume with:" in err and f"slamnav {' '.join(args)}" in err
    started = [c.parent for c in root.rglob("config.toml")]
    assert started and all(load_latest(d)["progress"]["episode"] >= 0 for d in started)
