"""Algorithm 9 of the thesis (§6.3.1): learning a difference model and re-training with it.

    θ⁰ ← a policy (actor θ^π, critic θ^Q) trained by DDPG in the training simulator
    for i = 1 … M:                                                   (M = 3 in the thesis, §7.5)
        run π(s; θ^π_{i−1}) on the real robot → transitions (s_t, a_t, s′_real)
        for each (s_t, a_t):  s′_sim = f_ideal(s_t, a_t)            (the simulator put into s_t)
        D ← D ∪ {(s_t, a_t, s′_real − s′_sim)};  fit d on D          (§6.3.1.1: 2000 per iteration, 3:1)
        initialise actor and critic with θ_{i−1}; train DDPG in the simulator with
            s_{t+1} ← s′_sim,t+1 + d(s_t, a_t)                       (:class:`CorrectedSim`)
        → θ_i

and, before the first iteration and after each one, the policy is run in both simulators on the
same targets (:mod:`slamnav.sim2real.transfer`): success ratios, paired trajectories and their
mismatch (Fig. 7.16, 7.18). "Real" is the reality-gap simulator
(:class:`~slamnav.sim2real.real_env.RealNavEnv`), not hardware.

What the correction can and cannot do: d changes the *observations* the agent learns from; the
simulator's own state, its reward and its termination stay the training model's. A gap that
shows in what the robot senses or in how its target moves in the observation (lag, slip, bias,
lidar) is learnable; a gap in when an episode ends (a larger footprint crashes sooner) is not.

Outputs, in ``RUN_DIR/sim2real/`` (each written atomically, rewritten after every iteration)::

    metrics.json              profile, gap, sizes, and per iteration: mismatch, success ratios,
                              held-out one-step prediction errors; mismatch before/after
    iterations.csv            iteration, mismatch, mismatch_reference, real_success, sim_success,
                              real_crashed, transitions, val_mse_sim, val_mse_corrected, reduction
    losses.csv                iteration, epoch, train_loss, val_loss   (Fig. 7.17)
    trajectories_iterK.npz    paired trajectories of π_K (sim, real, and the reference: π_0 in sim)
    transitions.npz           D: s, a, s′_real, s′_sim, episode, and which rows are validation
    difference_model.pt       d after the last iteration (plain tensors)
    iterK/                    the fine-tuning run of iteration K (a normal run directory)

The result directory is replaced as a whole: the procedure writes into a temporary sibling
(``.NAME.partial``, where the files can be watched as they are rewritten) and renames it over
``RUN_DIR/sim2real`` only when it is complete, so a re-run with fewer iterations leaves no stale
``iterK/`` or ``trajectories_iterK.npz`` behind, and an interrupted re-run leaves the previous
result as it was.

SLAM-pose runs: the "real" env has no SLAM filter, so a run trained with ``pose_source =
"slam"`` is run on the **true pose** in both simulators (and fine-tuned on it);
``metrics.json`` records ``pose_source`` (what was used) and ``trained_pose_source``.

``mismatch`` compares π_K in the real env with π_K in the simulator; ``mismatch_reference``
compares π_K in the real env with π_0 in the simulator — the trajectory "learned on the virtual
environment" that the thesis wants the real robot to follow (§7.5).
"""

from __future__ import annotations

import dataclasses
import json
import math
import shutil
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

from slamnav.atomic import atomic_path, write_text
from slamnav.sim.env import NavEnv
from slamnav.sim2real.difference import (DifferenceModel, SimProbe, Transitions, apply_difference,
                                         collect_transitions, fit, prediction_errors, save_model,
                                         split_by_episode)
from slamnav.sim2real.gap import RealityGap
from slamnav.sim2real.profiles import PROFILES, Sim2RealConfig
from slamnav.sim2real.real_env import RealNavEnv
from slamnav.sim2real.transfer import direct_transfer, mismatch, save_paired
from slamnav.build import nav_config
from slamnav.config import load_config
from slamnav.evaluate import evaluation_targets, json_clean
from slamnav.policy import load_policy as policy_of_run
from slamnav.progress import EpisodeBar, Reporter
from slamnav.train import RunError, Trainer, csv_text
from slamnav.validation import ConfigError, apply_set, choose, replace, split_set


class Sim2RealError(ValueError):
    """Bad input to the sim-to-real procedure; the message names what was wrong."""


