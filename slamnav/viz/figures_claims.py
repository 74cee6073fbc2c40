"""Thesis vs ours for each claim of an experiment, as one figure (the results chapter).

A *claim row* is what :func:`slamnav.experiments.analysis.evaluate_claims` returns: ``claim``,
``thesis`` (the thesis's number), ``ours`` (IQM over seeds, or a fraction of seeds), ``lo``/``hi``
(its 95 % interval), ``n`` (seeds), ``verdict`` and ``unit``. Changes (``"%"``), differences in
percentage points (``"pp"``) and levels (``"ratio"``) are all fractions, so they share one axis
in percent; rows in other units (e.g. a difference of mean Q values) are left out of the
picture and listed in ``fig.skipped`` — the table shows them.

Each claim is one line of the figure: the thesis's value as a black cross, ours as a dot with
its interval as a bar, and a dashed line at 0 (no effect).
"""

from __future__ import annotations

import math

import numpy as np

from slamnav.viz.plot import Figure

PERCENT_UNITS = ("%", "pp", "ratio")
THESIS = (0, 0, 0)


def _finite(v) -> bool:
    return v is not None and isinstance(v, (int, float)) and math.isfinite(v)


def _short(text: str, n: int) -> str:
    return text if len(text) <= n else text[: n - 1].rstrip() + "…"


def claims_figure(rows: list[dict], title: str | None = None, width: int = 980,
                  label_chars: int | None = None, numbered: bool = False) -> Figure:
    """Forest plot of claim rows (module docstring). ``fig.plotted`` lists the claims drawn,
    top to bottom, and ``fig.skipped`` those left out with the reason. The legend sits in a row
    of its own above the first claim, so it never covers a marker. ``numbered`` prefixes each
    label with the claim's position in ``rows`` (1-based, as a table beside it numbers them);
    ``label_chars`` shortens labels to fit a narrow figure."""
    plotted, skipped, numbers = [], [], []
    for i, r in enumerate(rows, 1):
        if r.get("unit", "") not in PERCENT_UNITS:
            skipped.append((r["claim"], f"unit {r.get('unit', '')!r} is not a fraction"))
        elif not (_finite(r.get("thesis")) or _finite(r.get("ours"))):
            skipped.append((r["claim"], "no numbers"))
        else:
            plotted.append(r)
            numbers.append(i)
    n = max(len(plotted), 1)
    fig = Figure(width, max(220, 150 + 36 * n), title=title)
    ax = fig[0]
    ys = np.arange(n, 0, -1, dtype=float)[: len(plotted)]
    for y, r in zip(ys, plotted):
        if _finite(r.get("lo")) and _finite(r.get("hi")):
            ax.line([100 * r["lo"], 100 * r["hi"]], [y, y], color=(230, 180, 120), width=3)
        if _finite(r.get("ours")):
            ax.scatter([100 * r["ours"]], [y], color=(178, 114, 0), marker="o", size=6)
        if _finite(r.get("thesis")):
            ax.scatter([100 * r["thesis"]], [y], color=THESIS, marker="x", size=7)
    ax.scatter([], [], color=(178, 114, 0), marker="o", size=6, label="ours (95 % CI)")
    ax.scatter([], [], color=THESIS, marker="x", size=7, label="thesis")
    ax.vline(0.0, color=(120, 120, 120))
    ax.set_ylim(0.4, n + 1.9)                          # the top 1.5 rows hold the legend, no claim
    labels = []
    for k, r in zip(numbers, plotted):
        text = r["claim"] if label_chars is None else _short(r["claim"], label_chars)
        labels.append(f"{k}. {text}" if numbered else f"{text} ({r.get('n', 0)} seeds)")
    ax.set_yticks(ys, labels)
    ax.set_xlabel("change [%], difference [pp] or level [%]").legend("upper right")
    fig.plotted = [r["claim"] for r in plotted]
    fig.skipped = skipped
    return fig
