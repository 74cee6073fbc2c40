"""Sphinx extension of the slamnav book (loaded from book/_config.yml ``local_extensions``).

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
from pathlib import Path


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


def setup(app):
    app.connect("build-finished", _copy_viewer)
    app.connect("build-finished", _write_exec_data)
    return {"version": "1", "parallel_read_safe": False, "parallel_write_safe": True}
