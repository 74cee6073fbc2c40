"""Figures drawn with OpenCV: axes, series, legends, colour bars, panels, PNG output.

The project draws every figure with OpenCV and numpy (no matplotlib anywhere). This module
is deliberately small and general: a thesis figure is a *composition* of its pieces, not a
new drawing routine. For example

* success ratio per 200 episodes, two arms with bands over seeds:
  one ``Axes``, per arm ``ax.line(episodes, mean, label=arm)`` then
  ``ax.band(episodes, lo, hi)`` (which takes the line's colour);
* collision samples per arm: ``ax.bars(arms, {"collisions": counts}, errors=...)``;
* a reward manifold: ``ax.heatmap(reward, extent=(x0, x1, y0, y1), colormap="diverging")``
  with its colour bar, and a second axes of the same figure for the map term;
* several runs side by side: ``panels([fig_a, fig_b], titles=[...])``.

Pieces:

* ``Figure(width, height, rows, cols, scale, title)``: a canvas of ``width × height``
  logical pixels (``scale=2`` renders twice the pixels with the same layout) holding a
  ``rows × cols`` grid of ``Axes`` (``fig[i]`` or ``fig[r, c]``, row-major).
* ``Axes`` (``plot_axes``): limits (automatic, padded, or ``set_xlim``/``set_ylim``), nice
  ticks (``plot_ticks``), labels, title, light grid, legend; series ``line``, ``band``,
  ``scatter``, ``bars``, ``heatmap`` (+ colour bar), ``image``, ``text``, ``hline``,
  ``vline``; the data-to-pixel transform ``to_px`` that tests can query.
* Style (``plot_style``): the Okabe–Ito palette, cycled so that no two series of one axes
  share a colour; one font (Hershey simplex, anti-aliased); one set of sizes.
* Output: ``to_array`` (BGR uint8, H × W × 3), ``to_png``, ``save_png`` (atomic: a temporary
  file in the target directory, then ``os.replace``), ``show`` (inline in Jupyter, PNG
  bytes elsewhere), ``hstack``/``vstack``/``panels`` to put figures or images side by side.

OpenCV 4 and 5 render text differently (and encode PNGs differently), so compare decoded
pixels or numbers, never PNG bytes, and never rely on the pixels of text.
"""

from __future__ import annotations

import os

import cv2
import numpy as np

from slamnav.atomic import write_bytes
from slamnav.viz import plot_draw as draw
from slamnav.viz.plot_axes import Axes, Layout
from slamnav.viz.plot_style import (
    COLORMAPS,
    DEFAULT_STYLE,
    OKABE_ITO,
    Style,
    apply_colormap,
    blend,
    colormap_index,
    colormap_lut,
    palette_color,
    to_bgr,
)
from slamnav.viz.plot_ticks import auto_limits, nice_step, nice_ticks, tick_labels

__all__ = [
    "Axes", "COLORMAPS", "DEFAULT_STYLE", "Figure", "Layout", "OKABE_ITO", "Style",
    "apply_colormap", "as_array", "auto_limits", "blend", "colormap_index", "colormap_lut",
    "hstack", "nice_step", "nice_ticks", "palette_color", "panels", "save_png", "show",
    "tick_labels", "to_bgr", "to_png", "vstack",
]


