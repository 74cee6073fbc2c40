"""The Jupyter Book: TOC consistency, a zero-warning build with every notebook executed (quick
profile), execution-time budgets, no matplotlib, and headless Chromium on three served pages
(non-blank, math typeset, the meshcat embed ran, no request leaves 127.0.0.1). What every page
shows a reader at 1280 px is tests/test_book_pages.py.

The book is built once per test session: a build that ``make book`` made in ``_build/book``
is reused when it is newer than every source (``slamnav.book_build.is_current``), otherwise
the session builds into a temporary folder.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from browser import CHROMIUM_FLAGS as BASE_FLAGS, find_chromium, serve
from slamnav import book_build

ROOT = book_build.repo_root()
TOC = ROOT / "book" / "_toc.yml"
BUDGET_S = 60.0                                     # per notebook, quick profile, 2 cores
CHECK_CELL = 'assert "matplotlib" not in sys.modules'
CHECK_OUTPUT = "BOOK-CHECK matplotlib-free"


def toc_files() -> list[str]:
    toc = yaml.safe_load(TOC.read_text())
    files = [toc["root"]]

    def walk(node):
        if isinstance(node, dict):
            if "file" in node:
                files.append(node["file"])
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)

    walk(toc.get("parts", toc.get("chapters", [])))
    return files


def notebook_files() -> list[Path]:
    nbs = sorted((ROOT / "notebooks").glob("*.md"))
    nbs += sorted((ROOT / "labs").glob("*/lab.md")) if any(f.startswith("labs/") for f in toc_files()) else []
    return nbs


def source_of(entry: str) -> Path | None:
    for ext in (".md", ".ipynb"):
        if (ROOT / (entry + ext)).is_file():
            return ROOT / (entry + ext)
    return None


# -- fast checks --------------------------------------------------------------------------

def test_every_notebook_is_in_the_toc_and_every_entry_exists():
    entries = toc_files()
    assert len(entries) == len(set(entries)), f"duplicate TOC entries: {entries}"
    missing = [e for e in entries if source_of(e) is None]
    assert not missing, f"TOC entries with no .md/.ipynb file: {missing}"
    listed = {str(source_of(e).relative_to(ROOT)) for e in entries}
    for nb in sorted((ROOT / "notebooks").glob("*")):
        if nb.suffix in (".md", ".ipynb"):
            assert str(nb.relative_to(ROOT)) in listed, f"{nb.relative_to(ROOT)} is not in book/_toc.yml"
    assert any(e.startswith("notebooks/") for e in entries)


def test_notebooks_are_myst_notebooks_that_end_with_the_matplotlib_check():
    for nb in notebook_files():
        text = nb.read_text()
        assert text.startswith("---\njupytext:"), f"{nb.name}: no jupytext header"
        assert "format_name: myst" in text.split("---")[1], f"{nb.name}: not a MyST notebook"
        cells = text.split("```{code-cell}")
        assert len(cells) > 2, f"{nb.name}: has no code cells"
        assert CHECK_CELL in cells[-1] and CHECK_OUTPUT in cells[-1], \
            f"{nb.name}: the last code cell must be the hidden matplotlib check (see notebooks/02_mdps.md)"


def test_notebook_cells_stay_short():
    for nb in notebook_files():
        for i, cell in enumerate(re.findall(r"```\{code-cell\}[^\n]*\n(.*?)```", nb.read_text(), re.S)):
            lines = [ln for ln in cell.splitlines() if ln.strip() and not ln.startswith(":")]
            assert len(lines) <= 30, f"{nb.name}, code cell {i}: {len(lines)} lines; move it into slamnav"


def test_config_keeps_the_book_offline_and_its_sources_private():
    cfg = yaml.safe_load((ROOT / "book" / "_config.yml").read_text())
    assert cfg["execute"]["execute_notebooks"] == "force"
    assert cfg["execute"]["allow_errors"] is False
    sph = cfg["sphinx"]["config"]
    assert sph["html_copy_source"] is False and sph["nb_execution_raise_on_error"] is True
    assert cfg["html"]["use_download_button"] is False
    assert "sphinx-mathjax-offline" in cfg["sphinx"]["extra_extensions"]
    assert not cfg["launch_buttons"].get("thebe") and not cfg["launch_buttons"].get("binderhub_url")
    assert not (ROOT / "book" / "_static" / "mathjax").exists(), "never put MathJax under book/_static"


def test_profile_switch(monkeypatch):
    import slamnav
    monkeypatch.delenv("SLAMNAV_PROFILE", raising=False)
    assert slamnav.profile() == "quick" and slamnav.sized(quick=1, full=2) == 1
    monkeypatch.setenv("SLAMNAV_PROFILE", "full")
    assert slamnav.profile() == "full" and slamnav.sized(quick=1, full=2) == 2
    monkeypatch.setenv("SLAMNAV_PROFILE", "huge")
    with pytest.raises(ValueError, match="'huge'"):
        slamnav.profile()


def test_book_build_refuses_to_delete_the_repository(tmp_path):
    with pytest.raises(ValueError, match="repository"):
        book_build.build(out=ROOT, root=ROOT, quiet=True)
    (tmp_path / "precious.txt").write_text("x")
    with pytest.raises(ValueError, match="does not look like a book build"):
        book_build.build(out=tmp_path, root=ROOT, quiet=True)
    assert (tmp_path / "precious.txt").read_text() == "x"


# -- the build ----------------------------------------------------------------------------

@pytest.fixture(scope="session")
def book(tmp_path_factory):
    """(output folder, build-ok record): ``make book``'s build when current, else a fresh one.
    ``SLAMNAV_BOOK_OUT=DIR`` tests the successful build in DIR as it is, current or not (the
    edit loop: build once with ``python -m slamnav.book_build --out DIR``, test it often)."""
    given = os.environ.get("SLAMNAV_BOOK_OUT")
    if given:
        ok = book_build.read_ok(Path(given))
        if ok is None:
            pytest.fail(f"SLAMNAV_BOOK_OUT={given} holds no successful book build (no build-ok.json)")
        return Path(given), ok
    made = ROOT / book_build.DEFAULT_OUT
    if os.environ.get("SLAMNAV_PROFILE", "quick") == "quick" and book_build.is_current(made, ROOT):
        return made, book_build.read_ok(made)
    out = tmp_path_factory.mktemp("book") / "out"
    return out, book_build.build(out=out, root=ROOT, quiet=True)


@pytest.mark.slow
def test_book_builds_with_zero_warnings_and_every_notebook_executed(book):
    out, ok = book
    assert ok["profile"] == "quick" and ok["warnings"] == 0
    html = book_build.html_dir(out)
    for entry in toc_files():
        assert (html / (entry + ".html")).is_file(), f"{entry}.html was not built"
    nbs = {str(p.relative_to(ROOT).with_suffix("")) for p in notebook_files()}
    assert nbs <= set(ok["exec_data"]), f"not executed: {sorted(nbs - set(ok['exec_data']))}"
    assert not (html / "_sources").exists(), "html_copy_source must stay off"


@pytest.mark.slow
def test_each_notebook_executes_within_its_budget(book):
    _, ok = book
    slow = {d: v["runtime_s"] for d, v in ok["exec_data"].items() if not v["succeeded"] or v["runtime_s"] > BUDGET_S}
    assert not slow, f"notebooks over the {BUDGET_S:.0f} s budget (or failed): {slow}"


@pytest.mark.slow
def test_no_notebook_imported_matplotlib(book):
    out, _ = book
    for nb in notebook_files():
        executed = out / "_build" / "jupyter_execute" / nb.relative_to(ROOT).with_suffix(".ipynb")
        cells = json.loads(executed.read_text())["cells"]
        text = json.dumps(cells[-1].get("outputs", []))
        assert CHECK_OUTPUT in text, f"{nb.name}: the final matplotlib check did not pass: {text[:300]}"


@pytest.mark.slow
def test_the_results_chapters_sub_pages_are_numbered_from_10_1(book):
    """Chapter 10's experiment pages are 10.1–10.5 (the file names' numbers), in the chapter's
    list of sub-pages and on each page; the overview's own sections carry no number
    (book/_ext/slamnav_book.py: Sphinx would number them 10.1–10.6 and the sub-pages on from 10.7)."""
    out, _ = book
    html = book_build.html_dir(out) / "notebooks"
    overview = (html / "10_results.html").read_text()
    links = re.findall(r'href="(10_\d_\w+)\.html">(\d+(?:\.\d+)*)\. ', overview)
    assert sorted(set(links)) == [(f, f"10.{f[3]}") for f in sorted({f for f, _ in links})] and len(set(links)) == 5
    assert not re.search(r'<h2><span class="section-number">', overview)
    assert '<span class="section-number">10. </span>Experiments and results' in overview
    for page, number in set(links):
        assert f'<h1><span class="section-number">{number}. </span>' in (html / f"{page}.html").read_text()


def test_extension_numbers_only_the_sub_pages_of_a_page_that_has_them():
    """On a toc with a toctree the page's own sections are taken out while the sections are
    numbered and put back afterwards, in place, each with an empty number (so no heading
    borrows the title's); a toc without a toctree is left alone."""
    import importlib.util
    from types import SimpleNamespace

    from docutils import nodes
    from sphinx import addnodes

    spec = importlib.util.spec_from_file_location("slamnav_book", ROOT / "book" / "_ext" / "slamnav_book.py")
    ext = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ext)

    def entry(text, *children):
        item = nodes.list_item("", addnodes.compact_paragraph(
            "", "", nodes.reference("", text, anchorname="" if text == "title" else "#" + text)))
        if children:
            item += nodes.bullet_list("", *children)
        return item

    def toc(with_toctree):
        sub = [entry("rules"), entry("summary", entry("detail"))]
        if with_toctree:
            sub.append(addnodes.toctree())
        return nodes.bullet_list("", entry("title", *sub))

    for with_toctree in (True, False):
        t = toc(with_toctree)
        before = t.pformat()
        env = SimpleNamespace(docname="d", tocs={"d": t}, toc_secnumbers={})
        app = SimpleNamespace(env=env)
        ext._mark_own_sections(app, None)
        ext._detach_own_sections(app, env)
        titles = [r.astext() for r in t.findall(nodes.reference)]
        assert titles == (["title"] if with_toctree else ["title", "rules", "summary", "detail"])
        env.toc_secnumbers["d"] = {"": (10,)}                        # what the numbering gives the page
        ext._restore_own_sections(app, env)
        assert [r.astext() for r in t.findall(nodes.reference)] == ["title", "rules", "summary", "detail"]
        if with_toctree:
            assert env.toc_secnumbers["d"] == {"": (10,), "#rules": (), "#summary": (), "#detail": ()}
        else:
            assert env.toc_secnumbers["d"] == {"": (10,)} and t.pformat() == before


