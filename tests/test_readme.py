"""The README and the book's manual (appendix *Using slamnav*: ``book/appendix_usage.md`` and
the pages listed under it in ``book/_toc.yml``) run as written: every shell command of their
usage sections and every ```python block, each in a fresh process, in a temporary directory
(where they write their ``runs/``), with ``slamnav`` and ``python`` on PATH as
``. .venv/bin/activate`` puts them. A command continued over lines with a trailing backslash
is run as the one line it is.

What is not run as written, and why (nothing else may be skipped: a new command in a usage
section is run by this test, or the test fails):

* ``. .venv/bin/activate`` — it enters the environment this test is already running in; instead
  the test checks that the activate script exists beside the interpreter and puts that directory
  first on PATH, which is what the script does.
* ``make TARGET`` — the targets build the environment, the book or the suite, or start servers
  (``book-serve``, ``lab``); the test dry-runs each (``make -n TARGET`` in the repository), which
  fails for a target the Makefile does not have. CI runs ``make book`` and ``make test`` themselves.
* ``--backend ray --address auto`` — needs a Ray cluster.
* Sizes only (:data:`SHRINK`): the thesis-size ``train thesis`` gets tiny ``--set`` sizes
  appended, and sweeps run the ``tiny`` profile on seed 0 instead of ``quick``/``full``
  (minutes to hours otherwise). The commands, flags and paths are otherwise the documents'.

Blocks marked ```text (a usage synopsis, the medium campaign's hours-long command) are shown,
not run; the lab page's commands are the labs' own tests (``make labs``).

The README's benchmark table names a command per benchmark; each script exists and takes the
flags shown (``--help``). The manual's configuration reference lists every key of a training
config with its default, checked against the dataclasses. Every line of the manual's code
blocks fits the book's column (the page check's 88 columns, tests/book_pages.py).
"""

from __future__ import annotations

import dataclasses
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
MANUAL = ROOT / "book" / "appendix_usage.md"
BIN = Path(sys.executable).parent


def manual_pages() -> list[Path]:
    """The manual's pages: ``book/appendix_usage.md`` and its sections in ``book/_toc.yml``."""
    toc = yaml.safe_load((ROOT / "book" / "_toc.yml").read_text())
    for part in toc["parts"]:
        for ch in part["chapters"]:
            if ch["file"] == "book/appendix_usage":
                return [MANUAL] + [ROOT / f"{s['file']}.md" for s in ch.get("sections", [])]
    raise AssertionError("book/_toc.yml does not list book/appendix_usage")


MANUAL_PAGES = manual_pages()
PAGE = {p.stem.removeprefix("appendix_usage_"): p for p in MANUAL_PAGES[1:]}
#: the widest code line the book's column shows without scrolling (tests/book_pages.py)
CODE_COLUMNS = 88

#: (document, section, group) whose ```bash blocks are run, in this order; a group shares a directory
USAGE = [(README, "Quick start", "first"), (README, "Where to read", "first"), (MANUAL, "Setting up and running", "first"),
         (README, "Run an experiment", "readme"),
         (PAGE["training"], "Training and evaluation", "demo"), (PAGE["sim2real"], "Algorithm 9", "demo"),
         (PAGE["training"], "Experiments", "sweep"), (PAGE["figures"], "Figures", "sweep")]
GROUPS = sorted({g for _, _, g in USAGE})

SKIP = [(re.compile(r"--backend ray --address auto"), "needs a Ray cluster"),
        (re.compile(r"^\. \.venv/bin/activate$"), "PATH already starts with the venv's bin (see the docstring)")]

TINY_TRAIN = ("--set episodes=2 --set max_steps=30 --set warmup_steps=20 --set 'agent.hidden=[16, 16, 16]' "
              "--set agent.batch_size=16 --set slam.n_particles=3")
SHRINK = [(re.compile(r"^make (\S+)"), rf"make -n -C {ROOT} \1"),
          (re.compile(r"^(slamnav train thesis .*)$"), rf"\1 {TINY_TRAIN}"),
          (re.compile(r"--profile (quick|full)( --seeds \S+)?( --workers \d+)?"), "--profile tiny --seeds 0 --workers 2"),
          (re.compile(r"runs/quick/(exp\d)"), r"runs/tiny/\1")]


def sections(text: str):
    """(heading, language, code) for every fenced block, under its nearest heading."""
    heading, out, lang, buf = "", [], None, []
    for line in text.splitlines():
        if lang is None and line.startswith("#"):
            heading = line.lstrip("#").strip()
        elif line.startswith("```"):
            if lang is None:
                lang, buf = line[3:].strip(), []
            else:
                out.append((heading, lang, "\n".join(buf)))
                lang = None
        elif lang is not None:
            buf.append(line)
    return out


