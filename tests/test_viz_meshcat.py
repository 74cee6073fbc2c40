"""meshcat scenes: static pages built without a server, what they decode to, the reward surface,
the PNG fallback, a headless-Chromium render, and the loopback-only live viewer.

The commands are decoded here with our own reading of the page (regex + base64 + umsgpack),
not with the module's :func:`decode_page`, so a packing bug cannot cancel itself out.
"""

from __future__ import annotations

import base64
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
import umsgpack

from browser import CHROMIUM_FLAGS, find_chromium, serve
from slamnav.rewards import ExpDistanceReward, MapTerm, RewardMap
from slamnav.sim.layout import load_layout
from slamnav.viz import scene as topdown
from slamnav.viz.meshcat_html import PAGE_BUDGET_BYTES, embed_html, page_html, viewer_dir
from slamnav.viz.meshcat_scene import Scene, SceneStyle, reward_surface, surface_commands

REPO = Path(__file__).resolve().parents[1]
URL_RE = re.compile(r"https?://[^\s\"'<>)]*", re.IGNORECASE)
#: XML namespace names inside three.js (document.createElementNS): identifiers, never fetched.
XML_NAMESPACES = {"http://www.w3.org/1999/xhtml", "http://www.w3.org/2000/svg"}


# -- helpers ---------------------------------------------------------------------------------

def decode(html: str) -> list[dict]:
    """Our own reading of a page: the base64 strings of its command array, unpacked."""
    block = html[html.rindex("var commands = ["):]
    block = block[:block.index("];")]
    return [umsgpack.unpackb(base64.b64decode(s)) for s in re.findall(r'"([A-Za-z0-9+/=]+)"', block)]


def by_path(commands, kind):
    return {c["path"]: c for c in commands if c["type"] == kind}


def matrix(cmd) -> np.ndarray:
    """A set_transform's 4 × 4 matrix (the command holds it column by column)."""
    return np.array(cmd["matrix"], dtype=np.float64).reshape(4, 4).T


def f32(ext) -> np.ndarray:
    assert isinstance(ext, umsgpack.Ext) and ext.type == 0x17, "expected a Float32Array extension"
    return np.frombuffer(ext.data, dtype=np.float32)


def ellipse_episode(layout, n: int = 200):
    """A 200-step drive once round an ellipse in Env-1's free lower half, heading along the path,
    with noise-free lidar ranges (``inf`` = no return): a typical evaluation episode's length
    (the thesis's mean is ~53 actions, so this is on the long side)."""
    t = np.linspace(0.0, 2 * math.pi, n)
    x, y = 1.5 * np.cos(t), -1.9 + 0.7 * np.sin(t)
    th = np.arctan2(0.7 * np.cos(t), -1.5 * np.sin(t))
    poses = np.column_stack([x, y, th])
    assert all(layout.is_free(px, py, 0.16) for px, py, _ in poses)
    angles = np.linspace(-math.pi / 2, math.pi / 2, 10)
    ranges = np.array([layout.cast(px, py, pth, angles, 2.0) for px, py, pth in poses])
    return poses, ranges, angles


def typical_replay() -> Scene:
    layout = load_layout("env1")
    poses, ranges, angles = ellipse_episode(layout)
    grid = np.where(layout.occupancy_raster(0.02), 0.95, 0.5)          # a 200 × 300 map
    return (Scene(layout).grid(grid).target((0.0, 0.2)).trajectory(poses[:, :2])
            .replay(poses, ranges, angles, max_range=2.0))


# -- static pages ----------------------------------------------------------------------------

def test_shared_viewer_page_is_small_offline_and_relative(tmp_path):
    scene = typical_replay()
    static = tmp_path / "book" / "_static" / "meshcat"
    page = scene.write(tmp_path / "book" / "scenes" / "replay.html", static_dir=static)
    html = page.read_text()
    assert page.stat().st_size <= PAGE_BUDGET_BYTES, f"{page.stat().st_size} bytes"
    assert URL_RE.findall(html) == []
    srcs = re.findall(r'<script src="([^"]+)"', html)
    assert srcs == ["../_static/meshcat/main.min.js"]
    shared = (page.parent / srcs[0]).resolve()
    assert shared.read_bytes() == (viewer_dir() / "main.min.js").read_bytes()
    assert (static / "main.min.js.LICENSE.txt").is_file()
    # a second page reuses the one copy
    scene.write(tmp_path / "book" / "scenes" / "again.html", static_dir=static)
    assert len(list((tmp_path / "book").rglob("main.min.js"))) == 1
    assert len(decode(html)) == len(scene.commands)


