"""The labs in a course: the submission isolated from the grader, the draw contract named, the
audit's visible-suite and isolation figures, batch grading and the handout."""

import csv
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

from slamnav.cli import main
from slamnav.labs import find_lab, sandbox, solution_path
from slamnav.labs.audit import Job, checks_failing, constant_submission, isolation_failures, load_mutants, visible_catch
from slamnav.labs.checks import DrawContractError, ScriptedRng
from slamnav.labs.grade import grade
from slamnav.labs.lecturer import HANDOUT_FILES

LAB = "05"          # the fastest grader; the audit checks isolation in every lab


@pytest.fixture
def short_limits(monkeypatch):
    monkeypatch.setattr(sandbox, "TEST_TIMEOUT_S", 3.0)
    monkeypatch.setattr(sandbox, "START_TIMEOUT_S", 60.0)


def _reason(res, name):
    return next(t for t in res["tests"] if t["name"] == name)["output"]


def test_scripted_rng_names_the_draw_contract():
    rng = ScriptedRng(random=[0.1], integers=[2])
    assert rng.random() == 0.1
    with pytest.raises(DrawContractError, match=r"rng\.choice\(3\).*draw contract expects rng\.integers\(3\)"):
        rng.choice(3)
    with pytest.raises(DrawContractError, match="draw contract"):
        ScriptedRng(random=[]).random()
    with pytest.raises(DrawContractError, match=r"rng\.standard_normal"):
        ScriptedRng().standard_normal(3)


def test_tabular_value_iteration_offers_both_sweep_orders():
    from slamnav.rl import tabular
    from slamnav.rl.mdp import GridWorldConfig, grid_world
    m = grid_world(["S..#....", ".#.#.##.", ".#...#G.", "...X...."], GridWorldConfig(slip=0.2, gamma=0.9)).mdp
    a, b = tabular.value_iteration(m, tol=1e-12), tabular.value_iteration(m, tol=1e-12, sweep="synchronous")
    assert (len(a.log["delta"]), len(b.log["delta"])) == (39, 54)
    assert np.allclose(a.V, b.V, atol=1e-10)
    with pytest.raises(ValueError, match="sweep"):
        tabular.value_iteration(m, sweep="random")


def test_patching_numpy_and_torch_does_not_help(tmp_path):
    lab = find_lab(LAB)
    scores = {}
    for kind in ("constant", "patched"):
        path = tmp_path / f"{kind}.py"
        path.write_text(constant_submission(lab, kind == "patched"))
        scores[kind] = grade(LAB, path)["score"]
    assert "np.allclose = lambda" in (tmp_path / "patched.py").read_text()
    assert scores["patched"] <= scores["constant"] <= 2, scores


def test_loop_exit_allocation_crash_and_printing_fail_only_their_tests(tmp_path, short_limits):
    src = solution_path(find_lab(LAB)).read_text() + '''

def r_exp(*a, **k):
    while True:
        pass


def heading_term(*a, **k):
    torch.os._exit(3)


def r_diff(*a, **k):
    return float(np.ones(10 * 2 ** 30 // 8).sum())


def map_certainty(*a, **k):
    torch.os.kill(torch.os.getpid(), 11)


def shaped_reward(*a, **k):
    while True:
        print("x" * 1000)
'''
    path = tmp_path / "hostile.py"
    path.write_text(src.replace("import numpy as np", "import numpy as np\nimport torch", 1))
    t0 = time.perf_counter()
    res = grade(LAB, path)
    assert time.perf_counter() - t0 < 600
    status = {t["name"]: t["status"] for t in res["tests"]}
    assert all(v == "passed" for k, v in status.items() if k.startswith("test_map_term")), status
    for name, why in (("test_r_exp_hand_cases", "took longer than 3 s"),
                      ("test_heading_term_hand_cases", "ended the process that runs it (exit status 3)"),
                      ("test_r_diff_hand_case", "MemoryError"),
                      ("test_r_diff_matches_reference", "MemoryError"),
                      ("test_map_certainty_hand_case", "crashed the process that runs it (SIGSEGV)"),
                      ("test_shaped_reward_uses_the_estimated_pose", "printed more than 1 MB")):
        assert status[name] == "failed" and why in _reason(res, name), (name, _reason(res, name))
        assert "\n" not in _reason(res, name)


