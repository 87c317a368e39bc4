"""Meshcat views of a walk: a live viewer, and headless recordings as one standalone, offline HTML file.

What is drawn (world frame M of the walk, x forward, y left, z up; see :mod:`naodyn.io.result`):

* **the robot** — one ``nao-h25`` model (free-flyer at the torso, the 12 leg joints independent) with the URDF's
  primitive geometry, shown by Pinocchio's ``MeshcatVisualizer``. Its joint values are the NAOqi angles of each
  row, ``joint_map(support).to_naoqi(q)``; its torso is placed so that the support ankle sits at the row's
  ``support_ankle``, world-aligned (the chain's fixed base, foot flat). The support foot therefore stays where it
  landed and the robot walks forward across every support switch, with no jump (:func:`configurations`). NAO's
  own colours: right leg blue, left leg orange, body light grey, joints dark grey; the sole plates are drawn
  translucent so that the overlays on the floor show through them.
* **overlays** — the reference path of the pelvis point P (purple line), the reference path of the free ankle
  (magenta, one line per step), the ZMP trace on the sole plane (red, one line per step) with the current ZMP
  (red dot), and the current support polygon (the support sole rectangle, green), which moves to the new support
  foot at each switch.
* **floor and camera** — meshcat's grid lies on the sole plane; the camera looks at the centre of the walk from
  the front right, above, far enough that the whole walk is in view (:func:`camera_view`).

Recordings sub-sample the result at :data:`FPS` frames per second (30 by default) into meshcat's animation, which
loops (:data:`REPETITIONS`) with meshcat's playback controls; ``static_html()`` inlines meshcat's JavaScript and
every scene command (base64 ``data:`` URLs), so the file makes no network request at all.

Every function here runs its own meshcat server subprocess inside a :class:`MeshcatSession`, which terminates it
on every way out: normal return, exception, KeyboardInterrupt, SIGTERM (turned into ``SystemExit`` while a session
is open in the main thread), interpreter exit, and, on Linux, the death of the Python process itself.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import ctypes
import io
import math
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

import meshcat
import meshcat.animation
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
import zmq
from pinocchio.visualize import MeshcatVisualizer

from naodyn import validation
from naodyn.errors import InvalidChoice, InvalidShape, MeshcatError, NonFiniteValue, OutOfRange, OutputNotWritable
from naodyn.io.result import Result
from naodyn.models import joint_map, load, nao_h25
from naodyn.sim import contact

#: Default frame rate of recordings (frames per second); a 1 kHz result is sub-sampled to every 33rd-34th row.
FPS = 30.0
#: How often a recording loops before it stops (meshcat's default of 1 would play once).
REPETITIONS = 100_000
#: Vertical field of view of meshcat's default camera (deg); the camera distance is chosen for it.
CAMERA_FOV_DEG = 75.0
#: Unit vector from the view target towards the camera, world M: in front of the robot, to its right, above.
CAMERA_DIRECTION = np.array([0.5, -1.0, 0.75]) / np.linalg.norm([0.5, -1.0, 0.75])
#: Seconds to wait for the meshcat server to start and to answer each request.
SERVER_TIMEOUT = 60.0

#: meshcat paths (under ``/meshcat``) of the robot's geometry and of the overlays; ``naodyn`` holds the whole scene.
ROBOT_NODE = "naodyn/robot"
OVERLAY_NODE = "naodyn/overlays"

_COLORS = {
    "pelvis_ref": 0x7B3294,
    "foot_ref": 0xD01C8B,
    "zmp": 0xE41A1C,
    "support_polygon": 0x1A9850,
    "floor": 0xD9D9D6,
    "floor_grid": 0x8C8C8C,
}
#: Spacing (m) of the floor grid, and the floor's margin (m) around the walk.
FLOOR_GRID = 0.05
_FLOOR_MARGIN = 0.05
#: Background gradient, top and bottom (RGB in [0, 1]): neutral grey, so that no scene colour is confused with it.
BACKGROUND = ((0.97, 0.97, 0.97), (0.80, 0.80, 0.81))
#: Opacity of the sole plates, so that the support polygon and the ZMP underneath stay visible.
SOLE_OPACITY = 0.45
#: Overlay samples per second of the static lines (the 1 kHz result is thinned to this rate).
_LINE_RATE = 200.0
#: Height (m) of the floor overlays above the sole plane, against z-fighting with the grid.
_FLOOR_LIFT = 0.002

_SUPPORT_ANKLE_FRAME = {"right": "r_ankle", "left": "l_ankle"}


# ----------------------------------------------------------------------------------------------------------------
# The meshcat server
# ----------------------------------------------------------------------------------------------------------------


def _die_with_parent() -> None:
    """In the server child (Linux): get SIGTERM when the Python process that started it dies, whatever killed it."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG = 1


