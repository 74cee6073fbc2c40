"""The published tables: thesis vs ours per claim, the per-200-episode success tables
(Tables 7.1–7.3, 7.5), a plain-language verdict per experiment, and the cross-experiment
``summary.md``. Everything here is text made from the claim rows of
:mod:`slamnav.experiments.analysis` and the sweep's ``summary.json``: nothing is typed in by
hand except the thesis's own numbers.

Conventions of every table:

* levels and changes sit in separate columns: "thesis: A → B" are the two arms' levels where
  the thesis gives them, "thesis: change" the number the claim is about (a relative change in
  %, a difference in percentage points, or "—" for a claim about one level);
* "n/a" when an arm has no runs; "not reached" when no run converged; "N seeds: no interval"
  below :data:`analysis.MIN_SEEDS` seeds;
* the verdict: *agrees* (our interval excludes 0 on the thesis's side, or contains the
  thesis's level), *disagrees* (it excludes 0 on the other side, or misses the level),
  *inconclusive* (it contains 0, or there is no interval), *n/a* (nothing to compare).
"""

from __future__ import annotations

import math

import numpy as np

from slamnav.experiments import stats

#: The thesis's success ratio per 200 training episodes: {table: (arm A, arm B, {episode: (A, B)})}
THESIS_WINDOWS = {
    "exp2": {
        "Table 7.1 (Env-1, r_exp)": ("env1-exp", "env1-exp-map", {
            200: (.03, .015), 400: (.13, .215), 600: (.45, .45), 800: (.40, .62), 1000: (.46, .65),
            1200: (.68, .78), 1400: (.79, .82), 1600: (.845, .94), 1800: (.84, .95), 2000: (.82, .97)}),
        "Table 7.2 (Env-1, r_diff)": ("env1-diff", "env1-diff-map", {
            200: (.19, .02), 400: (.305, .22), 600: (.24, .25), 800: (.35, .485), 1000: (.385, .585),
            1200: (.61, .765), 1400: (.68, .855), 1600: (.595, .87), 1800: (.70, .955), 2000: (.74, .97)}),
        "Table 7.3 (Env-2, r_exp)": ("env2-exp", "env2-exp-map", {
            200: (.035, .035), 400: (.13, .115), 600: (.45, .285), 800: (.40, .54), 1000: (.455, .585),
            1200: (.56, .68), 1400: (.59, .79), 1600: (.65, .845), 1800: (.76, .88), 2000: (.78, .88)}),
    },
    # Table 7.5 lists (parameter, action); A is the action (OU) arm. Its action column is Table 7.1's
    # r_exp + map column: the same configuration.
    "exp4": {"Table 7.5 (OU vs parameter noise)": ("ou", "param", {
        200: (.015, .14), 400: (.215, .56), 600: (.45, .725), 800: (.62, .77), 1000: (.65, .785),
        1200: (.78, .86), 1400: (.82, .86), 1600: (.94, .925), 1800: (.95, .955), 2000: (.97, .98)})},
}

QUICK_NOTE = ("> **Pipeline check, not the thesis's scale.** Quick-profile runs are a few dozen short "
              "episodes on small networks: they show that every experiment runs end to end and that "
              "these tables are produced, and say nothing about the thesis's claims.\n\n")


def _nan(v) -> bool:
    return v is None or (isinstance(v, float) and math.isnan(v))


def fmt(v, unit: str) -> str:
    """A number as the tables print it: "%" a relative change, "pp" percentage points,
    "ratio" a level in %, "" a plain number."""
    if _nan(v):
        return "—"
    if unit == "%":
        return f"{100 * v:+.1f} %"
    if unit == "ratio":
        return f"{100 * v:.0f} %"
    if unit == "pp":
        return f"{100 * v:+.1f} pp"
    return f"{v:,.0f}".replace(",", " ") if abs(v) >= 1000 else f"{v:.3g}"


def _levels(a, b, unit: str) -> str:
    if _nan(a) and _nan(b):
        return "—"
    return f"{fmt(a, unit)} → {fmt(b, unit)}" if not _nan(a) else fmt(b, unit)


