"""What a reader sees on each page of the built book, measured in headless Chromium at 1280 px,
and the rules each page is held to (tests/test_book_pages.py asserts them; run this file to get
the whole report for a build without pytest):

    .venv/bin/python tests/book_pages.py [BUILD_DIR] [--json OUT.json]

BUILD_DIR is a ``slamnav.book_build`` output folder (default ``_build/book``). Every page in
``book/_toc.yml`` is opened in one Chromium over the DevTools protocol (tests/browser.py), at a
1280 × 900 viewport; the page's JavaScript (:data:`MEASURE_JS`) waits for MathJax, the images
and the fonts, and returns measurements; :func:`display_failures` and
:func:`chapter_failures` turn them into one line per failure, naming the page and the element.

Display rules, every page:

* no display equation reaches outside its box (the column it sits in), left or right;
* no MathJax error (``mjx-merror``) and no math left as raw ``$$`` / ``\\[`` / ``\\begin{``;
* no equation carries two numbers (a Sphinx number beside a ``\\tag``);
* no output on stderr and no Python warning in an output;
* at most 10 % of the page's code and output blocks scroll sideways;
* no figure is shown at less than 2/3 of the width it was drawn at (``naturalWidth``);
* the page is at most 20 000 px tall (solutions closed).

Course rules, every numbered chapter: a "Learning objectives" admonition that links to the
notation page; at least 3 exercises, each with a solution that is closed until its toggle is
clicked and opens when it is; a "Summary" section; chapters 2–7, 9 and 11 at least one
algorithm box. The solutions are opened before the display rules are measured, so what they
hold is held to the display rules too.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from browser import DevTools, serve  # noqa: E402

WIDTH = 1280
MAX_HEIGHT_PX = 20_000
MAX_SCROLLING_BLOCKS = 0.10
MIN_SHOWN_FRACTION = 2 / 3
MIN_EXERCISES = 3
#: chapters (by number) that teach an algorithm and so show at least one algorithm box
ALGORITHM_CHAPTERS = {2, 3, 4, 5, 6, 7, 9, 11}

MEASURE_JS = r"""
(async () => {
  const sleep = ms => new Promise(r => setTimeout(r, ms));
  if (window.MathJax && MathJax.startup && MathJax.startup.promise) {
    try { await MathJax.startup.promise; } catch (e) {}
  }
  await Promise.all([...document.images].map(i => i.complete ? 0 :
    new Promise(r => { i.addEventListener('load', r); i.addEventListener('error', r); })));
  if (document.fonts) { await document.fonts.ready; }
  await sleep(300);
  const art = document.querySelector('article.bd-article') || document.querySelector('main') || document.body;
  const text = el => (el.textContent || '').replace(/\s+/g, ' ').trim();
  const shown = el => {
    if (el.checkVisibility && !el.checkVisibility({checkOpacity: true, checkVisibilityCSS: true})) return false;
    for (let e = el; e && e !== document.body; e = e.parentElement) {
      if (e.tagName === 'DETAILS' && !e.open && e !== el && !el.closest('summary')) return false;
      const cs = getComputedStyle(e);
      if (cs.display === 'none' || cs.visibility === 'hidden' || cs.opacity === '0') return false;
    }
    return el.getClientRects().length > 0;
  };
  const R = {title: document.title, url: location.href};
  R.height = Math.max(document.documentElement.scrollHeight, document.body.scrollHeight);

  // -- course structure, as the page first appears -------------------------------------
  R.admonitions = [...art.querySelectorAll('.admonition')].map(a => {
    const t = a.querySelector('.admonition-title');
    return {title: t ? text(t) : '', classes: a.className,
            links: [...a.querySelectorAll('a[href]')].map(x => x.getAttribute('href'))};
  });
  R.exercises = [...art.querySelectorAll('.exercise')].map(e => ({id: e.id, title: text(e.querySelector('.admonition-title') || e)}));
  const solutions = [...art.querySelectorAll('.solution')];
  const body = s => [...s.children].filter(c => !c.classList.contains('admonition-title') &&
                                              c.tagName !== 'SUMMARY' && c.tagName !== 'BUTTON');
  R.solutions = solutions.map(s => {
    const a = s.querySelector('.admonition-title a[href^="#"], summary a[href^="#"]');
    return {target: a ? a.getAttribute('href').slice(1) : null,
            closed: body(s).length > 0 && body(s).every(c => !shown(c))};
  });
  for (const s of solutions) {                 // open each one as a reader would
    const button = s.querySelector('button.toggle-button');
    if (button) { button.click(); }
    else if (s.tagName === 'DETAILS') { s.open = true; }
    else { const t = s.querySelector('.admonition-title'); if (t) t.click(); }
  }
  await sleep(solutions.length ? 600 : 0);
  solutions.forEach((s, i) => { R.solutions[i].opens = body(s).some(c => shown(c)); });
  document.querySelectorAll('details').forEach(d => { d.open = true; });
  await sleep(100);
  R.algorithms = [...art.querySelectorAll('.proof.algorithm')].map(a => text(a.querySelector('.admonition-title') || a));
  R.h2 = [...art.querySelectorAll('section > h2')].map(h => text(h).replace(/^[\d.]+\s*/, '').replace(/#$/, '').trim());

  // -- display ---------------------------------------------------------------------------
  R.equations = [];
  const boxes = new Set([...art.querySelectorAll('div.math')]);
  art.querySelectorAll('mjx-container[display="true"]').forEach(c => { if (!c.closest('div.math')) boxes.add(c); });
  let k = 0;
  for (const box of boxes) {
    k += 1;
    if (!shown(box)) continue;
    const mjx = box.tagName === 'MJX-CONTAINER' ? box : box.querySelector('mjx-container');
    const outer = (box.tagName === 'MJX-CONTAINER' ? box.parentElement : box).getBoundingClientRect();
    let left = Infinity, right = -Infinity;
    if (mjx) {
      for (const e of mjx.querySelectorAll('*')) {
        if (e.closest('mjx-assistive-mml')) continue;
        const r = e.getBoundingClientRect();
        if (r.width === 0 && r.height === 0) continue;
        left = Math.min(left, r.left); right = Math.max(right, r.right);
      }
    }
    const tags = mjx ? [...mjx.querySelectorAll('mjx-labels mjx-mtd')].filter(t => t.querySelector('mjx-c, mjx-utext')).length : 0;
    const src = (box.querySelector('script[type^="math/tex"]') || {}).textContent ||
                ((mjx && mjx.querySelector('mjx-assistive-mml')) ? text(mjx.querySelector('mjx-assistive-mml')) : '');
    const section = box.closest('section');
    R.equations.push({index: k, typeset: !!mjx, eqno: box.querySelectorAll('span.eqno').length, tags: tags,
                      box_left: outer.left, box_right: outer.right,
                      left: left === Infinity ? null : left, right: right === -Infinity ? null : right,
                      section: section && section.id, text: src.slice(0, 80)});
  }
  R.merror = [...art.querySelectorAll('mjx-merror')].map(e => text(e.closest('mjx-container') || e).slice(0, 80));
  const raw = [];
  const walker = document.createTreeWalker(art, NodeFilter.SHOW_TEXT, {acceptNode: n =>
    n.parentElement.closest('pre, code, script, style, mjx-container, .highlight, textarea') ?
      NodeFilter.FILTER_REJECT : NodeFilter.FILTER_ACCEPT});
  for (let n = walker.nextNode(); n; n = walker.nextNode()) {
    const m = n.textContent.match(/\$\$|\\\[|\\begin\{|\\\(/);
    if (m) raw.push(n.textContent.trim().slice(0, 80));
  }
  R.raw_math = raw;
  R.blocks = [...art.querySelectorAll('pre')].filter(shown).map(p => {
    const lines = (p.textContent || '').split('\n');
    const widest = lines.reduce((a, b) => b.length > a.length ? b : a, '');
    return {kind: p.closest('.cell_output, .output') ? 'output' : (p.closest('.cell_input') ? 'input' : 'code'),
            scrolls: p.scrollWidth > p.clientWidth + 1, columns: widest.length,
            overflow: p.scrollWidth - p.clientWidth, widest: widest.trim().slice(0, 70)};
  });
  R.stderr = [...art.querySelectorAll('.output.stderr, .cell_output .stderr')].map(e => text(e).slice(0, 120));
  R.warnings = [...art.querySelectorAll('.cell_output')].map(text)
    .map(t => (t.match(/\b[A-Z][A-Za-z]*Warning\b\s*:[^\n]{0,80}/) || [null])[0]).filter(Boolean);
  R.images = [...art.querySelectorAll('img')].filter(shown).map(i => ({
    src: (i.getAttribute('src') || '').slice(-80), natural: i.naturalWidth, natural_h: i.naturalHeight,
    shown: i.getBoundingClientRect().width, complete: i.complete}));
  return R;
})()
"""


# -- the book's pages ----------------------------------------------------------------------

def toc_chapters(toc_path: Path = ROOT / "book" / "_toc.yml") -> list[dict]:
    """Every TOC entry in order: ``{"file", "number"}`` with the chapter's number for the
    chapters of numbered parts (numbering runs on across parts), else None."""
    toc = yaml.safe_load(Path(toc_path).read_text())
    out = [{"file": toc["root"], "number": None}]
    n = 0
    for part in toc.get("parts", []):
        for ch in part.get("chapters", []):
            number = None
            if part.get("numbered"):
                n += 1
                number = n
            out.append({"file": ch["file"], "number": number})
            for sec in ch.get("sections", []) or []:
                out.append({"file": sec["file"], "number": None})
    for ch in toc.get("chapters", []):
        out.append({"file": ch["file"], "number": None})
    return out


def html_dir(build: Path) -> Path:
    return Path(build) / "_build" / "html"


def measure(build: Path, entries: list[dict] | None = None, shots: Path | None = None,
            progress=None) -> dict:
    """``{file: measurements}`` for every page (a page that was not built: ``{"missing": True}``);
    with ``shots``, a full-page PNG of each page goes there (FILE with / as __)."""
    html = html_dir(build)
    entries = entries if entries is not None else toc_chapters()
    out = {}
    with serve(html) as base, DevTools(width=WIDTH, height=900, timeout=90) as dt:
        for e in entries:
            t0 = time.monotonic()
            page = html / (e["file"] + ".html")
            if not page.is_file():
                out[e["file"]] = {"missing": True}
                continue
            try:
                dt.open(f"{base}/{e['file']}.html")
                out[e["file"]] = dt.evaluate(MEASURE_JS)
            except (RuntimeError, TimeoutError) as err:          # one page's trouble is that page's failure
                out[e["file"]] = {"error": str(err)[:300]}
                continue
            if shots is not None:
                Path(shots).mkdir(parents=True, exist_ok=True)
                dt.screenshot(Path(shots) / (e["file"].replace("/", "__") + ".png"))
            if progress is not None:
                progress(f"{e['file']}: measured in {time.monotonic() - t0:.1f} s")
        glossary = html / "book" / "glossary.html"
        out["_genindex"] = {"missing": True}
        if (html / "genindex.html").is_file():
            dt.open(f"{base}/genindex.html")
            out["_genindex"] = {"text": dt.evaluate("document.querySelector('main').innerText")}
        if glossary.is_file():
            dt.open(f"{base}/book/glossary.html")
            out["_glossary_terms"] = dt.evaluate(
                "[...document.querySelectorAll('dl.glossary > dt')].map(d => d.textContent.replace(/#$/, '').trim())")
    return out


# -- the rules -----------------------------------------------------------------------------

def display_failures(m: dict) -> list[str]:
    """One line per display rule a page breaks."""
    if m.get("missing"):
        return ["page was not built"]
    if m.get("error"):
        return [f"page could not be measured: {m['error']}"]
    bad = []
    if m["height"] > MAX_HEIGHT_PX:
        bad.append(f"page is {m['height']} px tall (at most {MAX_HEIGHT_PX}); split it")
    for e in m["equations"]:
        where = f"equation {e['index']} ({e['text'][:50]!r}, section {e['section']})"
        if not e["typeset"]:
            bad.append(f"{where} was not typeset")
            continue
        if e["left"] is not None and (e["left"] < e["box_left"] - 1 or e["right"] > e["box_right"] + 1):
            over = max(e["box_left"] - e["left"], e["right"] - e["box_right"])
            bad.append(f"{where} is {over:.0f} px wider than its box; break it with aligned/split")
        if (e["eqno"] and e["tags"]) or e["eqno"] > 1 or e["tags"] > 1:
            bad.append(f"{where} shows two numbers (a book number and a \\tag); write it as "
                       "\\begin{equation*} ... \\tag{N} \\end{equation*} (book/notation.md)")
    for t in m["merror"]:
        bad.append(f"MathJax error in {t!r}")
    for t in m["raw_math"][:3]:
        bad.append(f"math left untypeset: {t!r}")
    for t in m["stderr"]:
        bad.append(f"stderr output: {t!r}")
    for t in m["warnings"]:
        bad.append(f"a warning in an output: {t!r}")
    blocks = m["blocks"]
    scrolling = [b for b in blocks if b["scrolls"]]
    if blocks and len(scrolling) > MAX_SCROLLING_BLOCKS * len(blocks):
        worst = sorted(scrolling, key=lambda b: -b["columns"])[:3]
        bad.append(f"{len(scrolling)} of {len(blocks)} code/output blocks scroll sideways (at most "
                   f"{MAX_SCROLLING_BLOCKS:.0%}); widest: "
                   + "; ".join(f"{b['kind']} {b['columns']} columns {b['widest'][:40]!r}" for b in worst))
    for i in m["images"]:
        if i["complete"] and i["natural"] == 0:
            bad.append(f"image {i['src']!r} did not load")
        elif i["natural"] and i["shown"] < MIN_SHOWN_FRACTION * i["natural"] - 0.5:
            bad.append(f"figure {i['src']!r} drawn {i['natural']} px wide, shown at {i['shown']:.0f} px "
                       f"({i['shown'] / i['natural']:.0%}); draw it for the column")
    return bad


def chapter_failures(m: dict, number: int) -> list[str]:
    """One line per course rule numbered chapter ``number`` breaks."""
    if m.get("missing"):
        return ["page was not built"]
    if m.get("error"):
        return [f"page could not be measured: {m['error']}"]
    bad = []
    objectives = [a for a in m["admonitions"] if a["title"].lower().startswith("learning objectives")]
    if not objectives:
        bad.append("no 'Learning objectives' admonition")
    elif not any("notation" in h for a in objectives for h in a["links"]):
        bad.append("the 'Learning objectives' box does not link to the notation page")
    n_ex = len(m["exercises"])
    if n_ex < MIN_EXERCISES:
        bad.append(f"{n_ex} exercises (at least {MIN_EXERCISES})")
    solved = {s["target"] for s in m["solutions"]}
    for e in m["exercises"]:
        if e["id"] not in solved:
            bad.append(f"{e['title'] or e['id']} has no solution")
    for s in m["solutions"]:
        if not s["closed"]:
            bad.append(f"the solution to {s['target']} is shown open (use :class: dropdown)")
        elif not s["opens"]:
            bad.append(f"the solution to {s['target']} does not open when clicked")
    if not any(h.lower().startswith("summary") for h in m["h2"]):
        bad.append("no 'Summary' section (## Summary)")
    if number in ALGORITHM_CHAPTERS and not m["algorithms"]:
        bad.append("no algorithm box (prf:algorithm)")
    return bad


def book_failures(measured: dict, entries: list[dict]) -> list[str]:
    """The book-wide rules: a notation page and a glossary whose terms the index lists."""
    files = {e["file"] for e in entries}
    bad = []
    for page in ("book/notation", "book/glossary"):
        if page not in files:
            bad.append(f"{page} is not in book/_toc.yml")
        elif measured.get(page, {}).get("missing"):
            bad.append(f"{page} was not built")
    terms = measured.get("_glossary_terms") or []
    if "book/glossary" in files and len(terms) < 8:
        bad.append(f"the glossary defines {len(terms)} terms (a {{glossary}} directive with at least 8)")
    index = measured.get("_genindex", {}).get("text", "")
    missing = [t for t in terms if t not in index]
    if missing:
        bad.append(f"glossary terms missing from the index: {missing}")
    return bad


def report(measured: dict, entries: list[dict]) -> dict[str, list[str]]:
    """``{page: [failure, ...]}`` for every page with a failure ("(book)" for book-wide ones)."""
    out = {}
    for e in entries:
        m = measured[e["file"]]
        bad = display_failures(m)
        if e["number"] is not None:
            bad += [f"chapter {e['number']}: {b}" for b in chapter_failures(m, e["number"])]
        if bad:
            out[e["file"]] = bad
    if book_failures(measured, entries):
        out["(book)"] = book_failures(measured, entries)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Measure every page of a built book in headless Chromium.")
    ap.add_argument("build", nargs="?", default=str(ROOT / "_build" / "book"), help="book build folder")
    ap.add_argument("--json", help="write the raw measurements here")
    ap.add_argument("--shots", help="write a full-page screenshot of each page into this folder")
    args = ap.parse_args(argv)
    if not (html_dir(Path(args.build)) / "index.html").is_file():
        print(f"book_pages: no built book in {args.build} (run make book)", file=sys.stderr)
        return 2
    entries = toc_chapters()
    measured = measure(Path(args.build), entries, Path(args.shots) if args.shots else None,
                       progress=lambda s: print(s, file=sys.stderr, flush=True))
    if args.json:
        Path(args.json).write_text(json.dumps(measured, indent=1))
    failures = report(measured, entries)
    for page, bad in failures.items():
        print(f"{page}:")
        for b in bad:
            print(f"  - {b}")
    ok = [e["file"] for e in entries if e["file"] not in failures]
    print(f"{len(ok)} of {len(entries)} pages pass: {', '.join(ok) or '-'}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