def _start_server(timeout: float) -> tuple[subprocess.Popen[bytes], str, str]:
    """Start ``python -m meshcat.servers.zmqserver`` as meshcat does, but keep its process handle from the start.

    Returns the process, the ZMQ URL and the web URL it prints. meshcat's own starter registers the kill only at
    ``atexit`` after the server has answered, so an interrupt during start-up would orphan the server.
    """
    proc = subprocess.Popen(
        [sys.executable, "-u", "-m", "meshcat.servers.zmqserver"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,  # it logs every browser connection there; an unread pipe would fill and stall it
        start_new_session=True,  # Ctrl-C in a terminal reaches Python, which then stops the server itself
        # only prctl(2) runs between fork and exec: safe with threads, unlike arbitrary Python code
        preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None,  # noqa: PLW1509
    )
    try:
        zmq_url, web_url = _read_urls(proc, timeout)
    except BaseException:
        _stop(proc)
        raise
    return proc, zmq_url, web_url


def _read_urls(proc: subprocess.Popen[bytes], timeout: float) -> tuple[str, str]:
    """The two URLs the server prints on start-up (``zmq_url=...`` then ``web_url=...``); the reader thread then keeps
    draining the server's stdout, so a long live session can never block on a full pipe."""
    result: dict[str, str] = {}
    found = threading.Event()

    def read() -> None:
        for raw in iter(proc.stdout.readline, b""):  # type: ignore[union-attr]
            line = raw.decode("utf-8", "replace").strip()
            if line.startswith("zmq_url="):
                result["zmq"] = line.split("=", 1)[1]
            elif line.startswith("web_url="):
                result["web"] = line.split("=", 1)[1]
                found.set()
        found.set()  # end of output: the server exited

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    found.wait(timeout)
    if "web" not in result:
        detail = (
            f"did not start within {timeout:.0f} s" if proc.poll() is None else f"exited with code {proc.returncode}"
        )
        raise MeshcatError(f"the meshcat server {detail}")
    return result["zmq"], result["web"]


def _stop(proc: subprocess.Popen[bytes]) -> None:
    """Kill the server process and reap it; close its pipes."""
    if proc.poll() is None:
        proc.kill()
    proc.wait()
    for pipe in (proc.stdout, proc.stderr):
        if pipe is not None:
            pipe.close()


class MeshcatSession:
    """A meshcat server subprocess owned by naodyn and a ``meshcat.Visualizer`` connected to it.

    Use it as a context manager or call :meth:`close`; the server is also stopped at interpreter exit and, on
    Linux, when the Python process dies of a signal (precisely: when the thread that opened the session ends, so
    open a long-lived session from the main thread). While a session is open in the main thread, SIGTERM raises
    ``SystemExit`` (if no other handler was installed), so ``finally`` blocks run and the server is stopped.
    """

    def __init__(self, timeout: float = SERVER_TIMEOUT):
        self._proc, zmq_url, self.url = _start_server(timeout)
        self._previous_sigterm: object = None
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL; callers decide what to print
                self.visualizer = meshcat.Visualizer(zmq_url=zmq_url)
            self.visualizer.window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(timeout * 1000))
            self._catch_sigterm()
        except BaseException:
            self.close()
            raise
        atexit.register(self.close)

    @property
    def pid(self) -> int:
        """Process id of the meshcat server."""
        return self._proc.pid

    def _catch_sigterm(self) -> None:
        if threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGTERM) == signal.SIG_DFL:
            self._previous_sigterm = signal.signal(signal.SIGTERM, _exit_on_sigterm)

    def close(self) -> None:
        """Disconnect and terminate the server (idempotent)."""
        visualizer = getattr(self, "visualizer", None)
        if visualizer is not None:
            visualizer.window.zmq_socket.close(linger=0)
            self.visualizer = None
        if self._previous_sigterm is not None:
            if threading.current_thread() is threading.main_thread():
                signal.signal(signal.SIGTERM, self._previous_sigterm)  # type: ignore[arg-type]
            self._previous_sigterm = None
        _stop(self._proc)
        atexit.unregister(self.close)

    def __enter__(self) -> MeshcatSession:
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None, tb: TracebackType | None) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self.visualizer is None else f"server pid {self.pid}"
        return f"<naodyn MeshcatSession {self.url} ({state})>"


