"""Static meshcat pages, built without a server.

meshcat's own ``Visualizer.static_html()`` asks its server for the scene and inlines the whole
viewer (``main.min.js``, 853 kB) into every page: ~1.2 MB each. Here a page is

* the viewer script, referenced by a **relative** path to one shared copy
  (``_static/meshcat/main.min.js`` beside the pages, installed by :func:`install_viewer`), or
  inlined for a single self-contained file;
* a small script that creates ``MeshCat.Viewer`` and feeds it the scene's commands, each one
  MessagePack bytes (:func:`slamnav.viz.meshcat_commands.pack`) stored as a base64 string and
  handed to ``viewer.handle_command_bytearray`` — what the viewer does with a websocket message.

So a page weighs what its scene does: a 200-step episode replay with rays and an occupancy grid
is ~85 kB, ~280 bytes a step (:data:`PAGE_BUDGET_BYTES` is the limit the tests hold typical
replays to). Nothing is fetched from the network: textures are ``data:`` URLs, and the page has
no http(s) URL.
The page marks ``<body data-meshcat-commands="N">`` once the N commands ran, or
``data-meshcat-error`` with the message, so a headless browser can check it.
"""

from __future__ import annotations

import base64
import filecmp
import html
import importlib.util
import os
import re
import tempfile
from pathlib import Path

import umsgpack

from slamnav.viz.meshcat_commands import Command, pack

#: Size limit (bytes) for a typical episode replay page with the shared viewer script.
PAGE_BUDGET_BYTES = 150_000

#: Where pages look for the shared viewer, relative to the folder they are written to.
DEFAULT_STATIC_DIR = Path("_static") / "meshcat"

VIEWER_FILES = ("main.min.js", "main.min.js.LICENSE.txt")

_PAGE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; font-family: sans-serif; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
{viewer}
<script>
(function () {{
  var pane = document.getElementById("meshcat-pane");
  if (typeof MeshCat === "undefined") {{
    pane.textContent = "The meshcat viewer script was not found ({where}); " +
      "write the page with slamnav.viz.meshcat_html.write_page, which installs it.";
    document.body.setAttribute("data-meshcat-error", "viewer script missing");
    return;
  }}
  var commands = [
{commands}
  ];
  try {{
    var viewer = new MeshCat.Viewer(pane);
    window.viewer = viewer;
    for (var i = 0; i < commands.length; i++) {{
      var raw = atob(commands[i]);
      var bytes = new Uint8Array(raw.length);
      for (var j = 0; j < raw.length; j++) bytes[j] = raw.charCodeAt(j);
      viewer.handle_command_bytearray(bytes);
    }}
    document.body.setAttribute("data-meshcat-commands", String(commands.length));
  }} catch (e) {{
    document.body.setAttribute("data-meshcat-error", String(e));
    throw e;
  }}
}})();
</script>
</body>
</html>
"""

_STRING_RE = re.compile(r'"([A-Za-z0-9+/=]*)"')


def viewer_dir() -> Path:
    """The folder of meshcat's built viewer (``meshcat/viewer/dist``), found without importing
    meshcat (whose import pulls in zmq and IPython)."""
    spec = importlib.util.find_spec("meshcat")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("meshcat is not installed: pip install meshcat==0.3.2")
    folder = Path(list(spec.submodule_search_locations)[0]) / "viewer" / "dist"
    if not (folder / "main.min.js").is_file():
        raise RuntimeError(f"meshcat's viewer script is missing from {folder}; reinstall meshcat")
    return folder


def install_viewer(static_dir) -> Path:
    """Copy the viewer script (and its licence notice) into ``static_dir`` unless an identical
    copy is there already; returns the script's path. One copy serves every page."""
    static_dir = Path(static_dir)
    static_dir.mkdir(parents=True, exist_ok=True)
    src = viewer_dir()
    for name in VIEWER_FILES:
        s, d = src / name, static_dir / name
        if s.is_file() and not (d.is_file() and filecmp.cmp(s, d, shallow=False)):
            _atomic_write(d, s.read_bytes())
    return static_dir / VIEWER_FILES[0]


def page_html(commands: list[Command], script_src: str | None = None, title: str = "slamnav scene") -> str:
    """The page for ``commands``: the viewer loaded from ``script_src`` (a relative URL), or
    inlined (self-contained, ~1.2 MB) when ``script_src`` is None."""
    if script_src is None:
        source = (viewer_dir() / "main.min.js").read_text(encoding="utf-8")
        if "</script" in source.lower():
            raise RuntimeError("meshcat's viewer script contains '</script' and cannot be inlined")
        viewer, where = f"<script>\n{source}\n</script>", "inline"
    else:
        if re.match(r"^[a-z][a-z0-9+.-]*:|^/", script_src, re.IGNORECASE):
            raise ValueError(f"script_src must be a relative path so pages work offline and when moved, "
                             f"got {script_src!r}")
        viewer, where = f'<script src="{html.escape(script_src)}"></script>', html.escape(script_src)
    packed = ",\n".join(f'    "{base64.b64encode(pack(c)).decode("ascii")}"' for c in commands)
    return _PAGE.format(title=html.escape(title), viewer=viewer, where=where, commands=packed)


def write_page(path, commands: list[Command], static_dir=None, self_contained: bool = False,
               title: str = "slamnav scene") -> Path:
    """Write the page to ``path`` atomically and return it.

    Shared mode (default): the viewer script is installed once in ``static_dir`` (default
    ``_static/meshcat`` beside the page) and referenced relatively, so the page and that folder
    can be moved together. ``self_contained=True`` inlines the viewer instead."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if self_contained:
        text = page_html(commands, None, title)
    else:
        static_dir = path.parent / DEFAULT_STATIC_DIR if static_dir is None else Path(static_dir)
        script = install_viewer(static_dir)
        rel = os.path.relpath(script.resolve(), path.parent.resolve())
        text = page_html(commands, Path(rel).as_posix(), title)
    _atomic_write(path, text.encode("utf-8"))
    return path


def embed_html(src: str, height: int = 480, fallback_png: str | None = None, title: str = "3-D scene") -> str:
    """HTML that embeds a written page in a book page or notebook output: an ``<iframe>`` of
    ``src`` and, for readers without JavaScript, the PNG fallback in a ``<noscript>``."""
    out = (f'<iframe src="{html.escape(src)}" title="{html.escape(title)}" loading="lazy" '
           f'style="width: 100%; height: {int(height)}px; border: none;"></iframe>')
    if fallback_png is not None:
        out += f'\n<noscript><img src="{html.escape(fallback_png)}" alt="{html.escape(title)}"></noscript>'
    return out


def decode_page(text: str) -> list[dict]:
    """The commands of a page written by :func:`page_html`, decoded back to dicts (debugging)."""
    start = text.rfind("var commands = [")       # the page's own script comes after the viewer
    end = text.find("];", start)
    if start < 0 or end < 0:
        raise ValueError("not a slamnav meshcat page: no 'var commands = [...]' block")
    return [umsgpack.unpackb(base64.b64decode(s)) for s in _STRING_RE.findall(text[start:end])]


def _atomic_write(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
