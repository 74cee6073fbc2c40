"""Build the Jupyter Book (``make book``; the book tests reuse the same build).

    python -m slamnav.book_build [--out _build/book] [--root .]

Runs, from the repository root,

    jupyter-book build . --config book/_config.yml --toc book/_toc.yml -W -n --keep-going --path-output OUT

into a fresh ``OUT`` (every notebook is executed; ``-W``: any warning fails the build), under the
profile of ``$SLAMNAV_PROFILE`` (default ``quick``), then prints where the HTML is, the build
time and each notebook's execution time. On success it writes ``OUT/build-ok.json``
(profile, seconds, per-notebook execution data); a build that failed leaves none, so a
reader of that file knows the build beside it passed with zero warnings.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

from slamnav.atomic import write_text
from slamnav.run_profile import ENV_VAR, profile

__all__ = ["DEFAULT_OUT", "build_command", "build", "html_dir", "read_ok", "repo_root", "sources", "main"]

DEFAULT_OUT = Path("_build") / "book"
#: What a build depends on: a build-ok.json newer than all of these is current.
SOURCE_GLOBS = ("book/**/*", "notebooks/**/*", "labs/*/lab.md", "labs/*/*.py", "slamnav/**/*.py", "environment.txt")


_ANSI = re.compile(r"\x1b\[[0-9;]*m")


def repo_root() -> Path:
    """The repository this package was loaded from (it holds ``book/_config.yml``)."""
    return Path(__file__).resolve().parents[1]


def html_dir(out) -> Path:
    return Path(out) / "_build" / "html"


def build_command(out, python: str | None = None) -> list[str]:
    exe = Path(python or sys.executable).with_name("jupyter-book")
    return [str(exe), "build", ".", "--config", "book/_config.yml", "--toc", "book/_toc.yml",
            "-W", "-n", "--keep-going", "--path-output", str(out)]


def sources(root) -> list[Path]:
    root = Path(root)
    return [p for g in SOURCE_GLOBS for p in root.glob(g) if p.is_file() and "__pycache__" not in p.parts]


def read_ok(out) -> dict | None:
    """The ``build-ok.json`` of a successful build in ``out``, or None."""
    try:
        return json.loads((Path(out) / "build-ok.json").read_text())
    except (OSError, ValueError):
        return None


def is_current(out, root, want_profile: str = "quick") -> bool:
    """True when ``out`` holds a successful build under ``want_profile`` newer than every source."""
    ok = read_ok(out)
    if ok is None or ok.get("profile") != want_profile or not (html_dir(out) / "index.html").is_file():
        return False
    stamp = (Path(out) / "build-ok.json").stat().st_mtime
    return all(p.stat().st_mtime < stamp for p in sources(root))


def build(out=DEFAULT_OUT, root=None, log=None, quiet: bool = False) -> dict:
    """Build the book into a fresh ``out`` (relative paths are taken from ``root``).

    Returns the build-ok record; raises RuntimeError (with the build's last lines) on failure.
    ``log``: a file path for the full build output (default ``out/build.log``)."""
    root = Path(root) if root is not None else repo_root()
    if not (root / "book" / "_config.yml").is_file():
        raise RuntimeError(f"root: {root} has no book/_config.yml; run from the repository root")
    out = Path(out) if Path(out).is_absolute() else root / out
    prof = profile()
    if out.resolve() in (root.resolve(), *root.resolve().parents) or out.resolve() == Path.home():
        raise ValueError(f"--out: {out} is the repository or a folder above it; give a build folder such as _build/book")
    if out.exists():
        if any(out.iterdir()) and not ((out / "_build").exists() or (out / "build.log").exists()):
            raise ValueError(f"--out: {out} exists and does not look like a book build; refusing to delete it")
        shutil.rmtree(out)
    out.mkdir(parents=True)
    log = Path(log) if log is not None else out / "build.log"
    env = dict(os.environ, **{ENV_VAR: prof})
    env.setdefault("OMP_NUM_THREADS", "1")
    if not quiet:
        print(f"book: building with {ENV_VAR}={prof} into {out} (every notebook is executed; log: {log})",
              flush=True)
    t0 = time.monotonic()
    with open(log, "w") as fh:
        proc = subprocess.Popen(build_command(out), cwd=root, env=env, stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True)
        for line in proc.stdout:
            fh.write(line)
            line = _ANSI.sub("", line)
            if not quiet and ("executing" in line.lower() or "reading sources" in line or "writing output" in line):
                print("  " + line.rstrip()[:160], flush=True)
        rc = proc.wait()
    seconds = time.monotonic() - t0
    text = log.read_text(errors="replace")
    if rc != 0:
        tail = "\n".join(text.splitlines()[-40:])
        raise RuntimeError(f"the book build failed (exit {rc}, {seconds:.0f} s); log {log}:\n{tail}")
    try:
        exec_data = json.loads((out / "_build" / "exec_data.json").read_text())
    except (OSError, ValueError):
        exec_data = {}
    record = {"profile": prof, "seconds": round(seconds, 1), "exec_data": exec_data,
              "warnings": text.count("WARNING:")}
    write_text(out / "build-ok.json", json.dumps(record, indent=1, sort_keys=True) + "\n")
    if not quiet:
        print(f"book: built in {seconds:.0f} s; HTML: {html_dir(out) / 'index.html'}")
        for doc, d in sorted(exec_data.items()):
            print(f"  {doc}: executed in {d['runtime_s']:.1f} s")
        print("serve it on 127.0.0.1 with: make book-serve")
    return record


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m slamnav.book_build", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(DEFAULT_OUT), help="output folder (default %(default)s)")
    ap.add_argument("--root", default=None, help="repository root (default: the one this package is in)")
    args = ap.parse_args(argv)
    try:
        build(args.out, args.root)
    except (RuntimeError, ValueError) as e:
        print(f"book: {e}", file=sys.stderr)
        return 1 if isinstance(e, RuntimeError) else 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
