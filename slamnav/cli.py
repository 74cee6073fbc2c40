"""The ``slamnav`` command.

    slamnav train CONFIG [--set key=value ...] [--out DIR] [--resume] [--quiet]
    slamnav evaluate RUN_DIR [--layout NAME] [--targets N] [--tour] [--quiet]
    slamnav sweep EXPERIMENT|sim2real|all [--profile P] [--seeds 0-9] [--workers N] [--backend local|ray] [--address A]
                  [--out ROOT] [--quiet]
    slamnav reproduce EXPERIMENT|sim2real|all [--profile quick|full] [...]      (the same options as sweep)
    slamnav figures RUN_OR_SWEEP_DIR [--out DIR]
    slamnav sim2real RUN_DIR [--iterations 3] [--profile tiny|quick|medium|full] [--gap default|zero] [--out DIR] [--quiet]
    slamnav layouts [NAME_OR_PATH ...] [--png FILE]
    slamnav grade LAB [FILE] [--json results.json]

A user error (a bad config value, a missing run directory, a broken layout) prints one line
naming what was wrong and exits with status 2; nothing already written is touched.

Every command that writes takes ``--out`` (``sweep``/``reproduce`` also accept the older
``--root``); every long one takes ``--quiet``. Building the parser imports no torch and no
numba (``slamnav --help`` stays fast; a test checks it): the commands import what they run.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from slamnav import __version__
from slamnav.atomic import atomic_path
from slamnav.config import ConfigError, help_keys, load_config, shipped_configs
from slamnav.experiments.definitions import EXPERIMENTS, PROFILES, parse_seeds
from slamnav.labs.command import add_parser as add_grade_parser
from slamnav.progress import Reporter
from slamnav.sim.layout import LayoutError, available_layouts, load_layout
from slamnav.sim2real.cli import add_parser as add_sim2real_parser
from slamnav.viz import figures_cli

EXIT_USAGE = 2
EXIT_INTERRUPTED = 130          # 128 + SIGINT, what a shell reports for Ctrl-C


def _fail(msg: str) -> int:
    print(f"slamnav: error: {msg}", file=sys.stderr)
    return EXIT_USAGE


def _cmd_layouts(args) -> int:
    names = args.names or available_layouts()
    for name in names:
        lay = load_layout(name)
        walls = len(lay.walls)
        print(f"{lay.name:8s} bounds={lay.bounds} boxes={len(lay.boxes) - walls} walls={walls} "
              f"cylinders={len(lay.cylinders)} starts={len(lay.start_poses)} waypoints={len(lay.waypoints)}"
              f"  ({lay.source})")
        if args.png:
            import cv2                                  # here: drawing is the only user of OpenCV
            from slamnav.viz.scene import draw_scene
            img = draw_scene(lay, pose=lay.start_poses[0], waypoints=lay.waypoints or None)
            out = args.png if len(names) == 1 else args.png.replace(".png", f"_{lay.name}.png")
            with atomic_path(out, suffix=".png") as tmp:
                cv2.imwrite(str(tmp), img)
            print(f"  wrote {out}")
    return 0


def _cmd_train(args) -> int:
    from slamnav.stopping import stop_on_signals
    with stop_on_signals():                    # a signal while the run is being set up stops it at episode 0
        return _train(args, load_config(args.config, args.set))


def _train(args, cfg) -> int:
    from slamnav.train import CHECKPOINT, PREVIOUS, Trainer, TrainingInterrupted
    out = Path(args.out) if args.out else Path("runs") / cfg.name / f"seed{cfg.seed}"
    if not args.resume and ((out / CHECKPOINT).exists() or (out / PREVIOUS).exists()):
        return _fail(f"{out} already holds a run; pass --resume to continue it or --out for a new directory")
    trainer = Trainer(cfg, out, overrides=args.set or [])
    try:
        p = trainer.run(resume=args.resume, progress_bar=_episode_progress(args, out))
    except TrainingInterrupted as e:
        print(f"slamnav: {e}", file=sys.stderr)
        return EXIT_INTERRUPTED
    reached = sum(r[3] == "reached" for r in p.episodes)
    print(f"{out}: {p.episode} episodes, {p.total_steps} steps, {reached} reached, {p.collisions} collisions")
    return 0


def _episode_progress(args, out):
    """tqdm's bar on a terminal; off one (a log, CI) a plain line every 10 s; nothing with --quiet."""
    if args.quiet:
        return False
    if sys.stderr.isatty():
        return True
    from slamnav.progress import EpisodeBar, Reporter
    return EpisodeBar.factory(Reporter(str(out), every=10.0))


