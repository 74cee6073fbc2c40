"""Drawing primitives on BGR uint8 canvases, on top of OpenCV.

Everything the figure module draws goes through these few functions: anti-aliased
polylines at sub-pixel precision (solid, dashed or dotted), markers, translucent fills,
text anchored at a point (also rotated by 90° for y-axis labels) and raster pasting.

Coordinates are OpenCV's: ``(x, y)`` in pixels, x to the right, y down, integer values at
pixel centres. Points are passed to OpenCV in fixed point with ``SHIFT`` fractional bits so
that a line between data points lands within 1/16 px of where the axes transform puts it.
"""

from __future__ import annotations

import cv2
import numpy as np

from slamnav.viz.plot_style import FONT

SHIFT = 4
_ONE = 1 << SHIFT
AA = cv2.LINE_AA


def _fixed(pts) -> np.ndarray:
    """Float pixel coordinates (N, 2) -> int32 fixed-point coordinates for OpenCV."""
    return np.round(np.asarray(pts, float) * _ONE).astype(np.int32).reshape(-1, 2)


def finite_runs(mask: np.ndarray) -> list[slice]:
    """Slices of the maximal runs of True in a 1-D boolean mask (NaN gaps split series)."""
    m = np.concatenate([[False], np.asarray(mask, bool), [False]])
    edges = np.flatnonzero(m[1:] != m[:-1])
    return [slice(a, b) for a, b in zip(edges[::2], edges[1::2])]


def _dash_pieces(pts: np.ndarray, on: float, off: float) -> list[np.ndarray]:
    """Cut a polyline into dashes ``on`` px long with ``off`` px gaps, following its path."""
    seg = np.diff(pts, axis=0)
    lens = np.hypot(seg[:, 0], seg[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(lens)])
    total, period = cum[-1], on + off
    pieces = []
    start = 0.0
    while start < total:
        end = min(start + on, total)
        # the polyline between arc lengths start and end: its end points plus the vertices between
        inner = pts[(cum > start) & (cum < end)]
        a = np.array([np.interp(start, cum, pts[:, 0]), np.interp(start, cum, pts[:, 1])])
        b = np.array([np.interp(end, cum, pts[:, 0]), np.interp(end, cum, pts[:, 1])])
        pieces.append(np.vstack([a, inner, b]))
        start += period
    return pieces


