"""Rendering of one axes into its figure's array.

Order, back to front: background, grid at the ticks, the series in the order they were
added (each clipped to the plot rectangle, since it is drawn on a canvas of exactly that
size), the legend, then frame, ticks, tick labels, axis labels, title and colour bar.

The legend lists every series with a label, each with a swatch drawn by the series itself
(a line segment, a marker, a filled block); with ``loc='best'`` it goes to the corner of the
plot where it hides the fewest series pixels.
"""

from __future__ import annotations

import cv2
import numpy as np

from slamnav.viz import plot_draw as draw
from slamnav.viz.plot_style import apply_colormap
from slamnav.viz.plot_ticks import nice_ticks, tick_labels


def render_axes(ax, img: np.ndarray) -> None:
    """Draw axes ``ax`` into the figure array ``img``: grid, series, legend, frame, ticks, labels."""
    L = ax.layout()
    st, k = ax.style, ax.scale
    th = max(1, k)
    canvas = np.empty((L.bottom - L.top + 1, L.right - L.left + 1, 3), np.uint8)
    canvas[...] = st.background

    def tf(x, y):
        px, py = ax.to_px(x, y, L)
        return px - L.left, py - L.top

    if ax._grid and ax._axis_on:
        px, py = tf(L.xticks, L.yticks)
        for p in (px if ax._grid_x else []):
            c = int(round(p))
            cv2.line(canvas, (c, 0), (c, canvas.shape[0] - 1), st.grid_color, st.grid_width * k)
        for p in py:
            r = int(round(p))
            cv2.line(canvas, (0, r), (canvas.shape[1] - 1, r), st.grid_color, st.grid_width * k)
    base = canvas.copy()
    for s in ax.series:
        s.draw(canvas, tf, st, k)
    ax._legend_box = None
    entries = [s for s in ax.series if s.label]
    if entries and ax._legend_loc is not None:
        box = draw_legend(ax, canvas, base, entries)
        ax._legend_box = (box[0] + L.left, box[1] + L.top, box[2] + L.left, box[3] + L.top)
    img[L.top : L.bottom + 1, L.left : L.right + 1] = canvas

    if ax._axis_on:
        fw = st.frame_width * k
        cv2.rectangle(img, (L.left, L.top), (L.right, L.bottom), st.frame_color, fw)
        px, _ = ax.to_px(L.xticks, np.zeros(len(L.xticks)), L)
        _, py = ax.to_px(np.zeros(len(L.yticks)), L.yticks, L)
        tick = st.tick_length * k
        ts = st.tick_size * k
        for p, s in zip(px, L.xlabels):
            c = int(round(p))
            cv2.line(img, (c, L.bottom), (c, L.bottom + tick), st.frame_color, fw)
            draw.put_text(img, s, c, L.bottom + tick + st.pad * k // 2, ts, st.text_color, th, "center", "top")
        for p, s in zip(py, L.ylabels):
            r = int(round(p))
            cv2.line(img, (L.left - tick, r), (L.left, r), st.frame_color, fw)
            draw.put_text(img, s, L.left - tick - st.pad * k // 2, r, ts, st.text_color, th, "right", "center")
        # axis labels sit just outside the tick labels (so they follow an 'equal' aspect plot)
        lh = draw.text_size("Ag", st.label_size * k, th)
        if ax.xlabel:
            _, tick_h, tick_base = draw.text_size("0", ts, th)
            y = L.bottom + tick + st.pad * k // 2 + tick_h + tick_base + st.pad * k
            draw.put_text(img, ax.xlabel, (L.left + L.right) / 2, y, st.label_size * k,
                          st.text_color, th, "center", "top")
        if ax.ylabel:
            widest = max([draw.text_size(s, ts, th)[0] for s in L.ylabels] or [0])
            x = L.left - tick - st.pad * k // 2 - widest - st.pad * k - (lh[1] + lh[2]) / 2
            draw.put_text_vertical(img, ax.ylabel, x, (L.top + L.bottom) / 2, st.label_size * k,
                                   st.text_color, th, st.background)
    if ax.title:
        draw.put_text(img, ax.title, (L.left + L.right) / 2, L.top - st.pad * k,
                      st.title_size * k, st.text_color, th, "center", "bottom")
    if ax._colorbar is not None:
        draw_colorbar(ax, img, L)


def draw_legend(ax, canvas, base, entries):
    """Legend box in a corner of the plot canvas; returns its rectangle in canvas pixels."""
    st, k = ax.style, ax.scale
    th, pad = max(1, k), st.pad * k
    size = st.tick_size * k * 1.05
    sw = 22 * k
    texts = [draw.text_size(s.label, size, th) for s in entries]
    row = max(t[1] + t[2] for t in texts) + pad
    w = pad + sw + pad + max(t[0] for t in texts) + pad
    h = pad // 2 + row * len(entries) + pad // 2
    H, W = canvas.shape[:2]
    corners = {
        "upper right": (W - w - pad, pad), "upper left": (pad, pad),
        "lower left": (pad, H - h - pad), "lower right": (W - w - pad, H - h - pad),
    }
    loc = ax._legend_loc
    if loc == "best":
        # the corner that hides the fewest drawn series pixels
        changed = np.any(canvas != base, axis=2)
        loc = min(corners, key=lambda c: changed[max(corners[c][1], 0) : corners[c][1] + h,
                                                  max(corners[c][0], 0) : corners[c][0] + w].sum())
    x0, y0 = corners[loc]
    x0, y0 = max(0, x0), max(0, y0)
    canvas[y0 : y0 + h, x0 : x0 + w] = st.background
    cv2.rectangle(canvas, (x0, y0), (x0 + w - 1, y0 + h - 1), st.grid_color, max(1, k))
    for i, (s, t) in enumerate(zip(entries, texts)):
        ry = y0 + pad // 2 + i * row
        s.swatch(canvas, (x0 + pad, ry + pad // 2, x0 + pad + sw, ry + row - pad // 2), st, k)
        draw.put_text(canvas, s.label, x0 + pad + sw + pad, ry + row / 2, size, st.text_color, th,
                      "left", "center")
    return x0, y0, x0 + w - 1, y0 + h - 1


def draw_colorbar(ax, img, L):
    """The colour bar right of the plot: one colormap colour per pixel row, vmax at the top."""
    st, k, cb = ax.style, ax.scale, ax._colorbar
    th = max(1, k)
    x0, y0, x1, y1 = ax.colorbar_rect()
    rows = np.arange(y0, y1 + 1)
    vals = cb["vmax"] - (rows - y0) / max(1, y1 - y0) * (cb["vmax"] - cb["vmin"])
    colors = apply_colormap(vals, cb["vmin"], cb["vmax"], cb["colormap"])
    img[y0 : y1 + 1, x0 : x1 + 1] = colors[:, None, :]
    cv2.rectangle(img, (x0 - k, y0 - k), (x1 + k, y1 + k), st.frame_color, k)
    ticks = nice_ticks(cb["vmin"], cb["vmax"], 5)
    span = cb["vmax"] - cb["vmin"] or 1.0
    tick = st.tick_length * k
    right_edge = x1 + tick
    for v, s in zip(ticks, tick_labels(ticks)):
        r = int(round(y1 - (v - cb["vmin"]) / span * (y1 - y0)))
        cv2.line(img, (x1 + k, r), (x1 + k + tick, r), st.frame_color, k)
        box = draw.put_text(img, s, x1 + k + tick + st.pad * k // 2, r, st.tick_size * k, st.text_color,
                            th, "left", "center")
        right_edge = max(right_edge, box[2])
    if cb["label"]:
        lh = draw.text_size("Ag", st.label_size * k, th)
        draw.put_text_vertical(img, cb["label"], right_edge + st.pad * k + (lh[1] + lh[2]) / 2,
                               (y0 + y1) / 2, st.label_size * k, st.text_color, th, st.background)
