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


# -- no history of the work in the product ---------------------------------------------------------
#: tracker references and the circumstances of past work, which a reader of the code, the book or
#: the results has no context for: say what the thing is, not how it came to be
HISTORY = re.compile("|".join([
    r"\bissues? #?\d+",                      # "issue 16", "issues 13"
    r"(?:^|[\s(\[])#\d{1,4}\b",              # "#16", "(#16)" (an upstream "owner/repo#290" is a citation)
    r"\bthis session\b", r"\bthe session'?s end\b", r"\b(?:\w+ )?other sessions\b",
    r"\b(?:before|after|in|of|for) this issue\b", r"\b(?:the|this) issue's\b",
]), re.I)
HISTORY_DIRS = ("slamnav", "tests", "book", "notebooks", "labs", "docs")
HISTORY_SUFFIXES = (".py", ".md", ".toml", ".yml", ".yaml", ".txt", ".ipynb")

#: Files whose hits are not history, ``path: number of hits``: none today. The test fails when a
#: listed file gains a hit or loses one (so a new history phrase in such a file is still caught).
HISTORY_EXCEPTIONS: dict[str, int] = {}


def history_files():
    skip = {"_build", "__pycache__", ".ipynb_checkpoints", "runs"}
    for d in HISTORY_DIRS:
        for p in sorted((ROOT / d).rglob("*")):
            if p.is_file() and p.suffix in HISTORY_SUFFIXES and not skip & set(p.parts) \
                    and p != Path(__file__).resolve():                     # this file holds the examples
                yield p
    yield ROOT / "README.md"
    yield from sorted((ROOT / "results").rglob("*.md"))


def history_hits(text: str) -> list[str]:
    return [line.strip() for line in text.splitlines() if HISTORY.search(line)]


def test_the_history_pattern_catches_what_it_should_and_nothing_else():
    for bad in ("see issue 16's table", "(#17)", "interrupted by the session's end", "before this issue's kernels",
                "measured while seven other sessions loaded it", "It is the issue's last suspect"):
        assert history_hits(bad), bad
    for fine in ("rlabbe/filterpy#290", "color:#333", "# 1. predict", "@pytest.fixture(scope=\"session\")",
                 "the issue of scale", "## 2 Results", "the session's book build (pytest's)"):
        assert not history_hits(fine), fine


def test_no_tracker_numbers_or_work_history_in_the_tree():
    found = {}
    for p in history_files():
        hits = history_hits(p.read_text(errors="replace"))
        if hits:
            found[str(p.relative_to(ROOT))] = hits
    new = {f: h for f, h in found.items() if f not in HISTORY_EXCEPTIONS}
    assert not new, "tracker numbers or work history (say what the thing is, not how it came to be):\n" + \
        "\n".join(f"{f}: {h}" for f, hs in new.items() for h in hs)
    changed = {f: (n, len(found.get(f, []))) for f, n in HISTORY_EXCEPTIONS.items() if len(found.get(f, [])) != n}
    assert not changed, f"update HISTORY_EXCEPTIONS (listed hits, hits now): {changed}"