# -- headless Chromium --------------------------------------------------------------------

CHROMIUM_FLAGS = BASE_FLAGS + ["--disable-features=AutofillServerCommunication",
                               "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1"]


def chromium(tmp_path, name, *args) -> subprocess.CompletedProcess:
    return subprocess.run([find_chromium(), *CHROMIUM_FLAGS, f"--user-data-dir={tmp_path / ('profile-' + name)}",
                           *args], capture_output=True, timeout=120, stdin=subprocess.DEVNULL)


def page_requests(netlog: Path) -> list[str]:
    """URLs the page itself asked for, from Chromium's net log: requests in the 127.0.0.1 page's
    network partition that the page (or its srcdoc frame) initiated, and the page itself.
    Chromium's own background requests (updates, autofill, accounts) have no page initiator."""
    d = json.loads(netlog.read_text())
    start = d["constants"]["logEventTypes"]["URL_REQUEST_START_JOB"]
    urls = []
    for e in d["events"]:
        p = e.get("params", {})
        if e["type"] != start or "url" not in p or "127.0.0.1" not in p.get("network_isolation_key", ""):
            continue
        if p.get("request_type") == "main frame" or p.get("initiator", "").startswith("http"):
            urls.append(p["url"])
    return urls


PAGES = {"index": "index.html", "math": "notebooks/02_mdps.html", "meshcat": "notebooks/01_task.html"}