def _exit_on_sigterm(signum: int, frame: object) -> None:
    raise SystemExit(128 + signum)


# ----------------------------------------------------------------------------------------------------------------
# Where the robot is: nao-h25 configurations in the world of the walk
# ----------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Display:
    """The displayed model: ``nao-h25`` with independent hip yaw-pitch joints, and its index maps."""

    robot: pin.RobotWrapper
    q_index: dict[str, np.ndarray]  # support side -> configuration index of θ1 … θ12's NAOqi joints
    signs: dict[str, np.ndarray]  # support side -> NAOqi sign of θ1 … θ12
    ankle: dict[str, int]  # support side -> frame id of the support ankle


def _display_model() -> _Display:
    robot = load("nao-h25", coupled=False)
    m = robot.model
    q_index, signs, ankle = {}, {}, {}
    for side in validation.SUPPORTS:
        jm = joint_map(side)
        q_index[side] = np.array([m.joints[m.getJointId(name)].idx_q for name in jm.names])
        signs[side] = np.array(jm.signs)
        ankle[side] = m.getFrameId(_SUPPORT_ANKLE_FRAME[side])
    for obj in robot.visual_model.geometryObjects:
        if _is_sole_plate(m, obj):
            obj.meshColor = np.array([*obj.meshColor[:3], SOLE_OPACITY])
    return _Display(robot, q_index, signs, ankle)


def _is_sole_plate(model: pin.Model, obj: pin.GeometryObject) -> bool:
    """The flat box under an ankle whose footprint is the sole rectangle."""
    shape = obj.geometry
    on_foot = model.frames[obj.parentFrame].name in _SUPPORT_ANKLE_FRAME.values()
    return (
        on_foot
        and hasattr(shape, "halfSide")
        and abs(2 * shape.halfSide[0] - (nao_h25.SOLE_FRONT + nao_h25.SOLE_BACK)) < 1e-9
    )


def _check_result(result: Result) -> None:
    """Refuse what the viewer cannot draw: not a Result, no sample, an unknown support side, bad or non-finite arrays."""
    if not isinstance(result, Result):
        raise InvalidChoice("result type", type(result).__name__, ("naodyn.io.result.Result",))
    n = len(result)
    if n < 1:
        raise OutOfRange("number of samples", n, "at least 1")
    for side in np.unique(np.asarray(result.support, dtype=str)):
        validation.support(str(side))
    for name, width in (("q", 12), ("support_ankle", 3), ("pelvis_ref", 3), ("foot_ref", 3), ("zmp", 3)):
        array = np.asarray(getattr(result, name), dtype=float)
        if array.shape != (n, width):
            raise InvalidShape(f"result.{name}", array.shape, (n, width))
        bad = np.argwhere(~np.isfinite(array))
        if bad.size:
            row, col = (int(x) for x in bad[0])
            raise NonFiniteValue(f"result.{name}[{row}]", col, float(array[row, col]))


def _check_recording(result: Result, fps: float, repetitions: int) -> None:
    _check_result(result)
    rate = 1.0 / result.dt if result.dt > 0 else math.inf
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 0 < fps <= rate):
        raise OutOfRange("fps", fps, f"(0, {rate:g}] frames per second (the result's sample rate)")
    if not (isinstance(repetitions, int) and repetitions >= 1):
        raise OutOfRange("repetitions", repetitions, "an integer >= 1")


def configurations(result: Result, rows: np.ndarray | None = None) -> np.ndarray:
    """``nao-h25`` configurations (uncoupled, nq = 19) of the rows of a walk, in the walk's world frame M.

    Entries 7 … 18 are the NAOqi leg angles (rad) of each row, ``joint_map(support).to_naoqi(q)``; entries 0 … 6
    the torso's free-flyer pose (position in m, unit quaternion x, y, z, w), chosen so that the support ankle of
    the row is at ``support_ankle`` and world-aligned — the placement of the chain's fixed base:
    T_torso = T(support_ankle) · (T_ankle^torso(q))⁻¹.
    """
    _check_result(result)
    rows = np.arange(len(result)) if rows is None else np.asarray(rows, dtype=int)
    return _configurations(_display_model(), result, rows)


