"""Several paths over one arena, each in its own colour (book chapter 11: the simulated and the
"real" robot's trajectories to the same target, as in thesis Figs. 7.16 and 7.18)."""

from __future__ import annotations

import cv2
import numpy as np

from slamnav.viz.scene import SceneTransform, draw_scene

__all__ = ["SIM_RED", "REAL_GREEN", "paths_image"]

#: BGR colours of the thesis's figures: red for the simulated robot, green for the real one.
SIM_RED, REAL_GREEN = (40, 40, 215), (60, 160, 40)


def paths_image(layout, paths, target=None, px_per_m: float = 60.0, width: int = 2) -> np.ndarray:
    """The arena with each ``(path, bgr_colour)`` of ``paths`` drawn as a polyline (later ones on
    top); ``path`` is an (N, 2) or (N, 3) array of positions in metres."""
    img = draw_scene(layout, target=target, px_per_m=px_per_m)
    tf = SceneTransform(layout.bounds, px_per_m)
    for path, color in paths:
        p = np.asarray(path, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] < 2 or len(p) == 0:
            raise ValueError(f"paths: each path must be (N, 2) or (N, 3) positions, got shape {p.shape}")
        if len(p) > 1:
            cv2.polylines(img, [tf.ipx(p[:, 0], p[:, 1])], False, tuple(int(c) for c in color), width, cv2.LINE_AA)
    return img
