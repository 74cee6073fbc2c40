"""Progress lines for long commands: no silence over a few seconds, one line per event when the
output is not a terminal (logs, CI), an in-place line when it is.

    say = Reporter(prefix="evaluate runs/demo")
    for k, target in enumerate(targets):
        say.tick(f"target {k + 1}/{len(targets)}")      # printed at most every ``every`` seconds
    say.line("done")                                    # always printed
"""

from __future__ import annotations

import sys
import time


def eta(done: float, total: float, elapsed: float) -> str:
    """``"ETA 1 min 05 s"`` from the rate so far (``"ETA ?"`` before any progress)."""
    if done <= 0 or total <= done:
        return "ETA ?" if total > done else "ETA 0 s"
    left = elapsed * (total - done) / done
    m, s = divmod(int(round(left)), 60)
    return f"ETA {m} min {s:02d} s" if m else f"ETA {s} s"


class Reporter:
    """Writes progress to ``stream`` (stderr): :meth:`tick` at most every ``every`` seconds,
    :meth:`line` always. On a terminal a tick overwrites the previous tick's line."""

    def __init__(self, prefix: str = "", every: float = 5.0, stream=None, enabled: bool = True):
        self.prefix, self.every, self.enabled = prefix, every, enabled
        self.stream = sys.stderr if stream is None else stream
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = self._last = time.monotonic()
        self._open = False                      # a tick line on a terminal waits for its newline

    def elapsed(self) -> float:
        return time.monotonic() - self.t0

    def _write(self, text: str, end: str) -> None:
        if not self.enabled:
            return
        msg = f"{self.prefix}: {text}" if self.prefix else text
        if self.tty:
            self.stream.write("\r\033[K" + msg + end)
        else:
            self.stream.write(msg + "\n")
        self.stream.flush()

    def tick(self, text: str, force: bool = False) -> None:
        now = time.monotonic()
        if force or now - self._last >= self.every:
            self._last = now
            self._write(text, "")
            self._open = self.tty

    def line(self, text: str) -> None:
        self._last = time.monotonic()
        self._write(text, "\n")
        self._open = False

    def close(self) -> None:
        if self._open and self.enabled:
            self.stream.write("\n")
            self.stream.flush()
        self._open = False
