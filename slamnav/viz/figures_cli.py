"""``slamnav figures RUN_OR_SWEEP_DIR [--out DIR]``: regenerate every figure the data supports.

A run directory (it has ``config.toml``) gets the figures of one run; a sweep directory
(``ROOT/PROFILE/EXPERIMENT``, it has ``summary.json``) gets its experiment's thesis figures.
PNGs go to ``--out`` (default ``DIR/figures``), each written atomically. The command prints
one line per figure: what it wrote, or what it skipped and why. Bad input — a path that is
neither kind of directory, a malformed data file — prints what was wrong and exits with 2;
so does a directory from which no figure at all could be drawn.
"""

from __future__ import annotations

import sys
from pathlib import Path

EXIT_USAGE = 2


def add_parser(subparsers):
    """Register the ``figures`` sub-command on an argparse ``subparsers`` object."""
    fp = subparsers.add_parser(
        "figures", help="regenerate every thesis figure a run or sweep directory supports (PNG)",
        description="Regenerate every figure that a run directory (with config.toml) or a sweep "
                    "directory ROOT/PROFILE/EXPERIMENT (with summary.json) supports, as PNGs.")
    fp.add_argument("path", metavar="RUN_OR_SWEEP_DIR", help="a run directory or a sweep directory")
    fp.add_argument("--out", help="where the PNGs go (default: RUN_OR_SWEEP_DIR/figures)")
    fp.set_defaults(func=run)
    return fp


def _fail(msg: str) -> int:
    print(f"slamnav: error: {msg}", file=sys.stderr)
    return EXIT_USAGE


def run(args) -> int:
    from slamnav.viz.figures import detect, render, run_figures, sweep_figures
    from slamnav.viz.figures_data import FigureDataError
    src = Path(args.path)
    try:
        kind = detect(src)
        planned = run_figures(src) if kind == "run" else sweep_figures(src)
    except FigureDataError as e:
        return _fail(str(e))
    out = Path(args.out) if args.out else src / "figures"
    if out.exists() and not out.is_dir():
        return _fail(f"--out {out}: exists and is not a directory")
    print(f"{src}: {kind} directory, {len(planned)} figure types")
    results = render(planned, out)
    width = max(len(r.name) for r in results) if results else 0
    for r in results:
        ref = f"[{r.thesis}] " if r.thesis else ""
        if r.status == "wrote":
            notes = f"  ({'; '.join(r.notes)})" if r.notes else ""
            print(f"  wrote   {r.path}  {ref}{notes}".rstrip())
        else:
            print(f"  {r.status:7s} {r.name:{width}s}  {ref}{r.reason}")
    wrote = sum(r.status == "wrote" for r in results)
    errors = [r for r in results if r.status == "error"]
    print(f"{wrote} written to {out}, {sum(r.status == 'skipped' for r in results)} skipped, {len(errors)} errors")
    if errors:
        return _fail("; ".join(f"{r.name}: {r.reason}" for r in errors))
    if not wrote:
        return _fail(f"{src}: no figure could be drawn from this directory (see the skipped list)")
    return 0
