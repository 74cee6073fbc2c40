"""``make labs``: the graders' own tests.

1. every committed ``student.py`` is the stub its reference solution generates;
2. every reference solution (``labs/_solutions/``) passes its lab's grader and visible tests;
3. every stub fails every grader test with "... is not implemented yet" (no crash, no
   collection error);
4. the mutant audit: each seeded bug of ``labs/_mutants/NN-name.toml`` -- a small source edit
   (``old`` -> ``new``, an exact snippet of the reference) -- is applied and graded; a mutant
   must fail at least one grader test, one marked ``equivalent = true`` must pass all.

The gradings run on ``--workers`` worker processes (each grades many files, so that torch and
the package are imported once per worker); a test running over 60 s fails with a timeout. The report (each mutant and the first test that caught it) is printed and written to
``runs/labs/audit.md``. Exit status 0 only when every check holds.

    python -m slamnav.labs.audit [LAB ...] [--workers 2] [--report runs/labs/audit.md]
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import sys
import tempfile
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

from slamnav.labs import LabError, find_lab, lab_dirs, mutants_path, solution_path
from slamnav.labs.stubs import stale_stubs


@dataclass
class Job:
    lab: Path
    kind: str                 # reference, visible, stub, mutant
    path: Path
    name: str = ""
    description: str = ""
    equivalent: bool = False
    result: dict = field(default_factory=dict)
    ok: bool = False
    verdict: str = ""


def load_mutants(lab: Path) -> list[dict]:
    """The lab's mutants, each checked: fields present, ``old`` found exactly once in the reference."""
    path = mutants_path(lab)
    if not path.exists():
        return []
    data = tomllib.loads(path.read_text()).get("mutant", [])
    source = solution_path(lab).read_text()
    names = set()
    for m in data:
        for key in ("name", "description", "old", "new"):
            if not isinstance(m.get(key), str):
                raise LabError(f"{path.name}: a mutant lacks the text field {key!r}: {m.get('name', m)}")
        if m["name"] in names:
            raise LabError(f"{path.name}: two mutants are named {m['name']!r}")
        names.add(m["name"])
        if source.count(m["old"]) != 1:
            raise LabError(f"{path.name}: mutant {m['name']!r}: its old snippet occurs {source.count(m['old'])} "
                           f"times in {solution_path(lab).name} (must be exactly once)")
        if m["old"] == m["new"]:
            raise LabError(f"{path.name}: mutant {m['name']!r} changes nothing")
    return data


def _grade_in_worker(lab: str, path: str, suite: str) -> dict:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import contextlib
    import io
    from slamnav.labs.grade import grade
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        try:
            return grade(lab, path, suite)
        except Exception as e:          # the grader itself broke: report it as a failed check
            return {"tests": [], "error": f"{type(e).__name__}: {e}"}


def _judge(job: Job) -> Job:
    tests = job.result.get("tests", [])
    failed = [t for t in tests if t["status"] != "passed"]
    if "error" in job.result or not tests:
        job.ok, job.verdict = False, f"grader did not run: {job.result.get('error', 'no tests')}"
    elif job.kind in ("reference", "visible") or (job.kind == "mutant" and job.equivalent):
        job.ok = not failed
        job.verdict = "passes all" if job.ok else f"FAILS {failed[0]['name']}: {failed[0]['output']}"
    elif job.kind == "stub":
        bad = [t for t in tests if t["status"] == "passed" or "is not implemented yet" not in t["output"]]
        job.ok = not bad
        job.verdict = (f"fails all {len(tests)} tests with 'not implemented'" if job.ok else
                       f"{bad[0]['name']}: {bad[0]['status']} {bad[0]['output']!r}")
    else:
        job.ok = bool(failed)
        job.verdict = (f"caught by {failed[0]['name']} ({len(failed)}/{len(tests)} tests fail)" if job.ok
                       else "NOT CAUGHT: passes every grader test")
    return job


