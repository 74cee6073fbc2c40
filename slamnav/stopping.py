"""Stopping a run on a signal: SIGINT / SIGTERM ask the training loop to stop at the end of the
current episode, after a checkpoint, instead of killing the process.

:func:`stop_on_signals` installs the handler for the duration of a ``with`` block (main thread
only); the loop polls :func:`stop_requested` between episodes and raises
:class:`TrainingInterrupted`, whose message says how to resume. A sweep's pool workers record
the signal with :func:`note_stop` (their parent reports it, so they print nothing).
"""

from __future__ import annotations

import signal
import sys
import threading
from contextlib import contextmanager

__all__ = ["TrainingInterrupted", "stop_requested", "request_stop", "note_stop", "stop_on_signals"]


class TrainingInterrupted(Exception):
    """Training stopped on SIGINT/SIGTERM after writing a checkpoint; ``str(e)`` says how to resume."""

    def __init__(self, message: str, signum: int = signal.SIGINT):
        super().__init__(message)
        self.signum = signum


_STOP = {"signal": None}


def stop_requested() -> int | None:
    """The signal number that asked this process to stop, or None."""
    return _STOP["signal"]


def note_stop(signum, frame=None) -> None:
    """Record that ``signum`` asked this process to stop (the first signal is kept), silently."""
    _STOP["signal"] = _STOP["signal"] or signum


def request_stop(signum, frame=None) -> None:
    """:func:`note_stop`, and say on stderr what happens next (the handler of :func:`stop_on_signals`)."""
    if _STOP["signal"] is None:
        note_stop(signum)
        print(f"\n{signal.Signals(signum).name}: finishing the current episode, then writing a checkpoint "
              "(kill -9 would lose only the episodes since the last checkpoint)", file=sys.stderr, flush=True)


@contextmanager
def stop_on_signals(handler=request_stop):
    """While inside, SIGINT and SIGTERM set :func:`stop_requested` instead of killing the process
    (main thread only; elsewhere, or with ``handler=None``, a no-op)."""
    if handler is None or threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
