"""The tables of the sim-to-real sweep (thesis §7.5), made by code from
``ROOT/PROFILE/sim2real/summary.json`` (:mod:`slamnav.experiments.sim2real_sweep`).

What is measured: against slamnav's reality-gap simulator (:class:`~slamnav.sim2real.RealNavEnv`:
a heavier, bigger, lagging, slipping robot with a YDLIDAR-X4-like scanner), not hardware.

§7.5's claims are qualitative (Figs. 7.16–7.18 show trajectories, no numbers); each becomes a
row under the pre-registered rules of :mod:`slamnav.experiments.verdicts`. Every quantity is
measured on the same seed's policy twice (in simulation and on the gap robot, or before and
after the iterations), so every claim is **paired per seed**: the IQM of the per-seed
differences (or ratios − 1), its interval from resampling the seeds as pairs.

(a) *direct transfer works without tuning*: π_0's success on the gap robot minus its success in
    simulation (same targets): an equality claim with a margin of ±:data:`MARGIN` (ours: the
    thesis gives none) — ``equivalent`` / ``differs`` / ``inconclusive``;
(b1) *the iterations bring the real trajectories closer to the simulated ones*: the relative
    change of the mismatch between π_M on the gap robot and π_0 in simulation (the trajectory
    "learned on the virtual environment", ``mismatch_reference``) from before the first
    iteration to after the last: a direction claim (lower) — ``reproduced`` / ``opposite`` /
    ``inconclusive``;
(b2) the same for π_M on the gap robot against π_M in simulation (``mismatch``);
(b3) *and do not lose success*: real success after M iterations minus before, an equality
    claim with the same margin as (a);
(b4) *the difference model captures the mismatch* (Fig. 7.17): the held-out one-step error of
    s′_sim + d(s, a) against that of s′_sim alone, last iteration: a direction claim (lower).

Below :data:`~slamnav.experiments.verdicts.MIN_SEEDS` seeds there is no interval and every
verdict is inconclusive.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from slamnav.atomic import write_text
from slamnav.experiments import stats
from slamnav.experiments import verdicts as V
from slamnav.experiments.definitions import SIM2REAL_ITERATIONS as ITERATIONS
from slamnav.experiments.definitions import SIM2REAL_SOURCE as SOURCE
from slamnav.experiments.sweep import sweep_dir
from slamnav.experiments.tablefmt import QUICK_NOTE, fmt
from slamnav.experiments.verdicts import MIN_SEEDS

#: the loss of success ratio that still counts as "works" / "does not lose success" (10 pp)
MARGIN = 0.10

HONESTY = ("> **\"Real\" is a second simulator, not hardware.** The gap robot is slamnav's reality-gap "
           "simulator (bigger, 6× heavier, lagging, slipping, biased, with an X4-like lidar); the thesis "
           "used a Clearpath Jackal. These numbers say how Algorithm 9 behaves against a known gap, "
           "nothing about a physical robot.\n\n")


def _vals(rows, key) -> np.ndarray:
    v = [r.get(key) for r in rows]
    return np.array([x for x in v if x is not None and not (isinstance(x, float) and math.isnan(x))], float)


def iterations_of(rows) -> int:
    return min((r["iterations"] for r in rows), default=0)


def _pairs(rows, ka, kb) -> tuple[np.ndarray, np.ndarray]:
    """Per seed (a, b) where the seed has both values."""
    ok = [r for r in rows if all(r.get(k) is not None and not (isinstance(r[k], float) and math.isnan(r[k]))
                                 for k in (ka, kb))]
    return np.array([r[ka] for r in ok], float), np.array([r[kb] for r in ok], float)


def evaluate_claims(rows: list[dict], reps: int = 2000, seed: int = 0, min_seeds: int = MIN_SEEDS) -> list[dict]:
    """One row per claim (see the module docstring): ``a``/``b`` the two levels (IQM), ``ours``
    the IQM of the per-seed differences or relative changes with ``lo``/``hi``, ``n`` seeds,
    ``rule`` and ``thesis`` (the sign of the direction; 0 for an equality, with ``margin``),
    ``verdict`` (:func:`verdicts.verdict_of` of the row)."""
    m = iterations_of(rows)
    eq = {"rule": "equality", "thesis": 0.0, "margin": MARGIN}
    lower = {"rule": "direction", "thesis": -1.0, "margin": None}
    specs = [
        ("(a) direct transfer works without tuning: success on the gap robot − in simulation (π_0)",
         "diff", "sim_success_0", "real_success_0", eq, f"equivalent within ±{100 * MARGIN:.0f} pp"),
        (f"(b1) iterations bring the real trajectory closer to the one learned in simulation: mismatch "
         f"π_i real vs π_0 sim, iteration {m} vs 0", "change", "mismatch_reference_0", f"mismatch_reference_{m}",
         lower, "lower"),
        (f"(b2) … and closer to the policy's own simulated trajectory: mismatch π_i real vs π_i sim, "
         f"iteration {m} vs 0", "change", "mismatch_0", f"mismatch_{m}", lower, "lower"),
        (f"(b3) iterations do not lose success on the gap robot: iteration {m} − 0",
         "diff", "real_success_0", f"real_success_{m}", eq, f"equivalent within ±{100 * MARGIN:.0f} pp"),
        (f"(b4) the difference model captures the gap: held-out one-step MSE, s′_sim + d vs s′_sim "
         f"(iteration {m})", "change", f"val_mse_sim_{m}", f"val_mse_corrected_{m}", lower, "lower"),
    ]
    out = []
    for claim, kind, ka, kb, rule, rule_text in specs:
        a, b = _pairs(rows, ka, kb)
        n = int(len(a))
        row = {"claim": claim, "kind": kind, "a_key": ka, "b_key": kb, "n": n, "paired": True, **rule,
               "rule_text": rule_text, "a": stats.iqm(a) if n else math.nan, "b": stats.iqm(b) if n else math.nan,
               "ours": math.nan, "lo": math.nan, "hi": math.nan, "note": "", "verdict": "n/a"}
        if not rows:
            row["note"] = "no seeds"
        elif m == 0 and not claim.startswith("(a)"):
            row["note"] = "no iterations"
        elif n == 0:
            row["note"] = "no value"
        elif kind == "change" and not np.all(a > 0):
            row["note"] = "a zero baseline: no relative change"
        else:
            per_seed = b - a if kind == "diff" else b / a - 1
            point, lo, hi = stats.interval(per_seed, "iqm", reps=reps, rng=seed)
            if n < min_seeds:
                lo = hi = math.nan
                row["note"] = f"{n} seed{'s' * (n != 1)}: no interval"
            row |= {"ours": point, "lo": lo, "hi": hi}
            row["verdict"] = V.verdict_of(row | {"verdict": None})
        row["half_width"] = V.half_width(row["lo"], row["hi"])
        out.append(row)
    return out


def _ci(p, lo, hi, unit) -> str:
    if math.isnan(p):
        return "n/a"
    return fmt(p, unit) if math.isnan(lo) else f"{fmt(p, unit)} [{fmt(lo, unit)}, {fmt(hi, unit)}]"


def _num(v, unit="") -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "—"
    return fmt(v, unit) if unit else f"{v:.3f}"


#: the per-iteration quantities of the tables: (key prefix, title, unit)
QUANTITIES = [("sim_success", "success in simulation", "ratio"),
              ("real_success", "success on the gap robot", "ratio"),
              ("mismatch_reference", "mismatch π_i real vs π_0 sim (m)", ""),
              ("mismatch", "mismatch π_i real vs π_i sim (m)", ""),
              ("val_mse_sim", "held-out one-step MSE, s′_sim", ""),
              ("val_mse_corrected", "held-out one-step MSE, s′_sim + d", "")]


def verdict_text(claims: list[dict]) -> str:
    counts = {w: c for w in V.WORDS if (c := sum(r["verdict"] == w for r in claims))}
    text = f"Of {len(claims)} claims: " + ", ".join(f"{c} {w}" for w, c in counts.items()) + "."
    for w in counts:
        names = [r["claim"].split(":")[0] for r in claims if r["verdict"] == w]
        text += f" *{w}*: {', '.join(names)}."
    if any(r["note"].endswith("no interval") for r in claims):
        text += (f" Below {MIN_SEEDS} seeds no interval is computed: *inconclusive* there means *not measured "
                 "well enough*.")
    return text + " Against a reality-gap simulator, not hardware.\n"


def markdown(rows: list[dict], claims: list[dict], profile: str) -> str:
    m = iterations_of(rows)
    seeds = [r["seed"] for r in rows]
    md = [f"# sim2real: direct transfer and the difference model (thesis §6.3.1, Algorithm 9, §7.5)\n",
          (QUICK_NOTE if profile in ("quick", "tiny") else "") + HONESTY.rstrip("\n") + "\n",
          f"Profile `{profile}`, seeds {', '.join(map(str, seeds)) or 'none'}; policy: {SOURCE[0]} "
          f"`{SOURCE[1]}` (r_exp + map term, Env-1), seed K for seed K, run on the true pose in both simulators; "
          f"M = {m if rows else ITERATIONS} iterations. Ours: IQM over seeds; 95 % stratified-bootstrap intervals "
          f"from {MIN_SEEDS} seeds up, every claim paired per seed (the IQM of the per-seed differences). The thesis gives no numbers for §7.5 (trajectory figures only), so each "
          "claim is a rule stated in the table.\n",
          "## Verdict\n", verdict_text(claims),
          "## Claims\n",
          "| claim | A → B (IQM) | ours (paired) | 95 % CI | rule | seeds | verdict |",
          "|---|---|---|---|---|---|---|"]
    for r in claims:
        unit = "pp" if r["kind"] == "diff" else "%"
        lu = "ratio" if r["kind"] == "diff" else ""
        ci = r["note"] if math.isnan(r["lo"]) else f"[{fmt(r['lo'], unit)}, {fmt(r['hi'], unit)}]"
        md.append(f"| {r['claim']} | {_num(r['a'], lu)} → {_num(r['b'], lu)} | {fmt(r['ours'], unit)} | "
                  f"{ci or '—'} | {r['rule_text']} | {r['n']} | {r['verdict']} |")
    md += ["", "## Per iteration: IQM over seeds [95 % CI]\n",
           "| quantity | " + " | ".join(f"iteration {k}" + (" (direct transfer)" if k == 0 else "")
                                       for k in range(m + 1)) + " |",
           "|---|" + "---|" * (m + 1)]
    for key, title, unit in QUANTITIES:
        cells = []
        for k in range(m + 1):
            v = _vals(rows, f"{key}_{k}")
            if not len(v):
                cells.append("—")
                continue
            p, lo, hi = stats.interval(v, "iqm", reps=2000, rng=0)
            if len(v) < MIN_SEEDS:
                lo = hi = math.nan
            cells.append(_ci(p, lo, hi, unit) if unit else
                         (f"{p:.4g}" if math.isnan(lo) else f"{p:.4g} [{lo:.4g}, {hi:.4g}]"))
        md.append(f"| {title} | " + " | ".join(cells) + " |")
    md += ["", "## Per seed: iteration 0 (direct transfer) → 1 → … → M\n",
           "| seed | " + " | ".join(t for _, t, _ in QUANTITIES[:4]) + " | held-out MSE reduction by d | wall time |",
           "|---|" + "---|" * 6]
    for r in rows:
        cells = [" → ".join(_num(r.get(f"{key}_{k}"), u) for k in range(m + 1)) for key, _, u in QUANTITIES[:4]]
        cells.append(" → ".join(_num(r.get(f"reduction_{k}"), "ratio") for k in range(1, m + 1)) or "—")
        wall = "—" if r.get("wall_s") is None else f"{r['wall_s'] / 60:.1f} min"
        md.append(f"| {r['seed']} | " + " | ".join(cells) + f" | {wall} |")
    return "\n".join(md) + "\n"


def analyze(rows: list[dict], out_dir, profile: str) -> list[dict]:
    """``tables.md`` and ``claims.json`` in ``out_dir`` from the per-seed rows; returns the claims."""
    out = Path(out_dir)
    claims = evaluate_claims(rows)
    write_text(out / "tables.md", markdown(rows, claims, profile))
    write_text(out / "claims.json", json.dumps(claims, indent=1, default=float) + "\n")
    return claims


def reanalyze(root, profile: str) -> tuple[list[dict], list[dict]] | None:
    """Re-make the tables from ``ROOT/PROFILE/sim2real/summary.json`` alone; (rows, claims), or
    None when there is no summary."""
    d = sweep_dir(root, "sim2real", profile)
    if not (d / "summary.json").exists():
        return None
    rows = json.loads((d / "summary.json").read_text())
    return rows, analyze(rows, d, profile)


def summary_section(rows: list[dict], claims: list[dict]) -> str:
    """The sim2real section of ``ROOT/PROFILE/summary.md``."""
    return (f"## sim2real: direct transfer and the difference model (§7.5)\n\n"
            f"{len(rows)} seeds ([tables](sim2real/tables.md)). {verdict_text(claims)}")
