"""The results chapter (notebooks/10_*.md) against the defects a careful reading found: thesis
numbers as printed, §7.1's phases as the thesis states them, no work log, figures that show the
statistic the tables report, statistics only where enough runs contribute, and the exercises'
numeric answers."""

import csv
import json
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from test_repo_hygiene import history_hits

from slamnav.experiments import analysis, stats
from slamnav.experiments import verdicts as V
from slamnav.experiments.tablefmt import fmt
from slamnav.viz import book_results as R
from slamnav.viz import figures_training as F

ROOT = Path(__file__).resolve().parent.parent
PAGES = sorted((ROOT / "notebooks").glob("10_*.md"))
THESIS = sorted((ROOT.parent / "shared" / "thesis").glob("*.txt"))


def _text(page: str) -> str:
    return (ROOT / "notebooks" / page).read_text()


def test_the_chapter_is_an_overview_with_one_page_per_experiment_in_the_toc():
    toc = yaml.safe_load((ROOT / "book" / "_toc.yml").read_text())
    entry = next(c for part in toc["parts"] for c in part.get("chapters", []) if c["file"] == "notebooks/10_results")
    subs = [s["file"] for s in entry["sections"]]
    assert subs == ["notebooks/" + p.stem for p in PAGES if p.stem != "10_results"]
    assert len(subs) == 5


def test_no_work_log_in_the_chapter():
    """The house's history rule (tests/test_repo_hygiene.py), and for a results chapter also no
    word of the tracker at all and none of the phrases a work log reads with."""
    for p in PAGES:
        text = p.read_text()
        assert not history_hits(text), f"{p.name}: {history_hits(text)}"
        for phrase in ("issue", "previously", "now fixed", "a sweep now", "when this page was written"):
            assert phrase not in text.lower(), f"{p.name}: {phrase!r}"


def test_section_7_1_phases_as_the_thesis_states_them():
    exp1 = _text("10_1_exp1.md")
    assert "until about 250 episodes" in exp1 and "for about 700 episodes" not in exp1
    assert "after about 700 episodes it falls from 80 % to below 4 %" in exp1.replace("\n", " ")


def test_thesis_numbers_print_as_printed():
    assert [fmt(v, "ratio") for v in (0.015, 0.215, 0.385, 0.585, 0.82, 0.845)] == \
        ["1.5 %", "21.5 %", "38.5 %", "58.5 %", "82 %", "84.5 %"]
    md = (ROOT / "results" / "medium" / "exp2" / "tables.md").read_text()
    for cell in ("| 200 | 3 % → 1.5 % |", "| 400 | 13 % → 21.5 % |", "| 1000 | 38.5 % → 58.5 % |"):
        assert cell in md
    rows = {r["metric"] + r["b"]: r for r in json.loads((ROOT / "results/medium/exp2/claims.json").read_text())}
    actions = rows["eval_actions_meanenv1-exp-map"]
    assert actions["thesis_text"] == "−26.7 %" and actions["thesis"] == -0.267      # §7.2.2.1, not −26.3 %
    assert [t for t, _ in actions["thesis_also"]] == ["−35.3 %", "−26.3 %"]
    assert rows["collisionsenv1-exp-map"]["thesis_text"] == "−39.6 %"


def test_every_self_contradiction_is_listed_in_the_readme_and_the_book():
    readme = (ROOT / "results" / "README.md").read_text()
    overview = _text("10_results.md")
    assert "R.inconsistencies_markdown()" in overview and "850" in overview
    md = R.inconsistencies_markdown()
    for _, values, used in analysis.THESIS_INCONSISTENCIES:
        for text, _ in values:
            number = re.search(r"[−-]?\d[\d.]*", text).group()
            assert number in readme, number
            assert text in md
    for number in ("−21.19 %", "−35.3 %", "−26.3 %", "−23.8 %", "−15.9 %", "≈ 850"):
        assert number in readme


@pytest.mark.skipif(not THESIS, reason="the thesis text is not beside the repository")
def test_quoted_thesis_numbers_are_in_the_thesis():
    text = THESIS[0].read_text()
    for cs in analysis.CLAIMS.values():
        for c in cs:
            for number in re.findall(r"\d+(?:\.\d+)?", c.thesis_text.replace(" ", "")):
                assert number in text.replace(" ", ""), (c.claim, number)


