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
    if total <= done:
        return "ETA 0 s"
    if done <= 0 or elapsed < 1.0:
        return "ETA ?"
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


class EpisodeBar:
    """A tqdm-like bar (``update``, ``set_postfix``, ``close``) that reports through a
    :class:`Reporter` — what :meth:`slamnav.train.Trainer.run` takes as ``progress_bar`` factory
    (``progress_bar=EpisodeBar.factory(reporter)``) where a tqdm bar would not suit."""

    def __init__(self, reporter: Reporter, total: int, initial: int = 0, desc: str = "", on_update=None):
        self.reporter, self.total, self.n, self.desc = reporter, total, initial, desc
        self.start_n, self.postfix, self.on_update = initial, {}, on_update
        self.t0 = time.monotonic()

    @classmethod
    def factory(cls, reporter: Reporter, on_update=None):
        return lambda total, initial=0, desc="": cls(reporter, total, initial, desc, on_update)

    def text(self) -> str:
        extra = "".join(f", {k} {v}" for k, v in self.postfix.items())
        rate = eta(self.n - self.start_n, self.total - self.start_n, time.monotonic() - self.t0)
        return f"{self.desc} episode {self.n}/{self.total}{extra}, {rate}"

    def set_postfix(self, **kw) -> None:
        self.postfix = kw

    def update(self, n: int = 1) -> None:
        self.n += n
        if self.on_update is not None:
            self.on_update(self)
        else:
            self.reporter.tick(self.text())

    def close(self) -> None:
        pass
