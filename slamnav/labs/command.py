"""The ``slamnav grade`` and ``slamnav handout`` commands: argument parsing and dispatch over
:mod:`slamnav.labs.grade` (one submission) and :mod:`slamnav.labs.lecturer` (a class, a handout)."""

from __future__ import annotations

import argparse
import json
import sys

from slamnav.labs import LabError
from slamnav.labs.grade import EXIT_USAGE, format_results, grade
from slamnav.labs.lecturer import add_handout_parser, run_class


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``grade`` on ``slamnav``'s sub-command parsers."""
    p = subparsers.add_parser("grade", help="grade a course lab (labs/NN-name) submission",
                              description=grade_doc())
    p.add_argument("lab", help="lab number or folder name, e.g. 1, 01 or 01-mdp")
    p.add_argument("file", nargs="?", help="the submission (default: the lab's student.py)")
    p.add_argument("--json", metavar="RESULTS_JSON", help="also write Gradescope-style results here")
    p.add_argument("--visible", action="store_true", help="run the lab's visible tests (test_visible.py) instead")
    p.add_argument("--class", dest="class_dir", metavar="DIR",
                   help="grade every submission in DIR (a .py file or a folder per student): grades.csv and feedback")
    p.add_argument("--out", metavar="OUT", help="with --class: where to write (default ./grades-NN-name)")
    p.add_argument("--workers", type=int, default=2, help="with --class: submissions graded at once (default 2)")
    p.set_defaults(func=run)
    add_handout_parser(subparsers)
    return p


def run(args) -> int:
    if getattr(args, "class_dir", None):
        if args.file or args.json or args.visible:
            print("slamnav: error: --class grades a folder: give no FILE, --json or --visible with it", file=sys.stderr)
            return EXIT_USAGE
        return run_class(args)
    try:
        res = grade(args.lab, args.file, "visible" if args.visible else "grader")
    except LabError as e:
        print(f"slamnav: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    print(format_results(res))
    if args.json:
        from slamnav.atomic import write_text
        write_text(args.json, json.dumps({k: res[k] for k in ("score", "max_score", "tests")}, indent=1) + "\n")
    return 0 if res["tests"] and all(t["status"] == "passed" for t in res["tests"]) else 1


def main(argv=None) -> int:
    """``python -m slamnav.labs.command NN [FILE] [--json F]`` (the same as ``slamnav grade``)."""
    parser = argparse.ArgumentParser(prog="slamnav")
    add_parser(parser.add_subparsers(dest="command", required=True))
    return run(parser.parse_args(["grade", *(sys.argv[1:] if argv is None else argv)]))


if __name__ == "__main__":
    raise SystemExit(main())


def grade_doc() -> str:
    from slamnav.labs import grade as g
    return g.__doc__.splitlines()[0].split(": ", 1)[1]
