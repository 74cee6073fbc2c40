"""Headless Chromium and a loopback file server, shared by the browser tests
(tests/test_book.py, tests/test_viz_meshcat.py)."""

from __future__ import annotations

import base64
import contextlib
import functools
import http.server
import json
import os
import shutil
import subprocess
import tempfile
import threading
import time
import urllib.request
from pathlib import Path


def find_chromium() -> str | None:
    if os.access("/usr/bin/chromium", os.X_OK):
        return "/usr/bin/chromium"
    return shutil.which("chromium")


CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--no-first-run"]


@contextlib.contextmanager
def serve(root: Path, log: list | None = None):
    """A static file server for ``root`` on 127.0.0.1 and a free port, stopped on exit; each
    request is appended to ``log`` as (path, status) when a list is given."""
    class Handler(http.server.SimpleHTTPRequestHandler):
        def log_request(self, code="-", size="-"):
            if log is not None:
                log.append((self.path, int(code) if str(code).isdigit() else code))

        def log_message(self, *args):
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Handler, directory=str(root)))
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=10)


class DevTools:
    """One headless Chromium driven over the DevTools protocol (``--remote-debugging-port``)
    with ``websocket-client``: open pages at a fixed viewport, run JavaScript in them, take
    screenshots. One browser serves many pages, which is what a test over every page of the
    book needs (a ``--dump-dom`` run per page starts a browser each time and cannot measure
    layout).

        with DevTools(width=1280) as dt:
            dt.open("http://127.0.0.1:8000/index.html")
            height = dt.evaluate("document.documentElement.scrollHeight")
    """

    def __init__(self, width: int = 1280, height: int = 900, timeout: float = 60.0, flags=()):
        exe = find_chromium()
        if exe is None:
            raise RuntimeError("headless Chromium not found (/usr/bin/chromium); run .ci/install-chromium")
        self.width, self.height, self.timeout = width, height, timeout
        self._dir = tempfile.TemporaryDirectory(prefix="devtools-", ignore_cleanup_errors=True)
        profile = Path(self._dir.name) / "profile"
        self._log = open(Path(self._dir.name) / "chromium.log", "wb")
        self.proc = subprocess.Popen(
            [exe, *CHROMIUM_FLAGS, *flags, "--remote-debugging-port=0", "--remote-debugging-address=127.0.0.1",
             f"--user-data-dir={profile}", f"--window-size={width},{height}", "--hide-scrollbars",
             "about:blank"], stdin=subprocess.DEVNULL, stdout=self._log, stderr=self._log)
        port_file = profile / "DevToolsActivePort"
        t0 = time.monotonic()
        while not (port_file.is_file() and port_file.read_text().strip()):
            if self.proc.poll() is not None or time.monotonic() - t0 > timeout:
                self.close()
                raise RuntimeError(f"Chromium did not open its DevTools port: {self.log_tail()}")
            time.sleep(0.1)
        port = int(port_file.read_text().split()[0])
        self._ws = None
        while self._ws is None:
            try:
                targets = json.loads(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10).read())
                page = next(t for t in targets if t.get("type") == "page")
                import websocket                     # websocket-client (pinned)

                self._ws = websocket.create_connection(page["webSocketDebuggerUrl"], timeout=timeout,
                                                       suppress_origin=True)
            except (OSError, StopIteration):
                if time.monotonic() - t0 > timeout:
                    self.close()
                    raise RuntimeError(f"no page target in Chromium: {self.log_tail()}")
                time.sleep(0.2)
        self._id = 0
        self.events: list = []
        self.send("Page.enable")
        self.send("Runtime.enable")
        self.send("Emulation.setDeviceMetricsOverride", width=width, height=height, deviceScaleFactor=1,
                  mobile=False)

    def log_tail(self, n: int = 2000) -> str:
        try:
            self._log.flush()
            return (Path(self._dir.name) / "chromium.log").read_bytes()[-n:].decode(errors="replace")
        except OSError:
            return ""

    def send(self, method: str, **params):
        """Call a DevTools method and return its result (events seen meanwhile go to ``events``)."""
        self._id += 1
        import websocket

        self._ws.send(json.dumps({"id": self._id, "method": method, "params": params}))
        while True:
            try:
                msg = json.loads(self._ws.recv())
            except websocket.WebSocketTimeoutException:
                raise TimeoutError(f"{method}: no answer within {self.timeout:.0f} s") from None
            if msg.get("id") == self._id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            self.events.append(msg)

    def _wait_event(self, name: str, timeout: float):
        t0 = time.monotonic()
        for i, e in enumerate(self.events):
            if e.get("method") == name:
                return self.events.pop(i)
        import websocket

        while time.monotonic() - t0 < timeout:
            self._ws.settimeout(max(0.1, timeout - (time.monotonic() - t0)))
            try:
                msg = json.loads(self._ws.recv())
            except websocket.WebSocketTimeoutException:
                break
            if msg.get("method") == name:
                self._ws.settimeout(self.timeout)
                return msg
            self.events.append(msg)
        self._ws.settimeout(self.timeout)
        raise TimeoutError(f"no {name} within {timeout:.0f} s")

    def open(self, url: str, settle_js: str | None = None) -> None:
        """Load ``url`` and wait for its load event, then for the promise ``settle_js`` (a JS
        expression: e.g. MathJax's typesetting) when given."""
        self.events.clear()
        res = self.send("Page.navigate", url=url)
        if res.get("errorText"):
            raise RuntimeError(f"{url}: {res['errorText']}")
        self._wait_event("Page.loadEventFired", self.timeout)
        if settle_js:
            self.evaluate(settle_js)

    def evaluate(self, expression: str):
        """The value of a JavaScript expression in the page (awaited if it is a promise)."""
        res = self.send("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True,
                        timeout=int(self.timeout * 1000))
        if "exceptionDetails" in res:
            d = res["exceptionDetails"]
            raise RuntimeError(f"JavaScript error: {d.get('exception', {}).get('description') or d.get('text')}")
        return res.get("result", {}).get("value")

    def screenshot(self, path, full_page: bool = True) -> None:
        """A PNG of the page at the viewport's width (its whole height when ``full_page``)."""
        params = {"format": "png", "captureBeyondViewport": full_page}
        if full_page:
            h = int(self.evaluate("document.documentElement.scrollHeight"))
            params["clip"] = {"x": 0, "y": 0, "width": self.width, "height": min(h, 16000), "scale": 1}
        Path(path).write_bytes(base64.b64decode(self.send("Page.captureScreenshot", **params)["data"]))

    def close(self) -> None:
        try:
            if getattr(self, "_ws", None) is not None:
                self._ws.close()
        except Exception:
            pass
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except Exception:
                self.proc.kill()
                self.proc.wait(timeout=10)
        self._log.close()
        self._dir.cleanup()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
