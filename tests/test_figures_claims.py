"""The results chapter's thesis-vs-ours figure draws each claim where its numbers are."""

import math

import numpy as np

from slamnav.viz.figures_claims import claims_figure

ROWS = [
    dict(claim="collision samples", thesis=-0.396, ours=-0.10, lo=-0.30, hi=0.05, n=3, verdict="inconclusive", unit="%"),
    dict(claim="success, combined - standard", thesis=0.15, ours=0.05, lo=0.0, hi=0.10, n=3, verdict="reproduced", unit="pp"),
    dict(claim="final mean Q, combined - standard", thesis=29.8, ours=3.0, lo=1.0, hi=4.0, n=3, verdict="smaller", unit=""),
    dict(claim="transfer success", thesis=0.74, ours=math.nan, lo=math.nan, hi=math.nan, n=0, verdict="inconclusive",
         unit="ratio"),
]


def _dark(img, xy, radius=2):
    x, y = int(round(xy[0])), int(round(xy[1]))
    patch = img[y - radius:y + radius + 1, x - radius:x + radius + 1].astype(int)
    return patch.sum(axis=2).min() < 200          # some near-black pixel


def test_fraction_claims_drawn_others_listed_as_skipped():
    fig = claims_figure(ROWS, title="t")
    assert fig.plotted == ["collision samples", "success, combined - standard", "transfer success"]
    assert [c for c, _ in fig.skipped] == ["final mean Q, combined - standard"]


def test_thesis_cross_and_our_dot_land_at_their_values():
    fig = claims_figure(ROWS)
    img = fig.to_array()
    ax = fig[0]
    layout = ax.layout()
    # top line = first plotted claim (y = 3 of 3); the thesis cross at -39.6 is black
    assert _dark(img, ax.to_px(-39.6, 3.0, layout))
    assert _dark(img, ax.to_px(74.0, 1.0, layout))                # level claim, thesis only
    dot = ax.to_px(-10.0, 3.0, layout)
    b, g, r = img[int(round(dot[1])), int(round(dot[0]))].astype(int)
    assert (b, g, r) != (255, 255, 255) and b > r              # our colour (blue-ish BGR)
    empty = ax.to_px(50.0, 3.0, layout)                         # nothing drawn there
    assert not _dark(img, empty)


def test_no_rows_still_draws():
    fig = claims_figure([])
    assert fig.plotted == [] and isinstance(fig.to_array(), np.ndarray)


def test_the_legend_covers_no_thesis_marker():
    """A thesis value at the right edge (the exp1 convergence claim's +100 pp) stays visible."""
    rows = [dict(claim="converged by 28 %", thesis=1.0, ours=0.0, lo=-0.43, hi=0.43, n=5, unit="pp"),
            dict(claim="failed episodes", thesis=-0.613, ours=-0.12, lo=-0.43, hi=0.65, n=5, unit="%")]
    fig = claims_figure(rows, width=688, numbered=True, label_chars=30)
    img = fig.to_array()
    ax = fig[0]
    layout = ax.layout()
    x0, y0, x1, y1 = ax.legend_rect()
    for y, r in zip((2.0, 1.0), rows):
        px, py = ax.to_px(100 * r["thesis"], y, layout)
        assert not (x0 <= px <= x1 and y0 <= py <= y1), f"{r['claim']}: thesis marker under the legend"
        assert _dark(img, (px, py))
    assert img.shape[1] == 688
