"""naodyn.viz: world placement of the displayed robot, the offline HTML recording (its bytes, and rendered by a real
headless Chromium with the network blocked), the meshcat server's lifecycle and the addresses it listens on, and
``naodyn view``.

Every test checks afterwards that no meshcat server or Chromium process it started is still running.
"""

from __future__ import annotations

import base64
import contextlib
import json
import os
import re
import shutil
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
import urllib.request
from functools import cache
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from PIL import Image

import naodyn
from naodyn import gait, viz
from naodyn.errors import (
    InvalidChoice,
    InvalidHost,
    MeshcatError,
    NaodynError,
    NonFiniteValue,
    OutOfRange,
    OutputNotWritable,
)
from naodyn.models import generation
from naodyn.sim.result import InvalidResultFile, Result
from naodyn.viz.server import check_host

CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None)
if CHROMIUM is None and os.environ.get("CI"):
    raise RuntimeError("CI must run the browser tests, but `chromium` is not installed: .ci/run installs it")
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None, reason="headless Chromium is not installed (no `chromium` on PATH): apt-get install -y chromium"
)
#: Screenshot size (px) and the two moments (virtual ms after loading) at which the animation is captured.
WIDTH, HEIGHT = 800, 600
MOMENTS_MS = (1500, 3500)
#: Process command lines the tests start (meshcat servers, Chromium and its helpers).
WATCHED = ("naodyn/viz/_meshcat_server.py", "meshcat.servers.zmqserver", "chromium", "chrome_crashpad")
#: What names a meshcat server among the WATCHED command lines.
SERVERS = ("naodyn/viz/_meshcat_server.py", "meshcat.servers.zmqserver")


# ----------------------------------------------------------------------------------------------------------------
# Walks and processes
# ----------------------------------------------------------------------------------------------------------------


@cache
def reference_walk(model: str = "thesis-legs") -> Result:
    """The Table 6.1 walk at 1 kHz as a Result that tracks its references exactly (q = q_ref); the ZMP at the support
    ankle on the sole plane, torques and wrenches zero (the viewer draws none of them)."""
    return Result.from_references(gait.references(gait.TABLE_6_1, dt=1e-3, model=model))


