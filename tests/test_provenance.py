"""Every published run says which code made it: a provenance.json in each run directory under
results/, whose commit is a full hash that exists in this repository's history."""

import json
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "results"


def run_dirs() -> list[Path]:
    """A run directory: one holding a training run's status.json or a sim-to-real seed's metrics.json."""
    return sorted({p.parent for name in ("status.json", "metrics.json") for p in RESULTS.rglob(name)})


def _git(*args) -> subprocess.CompletedProcess:
    return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True)


def test_every_published_run_has_a_provenance_with_a_full_commit():
    dirs = run_dirs()
    assert len(dirs) > 100                               # medium, quick, diagnosis, sim-to-real
    missing = [d.relative_to(RESULTS).as_posix() for d in dirs if not (d / "provenance.json").is_file()]
    assert not missing, f"run directories without provenance.json: {missing[:5]} ({len(missing)})"
    for d in dirs:
        prov = json.loads((d / "provenance.json").read_text())
        assert re.fullmatch(r"[0-9a-f]{40}", prov.get("commit") or ""), d
        assert prov.get("command"), d
        if prov.get("recorded") is not None:
            assert prov["recorded"] == "after the fact", d


def test_every_recorded_commit_is_in_the_history():
    if _git("rev-parse", "--is-inside-work-tree").returncode != 0:
        pytest.skip("not a git checkout")
    if _git("rev-parse", "--is-shallow-repository").stdout.strip() == "true":
        pytest.skip("a shallow clone lacks the history the runs were made from")
    commits = {json.loads((d / "provenance.json").read_text())["commit"] for d in run_dirs()
               if (d / "provenance.json").is_file()}
    assert commits
    for c in sorted(commits):
        assert _git("cat-file", "-e", f"{c}^{{commit}}").returncode == 0, f"{c} is not a commit of this repository"
