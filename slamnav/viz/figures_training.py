"""Figures of training metrics (thesis §7.1–7.4): crash ratio over episodes, collision samples
and training steps per arm, mean batch Q over training steps, success ratio per window; and
the sim-to-real learning curves (§7.5: the difference model's train and validation loss).

Every function takes *runs*, a mapping ``label -> sequence of run directories`` (one label per
arm, one directory per seed; a single run is ``{"run": [path]}``), or the sweep's
``summary.json`` rows, and returns a :class:`slamnav.viz.plot.Figure`. Lines are means over
seeds and bands/error bars their 95 % t-intervals (:func:`figures_data.seed_interval`); a
label keeps its colour across the figures of a sweep when the same ``colors`` are passed.
Seeds whose files are missing are left out and listed in ``fig.notes``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from slamnav.viz import figures_data as D
from slamnav.viz.plot import Figure, palette_color

METRIC_LABELS = {
    "collisions": "collision samples",
    "training_steps": "training steps",
    "failed_episodes": "failed episodes",
    "episodes_to_converge": "episodes to converge",
    "final_mean_q": "final mean batch Q",
    "eval_success_ratio": "evaluation success ratio",
}


def label_colors(labels, colors: Mapping | None = None) -> dict:
    """A colour per label: the given ones, else the palette in the labels' order."""
    colors = dict(colors or {})
    return {lab: colors.get(lab, palette_color(i)) for i, lab in enumerate(labels)}


def _collect(runs: Mapping, reader) -> tuple[dict, list[str]]:
    """``label -> [reader(run_dir), ...]`` over the runs whose files exist, and notes on the
    rest; MissingData if no run of any label has the data."""
    out, notes, reasons = {}, [], []
    for label, dirs in runs.items():
        got = []
        for d in dirs:
            try:
                got.append(reader(d))
            except D.MissingData as e:
                reasons.append(str(e))
        if got:
            out[label] = got
        if len(got) < len(dirs):
            notes.append(f"{label}: {len(dirs) - len(got)} of {len(dirs)} runs lack the data")
    if not out:
        raise D.MissingData("; ".join(reasons) if reasons else "no runs given")
    return out, notes


def _format(v: float) -> str:
    return f"{v:,.0f}" if abs(v) >= 100 else f"{v:.3g}"


def crash_ratio_figure(runs: Mapping, window: int | None = None, colors: Mapping | None = None,
                       title: str | None = None) -> Figure:
    """Crash (collision) ratio over training episodes, Figs. 7.1, 7.5, 7.6, 7.9, 7.14.

    Per run, the ratio at episode e is the fraction of crashed episodes among the last
    ``window`` ones (:func:`figures_data.rolling_ratio`; default :func:`figures_data.default_window`
    of the longest run); per label the line is the mean over seeds and the band its 95 %
    t-interval, clipped to [0, 1].
    """
    data, notes = _collect(runs, D.read_episodes)
    longest = max(len(e["episode"]) for eps in data.values() for e in eps)
    if longest == 0:
        raise D.MissingData("episodes.csv has no episodes yet")
    window = D.default_window(longest) if window is None else int(window)
    if window < 1:
        raise ValueError(f"window: must be >= 1, got {window}")
    fig = Figure(800, 480, title=title)
    ax = fig.ax
    cols = label_colors(data, colors)
    lines = []
    for label, eps in data.items():
        curves = [D.rolling_ratio(e["outcome"] == "crashed", window) for e in eps]
        mean, lo, hi, _ = D.seed_interval(D.stack_aligned(curves))
        x = np.arange(1, len(mean) + 1)
        ax.band(x, np.clip(lo, 0, 1), np.clip(hi, 0, 1), color=cols[label])
        lines.append((x, mean, f"{label} ({len(eps)} seed{'s' * (len(eps) > 1)})", cols[label]))
    for x, mean, label, color in lines:                  # every line above every band
        ax.line(x, mean, label=label, color=color)
    ax.set_ylim(0, 1).set_xlabel("episode").set_ylabel(f"crash ratio, last {window} episodes")
    fig.notes = notes
    return fig


