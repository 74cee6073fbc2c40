"""How the package hangs together: dependencies run one way, and the cheap paths stay cheap.

Layers (thesis pipeline order): layout → world → env (``slamnav.sim``) → SLAM (``slamnav.slam``)
→ reward (``slamnav.rewards``) → agent (``slamnav.rl``) → setup and training (``slamnav.build``,
``slamnav.train``) → metrics (``slamnav.evaluate``, ``slamnav.experiments``) → figures
(``slamnav.viz``). A package may import the helpers ``validation``/``atomic`` and what is below it.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "slamnav"

#: package → slamnav top-level modules/packages it must never import
FORBIDDEN = {
    "sim": {"rewards", "viz", "slam", "rl", "train", "build", "config", "evaluate", "experiments", "sim2real",
            "envs", "slam_loop", "policy", "cli"},
    "slam": {"sim", "rewards", "rl", "train", "build", "viz", "evaluate", "experiments", "sim2real", "envs"},
    "rl": {"sim", "slam", "rewards", "train", "build", "viz", "evaluate", "experiments", "sim2real", "envs"},
    "rewards": {"rl", "slam", "train", "build", "viz", "evaluate", "experiments", "sim2real", "config", "envs"},
    "config": {"train", "build", "viz", "evaluate", "experiments", "sim2real", "envs", "cli"},
}


def imports_of(path: Path):
    """(imported module, imported names, line) of every import statement in ``path``."""
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module:
            yield node.module, [a.name for a in node.names], node.lineno
        elif isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, [], node.lineno


def files_of(part: str):
    d = PKG / part
    return sorted(d.rglob("*.py")) if d.is_dir() else [PKG / f"{part}.py"]


@pytest.mark.parametrize("part", sorted(FORBIDDEN))
def test_dependencies_run_one_way(part):
    bad = []
    for f in files_of(part):
        for mod, _, line in imports_of(f):
            top = mod.split(".")
            if top[0] == "slamnav" and len(top) > 1 and top[1] in FORBIDDEN[part]:
                bad.append(f"{f.relative_to(PKG.parent)}:{line} imports {mod}")
    assert not bad, "\n".join(bad)


def test_only_the_top_imports_the_figures():
    allowed = {"viz", "envs", "cli", "book_build", "labs", "demos"}
    bad = [f"{f.relative_to(PKG.parent)}:{line}" for f in PKG.rglob("*.py")
           for mod, _, line in imports_of(f)
           if mod.startswith("slamnav.viz") and f.relative_to(PKG).parts[0].removesuffix(".py") not in allowed]
    assert not bad, bad


@pytest.mark.parametrize("user", ["evaluate.py", "sim2real", "policy.py"])
def test_evaluation_and_sim2real_use_the_setup_module_not_train(user):
    for f in files_of(user.removesuffix(".py")):
        for mod, names, line in imports_of(f):
            if mod == "slamnav.train":
                assert not {"build", "nav_config", "Setup"} & set(names), f"{f}:{line} imports {names} from train"


def _modules_after(code: str) -> set[str]:
    out = subprocess.run([sys.executable, "-c", code + "\nimport sys\nprint(' '.join(sorted(sys.modules)))"],
                         capture_output=True, text=True, check=True, cwd=PKG.parent)
    return set(out.stdout.split())


def test_loading_a_toml_layout_does_not_import_numba():
    mods = _modules_after("from slamnav.sim.layout import load_layout\nload_layout('tour')")
    assert "slamnav.sim.layout" in mods
    assert not {"numba", "torch", "pymunk", "cv2"} & mods


@pytest.mark.parametrize("argv", [["--help"], ["train", "--help"], ["sweep", "--help"], ["sim2real", "--help"]])
def test_help_does_not_import_torch(argv):
    mods = _modules_after(f"from slamnav.cli import main\ntry:\n    main({argv!r})\nexcept SystemExit:\n    pass")
    assert "slamnav.cli" in mods
    assert not {"torch", "numba", "pymunk"} & mods


def test_matplotlib_is_not_installed():
    """The project is matplotlib-free, not only matplotlib-unimported (filterpy, the one test
    dependency that asks for it, is installed with --no-deps)."""
    import importlib.util
    assert importlib.util.find_spec("matplotlib") is None
