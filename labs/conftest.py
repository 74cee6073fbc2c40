"""Shared fixtures of the lab tests: ``sub``, the submission under test.

The submission is ``$SLAMNAV_LAB_SUBMISSION`` when set (``slamnav grade`` sets it), else the
lab's own ``student.py``. Its imports are checked first (see slamnav.labs.submission).

Under ``slamnav grade`` (or with ``SLAMNAV_LAB_ISOLATE=1``) the submission runs in a separate
process (slamnav.labs.sandbox): ``sub.f(...)`` calls it there and gets data back, with a time and
memory limit per test. Running ``pytest test_visible.py`` yourself imports ``student.py`` here
instead, so that ``print`` and the debugger work while you develop.
"""

import os
import sys
from pathlib import Path

import pytest

from slamnav.labs.sandbox import LocalSubmission, Sandbox, SandboxFailure
from slamnav.labs.submission import SubmissionError, load_submission, use_lab_path


def pytest_configure(config):
    config.addinivalue_line("markers", "points(n): the test's weight in the lab's score (default 1)")


def pytest_collectstart(collector):
    """A lab's test file may ``import provided`` at its top: that lab's folder first on sys.path."""
    path = getattr(collector, "path", None)
    if path is not None and path.suffix == ".py" and (path.parent / "provided.py").is_file():
        use_lab_path(path.parent)


@pytest.fixture(scope="module")
def sub(request):
    lab_dir = Path(request.path).parent
    chosen = os.environ.get("SLAMNAV_LAB_SUBMISSION")
    path = chosen or lab_dir / "student.py"
    if chosen or os.environ.get("SLAMNAV_LAB_ISOLATE") == "1":
        use_lab_path(lab_dir)                   # the grader's own ``import provided``
        box = Sandbox(path, lab_dir, pickle_by_value=[request.module])
        try:
            box._start()
        except SandboxFailure as e:
            box.close()
            pytest.fail(str(e), pytrace=False)
        yield box
        box.close()
        return
    try:
        yield LocalSubmission(load_submission(path, lab_dir))
    except SubmissionError as e:
        pytest.fail(str(e), pytrace=False)


@pytest.fixture(autouse=True)
def _test_budget(request):
    """Each test starts with the full per-test time limit of the submission's process."""
    if "sub" in request.fixturenames:
        request.getfixturevalue("sub").begin_test(request.node.name)
    yield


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
