"""The meshcat scene of a walk: the robot, overlays, floor and camera, and its looping animation (:func:`build_scene`).

What is drawn (world frame M of the walk, x forward, y left, z up; see :mod:`naodyn.sim.result`):

* **the robot** — the ``nao-h25`` model placed from each row's support ankle (:mod:`naodyn.viz.robot`), shown by
  Pinocchio's ``MeshcatVisualizer``. NAO's own colours: right leg blue, left leg orange, body light grey, joints
  dark grey; the sole plates translucent.
* **overlays** — the reference path of the pelvis point P (purple line), the reference path of the free ankle
  (magenta, one line per step), the ZMP trace on the sole plane (red, one line per step) with the current ZMP
  (red dot), and the current support polygon (the support sole rectangle, green), which moves to the new support
  foot at each switch.
* **floor and camera** — a floor plate with a grid lies on the sole plane; the camera looks at the centre of the
  walk from the front right, above, far enough that the whole walk is in view (:func:`camera_view`).

The animation sub-samples the result at :data:`FPS` frames per second (30 by default, :func:`frame_rows`) and
loops (:data:`REPETITIONS`) with meshcat's playback controls.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import meshcat
import meshcat.animation
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray
from pinocchio.visualize import MeshcatVisualizer

from naodyn import validation
from naodyn.models import nao_h25
from naodyn.sim.result import Result
from naodyn.viz.robot import DisplayModel, check_result

#: Default frame rate of recordings (frames per second); a 1 kHz result is sub-sampled to every 33rd-34th row.
FPS = 30.0
#: How often a recording loops before it stops (meshcat's default of 1 would play once).
REPETITIONS = 100_000
#: Memory of the scene per animation frame (bytes: the configurations, link placements and meshcat's animation
#: tracks; the peak measured for Table 6.1 at 300 fps, rounded up), for :func:`naodyn.validation.sample_budget`.
BYTES_PER_FRAME = 30_000
#: Vertical field of view of meshcat's default camera (deg); the camera distance is chosen for it.
CAMERA_FOV_DEG = 75.0
#: Unit vector from the view target towards the camera, world M: in front of the robot, to its right, above.
CAMERA_DIRECTION = np.array([0.5, -1.0, 0.75]) / np.linalg.norm([0.5, -1.0, 0.75])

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
#: Overlay samples per second of the static lines (the 1 kHz result is thinned to this rate).
_LINE_RATE = 200.0
#: Height (m) of the floor overlays above the sole plane, against z-fighting with the grid.
_FLOOR_LIFT = 0.002


def check_recording(result: Result, fps: float, repetitions: int) -> None:
    """Refuse a result the viewer cannot draw, a frame rate outside (0, 1/dt], fewer than one repetition or more
    frames than the sample cap (:func:`frame_count`)."""
    check_result(result)
    rate = 1.0 / result.dt if result.dt > 0 else math.inf
    validation.real("fps", fps, low=0.0, high=rate, low_open=True, unit="frames per second (the result's sample rate)")
    validation.integer("repetitions", repetitions, low=1)
    frame_count(result.t, fps)


def frame_count(t: ArrayLike, fps: float) -> int:
    """Frames of a recording at ``fps`` (1/s) of samples at times ``t``: ⌊(t_last − t₀)·fps⌋ + 1, by arithmetic on
    the first and last times; refused beyond the cap of :func:`naodyn.validation.sample_budget`
    (:class:`~naodyn.errors.TooLarge`) before any frame is allocated."""
    t = np.asarray(t, dtype=float)
    span = float(t[-1] - t[0])
    frames = validation.product(span, fps)
    return validation.sample_budget(
        f"the animation of {span:g} s at {fps:g} fps",
        math.floor(frames + 1e-9) + 1 if math.isfinite(frames) else math.inf,
        BYTES_PER_FRAME,
    )


def frame_rows(t: ArrayLike, fps: float) -> NDArray[np.int_]:
    """Rows of a result shown by the frames of a recording at ``fps`` (1/s): the sample nearest to t₀ + k/fps
    (:func:`frame_count` of them)."""
    t = np.asarray(t, dtype=float)
    count = frame_count(t, fps)
    wanted = t[0] + np.arange(count) / fps
    right = np.clip(np.searchsorted(t, wanted), 1, len(t) - 1) if len(t) > 1 else np.zeros(count, dtype=int)
    if len(t) == 1:
        return right
    left = right - 1
    return np.where(np.abs(t[left] - wanted) <= np.abs(t[right] - wanted), left, right)


# ----------------------------------------------------------------------------------------------------------------
# The camera
# ----------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CameraView:
    """Camera of a scene, world M (m): it looks at ``target`` from ``position``."""

    target: NDArray[np.float64]
    position: NDArray[np.float64]


def camera_view(result: Result, fov_deg: float = CAMERA_FOV_DEG, fps: float = FPS) -> CameraView:
    """The camera of a walk's scene: it keeps the whole walk in view for a vertical field of view ``fov_deg``.

    It looks along −:data:`CAMERA_DIRECTION` at the centre of the walk's bounding box (every NAO link origin over
    the frames shown at ``fps``, the reference paths and the ZMP, padded by the head's size), at the distance where
    the box's bounding sphere fills the field of view with 10 % margin.
    """
    check_result(result)
    display = DisplayModel()
    return _camera(_bounding_box(display, result, display.configurations(result, frame_rows(result.t, fps))), fov_deg)


def _bounding_box(display: DisplayModel, result: Result, qs: NDArray[np.float64]) -> NDArray[np.float64]:
    """Bounding box (2 × 3, world M, m) the camera must see: every NAO link origin at the configurations ``qs``
    and the overlays, padded by the head's size."""
    points = np.concatenate([display.frame_origins(qs), result.pelvis_ref, result.foot_ref, result.zmp])
    pad = 0.12  # the head sphere's top is 0.113 m above the Head frame; feet and hands stick out less
    return np.concatenate([points.min(axis=0) - pad, points.max(axis=0) + pad]).reshape(2, 3)