def _configurations(display: _Display, result: Result, rows: np.ndarray) -> np.ndarray:
    m, d = display.robot.model, display.robot.data
    out = np.empty((len(rows), m.nq))
    for k, i in enumerate(rows):
        side = str(result.support[i])
        q = pin.neutral(m)
        q[display.q_index[side]] = display.signs[side] * np.asarray(result.q[i], dtype=float)
        pin.framesForwardKinematics(m, d, q)
        torso = (
            pin.SE3(np.eye(3), np.asarray(result.support_ankle[i], dtype=float)) * d.oMf[display.ankle[side]].inverse()
        )
        q[:7] = pin.SE3ToXYZQUAT(torso)
        out[k] = q
    return out


def frame_rows(t: np.ndarray, fps: float) -> np.ndarray:
    """Rows of a result shown by the frames of a recording at ``fps`` (1/s): the sample nearest to t₀ + k/fps."""
    t = np.asarray(t, dtype=float)
    count = math.floor((t[-1] - t[0]) * fps + 1e-9) + 1
    wanted = t[0] + np.arange(count) / fps
    right = np.clip(np.searchsorted(t, wanted), 1, len(t) - 1) if len(t) > 1 else np.zeros(count, dtype=int)
    if len(t) == 1:
        return right
    left = right - 1
    return np.where(np.abs(t[left] - wanted) <= np.abs(t[right] - wanted), left, right)


# ----------------------------------------------------------------------------------------------------------------
# The scene: robot, overlays, floor, camera, animation
# ----------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CameraView:
    """Camera of a scene, world M (m): it looks at ``target`` from ``position``."""

    target: np.ndarray
    position: np.ndarray


def camera_view(result: Result, fov_deg: float = CAMERA_FOV_DEG, fps: float = FPS) -> CameraView:
    """The camera of a walk's scene: it keeps the whole walk in view for a vertical field of view ``fov_deg``.

    It looks along −:data:`CAMERA_DIRECTION` at the centre of the walk's bounding box (every NAO link origin over
    the frames shown at ``fps``, the reference paths and the ZMP, padded by the head's size), at the distance where
    the box's bounding sphere fills the field of view with 10 % margin.
    """
    _check_result(result)
    display = _display_model()
    return _camera(_bounding_box(display, result, _configurations(display, result, frame_rows(result.t, fps))), fov_deg)


def _camera(box: np.ndarray, fov_deg: float = CAMERA_FOV_DEG) -> CameraView:
    lo, hi = box
    target = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 0.05)
    distance = 1.1 * radius / math.sin(math.radians(fov_deg) / 2)
    return CameraView(target, target + distance * CAMERA_DIRECTION)


def _segments(result: Result) -> list[np.ndarray]:
    """Rows of each contiguous run with the same step and support side, thinned to about :data:`_LINE_RATE`."""
    keys = np.stack(
        [np.asarray(result.step, dtype=float), (np.asarray(result.support) == "right").astype(float)], axis=1
    )
    cuts = np.flatnonzero(np.any(np.diff(keys, axis=0) != 0, axis=1)) + 1
    stride = max(1, round(1.0 / (_LINE_RATE * result.dt))) if result.dt > 0 else 1
    runs = []
    for run in np.split(np.arange(len(result)), cuts):
        thinned = run[::stride]
        runs.append(thinned if thinned[-1] == run[-1] else np.append(thinned, run[-1]))
    return runs


def _line(points: np.ndarray, color: int) -> mg.Line:
    return mg.Line(mg.PointsGeometry(np.asarray(points, dtype=np.float32).T), mg.LineBasicMaterial(color=color))


