"""Algorithm 9 end to end on a small trained run, through the ``sim2real`` command; bad input
exits 2 naming what was wrong, before anything is written.

Smaller than the thesis: the policy is a 10-episode quick run (32-unit networks) rather than a
converged one, each iteration collects 200 real transitions (thesis: 2000), trains d for 15
epochs, fine-tunes for 2 episodes (ours: 300 at full scale) and evaluates on 3 targets — enough
to run every step of the procedure and check what it writes, not to show transfer improving.
"""

import csv
import json
import math

import numpy as np
import pytest
import torch

from slamnav.config import load_config
from slamnav.rl.checkpoint import load_checkpoint
from slamnav.sim2real.cli import main
from slamnav.sim2real.difference import load_model
from slamnav.sim2real.transfer import load_paired, trajectory_distance
from slamnav.train import Trainer

SMALL = ["episodes=10", "map_term=false", "pose_source=true", "max_steps=60", "warmup_steps=100",
         "agent.hidden=[32, 32, 32]", "evaluation.max_steps=60", "checkpoint_every=10"]
SIZES = ["--set", "transitions=200", "--set", "epochs=15", "--set", "finetune_episodes=2", "--set", "eval_targets=3"]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("run")
    Trainer(load_config("quick", SMALL), d).run(progress_bar=False)
    return d


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_quick_profile_runs_end_to_end_and_writes_its_metrics(run_dir, capsys):
    assert main(["sim2real", str(run_dir), "--iterations", "2", "--quiet", *SIZES]) == 0
    out = run_dir / "sim2real"
    m = json.loads((out / "metrics.json").read_text())
    assert m["finished"] is True and m["iterations_done"] == 2 and m["profile"] == "quick"
    assert "not hardware" in m["about"] and m["gap"]["lidar_model"] == "x4"

    it = rows(out / "iterations.csv")
    assert [int(r["iteration"]) for r in it] == [0, 1, 2]
    assert [int(r["transitions"]) for r in it] == [0, 200, 400]          # D grows by 200 per iteration
    # the mismatch before the first iteration and after the last one, side by side
    assert m["mismatch_before"] == pytest.approx(float(it[0]["mismatch"]))
    assert m["mismatch_after"] == pytest.approx(float(it[-1]["mismatch"]))
    assert all(math.isfinite(float(r["mismatch"])) and float(r["mismatch"]) >= 0 for r in it)
    with capsys.disabled():
        print(f"\n[sim2real] quick Algorithm 9: trajectory mismatch {m['mismatch_before']:.4f} m before the first "
              f"iteration, {m['mismatch_after']:.4f} m after the last; real success "
              f"{m['real_success_before']:.2f} -> {m['real_success_after']:.2f}; held-out one-step MSE "
              f"reduction {100 * m['iterations'][-1]['reduction']:.1f} %")

    # the mismatch is recomputable from the stored paired trajectories
    for k, r in enumerate(it):
        pairs = load_paired(out / f"trajectories_iter{k}.npz")
        assert len(pairs["sim"]) == len(pairs["real"]) == 3
        d = np.mean([trajectory_distance(s, q) for s, q in zip(pairs["sim"], pairs["real"])])
        assert d == pytest.approx(float(r["mismatch"]), rel=1e-9)
        ref = np.mean([trajectory_distance(s, q) for s, q in zip(pairs["reference"], pairs["real"])])
        assert ref == pytest.approx(float(r["mismatch_reference"]), rel=1e-9)

    # Fig. 7.17: a training and a validation loss per epoch per iteration, training loss falling
    losses = rows(out / "losses.csv")
    assert len(losses) == 2 * 15 and {r["iteration"] for r in losses} == {"1", "2"}
    first = [float(r["train_loss"]) for r in losses if r["iteration"] == "1"]
    assert first[-1] < first[0]

    # the data set and the model are stored; the model is the thesis's 16 → 3 × 300 → 14
    data = np.load(out / "transitions.npz")
    assert len(data["train_obs"]) + len(data["val_obs"]) == 400
    assert set(data["train_episode"]).isdisjoint(data["val_episode"])
    model = load_model(out / "difference_model.pt")
    assert model.net.layers[0].in_features == 16 and model.net.layers[-1].out_features == 14
    assert [layer.out_features for layer in model.net.layers[:-1]] == [300, 300, 300]

    # bootstrapping: iteration 1 starts from the run, iteration 2 from iteration 1; fine-tuning
    # changed the actor
    assert load_config(out / "iter1" / "config.toml").init_from == str(run_dir)
    assert load_config(out / "iter2" / "config.toml").init_from == str(out / "iter1")
    a0 = load_checkpoint(run_dir / "checkpoint" / "state.pt")["agent"]["actor"]
    a2 = load_checkpoint(out / "iter2" / "checkpoint" / "state.pt")["agent"]["actor"]
    assert any(not torch.equal(a0[k], a2[k]) for k in a0)


