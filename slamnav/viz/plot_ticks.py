"""Axis limits, "nice" tick positions and tick labels.

Ticks sit at multiples of a step ``s = m · 10^k`` with ``m`` in {1, 2, 2.5, 5}: the smallest
such step that gives at most the wanted number of intervals. For limits 0..1 and five wanted
intervals the raw step is 0.2, so the ticks are 0, 0.2, ..., 1.0; for 0..2300 the raw step is
460, which rounds up to 500: ticks 0, 500, ..., 2000.

Automatic limits are the data range widened by a margin on each side (5 % by default),
except that the widening never crosses a "sticky" value that the data touches: the edges of
a heatmap or image, and zero under a bar chart. This keeps bars standing on the x axis and
heatmaps filling their axes.
"""

from __future__ import annotations

import math

import numpy as np

NICE_MANTISSAS = (1.0, 2.0, 2.5, 5.0, 10.0)


def nice_step(span: float, intervals: int = 5) -> tuple[float, int]:
    """The nice step for a range of width ``span`` cut into at most ``intervals`` pieces.

    Returns ``(mantissa, exponent)`` with the step equal to ``mantissa · 10^exponent``.
    """
    if not (span > 0 and math.isfinite(span)):
        raise ValueError(f"span: must be finite and > 0, got {span}")
    if intervals < 1:
        raise ValueError(f"intervals: must be >= 1, got {intervals}")
    raw = span / intervals
    exponent = math.floor(math.log10(raw))
    ratio = raw / 10.0**exponent
    for m in NICE_MANTISSAS:
        if m >= ratio * (1 - 1e-9):
            if m == 10.0:
                return 1.0, exponent + 1
            return m, exponent
    return 1.0, exponent + 1  # unreachable: ratio < 10


def _scaled(k: int, mantissa: float, exponent: int) -> float:
    # k · m · 10^e, dividing for negative exponents so that 3 · 2 / 10 gives 0.6 exactly.
    return k * mantissa * 10.0**exponent if exponent >= 0 else k * mantissa / 10.0 ** (-exponent)


def nice_ticks(lo: float, hi: float, intervals: int = 5) -> np.ndarray:
    """Tick values inside ``[min(lo, hi), max(lo, hi)]`` at a nice step (see module doc)."""
    a, b = min(lo, hi), max(lo, hi)
    if not b > a:
        return np.array([a], float)
    m, e = nice_step(b - a, intervals)
    step = _scaled(1, m, e)
    k0 = math.ceil(a / step - 1e-9)
    k1 = math.floor(b / step + 1e-9)
    ticks = [_scaled(k, m, e) for k in range(k0, k1 + 1)]
    return np.array([0.0 if t == 0 else t for t in ticks], float)


def _decimals(values: np.ndarray, limit: int = 10) -> int:
    """Fewest decimals that write every value exactly (to 1e-6 of the step)."""
    if len(values) < 2:
        return 0 if len(values) == 0 or float(values[0]).is_integer() else 3
    tol = abs(values[1] - values[0]) * 1e-6
    for d in range(limit + 1):
        if np.all(np.abs(np.round(values, d) - values) <= tol):
            return d
    return limit


def tick_labels(values) -> list[str]:
    """Labels for tick values: one number format for the whole axis.

    Equal decimals on all labels (0.0, 0.2, ..., 1.0); ``k`` / ``M`` suffixes once the
    largest tick reaches 10 000 / 1 000 000 (0, 50k, 100k); scientific notation for
    steps below 1e-4.
    """
    v = np.asarray(values, float)
    if len(v) == 0:
        return []
    big = float(np.max(np.abs(v)))
    step = float(np.min(np.diff(v))) if len(v) > 1 else max(big, 1.0)
    if 0 < step < 1e-4 or big >= 1e12:
        return [f"{x:.3g}" for x in v]
    unit, div = "", 1.0
    if big >= 1e6:
        unit, div = "M", 1e6
    elif big >= 1e4:
        unit, div = "k", 1e3
    scaled = v / div
    d = _decimals(scaled)
    out = []
    for x in scaled:
        x = 0.0 if round(x, d) == 0 else x
        out.append("0" if (x == 0 and unit) else f"{x:.{d}f}{unit}")
    return out


def auto_limits(lo: float, hi: float, margin: float = 0.05, sticky=()) -> tuple[float, float]:
    """Data range ``[lo, hi]`` widened by ``margin · (hi - lo)`` each side, not past a sticky value.

    A sticky value ``s`` with ``lo - pad < s <= lo`` stops the lower edge at ``s`` (likewise
    the upper edge). A degenerate range ``lo == hi`` becomes ``lo ± max(|lo| · 0.1, 0.5)``.
    """
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return 0.0, 1.0
    if hi < lo:
        lo, hi = hi, lo
    if hi == lo:
        half = max(abs(lo) * 0.1, 0.5)
        return lo - half, hi + half
    pad = margin * (hi - lo)
    new_lo, new_hi = lo - pad, hi + pad
    for s in sticky:
        if new_lo < s <= lo:
            new_lo = s
        if hi <= s < new_hi:
            new_hi = s
    return float(new_lo), float(new_hi)