def join_continuations(code: str) -> str:
    """``code`` with each backslash-continued command joined into one line (one space between)."""
    return re.sub(r"[ \t]*\\\n[ \t]*", " ", code)


def commands(group: str) -> list[str]:
    """The command lines of the bash blocks of ``group``'s sections, in :data:`USAGE` order."""
    out = []
    for doc, name, g in USAGE:
        if g != group:
            continue
        for heading, lang, code in sections(doc.read_text()):
            if lang == "bash" and heading.startswith(name):
                out += [l.strip() for l in join_continuations(code).splitlines()
                        if l.strip() and not l.strip().startswith("#")]
    return out


def command_line(line: str) -> str | None:
    """The line as run (None: skipped for a reason in :data:`SKIP`)."""
    cmd = line.split("  #")[0].strip()
    for rx, _why in SKIP:
        if rx.search(cmd):
            return None
    for rx, repl in SHRINK:
        cmd = rx.sub(repl, cmd)
    return cmd


def environ() -> dict:
    return dict(os.environ, PATH=f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}", PYTHONPATH=str(ROOT),
                OMP_NUM_THREADS="1", SLAMNAV_PROFILE="quick", VIRTUAL_ENV=str(BIN.parent))


def run(cmd: str, cwd: Path, timeout: int = 600) -> subprocess.CompletedProcess:
    r = subprocess.run(["bash", "-c", cmd], cwd=cwd, env=environ(), capture_output=True, text=True,
                       timeout=timeout, input="\n")
    assert r.returncode == 0, f"README command failed ({r.returncode}): {cmd}\n{r.stdout[-2000:]}\n{r.stderr[-3000:]}"
    assert "Traceback" not in r.stderr, f"{cmd}\n{r.stderr[-3000:]}"
    return r


def test_the_documents_have_what_this_test_runs():
    for doc, name, _ in USAGE:
        found = [h for h, lang, _ in sections(doc.read_text()) if lang == "bash" and h.startswith(name)]
        assert found, f"{doc.name}: no bash block under a heading '{name}'"
    blocks = [b for doc in [README, *MANUAL_PAGES] for b in sections(doc.read_text())]
    assert sum(lang == "python" for _, lang, _ in blocks) >= 5
    assert (BIN / "activate").exists() and (BIN / "slamnav").exists()      # what `. .venv/bin/activate` gives
    first = [l.split("  #")[0].strip() for l in commands("first")]
    assert {"make book", "make test", "make setup", ". .venv/bin/activate"} <= set(first)


def test_the_readme_is_a_front_door():
    """Short, with the two commands first and the manual in the book, not here."""
    text = README.read_text()
    assert len(text.splitlines()) <= 300
    quick = [c for h, lang, c in sections(text) if lang == "bash" and h == "Quick start"]
    assert [l.split("#")[0].strip() for l in quick[0].splitlines()] == ["make book", "make test"]
    assert "Using slamnav" in text and "How slamnav is built" in text


def test_continued_commands_are_run_as_one_line():
    code = "slamnav train thesis --set env=env2 \\\n    --out runs/x\nslamnav evaluate runs/x"
    assert join_continuations(code).splitlines() == ["slamnav train thesis --set env=env2 --out runs/x",
                                                     "slamnav evaluate runs/x"]
    assert command_line(join_continuations(code).splitlines()[0]).endswith(TINY_TRAIN)
    continued = [c for g in GROUPS for c in commands(g) if c.endswith("\\")]
    assert not continued, f"a continuation was not joined: {continued}"


def test_the_manual_is_split_into_pages_and_its_code_fits_the_column():
    """Each page a reader can take in (the page check holds them to 20 000 px); no code line
    wider than the book's column, so no block scrolls sideways."""
    assert len(MANUAL_PAGES) >= 5 and all(p.is_file() for p in MANUAL_PAGES)
    wide = [f"{p.name}: {len(l)} columns: {l[:50]}..." for p in MANUAL_PAGES
            for _, _, code in sections(p.read_text()) for l in code.splitlines() if len(l) > CODE_COLUMNS]
    assert not wide, "code lines too wide for the book's column:\n" + "\n".join(wide)


def test_make_dry_runs_fail_for_a_target_that_does_not_exist(tmp_path):
    with pytest.raises(AssertionError, match="README command failed"):
        run(command_line("make no-such-target"), tmp_path)


BENCH_ROW = re.compile(r"^\|[^|]*\| `([^`]+)` \|", re.M)


def test_the_benchmark_table_names_commands_that_exist(tmp_path):
    text = README.read_text().split("## Benchmarks", 1)[1]
    cmds = BENCH_ROW.findall(text)
    assert len(cmds) >= 5, cmds
    for cmd in cmds:
        words = cmd.split()
        if words[0] == "python":                       # a benchmark script: it exists and takes these flags
            script = ROOT / words[1]
            assert script.is_file(), cmd
            r = run(f"python {script} --help", tmp_path)
            for flag in (w for w in words[2:] if w.startswith("--")):
                assert flag in r.stdout, f"{cmd}: {flag} is not an option of {words[1]}"
        else:
            run(command_line(cmd), tmp_path)


