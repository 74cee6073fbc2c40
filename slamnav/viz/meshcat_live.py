"""A live meshcat viewer that listens on 127.0.0.1 only and is always shut down.

``meshcat.Visualizer()`` starts its server as a subprocess whose web server listens on every
interface (tornado's ``listen(port)`` without an address), and ``Visualizer.close()`` does not
stop it. :func:`live_viewer` instead starts meshcat's own server class in a subprocess with its
web server bound to 127.0.0.1 (the ZeroMQ socket is on 127.0.0.1 already), connects a
``meshcat.Visualizer`` to it, and kills the subprocess when the ``with`` block ends, also on an
exception::

    with live_viewer() as live:
        print(live.url)              # http://127.0.0.1:7000/static/ — open it in a browser
        live.show(scene)             # a slamnav.viz.meshcat_scene.Scene
        live.vis["/meshcat/robot"].set_transform(...)   # the meshcat API as usual

Run ``python -m slamnav.viz.meshcat_live --serve`` to start the server alone (it prints its URLs).
"""

from __future__ import annotations

import contextlib
import os
import selectors
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

LOOPBACK = "127.0.0.1"


class LiveViewerUnavailable(RuntimeError):
    """The meshcat server could not be started (the message says why)."""


class LiveViewer:
    """A running viewer: ``vis`` (a ``meshcat.Visualizer``), its ``url``, and the server ``pid``."""

    def __init__(self, vis, proc: subprocess.Popen, url: str, zmq_url: str):
        self.vis, self.proc, self.url, self.zmq_url = vis, proc, url, zmq_url

    @property
    def pid(self) -> int:
        return self.proc.pid

    def send(self, commands) -> None:
        """Send :class:`~slamnav.viz.meshcat_commands.Command` objects (anything with ``lower()``)."""
        for cmd in commands:
            self.vis.window.send(cmd)

    def show(self, scene) -> None:
        """Send a whole :class:`~slamnav.viz.meshcat_scene.Scene`."""
        self.send(scene.commands)


def _read_urls(proc: subprocess.Popen, timeout: float) -> tuple[str, str]:
    """The ``zmq_url=`` and ``web_url=`` lines the server prints when it is ready (read from the
    raw pipe, so a line already buffered is never waited for)."""
    urls: dict[str, str] = {}
    buffer = b""
    fd = proc.stdout.fileno()
    deadline = time.monotonic() + timeout
    with selectors.DefaultSelector() as sel:
        sel.register(fd, selectors.EVENT_READ)
        while len(urls) < 2 and time.monotonic() < deadline:
            if not sel.select(max(0.0, deadline - time.monotonic())):
                continue
            chunk = os.read(fd, 4096)
            if not chunk:                                  # the server exited
                break
            buffer += chunk
            *lines, buffer = buffer.split(b"\n")
            for line in lines:
                key, _, value = line.decode("utf-8", "replace").strip().partition("=")
                if key in ("zmq_url", "web_url"):
                    urls[key] = value
    if len(urls) < 2:
        raise LiveViewerUnavailable(f"the meshcat server did not report its URLs within {timeout:.0f} s")
    return urls["zmq_url"], urls["web_url"]


def _stop(proc: subprocess.Popen) -> None:
    """Kill the server's whole process group and reap it."""
    if proc.poll() is None:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, 9)
        with contextlib.suppress(ProcessLookupError):
            proc.kill()
    with contextlib.suppress(subprocess.TimeoutExpired):
        proc.wait(timeout=10)
    if proc.stdout is not None:
        proc.stdout.close()


@contextlib.contextmanager
def live_viewer(timeout: float = 30.0, open_browser: bool = False):
    """Start a loopback-only meshcat server, yield a :class:`LiveViewer`, always stop the server.

    Raises :class:`LiveViewerUnavailable` when the server cannot start (meshcat, zmq or tornado
    missing, no free port, or no answer within ``timeout`` seconds)."""
    try:
        with warnings.catch_warnings():                 # meshcat 0.3.2 imports a deprecated zmq module
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat
    except ImportError as e:
        raise LiveViewerUnavailable(f"meshcat cannot be imported ({e}); pip install meshcat==0.3.2") from None
    package_parent = str(Path(__file__).resolve().parents[2])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (package_parent, env.get("PYTHONPATH")) if p)
    log = tempfile.TemporaryFile()
    proc = subprocess.Popen([sys.executable, "-u", "-m", "slamnav.viz.meshcat_live", "--serve"],
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=log, env=env,
                            start_new_session=True)
    vis = None
    try:
        try:
            zmq_url, web_url = _read_urls(proc, timeout)
        except LiveViewerUnavailable as e:
            log.seek(0)
            tail = log.read().decode("utf-8", "replace").strip()[-800:]
            raise LiveViewerUnavailable(f"{e}; server output: {tail or '(none)'}") from None
        with contextlib.redirect_stdout(sys.stderr):     # meshcat prints the URL on connect
            vis = meshcat.Visualizer(zmq_url=zmq_url)
        if open_browser:
            vis.open()
        yield LiveViewer(vis, proc, web_url, zmq_url)
    finally:
        if vis is not None:
            with contextlib.suppress(Exception):
                vis.window.zmq_socket.close(linger=0)
        _stop(proc)
        log.close()


def serve() -> None:
    """Run meshcat's ZeroMQ/websocket bridge with its web server bound to 127.0.0.1."""
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LoopbackBridge(ZMQWebSocketBridge):
        def make_app(self):
            app = super().make_app()
            listen = app.listen

            def listen_on_loopback(port, **kwargs):
                return listen(port, address=LOOPBACK, **kwargs)

            app.listen = listen_on_loopback
            return app

    bridge = LoopbackBridge(host=LOOPBACK)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    bridge.run()


if __name__ == "__main__":
    if sys.argv[1:] != ["--serve"]:
        sys.exit("usage: python -m slamnav.viz.meshcat_live --serve")
    serve()