def _camera(box: NDArray[np.float64], fov_deg: float = CAMERA_FOV_DEG) -> CameraView:
    lo, hi = box
    target = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 0.05)
    distance = 1.1 * radius / math.sin(math.radians(fov_deg) / 2)
    return CameraView(target, target + distance * CAMERA_DIRECTION)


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


# ----------------------------------------------------------------------------------------------------------------
# Floor and overlays
# ----------------------------------------------------------------------------------------------------------------


def _point(position: ArrayLike) -> NDArray[np.float64]:
    return pin.SE3(np.eye(3), np.asarray(position, dtype=float)).homogeneous


def _line(points: ArrayLike, color: int) -> mg.Line:
    return mg.Line(mg.PointsGeometry(np.asarray(points, dtype=np.float32).T), mg.LineBasicMaterial(color=color))


def _draw_floor(vis: meshcat.Visualizer, box: NDArray[np.float64]) -> None:
    """A floor plate on the sole plane under the walk's bounding box (2 × 3, m) with a :data:`FLOOR_GRID` grid."""
    lo = np.floor((box[0, :2] - _FLOOR_MARGIN) / FLOOR_GRID) * FLOOR_GRID
    hi = np.ceil((box[1, :2] + _FLOOR_MARGIN) / FLOOR_GRID) * FLOOR_GRID
    z = -nao_h25.FOOT_HEIGHT
    plate = vis["naodyn/floor/plate"]
    plate.set_object(mg.Box([*(hi - lo), 0.004]), mg.MeshLambertMaterial(color=_COLORS["floor"]))
    plate.set_transform(_point([*(lo + hi) / 2, z - 0.002]))
    size = hi - lo
    validation.sample_budget(
        f"the floor grid of {size[0]:g} m x {size[1]:g} m every {FLOOR_GRID:g} m",
        validation.sample_count(size[0], FLOOR_GRID) + validation.sample_count(size[1], FLOOR_GRID),
        200,
    )
    xs = np.arange(lo[0], hi[0] + FLOOR_GRID / 2, FLOOR_GRID)
    ys = np.arange(lo[1], hi[1] + FLOOR_GRID / 2, FLOOR_GRID)
    ends = [((x, lo[1]), (x, hi[1])) for x in xs] + [((lo[0], y), (hi[0], y)) for y in ys]
    points = np.array([[*p, z + _FLOOR_LIFT / 2] for pair in ends for p in pair], dtype=np.float32)
    vis["naodyn/floor/grid"].set_object(
        mg.LineSegments(mg.PointsGeometry(points.T), mg.LineBasicMaterial(color=_COLORS["floor_grid"]))
    )


def _segments(result: Result) -> list[NDArray[np.int_]]:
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


def _draw_paths(vis: meshcat.Visualizer, result: Result) -> None:
    """Reference pelvis path (one line), reference free-ankle path and ZMP trace (one line per step)."""
    floor = np.array([0.0, 0.0, _FLOOR_LIFT])
    segments = _segments(result)
    rows = np.concatenate(segments)
    vis[f"{OVERLAY_NODE}/pelvis_ref"].set_object(_line(result.pelvis_ref[rows], _COLORS["pelvis_ref"]))
    for k, run in enumerate(segments):
        vis[f"{OVERLAY_NODE}/foot_ref/{k}"].set_object(_line(result.foot_ref[run], _COLORS["foot_ref"]))
        vis[f"{OVERLAY_NODE}/zmp_trace/{k}"].set_object(_line(result.zmp[run] + floor, _COLORS["zmp"]))
    vis[f"{OVERLAY_NODE}/zmp"].set_object(mg.Sphere(0.005), mg.MeshLambertMaterial(color=_COLORS["zmp"]))


