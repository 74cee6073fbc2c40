"""Sweeps: every (arm, seed) of an experiment as an independent run directory, on a local
process pool or as Ray tasks.

Directory layout (``ROOT`` defaults to ``runs/``)::

    ROOT/PROFILE/EXPERIMENT/ARM/seedK/     a run directory (see slamnav.train) + its evaluations
    ROOT/PROFILE/EXPERIMENT/summary.json   per-run metrics, the input of the analysis
    ROOT/PROFILE/EXPERIMENT/tables.md|csv  thesis | ours | interval | agrees?
    ROOT/PROFILE/summary.md, tables.md     every experiment of the profile (``slamnav reproduce``)

so ``ROOT/PROFILE/`` (e.g. ``results/medium/``) holds a whole campaign of one profile.

A run that finished (``status.json`` says so and its evaluations exist) is skipped; one with a
checkpoint is resumed; so re-running an interrupted sweep completes only what was missing. A run
whose resolved config equals, but for its name, that of a run of another experiment that has
finished training under the same ``ROOT/PROFILE`` (exp4's ``ou`` and exp3's ``env1-fixed`` are
exp2's ``env1-exp-map``) is copied from it, checkpoint included, and only evaluated: training is
deterministic, so it would come out the same (the medium campaign trained exp4's ``ou`` again
before this existed, and got exp2's runs episode for episode; ``tests/test_publish.py``).
Each run is deterministic given its seed and runs single-threaded, so the local pool and Ray
produce identical per-run metrics (all but ``wall_s``, the training clock). Arms initialised from another arm (exp3's fine-tuning) run
in a later stage than the arm they start from.

``skip_done_from=DIR`` continues a published campaign: a run that is finished under
``DIR/PROFILE/EXPERIMENT/ARM/seedK`` (``DIR`` a root such as ``results``, or the profile's own
directory such as ``results/medium``; ``results/`` holds only the small files: CSVs, JSONs,
trajectories) and not under ``ROOT`` is copied into ``ROOT`` and counted as done,
so a new clone runs only what the campaign still lacks. A run that another arm is initialised
from (exp3's fine-tuning starts from env1-random's networks) is copied only when that arm is
finished in ``DIR`` too, because the published files hold no networks.

Progress goes to stderr: runs done / total, each running run's episode and an ETA (in place on a
terminal, a line every 10 s otherwise), and one line per finished run. SIGINT / SIGTERM (sent
to the sweep or to its whole process group, as Ctrl-C does) stop every running run at the end
of its episode with a checkpoint; :func:`sweep` then raises
:class:`~slamnav.train.TrainingInterrupted`, and running the same command again resumes.
"""

from __future__ import annotations

import json
import os
import signal
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path

from slamnav.experiments.definitions import EXPERIMENTS, PROFILES, arm_overrides
from slamnav.validation import choose


def sweep_dir(root, experiment: str, profile: str) -> Path:
    """``ROOT/PROFILE/EXPERIMENT``: one experiment's sweep under one profile."""
    return Path(root) / profile / experiment


def run_dir(root, experiment: str, profile: str, arm: str, seed: int) -> Path:
    return sweep_dir(root, experiment, profile) / arm / f"seed{seed}"


def campaign_root(path, profile: str) -> Path:
    """The root a published campaign lives under: ``path`` itself (``results``), or its parent
    when ``path`` is the profile's own directory (``results/medium``)."""
    p = Path(path)
    return p.parent if p.name == profile and not (p / profile).is_dir() else p


def _trained(d: Path) -> bool:
    """``d``'s training finished (its ``status.json`` says so)."""
    st = d / "status.json"
    return st.exists() and bool(json.loads(st.read_text()).get("finished"))


