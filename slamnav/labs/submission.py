"""Loading a lab submission: its imports are checked against an allow-list first.

A submission may import numpy, torch, math and a few standard-library helpers, and the lab's
``provided.py`` (only the names in its ``__all__``). Importing the package (``slamnav``), whose
reference functions are the answers, is refused -- as are ``importlib``, ``__import__``,
``exec`` and ``eval``, which would get round the check.
"""

from __future__ import annotations

import ast
import importlib.util
import itertools
import sys
from pathlib import Path

ALLOWED_MODULES = frozenset({"numpy", "torch", "math", "typing", "__future__", "dataclasses",
                             "collections", "functools", "itertools", "copy", "provided"})
FORBIDDEN_NAMES = frozenset({"__import__", "exec", "eval", "compile", "importlib", "globals", "__builtins__"})
_counter = itertools.count()


class SubmissionError(Exception):
    """The submission cannot be graded (not found, syntax error, a forbidden import)."""


def _provided_names(lab_dir: Path) -> set[str] | None:
    p = lab_dir / "provided.py"
    if not p.exists():
        return None
    for node in ast.parse(p.read_text()).body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "__all__" for t in node.targets):
            return set(ast.literal_eval(node.value))
    return set()


def check_source(source: str, filename: str, lab_dir: Path) -> None:
    """Raise :class:`SubmissionError` for a syntax error or an import outside the allow-list."""
    try:
        tree = ast.parse(source, filename=filename)
    except SyntaxError as e:
        raise SubmissionError(f"{Path(filename).name} has a syntax error at line {e.lineno}: {e.msg}") from None
    name = Path(filename).name
    provided = _provided_names(lab_dir)
    allowed = ", ".join(sorted(ALLOWED_MODULES - {"__future__"}))
    for node in ast.walk(tree):
        mods = []
        if isinstance(node, ast.Import):
            mods = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                raise SubmissionError(f"{name} line {node.lineno}: relative imports are not allowed")
            mods = [node.module or ""]
            if node.module == "provided" and provided is not None:
                bad = [a.name for a in node.names if a.name not in provided]
                if bad:
                    raise SubmissionError(f"{name} line {node.lineno}: provided.py has no public name "
                                          f"{bad[0]!r} (it offers {', '.join(sorted(provided))})")
        for m in mods:
            if m.split(".")[0] not in ALLOWED_MODULES or (m == "provided" and provided is None):
                raise SubmissionError(f"{name} line {node.lineno} imports {m!r}: a submission may import only "
                                      f"{allowed} (write the answer yourself rather than calling the package's)")
        if isinstance(node, ast.Name) and node.id in FORBIDDEN_NAMES:
            raise SubmissionError(f"{name} line {node.lineno} uses {node.id!r}, which a submission may not use")
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "provided"
                and provided is not None and node.attr not in provided):
            raise SubmissionError(f"{name} line {node.lineno}: provided.{node.attr} is not one of provided.py's "
                                  f"public names ({', '.join(sorted(provided))})")


def use_lab_path(lab_dir: str | Path) -> None:
    """Put ``lab_dir`` first on ``sys.path`` so that ``import provided`` finds that lab's helpers."""
    lab_dir = Path(lab_dir)
    if str(lab_dir) in sys.path:
        sys.path.remove(str(lab_dir))
    sys.path.insert(0, str(lab_dir))
    cached = sys.modules.get("provided")        # another lab's provided.py, from an earlier grading
    if cached is not None and Path(getattr(cached, "__file__", "") or "").parent != lab_dir:
        del sys.modules["provided"]


def load_submission(path: str | Path, lab_dir: str | Path):
    """Check and import the submission at ``path`` as a fresh module (the lab folder on
    ``sys.path`` so that ``import provided`` finds the lab's helpers)."""
    path, lab_dir = Path(path), Path(lab_dir)
    if not path.is_file():
        raise SubmissionError(f"no submission file {path}")
    source = path.read_text()
    check_source(source, str(path), lab_dir)
    use_lab_path(lab_dir)
    mod_name = f"_lab_submission_{next(_counter)}"
    spec = importlib.util.spec_from_file_location(mod_name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[mod_name] = module
    try:
        spec.loader.exec_module(module)
    except Exception as e:
        raise SubmissionError(f"importing {path.name} raised {type(e).__name__}: {e}") from None
    return module