class CorrectedSim(gym.Wrapper):
    """The training simulator with Algorithm 9's corrected transitions,
    ``s_{t+1} = s′_sim,t+1 + d(s_t, a_t)``, where s_t is the (corrected) observation the agent
    saw and a_t the executed action. Ranges are kept in [0, max range], the distance ≥ 0, the
    bearing wrapped; the last-action components are the command itself and are not corrected.
    ``info["sim_obs"]`` holds the uncorrected observation. Reset observations are the
    simulator's (no transition led to them)."""

    def __init__(self, env: gym.Env, model: DifferenceModel):
        super().__init__(env)
        self.model = model
        u = env.unwrapped
        self._n_ranges = u.config.lidar_beams
        self._max_range = u.config.lidar_max_range
        self._v_max, self._w_max = u.config.v_max, u.config.w_max
        self._obs = None

    @property
    def layout(self):
        return self.env.unwrapped.layout

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._obs = obs
        return obs, info

    def correct(self, obs: np.ndarray, sim_next: np.ndarray, action) -> np.ndarray:
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        a = np.array([min(max(a[0], 0.0), self._v_max), min(max(a[1], -self._w_max), self._w_max)])
        out = apply_difference(sim_next, self.model.predict(obs, a))
        n = self._n_ranges
        out[:n] = np.clip(out[:n], 0.0, self._max_range)
        out[n] = max(out[n], 0.0)
        out[n + 2:] = sim_next[n + 2:]
        return out.astype(np.float32)

    def step(self, action):
        sim_next, reward, term, trunc, info = self.env.step(action)
        obs = self.correct(self._obs, sim_next, action)
        info = dict(info, sim_obs=sim_next)
        self._obs = obs
        return obs, reward, term, trunc, info


# -- inputs ----------------------------------------------------------------------------------------

def parse_overrides(items, profile: Sim2RealConfig, gap: RealityGap) -> tuple[Sim2RealConfig, RealityGap]:
    """``key=value`` strings: a :class:`Sim2RealConfig` field (``transitions=300``) or a gap field
    (``gap.velocity_lag=0.3``, ``gap.odom_noise=[0, 0, 0, 0]``, ``gap.length=none``), parsed by
    :func:`slamnav.validation.apply_set`."""
    items = list(items)
    try:
        for item in items:
            split_set(item)
        gap_items = [i.strip()[4:] for i in items if i.strip().startswith("gap.")]
        prof_items = [i for i in items if not i.strip().startswith("gap.")]
        return (replace(profile, **apply_set({}, prof_items, Sim2RealConfig)),
                gap.replace(**apply_set({}, gap_items, RealityGap)))
    except ConfigError as e:
        raise Sim2RealError(str(e)) from None


