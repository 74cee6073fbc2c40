"""The published tables: thesis vs ours per claim, the per-200-episode success tables
(Tables 7.1–7.3, 7.5), the seeds that learned per arm, a plain-language verdict per
experiment, and the cross-experiment ``summary.md``. Everything here is text made from the claim
rows of :mod:`slamnav.experiments.analysis` and the sweep's ``summary.json``: nothing is typed in
by hand except the thesis's own numbers.

Conventions of every table:

* the thesis's numbers are quoted as the thesis prints them ("thesis"), its two arms' levels
  beside them where it gives them ("thesis: A → B");
* "n/a" when an arm has no runs or no value; "N seeds: no interval" below
  :data:`~slamnav.experiments.verdicts.MIN_SEEDS` seeds;
* the verdict is a word of the pre-registered rules (:mod:`slamnav.experiments.verdicts`), and
  the "power" column says what the interval could detect: its half-width beside |T| for a
  two-arm claim, the margin for an equality, the interval's width for a level.
"""

from __future__ import annotations

import math

import numpy as np

from slamnav.experiments import coverage as cov
from slamnav.experiments import sim2real_tables, stats
from slamnav.experiments import verdicts as V
from slamnav.experiments.definitions import PROFILES
from slamnav.experiments.tablefmt import QUICK_NOTE, fmt
from slamnav.experiments.tablefmt import nan as _nan

__all__ = ["LEARNED", "QUICK_NOTE", "THESIS_WINDOWS", "all_tables_markdown", "claim_cells", "claims_csv",
           "claims_markdown", "experiment_markdown", "fmt", "learned_markdown", "per_seed_markdown",
           "summary_markdown", "verdict_counts", "verdict_text", "window_rows", "windows_markdown"]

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

def _levels(a, b, unit: str) -> str:
    if _nan(a) and _nan(b):
        return "—"
    return f"{fmt(a, unit)} → {fmt(b, unit)}" if not _nan(a) else fmt(b, unit)


def power_cell(r: dict) -> str:
    """What the row's interval could detect: "±h (T t)" (two-arm: the half-width beside the
    thesis's effect; an effect of the thesis's size shows when |T| exceeds it), "margin ±m"
    (equality), "width w" (level)."""
    u = r["unit"]
    if r["rule"] == "level":
        return "—" if _nan(r.get("width")) else f"width {fmt(r['width'], 'pp' if u == 'ratio' else u).lstrip('+')}"
    if r["rule"] == "equality":
        h = r.get("half_width")
        return f"margin ±{fmt(r['margin'], u).lstrip('+')}" + ("" if _nan(h) else f", ±{fmt(h, u).lstrip('+')}")
    h = r.get("half_width")
    if _nan(h):
        return "—"
    return f"±{fmt(h, u).lstrip('+')} (T {fmt(r['thesis'], u)})"


def claim_cells(r: dict) -> list[str]:
    """The cells of one claim row: claim | thesis: A → B | thesis (as printed) | ours: A → B |
    ours | 95 % CI | seeds | power | verdict."""
    lu = r.get("level_unit", "")
    value = r["kind"] == "value"
    tl = r.get("thesis_levels")
    thesis = r.get("thesis_text") or fmt(r["thesis"], r["unit"])
    if value:
        thesis_levels, ours_levels = "—", "—"
    else:
        thesis_levels = _levels(tl[0], tl[1], lu) if tl else "—"
        if thesis == thesis_levels:            # the thesis prints the levels: its difference is theirs
            thesis = fmt(r["thesis"], r["unit"])
        elif thesis.startswith(thesis_levels + " "):     # printed as counts: the change computed from them
            thesis = f"{fmt(r['thesis'], r['unit'])} (from the counts)"
        ours_levels = _levels(r["a_level"], r["b_level"], lu)
        if r.get("aggregate") == "fraction" and r.get("k_a") is not None:
            ours_levels = f"{r['k_a']}/{r['n_a']} → {r['k_b']}/{r['n']}"
    if value and r.get("aggregate") == "fraction" and r.get("k_b") is not None:
        ours = f"{r['k_b']}/{r['n']} ({fmt(r['ours'], r['unit'])})"
    else:
        ours = fmt(r["ours"], r["unit"])
    note = r.get("note", "")
    if r["verdict"] == "n/a":
        ours_levels = ours = "n/a"
    if not _nan(r["lo"]):
        ci = f"[{fmt(r['lo'], r['unit'])}, {fmt(r['hi'], r['unit'])}]"
        if note:
            ci += f" ({note})"
    else:
        ci = note or "—"
    seeds = str(r["n"]) if r.get("n_a") is None or r["n_a"] == r["n"] else f"{r['n_a']} / {r['n']}"
    if r.get("paired"):
        seeds += " (paired)"
    return [r["claim"], thesis_levels, thesis, ours_levels, ours, ci, seeds, power_cell(r), r["verdict"]]


