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


CLAIMS = {
    "exp1": [
        Claim("episodes to converge (fraction of budget), combined vs standard", "change", "converge_frac",
              "combined", 560 / 1700 - 1, "standard", "%", "1700 → 560 episodes"),
        Claim("failed episodes, combined vs standard", "change", "failed_episodes", "combined", -0.613,
              "standard", "%"),
    ],
    "exp2": [
        Claim("Env-1 r_exp: collision samples", "change", "collisions", "env1-exp-map", 718 / 1189 - 1,
              "env1-exp", "%", "1189 → 718"),
        Claim("Env-1 r_exp: training steps", "change", "training_steps", "env1-exp-map", 149011 / 229558 - 1,
              "env1-exp", "%", "229 558 → 149 011"),
        Claim("Env-1 r_exp: final mean batch Q, combined − standard", "diff", "final_mean_q", "env1-exp-map",
              38.4 - 8.6, "env1-exp", "", "8.6 → 38.4"),
        Claim("Env-1 r_exp: final training success ratio, combined − standard", "diff", "final_success_ratio",
              "env1-exp-map", 0.97 - 0.82, "env1-exp", "pp", "82 % → 97 %"),
        Claim("Env-1 r_diff: collision samples", "change", "collisions", "env1-diff-map", -0.2267, "env1-diff", "%"),
        Claim("Env-1 r_diff: training steps", "change", "training_steps", "env1-diff-map", -0.174, "env1-diff", "%"),
        Claim("Env-1 r_diff: final training success ratio, combined − standard", "diff", "final_success_ratio",
              "env1-diff-map", 0.97 - 0.74, "env1-diff", "pp", "74 % → 97 %"),
        Claim("Env-2 r_exp: collision samples", "change", "collisions", "env2-exp-map", -0.158, "env2-exp", "%"),
        Claim("Env-2 r_exp: training steps", "change", "training_steps", "env2-exp-map", 171463 / 249648 - 1,
              "env2-exp", "%", "249 648 → 171 463"),
        Claim("Env-2 r_exp: final training success ratio, combined − standard", "diff", "final_success_ratio",
              "env2-exp-map", 0.88 - 0.78, "env2-exp", "pp", "78 % → 88 %"),
        Claim("Env-1 r_exp evaluation: success ratio, combined − standard", "diff", "eval_success_ratio",
              "env1-exp-map", 0.96 - 0.82, "env1-exp", "pp", "82 % → 96 %"),
        Claim("Env-1 r_exp evaluation: actions to reach a target", "change", "eval_actions_mean", "env1-exp-map",
              52.86 / 71.7 - 1, "env1-exp", "%", "71.7 → 52.86"),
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
              1.0, unit="ratio"),
        Claim("waypoint tour completed (fraction of seeds), standard", "value", "tour_completed",
              "env1-random-standard", 0.0, unit="ratio"),
    ],
    "exp4": [
        Claim("collision samples, parameter vs OU noise", "change", "collisions", "param", -0.3203, "ou", "%"),
        Claim("final training success ratio, parameter − OU noise", "diff", "final_success_ratio", "param",
              0.98 - 0.97, "ou", "pp", "97 % → 98 %"),
    ],
}


def _derived(results: list[dict]) -> None:
    """Metrics that need the run's budget or another arm (added in place)."""
    by = {(r["arm"], r["seed"]): r for r in results}
    for r in results:
        r["converge_frac"] = r["episodes_to_converge"] / max(r["episodes"], 1)
        if "tour_completed" in r:
            r["tour_completed"] = float(r["tour_completed"])
    for r in results:
        if r["arm"] == "env2-scratch":
            src = by.get(("env1-random", r["seed"]))
            target = src.get("eval_env2_success_ratio") if src else None
            blocks = r.get("success_ratio_blocks", [])
            if target is not None and blocks:
                hit = [k for k, v in enumerate(blocks) if v >= target]
                n_blocks = len(blocks)
                r["scratch_to_transfer_frac"] = (hit[0] + 1) / n_blocks if hit else 1.0


def arm_values(results, arm, metric) -> np.ndarray:
    vals = [r.get(metric) for r in results if r["arm"] == arm]
    return np.array([v for v in vals if v is not None and not (isinstance(v, float) and math.isnan(v))], float)


def evaluate_claims(experiment: str, results: list[dict], reps: int = 2000, seed: int = 0) -> list[dict]:
    _derived(results)
    rows = []
    for c in CLAIMS[experiment]:
        b = arm_values(results, c.b, c.metric)
        a = arm_values(results, c.a, c.metric) if c.a else None
        if c.kind == "change":
            point, lo, hi = stats.relative_change(a, b, "iqm", reps=reps, rng=seed) if len(a) and len(b) else (math.nan,) * 3
            agrees = stats.verdict(c.thesis, point, lo, hi, "change")
            unit = "%"
        elif c.kind == "diff":
            point, lo, hi = stats.difference(a, b, "iqm", reps=reps, rng=seed) if len(a) and len(b) else (math.nan,) * 3
            agrees = stats.verdict(c.thesis, point, lo, hi, "change")
            unit = c.unit
        else:
            point, lo, hi = stats.interval(b, "iqm", reps=reps, rng=seed) if len(b) else (math.nan,) * 3
            agrees = stats.verdict(c.thesis, point, lo, hi, "value")
            unit = c.unit
        rows.append({"claim": c.claim, "thesis": c.thesis, "thesis_text": c.thesis_text, "ours": point,
                     "lo": lo, "hi": hi, "n": int(len(b)), "agrees": agrees, "unit": unit})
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


def analyze(experiment: str, results: list[dict], out_dir: str | Path, profile: str = "") -> list[dict]:
    """Write ``summary.json`` (per-run metrics), ``arms.json`` and ``tables.md``/``tables.csv``
    into ``out_dir``; return the claim rows."""
    from slamnav.experiments.definitions import EXPERIMENTS
    out = Path(out_dir)
    rows = evaluate_claims(experiment, results)
    md, csv = stats.comparison_table(rows)
    exp = EXPERIMENTS[experiment]
    head = (f"# {exp.name}: {exp.title} (thesis {exp.section})\n\nProfile `{profile}`, "
            f"{len({r['seed'] for r in results})} seeds per arm. IQM over seeds, 95 % stratified-bootstrap "
            "intervals. *agrees?*: yes = our interval excludes 0 on the thesis's side (changes) or contains "
            "the thesis's value (levels); inconclusive = our interval contains 0.\n\n")
    write_text(out / "tables.md", head + md)
    write_text(out / "tables.csv", csv)
    write_text(out / "summary.json", json.dumps(results, indent=1, default=float) + "\n")
    write_text(out / "arms.json", json.dumps(arm_summary(results), indent=1, default=float) + "\n")
    return rows
