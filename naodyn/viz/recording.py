"""A walk in meshcat: the live viewer (:func:`show`) and the standalone, offline HTML recording (:func:`record_html`,
:func:`recording_html`, :func:`show_inline` for notebooks).

Each call runs its own meshcat server inside a :class:`~naodyn.viz.server.MeshcatSession` and draws the scene of
:func:`~naodyn.viz.scene.build_scene`. A recording is meshcat's ``static_html()``: it inlines meshcat's JavaScript
and every scene command (base64 ``data:`` URLs), so the file makes no network request at all, and keeps meshcat's
playback controls.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from naodyn.errors import OutputNotWritable
from naodyn.fileio.outputs import check_file, write_text
from naodyn.sim.result import Result
from naodyn.viz.scene import FPS, REPETITIONS, build_scene, check_recording
from naodyn.viz.server import DEFAULT_HOST, MeshcatSession

if TYPE_CHECKING:
    from IPython.display import HTML


def recording_html(result: Result, fps: float = FPS, repetitions: int = REPETITIONS) -> str:
    """The standalone, offline HTML recording of a walk (see :mod:`naodyn.viz.scene` for what it shows)."""
    check_recording(result, fps, repetitions)
    with MeshcatSession() as session:
        vis = session.visualizer
        session.request("the scene", lambda: build_scene(vis, result, fps, repetitions))
        return str(session.request("get_scene", vis.static_html))


def record_html(result: Result, path: str | Path, fps: float = FPS, repetitions: int = REPETITIONS) -> Path:
    """Write the recording of a walk as one HTML file that plays offline in any browser; returns the path.

    The animation runs at ``fps`` frames per second (default 30; the result is sub-sampled), loops
    ``repetitions`` times and keeps meshcat's playback controls (the "Animations" panel). Parent folders are made.
    """
    path = check_file(path, "the recording to")
    html = recording_html(result, fps, repetitions)
    try:
        return write_text(path, html, "the recording to")
    except OutputNotWritable:
        raise
    except OSError as exc:
        raise OutputNotWritable(f"cannot write the recording to {path}: {exc.strerror or exc}") from exc


def show(result: Result, fps: float = FPS, open_browser: bool = False, host: str = DEFAULT_HOST) -> MeshcatSession:
    """Show a walk in a live meshcat viewer; returns the open :class:`MeshcatSession` (its ``url`` is the viewer).

    The animation plays in a loop in every browser tab opened on ``session.url``. Close the session (or use it in a
    ``with`` block) to stop the server; it is stopped at interpreter exit in any case.

    The viewer is served on ``host``, by default 127.0.0.1 (this machine only). Another address (an IP literal or
    ``localhost``), e.g. ``0.0.0.0`` for every interface, lets anyone who can reach it see the walk and drive the
    viewer: meshcat has no authentication (see :class:`MeshcatSession`).
    """
    check_recording(result, fps, REPETITIONS)
    session = MeshcatSession(host=host)
    try:
        session.request("the scene", lambda: build_scene(session.visualizer, result, fps))
        if open_browser:
            session.visualizer.open()
    except BaseException:
        session.close()
        raise
    return session


def show_inline(result: Result, fps: float = FPS, height: int = 480) -> HTML:
    """The recording of a walk as an ``IPython.display.HTML`` cell (an iframe of ``height`` px; needs no network
    and no running server, so it also plays in a saved notebook)."""
    from IPython.display import HTML  # a dependency of meshcat 0.3.2

    srcdoc = recording_html(result, fps).replace("&", "&amp;").replace('"', "&quot;")
    return HTML(
        f'<div style="height: {int(height)}px; width: 100%; resize: both; overflow: hidden">'
        f'<iframe srcdoc="{srcdoc}" style="width: 100%; height: 100%; border: none"></iframe></div>'
    )