def _draw_paths(vis: meshcat.Visualizer, result: Result) -> None:
    """Reference pelvis path (one line), reference free-ankle path and ZMP trace (one line per step)."""
    floor = np.array([0.0, 0.0, _FLOOR_LIFT])
    rows = np.concatenate(_segments(result))
    vis[f"{OVERLAY_NODE}/pelvis_ref"].set_object(_line(result.pelvis_ref[rows], _COLORS["pelvis_ref"]))
    for k, run in enumerate(_segments(result)):
        vis[f"{OVERLAY_NODE}/foot_ref/{k}"].set_object(_line(result.foot_ref[run], _COLORS["foot_ref"]))
        vis[f"{OVERLAY_NODE}/zmp_trace/{k}"].set_object(_line(result.zmp[run] + floor, _COLORS["zmp"]))
    vis[f"{OVERLAY_NODE}/zmp"].set_object(mg.Sphere(0.005), mg.MeshLambertMaterial(color=_COLORS["zmp"]))


def _draw_support_polygon(vis: meshcat.Visualizer) -> None:
    """The left sole rectangle around its ankle, on the floor: a translucent plate with its outline.

    Its node is moved to the support ankle at each switch; a rotation by π about x mirrors it into the right sole
    (the plate is symmetric in z), see :func:`_support_pose`.
    """
    x0, x1, y0, y1 = contact.sole_rectangle("left")
    corners = np.array([[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0]], dtype=np.float32)
    color = _COLORS["support_polygon"]
    node = vis[f"{OVERLAY_NODE}/support_polygon"]
    node["outline"].set_object(mg.LineLoop(mg.PointsGeometry(corners.T), mg.LineBasicMaterial(color=color)))
    node["plate"].set_object(
        mg.Box([x1 - x0, y1 - y0, 0.001]), mg.MeshLambertMaterial(color=color, opacity=0.5, transparent=True)
    )
    node["plate"].set_transform(pin.SE3(np.eye(3), np.array([(x0 + x1) / 2, (y0 + y1) / 2, 0.0])).homogeneous)


def _support_pose(result: Result, row: int) -> np.ndarray:
    """Pose of the support-polygon node for a row: at the support ankle on the floor, mirrored for the right foot."""
    rotation = np.diag([1.0, -1.0, -1.0]) if str(result.support[row]) == "right" else np.eye(3)
    position = np.asarray(result.support_ankle[row], dtype=float) - [0.0, 0.0, nao_h25.FOOT_HEIGHT - _FLOOR_LIFT]
    return pin.SE3(rotation, position).homogeneous


def _point(position: np.ndarray) -> np.ndarray:
    return pin.SE3(np.eye(3), np.asarray(position, dtype=float)).homogeneous


def _bounding_box(display: _Display, result: Result, qs: np.ndarray) -> np.ndarray:
    """Bounding box (2 × 3, world M, m) the camera must see: every NAO link origin at the configurations ``qs``
    and the overlays, padded by the head's size."""
    m, d = display.robot.model, display.robot.data
    points = []
    for q in qs:
        pin.framesForwardKinematics(m, d, q)
        points.extend(d.oMf[f].translation for f in range(m.nframes))
    points = np.concatenate([np.array(points), result.pelvis_ref, result.foot_ref, result.zmp])
    pad = 0.12  # the head sphere's top is 0.113 m above the Head frame; feet and hands stick out less
    return np.concatenate([points.min(axis=0) - pad, points.max(axis=0) + pad]).reshape(2, 3)


def _draw_floor(vis: meshcat.Visualizer, box: np.ndarray) -> None:
    """A floor plate on the sole plane under the walk's bounding box (2 × 3, m) with a :data:`FLOOR_GRID` grid."""
    lo = np.floor((box[0, :2] - _FLOOR_MARGIN) / FLOOR_GRID) * FLOOR_GRID
    hi = np.ceil((box[1, :2] + _FLOOR_MARGIN) / FLOOR_GRID) * FLOOR_GRID
    z = -nao_h25.FOOT_HEIGHT
    plate = vis["naodyn/floor/plate"]
    plate.set_object(mg.Box([*(hi - lo), 0.004]), mg.MeshLambertMaterial(color=_COLORS["floor"]))
    plate.set_transform(_point([*(lo + hi) / 2, z - 0.002]))
    xs = np.arange(lo[0], hi[0] + FLOOR_GRID / 2, FLOOR_GRID)
    ys = np.arange(lo[1], hi[1] + FLOOR_GRID / 2, FLOOR_GRID)
    ends = [((x, lo[1]), (x, hi[1])) for x in xs] + [((lo[0], y), (hi[0], y)) for y in ys]
    points = np.array([[*p, z + _FLOOR_LIFT / 2] for pair in ends for p in pair], dtype=np.float32)
    vis["naodyn/floor/grid"].set_object(
        mg.LineSegments(mg.PointsGeometry(points.T), mg.LineBasicMaterial(color=_COLORS["floor_grid"]))
    )


