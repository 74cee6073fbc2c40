"""Where a run came from: ``provenance.json`` in every run directory.

Written when a run starts (and extended when it resumes or is copied), so that a published run
says which code made it without anyone's notes::

    {"commit": "<40 hex>", "dirty": false,          the checkout's HEAD; tracked files modified?
     "command": "slamnav reproduce exp2 ...",       the process's command line
     "overrides": ["seed=5", ...],                   the --set overrides the config was built from
     "versions": {...}, "machine": {...},            package versions; CPU model, cores, OS
     "started": "2026-12-21T14:05:00Z",
     "resumed": [{"commit", "dirty", "command", "started"}, ...],   one entry per resume
     "copied_from": "runs/medium/exp2/env1-exp-map/seed5"}          a twin copied, not trained

``commit`` is ``null`` when the package does not run from a git checkout (an installed wheel);
``recorded`` is ``"after the fact"`` for runs made before runs recorded their own provenance
(their commit is the one ``results/README.md`` names). Light module: no torch, no numba.
"""

from __future__ import annotations

import json
import os
import platform
import shlex
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path

FILE = "provenance.json"
PACKAGES = ("numpy", "torch", "gymnasium", "pymunk", "numba", "opencv-python-headless", "scipy")
_SOURCE = Path(__file__).resolve().parent.parent          # the checkout the package runs from


def _git(*args: str) -> str | None:
    try:
        r = subprocess.run(["git", "-C", str(_SOURCE), *args], capture_output=True, text=True, timeout=20)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return r.stdout if r.returncode == 0 else None


def source_state() -> dict:
    """``{"commit": hash or None, "dirty": bool or None}`` of the checkout the package runs from."""
    head = _git("rev-parse", "HEAD")
    if head is None or not (_SOURCE / "slamnav").is_dir():
        return {"commit": None, "dirty": None}
    status = _git("status", "--porcelain", "--untracked-files=no")
    return {"commit": head.strip(), "dirty": None if status is None else bool(status.strip())}


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def package_versions() -> dict:
    out = {"python": platform.python_version()}
    for name in ("slamnav", *PACKAGES):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pass
    return out


def machine() -> dict:
    return {"cpu": _cpu_model(), "cores": os.cpu_count(), "arch": platform.machine(),
            "os": f"{platform.system()} {platform.release()}"}


def _now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


def _event() -> dict:
    return source_state() | {"command": shlex.join([Path(sys.argv[0]).name, *sys.argv[1:]]) if sys.argv else "",
                             "started": _now()}


def record_start(run_dir: str | Path, overrides=()) -> dict:
    """The provenance of a run that starts now, written to ``run_dir/provenance.json``."""
    from slamnav.atomic import write_text
    prov = _event() | {"overrides": list(overrides), "versions": package_versions(), "machine": machine()}
    prov = {k: prov[k] for k in ("commit", "dirty", "command", "overrides", "versions", "machine", "started")}
    write_text(Path(run_dir) / FILE, json.dumps(prov, indent=1) + "\n")
    return prov


def record_event(run_dir: str | Path, key: str, **extra) -> dict:
    """Append this process's source state and command to the list ``key`` (``"resumed"``) of
    ``run_dir``'s provenance; a run without one (made before provenance was recorded) gets one
    holding only that list."""
    from slamnav.atomic import write_text
    p = Path(run_dir) / FILE
    prov = read(run_dir) or {}
    prov.setdefault(key, []).append(_event() | extra)
    write_text(p, json.dumps(prov, indent=1) + "\n")
    return prov


def mark_copied(run_dir: str | Path, source: str | Path) -> None:
    """``run_dir`` is a copy of the finished run ``source`` (a twin whose config differs only by
    its name): its provenance keeps the source's and says so."""
    from slamnav.atomic import write_text
    prov = read(run_dir) or {}
    prov["copied_from"] = str(source)
    prov["copied_by"] = _event()
    write_text(Path(run_dir) / FILE, json.dumps(prov, indent=1) + "\n")


def read(run_dir: str | Path) -> dict | None:
    p = Path(run_dir) / FILE
    return json.loads(p.read_text()) if p.exists() else None
