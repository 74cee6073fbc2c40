"""``student.py`` generated from a reference solution in ``labs/_solutions/``.

Each block between ``### BEGIN SOLUTION`` and ``### END SOLUTION`` becomes one line,
``raise NotImplementedError("<name> is not implemented yet")``, at the marker's indentation;
``<name>`` is the enclosing function (``Class.method`` inside a class, ``Class`` in its
``__init__``). Everything else is
copied. ``python -m slamnav.labs.stubs [--check]`` writes every lab's stub (or, with
``--check``, exits 1 naming each committed stub that is out of date).
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from slamnav.labs import LabError, lab_dirs, solution_path

BEGIN, END = "### BEGIN SOLUTION", "### END SOLUTION"
_DEF = re.compile(r"^(\s*)(?:async\s+)?(def|class)\s+([A-Za-z_]\w*)")
HEADER = ("# Your work for this lab: replace each `raise NotImplementedError(...)` below with your code.\n"
          "# (Generated from labs/_solutions/{name} by `python -m slamnav.labs.stubs`.)\n")


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def _enclosing_name(lines: list[str], k: int) -> str:
    """``func`` or ``Class.func`` enclosing line ``k``."""
    names, level = [], _indent(lines[k])
    for line in reversed(lines[:k]):
        m = _DEF.match(line)
        if m and len(m.group(1)) < level:
            names.append(m.group(3))
            level = len(m.group(1))
            if level == 0:
                break
    if not names:
        raise LabError(f"a {BEGIN} marker at line {k + 1} is outside any function")
    if len(names) > 1 and names[0] == "__init__":      # a class's constructor: name the class
        names = names[1:]
    return ".".join(reversed(names))


def make_stub(source: str, filename: str = "solution.py") -> str:
    """The stub text for a solution's text."""
    lines, out, k = source.splitlines(), [], 0
    while k < len(lines):
        line = lines[k]
        if line.strip() == BEGIN:
            name = _enclosing_name(lines, k)
            end = next((j for j in range(k + 1, len(lines)) if lines[j].strip() == END), None)
            if end is None:
                raise LabError(f"{filename} line {k + 1}: {BEGIN} without {END}")
            out.append(" " * _indent(line) + f'raise NotImplementedError("{name} is not implemented yet")')
            k = end + 1
            continue
        if line.strip() == END:
            raise LabError(f"{filename} line {k + 1}: {END} without {BEGIN}")
        out.append(line)
        k += 1
    return HEADER.format(name=Path(filename).name) + "\n".join(out) + "\n"


def stale_stubs(write: bool = False) -> list[str]:
    """Labs whose committed ``student.py`` differs from the generated stub (written when ``write``)."""
    stale = []
    for lab in lab_dirs():
        sol = solution_path(lab)
        if not sol.exists():
            raise LabError(f"{lab.name} has no reference solution {sol}")
        text = make_stub(sol.read_text(), sol.name)
        stub = lab / "student.py"
        if not stub.exists() or stub.read_text() != text:
            stale.append(lab.name)
            if write:
                stub.write_text(text)
    return stale


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m slamnav.labs.stubs", description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="only check; exit 1 when a stub is out of date")
    args = ap.parse_args(argv)
    try:
        stale = stale_stubs(write=not args.check)
    except LabError as e:
        print(f"slamnav: error: {e}", file=sys.stderr)
        return 2
    if args.check and stale:
        print(f"out of date: {', '.join(s + '/student.py' for s in stale)}; "
              "run `python -m slamnav.labs.stubs` to regenerate them", file=sys.stderr)
        return 1
    print(("regenerated " + ", ".join(stale)) if stale and not args.check else "every lab's student.py is current")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
