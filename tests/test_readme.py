"""The README runs as written: every shell command of its quick start and usage sections, and
every ```python block, each in a fresh process, in a temporary directory (where they write
their ``runs/``), with ``slamnav`` and ``python`` on PATH as ``. .venv/bin/activate`` puts them.

What is not run as written, and why (nothing else may be skipped: a new command in a usage
section is run by this test, or the test fails):

* ``make setup`` / ``. .venv/bin/activate`` — they create and enter the environment this test
  is already running in; instead the test checks that the activate script exists beside the
  interpreter and puts that directory first on PATH, which is what the script does.
* ``make reproduce``, ``make book``, ``make test`` — the long targets themselves (CI runs them
  directly; this file is part of ``make test``).
* ``--backend ray --address auto`` — needs a Ray cluster.
* Sizes only (:data:`SHRINK`): the thesis-size ``train thesis`` gets tiny ``--set`` sizes
  appended, and sweeps run the ``tiny`` profile on seed 0 instead of ``quick``/``full``
  (minutes to hours otherwise). The commands, flags and paths are otherwise the README's.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
BIN = Path(sys.executable).parent

#: sections whose ```bash blocks are run (in this order); sections sharing a group share a directory
USAGE = {"Quick start": "first", "Training and evaluation": "demo", "Algorithm 9": "demo",
         "Experiments": "sweep", "Figures": "sweep"}

SKIP = [(re.compile(r"^make (setup|reproduce|book|test)\b"), "the make targets themselves (see the docstring)"),
        (re.compile(r"--backend ray --address auto"), "needs a Ray cluster"),
        (re.compile(r"^\. \.venv/bin/activate$"), "PATH already starts with the venv's bin (see the docstring)")]

TINY_TRAIN = ("--set episodes=2 --set max_steps=30 --set warmup_steps=20 --set 'agent.hidden=[16, 16, 16]' "
              "--set agent.batch_size=16 --set slam.n_particles=3")
SHRINK = [(re.compile(r"^(slamnav train thesis .*)$"), rf"\1 {TINY_TRAIN}"),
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


def section_of(heading: str) -> str | None:
    for name in USAGE:
        if heading == name or heading.startswith(name):
            return name
    return None


def commands(group: str) -> list[str]:
    """The command lines of the bash blocks of ``group``'s sections, in README order."""
    out = []
    for name in [n for n, g in USAGE.items() if g == group]:
        for heading, lang, code in sections(README.read_text()):
            if lang == "bash" and section_of(heading) == name:
                out += [l.strip() for l in code.splitlines() if l.strip() and not l.strip().startswith("#")]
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


def test_the_readme_has_what_this_test_runs():
    blocks = sections(README.read_text())
    found = {section_of(h) for h, lang, _ in blocks if lang == "bash"}
    assert set(USAGE) <= found, f"usage sections without a bash block: {set(USAGE) - found}"
    assert sum(lang == "python" for _, lang, _ in blocks) >= 5
    assert (BIN / "activate").exists() and (BIN / "slamnav").exists()      # what `. .venv/bin/activate` gives
    first = [l.split("  #")[0].strip() for l in commands("first")]
    assert "make setup" in first and ". .venv/bin/activate" in first


@pytest.fixture(scope="module")
def dirs(tmp_path_factory):
    return {g: tmp_path_factory.mktemp(g) for g in set(USAGE.values())}


@pytest.mark.slow
@pytest.mark.parametrize("group", ["first", "demo", "sweep"])
def test_readme_commands_run_as_written(dirs, group):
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
def test_readme_python_blocks_run(dirs):
    """Each ```python block in a fresh interpreter, in the directory where the usage commands
    trained ``runs/demo`` (the meshcat replay loads its policy)."""
    demo = dirs["demo"]
    if not (demo / "runs" / "demo" / "checkpoint" / "state.pt").exists():
        run("slamnav train quick --out runs/demo --quiet", demo)
    blocks = [code for _, lang, code in sections(README.read_text()) if lang == "python"]
    for k, code in enumerate(blocks):
        r = subprocess.run([sys.executable, "-c", code], cwd=demo, env=environ(), capture_output=True,
                           text=True, timeout=600, input="\n")
        assert r.returncode == 0, f"README python block {k + 1} failed:\n{code}\n{r.stderr[-3000:]}"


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