def collision_bars_figure(summary: list[dict], arms=None, metrics=("collisions", "training_steps"),
                          colors: Mapping | None = None, title: str | None = None) -> Figure:
    """Collision samples and training steps per arm as bars, Figs. 7.2, 7.4, 7.7, 7.8, 7.15.

    One axes per metric (``summary.json`` keys: ``collisions`` = crashes during training,
    ``training_steps`` = environment steps of the run, ``failed_episodes``, ...); in each, one
    bar per arm at the mean over its seeds with the 95 % t-interval as error bar, the mean
    written above it.
    """
    arms = list(dict.fromkeys(r["arm"] for r in summary)) if arms is None else list(arms)
    if not metrics:
        raise ValueError("metrics: need at least one metric")
    present = [a for a in arms if any(r["arm"] == a for r in summary)]
    if not present:
        raise D.MissingData(f"summary.json has no runs of arm(s) {arms}")
    notes = [f"{a}: no runs in summary.json" for a in arms if a not in present]
    cols = label_colors(present, colors)
    fig = Figure(max(360 * len(metrics), 400), 440, 1, len(metrics), title=title)
    for k, metric in enumerate(metrics):
        ax = fig[k]
        means, halves = {}, {}
        for a in present:
            vals = np.array([r.get(metric) for r in summary if r["arm"] == a and r.get(metric) is not None], float)
            vals = vals[np.isfinite(vals)]
            if len(vals) == 0:
                notes.append(f"{a}: no {metric} values")
                means[a], halves[a] = [np.nan], [np.nan]
                continue
            mean, lo, hi, n = D.seed_interval(vals[:, None])
            half = hi[0] - mean[0]
            means[a], halves[a] = [mean[0]], [half if n[0] >= 2 and half > 0 else np.nan]   # no spread: no bar
        bars = ax.bars([""], means, errors=halves,
                       colors={a: cols[a] for a in present})
        for b, a in zip(bars, present):
            v, e = b.values[0], halves[a][0]
            if np.isfinite(v):
                ax.text(b.centers[0], v + (e if np.isfinite(e) else 0), _format(v), ha="center", va="bottom")
        ax.set_title(METRIC_LABELS.get(metric, metric))
        if k:
            ax.legend(None)
    fig.notes = notes
    return fig


def mean_q_figure(runs: Mapping, colors: Mapping | None = None, title: str | None = None) -> Figure:
    """Mean batch Q over training steps, Fig. 7.3.

    ``q_values.csv`` holds, every ``q_log_every`` steps, the mean of the minibatch mean Q over
    the updates since the last row (the thesis's solid line, averaged every 1000 steps); seeds
    are matched at equal training steps, so the band covers the steps that several seeds reached.
    """
    data, notes = _collect(runs, D.read_q)
    fig = Figure(800, 480, title=title)
    ax = fig.ax
    cols = label_colors(data, colors)
    lines = []
    for label, qs in data.items():
        qs = [q for q in qs if len(q["total_steps"])]
        if not qs:
            notes.append(f"{label}: q_values.csv has no rows yet")
            continue
        grid, values = D.on_common_grid([q["total_steps"] for q in qs], [q["mean_q"] for q in qs])
        mean, lo, hi, _ = D.seed_interval(values)
        ax.band(grid, lo, hi, color=cols[label])
        lines.append((grid, mean, label, cols[label]))
    for x, mean, label, color in lines:                  # every line above every band
        ax.line(x, mean, label=label, color=color)
    if not lines:
        raise D.MissingData("no q_values.csv has rows (the runs stopped before the first logged update)")
    ax.set_xlabel("training step").set_ylabel("mean batch Q")
    fig.notes = notes
    return fig


