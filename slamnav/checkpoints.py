"""A run directory's checkpoints, written so that a bad write never costs the last good one.

``checkpoint/state.pt`` is the newest checkpoint and ``checkpoint/previous.pt`` the one before
it. :func:`save_rotating` writes a temporary file, loads it back to verify it, and only then
rotates it in (each step an atomic rename or link); :func:`load_latest` reads the newest one
that loads, falling back to ``previous.pt`` with a warning.
"""

from __future__ import annotations

import os
from pathlib import Path

from slamnav.rl.checkpoint import load_checkpoint, save_checkpoint
from slamnav.validation import ConfigError

__all__ = ["CHECKPOINT", "PREVIOUS", "RunError", "read_training_checkpoint", "save_rotating", "load_latest"]

CHECKPOINT = Path("checkpoint") / "state.pt"
PREVIOUS = Path("checkpoint") / "previous.pt"


class RunError(ConfigError):
    """A run directory cannot be used as asked (unreadable checkpoints, a different config);
    the message names the file or the fields and says what to do. A :class:`ConfigError`, so
    every command reports it as a user error (one line, exit 2)."""


def read_training_checkpoint(path: Path) -> dict:
    """The checkpoint at ``path``; ValueError unless it is a slamnav training checkpoint."""
    st = load_checkpoint(path)
    if not isinstance(st, dict) or "agent" not in st or "progress" not in st:
        raise ValueError("not a slamnav training checkpoint")
    return st


def save_rotating(state: dict, run_dir: str | Path) -> Path:
    """Write ``checkpoint/state.pt``: a temporary file, loaded back to verify it, then the old
    ``state.pt`` becomes ``previous.pt`` and the new one ``state.pt`` (each step an atomic
    rename or link, so at every moment ``state.pt`` or ``previous.pt`` is a good checkpoint)."""
    run_dir = Path(run_dir)
    cur, prev = run_dir / CHECKPOINT, run_dir / PREVIOUS
    tmp = cur.with_name(".state.pt.new")
    save_checkpoint(state, tmp)
    try:
        read_training_checkpoint(tmp)
    except Exception as e:
        tmp.unlink(missing_ok=True)
        raise RunError(f"{cur}: the checkpoint just written does not load back ({e}); "
                       "the previous one is kept") from None
    if cur.exists():
        link = prev.with_name(".previous.pt.new")
        link.unlink(missing_ok=True)
        os.link(cur, link)
        os.replace(link, prev)
    os.replace(tmp, cur)
    return cur


def load_latest(run_dir: str | Path, warn=None, set_aside: bool = False) -> dict:
    """The newest checkpoint of ``run_dir`` that loads: ``state.pt``, else ``previous.pt`` (with
    a warning through ``warn``; ``set_aside`` renames the unreadable ``state.pt`` to
    ``state.pt.unreadable`` so the next save does not rotate it in). Raises
    :class:`FileNotFoundError` without checkpoints and :class:`RunError` if none loads."""
    run_dir = Path(run_dir)
    cur, prev = run_dir / CHECKPOINT, run_dir / PREVIOUS
    if not cur.exists() and not prev.exists():
        raise FileNotFoundError(f"{run_dir}: no {CHECKPOINT} — train the run first")
    errors = []
    for path in (cur, prev):
        if not path.exists():
            continue
        try:
            st = read_training_checkpoint(path)
        except Exception as e:                      # truncated, empty, garbage, not ours
            why = "empty file" if path.stat().st_size == 0 else type(e).__name__
            errors.append(f"{path} is not a readable checkpoint (truncated, empty or not a torch file: {why})")
            continue
        if errors:
            if set_aside and cur.exists():
                os.replace(cur, cur.with_name("state.pt.unreadable"))
            if warn is not None:
                warn(f"warning: {errors[0]}; using {path} instead"
                     + (f" (the unreadable file is kept as {cur.name}.unreadable)" if set_aside else ""))
        return st
    raise RunError("; ".join(errors) + f". No checkpoint of {run_dir} loads: to start the run again, "
                   f"move {run_dir / 'checkpoint'} away (or pass another --out) and train without --resume")