def test_long_episode_keeps_every_kth_key_within_budget(tmp_path):
    """A 400-step episode (the evaluation limit) with every other step as a key frame: the
    times stay step numbers, the last step is kept, and the page stays within budget."""
    layout = load_layout("env1")
    poses, ranges, angles = ellipse_episode(layout, 400)
    scene = Scene(layout).trajectory(poses[:, :2]).replay(poses, ranges, angles, every=2)
    page = scene.write(tmp_path / "long.html")
    assert page.stat().st_size <= PAGE_BUDGET_BYTES, f"{page.stat().st_size} bytes"
    (anim,) = [c for c in decode(page.read_text()) if c["type"] == "set_animation"]
    robot = {a["path"]: a["clip"] for a in anim["animations"]}["/meshcat/robot"]["tracks"][0]
    assert f32(robot["times"]).tolist() == list(range(0, 400, 2)) + [399]
    assert f32(robot["values"]).reshape(-1, 3)[-1, :2] == pytest.approx(poses[-1, :2], abs=1e-6)


def test_self_contained_page_inlines_the_viewer(tmp_path):
    scene = Scene("env1").target((0.0, 0.2))
    page = scene.write(tmp_path / "single.html", self_contained=True)
    html = page.read_text()
    viewer = (viewer_dir() / "main.min.js").read_text()
    assert viewer in html and "<script src=" not in html
    assert not (tmp_path / "_static").exists()
    assert set(URL_RE.findall(html)) <= XML_NAMESPACES      # only three.js's namespace names
    assert URL_RE.findall(html.replace(viewer, "")) == []
    assert len(decode(html)) == len(scene.commands)


def test_page_refuses_a_script_url_that_would_be_fetched():
    with pytest.raises(ValueError, match="relative"):
        page_html([], script_src="https://cdn.example/main.min.js")
    with pytest.raises(ValueError, match="relative"):
        page_html([], script_src="/abs/main.min.js")


def test_style_is_validated():
    with pytest.raises(ValueError, match="wall_height"):
        SceneStyle(wall_height=0.0)


# -- what the commands say ----------------------------------------------------------------------