def polyline(img: np.ndarray, pts, color, width: int, style: str = "-") -> None:
    """Draw an open polyline through float pixel points; ``style`` is '-', '--' or ':'."""
    pts = np.asarray(pts, float).reshape(-1, 2)
    if len(pts) == 0:
        return
    if len(pts) == 1:
        cv2.circle(img, tuple(_fixed(pts)[0]), max(1, width // 2) * _ONE, color, -1, AA, SHIFT)
        return
    if style == "-":
        pieces = [pts]
    elif style == "--":
        pieces = _dash_pieces(pts, on=4.0 * width + 2, off=2.5 * width + 2)
    elif style == ":":
        pieces = _dash_pieces(pts, on=max(1.0, 0.5 * width), off=1.5 * width + 2)
    else:
        raise ValueError(f"style: expected '-', '--' or ':', got {style!r}")
    cv2.polylines(img, [_fixed(p) for p in pieces], False, color, width, AA, SHIFT)


MARKERS = ("o", "s", "^", "v", "D", "x", "+")


def markers(img: np.ndarray, pts, marker: str, size: float, color) -> None:
    """Draw a marker of diameter ``size`` px at each point ('o', 's', '^', 'v', 'D', 'x', '+')."""
    if marker not in MARKERS:
        raise ValueError(f"marker: expected one of {MARKERS}, got {marker!r}")
    r = size / 2.0
    shapes = {
        "s": np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * 0.85,
        "^": np.array([[0, -1.15], [1, 0.7], [-1, 0.7]]),
        "v": np.array([[0, 1.15], [1, -0.7], [-1, -0.7]]),
        "D": np.array([[0, -1.2], [1, 0], [0, 1.2], [-1, 0]]),
    }
    thick = max(1, int(round(size / 4)))
    for p in np.asarray(pts, float).reshape(-1, 2):
        if not np.all(np.isfinite(p)):
            continue
        if marker == "o":
            cv2.circle(img, tuple(_fixed(p)[0]), int(round(r * _ONE)), color, -1, AA, SHIFT)
        elif marker in shapes:
            cv2.fillPoly(img, [_fixed(p + shapes[marker] * r)], color, AA, SHIFT)
        else:
            arms = [(-1, -1, 1, 1), (-1, 1, 1, -1)] if marker == "x" else [(-1, 0, 1, 0), (0, -1, 0, 1)]
            for ax, ay, bx, by in arms:
                seg = p + np.array([[ax, ay], [bx, by]]) * r
                cv2.polylines(img, [_fixed(seg)], False, color, thick, AA, SHIFT)


def fill_alpha(img: np.ndarray, polygons, color, alpha: float) -> None:
    """Fill polygons (float pixel points) with ``color`` at opacity ``alpha``, anti-aliased.

    Each pixel becomes ``(1 - a) · pixel + a · color`` with ``a = alpha · coverage``.
    Overlapping polygons of one call are filled once (union), not darkened twice.
    """
    mask = np.zeros(img.shape[:2], np.uint8)
    cv2.fillPoly(mask, [_fixed(p) for p in polygons if len(p) >= 3], 255, AA, SHIFT)
    a = (mask.astype(np.float32) * (alpha / 255.0))[..., None]
    if not a.any():
        return
    out = img.astype(np.float32) * (1 - a) + np.asarray(color, np.float32) * a
    img[...] = np.round(out).astype(np.uint8)


def fill_rect(img: np.ndarray, x0: float, y0: float, x1: float, y1: float, color) -> None:
    """Opaque rectangle covering the pixels whose centres lie in [x0, x1] × [y0, y1]."""
    xa, xb = sorted((x0, x1))
    ya, yb = sorted((y0, y1))
    i0, i1 = int(np.ceil(xa - 0.5)), int(np.floor(xb + 0.5))
    j0, j1 = int(np.ceil(ya - 0.5)), int(np.floor(yb + 0.5))
    h, w = img.shape[:2]
    i0, j0, i1, j1 = max(i0, 0), max(j0, 0), min(i1, w), min(j1, h)
    if i1 > i0 and j1 > j0:
        img[j0:j1, i0:i1] = color


def text_size(s: str, size: float, thickness: int = 1) -> tuple[int, int, int]:
    """``(width, height, baseline)`` of a text in pixels (height above the baseline)."""
    (w, h), base = cv2.getTextSize(s, FONT, size, thickness)
    return w, h, base


def put_text(img: np.ndarray, s: str, x: float, y: float, size: float, color,
             thickness: int = 1, ha: str = "left", va: str = "baseline") -> tuple[int, int, int, int]:
    """Write ``s`` with its anchor at ``(x, y)``; returns its box ``(x0, y0, x1, y1)``.

    ``ha`` in {'left', 'center', 'right'}; ``va`` in {'top', 'center', 'baseline', 'bottom'}.
    """
    w, h, base = text_size(s, size, thickness)
    ox = {"left": 0, "center": -w / 2, "right": -w}[ha]
    oy = {"top": h, "center": h / 2, "baseline": 0, "bottom": -base}[va]
    px, py = int(round(x + ox)), int(round(y + oy))
    cv2.putText(img, s, (px, py), FONT, size, color, thickness, AA)
    return px, py - h, px + w, py + base


def put_text_vertical(img: np.ndarray, s: str, cx: float, cy: float, size: float, color,
                      thickness: int = 1, background=(255, 255, 255)) -> None:
    """Write ``s`` rotated 90° counter-clockwise (reading upwards), centred at ``(cx, cy)``.

    The text is drawn on a patch of ``background``, rotated, and composited where it
    differs from the background, so that it never paints a box over what is below.
    """
    w, h, base = text_size(s, size, thickness)
    pad = thickness + 1
    patch = np.full((h + base + 2 * pad, w + 2 * pad, 3), background, np.uint8)
    cv2.putText(patch, s, (pad, pad + h), FONT, size, color, thickness, AA)
    patch = cv2.rotate(patch, cv2.ROTATE_90_COUNTERCLOCKWISE)
    ph, pw = patch.shape[:2]
    x0, y0 = int(round(cx - pw / 2)), int(round(cy - ph / 2))
    H, W = img.shape[:2]
    xa, ya, xb, yb = max(x0, 0), max(y0, 0), min(x0 + pw, W), min(y0 + ph, H)
    if xb <= xa or yb <= ya:
        return
    sub = patch[ya - y0 : yb - y0, xa - x0 : xb - x0]
    ink = np.any(sub != np.asarray(background, np.uint8), axis=2)
    img[ya:yb, xa:xb][ink] = sub[ink]


def raster(img: np.ndarray, bgr: np.ndarray, x0: float, y0: float, x1: float, y1: float) -> None:
    """Paste a BGR array so that its outer edges lie at pixel coordinates x0, x1 and y0, y1.

    Array column ``j`` covers ``x0 + [j, j + 1] · (x1 - x0) / ncols`` (likewise rows, and
    ``x1 < x0`` or ``y1 < y0`` flip the array). Each canvas pixel takes the array cell under
    its centre (nearest neighbour, so a heatmap cell shows exactly its colormap colour);
    an array much larger than its destination is first shrunk by area averaging.
    """
    src = np.asarray(bgr)
    rows, cols = src.shape[:2]
    dw, dh = abs(x1 - x0), abs(y1 - y0)
    if dw < 1 or dh < 1:
        return
    if cols > 1.5 * dw or rows > 1.5 * dh:
        nw, nh = max(1, min(cols, int(np.ceil(dw)))), max(1, min(rows, int(np.ceil(dh))))
        src = cv2.resize(src, (nw, nh), interpolation=cv2.INTER_AREA)
        rows, cols = src.shape[:2]
    H, W = img.shape[:2]
    xa, xb = sorted((x0, x1))
    ya, yb = sorted((y0, y1))
    i = np.arange(max(0, int(np.ceil(xa))), min(W, int(np.floor(xb)) + 1))
    j = np.arange(max(0, int(np.ceil(ya))), min(H, int(np.floor(yb)) + 1))
    if len(i) == 0 or len(j) == 0:
        return
    ci = np.clip(np.floor((i - x0) / (x1 - x0) * cols).astype(int), 0, cols - 1)
    rj = np.clip(np.floor((j - y0) / (y1 - y0) * rows).astype(int), 0, rows - 1)
    img[j[0] : j[-1] + 1, i[0] : i[-1] + 1] = src[rj[:, None], ci[None, :]]
