"""A training run's metrics: the counters it keeps (:class:`Progress`, saved in every
checkpoint) and the CSV files they become (``episodes.csv``, ``q_values.csv``,
``success_ratio.csv``; thesis §7.2, Fig. 7.3, Tables 7.1–7.3)."""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field

__all__ = ["EPISODE_COLUMNS", "Progress", "csv_text", "success_rows"]

EPISODE_COLUMNS = ["episode", "steps", "total_steps", "outcome", "return", "collisions", "wall_time"]


def csv_text(columns, rows) -> str:
    """``rows`` under the header ``columns`` as CSV text."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    w.writerows(rows)
    return buf.getvalue()


@dataclass
class Progress:
    """The run's counters and metrics so far (all of it goes into the checkpoint)."""

    episode: int = 0
    total_steps: int = 0
    collisions: int = 0
    episodes: list = field(default_factory=list)       # rows of episodes.csv
    q_rows: list = field(default_factory=list)         # rows of q_values.csv
    q_sum: float = 0.0
    q_count: int = 0
    wall_offset: float = 0.0                           # wall time spent before a resume


def success_rows(episodes: list, window: int) -> list:
    """(episode, success ratio) over consecutive blocks of ``window`` episodes."""
    out = []
    for end in range(window, len(episodes) + 1, window):
        block = episodes[end - window:end]
        out.append([end, sum(r[3] == "reached" for r in block) / window])
    return out