def _place_world(vis: meshcat.Visualizer, view: CameraView) -> None:
    """Put the view target at meshcat's origin (the orbit controls turn about it) and the camera at its position;
    hide meshcat's grid and axes (naodyn draws its own floor, :func:`_draw_floor`); a neutral grey background."""
    vis["naodyn"].set_transform(_point(-view.target))
    vis["/Grid"].set_property("visible", False)
    vis["/Axes"].set_property("visible", False)
    vis["/Background"].set_property("top_color", list(BACKGROUND[0]))
    vis["/Background"].set_property("bottom_color", list(BACKGROUND[1]))
    x, y, z = view.position - view.target
    vis["/Cameras/default"].set_transform(np.eye(4))
    vis["/Cameras/default/rotated/<object>"].set_property("position", [float(x), float(z), float(-y)])  # three.js Y-up


def _load_robot(vis: meshcat.Visualizer, display: _Display) -> MeshcatVisualizer:
    robot = display.robot
    viz = MeshcatVisualizer(robot.model, None, robot.visual_model, data=robot.data)
    viz.initViewer(viewer=vis)
    viz.loadViewerModel(rootNodeName=ROBOT_NODE)
    return viz


def _animate(
    vis: meshcat.Visualizer, viz: MeshcatVisualizer, result: Result, rows: np.ndarray, qs: np.ndarray, fps: float
) -> meshcat.animation.Animation:
    """One animation frame per row shown (robot, current ZMP, support polygon), and two more keys of the support
    polygon at each support switch so that it jumps to the new foot within 1 ms instead of gliding over a frame."""
    anim = meshcat.animation.Animation(default_framerate=fps)
    polygon = f"{OVERLAY_NODE}/support_polygon"
    try:
        for k, (row, q) in enumerate(zip(rows, qs)):
            with anim.at_frame(vis, k) as frame:
                viz.viewer = frame
                viz.display(q)
                frame[f"{OVERLAY_NODE}/zmp"].set_transform(_point(result.zmp[row] + [0.0, 0.0, _FLOOR_LIFT]))
                frame[polygon].set_transform(_support_pose(result, int(row)))
    finally:
        viz.viewer = vis
    for at, row in _switch_keys(result, rows, fps):
        with anim.at_frame(vis, at) as frame:
            frame[polygon].set_transform(_support_pose(result, row))
    return anim


def _switch_keys(result: Result, rows: np.ndarray, fps: float) -> list[tuple[float, int]]:
    """(frame time, row) keys of the support polygon around each switch: the old foot 1 ms before the switch, the
    new foot at it; both between the two frames (k − 1, k) whose rows enclose the switch."""
    width = 1e-3 * fps
    side = np.asarray(result.support)
    place = np.asarray(result.support_ankle, dtype=float)
    changed = np.flatnonzero((side[1:] != side[:-1]) | np.any(place[1:] != place[:-1], axis=1)) + 1
    keys = []
    for i in changed:
        k = int(np.searchsorted(rows, i))  # first frame showing row i or later
        if k == len(rows):  # after the last frame
            continue
        new = min(max(float((result.t[i] - result.t[rows[0]]) * fps), k - 1 + width), k)
        keys += [(new - width, int(i) - 1), (new, int(i))]
    return keys


def build_scene(vis: meshcat.Visualizer, result: Result, fps: float = FPS, repetitions: int = REPETITIONS) -> None:
    """Draw a walk into a meshcat visualizer: robot, overlays, floor and camera, and its looping animation.

    Args:
        vis: a connected ``meshcat.Visualizer`` (e.g. ``MeshcatSession().visualizer``); its ``naodyn`` nodes, camera
            and background are replaced.
        result: the walk.
        fps: frame rate of the animation (1/s), in (0, 1/dt]; the result is sub-sampled to it.
        repetitions: how many times the animation plays (≥ 1).
    """
    _check_recording(result, fps, repetitions)
    display = _display_model()
    rows = frame_rows(result.t, fps)
    qs = _configurations(display, result, rows)
    vis["naodyn"].delete()
    box = _bounding_box(display, result, qs)
    _place_world(vis, _camera(box))
    _draw_floor(vis, box)
    viz = _load_robot(vis, display)
    _draw_paths(vis, result)
    _draw_support_polygon(vis)
    viz.display(qs[0])
    vis[f"{OVERLAY_NODE}/zmp"].set_transform(_point(result.zmp[rows[0]] + [0.0, 0.0, _FLOOR_LIFT]))
    vis[f"{OVERLAY_NODE}/support_polygon"].set_transform(_support_pose(result, int(rows[0])))
    vis.set_animation(_animate(vis, viz, result, rows, qs, fps), play=True, repetitions=repetitions)


