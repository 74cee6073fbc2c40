"""Per-run metrics, read back from a run directory's files.

**Convergence** (used by every experiment): a run has converged at episode e when, over the
``window`` episodes ending at e, at most 5 % failed — crashed *or* timed out. Counting timeouts
as failures is stricter than the thesis's crash ratio, on purpose: a policy that learns to stand
still never crashes, yet has not learned the task. A run that never meets the criterion is
reported as not converged, with its episode budget as a censored value.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

FAIL_RATIO = 0.05


def read_episodes(run_dir: Path) -> list[dict]:
    with open(Path(run_dir) / "episodes.csv") as f:
        return list(csv.DictReader(f))


def episodes_to_converge(outcomes: list[str], window: int, fail_ratio: float = FAIL_RATIO) -> int | None:
    """First episode (1-based) at which the last ``window`` episodes failed at most
    ``fail_ratio`` of the time; None if never."""
    fails = np.array([o != "reached" for o in outcomes], dtype=float)
    if len(fails) < window:
        return None
    rolling = np.convolve(fails, np.ones(window), "valid") / window
    hit = np.nonzero(rolling <= fail_ratio + 1e-12)[0]
    return int(hit[0] + window) if len(hit) else None


def _json(path: Path):
    return json.loads(path.read_text()) if path.exists() else None


def run_metrics(run_dir: str | Path, window: int) -> dict:
    """The numbers the thesis reports for one run (NaN where the run has no such data)."""
    d = Path(run_dir)
    eps = read_episodes(d)
    outcomes = [e["outcome"] for e in eps]
    with open(d / "q_values.csv") as f:
        q = [float(r["mean_q"]) for r in csv.DictReader(f)]
    with open(d / "success_ratio.csv") as f:
        sr = [float(r["success_ratio"]) for r in csv.DictReader(f)]
    conv = episodes_to_converge(outcomes, window)
    m = {
        "episodes": len(eps),
        "training_steps": int(eps[-1]["total_steps"]) if eps else 0,
        "collisions": int(eps[-1]["collisions"]) if eps else 0,
        "failed_episodes": sum(o != "reached" for o in outcomes),
        "wall_s": float(eps[-1].get("wall_time") or 0.0) if eps else 0.0,   # training clock (episodes.csv)
        "final_mean_q": q[-1] if q else math.nan,
        "success_ratio_blocks": sr,
        "final_success_ratio": sr[-1] if sr else math.nan,
        "converged": conv is not None,
        "episodes_to_converge": conv if conv is not None else len(eps),
    }
    ev = _json(d / "evaluation.json")
    if ev:
        m |= {"eval_success_ratio": ev["success_ratio"], "eval_actions_mean": ev["actions_mean"],
              "eval_actions_std": ev["actions_std"]}
    for p in sorted(d.glob("evaluation_*.json")):
        ev = json.loads(p.read_text())
        m[f"eval_{p.stem.split('_', 1)[1]}_success_ratio"] = ev["success_ratio"]
    tour = _json(d / "tour.json")
    if tour:
        m |= {"tour_completed": tour["completed"], "tour_reached": tour["reached"], "tour_distance": tour["distance"]}
    return m