class Figure:
    """A ``width × height`` canvas (logical pixels) with a ``rows × cols`` grid of axes.

    Args:
        width, height: size in logical pixels (at least 120 × 80).
        rows, cols: subplot grid; ``fig.axes`` lists the axes row by row.
        scale: integer pixel density (1, or 2 for "retina"); every size scales with it.
        title: optional figure title above all axes.
        style: colours and sizes (``plot_style.Style``).
    """

    def __init__(self, width: int = 800, height: int = 500, rows: int = 1, cols: int = 1,
                 scale: int = 1, title: str | None = None, style: Style = DEFAULT_STYLE):
        for name, v, lo in (("width", width, 120), ("height", height, 80), ("rows", rows, 1),
                            ("cols", cols, 1), ("scale", scale, 1)):
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < lo:
                raise ValueError(f"{name}: must be an int >= {lo}, got {v!r}")
        if scale > 4:
            raise ValueError(f"scale: must be at most 4, got {scale}")
        if not isinstance(style, Style):
            raise ValueError(f"style: expected a plot_style.Style, got {type(style).__name__}")
        self.width, self.height, self.rows, self.cols = int(width), int(height), int(rows), int(cols)
        self.scale, self.title, self.style = int(scale), title, style
        self.axes = [Axes(self, i) for i in range(rows * cols)]

    def __getitem__(self, key) -> Axes:
        if isinstance(key, tuple):
            r, c = key
            if not (0 <= r < self.rows and 0 <= c < self.cols):
                raise IndexError(f"axes ({r}, {c}) outside a {self.rows}×{self.cols} grid")
            return self.axes[r * self.cols + c]
        return self.axes[key]

    @property
    def ax(self) -> Axes:
        """The first (for a 1 × 1 figure: the only) axes."""
        return self.axes[0]

    @property
    def shape(self) -> tuple[int, int, int]:
        """Shape of ``to_array()``: ``(height · scale, width · scale, 3)``."""
        return self.height * self.scale, self.width * self.scale, 3

    def _title_height(self) -> int:
        if not self.title:
            return 0
        k = self.scale
        _, h, base = draw.text_size(self.title, self.style.title_size * k * 1.1, max(1, k))
        return h + base + 2 * self.style.pad * k

    def cell_rect(self, index: int) -> tuple[int, int, int, int]:
        """``(x0, y0, x1, y1)`` of the grid cell of axes ``index`` in array pixels (x1, y1 exclusive)."""
        H, W, _ = self.shape
        top = self._title_height()
        r, c = divmod(index, self.cols)
        xs = np.linspace(0, W, self.cols + 1).round().astype(int)
        ys = np.linspace(top, H, self.rows + 1).round().astype(int)
        return int(xs[c]), int(ys[r]), int(xs[c + 1]), int(ys[r + 1])

    def to_array(self) -> np.ndarray:
        """Render: a new BGR uint8 array of shape ``fig.shape``."""
        img = np.empty(self.shape, np.uint8)
        img[...] = self.style.background
        if self.title:
            k = self.scale
            draw.put_text(img, self.title, self.shape[1] / 2, self._title_height() - self.style.pad * k,
                          self.style.title_size * k * 1.1, self.style.text_color, max(1, k),
                          "center", "bottom")
        for ax in self.axes:
            ax.render(img)
        return img

    def to_png(self) -> bytes:
        return to_png(self)

    def save_png(self, path) -> str:
        """Write the figure as a PNG, atomically; returns the path."""
        return save_png(self, path)

    def show(self):
        return show(self)


# --- arrays, panels, output ------------------------------------------------------------------


def as_array(item) -> np.ndarray:
    """A Figure rendered, or an image checked and made BGR uint8 (grey is expanded)."""
    if isinstance(item, Figure):
        return item.to_array()
    a = np.asarray(item)
    if a.dtype != np.uint8:
        raise ValueError(f"image: expected uint8 pixels (or a Figure), got dtype {a.dtype}")
    if a.ndim == 2:
        return cv2.cvtColor(a, cv2.COLOR_GRAY2BGR)
    if a.ndim == 3 and a.shape[2] == 3:
        return np.ascontiguousarray(a)
    if a.ndim == 3 and a.shape[2] == 4:
        return np.ascontiguousarray(a[..., :3])
    raise ValueError(f"image: expected H×W or H×W×3 pixels, got shape {a.shape}")


