"""The sim-to-real of thesis §7.5 as a sweep over seeds: Algorithm 9 (M = 3) on each seed's
transferred policy, ``slamnav reproduce sim2real --profile P``.

Which policy. §7.5 transfers "the learned policy" of the proposed approach to the real robot
without saying which run it is. The thesis's proposed approach is RL & SLAM with the best
reward, r_exp plus the map term (§7.2 picks it; §7.3 and §7.4 build on it), trained on Env-1,
which is what exp2's ``env1-exp-map`` arm is. We take that arm, seed K for seed K:
``ROOT/PROFILE/exp2/env1-exp-map/seedK`` (:data:`SOURCE`). exp3's ``env1-random`` is the same
policy with random start poses, trained for the transfer to Env-2; the "real" robot here
drives in the training arena (Env-1), so the exp2 policy is the one that matches.

Layout and behaviour::

    ROOT/PROFILE/sim2real/seedK/     slamnav sim2real's output (metrics.json, iterations.csv, …)
    ROOT/PROFILE/sim2real/summary.json, tables.md    per-seed metrics, tables (sim2real_tables)

The source run is read only (``--out`` of :func:`run_algorithm9`). A seed whose
``metrics.json`` says it finished all M iterations is skipped; an interrupted one is run again
from the start (Algorithm 9 writes into ``.seedK.partial`` and renames it only when complete,
so a stopped seed leaves nothing that looks finished). A source run that is missing, not
finished or has no checkpoint is a one-line error naming it and the command that trains it,
before anything is written. ``skip_done_from=DIR`` copies the small files of seeds finished
under ``DIR/PROFILE/sim2real/`` (a published ``results/``) instead of re-running them.

Progress: each seed's steps and fine-tuning episodes go to stderr prefixed with the seed (the
fine-tuning ticks at most every 5 s; the other steps take seconds), and one line per finished
seed. SIGINT / SIGTERM stop every running seed at its next step or episode boundary and raise
:class:`~slamnav.train.TrainingInterrupted`; running the same command again re-runs what is
missing.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path

from slamnav.experiments.definitions import SIM2REAL_ITERATIONS as ITERATIONS
from slamnav.experiments.definitions import SIM2REAL_SOURCE as SOURCE
from slamnav.experiments.sweep import SMALL_FILES, campaign_root, run_dir, sweep_dir
NAME = "sim2real"


class Sim2RealSweepError(ValueError):
    """Bad input: a source run that cannot be transferred (the message names it and its fix)."""


def seed_dir(root, profile: str, seed: int) -> Path:
    return sweep_dir(root, NAME, profile) / f"seed{seed}"


def source_dir(root, profile: str, seed: int) -> Path:
    return run_dir(root, SOURCE[0], profile, SOURCE[1], seed)


def finished(d: Path, iterations: int = ITERATIONS) -> bool:
    """``d`` holds a complete Algorithm 9 result of ``iterations`` iterations."""
    f = Path(d) / "metrics.json"
    if not f.exists():
        return False
    try:
        m = json.loads(f.read_text())
    except ValueError:
        return False
    return bool(m.get("finished")) and m.get("iterations_done") == iterations


def _train_command(root, profile: str, seed: int) -> str:
    return f"slamnav sweep {SOURCE[0]} --profile {profile} --seeds {seed} --out {root}"


def check_source(root, profile: str, seed: int) -> None:
    """Raise :class:`Sim2RealSweepError` unless seed ``seed``'s source run is a finished run with
    a checkpoint."""
    src = source_dir(root, profile, seed)
    cmd = _train_command(root, profile, seed)
    if not (src / "config.toml").exists():
        raise Sim2RealSweepError(f"sim2real seed{seed}: no source run {src} (the {SOURCE[1]} policy of "
                                 f"{SOURCE[0]}); train it with: {cmd}")
    st = src / "status.json"
    status = json.loads(st.read_text()) if st.exists() else {}
    if not status.get("finished"):
        raise Sim2RealSweepError(f"sim2real seed{seed}: source run {src} has not finished training "
                                 f"(episode {status.get('episodes_done', 0)} of {status.get('episodes', '?')}); "
                                 f"finish it with: {cmd}")
    if not (src / "checkpoint" / "state.pt").exists():
        raise Sim2RealSweepError(f"sim2real seed{seed}: source run {src} has no checkpoint/state.pt (a published "
                                 f"copy holds no networks); delete {src} and train it with: {cmd}")


def copy_small_files(src: Path, dst: Path) -> None:
    """The small files of one seed (``SMALL_FILES``: JSON, CSV, TOML, NPZ/NPY, at the top and in
    each ``iterK/`` fine-tuning run; never ``difference_model.pt`` or checkpoints)."""
    for sub in [Path(".")] + sorted(p.relative_to(src) for p in src.glob("iter*") if p.is_dir()):
        (dst / sub).mkdir(parents=True, exist_ok=True)
        for pattern in SMALL_FILES:
            for f in (src / sub).glob(pattern):
                shutil.copy2(f, dst / sub / f.name)


def adopt_finished(src_root, root, profile: str, seeds, iterations: int = ITERATIONS) -> list[Path]:
    """Copy the seeds finished under ``src_root`` that ``root`` lacks; returns the copies."""
    copied = []
    for seed in seeds:
        src, dst = seed_dir(src_root, profile, seed), seed_dir(root, profile, seed)
        if finished(src, iterations) and not finished(dst, iterations) and src.resolve() != dst.resolve():
            tmp = dst.with_name(f".{dst.name}.copy")
            if tmp.exists():
                shutil.rmtree(tmp)
            copy_small_files(src, tmp)
            if dst.exists():
                shutil.rmtree(dst)
            tmp.rename(dst)
            copied.append(dst)
    return copied


def seed_row(d: Path, seed: int) -> dict:
    """The per-seed metrics of the tables, from ``d/metrics.json`` alone."""
    m = json.loads((Path(d) / "metrics.json").read_text())
    row = {"seed": seed, "wall_s": m.get("wall_s"), "iterations": m["iterations_done"], "targets": m.get("targets"),
           "profile": m.get("profile"), "pose_source": m.get("pose_source"),
           "trained_pose_source": m.get("trained_pose_source")}
    for it in m["iterations"]:
        k = it["iteration"]
        for key in ("sim_success", "real_success", "mismatch", "mismatch_reference", "val_mse_sim",
                    "val_mse_corrected", "reduction"):
            if it.get(key) is not None:
                row[f"{key}_{k}"] = it[key]
    return row


def collect(root, profile: str, iterations: int = ITERATIONS) -> list[dict]:
    """Rows of every finished seed under ``ROOT/PROFILE/sim2real``, sorted by seed."""
    base = sweep_dir(root, NAME, profile)
    seeds = sorted(int(p.name[4:]) for p in base.glob("seed*") if p.name[4:].isdigit())
    return [seed_row(seed_dir(root, profile, s), s) for s in seeds if finished(seed_dir(root, profile, s), iterations)]


def write_summary(root, profile: str, iterations: int = ITERATIONS) -> list[dict]:
    """``ROOT/PROFILE/sim2real/summary.json`` and its tables from the finished seeds; returns the rows."""
    from slamnav.atomic import write_text
    from slamnav.experiments.sim2real_tables import analyze
    rows = collect(root, profile, iterations)
    out = sweep_dir(root, NAME, profile)
    write_text(out / "summary.json", json.dumps(rows, indent=1, default=float) + "\n")
    analyze(rows, out, profile)
    return rows


# -- running -------------------------------------------------------------------------------------

def _stop_check(label: str):
    from slamnav.stopping import TrainingInterrupted, stop_requested

    def log(msg: str) -> None:
        if stop_requested() is not None:
            raise TrainingInterrupted(f"{label}: stopped", stop_requested())
        print(f"{label}: {msg}", file=sys.stderr, flush=True)
    return log


def run_seed(root: str, profile: str, seed: int, iterations: int = ITERATIONS, quiet: bool = False) -> dict:
    """Algorithm 9 on seed ``seed``'s source run (skipped if finished); returns its row."""
    from slamnav.sim2real.algorithm9 import run_algorithm9
    d = seed_dir(root, profile, seed)
    if finished(d, iterations):
        return seed_row(d, seed) | {"skipped": True}
    label = f"{NAME}/{profile} seed{seed}"
    log = None if quiet else _stop_check(label)
    run_algorithm9(source_dir(root, profile, seed), iterations, profile, None, d, log, label=label)
    return seed_row(d, seed) | {"skipped": False}


