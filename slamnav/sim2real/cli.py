"""``slamnav sim2real RUN_DIR``: Algorithm 9 against the reality-gap robot, metrics beside the run.

    slamnav sim2real RUN_DIR [--iterations 3] [--profile tiny|quick|medium|full] [--gap default|zero]
                             [--set KEY=VALUE ...] [--out DIR] [--quiet]

Writes ``RUN_DIR/sim2real/`` (see :mod:`slamnav.sim2real.algorithm9`), replacing an earlier
result as a whole once the new one is complete. A SLAM-pose run is run on the true pose in both
simulators (the "real" env has no SLAM filter). A bad input (no such run, a run without a
checkpoint, an unknown ``--set`` key or a bad value) prints one line naming it and exits with
status 2 before anything is written; Ctrl-C / SIGTERM exit with 130 and leave the earlier
result as it was.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

from slamnav.sim2real.gap import RealityGap
from slamnav.sim2real.profiles import PROFILES, Sim2RealConfig

EXIT_USAGE = 2


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``sim2real`` sub-command on ``subparsers`` (of ``slamnav``'s parser)."""
    keys = ", ".join(f.name for f in dataclasses.fields(Sim2RealConfig))
    gap_keys = ", ".join(f.name for f in dataclasses.fields(RealityGap))
    p = subparsers.add_parser(
        "sim2real", help="transfer a trained run to the reality-gap robot and run Algorithm 9",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Direct transfer, then M iterations of the difference-model algorithm (thesis "
                    "Algorithm 9) against slamnav's reality-gap simulator (not hardware). Metrics go "
                    "to RUN_DIR/sim2real/.",
        epilog=f"--set keys: {keys}\n            gap.FIELD for a reality-gap field: {gap_keys}\n\n"
               "example: slamnav sim2real runs/quick/seed0 --iterations 3 --set transitions=1000 "
               "--set gap.velocity_lag=0.3")
    p.add_argument("run_dir", help="a run directory written by `slamnav train` (a SLAM-pose run is run on "
                   "the true pose in both simulators)")
    p.add_argument("--iterations", type=int, default=3,
                   help="M, the policy updates (thesis: 3; 0: direct transfer only)")
    p.add_argument("--profile", default="quick", choices=sorted(PROFILES),
                   help="sizes: tiny (seconds, tests), quick (well under a minute), medium (the medium "
                        "campaign's: the thesis's sizes, 100 evaluation targets) or full (the thesis's 2000 "
                        "transitions, 300 fine-tuning episodes per iteration)")
    p.add_argument("--gap", default="default", choices=["default", "zero"],
                   help="the reality gap: the documented defaults, or none at all (a sanity check)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a size or a gap field (repeatable); VALUE is TOML or 'none'")
    p.add_argument("--out", help="output directory (default: RUN_DIR/sim2real)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=run)
    return p


def _fail(msg: str) -> int:
    print(f"slamnav: error: {msg}", file=sys.stderr)
    return EXIT_USAGE


def run(args) -> int:
    from slamnav.sim2real.algorithm9 import Sim2RealError, load_run, parse_overrides, run_algorithm9
    try:
        if args.iterations < 0:
            raise Sim2RealError(f"--iterations must be ≥ 0 (0: direct transfer only), got {args.iterations}")
        load_run(args.run_dir)
        gap = RealityGap.zero() if args.gap == "zero" else RealityGap()
        parse_overrides(args.set, PROFILES[args.profile], gap)          # check before any work
    except Sim2RealError as e:
        return _fail(str(e))
    from slamnav.train import TrainingInterrupted
    log = None if args.quiet else (lambda msg: print(msg, flush=True))
    out = args.out or (str(args.run_dir).rstrip("/") + "/sim2real")
    try:
        m = run_algorithm9(args.run_dir, args.iterations, args.profile, gap, args.out, log, args.set)
    except Sim2RealError as e:
        return _fail(str(e))
    except (KeyboardInterrupt, TrainingInterrupted):
        print(f"\nslamnav: interrupted; {out} is as it was before this run (the partial result was not kept); "
              "run the same command again to start over", file=sys.stderr)
        return 130
    print(f"{out}: {m['iterations_done']} iterations; trajectory mismatch "
          f"{m['mismatch_before']:.3f} m before, {m['mismatch_after']:.3f} m after; real success "
          f"{m['real_success_before']:.2f} → {m['real_success_after']:.2f}")
    return 0


def main(argv=None) -> int:
    """Stand-alone entry (``python -m slamnav.sim2real.cli``), for use before the sub-command is wired."""
    parser = argparse.ArgumentParser(prog="slamnav")
    add_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    raise SystemExit(main())
