"""The training pipeline: files and columns, determinism, kill-and-resume, bad configs."""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from slamnav.config import ConfigError, load_config
from slamnav.train import EPISODE_COLUMNS, Trainer

#: Tiny runs: 32-unit networks, 40-step episodes, a light filter. Only sizes differ from the
#: thesis config, so these exercise exactly the code a full run uses.
TINY = ["episodes=4", "max_steps=40", "warmup_steps=30", "q_log_every=20", "success_window=2",
        "checkpoint_every=2", "agent.hidden=[32, 32, 32]", "agent.batch_size=16",
        "slam.n_particles=4", "evaluation.targets=3", "evaluation.max_steps=40"]


def read_csv(path):
    with open(path) as f:
        return list(csv.reader(f))


def without_wall_time(rows):
    i = rows[0].index("wall_time")
    return [r[:i] + r[i + 1:] for r in rows]


@pytest.mark.parametrize("reward,map_term,pose_source", [
    ("exp", False, "true"), ("diff", False, "true"),      # standard RL, SLAM off
    ("exp", True, "slam"), ("diff", True, "slam"),        # RL & SLAM: the map term, SLAM pose
    ("exp", False, "slam"),                               # SLAM for localisation only
])
def test_quick_run_writes_documented_files(tmp_path, reward, map_term, pose_source):
    cfg = load_config("quick", TINY + [f"reward={reward}", f"map_term={str(map_term).lower()}",
                                       f"pose_source={pose_source}"])
    assert cfg.uses_slam == (map_term or pose_source == "slam")
    Trainer(cfg, tmp_path).run(progress_bar=False)
    for name in ("config.toml", "versions.json", "episodes.csv", "q_values.csv", "success_ratio.csv",
                 "status.json", "checkpoint/state.pt"):
        assert (tmp_path / name).exists(), name
    ep = read_csv(tmp_path / "episodes.csv")
    assert ep[0][:len(EPISODE_COLUMNS)] == EPISODE_COLUMNS and len(ep) == 5
    assert [int(r[0]) for r in ep[1:]] == [1, 2, 3, 4]
    steps = [int(r[1]) for r in ep[1:]]
    assert [int(r[2]) for r in ep[1:]] == [sum(steps[:k + 1]) for k in range(4)]
    assert all(r[3] in ("reached", "crashed", "timeout") for r in ep[1:])
    crashes = [r[3] == "crashed" for r in ep[1:]]
    assert [int(r[5]) for r in ep[1:]] == [sum(crashes[:k + 1]) for k in range(4)]
    assert read_csv(tmp_path / "q_values.csv")[0] == ["total_steps", "mean_q"]
    sr = read_csv(tmp_path / "success_ratio.csv")
    assert sr[0] == ["episode", "success_ratio"] and [r[0] for r in sr[1:]] == ["2", "4"]
    assert json.loads((tmp_path / "status.json").read_text())["finished"] is True
    resolved = load_config(tmp_path / "config.toml")          # the resolved config loads back
    assert resolved.reward.name == reward and resolved.reward.map_term == map_term


def test_same_seed_same_metrics_different_seed_differs(tmp_path):
    rows = []
    for k, seed in enumerate([3, 3, 4]):
        cfg = load_config("quick", TINY + [f"seed={seed}", "map_term=true"])
        Trainer(cfg, tmp_path / str(k)).run(progress_bar=False)
        rows.append(without_wall_time(read_csv(tmp_path / str(k) / "episodes.csv"))
                    + read_csv(tmp_path / str(k) / "q_values.csv"))
    assert rows[0] == rows[1]
    assert rows[0] != rows[2]


def run_cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "slamnav.cli", *args], capture_output=True, text=True, **kw)


def test_sigkill_and_resume_equals_an_uninterrupted_run(tmp_path):
    common = ["quick", "--quiet", "--set", "episodes=10", "--set", "checkpoint_every=2"]
    common += [x for s in TINY if not s.startswith(("episodes", "checkpoint")) for x in ("--set", s)]
    full = run_cli("train", *common, "--out", str(tmp_path / "full"))
    assert full.returncode == 0, full.stderr
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "slamnav.cli", "train", *common, "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline:                  # wait for a checkpoint past the first one
        st = out / "status.json"
        if st.exists() and 4 <= json.loads(st.read_text())["episodes_done"] < 10:
            break
        if proc.poll() is not None:
            pytest.fail("the run finished before it could be killed; make it longer")
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not json.loads((out / "status.json").read_text())["finished"]
    res = run_cli("train", *common, "--out", str(out), "--resume")
    assert res.returncode == 0, res.stderr
    for name in ("episodes.csv", "q_values.csv", "success_ratio.csv"):
        a, b = read_csv(tmp_path / "full" / name), read_csv(out / name)
        if name == "episodes.csv":
            a, b = without_wall_time(a), without_wall_time(b)
        assert a == b, name


