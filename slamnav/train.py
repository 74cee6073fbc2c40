"""The training loop: NavEnv + SLAM in the loop + DDPG (thesis Algorithm 4 on the task of §5,
hyperparameters of §6.1, metrics of §7.2).

One environment step = one control period = (after ``warmup_steps`` of uniformly random
actions) one DDPG update. What a run directory holds::

    config.toml         the resolved config
    versions.json       package versions, for the record
    provenance.json     commit, dirty tree, command, overrides, versions, machine (at the start,
                        and one entry per resume; :mod:`slamnav.provenance`)
    episodes.csv        episode, steps, total_steps, outcome, return, collisions, wall_time
                        (collisions = crashes so far, the thesis's "collision samples")
    q_values.csv        total_steps, mean_q   (mean batch Q over the last q_log_every updates, Fig. 7.3)
    success_ratio.csv   episode, success_ratio   (reached / success_window episodes, Tables 7.1–7.3)
    checkpoint/state.pt everything needed to continue (agent with replay buffer and noise, SLAM
                        filter and map, env and warm-up RNGs, metrics so far), written atomically
    checkpoint/previous.pt  the checkpoint before it (each new one is written to a temporary
                        file, loaded back to verify it, and only then rotated in)
    status.json         {"finished": bool, "episodes_done": n}

Resume (``--resume``) restarts from the last checkpoint at an episode boundary — the env
rebuilds its physics at every reset, so nothing else needs saving — and produces exactly the
metrics an uninterrupted run would (``wall_time`` aside), on the same machine. Determinism
needs a fixed torch thread count (``torch_threads``, default 1: one process per core is also
the right way to use a machine for a sweep).

Faults: an unreadable ``state.pt`` (truncated, empty, garbage) is set aside as
``state.pt.unreadable`` and the run resumes from ``previous.pt`` with a warning; if neither
loads, :class:`RunError` says so and how to restart. Resuming with a config that differs from
the run's ``config.toml`` names the differing fields (only ``episodes`` and
``checkpoint_every`` may change; ``config.toml`` is rewritten to say so). SIGINT / SIGTERM
finish the current episode, write a checkpoint and raise :class:`TrainingInterrupted`, whose
message holds the exact command that resumes the run.
"""

from __future__ import annotations

import json
import platform
import shlex
import signal
import sys
import time
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from slamnav import provenance
from slamnav.atomic import write_text as write_atomic
from slamnav.build import Setup, build, episode_options, nav_config  # noqa: F401  (nav_config, Setup: re-exported)
from slamnav.checkpoints import CHECKPOINT, PREVIOUS, RunError, load_latest, save_rotating  # noqa: F401
from slamnav.config import ConfigError, TrainConfig, config_differences, load_config, to_toml
from slamnav.rl.loop import Episode, run_episode
from slamnav.run_hooks import RunHooks
from slamnav.run_log import EPISODE_COLUMNS, Progress, csv_text, success_rows  # noqa: F401
from slamnav.state import from_saveable, to_saveable
from slamnav.stopping import (TrainingInterrupted, request_stop, stop_on_signals,  # noqa: F401
                              stop_requested)

#: config fields a resume may change (they are rewritten into ``config.toml``)
RESUMABLE_CHANGES = ("episodes", "checkpoint_every")


def versions() -> dict:
    """The package versions (the same list as ``provenance.json``'s) and the machine type."""
    return provenance.package_versions() | {"machine": platform.machine()}


def init_networks(agent, run_dir: str | Path) -> None:
    """Start ``agent`` from another run's trained actor and critic (and their targets); its
    optimisers, replay buffer and noise start fresh (fine-tuning, thesis §7.3; Algorithm 9)."""
    try:
        st = load_latest(run_dir)["agent"]
    except (FileNotFoundError, RunError) as e:
        raise RunError(f"init_from: {e}") from None
    for name in ("actor", "critic", "actor_target", "critic_target"):
        getattr(agent, name).load_state_dict(st[name])
    agent.reset_noise()


