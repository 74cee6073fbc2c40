"""Where each thesis equation, algorithm, table and figure lives in the package, and a table of
the package's modules and public names: both read from the docstrings (the book's appendix "How
slamnav is built").

The source files are parsed with :mod:`ast`, never imported, so building the index has no side
effects and needs none of the heavy dependencies. A docstring cites the thesis as
``eq. 5.11``, ``eqs. 5.8–5.10``, ``Algorithm 9``, ``Table 7.4``, ``Fig. 7.16`` or
``Figs. 6.3–6.5`` (case-insensitive); :func:`thesis_references` finds them, and
:func:`equation_index` maps each reference to the modules, classes and functions whose
docstrings cite it.
"""

from __future__ import annotations

import ast
import html
import re
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

__all__ = ["DocItem", "walk_docstrings", "thesis_references", "equation_index", "api_rows",
           "index_html", "api_html"]

_NUM = r"(?:[0-9]+|[A-B])\.[0-9]+"
_REF = re.compile(
    rf"\b(?P<kind>eqs?\.|equations?|algorithms?|tables?|figs?\.|figures?)\s*\(?(?P<a>{_NUM}|[0-9]+)\)?"
    rf"(?:\s*(?:[–-]|to|and|,)\s*\(?(?P<b>{_NUM}|[0-9]+)\)?)?", re.IGNORECASE)
_KIND = {"eq": "Eq.", "equation": "Eq.", "algorithm": "Algorithm", "table": "Table", "fig": "Fig.", "figure": "Fig."}
_ORDER = {"Eq.": 0, "Algorithm": 1, "Table": 2, "Fig.": 3}


@dataclass(frozen=True)
class DocItem:
    """One documented object: ``module`` (dotted), ``name`` ('' for the module itself),
    ``kind`` ('module', 'class', 'function', 'method'), its docstring and first line."""

    module: str
    name: str
    kind: str
    doc: str

    @property
    def qualname(self) -> str:
        return f"{self.module}.{self.name}" if self.name else self.module

    @property
    def summary(self) -> str:
        return self.doc.strip().split("\n\n")[0].replace("\n", " ").strip() if self.doc else ""


def _public(name: str, exported) -> bool:
    return not name.startswith("_") and (exported is None or name in exported)


def _exports(tree: ast.Module):
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "__all__" for t in node.targets):
            try:
                return set(ast.literal_eval(node.value))
            except ValueError:
                return None
    return None


def walk_docstrings(root=None, package: str = "slamnav") -> list[DocItem]:
    """Every module, and every public top-level class and function (and public method) of the
    package under ``root`` (default: the installed ``slamnav``), in file order."""
    root = Path(root) if root is not None else Path(__file__).resolve().parent
    items = []
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root).with_suffix("")
        parts = [package, *rel.parts]
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if any(p.startswith("_") for p in parts[1:]) or "__pycache__" in path.parts:
            continue
        module = ".".join(parts)
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        exported = _exports(tree)
        items.append(DocItem(module, "", "module", ast.get_docstring(tree) or ""))
        for node in tree.body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and _public(node.name, exported):
                kind = "class" if isinstance(node, ast.ClassDef) else "function"
                items.append(DocItem(module, node.name, kind, ast.get_docstring(node) or ""))
                if kind == "class":
                    for sub in node.body:
                        if isinstance(sub, (ast.FunctionDef, ast.AsyncFunctionDef)) and not sub.name.startswith("_"):
                            items.append(DocItem(module, f"{node.name}.{sub.name}", "method", ast.get_docstring(sub) or ""))
    return items


def thesis_references(text: str) -> list[str]:
    """The thesis references in ``text``, normalised (``Eq. 5.11``, ``Algorithm 9``, ``Fig. 7.16``);
    a range ``eqs. 5.8–5.10`` expands to every number in it when both ends share a chapter."""
    out = []
    text = text or ""
    for m in _REF.finditer(text):
        near = text[max(0, m.start() - 80): m.end() + 80]
        if "Probabilistic Robotics" in near or "Thrun" in near:
            continue                      # a table or figure of the textbook, not of the thesis
        word = m.group("kind").lower().rstrip(".")
        word = word[:-1] if word.endswith("s") and word[:-1] in _KIND else word
        kind = _KIND.get(word)
        a, b = m.group("a"), m.group("b")
        if kind is None or (kind != "Algorithm" and "." not in a):
            continue
        refs = [a]
        if b:
            if kind == "Algorithm" and b.isdigit() and a.isdigit() and int(a) < int(b) <= int(a) + 10:
                refs = [str(k) for k in range(int(a), int(b) + 1)]
            elif "." in a and "." in b and a.split(".")[0] == b.split(".")[0]:
                lo, hi = int(a.split(".")[1]), int(b.split(".")[1])
                if lo < hi <= lo + 20:
                    refs = [f"{a.split('.')[0]}.{k}" for k in range(lo, hi + 1)]
                else:
                    refs = [a, b]
            else:
                refs = [a, b]
        out += [f"{kind} {r}" for r in refs]
    return list(dict.fromkeys(out))


def _sort_key(ref: str):
    kind, num = ref.split(" ", 1)
    major, _, minor = num.partition(".")
    return (_ORDER[kind], major.isdigit() is False, int(major) if major.isdigit() else major, int(minor or 0))


def equation_index(items: list[DocItem] | None = None) -> dict[str, list[str]]:
    """Thesis reference -> the qualified names whose docstrings cite it, references in thesis
    order (equations, algorithms, tables, figures)."""
    where = defaultdict(list)
    for it in items if items is not None else walk_docstrings():
        if it.module == __name__:
            continue                      # this module's docstrings only show examples
        for ref in thesis_references(it.doc):
            if it.qualname not in where[ref]:
                where[ref].append(it.qualname)
    return {k: where[k] for k in sorted(where, key=_sort_key)}


def api_rows(items: list[DocItem] | None = None) -> list[tuple[str, str, str]]:
    """``(qualified name, kind, first docstring paragraph)`` for modules, classes and functions."""
    return [(it.qualname, it.kind, it.summary) for it in (items if items is not None else walk_docstrings())
            if it.kind != "method"]


def index_html(index: dict[str, list[str]]) -> str:
    """The equation index as an HTML table (one row per thesis reference)."""
    rows = "".join(f"<tr><td>{html.escape(ref)}</td><td>{', '.join(f'<code>{html.escape(n)}</code>' for n in names)}</td></tr>"
                   for ref, names in index.items())
    return f'<table class="table"><thead><tr><th>thesis</th><th>where in slamnav</th></tr></thead><tbody>{rows}</tbody></table>'


def api_html(rows: list[tuple[str, str, str]], max_chars: int = 160) -> str:
    """The API table as HTML, one collapsible section per top-level subpackage."""
    groups = defaultdict(list)
    for name, kind, summary in rows:
        parts = name.split(".")
        groups[".".join(parts[:2]) if len(parts) > 2 or kind == "module" else parts[0]].append((name, kind, summary))
    out = []
    for group in sorted(groups):
        body = "".join(
            f"<tr><td><code>{html.escape(n)}</code></td><td>{k}</td><td>{html.escape(s if len(s) <= max_chars else s[:max_chars - 1] + '…')}</td></tr>"
            for n, k, s in groups[group])
        out.append(f"<details><summary><code>{html.escape(group)}</code> ({len(groups[group])})</summary>"
                   f'<table class="table"><tbody>{body}</tbody></table></details>')
    return "\n".join(out)
