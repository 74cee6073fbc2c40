"""Sweeps: every (arm, seed) of an experiment as an independent run directory, on a local
process pool or as Ray tasks.

Directory layout (``ROOT`` defaults to ``runs/``)::

    ROOT/EXPERIMENT/PROFILE/ARM/seedK/     a run directory (see slamnav.train) + its evaluations
    ROOT/EXPERIMENT/PROFILE/summary.json   per-run metrics, the input of the analysis
    ROOT/EXPERIMENT/PROFILE/tables.md|csv  thesis | ours | interval | agrees?

A run that finished (``status.json`` says so and its evaluations exist) is skipped; one with a
checkpoint is resumed; so re-running an interrupted sweep completes only what was missing.
Each run is deterministic given its seed and runs single-threaded, so the local pool and Ray
produce identical per-run metrics. Arms initialised from another arm (exp3's fine-tuning) run
in a later stage than the arm they start from.

``skip_done_from=DIR`` continues a published campaign: a run that is finished under
``DIR/EXPERIMENT/PROFILE/ARM/seedK`` (e.g. ``results/``, which holds only the small files:
CSVs, JSONs, trajectories) and not under ``ROOT`` is copied into ``ROOT`` and counted as done,
so a new clone runs only what the campaign still lacks. A run that another arm is initialised
from (exp3's fine-tuning starts from env1-random's networks) is copied only when that arm is
finished in ``DIR`` too, because the published files hold no networks.
"""

from __future__ import annotations

import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from slamnav.experiments.definitions import EXPERIMENTS, PROFILES, arm_overrides
from slamnav.validation import choose


def run_dir(root, experiment: str, profile: str, arm: str, seed: int) -> Path:
    return Path(root) / experiment / profile / arm / f"seed{seed}"


def _finished(d: Path, arm) -> bool:
    st = d / "status.json"
    if not (st.exists() and json.loads(st.read_text()).get("finished")):
        return False
    need = ["evaluation.json"] + [f"evaluation_{lay}.json" for lay in arm.evaluate_on]
    need += ["tour.json"] if arm.tour else []
    return all((d / n).exists() for n in need)


SMALL_FILES = ("*.csv", "*.json", "*.toml", "*.npz", "*.npy")


def adopt_finished(src_root, root, experiment: str, profile: str, seeds) -> list[Path]:
    """Copy the finished runs of ``src_root`` that ``root`` lacks (see the module docstring);
    returns the run directories copied."""
    import shutil
    exp = EXPERIMENTS[experiment]
    copied = []
    for arm in exp.arms:
        for seed in seeds:
            src, dst = run_dir(src_root, experiment, profile, arm.name, seed), run_dir(root, experiment, profile,
                                                                                     arm.name, seed)
            if not _finished(src, arm) or _finished(dst, arm) or src.resolve() == dst.resolve():
                continue
            users = [a for a in exp.arms if a.init_from == arm.name]
            if any(not _finished(run_dir(src_root, experiment, profile, u.name, seed), u) for u in users):
                continue
            dst.mkdir(parents=True, exist_ok=True)
            for pattern in SMALL_FILES:
                for f in src.glob(pattern):
                    shutil.copy2(f, dst / f.name)
            copied.append(dst)
    return copied


def run_one(root: str, experiment: str, profile: str, arm_name: str, seed: int) -> dict:
    """Train (or resume, or skip) one run, evaluate it, and return its per-run metrics."""
    from slamnav.config import load_config
    from slamnav.evaluate import evaluate_run
    from slamnav.experiments.metrics import run_metrics
    from slamnav.train import Trainer
    exp, prof = EXPERIMENTS[experiment], PROFILES[profile]
    arm = exp.arm(arm_name)
    d = run_dir(root, experiment, profile, arm_name, seed)
    if not _finished(d, arm):
        sets = arm_overrides(arm, prof, seed, f"{experiment}-{arm_name}")
        if arm.init_from:
            sets.append(f'init_from="{run_dir(root, experiment, profile, arm.init_from, seed)}"')
        cfg = load_config("thesis", sets)
        Trainer(cfg, d).run(resume=(d / "checkpoint" / "state.pt").exists(), progress_bar=False)
        evaluate_run(d)
        for lay in arm.evaluate_on:
            evaluate_run(d, layout=lay)
        if arm.tour:
            evaluate_run(d, tour=True)
    return run_metrics(d, prof.converge) | {"arm": arm_name, "seed": seed}


def _run_args(args):
    return run_one(*args)


def sweep(experiment: str, profile: str = "quick", seeds=None, workers: int = 1, backend: str = "local",
          address: str | None = None, root: str | Path = "runs", arms=None,
          skip_done_from: str | Path | None = None) -> list[dict]:
    """Run every (arm, seed) of ``experiment`` and return their metrics (sorted by arm, seed)."""
    if experiment not in EXPERIMENTS:
        raise ValueError(f"unknown experiment {experiment!r}; experiments: {sorted(EXPERIMENTS)}")
    choose(PROFILES, profile, "profile")               # a ConfigError naming the profiles
    if backend not in ("local", "ray"):
        raise ValueError(f"backend must be 'local' or 'ray', got {backend!r}")
    exp = EXPERIMENTS[experiment]
    seeds = list(PROFILES[profile].seeds if seeds is None else seeds)
    if skip_done_from is not None:
        if not Path(skip_done_from).is_dir():
            raise ValueError(f"--skip-done-from: {skip_done_from} is not a directory")
        for d in adopt_finished(skip_done_from, root, experiment, profile, seeds):
            print(f"{d}: finished in {skip_done_from}, copied (not re-run)", flush=True)
    results = []
    for stage in exp.stages():
        jobs = [(str(root), experiment, profile, a.name, s) for a in stage if arms is None or a.name in arms
                for s in seeds]
        if backend == "ray":
            results += _ray_map(jobs, address, workers)
        elif workers <= 1:
            results += [run_one(*j) for j in jobs]
        else:
            import multiprocessing as mp
            with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
                results += list(pool.map(_run_args, jobs))
    results.sort(key=lambda r: (r["arm"], r["seed"]))
    return results


def _ray_map(jobs, address, workers):
    try:
        import ray
    except ImportError:
        raise RuntimeError("the Ray backend needs Ray: pip install 'slamnav[ray]'") from None
    started = False
    if not ray.is_initialized():
        # a local instance listens on loopback only; a cluster is reached at its address
        kwargs = {"address": address} if address else {"num_cpus": max(1, workers), "_node_ip_address": "127.0.0.1"}
        ray.init(include_dashboard=False, log_to_driver=False, **kwargs)
        started = True
    try:
        task = ray.remote(num_cpus=1)(run_one)
        return ray.get([task.remote(*j) for j in jobs])
    finally:
        if started:
            ray.shutdown()
