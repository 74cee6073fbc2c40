"""The things an axes can hold: lines, bands, scatters, bars, rasters, reference lines, text.

Axes keep their series as records and draw them when the figure renders, so that limits
and ticks can follow all the data. Each record says which data values it covers (for
automatic limits), how it draws itself through the axes' data-to-pixel transform, and how
its legend swatch looks. Records are created by the ``Axes`` methods of the same names;
users hold them only to read back ``color``.

``tf(x, y)`` below maps data arrays to float pixel coordinates of the canvas being drawn.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from slamnav.viz import plot_draw as draw
from slamnav.viz.plot_style import blend


def as_1d(name: str, v) -> np.ndarray:
    """A float vector from array-like data; ValueError naming ``name`` if it is not 1-D."""
    try:
        a = np.asarray(v, float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected numbers, got {type(v).__name__}") from None
    if a.ndim == 0:
        a = a.reshape(1)
    if a.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D sequence, got shape {a.shape}")
    return a


def check_same_length(**arrays) -> None:
    """Raise ValueError naming the argument whose length differs from the first one's."""
    items = list(arrays.items())
    n = len(items[0][1])
    for name, a in items[1:]:
        if len(a) != n:
            raise ValueError(f"{name}: length {len(a)} differs from {items[0][0]}'s {n}")


@dataclass(eq=False)
class Series:
    """Base record: a colour (None for rasters), an optional legend label, the data it covers."""

    color: tuple | None
    label: str | None = None
    xs: np.ndarray = field(default_factory=lambda: np.empty(0))
    ys: np.ndarray = field(default_factory=lambda: np.empty(0))
    sticky_x: tuple = ()
    sticky_y: tuple = ()

    def draw(self, canvas, tf, style, scale) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def swatch(self, img, box, style, scale) -> None:
        """Legend swatch inside ``box = (x0, y0, x1, y1)``: a filled block by default."""
        x0, y0, x1, y1 = box
        draw.fill_rect(img, x0, y0 + 2 * scale, x1, y1 - 2 * scale, self.color)


@dataclass(eq=False)
class Line(Series):
    width: int = 2
    style: str = "-"

    def draw(self, canvas, tf, style, scale):
        px, py = tf(self.xs, self.ys)
        ok = np.isfinite(px) & np.isfinite(py)
        for run in draw.finite_runs(ok):
            draw.polyline(canvas, np.c_[px[run], py[run]], self.color, self.width * scale, self.style)

    def swatch(self, img, box, style, scale):
        x0, y0, x1, y1 = box
        yc = (y0 + y1) / 2
        draw.polyline(img, [[x0, yc], [x1, yc]], self.color, self.width * scale, self.style)


@dataclass(eq=False)
class Band(Series):
    """Shaded interval ``lo(x) <= y <= hi(x)`` at opacity ``alpha`` (e.g. mean ± CI over seeds)."""

    lo: np.ndarray = field(default_factory=lambda: np.empty(0))
    hi: np.ndarray = field(default_factory=lambda: np.empty(0))
    alpha: float = 0.25

    def draw(self, canvas, tf, style, scale):
        x = self.xs[: len(self.lo)]
        _, plo = tf(x, self.lo)
        px, phi = tf(x, self.hi)
        ok = np.isfinite(px) & np.isfinite(plo) & np.isfinite(phi)
        polys = [np.r_[np.c_[px[r], plo[r]], np.c_[px[r], phi[r]][::-1]] for r in draw.finite_runs(ok)]
        draw.fill_alpha(canvas, polys, self.color, self.alpha)

    def swatch(self, img, box, style, scale):
        x0, y0, x1, y1 = box
        draw.fill_rect(img, x0, y0 + 2 * scale, x1, y1 - 2 * scale,
                       blend(self.color, style.background, self.alpha))


