"""One axes of a figure: data limits, the data-to-pixel transform, ticks, grid, legend.

An ``Axes`` owns a rectangle of its figure (one cell of the subplot grid). Methods named for
a series (``line``, ``band``, ``scatter``, ``bars``, ``heatmap``, ``image``, ``text``,
``hline``, ``vline``) record what to draw; nothing is drawn until the figure renders, so the
limits and ticks can follow all the data. The layout, from the outside in::

    cell ─ pad ─ title ─ plot rectangle (frame, grid, series, legend) ─ colour bar
                 y label, y tick labels, ticks │ x ticks, x tick labels, x label

The plot rectangle spans pixel columns ``left..right`` and rows ``top..bottom`` of the
figure array. With limits ``(x_lo, x_hi)`` and ``(y_lo, y_hi)`` the transform is linear::

    px = left   + (x - x_lo) / (x_hi - x_lo) · (right - left)
    py = bottom - (y - y_lo) / (y_hi - y_lo) · (bottom - top)

(y grows upwards; ``invert_yaxis`` swaps the y limits so it grows downwards, as in images).
``to_px`` returns these coordinates, so tests and callers can find where data landed.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from slamnav.viz import plot_draw as draw
from slamnav.viz import plot_series as S
from slamnav.viz.plot_render import render_axes
from slamnav.viz.plot_style import apply_colormap, colormap_lut, to_bgr
from slamnav.viz.plot_ticks import auto_limits, nice_ticks, tick_labels

LEGEND_LOCS = ("best", "upper right", "upper left", "lower left", "lower right")


@dataclass(frozen=True)
class Layout:
    """Where an axes' parts lie in the figure array, for the current data."""

    left: int
    top: int
    right: int
    bottom: int
    xlim: tuple
    ylim: tuple
    xticks: np.ndarray
    yticks: np.ndarray
    xlabels: list
    ylabels: list


