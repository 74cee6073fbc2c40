"""Sphinx extension of the slamnav book (loaded from book/_config.yml ``local_extensions``).

While a build reads the pages it

* gives each display equation one number: an equation with a ``\\tag`` (the thesis's number)
  loses the number Sphinx would add beside it (an unstarred ``equation``/``align`` or a
  labelled ``$$``), and a ``$$`` block with a ``\\tag`` and a line break is typeset as
  ``equation*`` around ``split`` with the tag outside (Sphinx's own wrapping puts the tag inside
  ``split``, a MathJax error). book/notation.md states how chapters write equations;
* adds ``static/slamnav_book.css`` to every page (cell outputs wrap at the column);
* leaves the own sections of a page that has sub-pages out of the section numbering, so that
  the sub-pages are numbered from .1 (chapter 10's experiment pages are 10.1–10.5, after its
  overview's unnumbered sections, instead of 10.7–10.11: Sphinx numbers a page's sections and
  its sub-pages in one sequence). Its own sections stay in its "on this page" list.

At the end of a build it

* copies meshcat's viewer script into ``_static/meshcat/`` of the HTML output, once, for the
  pages that embed a 3-D scene (their iframes load ``../_static/meshcat/main.min.js``). It is
  not placed under the book's own ``_static/``, because Jupyter Book adds every ``.js`` there to
  every page;
* writes ``exec_data.json`` beside the HTML folder (not inside it): per notebook, how long its
  execution took and whether it succeeded, as myst-nb recorded it. ``tests/test_book.py`` holds
  each notebook to its time budget with it.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from docutils import nodes

STATIC = Path(__file__).resolve().parent / "static"
_TAG = re.compile(r"\\tag\*?\{[^{}]*\}")


def one_number(text: str, nowrap: bool) -> tuple[str, bool] | None:
    """The (text, nowrap) a display equation with a ``\\tag`` is typeset with, or None to
    leave it as it is. A wrapped block (``$$``) whose body breaks lines would be put inside
    ``split`` by Sphinx, where ``\\tag`` is an error: it becomes ``equation*`` around
    ``split``, the tag after the ``split``."""
    tags = _TAG.findall(text)
    if nowrap or len(tags) != 1 or "\\\\" not in text or "\n\n" in text.strip():
        return None
    body = _TAG.sub("", text).strip()
    return "\\begin{equation*}\\begin{split}" + body + "\\end{split}" + tags[0] + "\\end{equation*}", True


def _one_number_per_equation(app, doctree) -> None:
    for node in doctree.findall(nodes.math_block):
        text = node.astext()
        if not _TAG.search(text):
            continue
        node["number"] = None                       # the \tag is the equation's number
        new = one_number(text, bool(node.get("nowrap")))
        if new is not None:
            node.children = [nodes.Text(new[0])]
            node["nowrap"] = new[1]


def _add_static(app) -> None:
    if app.builder.format == "html":
        app.config.html_static_path.append(str(STATIC))


def _copy_viewer(app, exception) -> None:
    if exception is not None or app.builder.format != "html":
        return
    from slamnav.viz.meshcat_html import install_viewer

    install_viewer(Path(app.outdir) / "_static" / "meshcat")


def _write_exec_data(app, exception) -> None:
    if exception is not None:
        return
    from myst_nb.sphinx_ import NbMetadataCollector

    data = {}
    for docname, meta in sorted(NbMetadataCollector.get_doc_data(app.env).items()):
        ex = meta.get("exec_data")
        if ex:
            data[docname] = {"runtime_s": ex.get("runtime"), "succeeded": ex.get("succeeded"),
                             "method": ex.get("method"), "error": ex.get("error")}
    from slamnav.atomic import write_bytes

    write_bytes(str(Path(app.outdir).parent / "exec_data.json"),
                (json.dumps(data, indent=1, sort_keys=True) + "\n").encode())


def _mark_own_sections(app, doctree) -> None:
    """On a page whose table of contents holds a toctree (it has sub-pages), mark the toc
    entries of the page's own sections (everything below its title) ``slamnav_unnumbered``.
    Runs after Sphinx's TocTreeCollector has built the page's toc."""
    from sphinx import addnodes

    toc = app.env.tocs.get(app.env.docname)
    if toc is None or not any(True for _ in toc.findall(addnodes.toctree)):
        return
    for item in toc.findall(nodes.list_item):
        if item.parent is not toc and item.children and isinstance(item[0], addnodes.compact_paragraph):
            item[0]["slamnav_unnumbered"] = True


#: the own-section entries taken out of each page's toc while Sphinx numbers the sections
_DETACHED: dict[str, list] = {}


def _detach_own_sections(app, env) -> list:
    """Before the numbering: take the marked entries out of their tocs (the numbering code
    jupyter-book installs, sphinx-multitoc-numbering's, does not honour Sphinx's
    ``skip_section_number``), so that the page's sub-pages are numbered from .1."""
    _DETACHED.clear()
    for docname, toc in env.tocs.items():
        marked = [i for i in toc.findall(nodes.list_item) if i.children and i[0].get("slamnav_unnumbered")]
        for item in [i for i in marked if not i.parent.parent[0].get("slamnav_unnumbered")]:
            parent = item.parent                     # (an item's subsections go with it)
            _DETACHED.setdefault(docname, []).append((parent, parent.index(item), item))
            parent.remove(item)
    return []


def _restore_own_sections(app, env) -> list:
    """After the numbering: put the entries back (the page's "on this page" list keeps them)
    and give each an empty number, so that the HTML writer prints none beside its heading
    instead of the page title's."""
    for docname, detached in _DETACHED.items():
        for parent, index, item in reversed(detached):
            parent.insert(index, item)
            numbers = env.toc_secnumbers.setdefault(docname, {})
            for ref in item.findall(nodes.reference):
                numbers[ref["anchorname"]] = ()
    _DETACHED.clear()
    return []


def setup(app):
    app.connect("doctree-read", _one_number_per_equation)
    app.connect("doctree-read", _mark_own_sections, priority=900)         # after the toc is built (500)
    app.connect("env-get-updated", _detach_own_sections, priority=100)    # before the numbering (500)
    app.connect("env-get-updated", _restore_own_sections, priority=900)   # after it
    app.connect("builder-inited", _add_static)
    app.add_css_file("slamnav_book.css")
    app.connect("build-finished", _copy_viewer)
    app.connect("build-finished", _write_exec_data)
    return {"version": "1", "parallel_read_safe": False, "parallel_write_safe": True}
