"""What the book's results chapter (``notebooks/10_results.md``) reads from ``results/``.

Nothing here trains or draws: it picks, per experiment, the best stored profile
(``full`` > ``medium`` > ``quick``), describes that profile's scale, re-makes a profile's
coverage table from its stored ``summary.json`` files (:mod:`slamnav.experiments.coverage`),
checks a stored sweep's ``claims.json`` and ``tables.md`` against a recomputation from its
``summary.json``, cuts the per-200-episode window tables and the verdict out of ``tables.md``,
and lists the stored figure PNGs in the thesis's order of appearance, with their captions
(``figures/captions.json``) and, for a figure that is not there, one line saying why
(``figures/skipped.json`` where :func:`slamnav.viz.figures.render` wrote one, else the arms
it needs that have no runs).

For the chapter's pages it also turns the stored claim rows into text and compact tables
(:func:`compact_claims_markdown`, :func:`answer_text`, :func:`reading`, :func:`censored_text`,
:func:`verdict_overview`, :func:`inconsistencies_markdown`), so that every number the chapter
states is read from ``results/`` when the book is built, and finds the stored runs and figures
that the chapter draws for its :data:`COLUMN`-wide column (:func:`run_dirs`, :func:`stored_figure`).
"""

from __future__ import annotations

import html
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

from slamnav.experiments import sim2real_tables, tables
from slamnav.experiments.analysis import MIN_SEEDS, THESIS_INCONSISTENCIES, evaluate_claims
from slamnav.experiments.coverage import coverage, coverage_markdown
from slamnav.experiments.definitions import EXPERIMENTS, PROFILES, SIM2REAL_SOURCE
from slamnav.experiments.tablefmt import fmt
from slamnav.experiments.tables import (censored_markdown, claim_cells, learned_fractions, power_cell,
                                        verdict_counts)

__all__ = ["COLUMN", "MIN_SEEDS", "PREFERENCE", "FigureEntry", "Sweep", "answer_text", "censored_text", "claim",
           "compact_claims_markdown", "coverage_section", "figure_entries", "inconsistencies_markdown", "learned",
           "load_sweep", "markdown_table_html", "NEEDS", "overview_markdown", "pick_profiles", "power", "reading",
           "run_dirs", "scale_text", "section", "SIM2REAL", "sim2real_figure_entries", "stored_figure",
           "stored_profiles", "verdict_overview", "window_tables"]

#: Which stored profile an experiment shows: the first of these that has its summary.json.
PREFERENCE = ("full", "medium", "quick")

#: The sim-to-real study of §7.5 (``slamnav reproduce sim2real``): ``RESULTS/PROFILE/sim2real/``.
SIM2REAL = "sim2real"
#: Its figures per seed (``figures/seedK/``), in the thesis's order.
SIM2REAL_FIGURES = (("sim2real_trajectories_before", "Fig. 7.16"), ("sim2real_losses", "Fig. 7.17"),
                    ("sim2real_trajectories_after", "Fig. 7.18"), ("sim2real_iterations", "§7.5"))

#: The thesis's figures and tables in the order its chapters 6–7 first show them.
THESIS_ORDER = ("Fig. 6.3", "Fig. 6.4", "Fig. 6.5", "Fig. 7.1", "Fig. 7.2", "Fig. 7.3", "Fig. 7.4", "Table 7.1",
                "Fig. 7.5", "Fig. 7.6", "Table 7.2", "Fig. 7.7", "Fig. 7.8", "Table 7.3", "Fig. 7.9", "Fig. 7.10",
                "Table 7.4", "Fig. 7.11", "§7.3.1", "Fig. 7.12", "Fig. 7.13", "Fig. 7.14", "Table 7.5",
                "Fig. 7.15")

#: Why a figure kind may be absent from published results although its arms ran.
NEEDS = {"slam_manifold": "drawn from a run's checkpoint (its final SLAM map), which results/ does not store"}


def stored_profiles(results, experiment: str) -> list[str]:
    """The profiles of :data:`PREFERENCE` with ``RESULTS/PROFILE/EXPERIMENT/summary.json``, best first."""
    return [p for p in PREFERENCE if (Path(results) / p / experiment / "summary.json").is_file()]


def pick_profiles(results) -> dict[str, str | None]:
    """{experiment (and ``sim2real``): the profile its section shows, None when nothing is stored}."""
    return {e: (stored_profiles(results, e) or [None])[0] for e in (*EXPERIMENTS, SIM2REAL)}


