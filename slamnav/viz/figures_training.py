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
from pathlib import Path

import numpy as np

from slamnav.viz import figures_data as D
from slamnav.viz.plot import Figure, palette_color
from slamnav.viz.plot_style import blend

#: from this many seeds per arm up, bands are t-intervals; below, every seed is drawn
FEW_SEEDS = 5
#: more arms than this in a curve figure: one panel per arm
MAX_ARMS_PER_PANEL = 3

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


def seed_lines_color(color) -> tuple:
    """The colour of one seed's thin line: the arm's colour, lightened towards white."""
    return blend(color, (255, 255, 255), 0.45)


def _spread_text(counts: dict, few_text: str = "thin lines: each seed",
                 many_text: str = "band: 95 % t-interval of the mean over seeds") -> str:
    """What the spread shows, given seeds per label: ``few_text`` for labels with fewer than
    FEW_SEEDS seeds, ``many_text`` for the others (each naming its labels when both occur)."""
    few = [k for k, n in counts.items() if n < FEW_SEEDS]
    many = [k for k, n in counts.items() if n >= FEW_SEEDS]
    parts = []
    if few:
        parts.append(few_text + ("" if not many else f" ({', '.join(few)})"))
    if many:
        parts.append(many_text + ("" if not few else f" ({', '.join(many)})"))
    return "; ".join(parts)


def _seeds_text(counts: dict) -> str:
    ns = set(counts.values())
    if len(ns) == 1:
        n = ns.pop()
        return f"{n} seed{'s' * (n != 1)} per arm"
    return "seeds: " + ", ".join(f"{k} {n}" for k, n in counts.items())