def test_packed_commands_decode_to_the_scene():
    layout = load_layout("env2")
    style = SceneStyle(obstacle_height=0.4)
    poses = np.array([[0.0, -2.3, 1.5], [0.1, -2.2, 1.7], [0.2, -2.0, 2.0], [0.25, -1.9, 2.2]])
    ranges = np.array([[1.0, np.inf, 0.5], [1.1, 1.9, 0.6], [1.2, 2.5, 0.7], [1.3, 0.9, np.inf]])
    angles = np.array([-1.0, 0.0, 1.0])
    scene = Scene(layout, style).replay(poses, ranges, angles, max_range=2.0, fps=5.0)
    cmds = decode(scene.html(script_src="main.min.js"))
    objects, transforms = by_path(cmds, "set_object"), by_path(cmds, "set_transform")

    boxes = [p for p in objects if p.startswith("/meshcat/arena/boxes/")]
    cylinders = [p for p in objects if p.startswith("/meshcat/arena/cylinders/")]
    assert len(boxes) == len(layout.boxes) == 3 and len(cylinders) == len(layout.cylinders) == 3
    box = layout.boxes[1]                                  # (1.0, 0.2), 0.8 × 0.4, −45°
    geom = objects["/meshcat/arena/boxes/1"]["object"]["geometries"][0]
    assert geom["type"] == "BoxGeometry"
    assert (geom["width"], geom["height"]) == pytest.approx(box.size) and geom["depth"] == pytest.approx(0.4)
    m = matrix(transforms["/meshcat/arena/boxes/1"])
    assert m[:3, 3] == pytest.approx([1.0, 0.2, 0.2], abs=1e-6)
    assert math.atan2(m[1, 0], m[0, 0]) == pytest.approx(math.radians(-45.0), abs=1e-6)
    cyl = objects["/meshcat/arena/cylinders/1"]["object"]["geometries"][0]
    assert cyl["radiusTop"] == pytest.approx(0.3)
    assert matrix(transforms["/meshcat/arena/cylinders/1"])[:3, 3] == pytest.approx([-1.2, 0.6, 0.2], abs=1e-6)

    # the robot starts at frame 0; the animation has one key per pose
    assert matrix(transforms["/meshcat/robot"])[:3, 3] == pytest.approx([0.0, -2.3, 0.0], abs=1e-6)
    (anim,) = [c for c in cmds if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    assert clips["/meshcat/robot"]["fps"] == pytest.approx(5.0)
    tracks = {t["name"]: t for t in clips["/meshcat/robot"]["tracks"]}
    assert f32(tracks[".position"]["times"]).tolist() == [0, 1, 2, 3]
    assert f32(tracks[".position"]["values"]).reshape(-1, 3)[:, :2] == pytest.approx(poses[:, :2], abs=1e-6)
    q = f32(tracks[".quaternion"]["values"]).reshape(-1, 4)
    assert 2 * np.arctan2(q[:, 2], q[:, 3]) == pytest.approx(poses[:, 2], abs=1e-6)
    lidar = {t["name"]: t for t in clips["/meshcat/robot/lidar"]["tracks"]}
    # beam 1: no return at frames 0 and 2 (inf, ≥ max range) → drawn 2 m long without its end point
    assert f32(lidar["beam_1.scale"]["values"]).reshape(-1, 3)[:, 0] == pytest.approx([2.0, 1.9, 2.0, 0.9], abs=1e-6)
    assert f32(lidar["hit_1.visible"]["times"]).tolist() == [0, 1, 2, 3]
    assert lidar["hit_1.visible"]["values"] == [False, True, False, True]
    assert lidar["hit_0.visible"]["values"] == [True]                    # never changes: one key
    assert anim["options"]["play"] is True and anim["options"]["repetitions"] == math.inf


def test_scene_from_env_shows_its_state():
    import gymnasium as gym

    import slamnav  # noqa: F401  (importing the package registers the environments)

    env = gym.make("slamnav/Nav-Env1-v0")
    env.reset(seed=1)
    for _ in range(5):
        obs, *_ = env.step(np.array([0.2, 0.3]))
    u = env.unwrapped
    cmds = decode(Scene.from_env(env).html(script_src="main.min.js"))
    transforms, objects = by_path(cmds, "set_transform"), by_path(cmds, "set_object")
    x, y, th = u.world.pose
    m = matrix(transforms["/meshcat/robot"])
    assert m[:2, 3] == pytest.approx([x, y], abs=1e-5) and math.atan2(m[1, 0], m[0, 0]) == pytest.approx(th, abs=1e-5)
    assert matrix(transforms["/meshcat/target"])[:2, 3] == pytest.approx(u.target, abs=1e-5)
    beams = objects["/meshcat/robot/lidar"]["object"]["object"]["children"]
    assert len(beams) == len(u.lidar.angles) == 10
    returned = obs[:10] < u.config.lidar_max_range
    assert [b["children"][0]["visible"] for b in beams] == returned.tolist()
    body = objects["/meshcat/robot/body"]["object"]["geometries"][0]
    assert (body["width"], body["height"]) == pytest.approx((u.config.robot.length, u.config.robot.width))


def test_occupancy_texture_puts_row_zero_at_ymin():
    layout = load_layout("env1")
    p = np.full((60, 40), 0.05)
    p[:6, :] = 0.95                                        # the southernmost rows are occupied
    cmds = decode(Scene(layout, arena=False).grid(p).html(script_src="main.min.js"))
    obj = by_path(cmds, "set_object")["/meshcat/grid"]["object"]
    assert obj["geometries"][0]["width"] == pytest.approx(4.0) and obj["geometries"][0]["height"] == pytest.approx(6.0)
    url = obj["images"][0]["url"]
    assert url.startswith("data:image/png;base64,")
    img = cv2.imdecode(np.frombuffer(base64.b64decode(url.split(",", 1)[1]), np.uint8), cv2.IMREAD_COLOR)
    assert img.shape[:2] == (60, 40)
    # a texture's first image row is its top (+y, flipY): the occupied rows must be at the bottom
    assert img[-6:].max() < 30 and img[:-6].min() > 220
    assert obj["textures"][0]["flipY"] is True


# -- reward surface ---------------------------------------------------------------------------

def test_reward_surface_heights_are_the_rewards():
    """Fig. 6.3: r = 1 − e^{γd} with γ = 0.3, target (−1.6, 0.65), checked by hand at the target
    (0), 1 m east of it and 3 m south of it; the mesh's vertex heights are those values."""
    surf = reward_surface(load_layout("env1"), (-1.6, 0.65), ExpDistanceReward(gamma=0.3), resolution=0.05)
    assert surf.values.shape == (121, 81)
    assert surf.at(-1.6, 0.65) == pytest.approx(0.0, abs=1e-12)
    assert surf.at(-0.6, 0.65) == pytest.approx(1 - math.exp(0.3))
    assert surf.at(-1.6, -2.35) == pytest.approx(1 - math.exp(0.9))
    assert surf.values.max() == surf.at(-1.6, 0.65)

    (cmd,) = surface_commands(surf, z_scale=1.0, z_offset=0.0)
    geom = umsgpack.unpackb(umsgpack.packb(cmd.lower()))["object"]["geometries"][0]
    xyz = f32(geom["data"]["attributes"]["position"]["array"]).reshape(-1, 3)
    for px, py in [(-1.6, 0.65), (-0.6, 0.65), (-1.6, -2.35), (2.0, 3.0)]:
        k = int(np.argmin(np.hypot(xyz[:, 0] - px, xyz[:, 1] - py)))
        assert xyz[k, :2] == pytest.approx([px, py], abs=1e-6)
        assert xyz[k, 2] == pytest.approx(surf.at(px, py), abs=1e-6)
    index = np.frombuffer(geom["data"]["index"]["array"].data, np.uint16)
    assert len(index) == 3 * 2 * 120 * 80                  # two triangles per grid cell


def test_reward_surface_with_the_map_term():
    """Fig. 6.4: one occupied cell at (0.05, 0.05) in an otherwise unknown map, so the geometric
    certainty is 0.9 and the term at distance c from the cell is −0.9·e^{−c} within 2 m."""
    layout = load_layout("env1")
    p = np.full((60, 40), 0.5)
    p[30, 20] = 0.9                                        # centre (−2 + 20.5·0.1, −3 + 30.5·0.1)
    rmap = RewardMap(layout.bounds, 0.1)
    rmap.refresh(p)
    target, gamma = (-1.6, 0.65), 0.3
    surf = reward_surface(layout, target, ExpDistanceReward(gamma=gamma), resolution=0.05,
                          map_term=MapTerm(), reward_map=rmap)

    def dense(x, y):
        return 1 - math.exp(gamma * math.hypot(x - target[0], y - target[1]))

    assert surf.at(0.05, 1.05) == pytest.approx(dense(0.05, 1.05) - 0.9 * math.exp(-1.0))
    assert surf.at(-1.9, -2.9) == pytest.approx(dense(-1.9, -2.9))          # 3.5 m away: out of range
    # facing the target from (−0.95, 0.05), the cell is behind the robot: out of its 180° view
    facing = reward_surface(layout, target, ExpDistanceReward(gamma=gamma), resolution=0.05,
                            map_term=MapTerm(), reward_map=rmap, heading="target")
    assert facing.at(-0.95, 0.05) == pytest.approx(dense(-0.95, 0.05))
    assert surf.at(-0.95, 0.05) == pytest.approx(dense(-0.95, 0.05) - 0.9 * math.exp(-1.0))


# -- PNG fallback ----------------------------------------------------------------------------

def test_png_fallback_is_the_topdown_scene_at_the_last_frame():
    layout = load_layout("env1")
    poses, ranges, angles = ellipse_episode(layout, 50)
    scene = Scene(layout).target((0.0, 0.2)).trajectory(poses[:, :2]).replay(poses, ranges, angles)
    img = scene.png()
    expected = topdown.draw_scene(layout, pose=poses[-1], rays=(ranges[-1], angles, 2.0), target=(0.0, 0.2),
                                  trajectory=poses[:, :2])
    assert np.array_equal(img, expected)
    tf = topdown.SceneTransform(layout.bounds)
    mid = poses[25]
    col, row = tf.ipx(mid[0], mid[1])
    assert tuple(img[row, col]) != topdown.ROBOT                  # the robot is not drawn mid-episode
    col, row = tf.ipx(*(poses[-1, :2] - 0.05 * np.array([math.cos(poses[-1, 2]), math.sin(poses[-1, 2])])))
    assert tuple(img[row, col]) == topdown.ROBOT


# -- headless Chromium ----------------------------------------------------------------------------

def chromium(binary, tmp_path, name, *args) -> subprocess.CompletedProcess:
    profile = tmp_path / f"profile-{name}"                 # a fresh profile for every run
    return subprocess.run([binary, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *args],
                          capture_output=True, timeout=90, stdin=subprocess.DEVNULL)


def screenshot(binary, tmp_path, name, url, size=(800, 600)) -> np.ndarray:
    out = tmp_path / f"{name}.png"
    run = chromium(binary, tmp_path, name, f"--screenshot={out}", f"--window-size={size[0]},{size[1]}",
                   "--virtual-time-budget=4000", url)
    assert out.is_file(), f"chromium wrote no screenshot: {run.stderr.decode(errors='replace')[-600:]}"
    img = cv2.imread(str(out), cv2.IMREAD_COLOR)
    img[:30] = 255                                         # blank meshcat's "Open Controls" bar
    return img


@pytest.mark.skipif(find_chromium() is None,
                    reason="headless Chromium not found (/usr/bin/chromium or chromium on PATH); "
                           "run .ci/install-chromium to install it")
def test_headless_chromium_renders_an_embedded_scene(tmp_path):
    binary = find_chromium()
    site = tmp_path / "site"
    scene = typical_replay()
    scene.write(site / "scenes" / "replay.html", static_dir=site / "_static" / "meshcat")
    p = np.full((60, 40), 0.05)
    p[:18, :12] = 0.95                                     # a dark block in the south-west corner
    Scene("env1", arena=False).grid(p).write(site / "scenes" / "grid.html", static_dir=site / "_static" / "meshcat")
    (site / "index.html").write_text("<!DOCTYPE html><html><body style='margin:0'>"
                                     + embed_html("scenes/replay.html", height=580) + "</body></html>")
    with serve(site) as base:
        dom = chromium(binary, tmp_path, "dom", "--dump-dom", "--virtual-time-budget=3000",
                       f"{base}/scenes/replay.html").stdout.decode(errors="replace")
        body = re.search(r"<body[^>]*>", dom)
        assert body is not None, dom[-600:]
        assert f'data-meshcat-commands="{len(scene.commands)}"' in body.group(0), body.group(0)
        assert "data-meshcat-error" not in body.group(0)
        shot = screenshot(binary, tmp_path, "embed", f"{base}/index.html")
        grid = screenshot(binary, tmp_path, "grid", f"{base}/scenes/grid.html", size=(400, 300))

    ink = np.any(shot < 235, axis=2)
    assert ink.mean() > 0.15, f"only {ink.mean():.1%} of the screenshot is drawn"
    assert len(np.unique(shot.reshape(-1, 3), axis=0)) > 100
    # the viewer looks north from the south: the south-west block lands in the lower left
    dark = np.argwhere(np.all(grid < 60, axis=2))
    assert len(dark) > 500
    row, col = dark.mean(axis=0)
    assert row > grid.shape[0] / 2 and col < grid.shape[1] / 2


# -- live viewer ----------------------------------------------------------------------------------

def test_live_viewer_binds_loopback_and_always_shuts_down():
    psutil = pytest.importorskip("psutil")
    import urllib.request

    from slamnav.viz.meshcat_live import LiveViewerUnavailable, live_viewer

    viewer = live_viewer(timeout=30)
    try:
        live = viewer.__enter__()
    except LiveViewerUnavailable as e:
        pytest.skip(f"the meshcat live server cannot start here: {e}")
    try:
        pid = live.pid
        assert live.url.startswith("http://127.0.0.1:") and live.zmq_url.startswith("tcp://127.0.0.1:")
        listening = [c.laddr for c in psutil.Process(pid).net_connections("inet") if c.status == psutil.CONN_LISTEN]
        assert len(listening) >= 2 and {a.ip for a in listening} == {"127.0.0.1"}, listening
        live.show(Scene("env1").target((0.0, 0.2)))        # every command is acknowledged
        with urllib.request.urlopen(live.url, timeout=10) as page:
            assert b"MeshCat" in page.read()
    finally:
        viewer.__exit__(None, None, None)
    assert not psutil.pid_exists(pid)

    with pytest.raises(RuntimeError, match="boom"):
        with live_viewer(timeout=30) as live:
            pid = live.pid
            raise RuntimeError("boom")
    assert not psutil.pid_exists(pid)


# -- imports -------------------------------------------------------------------------------------

def test_static_pages_need_neither_matplotlib_nor_the_meshcat_server(tmp_path):
    code = ("import sys, json\n"
            "import slamnav.viz.meshcat_scene as m\n"
            f"m.Scene('env1').target((0, 0.2)).write({str(tmp_path / 'p.html')!r})\n"
            "print(json.dumps({k: k in sys.modules for k in ('matplotlib', 'meshcat', 'zmq')}))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                         cwd=REPO, env={**os.environ, "PYTHONPATH": str(REPO)})
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout.strip().splitlines()[-1]) == {"matplotlib": False, "meshcat": False, "zmq": False}
    assert (tmp_path / "p.html").is_file()
