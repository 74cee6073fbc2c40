"""The lab infrastructure: stub generation, the submission loader, ``slamnav grade``.
(The graders themselves are tested by ``make labs``: references, stubs, seeded bugs.)"""

import json

import pytest

from slamnav.cli import main
from slamnav.labs import find_lab, lab_dirs, solution_path
from slamnav.labs.audit import load_mutants
from slamnav.labs.stubs import make_stub, stale_stubs
from slamnav.labs.submission import SubmissionError, check_source

SOL = '''import numpy as np


class Noise:
    def sample(self, rng):
        """doc"""
        ### BEGIN SOLUTION
        return rng.random()
        ### END SOLUTION


def f(x):
    ### BEGIN SOLUTION
    return x + 1
    ### END SOLUTION
'''


def test_make_stub_replaces_each_block_with_a_named_raise():
    stub = make_stub(SOL)
    assert 'raise NotImplementedError("Noise.sample is not implemented yet")' in stub
    assert '    raise NotImplementedError("f is not implemented yet")' in stub
    assert "rng.random()" not in stub and "x + 1" not in stub and '"""doc"""' in stub
    ns = {}
    exec(stub, ns)
    with pytest.raises(NotImplementedError, match="f is not implemented yet"):
        ns["f"](1)


def test_make_stub_rejects_unbalanced_markers():
    with pytest.raises(ValueError, match="without"):
        make_stub("def f():\n    ### BEGIN SOLUTION\n    return 1\n")


def test_committed_stubs_are_current():
    assert stale_stubs(write=False) == [], "run `python -m slamnav.labs.stubs` and commit labs/*/student.py"


def test_every_lab_has_a_solution_and_at_least_eight_real_mutants():
    for lab in lab_dirs():
        assert solution_path(lab).exists(), lab
        muts = load_mutants(lab)              # raises when an old snippet is not found exactly once
        assert sum(not m.get("equivalent", False) for m in muts) >= 8, lab.name


@pytest.mark.parametrize("src, msg", [
    ("from slamnav.rl.tabular import value_iteration\n", "imports 'slamnav.rl.tabular'"),
    ("import importlib\n", "imports 'importlib'"),
    ("x = __import__('slamnav')\n", "uses '__import__'"),
    ("def f(:\n", "syntax error at line 1"),
])
def test_submission_import_check(src, msg):
    with pytest.raises(SubmissionError, match=msg.replace("(", r"\(")):
        check_source(src, "student.py", find_lab("01"))


def test_find_lab_accepts_number_and_name():
    assert find_lab("1") == find_lab("01") == find_lab("01-mdp") == find_lab("mdp")


def test_grade_unknown_lab_and_missing_file_exit_2(capsys, tmp_path):
    assert main(["grade", "99"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown lab '99'" in err[0]
    assert main(["grade", "01", str(tmp_path / "nope.py")]) == 2
    assert "no such submission file" in capsys.readouterr().err


def test_grade_reference_passes_and_writes_results_json(capsys, tmp_path):
    out = tmp_path / "results.json"
    assert main(["grade", "01", str(solution_path(find_lab("01"))), "--json", str(out)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert all(line.startswith("PASS  ") for line in lines[:-1]) and lines[-1].startswith("score: ")
    res = json.loads(out.read_text())
    assert res["score"] == res["max_score"] == len(res["tests"]) > 5
    assert set(res["tests"][0]) == {"name", "score", "max_score", "status", "output"}


def test_grade_stub_fails_every_test_with_not_implemented(capsys):
    assert main(["grade", "01"]) == 1
    lines = capsys.readouterr().out.strip().splitlines()[:-1]
    assert lines and all(line.startswith("FAIL  ") and "is not implemented yet" in line for line in lines)


def test_grade_rejects_a_submission_calling_the_package(capsys, tmp_path):
    cheat = tmp_path / "cheat.py"
    cheat.write_text("from slamnav.rl.tabular import epsilon_greedy, value_iteration\n")
    assert main(["grade", "01", str(cheat)]) == 1
    lines = capsys.readouterr().out.strip().splitlines()[:-1]
    assert all("cheat.py line 1 imports 'slamnav.rl.tabular'" in line for line in lines)