def _curve_axes(labels, title, width=800, height=480):
    """One axes for up to MAX_ARMS_PER_PANEL labels, else a grid with one panel per label."""
    if len(labels) <= MAX_ARMS_PER_PANEL or width < 720:
        fig = Figure(width, height, title=title)
        return fig, {lab: fig.ax for lab in labels}
    cols = 3 if len(labels) > 4 else 2
    rows = -(-len(labels) // cols)
    fig = Figure(360 * cols, 300 * rows + 40, rows, cols, title=title)
    for k in range(len(labels), rows * cols):
        fig[k].axis_off()
    return fig, {lab: fig[k] for k, lab in enumerate(labels)}


def _draw_curves(axes: dict, x_y: dict, cols: dict, clip=None, min_runs: int | None = None) -> dict:
    """Per label: seeds' curves (list of (x, y)) → thin per-seed lines (few seeds) or a t-band,
    then the mean line above everything on its axes. With ``min_runs``, the mean and band stop
    where fewer than that many of the label's runs have a value (the seeds' own lines stay).
    Returns seeds per label."""
    counts, means = {}, []
    for label, curves in x_y.items():
        ax, color = axes[label], cols[label]
        n = len(curves)
        counts[label] = n
        grid, values = D.on_common_grid([c[0] for c in curves], [c[1] for c in curves])
        mean, lo, hi, contributing = D.seed_interval(values)
        if min_runs is not None:
            keep = contributing >= min(min_runs, n)
            grid, mean, lo, hi = grid[keep], mean[keep], lo[keep], hi[keep]
        if n < FEW_SEEDS:
            if n > 1:
                for cx, cy in curves:
                    ax.line(cx, cy, color=seed_lines_color(color), width=1)
        else:
            if clip is not None:
                lo, hi = np.clip(lo, *clip), np.clip(hi, *clip)
            ax.band(grid, lo, hi, color=color)
        means.append((ax, grid, mean, f"{label} ({n} seed{'s' * (n > 1)})", color))
    drawn, same = [], []
    for ax, x, mean, label, color in means:               # every mean above every seed line / band
        twin = next((lab for a2, x2, m2, lab in drawn if a2 is ax and len(x2) == len(x) and np.allclose(x2, x)
                     and np.allclose(m2, mean, equal_nan=True)), None)
        # a mean identical to one drawn before would hide it: draw it dashed, and say so
        ax.line(x, mean, label=label, color=color, style="--" if twin else "-")
        if twin:
            same.append(f"{label.split(' (')[0]} coincides with {twin.split(' (')[0]} (drawn dashed)")
        drawn.append((ax, x, mean, label))
    counts["_same"] = same
    return counts


def _share(axes: dict, x_y: dict, ylim=None):
    """Shared limits over small multiples (one axes per label)."""
    if len(set(map(id, axes.values()))) == 1:
        return
    xs = [c[0] for curves in x_y.values() for c in curves]
    lo, hi = min(float(np.nanmin(x)) for x in xs), max(float(np.nanmax(x)) for x in xs)
    if ylim is None:
        ys = [c[1] for curves in x_y.values() for c in curves]
        ylim = (min(float(np.nanmin(y)) for y in ys), max(float(np.nanmax(y)) for y in ys))
        if ylim[0] == ylim[1]:
            ylim = (ylim[0] - 1, ylim[1] + 1)
    for label, ax in axes.items():
        ax.set_xlim(lo, hi if hi > lo else lo + 1).set_ylim(*ylim).set_title(label)


def crash_ratio_figure(runs: Mapping, window: int | None = None, colors: Mapping | None = None,
                       title: str | None = None, width: int = 800, height: int = 480) -> Figure:
    """Crash (collision) ratio over training episodes, Figs. 7.1, 7.5, 7.6, 7.9, 7.14.

    Per run, the ratio at episode e is the fraction of crashed episodes among the ``window``
    episodes ending at e (default :func:`figures_data.default_window` of the longest run); a
    curve starts at episode ``window``, where the window is full. Per label: the mean over
    seeds, with each seed as a thin line (fewer than :data:`FEW_SEEDS` seeds) or the 95 %
    t-band of the mean, clipped to [0, 1]; more than :data:`MAX_ARMS_PER_PANEL` labels get a
    panel each.
    """
    data, notes = _collect(runs, D.read_episodes)
    longest = max(len(e["episode"]) for eps in data.values() for e in eps)
    if longest == 0:
        raise D.MissingData("episodes.csv has no episodes yet")
    window = D.default_window(longest) if window is None else int(window)
    if window < 1:
        raise ValueError(f"window: must be >= 1, got {window}")
    x_y = {}
    for label, eps in data.items():
        curves = []
        for e in eps:
            if len(e["outcome"]) < window:
                notes.append(f"{label}: a run shorter than the {window}-episode window is left out")
                continue
            r = D.rolling_ratio(e["outcome"] == "crashed", window)[window - 1:]
            curves.append((np.arange(window, len(e["outcome"]) + 1, dtype=float), r))
        if curves:
            x_y[label] = curves
    if not x_y:
        raise D.MissingData(f"no run has {window} episodes (the rolling window)")
    cols = label_colors(data, colors)
    fig, axes = _curve_axes(list(x_y), title, width, height)
    counts = _draw_curves(axes, x_y, cols, clip=(0, 1))
    same = counts.pop("_same")
    for ax in set(axes.values()):
        ax.set_ylim(0, 1).set_xlabel("episode").set_ylabel(f"crash ratio, last {window} episodes")
    _share(axes, x_y, (0, 1))
    fig.caption = (f"Crash ratio over the last {window} training episodes (from episode {window}, where the "
                   f"window is full); thick line: mean over seeds; {_spread_text(counts)}; {_seeds_text(counts)}."
                   + "".join(f" {t}." for t in same))
    fig.notes = notes
    return fig


def collision_bars_figure(summary: list[dict], arms=None, metrics=("collisions", "training_steps"),
                          colors: Mapping | None = None, title: str | None = None,
                          width: int | None = None, height: int = 440, aggregate: str = "mean") -> Figure:
    """Collision samples and training steps per arm as bars, Figs. 7.2, 7.4, 7.7, 7.8, 7.15.

    One axes per metric (``summary.json`` keys: ``collisions`` = crashes during training,
    ``training_steps`` = environment steps of the run, ``failed_episodes``, ...); in each, one
    bar per arm at the mean over its seeds with the 95 % t-interval as error bar, the mean
    written above it. ``aggregate="iqm"`` draws the statistic the claim tables report instead:
    the IQM over seeds with its 95 % stratified-bootstrap interval
    (:func:`slamnav.experiments.stats.interval`), every seed as a dot.
    """
    if aggregate not in ("mean", "iqm"):
        raise ValueError(f"aggregate: 'mean' or 'iqm', not {aggregate!r}")
    arms = list(dict.fromkeys(r["arm"] for r in summary)) if arms is None else list(arms)
    if not metrics:
        raise ValueError("metrics: need at least one metric")
    present = [a for a in arms if any(r["arm"] == a for r in summary)]
    if not present:
        raise D.MissingData(f"summary.json has no runs of arm(s) {arms}")
    notes = [f"{a}: no runs in summary.json" for a in arms if a not in present]
    cols = label_colors(present, colors)
    fig = Figure(width or max(360 * len(metrics), 400), height, 1, len(metrics), title=title)
    counts = {}
    for k, metric in enumerate(metrics):
        ax = fig[k]
        means, halves, per_seed, ivals = {}, {}, {}, {}
        for a in present:
            vals = np.array([r.get(metric) for r in summary if r["arm"] == a and r.get(metric) is not None], float)
            vals = vals[np.isfinite(vals)]
            if len(vals) == 0:
                notes.append(f"{a}: no {metric} values")
                means[a], halves[a] = [np.nan], [np.nan]
                continue
            mean, lo, hi, n = D.seed_interval(vals[:, None])
            half = hi[0] - mean[0]
            counts[a] = len(vals)
            if aggregate == "iqm":
                from slamnav.experiments.stats import interval
                p, blo, bhi = interval(vals, "iqm")
                per_seed[a] = vals[:, None]
                means[a], halves[a] = [p], [np.nan]
                if len(vals) >= FEW_SEEDS and bhi > blo:
                    ivals[a] = (blo, bhi)
                continue
            if len(vals) < FEW_SEEDS:
                per_seed[a] = vals[:, None]
                half = np.nan
            means[a], halves[a] = [mean[0]], [half if n[0] >= 2 and half > 0 else np.nan]   # no spread: no bar
        bars = ax.bars([""], means, errors=halves,
                       colors={a: cols[a] for a in present})
        _seed_dots(ax, bars, present, per_seed)
        top = 0.0
        for b, a in zip(bars, present):
            v, e = b.values[0], halves[a][0]
            if a in ivals:                             # an asymmetric (bootstrap) interval
                c, (blo, bhi) = float(b.centers[0]), ivals[a]
                ax.line([c, c], [blo, bhi], color=(40, 40, 40), width=2)
                for yv in (blo, bhi):
                    ax.line([c - 0.08, c + 0.08], [yv, yv], color=(40, 40, 40), width=2)
            if np.isfinite(v):
                above = max(v + (e if np.isfinite(e) else 0), float(np.max(per_seed[a])) if a in per_seed else v,
                            ivals[a][1] * 1.03 if a in ivals else v)
                ax.text(b.centers[0], above, _format(v), ha="center", va="bottom")
                top = max(top, above)
        if top > 0:                                    # room above the bars for the values and the legend
            ax.set_ylim(0, top * (1.25 + 0.1 * len(present) * (k == 0)))
        ax.set_title(METRIC_LABELS.get(metric, metric))
        if k:
            ax.legend(None)
    if aggregate == "iqm":
        spread = ("dots: each seed; error bar: 95 % stratified-bootstrap interval of the IQM"
                  if any(n >= FEW_SEEDS for n in counts.values()) else "dots: each seed")
        fig.caption = (f"{', '.join(METRIC_LABELS.get(m, m) for m in metrics)} per arm over the whole run; bar: IQM "
                       f"over seeds, the statistic of the claim tables (its value written above); {spread}; "
                       f"{_seeds_text(counts)}.")
    else:
        fig.caption = (f"{', '.join(METRIC_LABELS.get(m, m) for m in metrics)} per arm over the whole run; bar: "
                       f"mean over seeds (its value written above); {_bar_spread_text(counts)}; "
                       f"{_seeds_text(counts)}.")
    fig.notes = notes
    return fig


def mean_q_figure(runs: Mapping, colors: Mapping | None = None, title: str | None = None,
                  width: int = 800, height: int = 480, min_runs: int | None = None) -> Figure:
    """Mean batch Q over training steps, Fig. 7.3.

    ``q_values.csv`` holds, every ``q_log_every`` steps, the mean of the minibatch mean Q over
    the updates since the last row (the thesis's solid line, averaged every 1000 steps); the
    mean over seeds is taken at equal training steps (over the seeds that reached them), with
    each seed as a thin line below :data:`FEW_SEEDS` seeds and the 95 % t-band from there up.
    Runs end at different step counts (an episode that reaches its target ends early), so late
    steps have few runs; with ``min_runs`` the mean and band are drawn only where at least
    that many runs of the arm (or all of them, if fewer) reached the step, and the caption says so.
    """
    data, notes = _collect(runs, D.read_q)
    x_y = {}
    for label, qs in data.items():
        qs = [q for q in qs if len(q["total_steps"])]
        if not qs:
            notes.append(f"{label}: q_values.csv has no rows yet")
            continue
        x_y[label] = [(q["total_steps"], q["mean_q"]) for q in qs]
    if not x_y:
        raise D.MissingData("no q_values.csv has rows (the runs stopped before the first logged update)")
    cols = label_colors(data, colors)
    fig, axes = _curve_axes(list(x_y), title, width, height)
    counts = _draw_curves(axes, x_y, cols, min_runs=min_runs)
    same = counts.pop("_same")
    for ax in set(axes.values()):
        ax.set_xlabel("training step").set_ylabel("mean batch Q")
    _share(axes, x_y)
    where = ("" if min_runs is None else
             f" Mean and band are drawn only up to the last step that at least {min_runs} runs of the arm reached.")
    fig.caption = (f"Mean batch Q over training steps (one row per logging interval); thick line: mean over "
                   f"seeds; {_spread_text(counts)}; {_seeds_text(counts)}." + where
                   + "".join(f" {t}." for t in same))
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
    series, errors, per_seed, counts = {}, {}, {}, {}
    for label, ss in data.items():
        _, values = D.on_common_grid([s["episode"] for s in ss], [s["success_ratio"] for s in ss], grid)
        mean, lo, hi, n = D.seed_interval(values)
        series[label], counts[label] = mean, len(ss)
        if len(ss) < FEW_SEEDS:
            errors[label] = np.full(len(mean), np.nan)
            per_seed[label] = values
        else:
            errors[label] = np.where((n >= 2) & (hi > mean), hi - mean, np.nan)
    fig = Figure(max(800, 60 * len(grid) * len(series) // 2), 480, title=title)
    ax = fig.ax
    cols = label_colors(series, colors)
    bars = ax.bars([str(int(g)) for g in grid], series, errors=errors, colors=cols)
    _seed_dots(ax, bars, list(series), per_seed)
    ax.set_ylim(0, 1).set_xlabel("episodes").set_ylabel("success ratio per window")
    fig.caption = (f"Success ratio per window of {int(grid[0]) if len(grid) else 0} training episodes (labelled by "
                   f"the window's last episode); bar: mean over seeds; {_bar_spread_text(counts)}; "
                   f"{_seeds_text(counts)}.")
    fig.notes = notes
    return fig


def _seed_dots(ax, bars, labels, per_seed: dict) -> None:
    """A dark dot per seed on each bar of the labels with few seeds."""
    for b, label in zip(bars, labels):
        if label in per_seed:
            v = per_seed[label]
            for row in v:
                ok = np.isfinite(row)
                if ok.any():
                    ax.scatter(np.asarray(b.centers)[ok], row[ok], color=(40, 40, 40), size=5)


def _bar_spread_text(counts: dict) -> str:
    return _spread_text(counts, "dots: each seed", "error bar: 95 % t-interval of the mean")


def loss_figure(run_dir, title: str | None = None) -> Figure:
    """Train and validation loss of the difference model, Fig. 7.17.

    ``RUN_DIR/sim2real/losses.csv`` (``iteration, epoch, train_loss, val_loss``, one row per
    epoch): both losses against the epoch counted over all iterations, a dashed line where a
    new iteration of the sim-to-real loop starts.
    """
    d = D.read_csv(D.sim2real_files(run_dir) / "losses.csv",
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
    d = D.read_csv(D.sim2real_files(run_dir) / "iterations.csv", {"iteration": int, "mismatch": float},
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