def run_finished(d: Path, arm) -> bool:
    """``d`` finished training and has every evaluation ``arm`` asks for."""
    if not _trained(d):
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
            if not run_finished(src, arm) or run_finished(dst, arm) or src.resolve() == dst.resolve():
                continue
            users = [a for a in exp.arms if a.init_from == arm.name]
            if any(not run_finished(run_dir(src_root, experiment, profile, u.name, seed), u) for u in users):
                continue
            dst.mkdir(parents=True, exist_ok=True)
            for pattern in SMALL_FILES:
                for f in src.glob(pattern):
                    shutil.copy2(f, dst / f.name)
            copied.append(dst)
    return copied


#: in a pool worker: where progress goes (a multiprocessing queue), set by :func:`_init_worker`
_QUEUE = None


def _init_worker(queue) -> None:
    """Pool worker start: progress to ``queue``; SIGINT/SIGTERM only ask the run to stop (the
    parent reports it)."""
    global _QUEUE
    from slamnav.stopping import note_stop
    _QUEUE = queue
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, note_stop)


def _check_stop(d: Path) -> None:
    from slamnav.stopping import TrainingInterrupted, stop_requested
    if stop_requested() is not None:
        raise TrainingInterrupted(f"stopped before finishing {d}", stop_requested())


def find_twin(root, experiment: str, profile: str, arm_name: str, seed: int, cfg) -> Path | None:
    """A run of another (experiment, arm) of ``profile`` under ``root`` that finished training,
    has its checkpoint and was resolved to ``cfg`` but for its name (exp4's OU arm and exp3's
    fixed-start arm are exp2's ``env1-exp-map``); None if there is none."""
    from slamnav.config import load_config
    from slamnav.checkpoints import CHECKPOINT
    for e in EXPERIMENTS.values():
        for a in e.arms:
            d = run_dir(root, e.name, profile, a.name, seed)
            if (e.name, a.name) == (experiment, arm_name) or not (d / CHECKPOINT).exists():
                continue
            try:
                if not _trained(d):
                    continue
                other = load_config(d / "config.toml")
            except (ValueError, OSError):
                continue
            if same_run(other, cfg):
                return d
    return None


def same_run(a, b) -> bool:
    """Two resolved configs that train the same run: equal but for their names (every table is
    a typed dataclass, so an explicit default, ``noise = "ou"``, is no difference)."""
    from dataclasses import replace
    return replace(a, name="") == replace(b, name="")


def copy_twin(twin: Path, d: Path, cfg) -> None:
    """``d`` becomes a copy of the finished run ``twin`` (checkpoint included, its evaluations
    left out: the arm makes its own) with ``cfg`` as its config.toml; written beside ``d`` and
    renamed, so an interruption leaves no half copy."""
    import shutil
    from slamnav.atomic import write_text
    from slamnav.config import to_toml
    from slamnav.provenance import mark_copied
    tmp = d.with_name(f".{d.name}.twin")
    if tmp.exists():
        shutil.rmtree(tmp)
    shutil.copytree(twin, tmp, ignore=shutil.ignore_patterns("evaluation*", "tour*"))
    write_text(tmp / "config.toml", to_toml(cfg))
    mark_copied(tmp, twin)
    if d.exists():
        shutil.rmtree(d)
    tmp.rename(d)


