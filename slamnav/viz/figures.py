"""The thesis's figures from our runs: which figure each run or sweep directory supports, and
rendering them all to PNG (``slamnav figures RUN_OR_SWEEP_DIR``).

Figure types (each a function from run or sweep data to a :class:`slamnav.viz.plot.Figure`,
composed of the plot pieces; see :mod:`figures_training` and :mod:`figures_maps`):

=============================  ===========================================  ======================
function                       what                                         thesis
=============================  ===========================================  ======================
``reward_manifold_figure``     r_exp, the map term, their sum as heatmaps    Figs. 6.3, 6.5
``reward_evolution_figure``    the manifold as the map grows surer           Fig. 6.4
``crash_ratio_figure``         rolling crash ratio per arm, band over seeds  Figs. 7.1, 7.5, 7.6,
                                                                            7.9, 7.14
``collision_bars_figure``      collision samples, training steps per arm     Figs. 7.2, 7.4, 7.7,
                                                                            7.8, 7.15
``mean_q_figure``              mean batch Q over training steps              Fig. 7.3
``success_ratio_figure``       success ratio per window of episodes          Tables 7.1-7.3, 7.5
``evaluation_targets_figure``  evaluation targets reached / failed on a map  Figs. 7.10, 7.12
``trajectories_figure``        two approaches' paths to the same targets     Fig. 7.11
``tour_figure``                the waypoint tour                             Fig. 7.13
``sim_vs_real_figure``         simulated vs "real" trajectories              Figs. 7.16, 7.18
``loss_figure``                difference model train / validation loss      Fig. 7.17
=============================  ===========================================  ======================

:func:`run_figures` and :func:`sweep_figures` list what a directory can give, as
:class:`Planned` figures (a file name, the thesis number, and how to build it);
:func:`render` builds each, writes it atomically and reports what was written, what was
skipped for want of data (and why), and what failed on malformed data. A sweep directory
(``ROOT/PROFILE/EXPERIMENT``, with ``summary.json``) gets the thesis's figures of its
experiment, each comparing the arms the thesis compares; a run directory (with
``config.toml``) gets the figures of one run.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

from slamnav.config import ConfigError
from slamnav.experiments.definitions import EXPERIMENTS
from slamnav.rewards import ExpDistanceReward
from slamnav.sim.layout import LayoutError
from slamnav.viz import figures_data as D
from slamnav.viz.figures_data import FigureDataError, MissingData
from slamnav.viz.figures_maps import (FAILED, REACHED, TARGET, THESIS_TARGET, evaluation_targets_figure,
                                      manifold_map_term, probabilities_from_layout, revealed_probabilities,
                                      reward_evolution_figure, reward_manifold, reward_manifold_figure,
                                      scene_axes, sim_vs_real_figure, tour_figure, trajectories_figure)
from slamnav.viz.figures_training import (collision_bars_figure, crash_ratio_figure, label_colors,
                                          loss_figure, mean_q_figure, sim2real_iterations_figure,
                                          success_ratio_figure)
from slamnav.viz.plot import save_png

__all__ = [
    "FAILED", "FigureDataError", "MissingData", "Planned", "REACHED", "Rendered", "SWEEP_FIGURES", "TARGET",
    "THESIS_TARGET",
    "collision_bars_figure", "crash_ratio_figure", "detect", "evaluation_targets_figure", "loss_figure",
    "manifold_map_term", "mean_q_figure", "probabilities_from_layout", "render", "revealed_probabilities",
    "reward_evolution_figure", "reward_manifold", "reward_manifold_figure", "run_figures", "scene_axes",
    "sim2real_iterations_figure", "sim_vs_real_figure", "success_ratio_figure", "sweep_figures",
    "tour_figure", "trajectories_figure",
]


@dataclass(frozen=True)
class Planned:
    """A figure a directory supports: ``name`` (the PNG's stem), the thesis figure it
    reproduces, a one-line description, and ``build() -> Figure`` (which raises MissingData
    or FigureDataError when the data are not there or not right)."""

    name: str
    thesis: str
    what: str
    build: Callable


@dataclass(frozen=True)
class Rendered:
    """What became of a planned figure: ``status`` is "wrote", "skipped" or "error"."""

    name: str
    thesis: str
    status: str
    path: Path | None = None
    reason: str = ""
    notes: tuple = field(default_factory=tuple)
    caption: str = ""


def detect(path) -> str:
    """``"run"`` (config.toml), ``"sweep"`` (summary.json), else FigureDataError saying why."""
    p = Path(path)
    if not p.is_dir():
        raise FigureDataError(f"{p}: no such directory")
    if (p / "config.toml").exists():
        return "run"
    if (p / "summary.json").exists():
        return "sweep"
    below = sorted(str(q.parent) for q in p.glob("*/*/summary.json"))[:3] + \
        sorted(str(q.parent) for q in p.glob("*/summary.json"))[:3]
    hint = f"; sweep directories below it: {', '.join(below)}" if below else ""
    raise FigureDataError(f"{p} is neither a run directory (no config.toml) nor a sweep directory "
                          f"(no summary.json){hint}")


# --- one run ----------------------------------------------------------------------------------


def _manifold_builders(cfg, layout: str, label: str):
    """Fig. 6.3/6.5 and 6.4 for ``layout`` with the reward constants of ``cfg`` (or defaults)."""
    def reward():
        if cfg is not None and cfg.reward.name != "exp":
            raise MissingData(f"{label} uses r_{cfg.reward.name}, which depends on the previous step as well "
                              "as the position, so it has no manifold over positions (thesis §6.2.2)")
        return ExpDistanceReward(**(cfg.reward.params if cfg is not None else {}))

    res = cfg.slam.resolution if cfg is not None else 0.05
    term = manifold_map_term(cfg)
    plain = lambda: reward_manifold_figure(layout, THESIS_TARGET, reward(), term, resolution=res,  # noqa: E731
                                           title=f"reward manifold on {layout}, target {THESIS_TARGET}")
    grow = lambda: reward_evolution_figure(layout, THESIS_TARGET, None, reward(), term, res,  # noqa: E731
                                           title=f"the map term as the map of {layout} grows")
    return plain, grow


def _slam_manifold(run_dir, layout: str, label: str):
    """Fig. 6.4's manifold over the run's own final SLAM map instead of the ground truth."""
    cfg = D.read_config(run_dir)
    if cfg.reward.name != "exp":
        raise MissingData(f"{label} uses r_{cfg.reward.name}, which has no manifold over positions (§6.2.2)")
    p, res = D.read_slam_map(run_dir)
    return reward_manifold_figure(layout, THESIS_TARGET, ExpDistanceReward(**cfg.reward.params),
                                  manifold_map_term(cfg), p, res,
                                  title=f"reward manifold over the SLAM map of {label}")


def run_figures(run_dir) -> list[Planned]:
    """The figures of one run directory (FigureDataError if its config.toml does not load)."""
    d = Path(run_dir)
    try:
        cfg = D.read_config(d)
    except MissingData:
        cfg = None
    label = cfg.name if cfg is not None else d.name
    layout = str(cfg.env.layout) if cfg is not None else "env1"
    stem = Path(layout).stem                       # a layout may be given as a .toml path
    one = {label: [d]}
    plain, grow = _manifold_builders(cfg, layout, label)
    out = [
        Planned("crash_ratio", "Fig. 7.1", "crash ratio over episodes", partial(crash_ratio_figure, one, title=label)),
        Planned("mean_q", "Fig. 7.3", "mean batch Q over training steps", partial(mean_q_figure, one, title=label)),
        Planned("success_ratio", "Table 7.1", "success ratio per window",
                partial(success_ratio_figure, one, title=label)),
        Planned("evaluation_targets", "Fig. 7.10", "evaluation targets reached / failed",
                partial(evaluation_targets_figure, {label: d})),
        Planned("evaluation_trajectories", "Fig. 7.11", "trajectories to evaluation targets",
                partial(trajectories_figure, {label: d}, title=label)),
    ]
    for p in sorted(d.glob("evaluation_*.json")):
        other = p.stem.split("_", 1)[1]
        out.append(Planned(f"evaluation_targets_{other}", "Fig. 7.12", f"transfer evaluation on {other}",
                           partial(evaluation_targets_figure, {label: d}, other)))
    out += [
        Planned("tour", "Fig. 7.13", "waypoint tour", partial(tour_figure, {label: d})),
        Planned(f"reward_manifold_{stem}", "Fig. 6.3" if stem != "env2" else "Fig. 6.5",
                "reward manifold without / with the map term", plain),
        Planned(f"reward_evolution_{stem}", "Fig. 6.4", "reward manifold as the map grows", grow),
        Planned(f"reward_manifold_slam_{stem}", "Fig. 6.4", "reward manifold over the run's SLAM map",
                partial(_slam_manifold, d, layout, label)),
    ]
    return out + sim2real_figures(d, label)


def sim2real_figures(run_dir, label: str) -> list[Planned]:
    """Figs. 7.16–7.18 and the per-iteration summary of a run's sim-to-real files
    (``RUN_DIR/sim2real/``, or a campaign's ``ROOT/PROFILE/sim2real/seedK`` itself)."""
    d = Path(run_dir)
    out = [Planned("sim2real_losses", "Fig. 7.17", "difference model train / validation loss",
                   partial(loss_figure, d, title=label)),
           Planned("sim2real_iterations", "§7.5", "mismatch and success per sim-to-real iteration",
                   partial(sim2real_iterations_figure, d, title=label))]
    if D.sim2real_staged(d):
        out += [Planned("sim2real_trajectories_before", "Fig. 7.16", "sim vs real, first iteration",
                        partial(sim_vs_real_figure, d, "first", title=f"{label}: before the difference model")),
                Planned("sim2real_trajectories_after", "Fig. 7.18", "sim vs real, last iteration",
                        partial(sim_vs_real_figure, d, "last", title=f"{label}: after the difference model"))]
    else:
        out.append(Planned("sim2real_trajectories", "Fig. 7.16", "sim vs real trajectories",
                           partial(sim_vs_real_figure, d, "first", title=label)))
    return out


# --- a sweep ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Spec:
    """One thesis figure of a sweep: ``kind`` picks the function, ``arms`` what it compares."""

    name: str
    thesis: str
    kind: str
    arms: tuple = ()
    caption: str = ""
    metrics: tuple = ("collisions", "training_steps")
    layout: str | None = None


def _pair(crash, bars, table, arms, what):
    return (Spec(f"fig7_{crash}_crash_ratio", f"Fig. 7.{crash}", "crash", arms, f"crash ratio, {what}"),
            Spec(f"fig7_{bars}_collisions_steps", f"Fig. 7.{bars}", "bars", arms, f"collisions and steps, {what}"),
            Spec(f"table7_{table}_success_ratio", f"Table 7.{table}", "success", arms, f"success ratio, {what}"))


SWEEP_FIGURES = {
    "exp1": (
        Spec("fig7_1_crash_ratio", "Fig. 7.1", "crash", ("standard", "combined"), "crash ratio, one fixed target"),
        Spec("fig7_2_collisions", "Fig. 7.2", "bars", ("standard", "combined"), "collisions, one fixed target",
             ("collisions", "failed_episodes")),
        Spec("mean_q", "(Fig. 7.3)", "q", ("standard", "combined"), "mean batch Q, one fixed target"),
    ),
    "exp2": (
        Spec("fig6_3_reward_manifold_env1", "Fig. 6.3", "manifold", ("env1-exp",), "reward manifold, env1",
             layout="env1"),
        Spec("fig6_4_reward_evolution_env1", "Fig. 6.4", "evolution", ("env1-exp",), "map term as the map grows",
             layout="env1"),
        Spec("fig6_4_reward_manifold_slam_env1", "Fig. 6.4", "slam_manifold", ("env1-exp-map",),
             "reward manifold over a SLAM map, env1", layout="env1"),
        Spec("fig6_5_reward_manifold_env2", "Fig. 6.5", "manifold", ("env2-exp",), "reward manifold, env2",
             layout="env2"),
        Spec("fig7_3_mean_q", "Fig. 7.3", "q", ("env1-exp", "env1-exp-map"), "mean batch Q, env1 r_exp"),
        *_pair(5, 4, 1, ("env1-exp", "env1-exp-map"), "env1 r_exp"),
        *_pair(6, 7, 2, ("env1-diff", "env1-diff-map"), "env1 r_diff"),
        *_pair(9, 8, 3, ("env2-exp", "env2-exp-map"), "env2 r_exp"),
        Spec("fig7_10_evaluation_targets", "Fig. 7.10", "targets", ("env1-exp", "env1-exp-map"),
             "evaluation targets, env1"),
        Spec("fig7_11_trajectories", "Fig. 7.11", "trajectories", ("env1-exp", "env1-exp-map"),
             "trajectories to the same targets, env1"),
    ),
    "exp3": (
        Spec("fig7_12_evaluation_targets_env2", "Fig. 7.12", "targets", ("env2-finetune",),
             "evaluation after fine-tuning on env2"),
        Spec("evaluation_targets_transfer_env2", "§7.3.1", "targets", ("env1-fixed", "env1-random"),
             "transfer to env2 without fine-tuning", layout="env2"),
        Spec("fig7_13_tour", "Fig. 7.13", "tour", ("env1-random", "env1-random-standard"), "the waypoint tour"),
    ),
    "exp4": (
        Spec("fig7_14_crash_ratio", "Fig. 7.14", "crash", ("ou", "param"), "crash ratio, OU vs parameter noise"),
        Spec("fig7_15_collisions_steps", "Fig. 7.15", "bars", ("ou", "param"), "collisions, OU vs parameter noise"),
        Spec("table7_5_success_ratio", "Table 7.5", "success", ("ou", "param"), "success ratio, OU vs parameter noise"),
    ),
}

GENERIC = (
    Spec("all_arms_crash_ratio", "", "crash", (), "crash ratio, every arm"),
    Spec("all_arms_collisions_steps", "", "bars", (), "collisions and steps, every arm"),
    Spec("all_arms_mean_q", "", "q", (), "mean batch Q, every arm"),
    Spec("all_arms_success_ratio", "", "success", (), "success ratio, every arm"),
)


def sweep_experiment(sweep_dir, summary: list[dict]) -> str | None:
    """The experiment of a sweep directory: its own name (``ROOT/PROFILE/EXPERIMENT``), else
    the experiment whose arms include every arm of the summary; None if neither."""
    name = Path(sweep_dir).resolve().name
    if name in EXPERIMENTS:
        return name
    arms = {r["arm"] for r in summary}
    for exp in EXPERIMENTS.values():
        if arms <= {a.name for a in exp.arms}:
            return exp.name
    return None


def _build_spec(spec: Spec, runs: dict, summary: list[dict], colors: dict, title: str):
    arms = [a for a in spec.arms if a in runs] if spec.arms else list(runs)
    if not arms:
        raise MissingData(f"no runs of arm(s) {', '.join(spec.arms)} in this sweep")
    missing = [a for a in spec.arms if a not in runs]
    first = {a: runs[a][0] for a in arms}          # map panels show each arm's lowest seed
    if spec.kind == "crash":
        fig = crash_ratio_figure({a: runs[a] for a in arms}, colors=colors, title=title)
    elif spec.kind == "bars":
        fig = collision_bars_figure(summary, arms, spec.metrics, colors, title)
    elif spec.kind == "q":
        fig = mean_q_figure({a: runs[a] for a in arms}, colors, title)
    elif spec.kind == "success":
        fig = success_ratio_figure({a: runs[a] for a in arms}, colors, title)
    elif spec.kind == "targets":
        fig = evaluation_targets_figure({f"{a} ({first[a].name})": first[a] for a in arms}, spec.layout, title)
    elif spec.kind == "trajectories":
        fig = trajectories_figure({f"{a}": first[a] for a in arms}, spec.layout, colors=colors, title=title)
    elif spec.kind == "tour":
        fig = tour_figure({f"{a} ({first[a].name})": first[a] for a in arms}, colors=None, title=title)
    elif spec.kind in ("manifold", "evolution"):
        cfg = D.read_config(first[arms[0]])
        plain, grow = _manifold_builders(cfg, spec.layout, arms[0])
        fig = plain() if spec.kind == "manifold" else grow()
    elif spec.kind == "slam_manifold":
        fig = _slam_manifold(first[arms[0]], spec.layout, f"{arms[0]} ({first[arms[0]].name})")
    else:  # pragma: no cover - the table above names only these kinds
        raise ValueError(f"kind: unknown figure kind {spec.kind!r}")
    fig.notes = list(getattr(fig, "notes", [])) + [f"drawn without {a} (no runs)" for a in missing]
    return fig


def sweep_figures(sweep_dir) -> list[Planned]:
    """The figures of one sweep directory (``ROOT/PROFILE/EXPERIMENT``)."""
    summary = D.read_summary(sweep_dir)
    runs = D.sweep_runs(sweep_dir, summary)
    exp = sweep_experiment(sweep_dir, summary)
    order = [a.name for a in EXPERIMENTS[exp].arms] if exp else []
    order += sorted({r["arm"] for r in summary} - set(order))
    colors = label_colors(order)                      # one colour per arm in every figure
    runs = {a: runs[a] for a in order if a in runs}   # the experiment's own arm order
    specs = list(SWEEP_FIGURES.get(exp, ()))
    if exp is None or len(runs) > 2:
        specs += GENERIC
    out = []
    for s in specs:
        title = f"{s.thesis}: {s.caption}" if s.thesis else s.caption
        what = s.caption + (", one run per arm (its lowest seed)" if s.kind in ("targets", "trajectories", "tour",
                                                                               "slam_manifold") else "")
        out.append(Planned(s.name, s.thesis, what, partial(_build_spec, s, runs, summary, colors, title)))
    return out


# --- rendering --------------------------------------------------------------------------------


def render(planned: list[Planned], out_dir) -> list[Rendered]:
    """Build every planned figure and write it to ``OUT_DIR/NAME.png`` (atomically)."""
    out = Path(out_dir)
    results = []
    for p in planned:
        try:
            fig = p.build()
        except MissingData as e:
            results.append(Rendered(p.name, p.thesis, "skipped", reason=str(e)))
            continue
        except (FigureDataError, LayoutError, ConfigError) as e:
            results.append(Rendered(p.name, p.thesis, "error", reason=str(e)))
            continue
        out.mkdir(parents=True, exist_ok=True)
        path = Path(save_png(fig, out / f"{p.name}.png"))
        caption = " ".join(x for x in ((f"{p.thesis}:" if p.thesis else ""), p.what[:1].upper() + p.what[1:] + ".",
                                       getattr(fig, "caption", "")) if x)
        results.append(Rendered(p.name, p.thesis, "wrote", path, notes=tuple(getattr(fig, "notes", ())),
                                caption=caption))
    write_captions(out, results)
    write_skipped(out, results)
    return results


def _stored(path: Path) -> dict:
    """A figures directory's JSON map (captions, skip reasons) as stored; {} if absent or unreadable."""
    import json
    try:
        return json.loads(path.read_text()) if path.exists() else {}
    except ValueError:
        return {}


def render_reported(planned: list[Planned], out_dir) -> list[Rendered]:
    """:func:`render`, printing one line per figure (written / skipped / error, and why)."""
    results = render(planned, out_dir)
    for r in results:
        print(f"  {r.status:7s} {r.path or r.name}" + (f"  ({r.reason})" if r.reason else ""), flush=True)
    return results


def write_captions(out_dir, results: list[Rendered]) -> None:
    """``OUT_DIR/captions.json``: {png name: caption} for the figures written (merged with the
    captions already there, so several renders into one directory keep every caption)."""
    import json
    from slamnav.atomic import write_text
    wrote = {f"{r.name}.png": r.caption for r in results if r.status == "wrote"}
    if not wrote:
        return
    path = Path(out_dir) / "captions.json"
    write_text(path, json.dumps(_stored(path) | wrote, indent=1, ensure_ascii=False) + "\n")


def write_skipped(out_dir, results: list[Rendered]) -> None:
    """``OUT_DIR/skipped.json``: {png name: why it was not drawn} for the figures skipped or in
    error (merged with the reasons already there; a figure drawn now loses its reason), so a
    reader of ``figures/`` (the book's results chapter) can say why a figure is absent."""
    import json
    from slamnav.atomic import write_text
    path = Path(out_dir) / "skipped.json"
    old = _stored(path)
    drawn = {f"{r.name}.png" for r in results if r.status == "wrote"}
    why = {k: v for k, v in old.items() if k not in drawn} | {
        f"{r.name}.png": (r.reason if r.status == "skipped" else f"error: {r.reason}")
        for r in results if r.status != "wrote"}
    if why or path.exists():
        Path(out_dir).mkdir(parents=True, exist_ok=True)
        write_text(path, json.dumps(why, indent=1, ensure_ascii=False, sort_keys=True) + "\n")
