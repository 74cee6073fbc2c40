"""Small helpers for the book's chapters: print a function's code at the column's width, and
the points and hand-sized examples the chapters compute with (so that the page and its tests
use the same values).

Nothing here is part of the algorithms; the chapters call these so that their cells stay short.
"""

from __future__ import annotations

import textwrap

from slamnav.demos.source import excerpt, fold

__all__ = ["HEADING_SWEEP_POINT", "code_of", "discounted_return", "show_code", "show_lines",
           "step_input"]

#: A free point in env1, 0.4 m in front of the frontal obstacle (the box centred at (0, -0.5),
#: 1.2 m x 0.4 m, whose near face is at y = -0.7), on the line from the start pose to it.
#: Chapter 8 sweeps the map term's heading here.
HEADING_SWEEP_POINT = (0.0, -1.1)


def code_of(obj, width: int = 80, docstring: bool = False) -> str:
    """The source of ``obj`` (function, method or class) dedented, without its docstring
    unless ``docstring``, every line at most ``width`` characters where it can be broken
    (:func:`slamnav.demos.source.excerpt`, the one excerpt helper of the book)."""
    return excerpt(obj, docstring=docstring, width=width).rstrip("\n")


def show_code(*objs, width: int = 80, docstring: bool = False) -> None:
    """Print :func:`code_of` of each object, a blank line between them."""
    print("\n\n".join(code_of(o, width, docstring) for o in objs))


def step_input(d, d_prev=None, pose=(0.0, 0.0, 0.0), target=(1.0, 0.0), reached=False,
               crashed=False, truncated=False):
    """A :class:`slamnav.rewards.RewardInput` for one step at distance ``d`` from ``target``
    (``d_prev`` the step before, default ``d``), with no action and the given end flags."""
    import numpy as np
    from slamnav.rewards import RewardInput
    return RewardInput(d, d if d_prev is None else d_prev, np.array(pose, dtype=float), target,
                       np.zeros(2), reached, crashed, truncated)


def discounted_return(reward, distances, outcome: str, gamma: float = 0.99) -> float:
    """The discounted return Σ_t γ^t r_t of an episode in which a robot on the x-axis, facing
    a target 3 m ahead at (3, 0), is at ``distances[t]`` from it after step t (the first entry
    is the start) and ends with ``outcome``: "reached" (the last step arrives) or "timeout"
    (the last step hits the step limit)."""
    if outcome not in ("reached", "timeout"):
        raise ValueError(f"outcome: expected 'reached' or 'timeout', got {outcome!r}")
    total, prev = 0.0, distances[0]
    for t, d in enumerate(distances[1:]):
        last = t == len(distances) - 2
        s = step_input(d, prev, pose=(3.0 - d, 0.0, 0.0), target=(3.0, 0.0),
                       reached=last and outcome == "reached",
                       truncated=last and outcome == "timeout")
        total += gamma ** t * reward(s)
        prev = d
    return total


def show_lines(obj, contains, width: int = 80) -> None:
    """Print the lines of ``obj``'s source that contain ``contains`` (a string or a tuple of
    them), dedented together and folded at ``width`` like :func:`code_of`: a function's
    outline by the calls it makes."""
    keys = (contains,) if isinstance(contains, str) else tuple(contains)
    lines = [ln for ln in excerpt(obj, width=None).splitlines() if any(k in ln for k in keys)]
    print(fold(textwrap.dedent("\n".join(lines)), width), end="")