def success_ratio_figure(runs: Mapping, colors: Mapping | None = None, title: str | None = None) -> Figure:
    """Success ratio per window of episodes during training, Tables 7.1–7.3 and 7.5 as a figure.

    One group of bars per window (labelled by its last episode, like the tables' rows), one bar
    per label at the mean over seeds of ``success_ratio.csv``, with 95 % t-interval error bars.
    """
    data, notes = _collect(runs, D.read_success)
    data = {k: [s for s in v if len(s["episode"])] for k, v in data.items()}
    data = {k: v for k, v in data.items() if v}
    if not data:
        raise D.MissingData("no success_ratio.csv has rows (runs shorter than one success window)")
    grid, _ = D.on_common_grid([s["episode"] for v in data.values() for s in v],
                               [s["success_ratio"] for v in data.values() for s in v])
    series, errors = {}, {}
    for label, ss in data.items():
        _, values = D.on_common_grid([s["episode"] for s in ss], [s["success_ratio"] for s in ss], grid)
        mean, lo, hi, n = D.seed_interval(values)
        series[label] = mean
        errors[label] = np.where((n >= 2) & (hi > mean), hi - mean, np.nan)
    fig = Figure(max(800, 60 * len(grid) * len(series) // 2), 480, title=title)
    ax = fig.ax
    cols = label_colors(series, colors)
    ax.bars([str(int(g)) for g in grid], series, errors=errors, colors=cols)
    ax.set_ylim(0, 1).set_xlabel("episodes").set_ylabel("success ratio per window")
    fig.notes = notes
    return fig


def loss_figure(run_dir, title: str | None = None) -> Figure:
    """Train and validation loss of the difference model, Fig. 7.17.

    ``RUN_DIR/sim2real/losses.csv`` (``iteration, epoch, train_loss, val_loss``, one row per
    epoch): both losses against the epoch counted over all iterations, a dashed line where a
    new iteration of the sim-to-real loop starts.
    """
    from pathlib import Path
    d = D.read_csv(Path(run_dir) / "sim2real" / "losses.csv",
                   {"iteration": int, "epoch": int, "train_loss": float, "val_loss": float})
    if len(d["epoch"]) == 0:
        raise D.MissingData("sim2real/losses.csv has no rows")
    order = np.lexsort((d["epoch"], d["iteration"]))
    it = d["iteration"][order]
    x = np.arange(1, len(order) + 1, dtype=float)
    starts = np.flatnonzero(np.diff(it)) + 1              # first row of each later iteration
    # a NaN between iterations breaks the lines there: each iteration trains a new model
    xs = np.insert(x, starts, x[starts] - 0.5)
    fig = Figure(800, 480, title=title)
    ax = fig.ax
    ax.line(xs, np.insert(d["train_loss"][order], starts, np.nan), label="train")
    ax.line(xs, np.insert(d["val_loss"][order], starts, np.nan), label="validation")
    for k in starts:
        ax.vline(x[k] - 0.5)
    single = len(np.unique(it)) == 1
    ax.set_xlabel("epoch" if single else "epoch (all iterations; dashed: next iteration)").set_ylabel("loss")
    fig.notes = []
    return fig


def sim2real_iterations_figure(run_dir, title: str | None = None) -> Figure:
    """Trajectory mismatch and success ratio per iteration of the sim-to-real loop (Algorithm 9,
    §6.3.1, §7.5; the thesis reports three iterations), from ``RUN_DIR/sim2real/iterations.csv``:
    ``mismatch`` (π_K real vs π_K simulated) and, if present, ``mismatch_reference`` (π_K real vs
    π_0 simulated); the success ratio(s) ``success_ratio`` or ``real_success``/``sim_success``."""
    from pathlib import Path
    d = D.read_csv(Path(run_dir) / "sim2real" / "iterations.csv", {"iteration": int, "mismatch": float},
                   {"mismatch_reference": float, "success_ratio": float, "real_success": float,
                    "sim_success": float})
    if len(d["iteration"]) == 0:
        raise D.MissingData("sim2real/iterations.csv has no rows")
    order = np.argsort(d["iteration"], kind="stable")
    x = d["iteration"][order]
    fig = Figure(900, 420, 1, 2, title=title)
    panels = ((fig[0], "trajectory mismatch [m]", (("mismatch", "real vs sim, same policy"),
                                                   ("mismatch_reference", "real vs sim policy 0"))),
              (fig[1], "success ratio", (("success_ratio", "success"), ("real_success", "real"),
                                         ("sim_success", "simulated"))))
    for ax, ylabel, keys in panels:
        for key, label in keys:
            if key in d:
                line = ax.line(x, d[key][order], label=label)
                ax.scatter(x, d[key][order], color=line.color)
        ax.set_xticks(x).set_xlabel("iteration").set_ylabel(ylabel)
    fig[1].set_ylim(0, 1)
    fig.notes = []
    return fig