class Axes:
    """A plotting area with limits, ticks, grid, legend and a list of series."""

    def __init__(self, figure, index: int):
        self.figure = figure
        self.index = index
        self.series: list[S.Series] = []
        self.title = self.xlabel = self.ylabel = None
        self._xlim = self._ylim = None
        self._xticks = self._yticks = None  # explicit (values, labels)
        self._grid = True
        self._grid_x = True
        self._legend_loc = "best"
        self._aspect_equal = False
        self._axis_on = True
        self._invert_y = False
        self._colorbar = None  # dict(vmin, vmax, colormap, label)
        self._legend_box = None

    # --- shortcuts -----------------------------------------------------------------------

    @property
    def style(self):
        return self.figure.style

    @property
    def scale(self) -> int:
        return self.figure.scale

    def _next_color(self) -> tuple:
        used = {s.color for s in self.series if s.color is not None}
        i = 0
        while self.style.series_color(i) in used:
            i += 1
        return self.style.series_color(i)

    def _color(self, color) -> tuple:
        return self._next_color() if color is None else to_bgr(color)

    def _add(self, series):
        self.series.append(series)
        return series

    # --- configuration -------------------------------------------------------------------

    def set_title(self, title: str | None):
        self.title = title
        return self

    def set_xlabel(self, label: str | None):
        self.xlabel = label
        return self

    def set_ylabel(self, label: str | None):
        self.ylabel = label
        return self

    def set_xlim(self, lo: float, hi: float):
        """Fix the x limits (``None`` for either returns to automatic limits)."""
        self._xlim = None if lo is None or hi is None else self._check_lim("xlim", lo, hi)
        return self

    def set_ylim(self, lo: float, hi: float):
        """Fix the y limits (``lo`` at the bottom; ``lo > hi`` flips the axis)."""
        self._ylim = None if lo is None or hi is None else self._check_lim("ylim", lo, hi)
        return self

    @staticmethod
    def _check_lim(name, lo, hi):
        lo, hi = float(lo), float(hi)
        if not (np.isfinite(lo) and np.isfinite(hi)) or lo == hi:
            raise ValueError(f"{name}: need two different finite numbers, got ({lo}, {hi})")
        return lo, hi

    def set_xticks(self, values, labels=None):
        """Fixed x ticks (and optionally their labels) instead of the automatic nice ticks."""
        self._xticks = self._check_ticks("xticks", values, labels)
        return self

    def set_yticks(self, values, labels=None):
        self._yticks = self._check_ticks("yticks", values, labels)
        return self

    @staticmethod
    def _check_ticks(name, values, labels):
        v = S.as_1d(name, values)
        if labels is None:
            return v, tick_labels(v)
        labels = [str(s) for s in labels]
        if len(labels) != len(v):
            raise ValueError(f"{name}: {len(labels)} labels for {len(v)} ticks")
        return v, labels

    def grid(self, on: bool = True):
        self._grid = bool(on)
        return self

    def legend(self, loc: str | None = "best"):
        """Where the legend goes (a corner inside the plot, or 'best'); ``None`` hides it."""
        if loc is not None and loc not in LEGEND_LOCS:
            raise ValueError(f"loc: expected one of {LEGEND_LOCS} or None, got {loc!r}")
        self._legend_loc = loc
        return self

    def set_aspect(self, aspect: str):
        """'equal': one data unit has the same pixel length on both axes; 'auto': fill."""
        if aspect not in ("equal", "auto"):
            raise ValueError(f"aspect: expected 'equal' or 'auto', got {aspect!r}")
        self._aspect_equal = aspect == "equal"
        return self

    def axis_off(self):
        """Hide frame, ticks, grid and axis labels (an image panel); the title stays."""
        self._axis_on = False
        return self

    def invert_yaxis(self):
        """y grows downwards (image convention)."""
        self._invert_y = not self._invert_y
        return self

    # --- series --------------------------------------------------------------------------

    def line(self, x, y=None, label=None, color=None, width=None, style="-") -> S.Line:
        """A polyline through ``(x[i], y[i])``; NaNs break it. ``y`` alone plots against 0..n-1."""
        if y is None:
            y, x = x, np.arange(len(np.atleast_1d(x)))
        x, y = S.as_1d("x", x), S.as_1d("y", y)
        S.check_same_length(x=x, y=y)
        if style not in ("-", "--", ":"):
            raise ValueError(f"style: expected '-', '--' or ':', got {style!r}")
        width = self.style.line_width if width is None else int(width)
        if width < 1:
            raise ValueError(f"width: must be >= 1, got {width}")
        return self._add(S.Line(self._color(color), label, x, y, width=width, style=style))

    def band(self, x, lo, hi, color=None, alpha=None, label=None) -> S.Band:
        """A shaded interval between ``lo`` and ``hi`` (e.g. mean ± CI over seeds).

        Without ``color`` it takes the colour of the last line drawn, so ``line`` then
        ``band`` gives a line inside its own band.
        """
        x, lo, hi = S.as_1d("x", x), S.as_1d("lo", lo), S.as_1d("hi", hi)
        S.check_same_length(x=x, lo=lo, hi=hi)
        alpha = self.style.band_alpha if alpha is None else float(alpha)
        if not 0 < alpha <= 1:
            raise ValueError(f"alpha: must be in (0, 1], got {alpha}")
        if color is None:
            lines = [s for s in self.series if isinstance(s, S.Line)]
            color = lines[-1].color if lines else self._next_color()
        return self._add(S.Band(to_bgr(color), label, np.r_[x, x], np.r_[lo, hi],
                                lo=lo, hi=hi, alpha=alpha))

    def scatter(self, x, y, label=None, color=None, marker="o", size=None) -> S.Scatter:
        """Filled markers ('o', 's', '^', 'v', 'D', 'x', '+') of diameter ``size`` px."""
        x, y = S.as_1d("x", x), S.as_1d("y", y)
        S.check_same_length(x=x, y=y)
        if marker not in draw.MARKERS:
            raise ValueError(f"marker: expected one of {draw.MARKERS}, got {marker!r}")
        size = self.style.marker_size if size is None else float(size)
        if not size > 0:
            raise ValueError(f"size: must be > 0, got {size}")
        return self._add(S.Scatter(self._color(color), label, x, y, marker=marker, size=size))

    def bars(self, groups, series: dict, errors: dict | None = None, width: float = 0.8,
             colors: dict | None = None) -> list[S.Bars]:
        """Grouped bars: one group per entry of ``groups``, one bar per series in each group.

        ``series`` maps a series name (its legend label) to one value per group; ``errors``
        optionally maps names to one half-height of an error bar per group. Group ``g``
        spans x in ``g ± width / 2``; its ``k`` bars split that span evenly. The x ticks
        become the group names and y = 0 stays on the axis.
        """
        groups = [str(g) for g in groups]
        if not groups:
            raise ValueError("groups: need at least one group")
        if not series:
            raise ValueError("series: need at least one series")
        if not 0 < width <= 1:
            raise ValueError(f"width: must be in (0, 1], got {width}")
        errors, colors = errors or {}, colors or {}
        for name in list(errors) + list(colors):
            if name not in series:
                raise ValueError(f"errors/colors: {name!r} is not a series name")
        n, k = len(groups), len(series)
        w = width / k
        out = []
        for j, (name, values) in enumerate(series.items()):
            v = S.as_1d(f"series[{name!r}]", values)
            if len(v) != n:
                raise ValueError(f"series[{name!r}]: {len(v)} values for {n} groups")
            e = None
            if name in errors:
                e = np.abs(S.as_1d(f"errors[{name!r}]", errors[name]))
                if len(e) != n:
                    raise ValueError(f"errors[{name!r}]: {len(e)} values for {n} groups")
            xs = np.arange(n) - width / 2 + (j + 0.5) * w
            ys = np.r_[0.0, v] if e is None else np.r_[0.0, v - e, v + e]
            out.append(self._add(S.Bars(
                self._color(colors.get(name)), str(name), np.array([-0.5, n - 0.5]), ys,
                sticky_x=(-0.5, n - 0.5), sticky_y=(0.0,), centers=xs, values=v, errors=e,
                width=w, error_color=self.style.text_color)))
        if self._xticks is None:
            self.set_xticks(np.arange(n), groups)
        self._grid_x = False
        return out

    def heatmap(self, values, extent=None, colormap="viridis", vmin=None, vmax=None,
                colorbar=True, colorbar_label=None, origin="lower") -> S.Raster:
        """A 2-D array shown in colour: cell ``[i, j]`` gets ``colormap((v - vmin) / (vmax - vmin))``.

        ``extent = (x0, x1, y0, y1)`` in data units (default: cell indices); with
        ``origin='lower'`` row 0 lies at ``y0`` (bottom), with 'upper' at ``y1``. NaN cells
        show the style's ``bad_color``. A colour bar on the right shows the mapping. The
        'diverging' colormap defaults to limits symmetric about zero, so zero is white.
        """
        a = np.asarray(values, float)
        if a.ndim != 2 or a.size == 0:
            raise ValueError(f"values: expected a non-empty 2-D array, got shape {a.shape}")
        colormap_lut(colormap)  # validates the name
        if origin not in ("lower", "upper"):
            raise ValueError(f"origin: expected 'lower' or 'upper', got {origin!r}")
        finite = a[np.isfinite(a)]
        lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
        if colormap == "diverging" and vmin is None and vmax is None:
            lo, hi = -max(abs(lo), abs(hi)), max(abs(lo), abs(hi))  # white at zero
        vmin = lo if vmin is None else float(vmin)
        vmax = hi if vmax is None else float(vmax)
        if vmax < vmin:
            raise ValueError(f"vmin/vmax: vmin {vmin} exceeds vmax {vmax}")
        extent = self._check_extent(extent, a.shape)
        bgr = apply_colormap(a, vmin, vmax, colormap, self.style.bad_color)
        if origin == "upper":
            bgr = bgr[::-1]
        if colorbar:
            self._colorbar = dict(vmin=vmin, vmax=vmax, colormap=colormap, label=colorbar_label)
        return self._add(self._raster(bgr, extent))

    def image(self, array, extent=None, origin="upper") -> S.Raster:
        """An image panel (BGR or grey uint8, or floats in [0, 1]).

        Without ``extent`` the axes show pixel coordinates, keep the image's aspect and hide
        the frame and ticks. With ``extent = (x0, x1, y0, y1)`` the image fills that data
        rectangle (row 0 at ``y1`` for ``origin='upper'``, at ``y0`` for 'lower').
        """
        a = np.asarray(array)
        if a.ndim not in (2, 3) or a.size == 0 or (a.ndim == 3 and a.shape[2] not in (1, 3, 4)):
            raise ValueError(f"array: expected an H×W or H×W×{{1,3,4}} image, got shape {a.shape}")
        if a.dtype != np.uint8:
            a = np.round(np.clip(np.asarray(a, float), 0, 1) * 255).astype(np.uint8)
        if a.ndim == 2 or a.shape[2] == 1:
            a = cv2.cvtColor(a.reshape(a.shape[:2]), cv2.COLOR_GRAY2BGR)
        elif a.shape[2] == 4:
            a = np.ascontiguousarray(a[..., :3])
        if extent is None:
            h, w = a.shape[:2]
            self.axis_off().set_aspect("equal")
            if not self._invert_y:
                self.invert_yaxis()
            return self._add(self._raster(a, (0.0, float(w), 0.0, float(h))))
        if origin not in ("lower", "upper"):
            raise ValueError(f"origin: expected 'lower' or 'upper', got {origin!r}")
        extent = self._check_extent(extent, a.shape)
        return self._add(self._raster(a[::-1] if origin == "upper" else a, extent))

    @staticmethod
    def _check_extent(extent, shape):
        if extent is None:
            return (0.0, float(shape[1]), 0.0, float(shape[0]))
        e = tuple(float(v) for v in extent)
        if len(e) != 4 or not all(np.isfinite(e)) or e[0] == e[1] or e[2] == e[3]:
            raise ValueError(f"extent: expected finite (x0, x1, y0, y1) with x0 != x1, y0 != y1, got {extent}")
        return e

    def _raster(self, bgr, extent):
        x0, x1, y0, y1 = extent
        return S.Raster(None, None, np.array([x0, x1]), np.array([y0, y1]),
                        sticky_x=(x0, x1), sticky_y=(y0, y1), bgr=bgr, extent=extent)

    def text(self, x, y, s, color=None, size=None, ha="left", va="baseline") -> S.Text:
        """Text anchored at data point ``(x, y)``; ``ha``/``va`` choose which point of it."""
        if ha not in ("left", "center", "right") or va not in ("top", "center", "baseline", "bottom"):
            raise ValueError(f"ha/va: got {ha!r}/{va!r}")
        color = self.style.text_color if color is None else to_bgr(color)
        size = self.style.label_size if size is None else float(size)
        return self._add(S.Text(color, None, np.array([float(x)]), np.array([float(y)]),
                                text=str(s), size=size, ha=ha, va=va))

    def hline(self, y, color=None, width=1, style="--", label=None) -> S.RefLine:
        """A horizontal reference line at ``y`` across the axes (dark grey unless coloured)."""
        return self._refline("y", y, color, width, style, label)

    def vline(self, x, color=None, width=1, style="--", label=None) -> S.RefLine:
        """A vertical reference line at ``x`` across the axes."""
        return self._refline("x", x, color, width, style, label)

    def _refline(self, axis, v, color, width, style, label):
        if style not in ("-", "--", ":"):
            raise ValueError(f"style: expected '-', '--' or ':', got {style!r}")
        color = self.style.frame_color if color is None else to_bgr(color)
        v = float(v)
        rec = S.RefLine(color, label, value=v, axis=axis, width=int(width), style=style)
        if axis == "y":
            rec.ys = np.array([v])
        else:
            rec.xs = np.array([v])
        return self._add(rec)

    # --- limits, layout and the transform ------------------------------------------------

    def _data_range(self, axis: str):
        vals, sticky = [], []
        for s in self.series:
            v = s.xs if axis == "x" else s.ys
            vals.append(np.asarray(v, float).reshape(-1))
            sticky.extend(s.sticky_x if axis == "x" else s.sticky_y)
        v = np.concatenate(vals) if vals else np.empty(0)
        v = v[np.isfinite(v)]
        if v.size == 0:
            return 0.0, 1.0, ()
        return float(v.min()), float(v.max()), tuple(sticky)

    def get_xlim(self) -> tuple[float, float]:
        """The x limits in use: explicit ones, or the padded data range."""
        if self._xlim is not None:
            return self._xlim
        lo, hi, sticky = self._data_range("x")
        return auto_limits(lo, hi, self.style.data_margin, sticky)

    def get_ylim(self) -> tuple[float, float]:
        """The y limits in use as (value at the bottom, value at the top)."""
        if self._ylim is not None:
            lim = self._ylim
        else:
            lo, hi, sticky = self._data_range("y")
            lim = auto_limits(lo, hi, self.style.data_margin, sticky)
        return (lim[1], lim[0]) if self._invert_y else lim

    def _ticks(self, explicit, lim, length, spacing):
        if explicit is not None:
            v, labels = explicit
            keep = (v >= min(lim) - 1e-12 * abs(lim[1] - lim[0])) & (v <= max(lim) + 1e-12 * abs(lim[1] - lim[0]))
            return v[keep], [lab for lab, k in zip(labels, keep) if k]
        t = nice_ticks(lim[0], lim[1], max(2, int(length // (spacing * self.scale))))
        return t, tick_labels(t)

    def layout(self) -> Layout:
        """Compute the plot rectangle, limits and ticks for the current data and settings."""
        st, k = self.style, self.scale
        pad, tick = st.pad * k, st.tick_length * k
        cx0, cy0, cx1, cy1 = self.figure.cell_rect(self.index)
        th = max(1, k)
        title_h = draw.text_size("Ag", st.title_size * k, th)
        label_h = draw.text_size("Ag", st.label_size * k, th)
        tick_h = draw.text_size("0", st.tick_size * k, th)
        top = cy0 + pad + (title_h[1] + title_h[2] + pad if self.title else 0)
        bottom, left, right = cy1 - pad, cx0 + pad, cx1 - pad
        xlim, ylim = self.get_xlim(), self.get_ylim()
        if self._axis_on:
            bottom -= tick + pad // 2 + tick_h[1] + tick_h[2]
            if self.xlabel:
                bottom -= pad + label_h[1] + label_h[2]
        yt, yl = self._ticks(self._yticks, ylim, bottom - top, st.tick_spacing_y)
        if self._axis_on:
            widest = max([draw.text_size(s, st.tick_size * k, th)[0] for s in yl] or [0])
            left += widest + pad // 2 + tick
            if self.ylabel:
                left += label_h[1] + label_h[2] + pad
        if self._colorbar is not None:
            right -= self._colorbar_margin()
        if self._aspect_equal:
            # one data unit -> the same number of pixels on both axes, centred in the cell
            w, h = right - left, bottom - top
            ux, uy = w / abs(xlim[1] - xlim[0]), h / abs(ylim[1] - ylim[0])
            u = min(ux, uy)
            nw, nh = int(round(u * abs(xlim[1] - xlim[0]))), int(round(u * abs(ylim[1] - ylim[0])))
            left, top = left + (w - nw) // 2, top + (h - nh) // 2
            right, bottom = left + nw, top + nh
            yt, yl = self._ticks(self._yticks, ylim, bottom - top, st.tick_spacing_y)
        xt, xl = self._ticks(self._xticks, xlim, right - left, st.tick_spacing_x)
        if right - left < 4 or bottom - top < 4:
            raise ValueError(f"figure size: axes {self.index} has no room to plot; enlarge width/height")
        return Layout(int(left), int(top), int(right), int(bottom), xlim, ylim, xt, yt, xl, yl)

    def _colorbar_margin(self) -> int:
        st, k, cb = self.style, self.scale, self._colorbar
        th = max(1, k)
        t = nice_ticks(cb["vmin"], cb["vmax"], 5)
        widest = max([draw.text_size(s, st.tick_size * k, th)[0] for s in tick_labels(t)] or [0])
        m = 2 * st.pad * k + st.colorbar_width * k + st.tick_length * k + st.pad * k // 2 + widest
        if cb["label"]:
            lh = draw.text_size("Ag", st.label_size * k, th)
            m += st.pad * k + lh[1] + lh[2]
        return m

    def to_px(self, x, y, layout: Layout | None = None):
        """Data coordinates -> float pixel coordinates ``(px, py)`` in the figure array."""
        L = layout or self.layout()
        x, y = np.asarray(x, float), np.asarray(y, float)
        px = L.left + (x - L.xlim[0]) / (L.xlim[1] - L.xlim[0]) * (L.right - L.left)
        py = L.bottom - (y - L.ylim[0]) / (L.ylim[1] - L.ylim[0]) * (L.bottom - L.top)
        return px, py

    def plot_rect(self) -> tuple[int, int, int, int]:
        """``(left, top, right, bottom)``: pixel columns/rows of the plot frame."""
        L = self.layout()
        return L.left, L.top, L.right, L.bottom

    def get_xticks(self) -> np.ndarray:
        return self.layout().xticks

    def get_yticks(self) -> np.ndarray:
        return self.layout().yticks

    def colorbar_rect(self) -> tuple[int, int, int, int] | None:
        """``(x0, y0, x1, y1)`` of the colour bar's coloured pixels (inclusive), or None."""
        if self._colorbar is None:
            return None
        L = self.layout()
        st, k = self.style, self.scale
        x0 = L.right + 2 * st.pad * k
        return x0, L.top, x0 + st.colorbar_width * k - 1, L.bottom

    def legend_rect(self) -> tuple[int, int, int, int] | None:
        """``(x0, y0, x1, y1)`` of the legend box in the figure array (renders the figure)."""
        self.figure.to_array()
        return self._legend_box

    def render(self, img: np.ndarray) -> None:
        """Draw this axes into the figure array ``img`` (see ``plot_render``)."""
        render_axes(self, img)