def load_run(run_dir) -> tuple[Path, object]:
    """The run's directory and config, checked for what sim-to-real needs."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise Sim2RealError(f"run directory {run_dir} does not exist")
    if not (run_dir / "config.toml").exists():
        raise Sim2RealError(f"{run_dir} is not a run directory (no config.toml); train one with `slamnav train`")
    if not (run_dir / "checkpoint" / "state.pt").exists():
        raise Sim2RealError(f"{run_dir} has no checkpoint/state.pt; the run has not saved a policy yet")
    try:
        cfg = load_config(run_dir / "config.toml")
    except ConfigError as e:
        raise Sim2RealError(f"{run_dir}/config.toml: {e}") from None
    if cfg.pose_source not in ("true", "odom", "slam"):
        raise Sim2RealError(f"{run_dir}: pose_source {cfg.pose_source!r} is not supported by sim2real")
    return run_dir, cfg


def transfer_pose_source(cfg) -> str:
    """The pose the policy is given in both simulators: the run's own, except that a SLAM-pose
    run gets the true pose (the "real" env has no SLAM filter)."""
    return "true" if cfg.pose_source == "slam" else cfg.pose_source


def load_policy(run_dir: Path, cfg=None):
    """The run's trained DDPG agent (NavEnv's spaces: 14-D observation, (v, ω) action)."""
    try:
        return policy_of_run(run_dir).agent
    except RunError as e:
        raise Sim2RealError(str(e)) from None


# -- the procedure -------------------------------------------------------------------------------

ITERATION_COLUMNS = ["iteration", "mismatch", "mismatch_reference", "real_success", "sim_success", "real_crashed",
                     "transitions", "val_mse_sim", "val_mse_corrected", "reduction"]


def _csv(columns, rows) -> str:
    return csv_text(columns, [[r.get(c, "") for c in columns] for r in rows])


class _Procedure:
    """What Algorithm 9's steps share: the checked inputs, both simulators, the probe of the
    ideal model, the evaluation targets, the three random streams and the output directory."""

    def __init__(self, run_dir, cfg, prof: Sim2RealConfig, gap: RealityGap, out: Path, log, report):
        self.run_dir, self.cfg, self.prof, self.out, self.log, self.report = run_dir, cfg, prof, out, log, report
        self.pose = transfer_pose_source(cfg)
        torch.set_num_threads(cfg.torch_threads)           # the one place torch's threads are fixed here
        self.training_nav = nav_config(cfg)
        self.max_steps = prof.eval_max_steps or cfg.evaluation.max_steps
        self.nav = self.training_nav.replace(max_steps=self.max_steps)
        self.sim_env, self.real_env = NavEnv(self.nav), RealNavEnv(self.nav, gap=gap)
        self.sim_env.set_pose_source(self.pose)
        self.real_env.set_pose_source(self.pose)
        self.probe = SimProbe(self.training_nav, self.pose)
        self.targets = evaluation_targets(self.real_env, prof.eval_targets or cfg.evaluation.targets,
                                          cfg.evaluation.seed)
        self.rng_collect, self.rng_split, self.rng_fit = (np.random.default_rng([prof.seed, k]) for k in (1, 2, 3))
        self.train_parts, self.val_parts = [], []          # D, split by episode into fit / validation
        self.next_episode = 0


def _greedy(agent):
    return lambda obs: agent.act(obs, explore=False)


# -- the four steps of one iteration --------------------------------------------------------------

def collect_step(run: _Procedure, agent) -> Transitions:
    """1. Run π_{i−1} on the "real" robot; beside each ``s′_real`` the ideal simulator's
    ``s′_sim = f_ideal(s_t, a_t)`` (the simulator put into ``s_t``)."""
    run.log(f"collecting {run.prof.transitions} transitions on the real robot, probing each in the simulator")
    new = collect_transitions(run.real_env, run.probe, _greedy(agent), run.prof.transitions, run.rng_collect,
                              run.prof.collect_noise, first_episode=run.next_episode)
    run.next_episode = int(new.episode.max()) + 1
    return new


def fit_step(run: _Procedure, model: DifferenceModel, new: Transitions, i: int) -> tuple[dict, dict | None, list]:
    """2. ``D ← D ∪ {(s_t, a_t, s′_real − s′_sim)}`` and fit d on D (3:1 by episode). Returns the
    held-out errors after the fit, the errors on ``new`` before it (from iteration 2 on: data d
    has never seen) and the loss rows of the fit."""
    fresh = prediction_errors(model, new) if i > 1 else None
    tr, va = split_by_episode(new, run.prof.val_fraction, run.rng_split)
    run.train_parts.append(tr)
    run.val_parts.append(va)
    train, val = Transitions.concat(run.train_parts), Transitions.concat(run.val_parts)
    run.log(f"iteration {i}: fitting the difference model, {run.prof.epochs} epochs")
    losses = [{"iteration": i} | r for r in fit(model, train, val, run.prof.epochs, run.prof.batch_size,
                                                run.prof.lr, run.rng_fit)]
    errors = prediction_errors(model, val)
    save_model(model, run.out / "difference_model.pt")
    with atomic_path(run.out / "transitions.npz", suffix=".npz") as tmp:
        np.savez_compressed(tmp, **train.arrays("train_"), **val.arrays("val_"))
    run.log(f"iteration {i}: d fitted on {len(train)} + {len(val)} transitions; held-out one-step MSE "
            f"{errors['mse_sim']['all']:.5f} → {errors['mse_corrected']['all']:.5f}")
    return errors, fresh, losses


def finetune_step(run: _Procedure, model: DifferenceModel, init_dir: Path, i: int):
    """3. Initialise actor and critic with θ_{i−1} (the run in ``init_dir``) and train DDPG in the
    corrected simulator (:class:`CorrectedSim`); returns the agent θ_i and its run directory."""
    prof, cfg = run.prof, run.cfg
    agent = cfg.agent
    if prof.finetune_noise_scale != 1.0:
        agent = dataclasses.replace(agent, noise_sigma=prof.finetune_noise_scale * agent.noise_sigma)
    cfg_i = dataclasses.replace(cfg, name=f"{cfg.name}-sim2real{i}", init_from=str(init_dir), agent=agent,
                                episodes=prof.finetune_episodes, warmup_steps=0, pose_source=run.pose,
                                checkpoint_every=prof.finetune_episodes, seed=cfg.seed + i)
    run.log(f"iteration {i}: fine-tuning {prof.finetune_episodes} episodes in the corrected simulator")
    trainer = Trainer(cfg_i, run.out / f"iter{i}")
    trainer.setup.env = CorrectedSim(trainer.setup.env, model)
    trainer.run(progress_bar=False if run.report is None else EpisodeBar.factory(run.report))
    return trainer.setup.agent, run.out / f"iter{i}"


def evaluate_step(run: _Procedure, agent, i: int, reference=None) -> tuple[dict, list]:
    """4. Run π_i in both simulators on the same targets: success ratios, paired trajectories and
    their mismatch, also against ``reference`` (π_0's simulator episodes; ``None``: these are π_0's)."""
    res = direct_transfer(run.sim_env, run.real_env, _greedy(agent), run.targets, seed=run.cfg.evaluation.seed,
                          report=run.report)
    reference = res["sim_episodes"] if reference is None else reference
    save_paired(run.out / f"trajectories_iter{i}.npz", res["sim_episodes"], res["real_episodes"], reference)
    row = {"iteration": i, "mismatch": res["mismatch"],
           "mismatch_reference": mismatch(reference, res["real_episodes"]),
           "real_success": res["real"]["success_ratio"], "sim_success": res["sim"]["success_ratio"],
           "real_crashed": res["real"]["crashed"]}
    run.log(f"iteration {i}: mismatch {row['mismatch']:.3f} m (vs π0 in sim {row['mismatch_reference']:.3f} m), "
            f"success real {row['real_success']:.2f} sim {row['sim_success']:.2f}")
    return row, reference


# -- bookkeeping ----------------------------------------------------------------------------------

class _Record:
    """metrics.json, iterations.csv and losses.csv, rewritten (atomically) after every iteration."""

    def __init__(self, out: Path, metrics: dict):
        self.out, self.metrics, self.loss_rows = out, metrics, []
        self.t0 = time.monotonic()

    def add(self, row: dict, losses=(), finished: bool = False) -> None:
        self.metrics["iterations"].append(row)
        self.loss_rows.extend(losses)
        self.write(finished)

    def write(self, finished: bool) -> None:
        metrics, rows = self.metrics, self.metrics["iterations"]
        metrics["finished"] = finished
        metrics["iterations_done"] = len(rows) - 1
        metrics["wall_s"] = time.monotonic() - self.t0          # the procedure's clock so far
        first, last = rows[0], rows[-1]
        metrics["direct_transfer"] = {k: first[k] for k in ("mismatch", "real_success", "sim_success", "real_crashed")}
        metrics.update(mismatch_before=first["mismatch"], mismatch_after=last["mismatch"],
                       mismatch_reference_before=first["mismatch_reference"],
                       mismatch_reference_after=last["mismatch_reference"],
                       real_success_before=first["real_success"], real_success_after=last["real_success"])
        write_text(self.out / "metrics.json", json.dumps(json_clean(metrics), indent=1) + "\n")
        write_text(self.out / "iterations.csv", _csv(ITERATION_COLUMNS, rows))
        write_text(self.out / "losses.csv", _csv(["iteration", "epoch", "train_loss", "val_loss"], self.loss_rows))


def _first_metrics(run: _Procedure, profile_name: str, overrides, iterations: int, gap: RealityGap) -> dict:
    return {"about": "sim-to-real against a reality-gap simulator (slamnav.sim2real.RealNavEnv), not hardware",
            "run_dir": str(run.run_dir), "profile": profile_name, "overrides": list(overrides),
            "config": dataclasses.asdict(run.prof), "gap": gap.to_dict(), "iterations_planned": iterations,
            "layout": run.nav.layout, "pose_source": run.pose, "trained_pose_source": run.cfg.pose_source,
            "targets": len(run.targets), "eval_max_steps": run.max_steps, "iterations": [], "finished": False}


def _check_inputs(run_dir, iterations, profile, gap, overrides):
    if isinstance(profile, str):
        try:
            prof, profile_name = choose(PROFILES, profile, "profile"), profile
        except ConfigError as e:
            raise Sim2RealError(str(e)) from None
    else:
        prof, profile_name = profile, "custom"
    if not (isinstance(iterations, int) and not isinstance(iterations, bool) and iterations >= 0):
        raise Sim2RealError(f"iterations must be an integer ≥ 0 (0: direct transfer only), got {iterations!r}")
    prof, gap = parse_overrides(list(overrides), prof, RealityGap() if gap is None else gap)
    run_dir, cfg = load_run(run_dir)
    return prof, profile_name, gap, run_dir, cfg


def run_algorithm9(run_dir, iterations: int = 3, profile: str | Sim2RealConfig = "quick",
                   gap: RealityGap | None = None, out_dir=None, log=None, overrides=(),
                   label: str = "sim2real") -> dict:
    """Algorithm 9 on a trained run (``iterations`` = M; 0 runs the direct transfer only); returns
    the metrics written to ``out_dir/metrics.json`` (default ``RUN_DIR/sim2real``).

    ``profile`` is a name of :data:`PROFILES` or a :class:`Sim2RealConfig`; ``overrides`` are
    ``--set`` strings applied to it and to ``gap`` (default :class:`RealityGap`). Bad input
    raises :class:`Sim2RealError` before anything is written.

    Prediction errors are reported twice: on the validation quarter of D (``prediction``; it
    also picks the training epoch) and, from iteration 2 on, on the new transitions of the
    iteration before d is refitted on them (``prediction_fresh``: data d has never seen, from
    the newer policy). ``label`` prefixes the progress ticks; ``metrics["wall_s"]`` is the
    procedure's own clock (from the direct transfer to the last write)."""
    prof, profile_name, gap, run_dir, cfg = _check_inputs(run_dir, iterations, profile, gap, overrides)
    final = Path(out_dir) if out_dir is not None else run_dir / "sim2real"
    out = final.with_name(f".{final.name}.partial")
    report = None if log is None else Reporter(label)          # ticks within the long steps
    log = log or (lambda msg: None)
    if transfer_pose_source(cfg) != cfg.pose_source:
        log(f"{run_dir} was trained on the {cfg.pose_source!r} pose; the real env has no SLAM filter, so the "
            f"policy runs (and is fine-tuned) on the true pose in both simulators")
    run = _Procedure(run_dir, cfg, prof, gap, out, log, report)
    agent, policy_dir = load_policy(run_dir), run_dir                # θ_0
    model = DifferenceModel(hidden=prof.hidden, seed=prof.seed)
    if out.exists():                                   # what an interrupted earlier run left
        shutil.rmtree(out)
    out.mkdir(parents=True)
    record = _Record(out, _first_metrics(run, profile_name, overrides, iterations, gap))

    row, reference = evaluate_step(run, agent, 0)  # π_0: the direct transfer
    record.add(row | {"transitions": 0}, finished=iterations == 0)
    for i in range(1, iterations + 1):
        new = collect_step(run, agent)  # 1. π_{i-1} on the real robot
        errors, fresh, losses = fit_step(run, model, new, i)  # 2. D ← D ∪ new; fit d
        agent, policy_dir = finetune_step(run, model, policy_dir, i)  # 3. DDPG in the corrected simulator
        row, _ = evaluate_step(run, agent, i, reference)  # 4. π_i in both simulators
        record.add(row | {"transitions": sum(len(p) for p in run.train_parts + run.val_parts),
                          "val_mse_sim": errors["mse_sim"]["all"],
                          "val_mse_corrected": errors["mse_corrected"]["all"],
                          "reduction": errors["reduction"]["all"], "prediction": errors,
                          "prediction_fresh": fresh}, losses, finished=i == iterations)
    _publish(out, final)
    return json_clean(record.metrics)


def _publish(partial: Path, final: Path) -> None:
    """Move the complete result ``partial`` to ``final``, replacing any earlier result as a
    whole; the fine-tuning runs' ``init_from`` are rewritten to their final paths."""
    for cfg_path in partial.glob("iter*/config.toml"):
        text = cfg_path.read_text()
        if str(partial) in text:
            write_text(cfg_path, text.replace(str(partial), str(final)))
    old = final.with_name(f".{final.name}.old")
    if old.exists():
        shutil.rmtree(old)
    if final.exists():
        final.rename(old)
    partial.rename(final)
    if old.exists():
        shutil.rmtree(old)
