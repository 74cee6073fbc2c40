"""From per-run metrics to the thesis's claims: one row per claim with the thesis's number as
printed, ours with its 95 % interval, the seeds, the power, and a verdict under the
pre-registered rules of :mod:`slamnav.experiments.verdicts`.

Kinds of claim:

* **two-arm** — a relative change (``kind="change"``, e.g. "−35.1 % training steps") or a
  difference (``"diff"``, e.g. success 82 % → 97 %) of arm B against arm A; IQMs over seeds
  with stratified-bootstrap intervals (:mod:`slamnav.experiments.stats`), both arms resampled
  independently — or, for a ``paired`` claim (the same seed's policy before and after), the
  IQM of the per-seed differences with the seeds resampled as pairs. Each row states its
  power: the interval's half-width beside |T|.
* **equality** — the thesis says "almost the same": a difference with a ``margin`` fixed here.
* **level** — one arm's level against one thesis value (e.g. transfer success 34 %), with the
  interval's width.
* **fractions of seeds** (``aggregate="fraction"``: a tour completed, a run converged) — the
  count k of n seeds with its exact Clopper–Pearson interval; two arms' fractions are
  compared with Newcombe's interval.

**Censored quantities.** "Episodes to converge" and "episodes to reach a level" have no value
for a run that never got there within its budget. Rather than counting such a run at the
budget, a claim about them is the **fraction of seeds that got there by episode N** (N the
thesis's number scaled to our budget), with its exact interval; each arm's Kaplan–Meier
median (censored at the budget) is reported beside it.

**Bimodal outcomes.** A run learns the task or stands still, so an IQM can hide a split. Each
two-arm row carries the fraction of seeds that learned in each arm (exact intervals) and the
difference of those fractions; ``tables.md`` lists them per arm.

Episode counts are fractions of the run's budget, so a medium run's numbers are comparable in
kind with the thesis's 2000 episodes, though not in scale.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slamnav.atomic import write_text
from slamnav.experiments import sim2real_tables, stats, tables
from slamnav.experiments import verdicts as V
from slamnav.experiments.definitions import EXPERIMENTS, PROFILES
from slamnav.experiments.sweep import sweep_dir
from slamnav.experiments.verdicts import MIN_SEEDS

__all__ = ["CLAIMS", "Claim", "MIN_SEEDS", "THESIS_INCONSISTENCIES", "analyze", "arm_summary",
           "arm_values", "evaluate_claims", "reanalyze"]


@dataclass(frozen=True)
class Claim:
    """``kind``: "change" (relative change of ``metric`` from arm ``a`` to arm ``b``), "diff"
    (b − a) or "value" (arm ``b``'s level). ``thesis`` is the number the verdict uses, in the
    same form (a fraction for changes and ratios); ``thesis_text`` is how the thesis prints it
    and ``source`` where; ``also`` lists other numbers the thesis prints for the same quantity
    ((text, where), …). ``rule`` defaults to "level" for a value and "two-arm" otherwise;
    "equality" needs ``margin``. ``metric_a`` is arm A's metric where it differs (a transfer
    against the fine-tuning that starts from it). ``aggregate``: "iqm", "mean" or "fraction"
    (0/1 per seed, exact intervals)."""

    claim: str
    kind: str
    metric: str
    b: str
    thesis: float
    a: str | None = None
    unit: str = ""
    thesis_text: str = ""
    thesis_levels: tuple | None = None     # the thesis's (A, B) levels where it prints them
    level_unit: str = ""                   # how levels print: "" (a number), "ratio" (a %)
    aggregate: str = "iqm"
    rule: str = ""
    margin: float | None = None
    paired: bool = False
    metric_a: str | None = None
    source: str = ""
    also: tuple = ()
    analysis: str = ""                     # how a censored quantity is analysed

    @property
    def rule_(self) -> str:
        return self.rule or ("level" if self.kind == "value" else "two-arm")


#: exp1's "episodes to converge" as a fraction of seeds: converged by this share of the budget
#: (the thesis's 560 of 2000 episodes)
CONVERGE_BY = 560 / 2000
#: exp3's from-scratch run "reaches the transferred success after nearly 1300 of 2000 episodes"
REACH_BY = 1300 / 2000
#: "almost the same" success ratio (exp4): within ±10 percentage points, fixed before looking
SUCCESS_MARGIN = 0.10

CLAIMS = {
    "exp1": [
        Claim("episodes to converge, combined vs standard: seeds converged by 28 % of the budget",
              "diff", "converged_by", "combined", 1.0, "standard", "pp",
              "560 vs 1700 episodes", (0.0, 1.0), "ratio", aggregate="fraction", source="§7.1",
              also=(("≈ 850 episodes for the combined arm (Fig. 7.1's narrative: after ≈ 700 the crash "
                     "rate falls to < 4 % in ≈ 150 episodes)", "§7.1"),),
              analysis="censored: the fraction of seeds converged by episode 0.28 × budget (the thesis's 560 of "
                       "2000), exact intervals; the thesis's single runs are 1 (combined) and 0 (standard, "
                       "1700 episodes); Kaplan–Meier medians beside it"),
        Claim("failed episodes, combined vs standard", "change", "failed_episodes", "combined", -0.613,
              "standard", "%", "−61.3 %", source="§7.1, Fig. 7.2"),
    ],
    "exp2": [
        Claim("Env-1 r_exp: collision samples", "change", "collisions", "env1-exp-map", -0.396,
              "env1-exp", "%", "−39.6 %", (1189, 718), source="§7.2.1.1, Fig. 7.4a (1189 → 718)",
              also=(("−21.19 %", "ch. 8"),)),
        Claim("Env-1 r_exp: training steps", "change", "training_steps", "env1-exp-map", -0.351,
              "env1-exp", "%", "−35.1 %", (229558, 149011), source="§7.2.1.1, Fig. 7.4b (229 558 → 149 011)"),
        Claim("Env-1 r_exp: final mean batch Q, combined − standard", "diff", "final_mean_q", "env1-exp-map",
              38.4 - 8.6, "env1-exp", "", "8.6 → 38.4", (8.6, 38.4), source="§7.2.1.1, Fig. 7.3"),
        Claim("Env-1 r_exp: final training success ratio, combined − standard", "diff", "final_success_ratio",
              "env1-exp-map", 0.97 - 0.82, "env1-exp", "pp", "82 % → 97 %", (0.82, 0.97), "ratio",
              source="Table 7.1, episode 2000"),
        Claim("Env-1 r_diff: collision samples", "change", "collisions", "env1-diff-map", -0.2267, "env1-diff", "%",
              "−22.67 %", source="§7.2.1.2, Fig. 7.7a"),
        Claim("Env-1 r_diff: training steps", "change", "training_steps", "env1-diff-map", -0.174, "env1-diff", "%",
              "−17.4 %", source="§7.2.1.2"),
        Claim("Env-1 r_diff: final training success ratio, combined − standard", "diff", "final_success_ratio",
              "env1-diff-map", 0.97 - 0.74, "env1-diff", "pp", "74 % → 97 %", (0.74, 0.97), "ratio",
              source="Table 7.2, episode 2000"),
        Claim("Env-2 r_exp: collision samples", "change", "collisions", "env2-exp-map", -0.158, "env2-exp", "%",
              "−15.8 %", source="§7.2.1.3, Fig. 7.8a", also=(("−15.9 %", "ch. 8"),)),
        Claim("Env-2 r_exp: training steps", "change", "training_steps", "env2-exp-map", 171463 / 249648 - 1,
              "env2-exp", "%", "249 648 → 171 463 steps", (249648, 171463),
              source="§7.2.1.3 (the step counts; the change is computed from them)",
              also=(("−23.8 %", "abstract"),)),
        Claim("Env-2 r_exp: final training success ratio, combined − standard", "diff", "final_success_ratio",
              "env2-exp-map", 0.88 - 0.78, "env2-exp", "pp", "78 % → 88 %", (0.78, 0.88), "ratio",
              source="Table 7.3, episode 2000"),
        Claim("Env-1 r_exp evaluation: success ratio, combined − standard", "diff", "eval_success_ratio",
              "env1-exp-map", 0.96 - 0.82, "env1-exp", "pp", "82 % → 96 %", (0.82, 0.96), "ratio",
              source="Table 7.4"),
        Claim("Env-1 r_exp evaluation: actions to reach a target", "change", "eval_actions_mean", "env1-exp-map",
              -0.267, "env1-exp", "%", "−26.7 %", (71.7, 52.86), source="§7.2.2.1",
              also=(("−35.3 %", "ch. 8"), ("−26.3 %", "computed from Table 7.4's 71.7 → 52.86"))),
    ],
    "exp3": [
        Claim("transfer Env-1 → Env-2, fixed start: success ratio", "value", "eval_env2_success_ratio",
              "env1-fixed", 0.34, unit="ratio", thesis_text="34 %", source="§7.3"),
        Claim("transfer Env-1 → Env-2, random start: success ratio", "value", "eval_env2_success_ratio",
              "env1-random", 0.74, unit="ratio", thesis_text="74 %", source="§7.3"),
        Claim("transfer to Env-2, random − fixed start: success ratio", "diff", "eval_env2_success_ratio",
              "env1-random", 0.74 - 0.34, "env1-fixed", "pp", "34 % → 74 %", (0.34, 0.74), "ratio",
              source="§7.3"),
        Claim("after fine-tuning on Env-2: success ratio", "value", "eval_success_ratio", "env2-finetune", 0.89,
              unit="ratio", thesis_text="89 %", source="§7.3, Fig. 7.12"),
        Claim("Env-2, fine-tuned − transferred (same seed): success ratio", "diff", "eval_success_ratio",
              "env2-finetune", 0.89 - 0.74, "env1-random", "pp", "74 % → 89 %", (0.74, 0.89), "ratio",
              paired=True, metric_a="eval_env2_success_ratio", source="§7.3"),
        Claim("Env-2 from scratch: seeds reaching the transferred success by 65 % of the budget", "value",
              "scratch_reached", "env2-scratch", 1.0, unit="ratio", aggregate="fraction",
              thesis_text="after ≈ 1300 of 2000 episodes", source="§7.3, Table 7.3",
              analysis="censored: the fraction of seeds whose success window reached their own transfer's "
                       "success by episode 0.65 × budget (the thesis's 1300 of 2000; its one run did: 1), exact "
                       "interval; the Kaplan–Meier median beside it"),
        Claim("waypoint tour completed (fraction of seeds), combined", "value", "tour_completed", "env1-random",
              1.0, unit="ratio", aggregate="fraction", thesis_text="completed", source="§7.3, Fig. 7.13a"),
        Claim("waypoint tour completed (fraction of seeds), standard", "value", "tour_completed",
              "env1-random-standard", 0.0, unit="ratio", aggregate="fraction", thesis_text="not completed",
              source="§7.3, Fig. 7.13b"),
        Claim("waypoint tour completed, combined − standard", "diff", "tour_completed", "env1-random", 1.0,
              "env1-random-standard", "pp", "not completed → completed", (0.0, 1.0), "ratio",
              aggregate="fraction", source="§7.3, Fig. 7.13"),
    ],
    "exp4": [
        Claim("collision samples, parameter vs OU noise", "change", "collisions", "param", -0.3203, "ou", "%",
              "−32.03 %", source="§7.4.1, Fig. 7.15"),
        Claim("final training success ratio, parameter − OU noise (almost the same)", "diff",
              "final_success_ratio", "param", 0.98 - 0.97, "ou", "pp", "97 % → 98 %", (0.97, 0.98), "ratio",
              rule="equality", margin=SUCCESS_MARGIN, source="§7.4.1, Table 7.5, episode 2000"),
    ],
}

#: Where the thesis prints two or more numbers for one quantity: (quantity, [(printed, where)],
#: which one our claim compares). results/README.md and the book list these.
THESIS_INCONSISTENCIES = [
    (c.claim, [(c.thesis_text, c.source), *c.also], c.thesis_text)
    for cs in CLAIMS.values() for c in cs if c.also
]

#: why a metric has no value in a run that exists
NO_VALUE = {"eval_actions_mean": "no evaluation target reached"}


def _derived(results: list[dict]) -> None:
    """Metrics that need the run's budget or another arm (added in place):
    ``converge_frac``; ``converged_by`` (1 when the run converged by episode
    :data:`CONVERGE_BY` × its budget); env2-scratch's ``scratch_to_transfer_frac`` (the share
    of its budget at whose success window it first reached the same seed's transfer success;
    censored at 1.0 when never, and absent when that transfer reached 0 %: every window
    "reaches" 0 %) and ``scratch_reached`` (1 when it did so by :data:`REACH_BY`)."""
    by = {(r["arm"], r["seed"]): r for r in results}
    for r in results:
        budget = max(r["episodes"], 1)
        r["converge_frac"] = r["episodes_to_converge"] / budget
        r["converged_by"] = float(bool(r.get("converged")) and r["episodes_to_converge"] <= CONVERGE_BY * budget)
        if "tour_completed" in r:
            r["tour_completed"] = float(r["tour_completed"])
    for r in results:
        if r["arm"] == "env2-scratch":
            r.pop("scratch_to_transfer_frac", None)
            r.pop("scratch_reached", None)
            r.pop("scratch_hit", None)
            src = by.get(("env1-random", r["seed"]))
            target = src.get("eval_env2_success_ratio") if src else None
            blocks = r.get("success_ratio_blocks", [])
            if target is not None and target > 0 and blocks:
                hit = [k for k, v in enumerate(blocks) if v >= target]
                r["scratch_hit"] = bool(hit)
                r["scratch_to_transfer_frac"] = (hit[0] + 1) / len(blocks) if hit else 1.0
                r["scratch_reached"] = float(bool(hit) and r["scratch_to_transfer_frac"] <= REACH_BY + 1e-9)


def _ok(v) -> bool:
    return v is not None and not (isinstance(v, float) and math.isnan(v))


def arm_values(results, arm, metric) -> np.ndarray:
    vals = [r.get(metric) for r in results if r["arm"] == arm]
    return np.array([v for v in vals if _ok(v)], float)


def _by_seed(results, arm, metric) -> dict:
    return {r["seed"]: float(r[metric]) for r in results if r["arm"] == arm and _ok(r.get(metric))}


def _km(results, arm, time_key, event_key) -> float | None:
    rs = [r for r in results if r["arm"] == arm and _ok(r.get(time_key))]
    if not rs:
        return None
    return V.kaplan_meier_median([r[time_key] for r in rs], [bool(r.get(event_key)) for r in rs])


def _base_row(c: Claim) -> dict:
    return {"claim": c.claim, "kind": c.kind, "rule": c.rule_, "metric": c.metric, "metric_a": c.metric_a,
            "thesis": c.thesis, "thesis_text": c.thesis_text, "thesis_source": c.source,
            "thesis_also": [list(x) for x in c.also], "thesis_levels": c.thesis_levels,
            "level_unit": c.level_unit, "margin": c.margin, "paired": c.paired, "aggregate": c.aggregate,
            "analysis": c.analysis, "a": c.a, "b": c.b,
            "unit": "%" if c.kind == "change" else c.unit}


def evaluate_claims(experiment: str, results: list[dict], reps: int = 2000, seed: int = 0,
                    min_seeds: int = MIN_SEEDS) -> list[dict]:
    """One row per claim of ``experiment`` (module docstring). ``verdict`` is a word of
    :data:`verdicts.WORDS`, computed by :func:`verdicts.verdict_of` from the row's own
    ``thesis``, ``lo``, ``hi`` and ``margin``; "n/a" when an arm has no value. Below
    ``min_seeds`` seeds in an arm there is no interval (``note`` says so) and the verdict is
    "inconclusive". ``half_width`` (two-arm and equality rows) is the power statement: the
    interval's half-width, beside ``abs(thesis)``; ``width`` (level rows) the interval's width."""
    _derived(results)
    learned = tables.learned_fractions(EXPERIMENTS[experiment], results)
    rows = []
    for c in CLAIMS[experiment]:
        ma = c.metric_a or c.metric
        if c.paired:
            da, db = _by_seed(results, c.a, ma), _by_seed(results, c.b, c.metric)
            common = sorted(set(da) & set(db))
            a = np.array([da[s] for s in common])
            b = np.array([db[s] for s in common])
        else:
            b = arm_values(results, c.b, c.metric)
            a = arm_values(results, c.a, ma) if c.a else None
        n = int(len(b)) if a is None else int(min(len(a), len(b)))
        agg = "mean" if c.aggregate == "fraction" else c.aggregate
        row = _base_row(c) | {
            "n_a": None if a is None else int(len(a)), "n": int(len(b)),
            "a_level": stats.AGGREGATES[agg](a) if a is not None and len(a) else math.nan,
            "b_level": stats.AGGREGATES[agg](b) if len(b) else math.nan,
            "ours": math.nan, "lo": math.nan, "hi": math.nan, "note": "", "verdict": "n/a"}
        if c.aggregate == "fraction":
            row["k_a"] = None if a is None else int(a.sum())
            row["k_b"] = int(b.sum())
        if n == 0:
            ran = all(any(r["arm"] == arm for r in results) for arm in (c.a, c.b) if arm)
            row["note"] = NO_VALUE.get(c.metric, "no value") if ran else "no runs"
        else:
            if c.aggregate == "fraction":
                if a is None:
                    point = row["k_b"] / len(b)
                    lo, hi = V.clopper_pearson(row["k_b"], len(b))
                else:
                    point, lo, hi = V.newcombe(row["k_a"], len(a), row["k_b"], len(b))
            elif c.paired:
                point, lo, hi = stats.interval(b - a, c.aggregate, reps=reps, rng=seed)
            elif c.kind == "value":
                point, lo, hi = stats.interval(b, c.aggregate, reps=reps, rng=seed)
            else:
                fn = stats.relative_change if c.kind == "change" else stats.difference
                point, lo, hi = fn(a, b, c.aggregate, reps=reps, rng=seed)
            if n < min_seeds:
                lo = hi = math.nan
                row["note"] = f"{n} seed{'s' * (n != 1)}: no interval"
            row |= {"ours": point, "lo": lo, "hi": hi}
            row["verdict"] = V.verdict_of(row | {"verdict": None})
        if row["rule"] == "level":
            row["width"] = row["hi"] - row["lo"]
        else:
            row["half_width"] = V.half_width(row["lo"], row["hi"])
        if c.metric == "converged_by":
            row["km_median"] = {arm: _km(results, arm, "converge_frac", "converged") for arm in (c.a, c.b)}
            row["converged"] = {arm: [int(sum(bool(r.get("converged")) for r in results if r["arm"] == arm)),
                                      int(sum(r["arm"] == arm for r in results))] for arm in (c.a, c.b)}
        if c.metric == "scratch_reached":
            row["km_median"] = {c.b: _km(results, c.b, "scratch_to_transfer_frac", "scratch_hit")}
        if row["rule"] in ("two-arm", "equality") and not c.paired:
            la, lb = learned.get(c.a), learned.get(c.b)
            if la and lb:
                row["learned"] = {c.a: list(la), c.b: list(lb)}
                row["learned_diff"] = list(V.newcombe(la[0], la[1], lb[0], lb[1]))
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