@dataclass(eq=False)
class Scatter(Series):
    marker: str = "o"
    size: float = 7

    def draw(self, canvas, tf, style, scale):
        px, py = tf(self.xs, self.ys)
        draw.markers(canvas, np.c_[px, py], self.marker, self.size * scale, self.color)

    def swatch(self, img, box, style, scale):
        x0, y0, x1, y1 = box
        draw.markers(img, [[(x0 + x1) / 2, (y0 + y1) / 2]], self.marker, self.size * scale, self.color)


@dataclass(eq=False)
class Bars(Series):
    """One series of a grouped bar chart: bars of ``width`` (data units) at ``centers``.

    ``xs`` holds the span of all groups (for limits), not the bar positions.
    """

    centers: np.ndarray = field(default_factory=lambda: np.empty(0))
    values: np.ndarray = field(default_factory=lambda: np.empty(0))
    errors: np.ndarray | None = None
    width: float = 0.2
    error_color: tuple = (34, 34, 34)

    def draw(self, canvas, tf, style, scale):
        h = self.width / 2
        for x, v in zip(self.centers, self.values):
            if not np.isfinite(v):
                continue
            (xa, xb), (ya, yb) = tf(np.array([x - h, x + h]), np.array([0.0, v]))
            draw.fill_rect(canvas, xa, ya, xb, yb, self.color)
        if self.errors is None:
            return
        cap = self.width / 4
        for x, v, e in zip(self.centers, self.values, self.errors):
            if not (np.isfinite(v) and np.isfinite(e)):
                continue
            px, py = tf(np.array([x, x, x - cap, x + cap, x - cap, x + cap]),
                        np.array([v - e, v + e, v - e, v - e, v + e, v + e]))
            w = max(1, scale)
            draw.polyline(canvas, np.c_[px[:2], py[:2]], self.error_color, w)
            draw.polyline(canvas, np.c_[px[2:4], py[2:4]], self.error_color, w)
            draw.polyline(canvas, np.c_[px[4:], py[4:]], self.error_color, w)


@dataclass(eq=False)
class Raster(Series):
    """An image or a colour-mapped array filling ``extent = (x0, x1, y0, y1)`` in data units.

    Row 0 of ``bgr`` lies at ``y0`` and column 0 at ``x0``.
    """

    bgr: np.ndarray = field(default_factory=lambda: np.zeros((1, 1, 3), np.uint8))
    extent: tuple = (0.0, 1.0, 0.0, 1.0)

    def draw(self, canvas, tf, style, scale):
        x0, x1, y0, y1 = self.extent
        (px0, px1), (py0, py1) = tf(np.array([x0, x1]), np.array([y0, y1]))
        draw.raster(canvas, self.bgr, px0, py0, px1, py1)


@dataclass(eq=False)
class RefLine(Series):
    """A horizontal (``axis='y'``) or vertical (``axis='x'``) line across the whole axes."""

    value: float = 0.0
    axis: str = "y"
    width: int = 1
    style: str = "--"

    def draw(self, canvas, tf, style, scale):
        h, w = canvas.shape[:2]
        if self.axis == "y":
            _, py = tf(np.array([0.0]), np.array([self.value]))
            pts = [[-2, py[0]], [w + 1, py[0]]]
        else:
            px, _ = tf(np.array([self.value]), np.array([0.0]))
            pts = [[px[0], -2], [px[0], h + 1]]
        draw.polyline(canvas, pts, self.color, self.width * scale, self.style)

    swatch = Line.swatch


@dataclass(eq=False)
class Text(Series):
    """A text anchored at a data point (``ha``/``va`` as in ``plot_draw.put_text``)."""

    text: str = ""
    size: float = 0.4
    ha: str = "left"
    va: str = "baseline"

    def draw(self, canvas, tf, style, scale):
        px, py = tf(self.xs, self.ys)
        draw.put_text(canvas, self.text, px[0], py[0], self.size * scale, self.color,
                      max(1, scale), self.ha, self.va)
