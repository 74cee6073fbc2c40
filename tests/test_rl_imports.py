"""Dependencies run one way: ``slamnav.rl`` (the agent layer) imports nothing from the layers above
or beside it (``sim``, ``slam``, ``train``, ...), and its imports are at module level."""

import ast
from pathlib import Path

import slamnav.rl

RL = Path(slamnav.rl.__file__).parent
ALLOWED = ("slamnav.rl", "slamnav.validation", "slamnav.atomic")  # rl, and the base utilities


def _imports(tree):
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield node, [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            yield node, [node.module]


def test_rl_imports_only_itself_from_slamnav_and_only_at_top_level():
    files = sorted(RL.rglob("*.py"))
    assert len(files) > 10
    for path in files:
        tree = ast.parse(path.read_text())
        top = {id(n) for n in tree.body}
        for node, names in _imports(tree):
            for name in names:
                if name.startswith("slamnav"):
                    assert name.startswith(ALLOWED), f"{path.relative_to(RL)}: imports {name}"
            assert id(node) in top, f"{path.relative_to(RL)}:{node.lineno}: function-local import of {names}"