@pytest.mark.parametrize("setting,field", [
    ("episodes=0", "episodes"), ("agent.actor_lr=-1", "actor_lr"), ("env.max_steps=abc", "max_steps"),
    ("reward=sparse", "reward.name"), ("foo=1", "foo"), ("pose_source=gps", "pose_source"),
    ("slam.n_particles=0", "slam.n_particles"), ("env.warp=2", "warp"), ("target=nowhere", "target"),
])
def test_bad_config_exits_2_naming_the_field(tmp_path, capsys, setting, field):
    from slamnav.cli import main                             # in-process: the exit code main returns
    code = main(["train", "quick", "--quiet", "--set", setting, "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err
    assert code == 2
    assert field in err and "Traceback" not in err
    assert not (tmp_path / "r").exists()                    # nothing written for a bad config


def test_bad_config_exit_status_of_the_command(tmp_path):
    res = run_cli("train", "quick", "--quiet", "--set", "episodes=0", "--out", str(tmp_path / "r"))
    assert res.returncode == 2 and "episodes" in res.stderr and "Traceback" not in res.stderr


def test_missing_config_and_run_dir_exit_2(tmp_path):
    res = run_cli("train", str(tmp_path / "nope.toml"))
    assert res.returncode == 2 and "nope.toml" in res.stderr
    res = run_cli("evaluate", str(tmp_path))
    assert res.returncode == 2 and "config.toml" in res.stderr


def test_existing_run_is_not_overwritten_without_resume(tmp_path):
    args = ["train", "quick", "--quiet", "--out", str(tmp_path)] + [x for s in TINY for x in ("--set", s)]
    assert run_cli(*args).returncode == 0
    before = (tmp_path / "episodes.csv").read_text()
    res = run_cli(*args)
    assert res.returncode == 2 and "--resume" in res.stderr
    assert (tmp_path / "episodes.csv").read_text() == before


def test_train_help_lists_the_set_keys():
    out = run_cli("train", "--help").stdout
    for key in ("episodes", "seed", "env", "reward", "map_term", "pose_source", "agent.", "slam."):
        assert key in out


def test_config_errors_name_fields_in_python():
    with pytest.raises(ConfigError, match="reward.map_weight"):
        load_config("quick", ["reward.map_weight=-1"])
    with pytest.raises(ConfigError, match="hidden"):
        load_config("quick", ["agent.hidden=[]"])


def test_the_reward_maps_refresh_count_is_an_area_unless_set(tmp_path):
    """Unset, ``slam.refresh_min_cells`` is the cells of 250 cm² on the run's grid (10 at 5 cm:
    what every stored run used, 250 at 1 cm); the resolved config records the number, an
    explicit value wins, and the training loop is built with it."""
    from slamnav.config import REFRESH_MIN_AREA, to_toml
    assert REFRESH_MIN_AREA == 0.025
    assert load_config("thesis").slam.refresh_min_cells == 10
    fine = load_config("thesis", ["slam.resolution=0.01"])
    assert fine.slam.refresh_min_cells == 250
    assert "refresh_min_cells = 250" in to_toml(fine).splitlines()
    assert load_config("thesis", ["slam.resolution=0.01", "slam.refresh_min_cells=10"]).slam.refresh_min_cells == 10
    with pytest.raises(ConfigError, match="slam.refresh_min_cells"):
        load_config("thesis", ["slam.refresh_min_cells=0"])
    # every stored medium run resolves to what it recorded, with the line or without it
    stored = sorted(Path(__file__).resolve().parents[1].glob("results/medium/*/*/seed*/config.toml"))
    assert stored
    for k, path in enumerate(stored[::10]):
        text = path.read_text()
        assert "refresh_min_cells = 10\n" in text
        bare = tmp_path / f"bare{k}.toml"
        bare.write_text(text.replace("refresh_min_cells = 10\n", ""))
        assert load_config(bare) == load_config(path)
    cfg = load_config("quick", TINY + ["map_term=true", "pose_source=slam", "slam.resolution=0.02"])
    assert Trainer(cfg, tmp_path / "run").setup.loop.refresh_min_cells == round(0.025 / 0.02 ** 2) == 62
