"""Short source excerpts for the book: the lines of a reference function that an algorithm
box refers to, without its docstring, so a page shows a dozen lines instead of a screenful.

``excerpt(fn)`` is the whole function minus its docstring; ``excerpt(fn, first=..., last=...)``
the lines from the first one containing ``first`` to the next one containing ``last``, dedented,
under a comment naming where they come from. Lines longer than ``width`` (76 characters: what
the book's code column holds at 1280 px) are folded for a narrow page: a trailing comment moves to its own line above the code, a long comment is
re-wrapped, and a long code line breaks after a comma inside brackets (Python's implicit line
continuation; with no such comma, after an opening bracket, the rest indented by four), so the
excerpt still runs as written.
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


def _code_chars(line: str):
    """``(i, ch)`` for the characters of ``line`` outside string literals (the quotes left out)."""
    quote = None
    for i, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        else:
            yield i, ch


def _after_name(line: str, i: int) -> bool:
    """The bracket at ``i`` follows a name or a closing bracket: a call or a subscript."""
    prev = line[:i].rstrip()[-1:]
    return prev.isalnum() or prev in "_)]"


def _split_comment(line: str) -> tuple[str, str]:
    """``(code, comment)``: the comment is the text from a ``#`` outside any string."""
    for i, ch in _code_chars(line):
        if ch == "#":
            return line[:i].rstrip(), line[i:]
    return line, ""


def _wrap_code(line: str, width: int) -> list[str]:
    """Break ``line`` after commas inside brackets: the outermost bracket first, never inside
    a subscript (``a[i, j]``) or in the middle of a comprehension's ``for … in``; or, on a
    statement's first line, after the bracket of a call that runs to the end of the line (the
    arguments indented by four on the next), where there is no such comma or the rest aligned
    under its bracket would not fit while the arguments do."""
    out = []
    while len(line) > width:
        stack, cut = [], None
        for i, ch in _code_chars(line[:width]):
            if ch in "([{":
                stack.append((i, ch == "[" and _after_name(line, i)))
            elif ch in ")]}":
                if stack:
                    stack.pop()
            elif ch == "," and stack and line[i + 1 : i + 2] == " ":
                opened, subscript = stack[-1]
                inside = line[opened:i]
                in_for = inside.rfind(" for ") > inside.rfind(" in ")
                if not subscript and not in_for and (cut is None or len(stack) <= cut[2]):
                    cut = (i, opened, len(stack))
        indent = len(line) - len(line.lstrip())
        opener = _spanning_opener(line, width) if not out else None     # a statement's first line
        after = " " * (indent + 4) + line[opener + 1 :].lstrip() if opener is not None else None
        if cut is not None:
            i, opened, _ = cut
            head, rest = line[: i + 1], " " * (opened + 1) + line[i + 2 :]
            # the rest aligned under its bracket still too long, and the call's arguments fit on
            # one line of their own: break after the call's bracket instead
            if len(rest) > width and after is not None and len(after) <= width:
                head, rest = line[: opener + 1], after
        elif after is not None:               # no comma to break at: after the call's bracket
            head, rest = line[: opener + 1], after
        else:
            break
        if len(rest) >= len(line) or len(rest.strip()) < 12:    # no orphaned tail
            break
        out.append(head)
        line = rest
    return out + [line]


def _spanning_opener(line: str, width: int) -> int | None:
    """Index of the first outermost bracket before ``width`` that opens a call (or a list or
    dict display) and closes at the end of ``line`` (only closing brackets, ``:`` or ``,`` after it), or None:
    where a statement can break as ``f(`` + the arguments on the next line."""
    stack, first = [], None
    for i, ch in _code_chars(line):
        if ch in "([{":
            call = ch == "(" and _after_name(line, i)
            display = ch in "[{" and not _after_name(line, i)
            stack.append((i, (call or display) and i < width and first is None and not stack))
            if stack[-1][1]:
                first = i
        elif ch in ")]}" and stack:
            opened, candidate = stack.pop()
            if candidate:
                return opened if not line[i + 1:].strip(" )]}:,") else None
    return None


def _depth(code: str) -> int:
    """Brackets ``code`` opens minus those it closes, outside strings."""
    depth = 0
    for _, ch in _code_chars(code):
        if ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
    return depth


def _join_long_statements(lines: list[str], width: int) -> list[str]:
    """A statement spread over lines by open brackets, one of them longer than ``width`` and
    none with a comment, as one line (for :func:`_wrap_code` to break again); the others as
    they are."""
    out, i = [], 0
    while i < len(lines):
        j, depth = i, 0
        while True:
            depth += _depth(_split_comment(lines[j])[0])
            if depth <= 0 or j + 1 >= len(lines):
                break
            j += 1
        group = lines[i:j + 1]
        if len(group) > 1 and max(map(len, group)) > width and not any(_split_comment(g)[1] for g in group):
            joined = group[0].rstrip()
            for g in group[1:]:
                joined += ("" if joined.endswith(("(", "[", "{")) else " ") + g.strip()
            out.append(joined)
        else:
            out += group
        i = j + 1
    return out


def fold(text: str, width: int = 76) -> str:
    """Fold the lines of ``text`` longer than ``width`` (see the module docstring)."""
    out, lines, i = [], _join_long_statements(text.splitlines(), width), 0
    while i < len(lines):
        line = lines[i]
        indent = " " * (len(line) - len(line.lstrip()))
        if line.lstrip().startswith("#"):            # a block of comment lines: re-wrap together
            j = i
            while j < len(lines) and lines[j].startswith(indent + "#") and \
                    len(lines[j]) - len(lines[j].lstrip()) == len(indent):
                j += 1
            block = lines[i:j]
            if max(map(len, block)) > width:
                words = " ".join(b.strip().lstrip("#").strip() for b in block)
                block = textwrap.wrap(words, width, initial_indent=indent + "# ",
                                      subsequent_indent=indent + "# ")
            out += block
            i = j
            continue
        i += 1
        if len(line) <= width:
            out.append(line)
            continue
        code, comment = _split_comment(line)
        if comment:
            words = comment.lstrip("#").strip()
            out += textwrap.wrap(words, width, initial_indent=indent + "# ",
                                 subsequent_indent=indent + "# ") or [indent + "#"]
        if code.strip():
            out += _wrap_code(code, width)
    return "\n".join(out) + "\n"


def excerpt(obj, first: str | None = None, last: str | None = None, docstring: bool = False,
            width: int | None = 76) -> str:
    """Source of ``obj`` (a function, method or class) as text.

    Args:
        first: start at the first line containing this text (default: the ``def`` line).
        last: stop at the first line at or after the start containing this text (inclusive).
        docstring: keep the docstring (default: drop it).
        width: fold longer lines (:func:`fold`); ``None`` leaves them as they are.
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
    if width is not None:
        text = fold(text, width)
    if first is not None or last is not None:
        text = f"# from {obj.__module__}.{obj.__qualname__}\n" + text
    return text


def show_source(obj, first: str | None = None, last: str | None = None, docstring: bool = False,
                width: int | None = 76) -> None:
    """Print :func:`excerpt` (for a notebook cell)."""
    print(excerpt(obj, first=first, last=last, docstring=docstring, width=width), end="")