def claim_cells(r: dict) -> list[str]:
    """The cells of one claim row: claim | thesis: A → B | thesis: change | ours: A → B |
    ours: change | 95 % CI | seeds | verdict."""
    lu = r.get("level_unit", "")
    value = r["kind"] == "value"
    tl = r.get("thesis_levels")
    if value:
        thesis_levels = r.get("thesis_text") or fmt(r["thesis"], r["unit"])
        thesis_change = "—"
        ours_levels = fmt(r["ours"], r["unit"])
        ours_change = "—"
    else:
        thesis_levels = _levels(tl[0], tl[1], lu) if tl else "—"
        thesis_change = fmt(r["thesis"], r["unit"])
        ours_levels = _levels(r["a_level"], r["b_level"], lu)
        ours_change = fmt(r["ours"], r["unit"])
    note = r.get("note", "")
    if r["verdict"] == "n/a":
        ours_levels = ours_change = "n/a"
    if note == "not reached":
        ours_levels, ours_change = "not reached", "not reached"
    if not _nan(r["lo"]):
        ci = f"[{fmt(r['lo'], r['unit'])}, {fmt(r['hi'], r['unit'])}]"
    else:
        ci = note if note else "—"
    if note and not _nan(r["lo"]):
        ci += f" ({note})"
    elif note and note not in ci:
        ci += f"; {note}"
    seeds = str(r["n"]) if r.get("n_a") is None or r["n_a"] == r["n"] else f"{r['n_a']} / {r['n']}"
    return [r["claim"], thesis_levels, thesis_change, ours_levels, ours_change, ci, seeds, r["verdict"]]


CLAIM_HEAD = ("| claim | thesis: A → B | thesis: change | ours: A → B | ours: change | 95 % CI | seeds "
              "| verdict |\n|---|---|---|---|---|---|---|---|\n")


def claims_markdown(rows: list[dict]) -> str:
    return CLAIM_HEAD + "".join("| " + " | ".join(claim_cells(r)) + " |\n" for r in rows)


def claims_csv(rows: list[dict]) -> str:
    out = ["claim,kind,thesis,a_level,b_level,ours,lo,hi,seeds_a,seeds,verdict,note"]
    for r in rows:
        out.append(",".join(str(x) for x in (f'"{r["claim"]}"', r["kind"], r["thesis"], r["a_level"], r["b_level"],
                                               r["ours"], r["lo"], r["hi"], r["n_a"], r["n"], r["verdict"],
                                               f'"{r.get("note", "")}"')))
    return "\n".join(out) + "\n"


# --- success ratio per window --------------------------------------------------------------

def window_rows(summary: list[dict], arm_a: str, arm_b: str, thesis: dict, window: int,
                min_seeds: int, reps: int = 2000, seed: int = 0) -> list[dict]:
    """Per window end e (episodes): both arms' success ratio (IQM over seeds, interval) and the
    difference B − A with its verdict against the thesis's difference at the same episode."""
    blocks = {arm: [r.get("success_ratio_blocks") or [] for r in summary if r["arm"] == arm] for arm in (arm_a, arm_b)}
    k_max = max((len(b) for bs in blocks.values() for b in bs), default=0)
    out = []
    for k in range(k_max):
        e = (k + 1) * window
        va = np.array([b[k] for b in blocks[arm_a] if len(b) > k], float)
        vb = np.array([b[k] for b in blocks[arm_b] if len(b) > k], float)
        n = int(min(len(va), len(vb)))
        row = {"episode": e, "n_a": len(va), "n_b": len(vb), "thesis": thesis.get(e)}
        for key, v in (("a", va), ("b", vb)):
            p, lo, hi = stats.interval(v, "iqm", reps=reps, rng=seed) if len(v) else (math.nan,) * 3
            if len(v) < min_seeds:
                lo = hi = math.nan
            row[key] = (p, lo, hi)
        if n:
            p, lo, hi = stats.difference(va, vb, "iqm", reps=reps, rng=seed)
            if n < min_seeds:
                lo = hi = math.nan
        else:
            p = lo = hi = math.nan
        row["diff"] = (p, lo, hi)
        t = thesis.get(e)
        if t is None or n == 0:
            row["verdict"] = "n/a" if n == 0 else "—"
        elif t[1] == t[0]:
            row["verdict"] = "— (thesis: equal)"
        else:
            row["verdict"] = {"yes": "agrees", "no": "disagrees"}.get(stats.verdict(t[1] - t[0], p, lo, hi),
                                                                      "inconclusive")
        out.append(row)
    return out


