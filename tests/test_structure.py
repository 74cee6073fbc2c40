"""How the package hangs together: dependencies run one way, and the cheap paths stay cheap.

Layers (thesis pipeline order): layout → world → env (``slamnav.sim``) → SLAM (``slamnav.slam``)
→ reward (``slamnav.rewards``) → agent (``slamnav.rl``) → setup and training (``slamnav.build``,
``slamnav.train``) → metrics (``slamnav.evaluate``, ``slamnav.experiments``) → figures
(``slamnav.viz``). A package may import the helpers ``validation``/``atomic`` and what is below it.

Around the layers: the *core* (the thesis's code, :data:`CORE`) never imports the *apparatus*
(figures, book, labs, studies, :data:`APPARATUS`); no module imports another module's private
name; and the import graph, counting imports inside functions too, has no circle.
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


#: the thesis's code: simulator, SLAM, RL, rewards, setup/training/evaluation, sim-to-real, the
#: experiments and their sweeps, configs, and the helpers they stand on
CORE = {"sim", "slam", "rl", "rewards", "build", "train", "evaluate", "policy", "slam_loop", "sim2real",
        "experiments", "config", "validation", "atomic", "state", "checkpoints", "stopping", "run_log",
        "run_hooks", "provenance", "progress", "run_profile"}
#: what stands around it: figures and 3-D scenes, the book's build and index, the labs' graders,
#: the scripted demos and teaching helpers, one-off studies and their reports
APPARATUS = {"viz", "studies", "book_build", "docindex", "labs", "demos", "teaching"}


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


def module_name(f: Path) -> str:
    parts = list(f.relative_to(PKG.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(f): f for f in PKG.rglob("*.py")}


def part_of(f: Path) -> str:
    return f.relative_to(PKG).parts[0].removesuffix(".py")


def test_every_module_is_core_or_apparatus_or_the_top():
    """A new top-level module says which side it is on (the top: the package itself, the CLI and
    the registered environments, which import both)."""
    top = {"__init__", "cli", "envs"}
    parts = {part_of(f) for f in PKG.rglob("*.py")}
    assert parts - CORE - APPARATUS - top == set()
    assert not CORE & APPARATUS


def test_the_core_never_imports_the_apparatus():
    bad = [f"{f.relative_to(PKG.parent)}:{line} imports {mod}"
           for f in PKG.rglob("*.py") if part_of(f) in CORE
           for mod, _, line in imports_of(f)
           if mod.split(".")[0] == "slamnav" and len(mod.split(".")) > 1 and mod.split(".")[1] in APPARATUS]
    assert not bad, "\n".join(bad)


def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def test_no_module_imports_another_modules_private_names():
    """``from slamnav.x import _y`` and ``import slamnav.x as m; m._y`` both count."""
    bad = []
    for f in PKG.rglob("*.py"):
        tree = ast.parse(f.read_text(encoding="utf-8"))
        aliases = {}
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("slamnav"):
                for a in node.names:
                    if _private(a.name):
                        bad.append(f"{f.relative_to(PKG.parent)}:{node.lineno} imports {node.module}.{a.name}")
                    elif f"{node.module}.{a.name}" in MODULES:
                        aliases[a.asname or a.name] = f"{node.module}.{a.name}"
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.startswith("slamnav") and a.asname:
                        aliases[a.asname] = a.name
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in aliases and _private(node.attr)):
                bad.append(f"{f.relative_to(PKG.parent)}:{node.lineno} reads {aliases[node.value.id]}.{node.attr}")
    assert not bad, "\n".join(bad)


def import_graph() -> dict[str, set[str]]:
    """Module → the slamnav modules it imports, at module level or inside functions."""
    graph = {}
    for me, f in MODULES.items():
        out = set()
        for mod, names, _ in imports_of(f):
            if not mod.startswith("slamnav"):
                continue
            subs = {f"{mod}.{n}" for n in names if f"{mod}.{n}" in MODULES}
            out |= subs or {mod}
            if subs and len(subs) < len(names):           # names of the module itself, too
                out.add(mod)
        graph[me] = {m for m in out if m in MODULES and m != me}
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_circles_finds_a_circle_through_a_function_level_import():
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert circles({"a": {"b"}, "b": set()}) == []


def test_the_import_graph_has_no_circle():
    found = circles(import_graph())
    assert not found, "import circles (module-level and function-level imports together):\n" + \
        "\n".join(" ↔ ".join(c) for c in found)


def _modules_after(code: str) -> set[str]:
    out = subprocess.run([sys.executable, "-c", code + "\nimport sys\nprint(' '.join(sorted(sys.modules)))"],
                         capture_output=True, text=True, check=True, cwd=PKG.parent)
    return set(out.stdout.split())


HEAVY = {"torch", "numba", "pymunk", "cv2"}


@pytest.mark.parametrize("name", ["thesis", "quick"])
def test_loading_a_training_config_imports_nothing_heavy(name):
    """The config's tables are typed (NavConfig, DDPGConfig, RBPFOptions) and defined in light
    modules, so reading and validating one imports none of torch, numba, pymunk, OpenCV."""
    mods = _modules_after(f"from slamnav.config import load_config\n"
                          f"cfg = load_config({name!r}, ['agent.hidden=[8, 8]', 'slam.options.linear_update=0.1'])\n"
                          "from slamnav.rl.config import DDPGConfig\nfrom slamnav.sim.config import NavConfig\n"
                          "from slamnav.slam.options import RBPFOptions\n"
                          "assert isinstance(cfg.env, NavConfig) and isinstance(cfg.agent, DDPGConfig)\n"
                          "assert isinstance(cfg.slam.options, RBPFOptions) and cfg.agent.hidden == (8, 8)")
    assert "slamnav.config" in mods
    assert not {m.split(".")[0] for m in mods} & HEAVY, sorted(m for m in mods if m.split(".")[0] in HEAVY)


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
