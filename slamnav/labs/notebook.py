"""Helpers for the lab notebooks (``labs/NN-name/lab.md``).

``student = load_student("01")`` imports the lab's ``student.py`` (or ``$SLAMNAV_LAB_SUBMISSION``)
and puts the lab folder on ``sys.path`` so that ``import provided`` works. Cells that call the
student's functions run inside ``with attempt():`` -- while a function is still a stub the cell
prints a friendly line instead of failing, so the notebook (and the book) always executes; a cell that needs an earlier cell's result
(a ``NameError`` while that cell could not run) says so instead of failing.
"""

from __future__ import annotations

import os
from contextlib import contextmanager

from slamnav.labs import find_lab
from slamnav.labs.submission import load_submission

__all__ = ["load_student", "attempt"]


def load_student(lab: str):
    """The student's module for ``lab`` (its imports are checked like the grader's)."""
    lab_dir = find_lab(lab)
    return load_submission(os.environ.get("SLAMNAV_LAB_SUBMISSION") or lab_dir / "student.py", lab_dir)


@contextmanager
def attempt():
    """Run a cell's body; a ``NotImplementedError`` prints one friendly line instead of raising."""
    try:
        yield
    except NotImplementedError as e:
        print(f"({e}: fill it in student.py, then re-run this cell.)")
    except NameError as e:
        print(f"({e}: this cell needs the results of the cells above, which need your functions first.)")