def _init_worker() -> None:
    from slamnav.stopping import note_stop
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, note_stop)


def sweep(profile: str = "quick", seeds=None, workers: int = 1, root: str | Path = "runs",
          skip_done_from: str | Path | None = None, quiet: bool = False,
          iterations: int = ITERATIONS) -> list[dict]:
    """Every seed's Algorithm 9 (see the module docstring); writes the summary and tables and
    returns the rows of the seeds run or skipped now. Bad input raises
    :class:`Sim2RealSweepError` (a ValueError) before anything is written."""
    from slamnav.experiments.definitions import PROFILES as EXP_PROFILES
    from slamnav.progress import Reporter
    from slamnav.sim2real.profiles import PROFILES
    from slamnav.stopping import TrainingInterrupted, request_stop, stop_on_signals, stop_requested
    if profile not in PROFILES or profile not in EXP_PROFILES:
        raise Sim2RealSweepError(f"sim2real: unknown profile {profile!r}; profiles: "
                                 f"{sorted(set(PROFILES) & set(EXP_PROFILES))}")
    seeds = list(EXP_PROFILES[profile].seeds if seeds is None else seeds)
    if skip_done_from is not None and not Path(skip_done_from).is_dir():
        raise Sim2RealSweepError(f"--skip-done-from: {skip_done_from} is not a directory")
    src_root = None if skip_done_from is None else campaign_root(skip_done_from, profile)
    todo = [s for s in seeds if not finished(seed_dir(root, profile, s), iterations)
            and not (src_root is not None and finished(seed_dir(src_root, profile, s), iterations))]
    for s in todo:                                       # every source checked before anything is written
        check_source(root, profile, s)
    if src_root is not None:
        for d in adopt_finished(src_root, root, profile, seeds, iterations):
            print(f"{d}: finished in {skip_done_from}, copied (not re-run)", flush=True)
    report = Reporter(f"{NAME}/{profile}", enabled=not quiet)
    results, pools, t0 = [], [], time.monotonic()

    def done(r: dict) -> None:
        results.append(r)
        what = "already finished" if r["skipped"] else (
            f"{r['wall_s']:.0f} s; real success {r.get('real_success_0', float('nan')):.2f} → "
            f"{r.get(f'real_success_{iterations}', float('nan')):.2f}, mismatch vs π0 in sim "
            f"{r.get('mismatch_reference_0', float('nan')):.3f} → "
            f"{r.get(f'mismatch_reference_{iterations}', float('nan')):.3f} m")
        report.line(f"[{len(results)}/{len(seeds)}] seed{r['seed']} {what}; {time.monotonic() - t0:.0f} s elapsed")

    def on_signal(signum, frame):
        request_stop(signum, frame)
        for pool in pools:
            for proc in list(getattr(pool, "_processes", {}).values()):
                try:
                    os.kill(proc.pid, signal.SIGTERM)
                except (ProcessLookupError, AttributeError):
                    pass
    with stop_on_signals(on_signal):
        try:
            if workers <= 1:
                for s in seeds:
                    done(run_seed(str(root), profile, s, iterations, quiet))
            else:
                _pool(seeds, workers, str(root), profile, iterations, quiet, done, pools)
        except TrainingInterrupted as e:
            sig = stop_requested() or e.signum
            raise TrainingInterrupted(f"{signal.Signals(sig).name}: {len(results)} of {len(seeds)} seeds of "
                                      f"{NAME}/{profile} finished; the others start over when re-run", sig) from None
        finally:
            report.close()
    write_summary(root, profile, iterations)
    return sorted(results, key=lambda r: r["seed"])


def _pool(seeds, workers, root, profile, iterations, quiet, done, pools) -> None:
    import multiprocessing as mp
    from slamnav.stopping import TrainingInterrupted
    error = None
    ctx = mp.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker) as pool:
        pools.append(pool)
        pending = {pool.submit(run_seed, root, profile, s, iterations, quiet) for s in seeds}
        while pending:
            finished_now, pending = wait(pending, timeout=1.0, return_when=FIRST_COMPLETED)
            for f in finished_now:
                try:
                    done(f.result())
                except TrainingInterrupted as e:
                    error = error or e
        pools.remove(pool)
    if error is not None:
        raise error