def _request(what: str, call: Callable[[], object]) -> object:
    try:
        return call()
    except zmq.Again as exc:
        raise MeshcatError(f"the meshcat server did not answer {what} within {SERVER_TIMEOUT:.0f} s") from exc


# ----------------------------------------------------------------------------------------------------------------
# Public entry points
# ----------------------------------------------------------------------------------------------------------------


def recording_html(result: Result, fps: float = FPS, repetitions: int = REPETITIONS) -> str:
    """The standalone, offline HTML recording of a walk (see the module docstring for what it shows)."""
    _check_recording(result, fps, repetitions)
    with MeshcatSession() as session:
        vis = session.visualizer
        _request("the scene", lambda: build_scene(vis, result, fps, repetitions))
        return str(_request("get_scene", vis.static_html))


def record_html(result: Result, path: str | Path, fps: float = FPS, repetitions: int = REPETITIONS) -> Path:
    """Write the recording of a walk as one HTML file that plays offline in any browser; returns the path.

    The animation runs at ``fps`` frames per second (default 30; the result is sub-sampled), loops
    ``repetitions`` times and keeps meshcat's playback controls (the "Animations" panel). Parent folders are made.
    """
    html = recording_html(result, fps, repetitions)
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(html, encoding="utf-8")
    except OSError as exc:
        raise OutputNotWritable(f"cannot write the recording to {path}: {exc.strerror or exc}") from exc
    return path


def show(result: Result, fps: float = FPS, open_browser: bool = False) -> MeshcatSession:
    """Show a walk in a live meshcat viewer; returns the open :class:`MeshcatSession` (its ``url`` is the viewer).

    The animation plays in a loop in every browser tab opened on ``session.url``. Close the session (or use it in a
    ``with`` block) to stop the server; it is stopped at interpreter exit in any case.
    """
    _check_recording(result, fps, REPETITIONS)
    session = MeshcatSession()
    try:
        _request("the scene", lambda: build_scene(session.visualizer, result, fps))
        if open_browser:
            session.visualizer.open()
    except BaseException:
        session.close()
        raise
    return session


def show_inline(result: Result, fps: float = FPS, height: int = 480) -> object:
    """The recording of a walk as an ``IPython.display.HTML`` cell (an iframe of ``height`` px; needs no network
    and no running server, so it also plays in a saved notebook)."""
    from IPython.display import HTML  # a dependency of meshcat 0.3.2

    srcdoc = recording_html(result, fps).replace("&", "&amp;").replace('"', "&quot;")
    return HTML(
        f'<div style="height: {int(height)}px; width: 100%; resize: both; overflow: hidden">'
        f'<iframe srcdoc="{srcdoc}" style="width: 100%; height: 100%; border: none"></iframe></div>'
    )


# ----------------------------------------------------------------------------------------------------------------
# Command line: naodyn view
# ----------------------------------------------------------------------------------------------------------------


def run_view(args: argparse.Namespace) -> int:
    """``naodyn view``: write the recording (``--html``), or serve the live viewer until Ctrl-C."""
    result = Result.load(args.result)
    if args.html is not None:
        start = time.perf_counter()
        path = record_html(result, args.html, fps=args.fps)
        size = path.stat().st_size / 1e6
        print(
            f"wrote {path} ({size:.1f} MB, {len(frame_rows(result.t, args.fps))} frames at {args.fps:g} fps, "
            f"{time.perf_counter() - start:.1f} s)"
        )
        return 0
    with show(result, fps=args.fps) as session:
        print(f"meshcat viewer of {args.result}: {session.url}", flush=True)
        print("press Ctrl-C to stop", flush=True)
        with contextlib.suppress(KeyboardInterrupt):
            while True:
                time.sleep(3600)
    print("viewer stopped")
    return 0
