"""A meshcat scene embedded in a book page without any server or extra file.

The scene's page (:func:`slamnav.viz.meshcat_html.page_html`) goes into an ``<iframe srcdoc>``;
a ``srcdoc`` document resolves relative URLs against the page that holds it, so the viewer
script comes from the one shared copy the book build installs at ``_static/meshcat/`` (see
``book/_ext/slamnav_book.py``): ``../_static/meshcat/main.min.js`` from a page under
``notebooks/``. Once the frame has loaded, the iframe element gets
``data-meshcat-commands`` (or ``data-meshcat-error``) copied from the scene page's body, so a
headless browser's ``--dump-dom`` of the outer page shows whether the scene ran.
"""

from __future__ import annotations

import html

from slamnav.viz.meshcat_html import page_html

__all__ = ["BOOK_VIEWER_SRC", "scene_iframe"]

#: The viewer script as seen from a page one folder below the book's root (``notebooks/NN.html``).
BOOK_VIEWER_SRC = "../_static/meshcat/main.min.js"

_REPORT = ("try{var b=this.contentDocument.body;"
           "if(b.hasAttribute('data-meshcat-commands'))this.setAttribute('data-meshcat-commands',b.getAttribute('data-meshcat-commands'));"
           "else this.setAttribute('data-meshcat-error',b.getAttribute('data-meshcat-error')||'no commands ran');}"
           "catch(e){this.setAttribute('data-meshcat-error',String(e));}")


def scene_iframe(scene, height: int = 480, script_src: str = BOOK_VIEWER_SRC, title: str = "3-D scene") -> str:
    """HTML of an iframe showing ``scene`` (a :class:`~slamnav.viz.meshcat_scene.Scene` or a list
    of meshcat commands); display it with ``IPython.display.HTML``."""
    commands = scene.commands if hasattr(scene, "commands") else list(scene)
    if not (isinstance(height, int) and 100 <= height <= 2000):
        raise ValueError(f"height: must be an int in [100, 2000] pixels, got {height!r}")
    page = page_html(commands, script_src=script_src, title=title)
    return (f'<iframe class="slamnav-meshcat" title="{html.escape(title)}" srcdoc="{html.escape(page, quote=True)}" '
            f'style="width: 100%; height: {height}px; border: 1px solid #ddd;" onload="{html.escape(_REPORT, quote=True)}">'
            "</iframe>")