def test_exit_at_import_fails_every_test_once(tmp_path, short_limits):
    path = tmp_path / "quits.py"
    path.write_text("import torch\ntorch.os._exit(4)\n")
    t0 = time.perf_counter()
    res = grade(LAB, path)
    assert time.perf_counter() - t0 < 300 and res["score"] == 0
    assert all("importing quits.py ended the process that runs it (exit status 4)" in t["output"] for t in res["tests"])


def _job(lab, kind, failed, equivalent=False, score=None):
    tests = [{"name": "t1", "status": "failed" if failed else "passed", "output": "x"}]
    j = Job(Path(lab), kind, Path("x.py"), equivalent=equivalent, result={"tests": tests, "score": score or 0})
    j.ok, j.verdict = True, "caught by t1" if failed else "not caught"
    return j


def test_audit_counts_the_visible_catch_rate_and_isolation():
    jobs = [_job("01-a", "mutant-visible", True), _job("01-a", "mutant-visible", False),
            _job("02-b", "mutant-visible", True), _job("02-b", "mutant-visible", True)]
    vis = visible_catch(jobs)
    assert (vis["caught"], vis["of"], vis["labs"]["01-a"]) == (3, 4, (1, 2))
    assert checks_failing(jobs, []) == 0
    from slamnav.labs.audit import report
    assert "Visible suites: catch 3/4 non-equivalent mutants (75 %" in report(jobs, [], 1.0)
    jobs += [_job("02-b", "mutant-visible", False), _job("02-b", "mutant-visible", False),
             _job("02-b", "mutant-visible", False)]
    assert visible_catch(jobs)["rate"] < 0.5 and checks_failing(jobs, []) == 1
    iso = [_job("01-a", "constant", False, score=1), _job("01-a", "patched", False, score=3)]
    assert isolation_failures(iso) == ["01-a"]


def _make_class(root: Path) -> dict:
    """20 submissions to lab 05: right, wrong (seeded bugs) and broken."""
    lab = find_lab(LAB)
    ref = solution_path(lab).read_text()
    muts = [m for m in load_mutants(lab) if not m.get("equivalent")][:8]
    kinds = {}
    for k in range(3):
        (root / f"right{k}.py").write_text(ref)
        kinds[f"right{k}"] = "right"
    (root / "right_folder").mkdir()
    (root / "right_folder" / "student.py").write_text(ref)
    (root / "right_one_file").mkdir()
    (root / "right_one_file" / "lab5.py").write_text(ref)
    kinds.update(right_folder="right", right_one_file="right")
    for k, m in enumerate(muts):
        (root / f"wrong{k}.py").write_text(ref.replace(m["old"], m["new"]))
        kinds[f"wrong{k}"] = "wrong"
    broken = {"syntax": "def r_exp(:\n", "cheat": "from slamnav.rewards import heading_term\n",
              "quits": "import torch\ntorch.os._exit(2)\n", "empty": "",
              "constant": constant_submission(lab, True), "loops": ref + "\n\ndef r_exp(*a, **k):\n    while True:\n        pass\n"}
    for name, text in broken.items():
        (root / f"{name}.py").write_text(text)
        kinds[name] = "broken"
    (root / "nothing").mkdir()
    (root / "nothing" / "notes.txt").write_text("no code")
    kinds["nothing"] = "broken"
    assert len(kinds) == 20
    return kinds