def _processes() -> dict[int, str]:
    """pid → command line of every running (not zombie) process whose command line names a WATCHED program."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmd = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode("utf-8", "replace")
        except OSError:
            continue
        if any(w in cmd for w in WATCHED) and _alive(int(entry.name)):
            found[int(entry.name)] = cmd.strip()
    return found


def _alive(pid: int) -> bool:
    """Is the process running (a zombie, reaped or not, is not)?"""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] not in ("Z", "X")


@pytest.fixture(autouse=True)
def no_leftover_processes():
    """Fail a test that leaves a meshcat server or Chromium running; kill what it left (by pid, only new ones)."""
    if not Path("/proc").is_dir():
        pytest.skip("the leftover-process check reads /proc (Linux)")
    before = set(_processes())
    yield
    deadline = time.monotonic() + 5.0
    left = {p: c for p, c in _processes().items() if p not in before}
    while left and time.monotonic() < deadline:
        time.sleep(0.1)
        left = {p: c for p, c in _processes().items() if p not in before and _alive(p)}
    for pid in left:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    assert not left, f"processes left running by the test: {left}"


# ----------------------------------------------------------------------------------------------------------------
# World placement
# ----------------------------------------------------------------------------------------------------------------


def _chain_world(result: Result, i: int) -> dict[str, pin.SE3]:
    """Operational frames of row i from the chain model's FK, its base translated to the row's support ankle."""
    side = str(result.support[i])
    robot = _chain(result.model, side)
    pin.framesForwardKinematics(robot.model, robot.data, result.q[i])
    frames = {
        n: robot.data.oMf[robot.model.getFrameId(n)].copy()
        for n in ("support_ankle", "free_ankle", "support_sole", "free_sole", "pelvis")
    }
    shift = pin.SE3(np.eye(3), result.support_ankle[i] - frames["support_ankle"].translation)
    return {n: shift * f for n, f in frames.items()}


@cache
def _chain(model: str, side: str):
    return naodyn.load(model, side)


@cache
def _pelvis_in_torso(side: str) -> pin.SE3:
    """The chain's pelvis point P in NAO's torso frame (both rigid on the torso), from the zero pose."""
    robot = _chain("thesis-legs", side)
    pin.framesForwardKinematics(robot.model, robot.data, np.zeros(12))
    return generation.nao_rest_poses()["torso"].inverse() * robot.data.oMf[robot.model.getFrameId("pelvis")]


def _displayed(result: Result, rows: np.ndarray) -> list[dict[str, pin.SE3]]:
    """World frames of the displayed nao-h25 model at the configurations viz computes for the rows."""
    robot = naodyn.load("nao-h25", coupled=False)
    m, d = robot.model, robot.data
    out = []
    for q in viz.configurations(result, rows):
        pin.framesForwardKinematics(m, d, q)
        out.append({n: d.oMf[m.getFrameId(n)].copy() for n in ("torso", "l_ankle", "r_ankle", "l_sole", "r_sole")})
    return out


@pytest.mark.parametrize("model", ["thesis-legs", "nao-h25-legs"])
def test_displayed_robot_equals_the_chain_fk_placed_at_the_support_ankle(model):
    walk = reference_walk(model)
    rows = np.arange(0, len(walk), 7)
    for i, shown in zip(rows, _displayed(walk, rows)):
        chain = _chain_world(walk, i)
        support = "r" if walk.support[i] == "right" else "l"
        free = "l" if support == "r" else "r"
        pairs = [
            (chain["support_ankle"], shown[f"{support}_ankle"]),
            (chain["free_ankle"], shown[f"{free}_ankle"]),
            (chain["support_sole"], shown[f"{support}_sole"]),
            (chain["free_sole"], shown[f"{free}_sole"]),
            (chain["pelvis"], shown["torso"] * _pelvis_in_torso(str(walk.support[i]))),
        ]
        for expected, got in pairs:
            assert np.allclose(got.homogeneous, expected.homogeneous, atol=1e-9), (i, expected, got)
        # the chain FK of the references reproduces the reference pelvis and free foot in the world (IK tolerance)
        assert np.allclose(chain["pelvis"].translation, walk.pelvis_ref[i], atol=1e-6)
        assert np.allclose(chain["free_ankle"].translation, walk.foot_ref[i], atol=1e-6)


def test_feet_and_pelvis_are_continuous_across_support_switches_and_the_robot_walks_forward():
    walk = reference_walk()
    shown = _displayed(walk, np.arange(len(walk)))
    names = ("torso", "l_ankle", "r_ankle")
    motion = {n: np.linalg.norm(np.diff([s[n].translation for s in shown], axis=0), axis=1) for n in names}
    switches = np.flatnonzero(np.diff(walk.step)) + 1
    assert len(switches) == 4
    ordinary = np.setdiff1d(np.arange(len(walk) - 1), switches - 1)
    for n in names:
        # a switch moves no frame more than an ordinary 1 ms sample does (no jump back to the origin)
        assert motion[n][switches - 1].max() <= motion[n][ordinary].max() + 1e-9, n
    for i in switches:
        new_support = "r" if walk.support[i] == "right" else "l"
        landed, stays = shown[i - 1][f"{new_support}_ankle"], shown[i][f"{new_support}_ankle"]
        assert np.allclose(stays.homogeneous, landed.homogeneous, atol=1e-6)  # the new support foot stays put
        assert np.allclose(stays.translation, walk.support_ankle[i], atol=1e-12)
    assert shown[-1]["torso"].translation[0] - shown[0]["torso"].translation[0] > 0.1


def test_frame_rows_subsample_the_1khz_walk_at_30_fps():
    walk = reference_walk()
    rows = viz.frame_rows(walk.t, 30.0)
    assert len(rows) == 151 and rows[0] == 0 and rows[-1] == len(walk) - 1
    assert np.allclose(walk.t[rows], np.arange(151) / 30.0, atol=walk.dt / 2)
    assert list(viz.frame_rows(np.array([0.0]), 30.0)) == [0]


# ----------------------------------------------------------------------------------------------------------------
# The recording's bytes
# ----------------------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return viz.record_html(reference_walk(), tmp_path_factory.mktemp("viz") / "walk.html")


#: A reference to a remote resource in HTML, CSS or JavaScript (absolute or protocol-relative URL).
REMOTE = re.compile(
    rb"""(?:\b(?:src|href|action|poster|data)\s*=\s*["']?|\b(?:fetch|import|importScripts|open)\s*\(\s*["'`]|"""
    rb"""url\(\s*["']?|@import\s+["']?|\bfrom\s+["'`])\s*(?:https?:)?//""",
    re.IGNORECASE,
)


def _http_strings(html: bytes) -> set[bytes]:
    return set(re.findall(rb"https?://[^\s\"'<>)`]*", html))


def test_the_byte_checks_catch_remote_references():
    page = (
        b'<img src="https://cdn.example.com/x.png">'
        b'<script>fetch("http://a.example/y"); import("//b.example/z")</script>'
    )
    assert len(REMOTE.findall(page)) == 3
    assert _http_strings(page) == {b"https://cdn.example.com/x.png", b"http://a.example/y"}


def test_recording_makes_no_network_reference(recording):
    html = recording.read_bytes()
    assert REMOTE.findall(html) == []
    assert _http_strings(html) == {b"http://www.w3.org/1999/xhtml"}  # an XML namespace name, never fetched
    assert re.search(rb"<(?:script|link|img|iframe)[^>]*\b(?:src|href)\s*=", html) is None  # nothing loaded by tag
    assert html.count(b'fetch("data:application/octet-binary;base64,') > 30


def _commands(html: bytes) -> list[dict]:
    """The meshcat scene commands embedded in a static HTML file."""
    blobs = re.findall(rb'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)', html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def test_recording_holds_a_looping_30_fps_animation_of_the_whole_walk_with_playback_controls(recording):
    html = recording.read_bytes()
    commands = _commands(html)
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    assert animation["options"] == {"play": True, "repetitions": viz.REPETITIONS} and viz.REPETITIONS >= 1000
    clips = {a["path"]: a["clip"] for a in animation["animations"]}
    visuals = [p for p in clips if "/naodyn/robot/visuals/" in p]
    assert len(visuals) == len(naodyn.load("nao-h25", coupled=False).visual_model.geometryObjects)
    for path in visuals + ["/meshcat/naodyn/overlays/zmp"]:
        clip = clips[path]
        assert clip["fps"] == 30
        times = [k["time"] for k in clip["tracks"][0]["keys"]]
        assert times == list(range(151))  # frames 0 … 150: 0 … 5 s of the walk
    polygon = clips["/meshcat/naodyn/overlays/support_polygon"]["tracks"][0]["keys"]
    assert len(polygon) == 151 + 2 * 4  # every frame, and a sharp change at each of the four switches
    objects = {c["path"] for c in commands if c["type"] == "set_object"}
    for overlay in (
        "pelvis_ref",
        "foot_ref/0",
        "zmp_trace/4",
        "zmp",
        "support_polygon/plate",
        "support_polygon/outline",
    ):
        assert f"/meshcat/naodyn/overlays/{overlay}" in objects
    # meshcat's animation panel (play / pause / reset, time scrubber, speed, recording) is in the inlined viewer
    for control in (b'"Animations"', b'"timeScale"', b"play", b"pause", b"reset"):
        assert control in html


def test_default_walk_recording_is_under_20_mb(recording):
    assert recording.stat().st_size <= 20e6


# ----------------------------------------------------------------------------------------------------------------
# Rendered by a real browser, offline
# ----------------------------------------------------------------------------------------------------------------

_CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-crash-reporter",
    f"--window-size={WIDTH},{HEIGHT}",
    # the network is blocked: no name resolves, and every connection goes to a closed local port
    "--host-resolver-rules=MAP * ~NOTFOUND",
    "--proxy-server=127.0.0.1:9",
)


def _start_chromium(page: Path, budget_ms: int, out: Path) -> tuple[subprocess.Popen, Path, Path]:
    netlog = out.with_suffix(".netlog.json")
    args = [
        CHROMIUM,
        *_CHROMIUM_FLAGS,
        f"--user-data-dir={out.with_suffix('.profile')}",
        f"--log-net-log={netlog}",
        f"--virtual-time-budget={budget_ms}",
        f"--screenshot={out}",
        page.resolve().as_uri(),
    ]
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    return proc, out, netlog


def _finish_chromium(proc: subprocess.Popen, out: Path) -> None:
    """Wait for a screenshot run; whatever happens, kill the process group it started (its own session)."""
    try:
        _, err = proc.communicate(timeout=120)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait()
    assert out.exists(), err.decode("utf-8", "replace")[-2000:]


def _page_requests(netlog: Path) -> list[str]:
    """URLs the page itself requested from the network stack (requests keyed to the file:// page, not Chromium's
    own background services); file:// and data: URLs never reach the network stack."""
    log = json.loads(netlog.read_text())
    start_job = log["constants"]["logEventTypes"]["URL_REQUEST_START_JOB"]
    return [
        e["params"]["url"]
        for e in log["events"]
        if e["type"] == start_job and "file://" in e.get("params", {}).get("network_isolation_key", "")
    ]


@pytest.fixture(scope="module")
def screenshots(recording: Path) -> list[tuple[np.ndarray, Path]]:
    """The recording in headless Chromium, network blocked: (RGB image, net log) at each of MOMENTS_MS. One Chromium
    at a time: with two at once beside the suite's other pytest worker (2 cores, load about 4), the legs' pixels of
    the two moments once differed by 18 % instead of the > 30 % they differ by on an idle machine."""
    runs = []
    for ms in MOMENTS_MS:
        runs.append(_start_chromium(recording, ms, recording.with_name(f"walk_{ms}.png")))
        _finish_chromium(runs[-1][0], runs[-1][1])
    return [(np.asarray(Image.open(out).convert("RGB")).astype(int), netlog) for _, out, netlog in runs]


def _leg_masks(image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pixels of the right leg's blue (0.16, 0.38, 0.85) and the left leg's orange (0.95, 0.52, 0.10), shaded."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    blue = (b > r + 70) & (b > g + 40)
    orange = (r > g + 40) & (g > b + 30) & (r > 120)
    return blue, orange


def _project(points: np.ndarray, view: viz.CameraView) -> np.ndarray:
    """Pixel coordinates (column, row) of world points through meshcat's perspective camera (75° vertical fov)."""
    forward = (view.target - view.position) / np.linalg.norm(view.target - view.position)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    d = points - view.position
    depth = d @ forward
    f = 1.0 / np.tan(np.radians(viz.CAMERA_FOV_DEG) / 2)
    x = f * (d @ right) / depth / (WIDTH / HEIGHT)
    y = f * (d @ up) / depth
    return np.stack([(x + 1) / 2 * WIDTH, (1 - y) / 2 * HEIGHT], axis=1)


def _robot_region(walk: Result) -> tuple[np.ndarray, np.ndarray]:
    """Image box (min, max pixel) in which the camera sees the legs over the whole walk, plus 5 px: the projected
    corners of every leg visual's bounding box at every frame of the recording."""
    robot = naodyn.load("nao-h25", coupled=False)
    m, d, gm, gd = robot.model, robot.data, robot.visual_model, robot.visual_data
    legs = [g for g in gm.geometryObjects if m.frames[g.parentFrame].name[1:] in ("Thigh", "Tibia", "_ankle")]
    corners = []
    for g in legs:
        g.geometry.computeLocalAABB()
        box = g.geometry.aabb_local
        lo, hi = np.array(box.min_), np.array(box.max_)
        corners.append(
            np.array([[(lo, hi)[i][0], (lo, hi)[j][1], (lo, hi)[k][2]] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
        )
    points = []
    for q in viz.configurations(walk, viz.frame_rows(walk.t, viz.FPS)):
        pin.updateGeometryPlacements(m, d, gm, gd, q)
        for g, c in zip(legs, corners):
            placement = gd.oMg[gm.getGeometryId(g.name)]
            points.extend(c @ placement.rotation.T + placement.translation)
    pixels = _project(np.array(points), viz.camera_view(walk))
    return pixels.min(axis=0) - 5, pixels.max(axis=0) + 5


@needs_chromium
def test_chromium_draws_the_robot_in_its_colours_where_the_camera_sees_it(screenshots):
    lo, hi = _robot_region(reference_walk())
    assert 0 <= lo[0] < hi[0] <= WIDTH and 0 <= lo[1] < hi[1] <= HEIGHT  # the whole walk is in view
    for image, _ in screenshots:
        assert image.std() > 20  # not blank, not uniform
        for mask in _leg_masks(image):
            rows, cols = np.nonzero(mask)
            assert len(rows) > 400  # both legs drawn, a few thousand pixels each at 800 × 600
            inside = (cols >= lo[0]) & (cols <= hi[0]) & (rows >= lo[1]) & (rows <= hi[1])
            assert inside.mean() > 0.98
        # meshcat's controls bar ("Open Controls", top right) is drawn
        assert image[2:18, WIDTH - 200 : WIDTH - 10].mean() < 60


@needs_chromium
def test_the_robot_moves_between_the_two_moments(screenshots):
    (first, _), (second, _) = screenshots
    for a, b in zip(_leg_masks(first), _leg_masks(second)):
        changed = (a ^ b).sum() / max((a | b).sum(), 1)
        assert changed > 0.3
    blue_a, blue_b = (np.nonzero(_leg_masks(img)[0])[1].mean() for img, _ in screenshots)
    assert abs(blue_b - blue_a) > 5  # px: the right leg has advanced across the image


@needs_chromium
def test_the_page_makes_no_network_request(screenshots):
    for _, netlog in screenshots:
        assert _page_requests(netlog) == []


@needs_chromium
def test_the_net_log_check_sees_requests_a_page_makes(tmp_path):
    page = tmp_path / "remote.html"
    page.write_text(
        '<img src="https://cdn.example.com/x.png"><script src="http://cdn.example.org/a.js"></script>'
        '<script>fetch("https://api.example.net/y").catch(() => 0)</script>'
    )
    proc, out, netlog = _start_chromium(page, 500, tmp_path / "remote.png")
    _finish_chromium(proc, out)
    assert set(_page_requests(netlog)) == {
        "https://cdn.example.com/x.png",
        "http://cdn.example.org/a.js",
        "https://api.example.net/y",
    }


# ----------------------------------------------------------------------------------------------------------------
# The meshcat server: never left behind
# ----------------------------------------------------------------------------------------------------------------


def test_session_stops_its_server_on_an_exception():
    with pytest.raises(RuntimeError, match="boom"), viz.MeshcatSession() as session:
        pid = session.pid
        assert _alive(pid)
        raise RuntimeError("boom")
    assert not _alive(pid)


def test_recording_stops_its_server_when_interrupted(monkeypatch, tmp_path):
    started = []
    real = viz.MeshcatSession.__init__

    def spy(self, *args, **kwargs):
        real(self, *args, **kwargs)
        started.append(self.pid)

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(viz.MeshcatSession, "__init__", spy)
    monkeypatch.setattr("naodyn.viz.recording.build_scene", interrupted)  # where record_html looks it up
    with pytest.raises(KeyboardInterrupt):
        viz.record_html(reference_walk(), tmp_path / "never.html")
    assert len(started) == 1 and not _alive(started[0])
    assert not (tmp_path / "never.html").exists()


_VIEW = "import sys\nfrom naodyn import cli\nsys.exit(cli.main(sys.argv[1:]))\n"


@pytest.fixture(scope="module")
def saved_walk(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return reference_walk().save(tmp_path_factory.mktemp("walk") / "walk.npz")


def _children(pid: int) -> list[int]:
    kids = []
    for p in _processes():
        try:
            status = Path(f"/proc/{p}/status").read_text()
        except OSError:
            continue
        if re.search(rf"^PPid:\s+{pid}$", status, re.MULTILINE):
            kids.append(p)
    return kids


def _start_live_view(saved_walk: Path) -> tuple[subprocess.Popen, str, int]:
    """``naodyn view WALK`` in a subprocess; returns it, the URL it printed, and its meshcat server's pid."""
    proc = subprocess.Popen(
        [sys.executable, "-c", _VIEW, "view", str(saved_walk)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(iter(proc.stdout.readline, "")), daemon=True)
    reader.start()
    deadline = time.monotonic() + 60
    while not any("Ctrl-C" in line for line in lines) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    url = next((line.split(": ", 1)[1].strip() for line in lines if line.startswith("meshcat viewer of")), None)
    assert url is not None, (lines, proc.poll())
    (server,) = [p for p in _children(proc.pid) if any(s in _processes()[p] for s in SERVERS)]
    return proc, url, server


@pytest.mark.parametrize(
    "how,code", [(signal.SIGINT, 0), (signal.SIGTERM, 128 + signal.SIGTERM), (signal.SIGKILL, -signal.SIGKILL)]
)
def test_live_view_serves_the_viewer_and_leaves_no_server_behind(saved_walk, how, code):
    proc, url, server = _start_live_view(saved_walk)
    try:
        assert url.startswith("http://127.0.0.1:")
        listening = _listening(server)
        assert ("127.0.0.1", int(url.split(":")[2].split("/")[0])) in listening
        assert all(host == "127.0.0.1" for host, _ in listening), listening
        with urllib.request.urlopen(url, timeout=10) as page:
            assert b"MeshCat" in page.read()
        os.kill(proc.pid, how)
        assert proc.wait(timeout=30) == code
        deadline = time.monotonic() + 5
        while _alive(server) and time.monotonic() < deadline:  # SIGKILL: the server gets SIGTERM as its parent dies
            time.sleep(0.05)
        assert not _alive(server)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait()


def _listening(pid: int) -> set[tuple[str, int]]:
    """(address, port) of every TCP socket in LISTEN state that process ``pid`` holds, read from /proc (Linux): the
    inodes of its ``socket:[...]`` fds, looked up in its network namespace's ``net/tcp`` and ``net/tcp6`` tables."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        with contextlib.suppress(OSError):
            link = os.readlink(fd)
            if link.startswith("socket:["):
                inodes.add(link[len("socket:[") : -1])
    found = set()
    for table, family in (("tcp", socket.AF_INET), ("tcp6", socket.AF_INET6)):
        path = Path(f"/proc/{pid}/net/{table}")
        if not path.exists():  # no IPv6 in this kernel
            continue
        for line in path.read_text().splitlines()[1:]:
            fields = line.split()
            local, state, inode = fields[1], fields[3], fields[9]
            if state != "0A" or inode not in inodes:  # 0A: TCP_LISTEN
                continue
            hex_address, hex_port = local.split(":")
            # the kernel prints the address as 32-bit words in host byte order
            words = [int(hex_address[i : i + 8], 16) for i in range(0, len(hex_address), 8)]
            address = socket.inet_ntop(family, struct.pack(f"={len(words)}I", *words))
            found.add((address, int(hex_port, 16)))
    return found


def _ports(session: viz.MeshcatSession) -> tuple[int, int]:
    """The web server's and the ZMQ socket's port of a session, from the URLs the server printed."""
    web = int(session.url.rsplit(":", 1)[1].split("/")[0])
    zmq = int(session.visualizer.window.zmq_url.rsplit(":", 1)[1])
    return web, zmq


def test_the_socket_table_reader_sees_a_listening_socket_and_its_address():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as everywhere:
        everywhere.bind(("0.0.0.0", 0))
        everywhere.listen()
        port = everywhere.getsockname()[1]
        assert ("0.0.0.0", port) in _listening(os.getpid())
    assert ("0.0.0.0", port) not in _listening(os.getpid())


def test_every_socket_of_the_server_listens_on_loopback_only():
    with viz.MeshcatSession() as session:
        listening = _listening(session.pid)
        web, zmq = _ports(session)
        assert session.host == "127.0.0.1" and session.url == f"http://127.0.0.1:{web}/static/"
        # the web server (page and WebSocket) and the ZMQ socket, nothing else, and no wildcard (0.0.0.0 or ::)
        assert listening == {("127.0.0.1", web), ("127.0.0.1", zmq)}, listening
        with urllib.request.urlopen(session.url, timeout=10) as page:
            assert b"MeshCat" in page.read()


def _has_ipv6_loopback() -> bool:
    try:
        with socket.socket(socket.AF_INET6, socket.SOCK_STREAM) as probe:
            probe.bind(("::1", 0))
    except OSError:
        return False
    return True


@pytest.mark.skipif(not _has_ipv6_loopback(), reason="this machine has no IPv6 loopback (::1)")
def test_host_moves_the_web_server_and_the_zmq_socket_stays_on_loopback():
    with viz.MeshcatSession(host="::1") as session:
        web, zmq = _ports(session)
        assert session.url == f"http://[::1]:{web}/static/"
        assert _listening(session.pid) == {("::1", web), ("127.0.0.1", zmq)}
        with urllib.request.urlopen(session.url, timeout=10) as page:
            assert b"MeshCat" in page.read()


@pytest.mark.parametrize(
    "host,address",
    [
        ("127.0.0.1", "127.0.0.1"),
        ("localhost", "127.0.0.1"),
        ("LocalHost", "127.0.0.1"),
        ("::1", "::1"),
        ("0:0:0:0:0:0:0:1", "::1"),
        ("0.0.0.0", "0.0.0.0"),
        ("192.168.1.20", "192.168.1.20"),
    ],
)
def test_check_host_accepts_ip_literals_and_localhost(host, address):
    assert check_host(host) == address


@pytest.mark.parametrize("host", ["example.com", "", "300.1.2.3", "127.0.0.1:7000", "[::1]", "fe80::1%eth0", 7000])
def test_check_host_refuses_names_and_malformed_addresses(host):
    with pytest.raises(InvalidHost, match=r"is not an IP address or 'localhost'; valid: an IPv4 or IPv6 literal"):
        check_host(host)
    with pytest.raises(InvalidHost):  # before any server process starts (the leftover check would see it)
        viz.MeshcatSession(host=host)


def test_an_address_of_another_machine_is_a_one_line_meshcat_error():
    # 192.0.2.1 (TEST-NET-1, RFC 5737) is assigned to no interface of this machine
    expected = r"^the meshcat server did not start: cannot listen on 192\.0\.2\.1: "
    with pytest.raises(MeshcatError, match=expected) as exc:
        viz.MeshcatSession(host="192.0.2.1")
    assert "\n" not in str(exc.value)


def test_view_warns_when_the_viewer_is_not_on_loopback(saved_walk, monkeypatch, capsys):
    """--host 0.0.0.0 reaches show() and prints the risk (show is replaced: the test exposes nothing)."""
    calls = []

    @contextlib.contextmanager
    def fake_show(result, fps, host):
        calls.append(host)
        yield type("Session", (), {"url": f"http://{host}:7000/static/"})()

    def interrupted(seconds):
        raise KeyboardInterrupt

    monkeypatch.setattr(viz, "show", fake_show)
    monkeypatch.setattr(time, "sleep", interrupted)
    assert _view(["view", str(saved_walk), "--host", "0.0.0.0"]) == 0
    out, err = capsys.readouterr()
    assert calls == ["0.0.0.0"] and "meshcat viewer of" in out
    assert err.startswith("naodyn: warning: the viewer listens on 0.0.0.0; meshcat has no authentication")
    assert err.count("\n") == 1
    assert _view(["view", str(saved_walk), "--host", "127.0.0.1"]) == 0
    assert calls[-1] == "127.0.0.1" and capsys.readouterr().err == ""


def test_view_help_documents_host_and_its_risk(capsys):
    with pytest.raises(SystemExit):
        _view(["view", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--host ADDRESS" in text and "default 127.0.0.1" in text and "no authentication" in text


# ----------------------------------------------------------------------------------------------------------------
# naodyn view --html, notebooks, bad input
# ----------------------------------------------------------------------------------------------------------------


def _view(argv: list[str]) -> int:
    from naodyn import cli

    return cli.main(argv)


def test_view_html_writes_the_recording(saved_walk, tmp_path, capsys):
    out = tmp_path / "sub" / "walk.html"
    assert _view(["view", str(saved_walk), "--html", str(out), "--fps", "10"]) == 0
    assert capsys.readouterr().out.startswith(f"wrote {out} (")
    (animation,) = [c for c in _commands(out.read_bytes()) if c["type"] == "set_animation"]
    assert animation["animations"][0]["clip"]["fps"] == 10


def test_show_inline_embeds_the_offline_recording():
    cell = viz.show_inline(reference_walk(), fps=5, height=300)
    assert cell.data.startswith('<div style="height: 300px;') and "<iframe srcdoc=" in cell.data
    assert REMOTE.findall(cell.data.encode()) == []


@pytest.mark.parametrize(
    "argv,error,message",
    [
        (["view", "missing.npz"], InvalidResultFile, "missing.npz: not a readable .npz file"),
        (["view", "WALK", "--html", "x.html", "--fps", "0"], OutOfRange, "fps = 0.0 is out of range; valid: (0, 1000]"),
        (["view", "WALK", "--fps", "2000"], OutOfRange, "fps = 2000.0 is out of range"),
        (["view", "WALK", "--host", "example.com"], InvalidHost, "viewer host 'example.com' is not an IP address"),
        (["view", "WALK", "--host", "1.2.3"], InvalidHost, "viewer host '1.2.3' is not an IP address"),
        (["view", "WALK", "--html", "x.html", "--host", "nope"], InvalidHost, "viewer host 'nope' is not an IP"),
        (["view", "WALK", "--host", "192.0.2.1"], MeshcatError, "did not start: cannot listen on 192.0.2.1: "),
    ],
)
def test_view_bad_input_prints_one_line_and_exits_2(saved_walk, argv, error, message, capsys):
    argv = [str(saved_walk) if a == "WALK" else a for a in argv]
    assert issubclass(error, NaodynError)
    assert _view(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("naodyn: error: ") and err.count("\n") == 1 and message in err


def test_bad_results_and_paths_are_refused(tmp_path):
    walk = reference_walk()
    with pytest.raises(InvalidChoice, match="unknown result type 'dict'"):
        viz.record_html({}, tmp_path / "x.html")
    q = walk.q.copy()
    q[3, 2] = np.nan
    bad = Result(**{**{f: getattr(walk, f) for f in walk.__dataclass_fields__}, "q": q})
    with pytest.raises(NonFiniteValue, match=r"result.q\[3\]\[2\] = nan is not finite"):
        viz.configurations(bad)
    with pytest.raises(OutOfRange, match="repetitions = 0"):
        viz.recording_html(walk, repetitions=0)
    with pytest.raises(OutputNotWritable, match="cannot write the recording to"):
        viz.record_html(walk, tmp_path)  # a folder
