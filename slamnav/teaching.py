"""Small helpers for the book's chapters: print a function's code at the column's width, and
the points and hand-sized examples the chapters compute with (so that the page and its tests
use the same values).

Nothing here is part of the algorithms; the chapters call these so that their cells stay short.
"""

from __future__ import annotations

import ast
import inspect
import re
import textwrap

__all__ = ["HEADING_SWEEP_POINT", "code_of", "discounted_return", "show_code", "show_lines",
           "step_input"]

#: A free point in env1, 0.4 m in front of the frontal obstacle (the box centred at (0, -0.5),
#: 1.2 m x 0.4 m, whose near face is at y = -0.7), on the line from the start pose to it.
#: Chapter 8 sweeps the map term's heading here.
HEADING_SWEEP_POINT = (0.0, -1.1)


def _strip_docstring(src: str) -> str:
    """``src`` (a function or class) without the docstring of its first definition."""
    tree = ast.parse(src)
    node = tree.body[0] if tree.body else None
    body = getattr(node, "body", None)
    if not body or not isinstance(body[0], ast.Expr) or not isinstance(getattr(body[0], "value", None),
                                                                         ast.Constant):
        return src
    if not isinstance(body[0].value.value, str):
        return src
    lines = src.splitlines()
    first, last = body[0].lineno - 1, body[0].end_lineno
    return "\n".join(lines[:first] + lines[last:])


def _wrap(line: str, width: int) -> list[str]:
    """One source line as lines of at most ``width`` characters: breaks after a comma or
    before an operator, the continuation indented 4 more spaces than the line."""
    if len(line) <= width:
        return [line]
    indent = len(line) - len(line.lstrip())
    code, hash_, comment = line.partition("  # ")
    if hash_ and code.strip() and "'" not in comment and '"' not in comment:
        lead = " " * indent + "# "                      # an inline comment goes above its line
        notes = textwrap.wrap(comment, max(20, width - len(lead)))
        return [lead + n for n in notes] + _wrap(code.rstrip(), width)
    if line.lstrip().startswith("#"):
        lead = " " * indent + "# "
        return [lead + n for n in textwrap.wrap(line.lstrip()[1:].strip(), max(20, width - len(lead)))]
    out, rest, pad = [], line, " " * (indent + 4)
    while len(rest) > width:
        cut = rest.rfind(", ", indent + 8, width)
        if cut <= indent + 8:
            cut = rest.rfind(" ", indent + 8, width)
        if cut <= indent + 8:
            break
        if rest[cut] == ",":
            cut += 1
        out.append(rest[:cut].rstrip())
        rest = pad + rest[cut:].lstrip()
    return out + [rest]


def _join_continuations(lines: list[str]) -> list[str]:
    """Logical lines: a line that leaves a bracket open is joined with the next ones."""
    out, depth = [], 0
    for line in lines:
        code = re.sub(r"(\"[^\"]*\"|'[^']*'|#.*)", "", line)
        if depth > 0 and out:
            out[-1] = out[-1].rstrip() + ("" if out[-1].rstrip().endswith(("(", "[", "{")) else " ") \
                + line.strip()
        else:
            out.append(line)
        depth = max(0, depth + sum(code.count(c) for c in "([{") - sum(code.count(c) for c in ")]}"))
    return out


def code_of(obj, width: int = 80, docstring: bool = False) -> str:
    """The source of ``obj`` (function, method or class) dedented, without its docstring
    unless ``docstring``, every line at most ``width`` characters where it can be broken."""
    src = textwrap.dedent(inspect.getsource(obj))
    if not docstring:
        src = _strip_docstring(src)
    lines = _join_continuations(src.splitlines())
    return "\n".join(w for line in lines for w in _wrap(line, width))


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
    them), dedented together and wrapped at ``width`` like :func:`code_of`: a function's
    outline by the calls it makes."""
    keys = (contains,) if isinstance(contains, str) else tuple(contains)
    lines = [ln for ln in _join_continuations(inspect.getsource(obj).splitlines())
             if any(k in ln for k in keys)]
    body = textwrap.dedent("\n".join(lines)).splitlines()
    print("\n".join(w for line in body for w in _wrap(line, width)))
