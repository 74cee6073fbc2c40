"""Short source excerpts for the book: the lines of a reference function that an algorithm
box refers to, without its docstring, so a page shows a dozen lines instead of a screenful.

``excerpt(fn)`` is the whole function minus its docstring; ``excerpt(fn, first=..., last=...)``
the lines from the first one containing ``first`` to the next one containing ``last``, dedented,
under a comment naming where they come from.
"""

from __future__ import annotations

import ast
import inspect
import textwrap


def _strip_docstring(lines: list[str]) -> list[str]:
    tree = ast.parse(textwrap.dedent("".join(lines)))
    node = tree.body[0] if tree.body else None
    body = getattr(node, "body", None)
    if body and isinstance(body[0], ast.Expr) and isinstance(getattr(body[0], "value", None), ast.Constant) \
            and isinstance(body[0].value.value, str):
        lo, hi = body[0].lineno - 1, body[0].end_lineno
        return lines[:lo] + lines[hi:]
    return lines


def excerpt(obj, first: str | None = None, last: str | None = None, docstring: bool = False) -> str:
    """Source of ``obj`` (a function, method or class) as text.

    Args:
        first: start at the first line containing this text (default: the ``def`` line).
        last: stop at the first line at or after the start containing this text (inclusive).
        docstring: keep the docstring (default: drop it).
    """
    lines = inspect.getsource(obj).splitlines(keepends=True)
    if not docstring:
        lines = _strip_docstring(lines)
    start, stop = 0, len(lines)
    if first is not None:
        hits = [i for i, ln in enumerate(lines) if first in ln]
        if not hits:
            raise ValueError(f"first: no line of {obj.__qualname__} contains {first!r}")
        start = hits[0]
    if last is not None:
        hits = [i for i in range(start, len(lines)) if last in lines[i]]
        if not hits:
            raise ValueError(f"last: no line of {obj.__qualname__} after the start contains {last!r}")
        stop = hits[0] + 1
    text = textwrap.dedent("".join(lines[start:stop])).rstrip() + "\n"
    if first is not None or last is not None:
        text = f"# from {obj.__module__}.{obj.__qualname__}\n" + text
    return text


def show_source(obj, first: str | None = None, last: str | None = None, docstring: bool = False) -> None:
    """Print :func:`excerpt` (for a notebook cell)."""
    print(excerpt(obj, first=first, last=last, docstring=docstring), end="")