def _write_q(d: Path, rows):
    d.mkdir(parents=True)
    with open(d / "q_values.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["total_steps", "mean_q"])
        w.writerows(rows)


def test_mean_q_is_drawn_only_where_enough_runs_contribute(tmp_path):
    dirs = []
    for k, n in enumerate((3, 3, 3, 8)):                 # one run goes on long after the others stop
        _write_q(tmp_path / f"s{k}", [(100 * (i + 1), float(i + k)) for i in range(n)])
        dirs.append(tmp_path / f"s{k}")
    fig = F.mean_q_figure({"arm": dirs}, width=R.COLUMN, min_runs=3)
    mean = fig.ax.series[-1]
    assert max(mean.xs) == 300                           # four runs reach 300; one reaches 800
    assert "at least 3 runs" in fig.caption
    full = F.mean_q_figure({"arm": dirs})
    assert max(full.ax.series[-1].xs) == 800             # other callers: unchanged
    assert fig.to_array().shape[1] == R.COLUMN


def test_collision_bars_in_the_chapter_are_the_tables_iqm():
    summary = [{"arm": a, "seed": s, "collisions": c, "training_steps": 1000 + c}
               for a, cs in (("std", (100, 110, 120, 130, 1000)), ("map", (50, 60, 70, 80, 90)))
               for s, c in enumerate(cs)]
    fig = F.collision_bars_figure(summary, width=R.COLUMN, aggregate="iqm")
    bars = fig[0].series[0]
    assert bars.values[0] == pytest.approx(stats.iqm([100, 110, 120, 130, 1000]))    # not the mean 292
    assert "IQM" in fig.caption and fig.to_array().shape[1] == R.COLUMN
    assert 'aggregate="iqm"' in _text("10_2_exp2.md") and "min_runs=R.MIN_SEEDS" in _text("10_2_exp2.md")


def test_chapter_figures_are_drawn_for_the_column():
    for page in PAGES:
        text = page.read_text()
        assert "width=980" not in text
        calls = re.findall(r"\b(?:claims_figure|crash_ratio_figure|mean_q_figure|collision_bars_figure)\(", text)
        assert text.count("width=R.COLUMN") >= len(calls), page.name
    assert R.COLUMN == 688


def test_exercise_answers():
    # ex-results-verdict: T = −32.03 %, interval [−28.7 %, +2.6 %]
    assert V.two_arm(-0.3203, -0.287, 0.026) == "size-excluded"
    assert V.half_width(-0.287, 0.026) == pytest.approx(0.1565)
    assert abs(-0.3203) > V.half_width(-0.287, 0.026)
    # ex-results-exact: 0 of 5 converged
    assert V.clopper_pearson(0, 5)[1] == pytest.approx(1 - 0.025 ** 0.2) == pytest.approx(0.522, abs=5e-4)
    # ex-results-seeds: four copies of every seed halve the half-width (about √4)
    rng = np.random.default_rng(0)
    a, b = rng.normal(1000, 150, 5), rng.normal(900, 150, 5)
    h1 = V.half_width(*stats.relative_change(a, b)[1:])
    h4 = V.half_width(*stats.relative_change(np.tile(a, 4), np.tile(b, 4))[1:])
    assert 0.35 < h4 / h1 < 0.65


def test_negative_numbers_print_with_a_minus_sign_and_keep_their_units():
    """Ours print like the thesis's (U+2212, not a hyphen), in the stored tables too, and the
    book's claims table keeps each number on one line with its unit."""
    assert [fmt(v, u) for v, u in ((-0.058, "%"), (0.1, "%"), (-0.3, "pp"), (-1234.0, ""), (-0.5, ""))] == \
        ["−5.8 %", "+10.0 %", "−30.0 pp", "−1 234", "−0.5"]
    for md in (ROOT / "results").glob("*/*/tables.md"):
        assert not re.search(r"(^|[\s\[(])-\d", md.read_text(), re.M), md
    cell = R._keep_units("−5.8 % [−21.1 %, +20.6 %] (T −39.6 %)")
    assert " %" not in cell and "(T " not in cell and cell.count("\u00a0") == 5
