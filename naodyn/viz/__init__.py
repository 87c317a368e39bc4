"""Views of a walk: a live Meshcat viewer and offline HTML recordings, and the thesis' figures (matplotlib).

=============  ==================================================================================================
``recording``  :func:`show` (live viewer), :func:`record_html` / :func:`recording_html` (offline HTML),
               :func:`show_inline` (notebooks)
``scene``      :func:`build_scene`: robot, overlays, floor, camera (:func:`camera_view`) and the animation's frames
               (:func:`frame_rows`, :func:`frame_count`)
``robot``      :func:`configurations`: the displayed ``nao-h25`` placed from each row's support ankle
``server``     :class:`MeshcatSession`: the meshcat server subprocess, never left running, on 127.0.0.1 unless
               told otherwise (:func:`check_host`)
``plots``      the figures of the pattern, the joint references and closed-loop results
=============  ==================================================================================================

The names below are imported lazily, on first use: ``import naodyn.viz`` loads neither meshcat nor matplotlib, so
modules that may record a walk can import it at no cost.
"""

from __future__ import annotations

import importlib
from typing import Any

#: Public name -> the module of naodyn.viz that defines it.
_EXPORTS = {
    **dict.fromkeys(("show", "record_html", "recording_html", "show_inline"), "recording"),
    **dict.fromkeys(
        (
            "build_scene",
            "camera_view",
            "CameraView",
            "frame_rows",
            "frame_count",
            "FPS",
            "REPETITIONS",
            "CAMERA_FOV_DEG",
            "CAMERA_DIRECTION",
            "ROBOT_NODE",
            "OVERLAY_NODE",
        ),
        "scene",
    ),
    **dict.fromkeys(("configurations", "DisplayModel", "SOLE_OPACITY"), "robot"),
    **dict.fromkeys(("MeshcatSession", "SERVER_TIMEOUT", "DEFAULT_HOST", "check_host"), "server"),
    **dict.fromkeys(("pattern_figure", "joints_figure", "thesis_figures", "result_figure", "zmp_figure"), "plots"),
}
_SUBMODULES = ("recording", "scene", "robot", "server", "plots")

__all__ = [*_EXPORTS, *_SUBMODULES]


def __getattr__(name: str) -> Any:
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
