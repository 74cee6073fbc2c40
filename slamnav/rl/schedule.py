"""Exploration schedules: the decaying epsilon of the exploration-exploitation trade-off (§2.3.1.2)."""

from __future__ import annotations

from dataclasses import dataclass

from slamnav.validation import between, check, ge

__all__ = ["LinearSchedule"]


@dataclass(frozen=True)
class LinearSchedule:
    """``value(t) = start + (end - start) * min(t / duration, 1)``: linear decay, then constant.

    The thesis (after eq. 2.10) recommends starting with a large epsilon and decaying it;
    ``duration=0`` gives a constant ``end``.
    """

    start: float = 1.0
    end: float = 0.05
    duration: int = 10_000

    def __post_init__(self) -> None:
        check(self, start=between(0, 1), end=between(0, 1), duration=ge(0))

    def __call__(self, t: int) -> float:
        if self.duration == 0:
            return self.end
        frac = min(max(t, 0) / self.duration, 1.0)
        return self.start + (self.end - self.start) * frac