def _jobs(labs: list[Path], workdir: Path) -> list[Job]:
    jobs = []
    for lab in labs:
        sol = solution_path(lab)
        jobs += [Job(lab, "reference", sol), Job(lab, "visible", sol), Job(lab, "stub", lab / "student.py")]
        source = sol.read_text()
        for m in load_mutants(lab):
            path = workdir / f"{sol.stem}__{m['name'].replace('-', '_')}.py"
            path.write_text(source.replace(m["old"], m["new"]))
            jobs.append(Job(lab, "mutant", path, m["name"], m["description"], bool(m.get("equivalent", False))))
    return jobs


def _cell(text) -> str:
    return str(text).replace("|", "\\|")


def report(jobs: list[Job], stale: list[str], seconds: float) -> str:
    lines = ["# Lab grader audit", "",
             f"Stubs current: {'yes' if not stale else 'NO: ' + ', '.join(stale)}", "",
             "| lab | reference (grader) | reference (visible) | stub | grader time |", "|---|---|---|---|---|"]
    for lab in sorted({j.lab for j in jobs}):
        by = {j.kind: j for j in jobs if j.lab == lab and j.kind != "mutant"}
        lines.append(f"| {lab.name} | {_cell(by['reference'].verdict)} | {_cell(by['visible'].verdict)} | {_cell(by['stub'].verdict)} "
                     f"| {by['reference'].result.get('seconds', '?')} s |")
    lines += ["", "| lab | mutant | what it gets wrong | expected | result |", "|---|---|---|---|---|"]
    muts = [j for j in jobs if j.kind == "mutant"]
    for j in muts:
        lines.append(f"| {j.lab.name} | {j.name} | {_cell(j.description)} | {'pass (equivalent)' if j.equivalent else 'fail'} "
                     f"| {'ok' if j.ok else 'BAD'}: {_cell(j.verdict)} |")
    caught = sum(j.ok for j in muts if not j.equivalent)
    n_eq = sum(j.equivalent for j in muts)
    lines += ["", f"Mutants: {len(muts)} ({n_eq} equivalent); non-equivalent caught {caught}/{len(muts) - n_eq}; "
              f"equivalent passing {sum(j.ok for j in muts if j.equivalent)}/{n_eq}. "
              f"Checks failing: {sum(not j.ok for j in jobs) + bool(stale)}. Wall time {seconds:.0f} s."]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m slamnav.labs.audit", description="the lab graders' own tests")
    ap.add_argument("labs", nargs="*", help="labs to audit (default: all)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--report", default="runs/labs/audit.md")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    try:
        labs = [find_lab(k) for k in args.labs] if args.labs else lab_dirs()
        stale = stale_stubs(write=False)
        if stale:
            print(f"out of date: {', '.join(stale)} student.py; run `python -m slamnav.labs.stubs`", flush=True)
        with tempfile.TemporaryDirectory(prefix="slamnav-labs-") as tmp:
            jobs = _jobs(labs, Path(tmp))
            print(f"auditing {len(labs)} labs: {len(jobs)} gradings on {args.workers} workers", flush=True)
            ctx = multiprocessing.get_context("fork")
            with ProcessPoolExecutor(max(1, args.workers), mp_context=ctx) as pool:
                futures = {pool.submit(_grade_in_worker, j.lab.name, str(j.path),
                                       "visible" if j.kind == "visible" else "grader"): j for j in jobs}
                for k, fut in enumerate(as_completed(futures), 1):
                    j = futures[fut]
                    j.result = fut.result()
                    _judge(j)
                    print(f"[{k}/{len(jobs)}] {'ok ' if j.ok else 'BAD'} {j.lab.name} {j.kind} {j.name} "
                          f"({j.result.get('seconds', '?')} s): {j.verdict}", flush=True)
    except LabError as e:
        print(f"slamnav: error: {e}", file=sys.stderr)
        return 2
    text = report(jobs, stale, time.perf_counter() - t0)
    print(text)
    from slamnav.atomic import write_text
    Path(args.report).parent.mkdir(parents=True, exist_ok=True)
    write_text(args.report, text)
    print(f"wrote {args.report}")
    return 0 if not stale and all(j.ok for j in jobs) else 1


if __name__ == "__main__":
    raise SystemExit(main())