def _with_ci(triple, unit: str) -> str:
    p, lo, hi = triple
    if _nan(p):
        return "n/a"
    return fmt(p, unit) if _nan(lo) else f"{fmt(p, unit)} [{fmt(lo, unit)}, {fmt(hi, unit)}]"


def windows_markdown(title: str, arm_a: str, arm_b: str, rows: list[dict], min_seeds: int,
                     ran: bool = True) -> str:
    """``ran``: whether either arm has runs (an empty table says which of the two reasons holds)."""
    if not rows:
        why = "no run is longer than one success window" if ran else "no runs of these arms yet"
        return f"### {title}: {arm_a} vs {arm_b}\n\nn/a: {why}.\n\n"
    md = [f"### {title}: success ratio per window, {arm_a} (A) vs {arm_b} (B)\n",
          *([f"Fewer than {min_seeds} seeds per arm in some rows: no interval there (seeds column).\n"]
            if any(min(r["n_a"], r["n_b"]) < min_seeds for r in rows) else []),
          "| episodes | thesis: A → B | ours: A | ours: B | ours: B − A | seeds (A / B) | verdict on B − A |",
          "|---|---|---|---|---|---|---|"]
    for r in rows:
        t = r["thesis"]
        tt = f"{fmt(t[0], 'ratio')} → {fmt(t[1], 'ratio')}" if t else "—"
        md.append(f"| {r['episode']} | {tt} | {_with_ci(r['a'], 'ratio')} | {_with_ci(r['b'], 'ratio')} "
                  f"| {_with_ci(r['diff'], 'pp')} "
                  f"| {r['n_a']} / {r['n_b']} | {r['verdict']} |")
    return "\n".join(md) + "\n\n"


# --- verdict in words ----------------------------------------------------------------------

def verdict_text(rows: list[dict]) -> str:
    """What agreed, what did not, and what could not be told, from the claim rows."""
    by = {v: [r["claim"] for r in rows if r["verdict"] == v] for v in ("agrees", "disagrees", "inconclusive", "n/a")}
    parts = [f"Of {len(rows)} claims, {len(by['agrees'])} agree, {len(by['disagrees'])} disagree, "
             f"{len(by['inconclusive'])} are inconclusive and {len(by['n/a'])} could not be compared."]
    for v, words in (("agrees", "Reproduced"), ("disagrees", "Not reproduced (our interval excludes the "
                                                             "thesis's direction or level)")):
        if by[v]:
            parts.append(f"{words}: " + "; ".join(by[v]) + ".")
    few = sorted({r["n"] for r in rows if r.get("note", "").startswith(f"{r['n']} seed")})
    if few:
        parts.append(f"With {' or '.join(map(str, few))} seeds per arm no interval is computed: *inconclusive* "
                     "there means *not measured well enough*, not *no effect*.")
    if any(r.get("note") == "not reached" for r in rows):
        parts.append("No run converged within its budget, so the convergence claim has no number.")
    return " ".join(parts) + "\n"


#: a run "learned" when its noise-free evaluation reaches at least this share of the targets
LEARNED = 0.5


def per_seed_markdown(exp, summary: list[dict]) -> str:
    """Every run of every arm, seed by seed: what an IQM hides (a bimodal arm: some seeds learn,
    some stand still)."""
    on_training = exp.learned_on == "training"
    key = "final_success_ratio" if on_training else "eval_success_ratio"
    what = ("the last training window reached at least {:.0f} % of its episodes' targets (this "
            "experiment trains on one fixed target; its evaluation is the 100 random targets, a "
            "generalisation test)" if on_training else
            "the noise-free evaluation reached at least {:.0f} % of its targets").format(100 * LEARNED)
    md = ["## Per arm and seed\n",
          f"\"Learned\": {what}. Per seed, in seed order.\n",
          "| arm | seeds | learned | evaluation success | final training success (last window) "
          "| training steps | collisions |", "|---|---|---|---|---|---|---|"]
    for arm in exp.arms:
        rs = sorted((r for r in summary if r["arm"] == arm.name), key=lambda r: r["seed"])
        if not rs:
            md.append(f"| {arm.name} | none | n/a | n/a | n/a | n/a | n/a |")
            continue
        learned = sum(not _nan(r.get(key)) and r.get(key) >= LEARNED for r in rs)
        cell = lambda k, unit: ", ".join(fmt(r.get(k, math.nan), unit) for r in rs)     # noqa: E731
        md.append(f"| {arm.name} | {', '.join(str(r['seed']) for r in rs)} | {learned}/{len(rs)} | "
                  f"{cell('eval_success_ratio', 'ratio')} | {cell('final_success_ratio', 'ratio')} | "
                  f"{cell('training_steps', '')} | {cell('collisions', '')} |")
    return "\n".join(md) + "\n\n"


