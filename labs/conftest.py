"""Shared fixtures of the lab tests: ``sub``, the submission under test.

The submission is ``$SLAMNAV_LAB_SUBMISSION`` when set (``slamnav grade`` sets it), else the
lab's own ``student.py``. Its imports are checked first (see slamnav.labs.submission).
"""

import os
import sys
from pathlib import Path

import pytest

from slamnav.labs.submission import SubmissionError, load_submission


def pytest_configure(config):
    config.addinivalue_line("markers", "points(n): the test's weight in the lab's score (default 1)")


@pytest.fixture(scope="module")
def sub(request):
    lab_dir = Path(request.path).parent
    path = os.environ.get("SLAMNAV_LAB_SUBMISSION") or lab_dir / "student.py"
    try:
        return load_submission(path, lab_dir)
    except SubmissionError as e:
        pytest.fail(str(e), pytrace=False)


@pytest.fixture(autouse=True)
def _one_torch_thread():
    """One intra-op torch thread: reproducible bits (torch only if the test already imported it)."""
    torch = sys.modules.get("torch")
    if torch is None:
        yield
        return
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)
