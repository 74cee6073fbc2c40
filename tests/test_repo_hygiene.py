"""House rules that a reader of the code can check with grep — so a test does."""

import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SOURCES = [p for d in ("slamnav", "tests", "bench") for p in (ROOT / d).rglob("*.py")]


def test_no_matplotlib_anywhere():
    pat = re.compile(r"^\s*(import|from)\s+matplotlib", re.M)
    offenders = [str(p.relative_to(ROOT)) for p in SOURCES if pat.search(p.read_text())]
    assert not offenders, f"figures are drawn with OpenCV; matplotlib imported in {offenders}"


def test_checkpoints_load_with_weights_only():
    offenders = [f"{p.relative_to(ROOT)}:{k + 1}" for p in SOURCES if p.name != "test_repo_hygiene.py"
                 for k, line in enumerate(p.read_text().splitlines())
                 if "torch.load(" in line and "weights_only=True" not in line]
    assert not offenders, f"torch.load without weights_only=True in {offenders}"


def test_notebooks_are_committed_without_outputs():
    for nb in ROOT.rglob("*.ipynb"):
        if {".ipynb_checkpoints", ".venv", "_build", "runs"} & set(nb.parts):   # build outputs, never committed
            continue
        cells = json.loads(nb.read_text()).get("cells", [])
        assert not any(c.get("outputs") or c.get("execution_count") for c in cells if c["cell_type"] == "code"), nb


def test_no_global_numpy_seeding_in_the_package():
    pat = re.compile(r"np\.random\.seed\(|np\.random\.(rand|randn|randint|uniform|normal|choice)\(")
    offenders = [str(p.relative_to(ROOT)) for p in (ROOT / "slamnav").rglob("*.py") if pat.search(p.read_text())]
    assert not offenders, f"global numpy RNG used in {offenders}; pass a Generator"