CLAIM_HEAD = ("| claim | thesis: A → B | thesis | ours: A → B | ours | 95 % CI | seeds | power "
              "| verdict |\n|---|---|---|---|---|---|---|---|---|\n")


def claims_markdown(rows: list[dict]) -> str:
    return CLAIM_HEAD + "".join("| " + " | ".join(claim_cells(r)) + " |\n" for r in rows)


def claims_csv(rows: list[dict]) -> str:
    out = ["claim,kind,rule,thesis,margin,a_level,b_level,ours,lo,hi,seeds_a,seeds,half_width,width,verdict,note"]
    for r in rows:
        out.append(",".join(str(x) for x in (
            f'"{r["claim"]}"', r["kind"], r["rule"], r["thesis"], r.get("margin"), r["a_level"], r["b_level"],
            r["ours"], r["lo"], r["hi"], r["n_a"], r["n"], r.get("half_width"), r.get("width"), r["verdict"],
            f'"{r.get("note", "")}"')))
    return "\n".join(out) + "\n"


def censored_markdown(rows: list[dict]) -> str:
    """How each censored claim was analysed, with the Kaplan–Meier medians (share of the budget;
    "not reached" when more than half the seeds never got there)."""
    out = []
    for r in rows:
        if not r.get("analysis"):
            continue
        km = r.get("km_median") or {}
        meds = "; ".join(f"{arm}: " + ("no runs" if m is None else "not reached (over half censored)"
                                       if math.isinf(m) else f"{fmt(m, 'ratio')} of the budget")
                         for arm, m in km.items())
        conv = r.get("converged")
        got = ("; converged within the budget: " + ", ".join(f"{arm} {k}/{n}" for arm, (k, n) in conv.items())
               if conv else "")
        out.append(f"- *{r['claim']}*: {r['analysis']}. Kaplan–Meier medians: {meds or '—'}{got}.")
    return ("## Censored quantities\n\n" + "\n".join(out) + "\n\n") if out else ""


def learned_markdown(exp, learned: dict, rows: list[dict]) -> str:
    """The seeds that learned, per arm, with exact intervals, and the arm pairs of the claims
    compared (Newcombe's interval of the difference)."""
    if not learned:
        return ""
    md = ["## Seeds that learned\n",
          "Per arm, the seeds whose policy learned (as in the per-seed table below) with the exact "
          "(Clopper–Pearson) 95 % interval; per compared pair, the difference of the two fractions "
          "with Newcombe's 95 % interval.\n",
          "| arm | learned | fraction | 95 % CI (exact) |", "|---|---|---|---|"]
    for arm in exp.arms:
        if arm.name in learned:
            k, n, lo, hi = learned[arm.name]
            md.append(f"| {arm.name} | {k}/{n} | {fmt(k / n, 'ratio')} | [{fmt(lo, 'ratio')}, {fmt(hi, 'ratio')}] |")
    pairs = list(dict.fromkeys((r["a"], r["b"]) for r in rows if r.get("learned_diff")))
    if pairs:
        md += ["", "| B vs A | learned A → B | difference B − A | 95 % CI (Newcombe) |", "|---|---|---|---|"]
        for a, b in pairs:
            ka, na = learned[a][:2]
            kb, nb = learned[b][:2]
            d, lo, hi = V.newcombe(ka, na, kb, nb)
            md.append(f"| {b} vs {a} | {ka}/{na} → {kb}/{nb} | {fmt(d, 'pp')} | [{fmt(lo, 'pp')}, {fmt(hi, 'pp')}] |")
    return "\n".join(md) + "\n\n"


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
            row["verdict"] = V.two_arm(t[1] - t[0], lo, hi)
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

def verdict_counts(rows: list[dict]) -> dict:
    """{verdict word: number of rows}, in the order of :data:`verdicts.WORDS`, words that occur only."""
    return {w: c for w in V.WORDS if (c := sum(r["verdict"] == w for r in rows))}


def verdict_text(rows: list[dict]) -> str:
    """The verdicts in words, from the claim rows: how many of each, and which claim got which."""
    counts = verdict_counts(rows)
    parts = [f"Of {len(rows)} claims: " + ", ".join(f"{c} {w}" for w, c in counts.items()) + "."]
    for w in counts:
        if w != "inconclusive":
            parts.append(f"*{w}*: " + "; ".join(r["claim"] for r in rows if r["verdict"] == w) + ".")
    two = [r for r in rows if r["rule"] == "two-arm" and not _nan(r.get("half_width"))]
    if two:
        able = [r["claim"] for r in two if abs(r["thesis"]) > r["half_width"]]
        parts.append(f"Power: {len(able)} of {len(two)} two-arm intervals have a half-width below the thesis's "
                     "|T|, so only there could an effect of the thesis's size show as one"
                     + (f" ({'; '.join(able)})." if able else "."))
    few = sorted({int(r["note"].split()[0]) for r in rows if r.get("note", "").endswith("no interval")})
    if few:
        parts.append(f"With {' or '.join(map(str, few))} seeds in an arm no interval is computed, and the "
                     "verdict is *inconclusive*: not measured well enough.")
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