def experiment_markdown(exp, rows: list[dict], summary: list[dict], profile: str, window: int,
                        min_seeds: int) -> str:
    seeds = sorted({r["seed"] for r in summary})
    head = f"# {exp.name}: {exp.title} (thesis {exp.section})\n\n"
    if profile in ("quick", "tiny"):
        head += QUICK_NOTE
    head += (f"Profile `{profile}`, seeds {', '.join(map(str, seeds)) or 'none'} ({len(seeds)} per arm at most). "
             f"Ours: IQM over seeds; 95 % stratified-bootstrap intervals from {min_seeds} seeds per arm up. "
             "A is the thesis's baseline arm, B the arm of the claim.\n\n")
    md = head + "## Verdict\n\n" + verdict_text(rows) + "\n## Claims\n\n" + claims_markdown(rows) + "\n"
    for title, (a, b, thesis) in THESIS_WINDOWS.get(exp.name, {}).items():
        md += windows_markdown(title, a, b, window_rows(summary, a, b, thesis, window, min_seeds), min_seeds,
                               ran=any(r["arm"] in (a, b) for r in summary))
    return md + per_seed_markdown(exp, summary)


def summary_markdown(profile: str, per_exp: dict, sim2real: tuple | None = None) -> str:
    """``per_exp``: {experiment name: (Experiment, claim rows, summary rows)}, ``sim2real``:
    (per-seed rows, claim rows) of :mod:`slamnav.experiments.sim2real_tables` or None → summary.md."""
    md = [f"# Reproduction summary, profile `{profile}`\n"]
    if profile in ("quick", "tiny"):
        md.append(QUICK_NOTE)
    md += ["| experiment | runs (arms × seeds) | agrees | disagrees | inconclusive | n/a |",
           "|---|---|---|---|---|---|"]
    for name, (exp, rows, summary) in sorted(per_exp.items()):
        arms = sorted({r["arm"] for r in summary})
        seeds = sorted({r["seed"] for r in summary})
        c = {v: sum(r["verdict"] == v for r in rows) for v in ("agrees", "disagrees", "inconclusive", "n/a")}
        md.append(f"| [{name}: {exp.title}]({name}/tables.md) | {len(summary)} ({len(arms)} × "
                  f"{len(seeds)}) | {c['agrees']} | {c['disagrees']} | {c['inconclusive']} | {c['n/a']} |")
    md.append("")
    for name, (exp, rows, summary) in sorted(per_exp.items()):
        md.append(f"## {name}: {exp.title}\n\n{verdict_text(rows)}")
    if sim2real is not None:
        from slamnav.experiments.sim2real_tables import summary_section
        md.append(summary_section(*sim2real))
    from slamnav.experiments.coverage import coverage, coverage_markdown
    runs = {n: s for n, (_, _, s) in per_exp.items()} | ({"sim2real": sim2real[0]} if sim2real is not None else {})
    md.append(coverage_markdown(profile, coverage(profile, runs)))
    return "\n".join(md).rstrip("\n") + "\n"


def all_tables_markdown(profile: str, per_exp: dict) -> str:
    """Every experiment's claims and window tables in one file (``ROOT/PROFILE/tables.md``)."""
    from slamnav.experiments.definitions import PROFILES
    window = PROFILES[profile].window if profile in PROFILES else 200
    from slamnav.experiments.analysis import MIN_SEEDS
    parts = [f"# Thesis vs ours, every experiment, profile `{profile}`\n\n"]
    for name, (exp, rows, summary) in sorted(per_exp.items()):
        parts.append(experiment_markdown(exp, rows, summary, profile, window, MIN_SEEDS).replace("\n# ", "\n## ")
                     .replace(f"# {exp.name}:", f"## {exp.name}:", 1).replace("\n## Verdict", "\n### Verdict")
                     .replace("\n## Claims", "\n### Claims").replace("\n### Table", "\n#### Table"))
    return "".join(parts)
