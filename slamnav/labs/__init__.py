"""Course labs (``labs/``): finding a lab, loading a submission, stubs, grading, the mutant audit.

* :mod:`slamnav.labs.submission` -- load a student's file after checking its imports;
* :mod:`slamnav.labs.stubs`      -- ``student.py`` generated from ``labs/_solutions/`` (markers
  ``### BEGIN SOLUTION`` / ``### END SOLUTION``), and the check that the committed stubs are current;
* :mod:`slamnav.labs.sandbox`    -- the submission in its own process: its results come back as
  data, the grader's checks stay out of its reach; time, memory and output limits;
* :mod:`slamnav.labs.grade`      -- grading one submission (``slamnav grade NN [FILE] [--json results.json]``, parsed in :mod:`slamnav.labs.command`);
* :mod:`slamnav.labs.lecturer`   -- ``slamnav grade NN --class DIR`` (a gradebook and feedback for a
  folder of submissions) and ``slamnav handout NN OUT`` (what students receive);
* :mod:`slamnav.labs.audit`      -- ``make labs``: stubs current, references pass, stubs fail,
  every seeded bug (``labs/_mutants/*.toml``) caught, the visible suites' share of them, isolation;
* :mod:`slamnav.labs.notebook`   -- helpers for the lab notebooks (``lab.md``).
"""

from __future__ import annotations

import os
import re
from pathlib import Path

__all__ = ["LabError", "labs_root", "lab_dirs", "find_lab", "solution_path", "mutants_path"]

_LAB_DIR = re.compile(r"^(\d\d)-([a-z0-9-]+)$")


class LabError(ValueError):
    """A user error: unknown lab, missing file. Its message is one line."""


def labs_root() -> Path:
    """The ``labs/`` folder: ``$SLAMNAV_LABS_DIR``, else beside the package, else ``./labs``."""
    env = os.environ.get("SLAMNAV_LABS_DIR")
    for cand in ([Path(env)] if env else []) + [Path(__file__).resolve().parents[2] / "labs", Path.cwd() / "labs"]:
        if cand.is_dir():
            return cand
    raise LabError("no labs/ folder found (set SLAMNAV_LABS_DIR to the repository's labs/ folder)")


def lab_dirs() -> list[Path]:
    """Every lab folder ``labs/NN-name``, in order."""
    return sorted(p for p in labs_root().iterdir() if p.is_dir() and _LAB_DIR.match(p.name))


def find_lab(key: str | int) -> Path:
    """The lab folder named by ``key``: ``1``, ``01``, ``01-mdp`` or ``mdp``."""
    key = str(key).strip().rstrip("/").split("/")[-1]
    dirs = lab_dirs()
    for d in dirs:
        num, name = _LAB_DIR.match(d.name).groups()
        if key in (d.name, name) or (key.isdigit() and int(key) == int(num)):
            return d
    raise LabError(f"unknown lab {key!r}; labs: {', '.join(d.name for d in dirs)}")


def solution_path(lab_dir: Path) -> Path:
    """``labs/_solutions/NN_name.py`` of ``labs/NN-name``."""
    return lab_dir.parent / "_solutions" / (lab_dir.name.replace("-", "_") + ".py")


def mutants_path(lab_dir: Path) -> Path:
    """``labs/_mutants/NN-name.toml``: the lab's seeded bugs."""
    return lab_dir.parent / "_mutants" / (lab_dir.name + ".toml")
