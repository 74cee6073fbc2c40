"""For the lecturer: grading a whole class, and the handout students receive.

``slamnav grade NN --class DIR [--out OUT] [--workers N]`` grades every submission in ``DIR``:
a ``.py`` file per student (the student is the file's stem) or a folder per student (holding
``student.py``, or exactly one ``.py`` file). The gradings run in parallel, each submission in its
own process as ``slamnav grade`` does; a progress line is printed per student; a submission that
cannot be graded (no file, a syntax error, a crash) gets 0 with its reason and never stops the
batch. ``OUT`` (default ``./grades-NN-name``) receives ``grades.csv`` (student, score, max, one
column per test: its points), ``feedback/STUDENT.txt`` (the lines ``slamnav grade`` prints) and
``results/STUDENT.json`` (Gradescope-style).

``slamnav handout NN OUT`` writes what students receive: the lab's ``lab.md``, ``student.py`` (the
stub), ``provided.py``, ``test_visible.py``, ``README.md`` and a ``conftest.py`` that lets
``pytest test_visible.py`` run there -- nothing of the reference solutions, the seeded bugs or the
hidden grader.
"""

from __future__ import annotations

import csv
import json
import multiprocessing
import os
import re
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from slamnav.labs import LabError, find_lab

HANDOUT_FILES = ("lab.md", "student.py", "provided.py", "test_visible.py", "README.md")
_SAFE = re.compile(r"[^A-Za-z0-9._-]+")

HANDOUT_CONFTEST = '''"""pytest fixture of the visible tests: ``sub`` is your ``student.py`` (its imports checked first)."""

from pathlib import Path

import pytest

from slamnav.labs.sandbox import LocalSubmission
from slamnav.labs.submission import SubmissionError, load_submission


@pytest.fixture(scope="module")
def sub(request):
    lab_dir = Path(request.path).parent
    try:
        return LocalSubmission(load_submission(lab_dir / "student.py", lab_dir))
    except SubmissionError as e:
        pytest.fail(str(e), pytrace=False)
'''


def find_submissions(folder: Path) -> list[tuple[str, Path | None, str]]:
    """``(student, submission file or None, why none)`` for every entry of ``folder``, sorted."""
    out = []
    for entry in sorted(folder.iterdir()):
        if entry.name.startswith((".", "_")):
            continue
        if entry.is_file() and entry.suffix == ".py":
            out.append((entry.stem, entry, ""))
        elif entry.is_dir():
            pys = sorted(p for p in entry.glob("*.py") if not p.name.startswith("test_") and p.name != "provided.py")
            chosen = entry / "student.py" if (entry / "student.py").is_file() else (pys[0] if len(pys) == 1 else None)
            why = "" if chosen else (f"{entry.name}/ holds no .py file" if not pys else
                                     f"{entry.name}/ holds several .py files and no student.py")
            out.append((entry.name, chosen, why))
    return out


def _grade_one(lab: str, student: str, path: str | None, why: str) -> dict:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import contextlib
    import io
    from slamnav.labs.grade import grade
    if path is None:
        return {"student": student, "error": why, "tests": [], "score": 0.0, "max_score": 0.0}
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            res = grade(lab, path)
    except Exception as e:                      # the batch goes on whatever one submission does
        return {"student": student, "error": f"could not be graded: {type(e).__name__}: {e}", "tests": [],
                "score": 0.0, "max_score": 0.0}
    res["student"] = student
    return res