def scale_text(profile: str) -> str:
    """One line: how a profile's runs compare with the thesis's (episodes, steps, networks, seeds)."""
    p = PROFILES[profile]
    sets = dict(o.split("=", 1) for o in p.overrides)
    hidden = json.loads(sets.get("agent.hidden", "[512, 512, 512]"))
    size = (f"{p.episodes} episodes of ≤ {sets.get('env.max_steps', '1000')} steps, "
            f"{len(hidden)} × {hidden[0]} networks, {len(p.seeds)} seeds per arm")
    if profile == "full":
        return f"the thesis's scale ({size})"
    if profile == "medium":
        return f"a reduced scale ({size}; the thesis: 2000 episodes of ≤ 1000 steps, 3 × 512, one run)"
    return f"a PIPELINE CHECK ONLY ({size}): far too short to learn the task, its numbers test no claim"


def _summary(results, profile: str, experiment: str) -> list[dict]:
    path = Path(results) / profile / experiment / "summary.json"
    rows = json.loads(path.read_text())
    keys = ("seed",) if experiment == SIM2REAL else ("arm", "seed")
    if not isinstance(rows, list) or not all(isinstance(r, dict) and all(k in r for k in keys) for r in rows):
        raise ValueError(f"{path}: expected a list of per-run dicts with {' and '.join(map(repr, keys))}")
    return rows


def _label(name: str) -> str:
    return f"{name} (§7.5)" if name == SIM2REAL else f"{name} ({EXPERIMENTS[name].section})"


def _arms(name: str, rows: list[dict]) -> str:
    if name == SIM2REAL:
        return f"Algorithm 9 on {SIM2REAL_SOURCE[0]} {SIM2REAL_SOURCE[1]}"
    return f"{len({r['arm'] for r in rows})} of {len(EXPERIMENTS[name].arms)}"


def overview_markdown(results, picks: dict) -> str:
    """Two tables: per experiment, the profile shown, what ran and the other stored profiles; per
    profile shown, its scale against the thesis's."""
    md = ["| experiment | shown | runs stored | arms with runs | also stored |", "|---|---|---|---|---|"]
    for exp, prof in picks.items():
        if prof is None:
            md.append(f"| {_label(exp)} | nothing stored | — | — | — |")
            continue
        rows = _summary(results, prof, exp)
        others = ", ".join(p for p in stored_profiles(results, exp) if p != prof) or "—"
        md.append(f"| {_label(exp)} | {prof} | {len(rows)} (seeds "
                  f"{', '.join(map(str, sorted({r['seed'] for r in rows})))}) | {_arms(exp, rows)} | {others} |")
    md += ["", "| profile | scale |", "|---|---|"]
    md += [f"| {p} | {scale_text(p)} |" for p in PREFERENCE if p in picks.values()]
    return "\n".join(md) + "\n"


def coverage_section(results, profile: str) -> str:
    """The coverage section of a profile (Markdown, without its heading), re-made from its stored
    summaries: which arms and seeds have run, which are missing and how long they need."""
    stored = {e: _summary(results, profile, e) for e in (*EXPERIMENTS, SIM2REAL)
              if (Path(results) / profile / e / "summary.json").is_file()}
    md = coverage_markdown(profile, coverage(profile, stored))
    return "\n".join(line for line in md.splitlines() if not line.startswith("#")).strip() + "\n"


def section(md: str, heading: str) -> str:
    """The text under the first heading whose title starts with ``heading`` (any level), up to the
    next heading of the same or a higher level; "" when there is none."""
    lines = md.splitlines()
    for i, line in enumerate(lines):
        m = re.match(r"(#+) (.*)", line)
        if m and m.group(2).startswith(heading):
            level, body = len(m.group(1)), []
            for nxt in lines[i + 1:]:
                n = re.match(r"(#+) ", nxt)
                if n and len(n.group(1)) <= level:
                    break
                body.append(nxt)
            return "\n".join(body).strip()
    return ""


def window_tables(md: str) -> list[tuple[str, str]]:
    """[(title, body)] of the per-window tables ("Table 7.x ...") of a stored tables.md."""
    titles = re.findall(r"^#+ (Table 7\.\d.*)$", md, re.M)
    return [(t, section(md, t)) for t in titles]


def _same(a, b) -> bool:
    a, b = (math.nan if v is None else float(v) for v in (a, b))
    return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= 1e-9 * max(1.0, abs(a))


