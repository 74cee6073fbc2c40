"""Grid-world figures for the tabular chapters (book chapters 2 and 3): a value function
as a heatmap over the room, with the greedy policy's arrows and the special cells marked.

A :class:`slamnav.rl.mdp.GridWorld` keeps the text picture it was built from; cell
``(row, col)`` is drawn at ``x = col + 0.5``, ``y = row + 0.5`` with row 0 at the top, as in
the picture. Walls show the style's "bad" colour (grey).
"""

from __future__ import annotations

import cv2
import numpy as np

from slamnav.viz.plot import Figure
from slamnav.viz.plot_style import apply_colormap

__all__ = ["value_grid", "value_figure", "ARROW_COLOR"]

#: BGR colour of the policy arrows.
ARROW_COLOR = (255, 255, 255)

_MARK = {"S": "S", "G": "G", "X": "X"}


def value_grid(world, values) -> np.ndarray:
    """Per-state ``values`` (shape ``(S,)``) laid out on the picture: ``(rows, cols)``, NaN on walls."""
    v = np.asarray(values, dtype=np.float64)
    if v.shape != (len(world.cells),):
        raise ValueError(f"values: expected one value per state, shape ({len(world.cells)},), got {v.shape}")
    grid = np.full((len(world.layout), len(world.layout[0])), np.nan)
    for s, (r, c) in enumerate(world.cells):
        grid[r, c] = v[s]
    return grid


def value_figure(world, values, policy=None, title: str | None = None, width: int = 560,
                 height: int | None = None, vmin=None, vmax=None, label: str = "V(s)") -> np.ndarray:
    """The value heatmap of ``world`` (BGR image), with an arrow per free cell for ``policy``
    (``(S,)`` action indices in :data:`slamnav.rl.mdp.ACTIONS` order) and the letters S, G, X."""
    from slamnav.rl.mdp import ACTIONS

    grid = value_grid(world, values)
    rows, cols = grid.shape
    if height is None:
        height = int(round(width * rows / cols * 0.8)) + 90
    fig = Figure(width, max(height, 160), title=title)
    ax = fig.ax
    ax.heatmap(grid, extent=(0, cols, 0, rows), origin="upper", vmin=vmin, vmax=vmax, colorbar_label=label)
    ax.set_xlim(0, cols)
    ax.set_ylim(0, rows)
    ax.set_xticks([c + 0.5 for c in range(cols)], [str(c) for c in range(cols)])
    ax.set_yticks([r + 0.5 for r in range(rows)], [str(rows - 1 - r) for r in range(rows)])
    finite = grid[np.isfinite(grid)]
    lo = float(finite.min()) if vmin is None else float(vmin)
    hi = float(finite.max()) if vmax is None else float(vmax)
    for (r, c) in world.cells:
        ch = world.layout[r][c]
        if ch in _MARK:   # black on light cells, white on dark ones
            bgr = apply_colormap(np.array([[grid[r, c]]]), lo, hi if hi > lo else lo + 1.0)[0, 0]
            ink = (0, 0, 0) if float(bgr @ [0.114, 0.587, 0.299]) > 110 else (255, 255, 255)
            ax.text(c + 0.08, rows - r - 0.08, _MARK[ch], color=ink, ha="left", va="top")
    img = fig.to_array()
    if policy is None:
        return img
    pol = np.asarray(policy)
    if pol.shape != (len(world.cells),):
        raise ValueError(f"policy: expected one action per state, shape ({len(world.cells)},), got {pol.shape}")
    layout = ax.layout()
    k = fig.scale
    for s, (r, c) in enumerate(world.cells):
        if world.layout[r][c] not in ".S":
            continue
        dr, dc = ACTIONS[int(pol[s])]
        x, y = c + 0.5, rows - r - 0.5
        p0 = ax.to_px(x - 0.3 * dc, y + 0.3 * dr, layout)
        p1 = ax.to_px(x + 0.3 * dc, y - 0.3 * dr, layout)
        cv2.arrowedLine(img, tuple(int(round(float(v))) for v in p0), tuple(int(round(float(v))) for v in p1),
                        ARROW_COLOR, 2 * k, cv2.LINE_AA, tipLength=0.35)
    return img