def grade_class(lab: str, folder: str | Path, out: str | Path | None = None, workers: int = 2,
                progress=None) -> dict:
    """Grade every submission in ``folder``; write the gradebook and feedback into ``out``.
    Returns ``{"out", "students": [result dicts], "tests": [test names]}``."""
    lab_dir = find_lab(lab)
    folder = Path(folder)
    if not folder.is_dir():
        raise LabError(f"no such folder of submissions: {folder}")
    subs = find_submissions(folder)
    if not subs:
        raise LabError(f"{folder} holds no submissions (one .py file or folder per student)")
    out = Path(out) if out else Path(f"grades-{lab_dir.name}")
    (out / "feedback").mkdir(parents=True, exist_ok=True)
    (out / "results").mkdir(parents=True, exist_ok=True)
    results = []
    ctx = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(max(1, workers), mp_context=ctx) as pool:
        futures = {pool.submit(_grade_one, lab_dir.name, s, str(p) if p else None, why): s for s, p, why in subs}
        for k, fut in enumerate(as_completed(futures), 1):
            student = futures[fut]
            try:
                res = fut.result()
            except Exception as e:                  # the worker itself died
                res = {"student": student, "error": f"could not be graded: {type(e).__name__}: {e}", "tests": [],
                       "score": 0.0, "max_score": 0.0}
            results.append(res)
            if progress:
                score = (f"{res['score']:g} / {res['max_score']:g}" if not res.get("error")
                         else f"0 ({res['error']})")
                progress(f"[{k}/{len(subs)}] {student}: {score}")
    results.sort(key=lambda r: r["student"])
    names = []
    for r in results:
        for t in r["tests"]:
            if t["name"] not in names:
                names.append(t["name"])
    max_score = max((r["max_score"] for r in results), default=0.0)
    from slamnav.atomic import write_text
    from slamnav.labs.grade import format_results
    rows = [["student", "score", "max", *names]]
    for r in results:
        by = {t["name"]: t["score"] for t in r["tests"]}
        rows.append([r["student"], f"{r['score']:g}", f"{max_score:g}", *(f"{by.get(n, 0.0):g}" for n in names)])
        safe = _SAFE.sub("_", r["student"])
        text = (f"{r['student']}: {r['error']}\nscore: 0 / {max_score:g}\n" if r.get("error")
                else format_results(r) + "\n")
        write_text(out / "feedback" / f"{safe}.txt", text)
        write_text(out / "results" / f"{safe}.json",
                   json.dumps({"score": r["score"], "max_score": r["max_score"] or max_score, "tests": r["tests"]},
                              indent=1) + "\n")
    buf = _csv_text(rows)
    write_text(out / "grades.csv", buf)
    return {"out": out, "students": results, "tests": names}


def _csv_text(rows) -> str:
    import io
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    return buf.getvalue()


def handout(lab: str, out: str | Path) -> list[Path]:
    """Write the student handout of ``lab`` into ``out`` (which must be empty or absent)."""
    lab_dir = find_lab(lab)
    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise LabError(f"{out} already exists and is not an empty folder (choose a new one)")
    missing = [f for f in HANDOUT_FILES if not (lab_dir / f).is_file()]
    if missing:
        raise LabError(f"{lab_dir.name} lacks {', '.join(missing)}")
    from slamnav.labs.stubs import stale_stubs
    if lab_dir.name in stale_stubs(write=False):
        raise LabError(f"{lab_dir.name}/student.py is not the current stub; run `python -m slamnav.labs.stubs`")
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name in HANDOUT_FILES:
        dest = out / name
        dest.write_text((lab_dir / name).read_text())
        written.append(dest)
    (out / "conftest.py").write_text(HANDOUT_CONFTEST)
    written.append(out / "conftest.py")
    return written


def run_class(args) -> int:
    try:
        res = grade_class(args.lab, args.class_dir, args.out, args.workers,
                          progress=lambda line: print(line, file=sys.stderr, flush=True))
    except LabError as e:
        print(f"slamnav: error: {e}", file=sys.stderr)
        return 2
    scores = [r["score"] for r in res["students"]]
    print(f"graded {len(scores)} submissions: mean {sum(scores) / len(scores):.2f}; wrote {res['out'] / 'grades.csv'}, "
          f"{res['out'] / 'feedback'}/")
    return 0


def add_handout_parser(subparsers):
    p = subparsers.add_parser("handout", help="write a course lab's student handout",
                              description="write what students receive for a lab: lab.md, the stub, provided.py, "
                                          "the visible tests and a README (no solutions, no hidden grader)")
    p.add_argument("lab", help="lab number or folder name, e.g. 1, 01 or 01-mdp")
    p.add_argument("out", help="the folder to write (new or empty)")
    p.set_defaults(func=run_handout)
    return p


def run_handout(args) -> int:
    try:
        files = handout(args.lab, args.out)
    except LabError as e:
        print(f"slamnav: error: {e}", file=sys.stderr)
        return 2
    print(f"wrote {len(files)} files to {args.out}: {', '.join(f.name for f in files)}")
    return 0
