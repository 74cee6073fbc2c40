"""``slamnav grade NN [FILE] [--json results.json]``: run a lab's grader on a submission.

(``slamnav grade NN --class DIR`` grades a whole class and ``slamnav handout NN OUT`` writes the
student handout: see slamnav.labs.lecturer.)

Runs ``labs/NN-name/test_grader.py`` (pytest, in this process; the submission itself runs in a
separate process, see slamnav.labs.sandbox) with the submission ``FILE`` (default: the lab's ``student.py``), prints one line per test -- ``PASS name`` or
``FAIL name: reason``, the reason written for the student -- then the score. Exit status 0
only when every test passed, 1 otherwise, 2 for a bad lab or file. ``--json`` writes a
Gradescope-style ``results.json``: ``{"score", "max_score", "tests": [{"name", "score",
"max_score", "status", "output"}]}``.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

from slamnav.labs import LabError, find_lab

EXIT_USAGE = 2
_MAX_REASON = 400
TEST_TIMEOUT_S = 60


def _grader_alarm_s() -> int:
    """The grading process's own limit per test: the submission's limit plus time for the checks."""
    from slamnav.labs import sandbox
    return int(sandbox.TEST_TIMEOUT_S * sandbox.WALL_FACTOR) + TEST_TIMEOUT_S


def _reason(excinfo, submission: Path) -> str:
    """A one-line, student-facing reason for a failed test."""
    import _pytest.outcomes as outcomes
    from slamnav.labs.sandbox import RemoteError
    e = excinfo.value
    if isinstance(e, AssertionError):
        msg = str(e).split("\nassert ")[0].strip() or "assertion failed"
    elif isinstance(e, (outcomes.Failed, outcomes.Skipped)):
        msg = str(e.msg if hasattr(e, "msg") else e)
    elif isinstance(e, NotImplementedError):
        msg = str(e) or "not implemented yet"
    elif isinstance(e, RemoteError):            # raised by the submission, in its own process
        msg = f"{'your code raised' if e.where else 'checking your result raised'} {type(e).__name__}: {e}{e.where}"
    else:
        where = ""
        for entry in reversed(excinfo.traceback):
            if Path(str(entry.path)).resolve() == submission.resolve():
                where = f" (at {submission.name} line {entry.lineno + 1})"
                break
        who = "your code raised" if where else "checking your result raised"
        msg = f"{who} {type(e).__name__}: {e}{where}"
    msg = " ".join(msg.split())
    return msg if len(msg) <= _MAX_REASON else msg[:_MAX_REASON - 3] + "..."


class _Collector:
    """A pytest plugin that keeps, per test, its outcome, reason and points."""

    def __init__(self, submission: Path):
        self.submission = submission
        self.tests: dict[str, dict] = {}
        self.errors: list[str] = []

    def _entry(self, item) -> dict:
        if item.nodeid not in self.tests:
            mark = item.get_closest_marker("points")
            pts = float(mark.args[0]) if mark else 1.0
            self.tests[item.nodeid] = {"name": item.name, "max_score": pts, "status": "passed", "output": ""}
        return self.tests[item.nodeid]

    def pytest_collectreport(self, report):
        if report.failed:
            self.errors.append(f"the grader could not be collected: {str(report.longrepr).splitlines()[-1]}")

    @staticmethod
    def _alarm(signum, frame):
        raise TimeoutError(f"the test took longer than {_grader_alarm_s()} s (an endless loop?)")

    def pytest_runtest_call(self, item):
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGALRM, self._alarm)
            signal.alarm(_grader_alarm_s())

    def pytest_runtest_teardown(self, item):
        if threading.current_thread() is threading.main_thread():
            signal.alarm(0)

    def pytest_runtest_makereport(self, item, call):
        entry = self._entry(item)
        if call.excinfo is not None and entry["status"] == "passed":
            entry["status"] = "failed"
            entry["output"] = _reason(call.excinfo, self.submission)


def grade(lab: str, submission: str | Path | None = None, suite: str = "grader") -> dict:
    """Grade ``submission`` (default: the lab's ``student.py``) with the lab's grader
    (``suite="visible"``: with its ``test_visible.py`` instead).

    Returns the results dict (Gradescope layout, plus ``"lab"``, ``"submission"``, ``"seconds"``).
    Raises :class:`LabError` for an unknown lab or a missing file.
    """
    import pytest
    lab_dir = find_lab(lab)
    path = Path(submission) if submission else lab_dir / "student.py"
    if not path.is_file():
        raise LabError(f"no such submission file: {path}")
    grader = lab_dir / f"test_{suite}.py"
    if not grader.is_file():
        raise LabError(f"{lab_dir.name} has no grader {grader}")
    collector = _Collector(path)
    old = os.environ.get("SLAMNAV_LAB_SUBMISSION")
    os.environ["SLAMNAV_LAB_SUBMISSION"] = str(path.resolve())
    t0 = time.perf_counter()
    try:
        pytest.main([str(grader), "-p", "no:terminal", "-p", "no:cacheprovider", "-o", "addopts=", "--import-mode=importlib",
                     "--rootdir", str(lab_dir.parent), "-W", "ignore"], plugins=[collector])
    finally:
        if old is None:
            os.environ.pop("SLAMNAV_LAB_SUBMISSION", None)
        else:
            os.environ["SLAMNAV_LAB_SUBMISSION"] = old
    tests = [dict(t, score=t["max_score"] if t["status"] == "passed" else 0.0) for t in collector.tests.values()]
    for err in collector.errors:
        tests.append({"name": "collection", "score": 0.0, "max_score": 1.0, "status": "failed", "output": err})
    return {"score": sum(t["score"] for t in tests), "max_score": sum(t["max_score"] for t in tests),
            "tests": tests, "lab": lab_dir.name, "submission": str(path),
            "seconds": round(time.perf_counter() - t0, 2)}


def format_results(res: dict) -> str:
    lines = [f"PASS  {t['name']}" if t["status"] == "passed" else f"FAIL  {t['name']}: {t['output']}"
             for t in res["tests"]]
    lines.append(f"score: {res['score']:g} / {res['max_score']:g}  ({res['lab']}, {Path(res['submission']).name}, "
                 f"{res['seconds']:.1f} s)")
    return "\n".join(lines)