def run_one(root: str, experiment: str, profile: str, arm_name: str, seed: int, progress=None) -> dict:
    """Train (or resume, or skip) one run, evaluate it, and return its per-run metrics.
    ``progress(key, episode, episodes)`` hears about each episode (``key`` = (arm, seed)); in a
    pool worker it goes to the parent's queue."""
    from slamnav.config import load_config
    from slamnav.evaluate import evaluate_run
    from slamnav.experiments.metrics import run_metrics
    from slamnav.progress import EpisodeBar
    from slamnav.train import CHECKPOINT, Trainer
    exp, prof = EXPERIMENTS[experiment], PROFILES[profile]
    arm = exp.arm(arm_name)
    d = run_dir(root, experiment, profile, arm_name, seed)
    key = (arm_name, seed)
    if progress is None and _QUEUE is not None:
        progress = lambda *msg: _QUEUE.put(msg)                      # noqa: E731
    skipped = run_finished(d, arm)
    if not skipped:
        _check_stop(d)
        sets = arm_overrides(arm, prof, seed, f"{experiment}-{arm_name}")
        if arm.init_from:
            sets.append(f'init_from="{run_dir(root, experiment, profile, arm.init_from, seed)}"')
        cfg = load_config("thesis", sets)
        twin = None if (d / CHECKPOINT).exists() else find_twin(root, experiment, profile, arm_name, seed, cfg)
        if twin is not None:                   # deterministic: training it again would give the same run
            print(f"{d}: the same config as {twin} (but its name): copied, not trained again", flush=True)
            copy_twin(twin, d, cfg)
        else:
            bar = False if progress is None else EpisodeBar.factory(
                None, on_update=lambda b: progress(key, b.n, b.total))
            Trainer(cfg, d, overrides=sets).run(resume=(d / CHECKPOINT).exists(), progress_bar=bar)
        evaluations = [{}] + [{"layout": lay} for lay in arm.evaluate_on] + ([{"tour": True}] if arm.tour else [])
        for kw in evaluations:
            _check_stop(d)
            if progress is not None:
                progress(key, -1, 0)                                  # -1: evaluating
            evaluate_run(d, **kw)
    return run_metrics(d, prof.converge) | {"arm": arm_name, "seed": seed, "skipped": skipped}


class SweepProgress:
    """The parent's view: runs done / total, each running run's episode, an ETA."""

    def __init__(self, experiment: str, profile: str, total: int, quiet: bool = False):
        from slamnav.progress import Reporter
        self.total, self.done, self.skipped = total, 0, 0
        self.running: dict = {}
        self.resumed_at: dict = {}                        # each run's share done when this sweep first heard of it
        self.report = Reporter(f"{experiment}/{profile}", enabled=not quiet)
        self.report.every = 1.0 if self.report.tty else 10.0
        self.t_work = None                                # when the first run that trains started

    def episode(self, key, n: int, total: int) -> None:
        if self.t_work is None:
            self.t_work = time.monotonic()
        self.running[key] = (n, total)
        self.resumed_at.setdefault(key, max(n, 0) / max(total, 1))
        self.report.tick(self.text())

    def text(self) -> str:
        from slamnav.progress import eta
        run = ", ".join(f"{a} seed{s} " + ("evaluating" if n < 0 else f"ep {n}/{t}")
                        for (a, s), (n, t) in sorted(self.running.items()))
        frac = self.done - self.skipped + sum((1.0 if n < 0 else n / max(t, 1)) for n, t in self.running.values())
        todo = self.total - self.skipped
        el = 0.0 if self.t_work is None else time.monotonic() - self.t_work
        before = sum(self.resumed_at.values())            # work a checkpoint brought, not done at this rate
        return (f"{self.done}/{self.total} runs done" + (f" ({self.skipped} already finished)" if self.skipped else "")
                + (f"; running {run}" if run else "") + f"; {eta(frac - before, todo - before, el)}")

    def finished(self, result: dict) -> None:
        key = (result["arm"], result["seed"])
        self.running.pop(key, None)
        self.done += 1
        self.skipped += bool(result.get("skipped"))
        what = "already finished" if result.get("skipped") else (
            f"trained, {result.get('final_success_ratio', float('nan')):.2f} final success ratio"
            if isinstance(result.get("final_success_ratio"), float) else "trained")
        self.report.line(f"[{self.done}/{self.total}] {key[0]} seed{key[1]} {what}; {self.text()}")


