"""Every built page of the book as a reader sees it in headless Chromium at 1280 px: the display
rules (equations inside their box and with one number, no MathJax error, no stderr or warning,
few sideways-scrolling code blocks, figures not shrunk below 2/3, no page over 20 000 px) and,
for each numbered chapter, the course rules (learning objectives, ≥ 3 exercises with hidden
solutions, a summary, an algorithm box where the chapter teaches one). The rules and the
page's JavaScript are in tests/book_pages.py; ``python tests/book_pages.py BUILD`` prints the
same report for any build.

The pages come from the build ``make book`` made (the ``book`` fixture of tests/test_book.py:
reused when current, else built once for the session; ``SLAMNAV_BOOK_OUT=DIR`` tests the
build in DIR). Each page is one test, so a failing
run lists the pages that fail and, under each, every rule it breaks.
"""

from __future__ import annotations

import base64

import cv2
import numpy as np
import pytest

import book_pages as bp
from browser import find_chromium, serve
from test_book import book  # noqa: F401  (one book build for both files)

ENTRIES = bp.toc_chapters()
NUMBERED = [e for e in ENTRIES if e["number"] is not None]
needs_chromium = pytest.mark.skipif(find_chromium() is None,
                                    reason="headless Chromium not found; run .ci/install-chromium")


@pytest.fixture(scope="session")
def measured(book):  # noqa: F811
    out, _ = book
    return bp.measure(out, ENTRIES)


def _listing(page, bad):
    return f"{page} breaks {len(bad)} rule(s):\n  - " + "\n  - ".join(bad)


@pytest.mark.slow
@needs_chromium
@pytest.mark.parametrize("page", [e["file"] for e in ENTRIES])
def test_page_displays_cleanly_at_1280px(measured, page):
    bad = bp.display_failures(measured[page])
    assert not bad, _listing(page, bad)


@pytest.mark.slow
@needs_chromium
@pytest.mark.parametrize("entry", NUMBERED, ids=[f"ch{e['number']:02d}-{e['file']}" for e in NUMBERED])
def test_numbered_chapter_has_objectives_exercises_solutions_summary_and_algorithms(measured, entry):
    bad = bp.chapter_failures(measured[entry["file"]], entry["number"])
    assert not bad, _listing(entry["file"], bad)


@pytest.mark.slow
@needs_chromium
def test_book_has_a_notation_page_and_a_glossary_the_index_lists(measured):
    bad = bp.book_failures(measured, ENTRIES)
    assert not bad, _listing("the book", bad)


# -- the rules and the measuring script, on pages made to break them -----------------------

def _png(width, height) -> str:
    img = np.full((height, width, 3), 255, np.uint8)
    cv2.rectangle(img, (5, 5), (width - 5, height - 5), (0, 0, 0), 3)
    return "data:image/png;base64," + base64.b64encode(cv2.imencode(".png", img)[1].tobytes()).decode()


BAD_PAGE = """<!doctype html><html><head><style>
 body {{ margin: 0; }} article.bd-article {{ width: 688px; margin-left: 288px; }}
 pre {{ overflow-x: auto; }} img {{ max-width: 100%; }}
</style></head><body><main><article class="bd-article">
<section id="s"><h2>Background</h2>
<div class="cell_input"><pre>{long}</pre></div>
<div class="cell_output"><pre>short</pre></div>
<div class="cell_output"><div class="output stderr"><pre>UserWarning: something</pre></div></div>
<img src="{big}"><img src="{fits}">
<div style="height: 21000px"></div>
</section></article></main></body></html>"""

GOOD_PAGE = """<!doctype html><html><head><style>
 article.bd-article {{ width: 688px; }} pre {{ overflow-x: auto; }}
</style></head><body><main><article class="bd-article">
<div class="admonition"><p class="admonition-title">Learning objectives</p>
 <p><a href="../book/notation.html">Notation</a></p></div>
<div class="proof algorithm admonition"><p class="admonition-title">Algorithm 4</p></div>
{exercises}
<section id="summary"><h2>4.5. Summary</h2></section>
<div class="cell_input"><pre>print("fits")</pre></div><img src="{fits}">
</article></main></body></html>"""

EXERCISE = """<div class="exercise admonition" id="ex{i}"><p class="admonition-title">Exercise {i}</p></div>
<details class="solution admonition"><summary class="admonition-title">Solution to
 <a href="#ex{i}">Exercise {i}</a></summary><section><p>answer {i}</p></section></details>"""


@needs_chromium
def test_measuring_script_catches_what_it_should_and_passes_a_clean_page(tmp_path):
    (tmp_path / "bad.html").write_text(BAD_PAGE.format(long="x = 1  # " + "y" * 200, big=_png(1200, 300),
                                                       fits=_png(600, 200)))
    (tmp_path / "good.html").write_text(GOOD_PAGE.format(
        exercises="\n".join(EXERCISE.format(i=i) for i in range(1, 4)), fits=_png(600, 200)))
    with serve(tmp_path) as base, bp.DevTools(width=bp.WIDTH) as dt:
        got = {}
        for name in ("bad", "good"):
            dt.open(f"{base}/{name}.html")
            got[name] = dt.evaluate(bp.MEASURE_JS)
    bad = " | ".join(bp.display_failures(got["bad"]) + bp.chapter_failures(got["bad"], 4))
    for expected in ("px tall", "stderr output", "1 of 3 code/output blocks scroll sideways",
                     "drawn 1200 px wide, shown at 688 px", "no 'Learning objectives'", "0 exercises",
                     "no 'Summary' section", "no algorithm box"):
        assert expected in bad, f"{expected!r} not reported: {bad}"
    assert "600 px wide" not in bad                                   # a figure shown at its width
    good = got["good"]
    assert [s["closed"] and s["opens"] for s in good["solutions"]] == [True] * 3, good["solutions"]
    assert bp.display_failures(good) == [] and bp.chapter_failures(good, 4) == []