def _stack(items, axis: int, gap: int, background) -> np.ndarray:
    arrays = [as_array(it) for it in items]
    if not arrays:
        raise ValueError("items: need at least one figure or image")
    if gap < 0:
        raise ValueError(f"gap: must be >= 0, got {gap}")
    bg = to_bgr(background)
    other = 1 - axis
    size = max(a.shape[other] for a in arrays)
    parts = []
    for i, a in enumerate(arrays):
        pad = [(0, 0), (0, 0), (0, 0)]
        extra = size - a.shape[other]
        pad[other] = (extra // 2, extra - extra // 2)
        parts.append(np.stack([np.pad(a[..., c], pad[:2], constant_values=bg[c]) for c in range(3)], -1))
        if gap and i < len(arrays) - 1:
            shape = [0, 0, 3]
            shape[axis], shape[other] = gap, size
            parts.append(np.full(shape, bg, np.uint8))
    return np.concatenate(parts, axis=axis)


def hstack(items, gap: int = 0, background=(255, 255, 255)) -> np.ndarray:
    """Figures/images left to right, vertically centred on the tallest."""
    return _stack(items, 1, gap, background)


def vstack(items, gap: int = 0, background=(255, 255, 255)) -> np.ndarray:
    """Figures/images top to bottom, horizontally centred on the widest."""
    return _stack(items, 0, gap, background)


def panels(items, titles=None, cols: int | None = None, gap: int = 8, scale: int = 1,
           style: Style = DEFAULT_STYLE) -> np.ndarray:
    """A grid of figures/images (``cols`` per row, default all in one row), each under its title."""
    arrays = [as_array(it) for it in items]
    if not arrays:
        raise ValueError("items: need at least one figure or image")
    if titles is not None and len(titles) != len(arrays):
        raise ValueError(f"titles: {len(titles)} titles for {len(arrays)} panels")
    cols = len(arrays) if cols is None else int(cols)
    if cols < 1:
        raise ValueError(f"cols: must be >= 1, got {cols}")
    if titles is not None:
        k, st = scale, style
        th = max(1, k)
        bands = []
        heights = [draw.text_size(str(t), st.title_size * k, th) for t in titles]
        band_h = max(h + b for _, h, b in heights) + 2 * st.pad * k
        for a, t in zip(arrays, titles):
            band = np.empty((band_h, a.shape[1], 3), np.uint8)
            band[...] = st.background
            draw.put_text(band, str(t), a.shape[1] / 2, band_h - st.pad * k, st.title_size * k,
                          st.text_color, th, "center", "bottom")
            bands.append(np.concatenate([band, a], axis=0))
        arrays = bands
    rows = [hstack(arrays[i : i + cols], gap, style.background) for i in range(0, len(arrays), cols)]
    return vstack(rows, gap, style.background)


def to_png(item) -> bytes:
    """PNG bytes of a Figure or image (compare decoded pixels, never these bytes)."""
    ok, buf = cv2.imencode(".png", as_array(item))
    if not ok:
        raise RuntimeError("cv2.imencode failed to encode the PNG")
    return buf.tobytes()


def save_png(item, path) -> str:
    """Write a Figure or image to ``path`` as PNG, atomically.

    The bytes go to a temporary file in the same directory, are flushed to disk, and the
    file is renamed over ``path`` with ``os.replace``: a reader sees the old file or the new
    one, never half of one. The directory must exist.
    """
    path = os.fspath(path)
    data = to_png(item)
    directory = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(directory):
        raise FileNotFoundError(f"path: directory {directory} does not exist; create it first")
    write_bytes(path, data)
    return path


def _in_notebook() -> bool:
    try:
        from IPython import get_ipython  # lazy: IPython is only needed inside notebooks
    except ImportError:
        return False
    shell = get_ipython()
    return shell is not None and hasattr(shell, "kernel")


def show(item):
    """Display a Figure or image inline in a Jupyter notebook (returns None there);
    elsewhere return its PNG bytes."""
    data = to_png(item)
    if _in_notebook():
        from IPython.display import Image, display

        display(Image(data=data, format="png"))
        return None
    return data