@pytest.fixture(scope="module")
def dirs(tmp_path_factory):
    return {g: tmp_path_factory.mktemp(g) for g in GROUPS}


@pytest.mark.slow
@pytest.mark.parametrize("group", GROUPS)
def test_usage_commands_run_as_written(dirs, group):
    ran = []
    for line in commands(group):
        cmd = command_line(line)
        if cmd is not None:
            run(cmd, dirs[group])
            ran.append(cmd)
    assert ran, group
    if group == "demo":                    # what the commands claim to have written
        d = dirs["demo"] / "runs" / "demo"
        assert "episodes = 60" in (d / "config.toml").read_text()
        for name in ("evaluation.json", "evaluation_env2.json", "tour.json", "targets3/evaluation.json",
                     "sim2real/metrics.json"):
            assert (d / name).exists(), name


@pytest.mark.slow
def test_python_blocks_run(dirs):
    """Each ```python block of the README and the manual's pages in a fresh interpreter, in the
    directory where the usage commands trained ``runs/demo`` (the meshcat replay loads its
    policy)."""
    demo = dirs["demo"]
    if not (demo / "runs" / "demo" / "checkpoint" / "state.pt").exists():
        run("slamnav train quick --out runs/demo --quiet", demo)
    blocks = [code for doc in (README, *MANUAL_PAGES) for _, lang, code in sections(doc.read_text())
              if lang == "python"]
    for k, code in enumerate(blocks):
        r = subprocess.run([sys.executable, "-c", code], cwd=demo, env=environ(), capture_output=True,
                           text=True, timeout=600, input="\n")
        assert r.returncode == 0, f"python block {k + 1} failed:\n{code}\n{r.stderr[-3000:]}"


@pytest.mark.slow
def test_sim2real_help_example_runs(tmp_path):
    """``slamnav sim2real --help``'s example, on the run that ``slamnav train quick`` writes by
    default (a SLAM-pose run); one iteration at tiny sizes appended (later flags win)."""
    r = run("slamnav sim2real --help", tmp_path)
    example = re.search(r"example: (slamnav sim2real .*)", r.stdout).group(1)
    run("slamnav train quick --quiet --set episodes=3", tmp_path)
    run(example + " --quiet --iterations 1 --set transitions=200 --set finetune_episodes=1 --set epochs=2", tmp_path)
    run_dir = re.search(r"slamnav sim2real (\S+)", example).group(1)
    assert (tmp_path / run_dir / "sim2real" / "metrics.json").exists()


# -- the configuration reference -------------------------------------------------------------------

def _toml(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if v is None:
        return "none"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, (tuple, list)):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml(x)}" for k, x in v.items()) + "}"
    return repr(v)


def reference_rows(cls, prefix: str, skip=()) -> list[str]:
    """The reference's rows for dataclass ``cls``: ``| `key` | `default` |``."""
    rows = []
    for f in dataclasses.fields(cls):
        if f.name in skip:
            continue
        v = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        rows.append(f"| `{prefix}{f.name}` | a table (below) |" if dataclasses.is_dataclass(v)
                    else f"| `{prefix}{f.name}` | `{_toml(v)}` |")
    return rows


def test_the_configuration_reference_lists_every_key_with_its_default():
    from slamnav.config import EvalSection, RewardSection, SlamSection, TrainConfig
    from slamnav.rl.config import DDPGConfig, ParamNoiseConfig
    from slamnav.sim.config import NavConfig, RobotConfig
    from slamnav.slam.options import RBPFOptions
    ref = PAGE["config"].read_text()
    lines = set(ref.splitlines())
    tables = [(TrainConfig, "", ("env", "reward", "slam", "agent", "evaluation")), (NavConfig, "env.", ("pose_source",)),
              (RobotConfig, "env.robot.", ()), (RewardSection, "reward.", ()), (SlamSection, "slam.", ()),
              (RBPFOptions, "slam.options.", ()), (DDPGConfig, "agent.", ()),
              (ParamNoiseConfig, "agent.param_noise.", ()), (EvalSection, "evaluation.", ())]
    missing = [row for cls, prefix, skip in tables for row in reference_rows(cls, prefix, skip) if row not in lines]
    assert not missing, "the manual's configuration reference is out of date:\n" + "\n".join(missing)


def test_the_configuration_reference_example_is_a_valid_config():
    from slamnav.config import from_dict
    ref = PAGE["config"].read_text()
    example = next(code for _, lang, code in sections(ref) if lang == "toml")
    cfg = from_dict(tomllib.loads(example))
    assert cfg.slam.options.linear_update == 0.2 and cfg.agent.hidden == (512, 512, 512)