class Trainer:
    """Runs one training config into one run directory (see the module docstring)."""

    def __init__(self, cfg: TrainConfig, out_dir: str | Path, overrides=()):
        self.cfg, self.dir = cfg, Path(out_dir)
        self.overrides = list(overrides)                # recorded in provenance.json
        torch.set_num_threads(cfg.torch_threads)
        self.setup = build(cfg)
        self.warm_rng = np.random.default_rng([cfg.seed, 7])
        self.progress = Progress()
        self.ckpt = self.dir / "checkpoint" / "state.pt"
        self._started = False

    # -- checkpoints ------------------------------------------------------------------------
    def state_dict(self) -> dict:
        s = self.setup
        p = self.progress
        return {
            "format": 1,
            "agent": s.agent.state_dict(),
            "slam": None if s.slam is None else to_saveable(s.slam.state_dict()),
            "loop": None if s.loop is None else to_saveable(s.loop.state_dict()),
            "env_rng": s.env.np_random.bit_generator.state,
            "warm_rng": self.warm_rng.bit_generator.state,
            "progress": {"episode": p.episode, "total_steps": p.total_steps, "collisions": p.collisions,
                         "episodes": p.episodes, "q_rows": p.q_rows, "q_sum": p.q_sum,
                         "q_count": p.q_count, "wall_offset": p.wall_offset},
        }

    def load_state_dict(self, st: dict) -> None:
        s = self.setup
        s.agent.load_state_dict(st["agent"])
        if s.slam is not None:
            s.slam.load_state_dict(from_saveable(st["slam"]))
            s.loop.load_state_dict(from_saveable(st["loop"]))
        rng = np.random.Generator(np.random.PCG64())
        rng.bit_generator.state = st["env_rng"]
        s.env.np_random = rng                            # the next reset continues this stream
        self.warm_rng.bit_generator.state = st["warm_rng"]
        self.progress = Progress(**st["progress"])

    def save(self) -> None:
        save_rotating(self.state_dict(), self.dir)
        self.write_metrics()

    def check_resumable(self) -> TrainConfig | None:
        """The run's recorded config if this Trainer may resume it (None when the directory has
        no config yet); :class:`RunError` names every field that differs and may not."""
        path = self.dir / "config.toml"
        if not path.exists():
            return None
        try:
            old = load_config(path)
        except ConfigError as e:
            raise RunError(f"{path}: {e}") from None
        diff = config_differences(old, self.cfg)
        bad = {k: v for k, v in diff.items() if k not in RESUMABLE_CHANGES}
        if bad:
            listed = "; ".join(f"{k}: {a!r} in the run, {b!r} now" for k, a, b in ((k, *v) for k, v in bad.items()))
            raise RunError(f"cannot resume {self.dir} with a different config ({listed}); only "
                           f"{', '.join(RESUMABLE_CHANGES)} may change on --resume — pass the run's own "
                           f"{path} or train into another --out")
        return old

    def resume(self) -> bool:
        """Load the newest readable checkpoint if there is one; True if loaded (see
        :func:`load_latest`). Checks the config first (:meth:`check_resumable`)."""
        if not (self.dir / CHECKPOINT).exists() and not (self.dir / PREVIOUS).exists():
            return False
        self.check_resumable()
        st = load_latest(self.dir, warn=lambda m: print(m, file=sys.stderr, flush=True), set_aside=True)
        done = st["progress"]["episode"]
        if self.cfg.episodes < done:
            raise RunError(f"episodes={self.cfg.episodes}: the run in {self.dir} has already done {done} episodes")
        self.load_state_dict(st)
        write_atomic(self.dir / "config.toml", to_toml(self.cfg))      # e.g. --set episodes=40 on resume
        return True

    def resume_command(self) -> str:
        return f"slamnav train {shlex.quote(str(self.dir / 'config.toml'))} --out {shlex.quote(str(self.dir))} --resume"

    def write_metrics(self, finished: bool = False) -> None:
        p = self.progress
        write_atomic(self.dir / "episodes.csv", csv_text(EPISODE_COLUMNS, p.episodes))
        write_atomic(self.dir / "q_values.csv", csv_text(["total_steps", "mean_q"], p.q_rows))
        write_atomic(self.dir / "success_ratio.csv",
                     csv_text(["episode", "success_ratio"], success_rows(p.episodes, self.cfg.success_window)))
        write_atomic(self.dir / "status.json", json.dumps({"finished": finished, "episodes_done": p.episode,
                                                           "episodes": self.cfg.episodes}) + "\n")

    # -- the loop ---------------------------------------------------------------------------
    def run(self, resume: bool = False, progress_bar=True, stop_after: int | None = None) -> Progress:
        """Train until ``cfg.episodes`` (or ``stop_after`` more episodes, for tests). ``progress_bar``:
        True (tqdm), False, or a factory ``f(total=, initial=, desc=)`` of an object with tqdm's
        ``update``, ``set_postfix`` and ``close``. SIGINT/SIGTERM stop it at the end of the
        current episode with a checkpoint (:class:`TrainingInterrupted`)."""
        cfg, s = self.cfg, self.setup
        if not self._started:                          # once per Trainer: later calls continue
            if resume and self.resume():
                provenance.record_event(self.dir, "resumed", episode=self.progress.episode)
            else:
                if cfg.init_from:                      # before any directory exists: a bad path leaves nothing
                    init_networks(self.setup.agent, cfg.init_from)
                self.dir.mkdir(parents=True, exist_ok=True)
                write_atomic(self.dir / "config.toml", to_toml(cfg))
                write_atomic(self.dir / "versions.json", json.dumps(versions(), indent=1) + "\n")
                provenance.record_start(self.dir, self.overrides)
            self._started = True
        with stop_on_signals():
            return self._loop(progress_bar, stop_after)

    def _interrupted(self) -> None:
        """Checkpoint (the episode boundary we are at) and raise :class:`TrainingInterrupted`."""
        self.save()
        p, sig = self.progress, stop_requested()
        raise TrainingInterrupted(f"{signal.Signals(sig).name}: stopped after episode {p.episode} of "
                                  f"{self.cfg.episodes}, checkpoint written; resume with:\n  {self.resume_command()}", sig)

    def _loop(self, progress_bar, stop_after: int | None) -> Progress:
        """Episodes of Algorithm 4 (:func:`slamnav.rl.loop.run_episode`) with this run's schedule
        (:class:`RunHooks`); after each: the episode's row, the progress bar, the checkpoint."""
        cfg, s, p = self.cfg, self.setup, self.progress
        t0 = time.perf_counter() - p.wall_offset
        bar = _progress_bar(progress_bar, cfg, p.episode)
        hooks = RunHooks(cfg, p, s.env, s.agent, self.warm_rng)
        last = cfg.episodes if stop_after is None else min(cfg.episodes, p.episode + stop_after)
        steps_at_bar, t_bar = p.total_steps, time.perf_counter()
        while p.episode < last:
            if stop_requested() is not None:
                if bar is not None:
                    bar.close()
                self._interrupted()
            ep = run_episode(s.env, s.agent, hooks, p.total_steps, reset_seed=cfg.seed if p.episode == 0 else None,
                             reset_options=episode_options(cfg, s.env))
            self._log_episode(ep, t0)
            if bar is not None:
                rate = (p.total_steps - steps_at_bar) / max(time.perf_counter() - t_bar, 1e-9)
                _show_progress(bar, p, cfg.success_window, rate)
            if p.episode % cfg.checkpoint_every == 0 or p.episode == cfg.episodes:
                self.save()
        if bar is not None:
            bar.close()
        self.write_metrics(finished=p.episode >= cfg.episodes)
        return p

    def _log_episode(self, ep: Episode, t0: float) -> None:
        """The row of episodes.csv for the episode just ended."""
        p, info = self.progress, ep.info
        outcome = "reached" if info["reached"] else "crashed" if info["crashed"] else "timeout"
        p.collisions += outcome == "crashed"
        p.episode += 1
        p.episodes.append([p.episode, ep.steps, p.total_steps, outcome, round(ep.ret, 6), p.collisions,
                           round(time.perf_counter() - t0, 3)])
        p.wall_offset = time.perf_counter() - t0


def _progress_bar(progress_bar, cfg: TrainConfig, initial: int):
    """True: a tqdm bar; a callable: a factory of tqdm-like bars (sweeps report with it); else None."""
    if callable(progress_bar):
        return progress_bar(total=cfg.episodes, initial=initial, desc=cfg.name)
    if progress_bar:
        return tqdm(total=cfg.episodes, initial=initial, desc=cfg.name, unit="ep", leave=False)
    return None


def _show_progress(bar, p: Progress, window: int, steps_per_s: float) -> None:
    recent = p.episodes[-window:]
    bar.set_postfix(success=f"{sum(r[3] == 'reached' for r in recent) / len(recent):.2f}", steps_s=f"{steps_per_s:.0f}")
    bar.update(1)


def train(cfg: TrainConfig, out_dir: str | Path, resume: bool = False, progress_bar: bool = True) -> Path:
    """Train ``cfg`` into ``out_dir``; returns the run directory."""
    Trainer(cfg, out_dir).run(resume=resume, progress_bar=progress_bar)
    return Path(out_dir)