@dataclass(frozen=True)
class Sweep:
    """A stored sweep and how it compares with a recomputation from its summary.json."""

    experiment: str
    profile: str
    dir: Path
    summary: list
    claims: list
    tables_md: str
    claims_match: bool        # our numbers in claims.json == evaluate_claims(summary.json)
    tables_match: bool        # tables.md == the code's tables.md from summary.json, byte for byte

    @property
    def seeds(self) -> list[int]:
        return sorted({r["seed"] for r in self.summary})

    @property
    def verdict(self) -> str:
        return section(self.tables_md, "Verdict")

    @property
    def claims_table(self) -> str:
        return section(self.tables_md, "Claims").split("\n#", 1)[0].strip()


def load_sweep(results, experiment: str, profile: str) -> Sweep:
    """Read ``RESULTS/PROFILE/EXPERIMENT`` (or ``sim2real``) and recompute its claims and tables.md
    from summary.json (a claims.json or tables.md that is not there reads as empty: no match)."""
    d = Path(results) / profile / experiment
    summary = _summary(results, profile, experiment)
    stored = json.loads((d / "claims.json").read_text()) if (d / "claims.json").is_file() else []
    text = (d / "tables.md").read_text() if (d / "tables.md").is_file() else ""     # absent: no match
    if experiment == SIM2REAL:
        again = sim2real_tables.evaluate_claims(summary)
        made = sim2real_tables.markdown(summary, again, profile)
    else:
        again = evaluate_claims(experiment, summary, min_seeds=MIN_SEEDS)
        made = tables.experiment_markdown(EXPERIMENTS[experiment], again, summary, profile,
                                          PROFILES[profile].window, MIN_SEEDS)
    ok = len(stored) == len(again) and all(_same(r["ours"], q["ours"]) for r, q in zip(stored, again))
    return Sweep(experiment, profile, d, summary, stored, text, ok, made == text)


@dataclass(frozen=True)
class FigureEntry:
    """One figure of an experiment: ``path`` to its stored PNG and its ``caption``, or ``missing``
    (one line: why it is not there)."""

    name: str
    thesis: str
    path: Path | None
    caption: str = ""
    missing: str = ""