@pytest.mark.slow
@pytest.mark.skipif(find_chromium() is None, reason="headless Chromium not found; run .ci/install-chromium")
@pytest.mark.parametrize("kind", sorted(PAGES))
def test_pages_render_offline_in_headless_chromium(book, tmp_path, kind):
    out, _ = book
    html = book_build.html_dir(out)
    if not (html / PAGES[kind]).is_file():
        if PAGES[kind][:-5] not in toc_files():
            pytest.skip(f"{PAGES[kind][:-5]} is not in the TOC yet")
        pytest.fail(f"{PAGES[kind]} was not built")
    log: list = []
    with serve(html, log) as base:
        url = f"{base}/{PAGES[kind]}"
        net = tmp_path / "net.json"
        dom = chromium(tmp_path, "dom", f"--log-net-log={net}", "--dump-dom", "--virtual-time-budget=10000",
                       url).stdout.decode(errors="replace")
        shot = tmp_path / "shot.png"
        chromium(tmp_path, "shot", f"--screenshot={shot}", "--window-size=1200,1600",
                 "--virtual-time-budget=10000", url)
    img = cv2.imread(str(shot), cv2.IMREAD_COLOR)
    assert img is not None, "chromium wrote no screenshot"
    ink = np.any(img < 200, axis=2).mean()
    assert ink > 0.02 and len(np.unique(img.reshape(-1, 3), axis=0)) > 50, f"blank page? ink {ink:.1%}"
    requests = page_requests(net)
    assert requests, "no page requests logged"
    outside = [u for u in requests if not re.match(r"^(http://127\.0\.0\.1:\d+/|data:|blob:|about:)", u)]
    assert not outside, f"requests leaving the machine: {outside}"
    failed = [(p, c) for p, c in log if c != 200 and not p.startswith("/favicon.ico")]
    assert not failed, f"resources that failed to load: {failed}"
    if kind in ("math", "meshcat"):
        assert dom.count("<mjx-container") > 3, "MathJax did not typeset the display math"
        body = re.sub(r"<script.*?</script>", "", dom, flags=re.S)
        assert "$$" not in body and "\\[" not in re.sub(r"<mjx-.*?</mjx-[^>]*>", "", body, flags=re.S)
        assert any("/_static/mathjax/" in u for u in requests)
    if kind == "meshcat":
        m = re.search(r'<iframe class="slamnav-meshcat"[^>]*>', dom)
        assert m, "no meshcat iframe on the page"
        attrs = re.sub(r'(srcdoc|onload)="[^"]*"', "", m.group(0))      # the attributes set after loading
        assert "data-meshcat-error" not in attrs, attrs
        n = re.search(r'data-meshcat-commands="(\d+)"', attrs)
        assert n and int(n.group(1)) > 10, "the embedded scene did not run its commands"
        assert any(u.endswith("/_static/meshcat/main.min.js") for u in requests)


# Every page's math, layout and course structure: tests/test_book_pages.py (one browser, every page).
