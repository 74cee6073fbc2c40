"""How the published tables print numbers, shared by the experiment tables
(:mod:`slamnav.experiments.tables`) and the sim-to-real tables
(:mod:`slamnav.experiments.sim2real_tables`). No imports from either: both depend on this.
"""

from __future__ import annotations

import math

QUICK_NOTE = ("> **Pipeline check, not the thesis's scale.** Quick-profile runs are a few dozen short "
              "episodes on small networks: they show that every experiment runs end to end and that "
              "these tables are produced, and say nothing about the thesis's claims.\n\n")


def nan(v) -> bool:
    return v is None or (isinstance(v, float) and math.isnan(v))


def _pct(x: float) -> str:
    """A percentage with as many decimals as it needs, up to two (1.5, 21.5, 32.03, 82):
    the thesis's values print as the thesis prints them."""
    for d in (0, 1, 2):
        if abs(round(x, d) - x) < 1e-9:
            return f"{x:.{d}f}"
    return f"{x:.1f}"


def fmt(v, unit: str) -> str:
    """A number as the tables print it: "%" a relative change, "pp" percentage points,
    "ratio" a level in %, "" a plain number. Levels and thesis values keep their printed
    precision (1.5 %, not 2 %); our own estimates print with at most one decimal. A negative
    number takes the minus sign (U+2212) the thesis prints, not a hyphen."""
    if nan(v):
        return "—"
    if math.isinf(v):
        return "∞" if v > 0 else "−∞"
    if unit == "%":
        text = f"{100 * v:+.1f} %"
    elif unit == "ratio":
        text = f"{_pct(100 * v)} %"
    elif unit == "pp":
        text = f"{100 * v:+.1f} pp"
    else:
        text = f"{v:,.0f}".replace(",", " ") if abs(v) >= 1000 else f"{v:.3g}"
    return "−" + text[1:] if text.startswith("-") else text