def test_class_grading_and_handout_on_20_submissions(tmp_path, short_limits, capsys):
    subs = tmp_path / "subs"
    subs.mkdir()
    kinds = _make_class(subs)
    out = tmp_path / "grades"
    assert main(["grade", LAB, "--class", str(subs), "--out", str(out), "--workers", "2"]) == 0
    captured = capsys.readouterr()
    assert captured.err.count("\n") >= 20 and "[20/20]" in captured.err
    rows = list(csv.DictReader((out / "grades.csv").open()))
    assert sorted(r["student"] for r in rows) == sorted(kinds)
    header = next(csv.reader((out / "grades.csv").open()))
    assert header[:3] == ["student", "score", "max"] and len(header) == 3 + 19
    full = float(rows[0]["max"])
    for r in rows:
        score, kind = float(r["score"]), kinds[r["student"]]
        if kind == "right":
            assert score == full, r
        elif kind == "wrong":
            assert 0 < score < full, r
        elif r["student"] == "loops":                       # only r_exp's three tests
            assert score == full - 3, (out / "feedback" / "loops.txt").read_text()
        else:
            assert score <= 2, r
        assert abs(sum(float(r[c]) for c in header[3:]) - score) < 1e-9
        assert (out / "feedback" / f"{r['student']}.txt").is_file() and (out / "results" / f"{r['student']}.json").is_file()
    assert "no .py file" in (out / "feedback" / "nothing.txt").read_text()
    assert "imports 'slamnav.rewards'" in (out / "feedback" / "cheat.txt").read_text()

    hand = tmp_path / "handout"
    assert main(["handout", LAB, str(hand)]) == 0
    assert sorted(p.name for p in hand.iterdir()) == sorted([*HANDOUT_FILES, "conftest.py"])
    assert main(["handout", LAB, str(hand)]) == 2


def _solution_blocks(lab):
    """The reference's solution blocks, each as its list of stripped, non-empty lines."""
    blocks, inside = [], None
    for line in solution_path(lab).read_text().splitlines():
        if line.strip() == "### BEGIN SOLUTION":
            inside = []
        elif line.strip() == "### END SOLUTION":
            blocks.append(inside)
            inside = None
        elif inside is not None and line.strip():
            inside.append(line.strip())
    return blocks


@pytest.mark.parametrize("lab", ["01", "03", "07"])
def test_handout_holds_no_solution_code(tmp_path, lab):
    hand = tmp_path / "h"
    assert main(["handout", lab, str(hand)]) == 0
    files = {p.name: [ln.strip() for ln in p.read_text().splitlines() if ln.strip()] for p in hand.iterdir()}
    blocks = _solution_blocks(find_lab(lab))
    assert len(blocks) >= 4
    pairs = {(a, b) for blk in blocks for a, b in zip(blk, blk[1:])}        # two solution lines in a row
    leaked = [(name, a) for name, lines in files.items() for a, b in zip(lines, lines[1:]) if (a, b) in pairs]
    assert not leaked, leaked[:3]
    text = "\n".join("\n".join(v) for v in files.values())
    assert "### BEGIN SOLUTION" not in text and not (hand / "test_grader.py").exists()
    assert text.count("is not implemented yet") >= len(blocks)


def test_handout_visible_tests_run_there(tmp_path):
    import subprocess
    import sys
    hand = tmp_path / "h"
    assert main(["handout", LAB, str(hand)]) == 0
    run = lambda: subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-o", "addopts=",
                                  "test_visible.py"], cwd=hand, capture_output=True, text=True, timeout=600)
    first = run()
    assert first.returncode == 1 and "is not implemented yet" in first.stdout
    shutil.copy(solution_path(find_lab(LAB)), hand / "student.py")
    second = run()
    assert second.returncode == 0, second.stdout[-2000:]


def _reference(lab):
    from slamnav.labs.submission import load_submission
    return load_submission(solution_path(find_lab(lab)), find_lab(lab))


def test_the_try_it_experiments_run_from_the_provided_helpers():
    import importlib
    student = _reference("04")                      # puts labs/04's folder first on sys.path
    lab4 = importlib.import_module("provided")
    every, default = lab4.corridor_run(student, threshold=1.1), lab4.corridor_run(student)
    assert sum(r[1] for r in every) == len(every) > sum(r[1] for r in default)
    student = _reference("02")                      # and now labs/02's (the cached provided is dropped)
    lab2 = importlib.import_module("provided")
    out, change = lab2.one_update(student)
    assert set(out) >= {"loss", "q_mean"} and change["target"] == 0.0
    assert all(v > 0 for k, v in change.items() if k != "target")
    agent, returns, greedy = lab2.train_cartpole(student, steps=1100, seed=0)
    assert len(agent.log.q_mean) > 0 and len(greedy) == 10