@pytest.mark.parametrize("args,needle", [
    (["--iterations", "-1"], "--iterations"),
    (["--set", "gap.linear_slip=1.5"], "linear_slip"),
    (["--set", "gap.wheel_radius=0.1"], "wheel_radius"),
    (["--set", "transitions=0"], "transitions"),
    (["--set", "epochs"], "key=value"),
])
def test_bad_options_exit_2_and_write_nothing(run_dir, tmp_path, capsys, args, needle):
    out = tmp_path / "out"
    assert main(["sim2real", str(run_dir), "--out", str(out), *args]) == 2
    assert needle in capsys.readouterr().err
    assert not out.exists()


def test_bad_run_directories_exit_2(tmp_path, capsys):
    assert main(["sim2real", str(tmp_path / "nope")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["sim2real", str(tmp_path)]) == 2
    assert "no config.toml" in capsys.readouterr().err
    cfg_only = tmp_path / "untrained"
    cfg_only.mkdir()
    (cfg_only / "config.toml").write_text('name = "x"\npose_source = "true"\n')
    assert main(["sim2real", str(cfg_only)]) == 2
    assert "checkpoint" in capsys.readouterr().err
    slam = tmp_path / "slam"
    (slam / "checkpoint").mkdir(parents=True)
    (slam / "config.toml").write_text('name = "x"\npose_source = "slam"\n')
    (slam / "checkpoint" / "state.pt").write_bytes(b"")
    assert main(["sim2real", str(slam)]) == 2
    assert "checkpoint/state.pt is not a readable checkpoint" in capsys.readouterr().err
    assert not (slam / "sim2real").exists() and not list(slam.glob(".sim2real*"))


def test_slam_pose_run_is_run_on_the_true_pose(tmp_path):
    """A SLAM-pose run (the README's ``runs/demo``) is transferred on the true pose in both
    simulators, and metrics.json says so."""
    d = tmp_path / "slamrun"
    Trainer(load_config("quick", [s for s in SMALL if not s.startswith("pose_source")]
                        + ["pose_source=slam", "episodes=2", "slam.n_particles=3"]), d).run(progress_bar=False)
    assert main(["sim2real", str(d), "--iterations", "1", "--quiet", *SIZES, "--set", "epochs=2",
                 "--set", "finetune_episodes=1"]) == 0
    m = json.loads((d / "sim2real" / "metrics.json").read_text())
    assert m["pose_source"] == "true" and m["trained_pose_source"] == "slam" and m["iterations_done"] == 1
    assert load_config(d / "sim2real" / "iter1" / "config.toml").pose_source == "true"


def test_a_rerun_replaces_the_whole_result(run_dir, tmp_path):
    """Two iterations, then one: no iter2/ or trajectories_iter2.npz survive from the first run,
    the chain points at the final directory, and no temporary directory is left."""
    out = tmp_path / "s2r"
    common = ["sim2real", str(run_dir), "--out", str(out), "--quiet", *SIZES, "--set", "transitions=200",
              "--set", "epochs=2", "--set", "finetune_episodes=1"]
    assert main(common + ["--iterations", "2"]) == 0
    assert (out / "iter2").is_dir() and (out / "trajectories_iter2.npz").exists()
    assert main(common + ["--iterations", "1"]) == 0
    assert sorted(p.name for p in out.iterdir() if p.name.startswith(("iter", "traj"))) == [
        "iter1", "iterations.csv", "trajectories_iter0.npz", "trajectories_iter1.npz"]
    assert json.loads((out / "metrics.json").read_text())["iterations_done"] == 1
    assert load_config(out / "iter1" / "config.toml").init_from == str(run_dir)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s2r"]


def test_direct_transfer_only_with_zero_gap_has_no_mismatch(run_dir, tmp_path):
    """``--iterations 0`` runs the direct transfer alone; with ``--gap zero`` the "real" robot is
    the training simulator, so every pair of trajectories coincides: mismatch exactly 0."""
    out = tmp_path / "zero"
    assert main(["sim2real", str(run_dir), "--iterations", "0", "--gap", "zero", "--out", str(out),
                 "--quiet", "--set", "eval_targets=3"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["finished"] is True and m["iterations_done"] == 0
    assert m["mismatch_before"] == 0.0 == m["mismatch_after"]
    assert m["real_success_before"] == m["direct_transfer"]["sim_success"]
    pairs = load_paired(out / "trajectories_iter0.npz")
    assert all(np.array_equal(s, r) for s, r in zip(pairs["sim"], pairs["real"]))


def test_finetune_noise_scale_scales_the_runs_exploration_noise(run_dir, tmp_path):
    """``--set finetune_noise_scale=0.25`` fine-tunes with a quarter of the run's OU σ (the
    default 1 keeps the run's own)."""
    out = tmp_path / "quiet"
    assert main(["sim2real", str(run_dir), "--iterations", "1", "--out", str(out), "--quiet", *SIZES,
                 "--set", "epochs=2", "--set", "finetune_episodes=1", "--set", "finetune_noise_scale=0.25"]) == 0
    trained = load_config(run_dir / "config.toml").agent.noise_sigma
    assert load_config(out / "iter1" / "config.toml").agent.noise_sigma == pytest.approx(0.25 * trained)
    assert main(["sim2real", str(run_dir), "--set", "finetune_noise_scale=-1", "--out", str(tmp_path / "bad")]) == 2
