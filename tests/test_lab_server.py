"""``make lab``: JupyterLab on 127.0.0.1 with token authentication, opening a chapter's MyST
Markdown file as a notebook (jupytext's contents manager).

The test starts ``make lab`` on a free port with its own ``JUPYTER_TOKEN`` (``-o`` keeps make
from re-running the environment setup), asks the contents API for notebooks/05_ddpg.md with
and without the token, and stops the server it started.
"""

from __future__ import annotations

import json
import os
import secrets
import signal
import socket
import subprocess
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CHAPTER = "notebooks/05_ddpg.md"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _get(url: str, token: str | None = None) -> tuple[int, bytes]:
    req = urllib.request.Request(url, headers={"Authorization": f"token {token}"} if token else {})
    try:
        with urllib.request.urlopen(req, timeout=30) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()


def _other_address() -> str | None:
    """An address of this machine that is not loopback, if it has one."""
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.connect(("10.255.255.255", 1))                   # no packet is sent
            ip = s.getsockname()[0]
        return None if ip.startswith("127.") else ip
    except OSError:
        return None


@pytest.fixture
def lab(tmp_path):
    if not (ROOT / ".venv" / "bin" / "jupyter-lab").is_file():
        pytest.skip("JupyterLab is not installed in .venv (make setup)")
    port, token = _free_port(), secrets.token_hex(16)
    env = dict(os.environ, JUPYTER_TOKEN=token, JUPYTER_CONFIG_DIR=str(tmp_path / "config"),
               JUPYTER_RUNTIME_DIR=str(tmp_path / "runtime"), JUPYTER_DATA_DIR=str(tmp_path / "data"))
    log = open(tmp_path / "lab.log", "wb")
    proc = subprocess.Popen(["make", "--no-print-directory", "-o", ".venv/.installed", "lab", f"LAB_PORT={port}"],
                            cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                            start_new_session=True)
    base = f"http://127.0.0.1:{port}"
    try:
        t0 = time.monotonic()
        while True:
            if proc.poll() is not None:
                pytest.fail(f"make lab exited ({proc.returncode}): {(tmp_path / 'lab.log').read_text()[-2000:]}")
            try:
                if _get(f"{base}/api/status", token)[0] == 200:
                    break
            except OSError:
                pass
            if time.monotonic() - t0 > 180:
                pytest.fail(f"JupyterLab did not answer in 180 s: {(tmp_path / 'lab.log').read_text()[-2000:]}")
            time.sleep(0.5)
        yield base, port, token, tmp_path / "lab.log"
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGTERM)                # the process group this test started
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=30)
        log.close()


@pytest.mark.slow
def test_make_lab_opens_a_chapter_as_a_notebook_and_refuses_requests_without_the_token(lab):
    base, port, token, log = lab
    status, body = _get(f"{base}/api/contents/{CHAPTER}", token)
    assert status == 200, body[:300]
    model = json.loads(body)
    assert model["type"] == "notebook", f"{CHAPTER} opened as {model['type']!r}, not as a notebook"
    cells = model["content"]["cells"]
    code = [c for c in cells if c["cell_type"] == "code"]
    assert len(code) > 3 and any("slamnav" in "".join(c["source"]) for c in code)
    assert model["content"]["metadata"].get("jupytext", {}).get("text_representation", {}).get("format_name") == "myst"

    for url in (f"{base}/api/contents/{CHAPTER}", f"{base}/api/status"):
        assert _get(url)[0] in (401, 403), f"{url} answered without the token"
    assert _get(f"{base}/api/contents/{CHAPTER}", "wrong-token")[0] in (401, 403)

    other = _other_address()
    if other is not None:                                      # listening on loopback only
        with socket.socket() as s:
            s.settimeout(5)
            assert s.connect_ex((other, port)) != 0, f"JupyterLab answers on {other}:{port}"
    assert f"127.0.0.1:{port}" in log.read_text(errors="replace")