def _read_json(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return {}


def _order(thesis: str) -> int:
    label = thesis.strip("()")
    return THESIS_ORDER.index(label) if label in THESIS_ORDER else len(THESIS_ORDER)


def figure_entries(sweep_dir, experiment: str) -> list[FigureEntry]:
    """The thesis's figures of an experiment in the thesis's order, then the every-arm figures and
    any other PNG stored in ``figures/``; each present with its caption or missing with a reason."""
    from slamnav.viz.figures import GENERIC, SWEEP_FIGURES
    d = Path(sweep_dir)
    figs = d / "figures"
    caps, skipped = _read_json(figs / "captions.json"), _read_json(figs / "skipped.json")
    try:
        have = {r["arm"] for r in json.loads((d / "summary.json").read_text())}
    except (OSError, ValueError, TypeError, KeyError):
        have = set()
    specs = sorted(SWEEP_FIGURES.get(experiment, ()), key=lambda s: _order(s.thesis))
    out = []
    for s in specs:
        png = figs / f"{s.name}.png"
        if png.is_file():
            out.append(FigureEntry(s.name, s.thesis, png, caps.get(png.name, "")))
            continue
        lacking = [a for a in s.arms if a not in have]
        why = (skipped.get(png.name) or (f"no runs of arm(s) {', '.join(lacking)} stored yet" if lacking else "")
               or NEEDS.get(s.kind, "not drawn when these results were published (re-run "
                                    "python -m slamnav.viz.publish to see why)"))
        out.append(FigureEntry(s.name, s.thesis, None, missing=why))
    named = {f"{s.name}.png" for s in specs}
    generic = [f"{g.name}.png" for g in GENERIC]
    rest = sorted((p for p in figs.glob("*.png") if p.name not in named),
                  key=lambda p: (generic.index(p.name) if p.name in generic else len(generic), p.name))
    out += [FigureEntry(p.stem, "", p, caps.get(p.name, "")) for p in rest]
    return out



def sim2real_figure_entries(sweep_dir) -> tuple[list[FigureEntry], list[int]]:
    """Figs. 7.16–7.18 and the per-iteration figure of the lowest seed under
    ``SWEEP_DIR/figures/seedK/`` (each present or missing with a reason), and every seed that has a
    figures folder. No seed drawn: ([], [])."""
    base = Path(sweep_dir) / "figures"
    seeds = sorted(int(p.name[4:]) for p in base.glob("seed*") if p.is_dir() and p.name[4:].isdigit())
    if not seeds:
        return [], []
    figs = base / f"seed{seeds[0]}"
    caps, skipped = _read_json(figs / "captions.json"), _read_json(figs / "skipped.json")
    out = []
    for name, thesis in SIM2REAL_FIGURES:
        png = figs / f"{name}.png"
        out.append(FigureEntry(name, thesis, png, caps.get(png.name, "")) if png.is_file() else
                   FigureEntry(name, thesis, None, missing=skipped.get(png.name) or
                               "not drawn when these results were published (re-run python -m slamnav.viz.publish)"))
    return out, seeds


#: The style of a table of more than five columns (the claims tables: the verdict stays in view).
SMALL = ' style="font-size: 0.8em"'


def markdown_table_html(md: str) -> str:
    """Each Markdown pipe table in ``md`` as an HTML table ("" when there is none); other lines are
    left out. The book renders a cell's Markdown output as CommonMark, which has no tables;
    emphasis stars and code backticks are dropped."""
    tables, block = [], []
    for line in md.splitlines() + [""]:
        if line.strip().startswith("|"):
            block.append([c.strip().replace("*", "").replace("`", "") for c in line.strip().strip("|").split("|")])
        elif block:
            tables.append([r for r in block if not all(c and set(c) <= set("-: ") for c in r)])
            block = []

    def cells(r, tag):
        return "".join(f"<{tag}>{html.escape(c)}</{tag}>" for c in r)
    return "".join(f'<table class="table"{SMALL if len(rows[0]) > 5 else ""}><thead><tr>{cells(rows[0], "th")}'
                   '</tr></thead><tbody>'
                   + "".join(f"<tr>{cells(r, 'td')}</tr>" for r in rows[1:]) + "</tbody></table>"
                   for rows in tables if rows)


# --- the results chapter's pages: numbers read from the stored files ---------------------------

#: The content column of a book page (px): the chapter's figures are drawn for it.
COLUMN = 688


def _cell(v, unit) -> str:
    return fmt(v, unit)


def compact_claims_markdown(claims: list[dict]) -> str:
    """The claims of one experiment for a 688-px page, numbered as the claims figure numbers
    them: # | claim | thesis (as printed) | ours [95 % CI] | seeds | power | verdict."""
    md = ["| # | claim | thesis | ours [95 % CI] | seeds | power | verdict |", "|---|---|---|---|---|---|---|"]
    for i, r in enumerate(claims, 1):
        c = [_keep_units(cell) for cell in claim_cells(r)]
        ours = c[4] if c[5] == "—" else f"{c[4]} ({c[5]})" if not _finite(r.get("lo")) else f"{c[4]} {c[5]}"
        md.append(f"| {i} | {c[0]} | {c[2]} | {ours} | {c[6]} | {c[7]} | {c[8]} |")
    return "\n".join(md) + "\n"


def _keep_units(cell: str) -> str:
    """A table cell (or a sentence) with each number kept on one line with its unit (a no-break
    space before "%" and "pp", and after the power's "T"), so a narrow column breaks between
    numbers, not inside one."""
    return cell.replace(" %", "\u00a0%").replace(" pp", "\u00a0pp").replace("(T ", "(T\u00a0")


def answer_text(claims: list[dict], learned: dict | None = None) -> str:
    """The answer of one experiment in words, from its claim rows: the seeds, the verdicts, the
    power of the two-arm claims (how many could show an effect of the thesis's size at all)
    and, where given, the seeds that learned per arm."""
    ns = sorted({r["n"] for r in claims if r["n"]})
    seeds = (f"{ns[0]}" if len(ns) == 1 else f"{ns[0]}–{ns[-1]}") if ns else "no"
    counts = verdict_counts(claims)
    parts = [f"{len(claims)} claims over {seeds} seeds per arm: "
             + ", ".join(f"{c} *{w}*" for w, c in counts.items()) + "."]
    two = [r for r in claims if r["rule"] == "two-arm" and _finite(r.get("half_width"))]
    if two:
        able = sum(abs(r["thesis"]) > r["half_width"] for r in two)
        parts.append(f"Power: {able} of {len(two)} two-arm intervals are narrower (half-width) than the thesis's "
                     "effect, so only there could an effect of the thesis's size have excluded 0.")
    if learned:
        parts.append("Seeds that learned: " + "; ".join(
            f"{arm} {k}/{n} [{_cell(lo, 'ratio')}, {_cell(hi, 'ratio')}]" for arm, (k, n, lo, hi) in learned.items())
            + " (exact 95 % intervals).")
    return _keep_units(" ".join(parts))


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and math.isfinite(v)


def claim(claims: list[dict], start: str) -> dict:
    """The claim row whose name starts with ``start`` (KeyError naming the claims when none)."""
    for r in claims:
        if r["claim"].startswith(start):
            return r
    raise KeyError(f"no claim starts with {start!r}; claims: {[r['claim'] for r in claims]}")


def reading(r: dict) -> str:
    """One claim in words: "thesis T; ours x [lo, hi] over n seeds: verdict"."""
    c = claim_cells(r)
    ci = "" if c[5] in ("—", r.get("note")) else f" {c[5]}"
    return _keep_units(f"thesis {c[2]}; ours {c[4]}{ci} over {c[6]} seeds: **{r['verdict']}**")


def inconsistencies_markdown() -> str:
    """Where the thesis prints different numbers for one quantity, and which one each claim
    compares (from the claims' definitions)."""
    md = ["| claim | compared (as printed, where) | also printed |", "|---|---|---|"]
    for name, values, _ in THESIS_INCONSISTENCIES:
        (used, where), *others = values
        md.append(f"| {name} | {used} ({where}) | " + "; ".join(f"{t} ({w})" for t, w in others) + " |")
    return "\n".join(md) + "\n"


def verdict_overview(results, profile: str) -> str:
    """Per experiment (and the sim-to-real): runs, the verdicts' counts, and the stored tables."""
    md = ["| experiment | runs | verdicts | tables |", "|---|---|---|---|"]
    for exp in (*EXPERIMENTS, SIM2REAL):
        d = Path(results) / profile / exp
        if not (d / "claims.json").is_file():
            continue
        claims = json.loads((d / "claims.json").read_text())
        runs = len(_summary(results, profile, exp))
        words = ", ".join(f"{c} {w}" for w, c in verdict_counts(claims).items())
        md.append(f"| {_label(exp)} | {runs} | {words} | results/{profile}/{exp}/tables.md |")
    return "\n".join(md) + "\n"


def run_dirs(results, profile: str, experiment: str, arms) -> dict:
    """{arm: [its stored run directories]} (the small files under ``results/``)."""
    base = Path(results) / profile / experiment
    return {a: sorted(p for p in (base / a).glob("seed*") if (p / "episodes.csv").is_file()) for a in arms}


def learned(results, profile: str, experiment: str) -> dict:
    """{arm: (k, n, lo, hi)}: seeds that learned, from the stored summary.json."""
    return learned_fractions(EXPERIMENTS[experiment], _summary(results, profile, experiment))


def censored_text(row: dict) -> str:
    """How a censored claim was analysed, with its arms' Kaplan–Meier medians, in one paragraph."""
    md = censored_markdown([row])
    return _keep_units(md.split("\n\n", 1)[1].strip().removeprefix("- ")) if md else ""


def stored_figure(results, profile: str, experiment: str, name: str) -> tuple[Path | None, str]:
    """(path, caption) of a PNG that publishing stored under ``figures/`` (None, "" if absent)."""
    figs = Path(results) / profile / experiment / "figures"
    caps = _read_json(figs / "captions.json")
    png = figs / name
    return (png, caps.get(name, "")) if png.is_file() else (None, "")


def power(r: dict) -> str:
    """The row's power statement: its half-width beside the thesis's |T| (two-arm), or its width."""
    return _keep_units(power_cell(r))


def repo_root(start=None) -> Path:
    """The repository root above ``start`` (default: the working directory), where pyproject.toml is."""
    here = Path(start or Path.cwd()).resolve()
    return next(p for p in [here, *here.parents] if (p / "pyproject.toml").is_file())


def show(md: str) -> None:
    """Display the Markdown pipe tables of ``md`` as HTML in a notebook (the book renders a
    cell's Markdown output as CommonMark, which has no tables)."""
    from IPython.display import HTML, display           # only inside a notebook
    display(HTML(markdown_table_html(md)))


def say(text: str) -> None:
    """Display ``text`` as Markdown in a notebook."""
    from IPython.display import Markdown, display
    display(Markdown(text))