def learned_fractions(exp, summary: list[dict]) -> dict:
    """{arm: (k, n, lo, hi)}: the seeds whose policy learned (:data:`LEARNED`, read as the
    experiment's ``learned_on`` says) with the exact 95 % interval of k / n."""
    key = "final_success_ratio" if exp.learned_on == "training" else "eval_success_ratio"
    out = {}
    for arm in exp.arms:
        rs = [r for r in summary if r["arm"] == arm.name]
        if rs:
            k = int(sum(not _nan(r.get(key)) and r[key] >= LEARNED for r in rs))
            out[arm.name] = (k, len(rs), *V.clopper_pearson(k, len(rs)))
    return out


def experiment_markdown(exp, rows: list[dict], summary: list[dict], profile: str, window: int,
                        min_seeds: int) -> str:
    seeds = sorted({r["seed"] for r in summary})
    head = f"# {exp.name}: {exp.title} (thesis {exp.section})\n\n"
    if profile in ("quick", "tiny"):
        head += QUICK_NOTE
    head += (f"Profile `{profile}`, seeds {', '.join(map(str, seeds)) or 'none'} ({len(seeds)} per arm at most). "
             f"Ours: IQM over seeds; 95 % stratified-bootstrap intervals from {min_seeds} seeds per arm up "
             "(fractions of seeds: exact intervals). A is the thesis's baseline arm, B the arm of the claim. "
             "Verdicts: the pre-registered rules of `slamnav/experiments/verdicts.py`.\n\n")
    md = head + "## Verdict\n\n" + verdict_text(rows) + "\n## Claims\n\n" + claims_markdown(rows) + "\n"
    md += censored_markdown(rows)
    for title, (a, b, thesis) in THESIS_WINDOWS.get(exp.name, {}).items():
        md += windows_markdown(title, a, b, window_rows(summary, a, b, thesis, window, min_seeds), min_seeds,
                               ran=any(r["arm"] in (a, b) for r in summary))
    md += learned_markdown(exp, learned_fractions(exp, summary), rows)
    return md + per_seed_markdown(exp, summary)


def summary_markdown(profile: str, per_exp: dict, sim2real: tuple | None = None) -> str:
    """``per_exp``: {experiment name: (Experiment, claim rows, summary rows)}, ``sim2real``:
    (per-seed rows, claim rows) of :mod:`slamnav.experiments.sim2real_tables` or None → summary.md."""
    md = [f"# Reproduction summary, profile `{profile}`\n"]
    if profile in ("quick", "tiny"):
        md.append(QUICK_NOTE)
    md += ["| experiment | runs (arms × seeds) | verdicts |", "|---|---|---|"]
    for name, (exp, rows, summary) in sorted(per_exp.items()):
        arms = sorted({r["arm"] for r in summary})
        seeds = sorted({r["seed"] for r in summary})
        words = ", ".join(f"{c} {w}" for w, c in verdict_counts(rows).items())
        md.append(f"| [{name}: {exp.title}]({name}/tables.md) | {len(summary)} ({len(arms)} × "
                  f"{len(seeds)}) | {words} |")
    md.append("")
    for name, (exp, rows, summary) in sorted(per_exp.items()):
        md.append(f"## {name}: {exp.title}\n\n{verdict_text(rows)}")
    if sim2real is not None:
        md.append(sim2real_tables.summary_section(*sim2real))
    runs = {n: s for n, (_, _, s) in per_exp.items()} | ({"sim2real": sim2real[0]} if sim2real is not None else {})
    md.append(cov.coverage_markdown(profile, cov.coverage(profile, runs)))
    return "\n".join(md).rstrip("\n") + "\n"


def all_tables_markdown(profile: str, per_exp: dict) -> str:
    """Every experiment's claims and window tables in one file (``ROOT/PROFILE/tables.md``)."""
    window = PROFILES[profile].window if profile in PROFILES else 200
    parts = [f"# Thesis vs ours, every experiment, profile `{profile}`\n\n"]
    for name, (exp, rows, summary) in sorted(per_exp.items()):
        parts.append(experiment_markdown(exp, rows, summary, profile, window, V.MIN_SEEDS)
                     .replace("\n# ", "\n## ").replace(f"# {exp.name}:", f"## {exp.name}:", 1)
                     .replace("\n## Verdict", "\n### Verdict").replace("\n## Claims", "\n### Claims")
                     .replace("\n## Censored", "\n### Censored").replace("\n## Seeds that", "\n### Seeds that")
                     .replace("\n### Table", "\n#### Table"))
    return "".join(parts)
