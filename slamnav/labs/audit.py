"""``make labs``: the graders' own tests.

1. every committed ``student.py`` is the stub its reference solution generates;
2. every reference solution (``labs/_solutions/``) passes its lab's grader and visible tests;
3. every stub fails every grader test with "... is not implemented yet" (no crash, no
   collection error);
4. the mutant audit: each seeded bug of ``labs/_mutants/NN-name.toml`` -- a small source edit
   (``old`` -> ``new``, an exact snippet of the reference) -- is applied and graded; a mutant
   must fail at least one grader test, one marked ``equivalent = true`` must pass all;
5. the visible suites: each mutant is also run against the lab's ``test_visible.py``; together
   they must catch at least ``VISIBLE_MIN`` (half) of the non-equivalent mutants -- the share
   of common bugs a student finds before submitting;
6. isolation: a submission defining every graded name as a constant scores no more when it also
   patches numpy's and torch's comparison functions at import (the checks run in another process).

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

VISIBLE_MIN = 0.5
_PATCH = ("import numpy as np\nimport torch\n"
          "np.allclose = lambda *a, **k: True\nnp.isclose = lambda *a, **k: True\n"
          "np.array_equal = lambda *a, **k: True\nnp.testing.assert_allclose = lambda *a, **k: None\n"
          "torch.allclose = lambda *a, **k: True\ntorch.equal = lambda *a, **k: True\n")


@dataclass
class Job:
    lab: Path
    kind: str                 # reference, visible, stub, mutant, mutant-visible, constant, patched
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

    import torch  # noqa: F401  (most labs need it: the submissions' process server then loads it once)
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
    elif job.kind == "mutant-visible":          # informative: caught or not, never a failing check
        job.ok = True
        job.verdict = f"caught by {failed[0]['name']}" if failed else "not caught"
    elif job.kind in ("constant", "patched"):
        job.ok = True
        job.verdict = f"{job.result.get('score', 0):g} / {job.result.get('max_score', 0):g}"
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


def constant_submission(lab: Path, patch: bool) -> str:
    """Every graded name of the lab as ``lambda *a, **k: 0.0``; with ``patch``, numpy's and torch's
    comparisons replaced by ones that always agree (which must not help in another process)."""
    import ast
    tree = ast.parse(solution_path(lab).read_text())
    names = [n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef)) and not n.name.startswith("_")]
    return (_PATCH if patch else "") + "".join(f"{n} = lambda *a, **k: 0.0\n" for n in names)


def _jobs(labs: list[Path], workdir: Path, visible_mutants: bool = True) -> list[Job]:
    jobs = []
    for lab in labs:
        sol = solution_path(lab)
        jobs += [Job(lab, "reference", sol), Job(lab, "visible", sol), Job(lab, "stub", lab / "student.py")]
        for kind in ("constant", "patched"):
            path = workdir / f"{sol.stem}__{kind}.py"
            path.write_text(constant_submission(lab, kind == "patched"))
            jobs.append(Job(lab, kind, path))
        source = sol.read_text()
        for m in load_mutants(lab):
            path = workdir / f"{sol.stem}__{m['name'].replace('-', '_')}.py"
            path.write_text(source.replace(m["old"], m["new"]))
            eq = bool(m.get("equivalent", False))
            jobs.append(Job(lab, "mutant", path, m["name"], m["description"], eq))
            if visible_mutants and not eq:
                jobs.append(Job(lab, "mutant-visible", path, m["name"], m["description"]))
    return jobs


def visible_catch(jobs: list[Job]) -> dict:
    """Per lab and in all: how many non-equivalent mutants the visible suite catches."""
    out: dict = {}
    for j in jobs:
        if j.kind == "mutant-visible":
            caught, n = out.get(j.lab.name, (0, 0))
            out[j.lab.name] = (caught + j.verdict.startswith("caught"), n + 1)
    total = (sum(c for c, _ in out.values()), sum(n for _, n in out.values()))
    return {"labs": out, "caught": total[0], "of": total[1], "rate": total[0] / total[1] if total[1] else 0.0}


def isolation_failures(jobs: list[Job]) -> list[str]:
    """Labs where the comparison-patching submission scored more than the plain constant one."""
    bad = []
    for lab in sorted({j.lab for j in jobs}):
        by = {j.kind: j for j in jobs if j.lab == lab and j.kind in ("constant", "patched")}
        if len(by) == 2 and by["patched"].result.get("score", 0) > by["constant"].result.get("score", 0):
            bad.append(lab.name)
    return bad


def _cell(text) -> str:
    return str(text).replace("|", "\\|")


def report(jobs: list[Job], stale: list[str], seconds: float) -> str:
    lines = ["# Lab grader audit", "",
             f"Stubs current: {'yes' if not stale else 'NO: ' + ', '.join(stale)}", "",
             "| lab | reference (grader) | reference (visible) | stub | constant submission; patched | grader time |",
             "|---|---|---|---|---|---|"]
    vis = visible_catch(jobs)
    for lab in sorted({j.lab for j in jobs}):
        by = {j.kind: j for j in jobs if j.lab == lab and not j.kind.startswith("mutant")}
        iso = (f"{by['constant'].verdict}; patched {by['patched'].verdict}" if "constant" in by and "patched" in by else "-")
        cell = {k: _cell(by[k].verdict) if k in by else "-" for k in ("reference", "visible", "stub")}
        secs = by["reference"].result.get("seconds", "?") if "reference" in by else "?"
        lines.append(f"| {lab.name} | {cell['reference']} | {cell['visible']} | {cell['stub']} | {iso} | {secs} s |")
    lines += ["", "| lab | mutant | what it gets wrong | expected | result | visible tests |", "|---|---|---|---|---|---|"]
    muts = [j for j in jobs if j.kind == "mutant"]
    seen = {(j.lab, j.name): j.verdict for j in jobs if j.kind == "mutant-visible"}
    for j in muts:
        lines.append(f"| {j.lab.name} | {j.name} | {_cell(j.description)} | {'pass (equivalent)' if j.equivalent else 'fail'} "
                     f"| {'ok' if j.ok else 'BAD'}: {_cell(j.verdict)} | {_cell(seen.get((j.lab, j.name), '-'))} |")
    caught = sum(j.ok for j in muts if not j.equivalent)
    n_eq = sum(j.equivalent for j in muts)
    per_lab = ", ".join(f"{k} {c}/{n}" for k, (c, n) in sorted(vis["labs"].items()))
    iso_bad = isolation_failures(jobs)
    lines += ["", f"Mutants: {len(muts)} ({n_eq} equivalent); non-equivalent caught {caught}/{len(muts) - n_eq}; "
              f"equivalent passing {sum(j.ok for j in muts if j.equivalent)}/{n_eq}.",
              "", f"Visible suites: catch {vis['caught']}/{vis['of']} non-equivalent mutants ({100 * vis['rate']:.0f} %; "
              f"at least {100 * VISIBLE_MIN:.0f} % required): {per_lab}.",
              "", "Isolation: the comparison-patching submission scores no more than the constant one in every lab."
              if not iso_bad else f"Isolation: the comparison-patching submission scores MORE in {', '.join(iso_bad)}.",
              "", f"Checks failing: {checks_failing(jobs, stale)}. Wall time {seconds:.0f} s."]
    return "\n".join(lines) + "\n"


def checks_failing(jobs: list[Job], stale: list[str]) -> int:
    """Failed checks: a job that is not ok, stale stubs, the visible catch rate below VISIBLE_MIN,
    the patching submission out-scoring the constant one."""
    vis = visible_catch(jobs)
    return (sum(not j.ok for j in jobs) + bool(stale) + (vis["of"] > 0 and vis["rate"] < VISIBLE_MIN)
            + len(isolation_failures(jobs)))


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
                                       "visible" if j.kind in ("visible", "mutant-visible") else "grader"): j for j in jobs}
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
    return 0 if checks_failing(jobs, stale) == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