def _measurement(**over):
    m = {"height": 5000, "equations": [], "merror": [], "raw_math": [], "stderr": [], "warnings": [],
         "blocks": [{"kind": "input", "scrolls": False, "columns": 80, "widest": "x"}] * 10, "images": [],
         "admonitions": [], "exercises": [], "solutions": [], "algorithms": [], "h2": []}
    m.update(over)
    return m


def _eq(**over):
    e = {"index": 1, "typeset": True, "eqno": 0, "tags": 1, "box_left": 288, "box_right": 976,
         "left": 300, "right": 960, "section": "s", "text": "r = 1"}
    e.update(over)
    return e


def test_display_rules_on_measurements():
    assert bp.display_failures(_measurement()) == []
    assert bp.display_failures({"missing": True}) == ["page was not built"]
    two = bp.display_failures(_measurement(equations=[_eq(eqno=1, tags=1)]))
    assert len(two) == 1 and "two numbers" in two[0]
    wide = bp.display_failures(_measurement(equations=[_eq(left=54.9)]))
    assert len(wide) == 1 and "233 px wider than its box" in wide[0]
    assert bp.display_failures(_measurement(equations=[_eq(right=977)])) == []      # 1 px of rounding
    one = [{"kind": "output", "scrolls": True, "columns": 120, "widest": "long"}]
    ok_blocks = [{"kind": "input", "scrolls": False, "columns": 80, "widest": "x"}]
    assert bp.display_failures(_measurement(blocks=one + ok_blocks * 9)) == []       # 10 %: allowed
    assert "2 of 10" in bp.display_failures(_measurement(blocks=one * 2 + ok_blocks * 8))[0]
    img = {"src": "a.png", "natural": 900, "natural_h": 300, "complete": True}
    assert bp.display_failures(_measurement(images=[dict(img, shown=600)])) == []    # exactly 2/3
    assert "shown at 599 px" in bp.display_failures(_measurement(images=[dict(img, shown=599)]))[0]
    assert "did not load" in bp.display_failures(_measurement(images=[dict(img, natural=0, shown=0)]))[0]
    assert bp.display_failures(_measurement(height=20_000)) == []
    assert "20001 px tall" in bp.display_failures(_measurement(height=20_001))[0]


def test_course_rules_on_measurements():
    objectives = {"title": "Learning objectives", "classes": "admonition", "links": ["../book/notation.html"]}
    ex = [{"id": f"e{i}", "title": f"Exercise {i}"} for i in range(3)]
    sol = [{"target": f"e{i}", "closed": True, "opens": True} for i in range(3)]
    full = _measurement(admonitions=[objectives], exercises=ex, solutions=sol, algorithms=["Algorithm 4"],
                        h2=["Background", "Summary"])
    assert bp.chapter_failures(full, 4) == []
    assert bp.chapter_failures(dict(full, algorithms=[]), 8) == []                    # ch. 8 needs none
    assert bp.chapter_failures(dict(full, algorithms=[]), 4) == ["no algorithm box (prf:algorithm)"]
    open_one = [dict(sol[0], closed=False)] + sol[1:]
    assert "shown open" in bp.chapter_failures(dict(full, solutions=open_one), 4)[0]
    assert "has no solution" in bp.chapter_failures(dict(full, solutions=sol[:2]), 4)[0]
    assert "2 exercises" in bp.chapter_failures(dict(full, exercises=ex[:2], solutions=sol[:2]), 4)[0]
    unlinked = dict(objectives, links=[])
    assert "notation" in bp.chapter_failures(dict(full, admonitions=[unlinked]), 4)[0]


def test_chapter_numbers_follow_the_numbered_parts_of_the_toc(tmp_path):
    toc = tmp_path / "_toc.yml"
    toc.write_text("format: jb-book\nroot: book/intro\nparts:\n"
                   "  - caption: A\n    numbered: true\n    chapters:\n      - file: a1\n      - file: a2\n"
                   "  - caption: B\n    numbered: true\n    chapters:\n      - file: b1\n"
                   "  - caption: Appendices\n    chapters:\n      - file: app\n")
    assert [(e["file"], e["number"]) for e in bp.toc_chapters(toc)] == [
        ("book/intro", None), ("a1", 1), ("a2", 2), ("b1", 3), ("app", None)]


def test_extension_gives_a_tagged_equation_one_number_and_keeps_its_tag_out_of_split():
    import importlib.util

    spec = importlib.util.spec_from_file_location("slamnav_book", bp.ROOT / "book" / "_ext" / "slamnav_book.py")
    ext = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ext)
    text, nowrap = ext.one_number("a = b \\\\\nc = d \\tag{4.4}", nowrap=False)
    assert nowrap and text == "\\begin{equation*}\\begin{split}a = b \\\\\nc = d\\end{split}\\tag{4.4}\\end{equation*}"
    assert ext.one_number("a = b \\tag{2.1}", nowrap=False) is None                  # one line: as it is
    assert ext.one_number("\\begin{equation}a \\tag{5.7}\\end{equation}", nowrap=True) is None
    from docutils import nodes

    doc = nodes.document(None, None)
    tagged = nodes.math_block("", "\\begin{equation}a \\tag{5.7}\\end{equation}", nowrap=True, number=3)
    plain = nodes.math_block("", "x = y", nowrap=False, number=4)
    doc += [tagged, plain]
    ext._one_number_per_equation(None, doc)
    assert tagged["number"] is None and plain["number"] == 4