def _cmd_evaluate(args) -> int:
    from slamnav.evaluate import evaluate_run, json_text
    report = Reporter(f"evaluate {args.run_dir}", enabled=not getattr(args, "quiet", False))
    res = evaluate_run(args.run_dir, layout=args.layout, n_targets=args.targets, tour=args.tour, report=report)
    report.close()
    print(json_text({k: v for k, v in res.items() if k != "per_target"}), end="")
    return 0


def _cmd_sweep(args) -> int:
    from slamnav.experiments.analysis import analyze
    from slamnav.experiments.sweep import sweep, sweep_dir
    names = sorted(EXPERIMENTS) + ["sim2real"] if args.experiment == "all" else [args.experiment]
    for name in names:
        if name not in EXPERIMENTS and name != "sim2real":
            return _fail(f"unknown experiment {name!r}; experiments: {sorted(EXPERIMENTS)}, sim2real or 'all'")
    try:
        seeds = parse_seeds(args.seeds) if args.seeds else None
    except ValueError as e:
        return _fail(str(e))
    from slamnav.stopping import TrainingInterrupted
    try:
        for name in names:
            if name == "sim2real":                      # §7.5 on exp2's env1-exp-map policies, seed by seed
                _sim2real_sweep(args, seeds)
                continue
            results = sweep(name, args.profile, seeds, args.workers, args.backend, args.address, args.root,
                            arms=_arms(args), skip_done_from=args.skip_done_from,
                            quiet=getattr(args, "quiet", False))
            out = sweep_dir(args.root, name, args.profile)
            analyze(name, results, out, args.profile)
            if getattr(args, "cmd_name", "") == "reproduce":
                _sweep_figures(out)
            print((out / "tables.md").read_text())
    except TrainingInterrupted as e:
        import shlex
        print(f"slamnav: {e}; resume with:\n  slamnav {shlex.join(sys.argv[1:])}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except ValueError as e:
        return _fail(str(e))
    if getattr(args, "cmd_name", "") == "reproduce":
        from slamnav.experiments.analysis import reanalyze
        from slamnav.viz.gallery import write_gallery
        reanalyze(args.root, args.profile)
        page = write_gallery(args.root, args.profile)
        print(f"summary: {Path(args.root) / args.profile / 'summary.md'}; figures: {page}")
    return 0


def _arms(args):
    """``--arms a,b``: only these arms (None: all); :func:`sweep` rejects one it does not know."""
    if not getattr(args, "arms", None):
        return None
    return [a.strip() for a in args.arms.split(",") if a.strip()]


def _sim2real_sweep(args, seeds) -> None:
    from slamnav.experiments import sim2real_sweep
    if args.backend != "local":
        print("sim2real: runs on the local pool (no Ray backend)", file=sys.stderr)
    sim2real_sweep.sweep(args.profile, seeds, args.workers, args.root, args.skip_done_from,
                         quiet=getattr(args, "quiet", False))
    print((sim2real_sweep.sweep_dir(args.root, "sim2real", args.profile) / "tables.md").read_text())


def _sweep_figures(sweep_dir) -> None:
    """Every figure of a sweep into SWEEP_DIR/figures (with captions.json), one line each."""
    from slamnav.viz.figures import render_reported, sweep_figures
    render_reported(sweep_figures(sweep_dir), sweep_dir / "figures")


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose epilog may be a function, called only when help is printed
    (the ``train`` epilog lists every config field)."""

    def format_help(self):
        if callable(self.epilog):
            self.epilog = self.epilog()
        return super().format_help()


def _train_epilog() -> str:
    return ("--set keys (dotted paths into the config, or these short keys):\n" + help_keys()
            + "\n\nexample: slamnav train quick --set episodes=50 --set reward=diff --set map_term=false "
            "--set agent.actor_lr=1e-4")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="slamnav", description="DDPG + RBPF-SLAM navigation: "
                "simulator, training, experiments and figures of the thesis.")
    p.add_argument("--version", action="version", version=f"slamnav {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    tp = sub.add_parser("train", help="train one config into a run directory",
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        description="Train DDPG (with SLAM in the loop when the config asks for it).",
                        epilog=_train_epilog)
    tp.add_argument("config", help=f"a TOML config path, or a shipped config: {', '.join(shipped_configs())}")
    tp.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a config value (repeatable); VALUE is TOML: 3, 1e-4, true, [64, 64], env2")
    tp.add_argument("--out", help="run directory (default: runs/NAME/seedSEED)")
    tp.add_argument("--resume", action="store_true", help="continue from the run directory's last checkpoint")
    tp.add_argument("--quiet", action="store_true", help="no progress bar")
    tp.set_defaults(func=_cmd_train)

    ep = sub.add_parser("evaluate", help="evaluate a trained run (100 fixed targets, or the waypoint tour)")
    ep.add_argument("run_dir", help="a run directory written by `slamnav train`")
    ep.add_argument("--layout", help="evaluate on another layout (transfer); default: the training layout")
    ep.add_argument("--targets", type=int, help="number of targets (default: the config's evaluation.targets)")
    ep.add_argument("--tour", action="store_true", help="run the waypoint tour (default layout: tour)")
    ep.add_argument("--quiet", action="store_true", help="no progress lines")
    ep.set_defaults(func=_cmd_evaluate)

    for cmd, helptext in (("sweep", "run every (arm, seed) of an experiment, then its tables"),
                          ("reproduce", "sweep + analysis of one experiment or all of them")):
        sp = sub.add_parser(cmd, help=helptext, description=helptext + ". Finished runs are skipped, "
                            "interrupted ones resumed.")
        sp.add_argument("experiment", help=f"one of {', '.join(sorted(EXPERIMENTS))}, sim2real (§7.5: Algorithm 9 "
                        "on exp2's env1-exp-map policy of each seed), or all (sim2real last)")
        sp.add_argument("--profile", default="quick", choices=sorted(PROFILES),
                        help="sizes: " + "; ".join(f"{k} ({PROFILES[k].episodes} episodes)" for k in sorted(PROFILES))
                        + " — quick is the shipped quick config's sizes, full the thesis's")
        sp.add_argument("--seeds", help="e.g. 0-9 or 0,3,5 (default: the profile's)")
        sp.add_argument("--workers", type=int, default=1, help="parallel runs (processes or Ray CPUs)")
        sp.add_argument("--arms", help="only these arms, comma-separated (default: every arm)")
        sp.add_argument("--backend", default="local", choices=["local", "ray"])
        sp.add_argument("--address", help="Ray cluster address for ray.init(address=...)")
        sp.add_argument("--out", "--root", dest="root", default="runs", metavar="ROOT",
                        help="where sweep directories go: ROOT/PROFILE/EXPERIMENT (default: runs; "
                             "--root is the older name)")
        sp.add_argument("--quiet", action="store_true", help="no progress lines")
        sp.add_argument("--skip-done-from", metavar="DIR",
                        help="a published ROOT (e.g. results): runs finished there are copied, not re-run")
        sp.set_defaults(func=_cmd_sweep, cmd_name=cmd)

    figures_cli.add_parser(sub)
    add_sim2real_parser(sub)
    add_grade_parser(sub)

    lp = sub.add_parser("layouts", help="list, validate and draw arena layouts")
    lp.add_argument("names", nargs="*", help="shipped layout names or .toml paths (default: all shipped)")
    lp.add_argument("--png", help="also draw each layout to this PNG path")
    lp.set_defaults(func=_cmd_layouts)
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ConfigError, LayoutError, FileNotFoundError) as e:     # train.RunError is a ConfigError
        return _fail(str(e))


if __name__ == "__main__":
    raise SystemExit(main())
