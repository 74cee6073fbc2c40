"""From per-run metrics to the thesis's claims: each claim is one row of
``thesis | ours | 95 % CI | seeds | agrees?``.

A claim compares two arms (a relative change, e.g. "−35.1 % training steps", or a difference
in percentage points, e.g. success 82 % → 97 %) or states one arm's level (e.g. "transfer
success 74 %"). Aggregates are IQMs over seeds with stratified-bootstrap intervals
(:mod:`slamnav.experiments.stats`). Episode counts are expressed as fractions of the run's
episode budget, so a quick profile's numbers are comparable in kind with the thesis's 2000
episodes — though not in value: only the full profile reproduces the thesis's scale.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slamnav.atomic import write_text
from slamnav.experiments import stats


@dataclass(frozen=True)
class Claim:
    """``kind``: "change" (relative change of ``metric`` from arm ``a`` to arm ``b``),
    "diff" (difference b − a), or "value" (arm ``b``'s level). ``thesis`` is the thesis's
    number in the same form (a fraction for changes and ratios)."""

    claim: str
    kind: str
    metric: str
    b: str
    thesis: float
    a: str | None = None
    unit: str = ""
    thesis_text: str = ""
    thesis_levels: tuple | None = None     # the thesis's (A, B) levels where it gives them
    level_unit: str = ""                   # how levels print: "" (a number), "ratio" (a %)
    aggregate: str = "iqm"                 # over seeds; "mean" where the claim is a fraction of seeds


CLAIMS = {
    "exp1": [
        Claim("episodes to converge, combined vs standard", "change", "episodes_to_converge",
              "combined", 560 / 1700 - 1, "standard", "%", "1700 → 560 episodes", (1700, 560)),
        Claim("failed episodes, combined vs standard", "change", "failed_episodes", "combined", -0.613,
              "standard", "%"),
    ],
    "exp2": [
        Claim("Env-1 r_exp: collision samples", "change", "collisions", "env1-exp-map", 718 / 1189 - 1,
              "env1-exp", "%", "1189 → 718", (1189, 718)),
        Claim("Env-1 r_exp: training steps", "change", "training_steps", "env1-exp-map", 149011 / 229558 - 1,
              "env1-exp", "%", "229 558 → 149 011", (229558, 149011)),
        Claim("Env-1 r_exp: final mean batch Q, combined − standard", "diff", "final_mean_q", "env1-exp-map",
              38.4 - 8.6, "env1-exp", "", "8.6 → 38.4", (8.6, 38.4)),
        Claim("Env-1 r_exp: final training success ratio, combined − standard", "diff", "final_success_ratio",
              "env1-exp-map", 0.97 - 0.82, "env1-exp", "pp", "82 % → 97 %", (0.82, 0.97), "ratio"),
        Claim("Env-1 r_diff: collision samples", "change", "collisions", "env1-diff-map", -0.2267, "env1-diff", "%"),
        Claim("Env-1 r_diff: training steps", "change", "training_steps", "env1-diff-map", -0.174, "env1-diff", "%"),
        Claim("Env-1 r_diff: final training success ratio, combined − standard", "diff", "final_success_ratio",
              "env1-diff-map", 0.97 - 0.74, "env1-diff", "pp", "74 % → 97 %", (0.74, 0.97), "ratio"),
        Claim("Env-2 r_exp: collision samples", "change", "collisions", "env2-exp-map", -0.158, "env2-exp", "%"),
        Claim("Env-2 r_exp: training steps", "change", "training_steps", "env2-exp-map", 171463 / 249648 - 1,
              "env2-exp", "%", "249 648 → 171 463", (249648, 171463)),
        Claim("Env-2 r_exp: final training success ratio, combined − standard", "diff", "final_success_ratio",
              "env2-exp-map", 0.88 - 0.78, "env2-exp", "pp", "78 % → 88 %", (0.78, 0.88), "ratio"),
        Claim("Env-1 r_exp evaluation: success ratio, combined − standard", "diff", "eval_success_ratio",
              "env1-exp-map", 0.96 - 0.82, "env1-exp", "pp", "82 % → 96 %", (0.82, 0.96), "ratio"),
        Claim("Env-1 r_exp evaluation: actions to reach a target", "change", "eval_actions_mean", "env1-exp-map",
              52.86 / 71.7 - 1, "env1-exp", "%", "71.7 → 52.86", (71.7, 52.86)),
    ],
    "exp3": [
        Claim("transfer Env-1 → Env-2, fixed start: success ratio", "value", "eval_env2_success_ratio",
              "env1-fixed", 0.34, unit="ratio"),
        Claim("transfer Env-1 → Env-2, random start: success ratio", "value", "eval_env2_success_ratio",
              "env1-random", 0.74, unit="ratio"),
        Claim("after fine-tuning on Env-2: success ratio", "value", "eval_success_ratio", "env2-finetune", 0.89,
              unit="ratio"),
        Claim("Env-2 from scratch: episodes to the transferred success (fraction of budget)", "value",
              "scratch_to_transfer_frac", "env2-scratch", 1300 / 2000, unit="ratio", thesis_text="~1300 of 2000"),
        Claim("waypoint tour completed (fraction of seeds), combined", "value", "tour_completed", "env1-random",
              1.0, unit="ratio", aggregate="mean"),
        Claim("waypoint tour completed (fraction of seeds), standard", "value", "tour_completed",
              "env1-random-standard", 0.0, unit="ratio", aggregate="mean"),
    ],
    "exp4": [
        Claim("collision samples, parameter vs OU noise", "change", "collisions", "param", -0.3203, "ou", "%"),
        Claim("final training success ratio, parameter − OU noise", "diff", "final_success_ratio", "param",
              0.98 - 0.97, "ou", "pp", "97 % → 98 %", (0.97, 0.98), "ratio"),
    ],
}


#: fewer seeds than this per arm: no interval is printed and the verdict is "inconclusive"
MIN_SEEDS = 5


def _derived(results: list[dict]) -> None:
    """Metrics that need the run's budget or another arm (added in place). A run that never
    converged keeps ``episodes_to_converge`` = its budget (censored) and ``converged`` False;
    env2-scratch gets no ``scratch_to_transfer_frac`` when its seed's transfer reached 0 %
    (every block "reaches" 0 %: there is nothing to compare)."""
    by = {(r["arm"], r["seed"]): r for r in results}
    for r in results:
        r["converge_frac"] = r["episodes_to_converge"] / max(r["episodes"], 1)
        if "tour_completed" in r:
            r["tour_completed"] = float(r["tour_completed"])
    for r in results:
        if r["arm"] == "env2-scratch":
            r.pop("scratch_to_transfer_frac", None)
            src = by.get(("env1-random", r["seed"]))
            target = src.get("eval_env2_success_ratio") if src else None
            blocks = r.get("success_ratio_blocks", [])
            if target is not None and target > 0 and blocks:
                hit = [k for k, v in enumerate(blocks) if v >= target]
                r["scratch_to_transfer_frac"] = (hit[0] + 1) / len(blocks) if hit else 1.0


def arm_values(results, arm, metric) -> np.ndarray:
    vals = [r.get(metric) for r in results if r["arm"] == arm]
    return np.array([v for v in vals if v is not None and not (isinstance(v, float) and math.isnan(v))], float)


def _converged(results, arm) -> tuple[int, int]:
    rs = [r for r in results if r["arm"] == arm]
    return sum(bool(r.get("converged")) for r in rs), len(rs)


#: why a metric has no value in a run that exists
NO_VALUE = {"scratch_to_transfer_frac": "the transfer reached 0 %: nothing to compare",
            "eval_actions_mean": "no evaluation target reached"}

VERDICT_WORDS = {"yes": "agrees", "no": "disagrees", "inconclusive": "inconclusive"}


def evaluate_claims(experiment: str, results: list[dict], reps: int = 2000, seed: int = 0,
                    min_seeds: int = MIN_SEEDS) -> list[dict]:
    """One row per claim: the thesis's number(s), ours (IQM over seeds; the mean for a fraction of
    seeds, where an IQM of 0/1 outcomes would drop the seeds that differ) with a 95 %
    stratified-bootstrap interval, the seeds, and a verdict.

    ``verdict`` is "agrees" / "disagrees" / "inconclusive" (:func:`stats.verdict`), or "n/a"
    when an arm has no runs (or, for exp3's from-scratch claim, the transfer reached 0 %).
    With fewer than ``min_seeds`` seeds in an arm there is no interval and the verdict is
    "inconclusive"; ``note`` says why. A convergence claim where no seed of either arm
    converged is "not reached" (no number)."""
    _derived(results)
    rows = []
    for c in CLAIMS[experiment]:
        b = arm_values(results, c.b, c.metric)
        a = arm_values(results, c.a, c.metric) if c.a else None
        n = int(len(b)) if a is None else int(min(len(a), len(b)))
        row = {"claim": c.claim, "kind": c.kind, "metric": c.metric, "thesis": c.thesis,
               "thesis_text": c.thesis_text, "thesis_levels": c.thesis_levels, "level_unit": c.level_unit,
               "a": c.a, "b": c.b, "n_a": None if a is None else int(len(a)), "n": int(len(b)),
               "a_level": stats.AGGREGATES[c.aggregate](a) if a is not None and len(a) else math.nan,
               "b_level": stats.AGGREGATES[c.aggregate](b) if len(b) else math.nan,
               "ours": math.nan, "lo": math.nan, "hi": math.nan, "unit": "%" if c.kind == "change" else c.unit,
               "note": "", "verdict": "n/a"}
        if c.metric == "episodes_to_converge":
            conv = {arm: _converged(results, arm) for arm in (c.a, c.b)}
            row["converged"] = conv
        if n == 0:
            ran = all(any(r["arm"] == arm for r in results) for arm in (c.a, c.b) if arm)
            row["note"] = NO_VALUE.get(c.metric, "no value") if ran else "no runs"
        elif c.metric == "episodes_to_converge" and not any(k for k, _ in row["converged"].values()):
            row["note"] = "not reached"
            row["verdict"] = "inconclusive"
        else:
            fn = {"change": stats.relative_change, "diff": stats.difference}.get(c.kind)
            if fn is not None:
                point, lo, hi = fn(a, b, c.aggregate, reps=reps, rng=seed)
            else:
                point, lo, hi = stats.interval(b, c.aggregate, reps=reps, rng=seed)
            if n < min_seeds:
                lo = hi = math.nan
                row["note"] = f"{n} seed{'s' * (n != 1)}: no interval"
            row |= {"ours": point, "lo": lo, "hi": hi}
            row["verdict"] = VERDICT_WORDS[stats.verdict(c.thesis, point, lo, hi,
                                                         "value" if c.kind == "value" else "change")]
            if c.metric == "episodes_to_converge":
                (ka, na), (kb, nb) = row["converged"][c.a], row["converged"][c.b]
                if ka < na or kb < nb:
                    row["note"] = (row["note"] + "; " if row["note"] else "") + \
                        f"converged {ka}/{na} → {kb}/{nb} seeds, the rest counted at the budget"
        row["agrees"] = {"agrees": "yes", "disagrees": "no"}.get(row["verdict"], "inconclusive")
        rows.append(row)
    return rows


def arm_summary(results: list[dict]) -> list[dict]:
    """IQM of every scalar metric per arm (the data behind the tables)."""
    arms = sorted({r["arm"] for r in results})
    out = []
    for arm in arms:
        rs = [r for r in results if r["arm"] == arm]
        keys = sorted({k for r in rs for k, v in r.items() if isinstance(v, (int, float)) and k != "seed"})
        out.append({"arm": arm, "seeds": len(rs)} | {k: stats.iqm(arm_values(results, arm, k)) for k in keys})
    return out


def analyze(experiment: str, results: list[dict], out_dir: str | Path, profile: str = "",
            min_seeds: int = MIN_SEEDS) -> list[dict]:
    """Write ``summary.json`` (per-run metrics), ``arms.json``, ``claims.json`` (the claim
    rows) and ``tables.md``/``tables.csv`` into ``out_dir``; return the claim rows."""
    from slamnav.experiments import tables
    from slamnav.experiments.definitions import EXPERIMENTS, PROFILES
    out = Path(out_dir)
    rows = evaluate_claims(experiment, results, min_seeds=min_seeds)
    exp = EXPERIMENTS[experiment]
    window = PROFILES[profile].window if profile in PROFILES else 200
    write_text(out / "tables.md", tables.experiment_markdown(exp, rows, results, profile, window, min_seeds))
    write_text(out / "tables.csv", tables.claims_csv(rows))
    write_text(out / "summary.json", json.dumps(results, indent=1, default=float) + "\n")
    write_text(out / "arms.json", json.dumps(arm_summary(results), indent=1, default=float) + "\n")
    write_text(out / "claims.json", json.dumps(rows, indent=1, default=_jsonable) + "\n")
    return rows


def _jsonable(v):
    if isinstance(v, tuple):
        return list(v)
    return float(v)


def reanalyze(root: str | Path, profile: str, min_seeds: int = MIN_SEEDS) -> dict:
    """Re-make every experiment's tables under ``ROOT/PROFILE/EXPERIMENT`` from its stored
    ``summary.json`` alone (no run directories needed), the sim-to-real tables from
    ``ROOT/PROFILE/sim2real/summary.json`` (:mod:`slamnav.experiments.sim2real_tables`) and the
    cross-experiment ``ROOT/PROFILE/summary.md``; returns {experiment (or "sim2real"): claim rows}."""
    from slamnav.experiments import sim2real_tables, tables
    from slamnav.experiments.definitions import EXPERIMENTS
    from slamnav.experiments.sweep import sweep_dir
    per, rows_by = {}, {}
    for name, exp in EXPERIMENTS.items():
        d = sweep_dir(root, name, profile)
        if not (d / "summary.json").exists():
            continue
        results = json.loads((d / "summary.json").read_text())
        rows = analyze(name, results, d, profile, min_seeds)
        per[name] = (exp, rows, results)
        rows_by[name] = rows
    sim = sim2real_tables.reanalyze(root, profile)
    if not per and sim is None:
        raise FileNotFoundError(f"{root}: no {profile}/EXPERIMENT/summary.json")
    if sim is not None:
        rows_by["sim2real"] = sim[1]
    write_text(Path(root) / profile / "summary.md", tables.summary_markdown(profile, per, sim))
    write_text(Path(root) / profile / "tables.md", tables.all_tables_markdown(profile, per))
    return rows_by