def _draw_support_polygon(vis: meshcat.Visualizer) -> None:
    """The left sole rectangle around its ankle, on the floor: a translucent plate with its outline.

    Its node is moved to the support ankle at each switch; a rotation by π about x mirrors it into the right sole
    (the plate is symmetric in z), see :func:`_support_pose`.
    """
    x0, x1, y0, y1 = nao_h25.sole_rectangle("left")
    corners = np.array([[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0]], dtype=np.float32)
    color = _COLORS["support_polygon"]
    node = vis[f"{OVERLAY_NODE}/support_polygon"]
    node["outline"].set_object(mg.LineLoop(mg.PointsGeometry(corners.T), mg.LineBasicMaterial(color=color)))
    node["plate"].set_object(
        mg.Box([x1 - x0, y1 - y0, 0.001]), mg.MeshLambertMaterial(color=color, opacity=0.5, transparent=True)
    )
    node["plate"].set_transform(pin.SE3(np.eye(3), np.array([(x0 + x1) / 2, (y0 + y1) / 2, 0.0])).homogeneous)


def _support_pose(result: Result, row: int) -> NDArray[np.float64]:
    """Pose of the support-polygon node for a row: at the support ankle on the floor, mirrored for the right foot."""
    rotation = np.diag([1.0, -1.0, -1.0]) if str(result.support[row]) == "right" else np.eye(3)
    position = np.asarray(result.support_ankle[row], dtype=float) - [0.0, 0.0, nao_h25.FOOT_HEIGHT - _FLOOR_LIFT]
    return pin.SE3(rotation, position).homogeneous


def _place_overlays(vis: meshcat.Visualizer, result: Result, row: int) -> None:
    """Move the current ZMP and the support polygon to a row (in ``vis`` or an animation frame)."""
    vis[f"{OVERLAY_NODE}/zmp"].set_transform(_point(result.zmp[row] + [0.0, 0.0, _FLOOR_LIFT]))
    vis[f"{OVERLAY_NODE}/support_polygon"].set_transform(_support_pose(result, row))


# ----------------------------------------------------------------------------------------------------------------
# The robot, the animation, the whole scene
# ----------------------------------------------------------------------------------------------------------------


def _load_robot(vis: meshcat.Visualizer, display: DisplayModel) -> MeshcatVisualizer:
    viz = MeshcatVisualizer(display.model, None, display.visual_model)  # its own Data: the display's stays its own
    viz.initViewer(viewer=vis)
    viz.loadViewerModel(rootNodeName=ROBOT_NODE)
    return viz


def _animate(
    vis: meshcat.Visualizer,
    viz: MeshcatVisualizer,
    result: Result,
    rows: NDArray[np.int_],
    qs: NDArray[np.float64],
    fps: float,
) -> meshcat.animation.Animation:
    """One animation frame per row shown (robot, current ZMP, support polygon), and two more keys of the support
    polygon at each support switch so that it jumps to the new foot within 1 ms instead of gliding over a frame."""
    anim = meshcat.animation.Animation(default_framerate=fps)
    try:
        for k, (row, q) in enumerate(zip(rows, qs)):
            with anim.at_frame(vis, k) as frame:
                viz.viewer = frame
                viz.display(q)
                _place_overlays(frame, result, int(row))
    finally:
        viz.viewer = vis
    for at, row in _switch_keys(result, rows, fps):
        with anim.at_frame(vis, at) as frame:
            frame[f"{OVERLAY_NODE}/support_polygon"].set_transform(_support_pose(result, row))
    return anim


def _switch_keys(result: Result, rows: NDArray[np.int_], fps: float) -> list[tuple[float, int]]:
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
    check_recording(result, fps, repetitions)
    display = DisplayModel()
    rows = frame_rows(result.t, fps)
    qs = display.configurations(result, rows)
    vis["naodyn"].delete()
    box = _bounding_box(display, result, qs)
    _place_world(vis, _camera(box))
    _draw_floor(vis, box)
    viz = _load_robot(vis, display)
    _draw_paths(vis, result)
    _draw_support_polygon(vis)
    viz.display(qs[0])
    _place_overlays(vis, result, int(rows[0]))
    vis.set_animation(_animate(vis, viz, result, rows, qs, fps), play=True, repetitions=repetitions)
