"""``ROOT/PROFILE/index.html``: every figure of a profile's sweeps on one page, with captions.

The page lists, per experiment, every PNG under ``ROOT/PROFILE/EXPERIMENT/figures/`` with the
caption :func:`slamnav.viz.figures.render` stored in ``captions.json`` beside it (what is
plotted, over how many seeds, what the band is), and links each experiment's ``tables.md`` and
the cross-experiment ``summary.md``. Paths are relative, so the page works wherever ROOT is
copied (e.g. ``results/``). Plain HTML, no scripts.
"""

from __future__ import annotations

import html
import json
from pathlib import Path


def _captions(fig_dir: Path) -> dict:
    try:
        return json.loads((fig_dir / "captions.json").read_text())
    except (OSError, ValueError):
        return {}


def gallery_html(root, profile: str) -> str:
    from slamnav.experiments.definitions import EXPERIMENTS
    root = Path(root)
    parts = [f"<!doctype html>\n<html lang='en'><head><meta charset='utf-8'><title>slamnav figures, profile "
             f"{html.escape(profile)}</title><style>body{{font-family:sans-serif;max-width:1100px;margin:auto}}"
             "figure{margin:1.5em 0}img{max-width:100%;border:1px solid #ddd}figcaption{color:#333}</style>"
             f"</head><body>\n<h1>Figures, profile <code>{html.escape(profile)}</code></h1>\n"
             "<p><a href='summary.md'>summary.md</a> (every experiment's verdict) · "
             "<a href='tables.md'>tables.md</a> (thesis vs ours)</p>\n"]
    if profile in ("quick", "tiny"):
        parts.append("<p><strong>Pipeline check, not the thesis's scale:</strong> quick-profile runs are too short "
                     "to learn the task; these figures show that every figure is produced.</p>\n")
    count = 0
    for name, exp in EXPERIMENTS.items():
        fig_dir = root / profile / name / "figures"
        pngs = sorted(fig_dir.glob("*.png"))
        if not pngs:
            continue
        caps = _captions(fig_dir)
        rel = name
        parts.append(f"<h2>{html.escape(name)}: {html.escape(exp.title)} (thesis {html.escape(exp.section)})</h2>\n"
                     f"<p><a href='{rel}/tables.md'>tables.md</a></p>\n")
        for png in pngs:
            cap = caps.get(png.name, "(no caption stored: re-run slamnav figures)")
            parts.append(f"<figure id='{html.escape(name)}-{html.escape(png.stem)}'><img src='{rel}/figures/"
                         f"{html.escape(png.name)}' alt='{html.escape(png.stem)}'><figcaption><code>"
                         f"{html.escape(png.name)}</code>: {html.escape(cap)}</figcaption></figure>\n")
            count += 1
    s2r = sorted((root / profile / "sim2real" / "figures").glob("seed*/*.png"))
    if s2r:                                      # the sim-to-real of §7.5: figures per seed
        parts.append("<h2>sim2real: transfer to the reality-gap robot and Algorithm 9 (thesis §7.5)</h2>\n"
                     "<p><a href='sim2real/tables.md'>tables.md</a></p>\n")
        for png in s2r:
            cap = _captions(png.parent).get(png.name, "(no caption stored: re-run the publish step)")
            rel = f"sim2real/figures/{png.parent.name}/{html.escape(png.name)}"
            parts.append(f"<figure id='sim2real-{png.parent.name}-{html.escape(png.stem)}'><img src='{rel}' "
                         f"alt='{html.escape(png.stem)}'><figcaption><code>{png.parent.name}/{html.escape(png.name)}"
                         f"</code>: {html.escape(cap)}</figcaption></figure>\n")
            count += 1
    if not count:
        parts.append("<p>No figures yet: run <code>slamnav figures ROOT/PROFILE/EXPERIMENT</code>.</p>\n")
    parts.append("</body></html>\n")
    return "".join(parts)


def write_gallery(root, profile: str) -> Path:
    from slamnav.atomic import write_text
    path = Path(root) / profile / "index.html"
    write_text(path, gallery_html(root, profile))
    return path