def sweep(experiment: str, profile: str = "quick", seeds=None, workers: int = 1, backend: str = "local",
          address: str | None = None, root: str | Path = "runs", arms=None,
          skip_done_from: str | Path | None = None, quiet: bool = True) -> list[dict]:
    """Run every (arm, seed) of ``experiment`` and return their metrics (sorted by arm, seed).
    ``quiet=False`` reports progress on stderr (see the module docstring)."""
    if experiment not in EXPERIMENTS:
        raise ValueError(f"unknown experiment {experiment!r}; experiments: {sorted(EXPERIMENTS)}")
    choose(PROFILES, profile, "profile")               # a ConfigError naming the profiles
    if backend not in ("local", "ray"):
        raise ValueError(f"backend must be 'local' or 'ray', got {backend!r}")
    from slamnav.stopping import TrainingInterrupted, stop_on_signals, stop_requested
    exp = EXPERIMENTS[experiment]
    known = [a.name for a in exp.arms]
    if arms is not None and (bad := [a for a in arms if a not in known]):
        raise ValueError(f"--arms: {', '.join(bad)} not an arm of {experiment}; its arms: {', '.join(known)}")
    seeds = list(PROFILES[profile].seeds if seeds is None else seeds)
    if skip_done_from is not None:
        if not Path(skip_done_from).is_dir():
            raise ValueError(f"--skip-done-from: {skip_done_from} is not a directory")
        for d in adopt_finished(campaign_root(skip_done_from, profile), root, experiment, profile, seeds):
            print(f"{d}: finished in {skip_done_from}, copied (not re-run)", flush=True)
    stages = [[(str(root), experiment, profile, a.name, s) for a in stage if arms is None or a.name in arms
               for s in seeds] for stage in exp.stages()]
    prog = SweepProgress(experiment, profile, sum(map(len, stages)), quiet)
    results, pools = [], []

    def on_signal(signum, frame):
        from slamnav.stopping import request_stop
        request_stop(signum, frame)
        for pool in pools:                               # a SIGTERM to the parent alone reaches the runs too
            for proc in list(getattr(pool, "_processes", {}).values()):
                try:
                    os.kill(proc.pid, signal.SIGTERM)
                except (ProcessLookupError, AttributeError):
                    pass
    with stop_on_signals(on_signal if backend == "local" else None):
        try:
            for jobs in stages:
                if backend == "ray":
                    results += _ray_map(jobs, address, workers)
                    for r in results[-len(jobs):]:
                        prog.finished(r)
                elif workers <= 1:
                    for j in jobs:
                        results.append(run_one(*j, progress=prog.episode))
                        prog.finished(results[-1])
                else:
                    results += _pool_map(jobs, workers, prog, pools)
        except TrainingInterrupted as e:
            sig = stop_requested() or e.signum
            raise TrainingInterrupted(f"{signal.Signals(sig).name}: {prog.done} of {prog.total} runs of "
                                      f"{experiment}/{profile} finished; each running run wrote a checkpoint "
                                      "at the end of its episode", sig) from None
        finally:
            prog.report.close()
    if stop_requested() is not None:
        raise TrainingInterrupted(f"{signal.Signals(stop_requested()).name}: {prog.done} of {prog.total} runs of "
                                  f"{experiment}/{profile} finished", stop_requested())
    results.sort(key=lambda r: (r["arm"], r["seed"]))
    return results


def _pool_map(jobs, workers: int, prog: SweepProgress, pools: list) -> list[dict]:
    """``run_one`` over ``jobs`` on a spawn pool, relaying the workers' progress to ``prog``."""
    import multiprocessing as mp
    from queue import Empty
    from slamnav.stopping import TrainingInterrupted
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    out, error = [], None
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker,
                             initargs=(queue,)) as pool:
        pools.append(pool)
        futures = {pool.submit(run_one, *j): j for j in jobs}
        pending = set(futures)
        while pending:
            done, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
            while True:
                try:
                    prog.episode(*queue.get_nowait())
                except Empty:
                    break
            for f in done:
                try:
                    out.append(f.result())
                    prog.finished(out[-1])
                except TrainingInterrupted as e:
                    error = error or e
        pools.remove(pool)
    if error is not None:
        raise error
    return out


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
