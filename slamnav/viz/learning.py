"""Learning curves over seeds for the book's small live runs (chapters 3 and 4).

:func:`smooth` is a trailing moving average (the first ``window - 1`` points average what
exists so far, so the curve starts at episode 0); :func:`learning_curve_figure` draws, per
method, the mean over seeds of the smoothed curves and a band from the lowest to the highest
seed, so the spread between seeds stays visible.
"""

from __future__ import annotations

import numpy as np

from slamnav.viz.plot import Figure

__all__ = ["smooth", "learning_curve_figure"]


def smooth(values, window: int) -> np.ndarray:
    """Trailing mean over ``window`` points along the last axis (shorter at the start)."""
    v = np.asarray(values, dtype=np.float64)
    if not (isinstance(window, int) and window >= 1):
        raise ValueError(f"window: must be a positive int, got {window!r}")
    c = np.cumsum(v, axis=-1)
    out = c.copy()
    out[..., window:] = c[..., window:] - c[..., :-window]
    n = np.minimum(np.arange(1, v.shape[-1] + 1), window)
    return out / n


def learning_curve_figure(curves: dict, window: int = 20, title: str | None = None,
                          xlabel: str = "episode", ylabel: str = "return", width: int = 640,
                          height: int = 360, reference: float | None = None,
                          reference_label: str = "optimum") -> Figure:
    """``curves``: label -> array (seeds, episodes) of per-episode values. One line (mean over
    seeds of the ``window``-smoothed curves) and one min-max band per label; ``reference``
    draws a dashed horizontal line (e.g. the optimal return from dynamic programming)."""
    if not curves:
        raise ValueError("curves: need at least one labelled (seeds, episodes) array")
    fig = Figure(width, height, title=title)
    ax = fig.ax
    for label, arr in curves.items():
        a = np.atleast_2d(np.asarray(arr, dtype=np.float64))
        if a.ndim != 2 or a.shape[1] == 0:
            raise ValueError(f"curves[{label!r}]: expected (seeds, episodes), got shape {a.shape}")
        s = smooth(a, window)
        x = np.arange(a.shape[1])
        ax.line(x, s.mean(axis=0), label=f"{label} ({a.shape[0]} seed{'s' if a.shape[0] > 1 else ''})")
        if a.shape[0] > 1:
            ax.band(x, s.min(axis=0), s.max(axis=0))
    if reference is not None:
        ax.hline(float(reference), label=reference_label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel if window == 1 else f"{ylabel} (mean of {window})")
    ax.legend()
    return fig
