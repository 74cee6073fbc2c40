"""What a profile's campaign holds and lacks: per (experiment, arm), the seeds finished and the
seeds missing, with the measured training wall time per run and, from it, how long the missing
runs need.

The time of a missing run is the mean wall time of the finished runs of the same arm; for an arm
with none yet, that of the finished runs with the same pose source and exploration noise
(elsewhere in the campaign); failing both, it is "not measured". Wall times are the runs' own
``episodes.csv`` clocks (``wall_s`` in the per-run metrics): they include whatever else the
machine was doing, and leave out evaluation and checkpoint writes.
"""

from __future__ import annotations

import math

from slamnav.experiments.definitions import EXPERIMENTS, PROFILES
from slamnav.experiments.definitions import SIM2REAL_ITERATIONS as ITERATIONS
from slamnav.experiments.definitions import SIM2REAL_SOURCE as SOURCE


def _kind(arm) -> tuple:
    """What dominates a run's cost: the pose source (SLAM or not) and the exploration noise."""
    sets = dict(o.split("=", 1) for o in arm.overrides)
    return sets.get("pose_source", "true"), sets.get("noise", "ou")


def _mean(xs):
    xs = [x for x in xs if x is not None and not (isinstance(x, float) and math.isnan(x))]
    return sum(xs) / len(xs) if xs else None


def coverage(profile: str, results: dict[str, list[dict]]) -> list[dict]:
    """``results``: {experiment: its per-run metrics (summary.json)}, any subset of the
    experiments. One row per arm of every experiment: ``done``/``missing`` seeds (against the
    profile's seeds and any extra seed that ran), ``run_s`` (mean measured wall time of its
    finished runs, None if none), ``est_s`` (the estimated time of its missing runs, None when
    nothing comparable has run) and ``basis`` (where the estimate comes from)."""
    by_kind: dict[tuple, list[float]] = {}
    for name, rows in results.items():
        for r in rows if name in EXPERIMENTS else ():
            arm = EXPERIMENTS[name].arm(r["arm"])
            if r.get("wall_s") is not None:
                by_kind.setdefault(_kind(arm), []).append(r["wall_s"])
    out = []
    for name, exp in EXPERIMENTS.items():
        rows = results.get(name, [])
        seeds = sorted(set(PROFILES[profile].seeds) | {r["seed"] for r in rows})
        for arm in exp.arms:
            mine = [r for r in rows if r["arm"] == arm.name]
            done = sorted(r["seed"] for r in mine)
            missing = [s for s in seeds if s not in done]
            run_s = _mean([r.get("wall_s") for r in mine])
            if run_s is not None:
                per, basis = run_s, "this arm"
            elif _mean(by_kind.get(_kind(arm), [])) is not None:     # scaled to this arm's share of episodes
                per = _mean(by_kind[_kind(arm)]) * arm.episodes_scale
                basis = "arms with the same pose source and noise"
            else:
                per, basis = None, "not measured"
            out.append({"experiment": name, "arm": arm.name, "done": done, "missing": missing, "run_s": run_s,
                        "est_s": (per * len(missing) if per is not None else None) if missing else 0.0,
                        "basis": basis if missing else ""})
    out.append(_sim2real_row(profile, results.get("sim2real", [])))
    return out


def _sim2real_row(profile: str, rows: list[dict]) -> dict:
    """The sim-to-real of §7.5 (``slamnav reproduce sim2real``): seeds finished / missing, timed by
    its own finished seeds (Algorithm 9's clock, ``wall_s``) or "not measured"."""
    done = sorted(r["seed"] for r in rows)
    missing = [s for s in sorted(set(PROFILES[profile].seeds) | set(done)) if s not in done]
    run_s = _mean([r.get("wall_s") for r in rows])
    return {"experiment": "sim2real", "arm": f"Algorithm 9 (M = {ITERATIONS}) on {SOURCE[0]} {SOURCE[1]}",
            "done": done, "missing": missing, "run_s": run_s,
            "est_s": (run_s * len(missing) if run_s is not None else None) if missing else 0.0,
            "basis": ("this arm" if run_s is not None else "not measured") if missing else ""}


def _hours(s: float) -> str:
    return f"{s / 3600:.1f} h" if s >= 3600 else f"{s / 60:.0f} min"


def coverage_markdown(profile: str, rows: list[dict], workers: int = 2) -> str:
    """The "what is missing" section of ``summary.md``: a table per arm and a total."""
    missing = [r for r in rows if r["missing"]]
    md = ["## Coverage: what has run and what is missing\n"]
    if not missing:
        md.append(f"Every arm of every experiment has all of the profile's seeds "
                  f"({', '.join(map(str, PROFILES[profile].seeds))}).\n")
        return "\n".join(md) + "\n"
    md += ["| experiment | arm | seeds finished | seeds missing | wall time per run (measured) | "
           "missing runs need (one core) |", "|---|---|---|---|---|---|"]
    for r in rows:
        per = _hours(r["run_s"]) if r["run_s"] is not None else "—"
        need = "—" if not r["missing"] else (("" if r["basis"] == "this arm" else "≈ ") + _hours(r["est_s"])
                                              if r["est_s"] is not None else "not measured")
        md.append(f"| {r['experiment']} | {r['arm']} | {', '.join(map(str, r['done'])) or 'none'} | "
                  f"{', '.join(map(str, r['missing'])) or 'none'} | {per} | {need} |")
    if any(r["basis"] not in ("this arm", "not measured") for r in missing):
        md.append("\n≈: no run of the arm has finished; estimated from the finished runs of arms with the "
                  "same pose source and exploration noise (scaled by the arm's share of the episodes).")
    known = [r["est_s"] for r in missing if r["est_s"] is not None]
    unknown = sum(len(r["missing"]) for r in missing if r["est_s"] is None)
    total = f"about {_hours(sum(known) / workers)} of wall time with `--workers {workers}`"
    md.append(f"\n{sum(len(r['missing']) for r in missing)} runs are missing: {total}"
              + (f", plus {unknown} runs of arms whose cost has not been measured yet." if unknown else ".")
              + " Continue with `slamnav reproduce EXPERIMENT --profile " + profile
              + f" --workers {workers} --skip-done-from results/{profile}`.\n")
    return "\n".join(md) + "\n"
