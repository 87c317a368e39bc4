"""The NAOqi export: the arguments of ``ALMotion.angleInterpolation(names, angleLists, timeLists, isAbsolute)``
as JSON — thinned keys, one strictly increasing time list per joint (s after the call), ``isAbsolute = true`` —
and how they were made (:func:`export_naoqi`; read back by :func:`read_naoqi`, played by
``examples/play_on_nao.py``). RHipYawPitch is not sent (:mod:`naodyn.io.motion`, step 1).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from naodyn.errors import InvalidExportFile, NaodynError
from naodyn.fileio.files import read_text
from naodyn.fileio.outputs import write_text
from naodyn.io.motion import HYP_TOLERANCE, Motion
from naodyn.io.playback import GRID_PER_S, START_POSTURE, Playback, check_key_limits, check_keys, play
from naodyn.io.report import ExportReport
from naodyn.io.thinning import DEFAULT_TOLERANCE, thin
from naodyn.models import nao_h25
from naodyn.models.nao_h25 import LEG_JOINTS
from naodyn.version import __version__

#: The ``format`` field of a NAOqi export.
NAOQI_FORMAT = "naodyn-naoqi-angleInterpolation"


def naoqi_document(pb: Playback, tolerance: float = DEFAULT_TOLERANCE) -> dict[str, Any]:
    """The NAOqi JSON document of a playback (see :func:`export_naoqi` for its fields)."""
    angle_lists, time_lists, counts = [], [], {}
    budget = pb.key_tolerance(tolerance)
    for name in nao_h25.MOTORS:
        col = pb.angles[:, LEG_JOINTS.index(name)]
        idx = thin(pb.tau, col, budget, breaks=(pb.lead_index,))[1:]  # τ = 0 is the start posture, not a key
        angle_lists.append([float(col[i]) for i in idx])
        time_lists.append([int(i) / GRID_PER_S for i in idx])
        counts[name] = len(idx)
    worst = check_keys(pb, tolerance, dict(zip(nao_h25.MOTORS, zip(time_lists, angle_lists))))
    return {
        "format": NAOQI_FORMAT,
        "version": 1,
        "call": "ALMotion.angleInterpolation(names, angleLists, timeLists, isAbsolute)",
        "names": list(nao_h25.MOTORS),
        "angleLists": angle_lists,
        "timeLists": time_lists,
        "isAbsolute": True,
        "units": {"angleLists": "rad", "timeLists": "s after the call"},
        "start_posture": START_POSTURE,
        "lead_in_s": pb.lead_in,
        "time_scale": pb.time_scale,
        "time_scale_mode": pb.time_scale_mode,
        "interpolation_model": "piecewise-linear between keys, from the start posture at t = 0",
        "max_interpolation_error_note": "over the 1 ms playback grid and the motion's own samples",
        "tolerance_rad": tolerance,
        "max_interpolation_error_rad": worst,
        "key_counts": counts,
        "dense_samples": len(pb.tau),
        "duration_s": float(pb.tau[-1]),
        "RHipYawPitch": "not sent: one motor drives both hip yaw-pitch joints and NAOqi gives LHipYawPitch priority",
        "source": pb.motion.source,
        "naodyn": __version__,
    }


def export_naoqi(
    motion: Motion,
    path: str | Path,
    *,
    time_scale: float | str = 1.0,
    tolerance: float = DEFAULT_TOLERANCE,
    lead_in: float | None = None,
    hyp_tolerance: float = HYP_TOLERANCE,
) -> ExportReport:
    """Write the motion as the arguments of ``ALMotion.angleInterpolation`` (JSON) after
    :func:`~naodyn.io.playback.play`'s checks.

    Fields: ``names`` (:data:`~naodyn.models.nao_h25.MOTORS`: every leg joint but RHipYawPitch, which follows
    LHipYawPitch), ``angleLists`` (rad) and ``timeLists`` (s after the call, strictly increasing, the first at
    ``lead_in_s``: the walk's initial posture) per joint, ``isAbsolute`` = true; and ``start_posture`` (the posture to
    be in before the call), ``lead_in_s``, ``time_scale`` (+ ``_mode``), ``interpolation_model``, ``tolerance_rad``,
    ``max_interpolation_error_rad``, ``key_counts``, ``source``. NAOqi API:
    http://doc.aldebaran.com/1-14/naoqi/motion/control-joint-api.html (angleInterpolation).
    """
    pb = play(motion, time_scale, lead_in, hyp_tolerance)
    doc = naoqi_document(pb, tolerance)
    path = write_text(path, json.dumps(doc, indent=1) + "\n")
    return ExportReport.of_playback(path, "naoqi", pb, doc["key_counts"], doc["max_interpolation_error_rad"], tolerance)


@dataclass(frozen=True, eq=False)
class NaoqiKeys:
    """A parsed NAOqi export: ``names``, per joint ``times`` (s after the call) and ``angles`` (rad),
    ``is_absolute``, and the whole JSON document as ``meta``."""

    names: tuple[str, ...]
    times: tuple[NDArray[np.float64], ...]
    angles: tuple[NDArray[np.float64], ...]
    is_absolute: bool
    meta: dict[str, Any]

    def sample(self, tau: ArrayLike) -> NDArray[np.float64]:
        """The commanded angles (len(tau), n) at times τ (s after the call) under the piecewise-linear model,
        from the standing zero at τ = 0 (the start posture) and holding the last key."""
        tau = np.asarray(tau, dtype=float)
        return np.stack([np.interp(tau, [0.0, *t], [0.0, *a]) for t, a in zip(self.times, self.angles)], axis=1)


def read_naoqi(path: str | Path) -> NaoqiKeys:
    """Parse a file written by :func:`export_naoqi`, checking every field it relies on; a malformed or altered
    file raises :class:`InvalidExportFile` naming the file and the field.

    Checked: UTF-8 JSON; ``format``, ``version`` (1), ``isAbsolute`` (true), ``start_posture`` (StandZero);
    ``names`` distinct NAOqi leg joints a NAOqi export sends; per joint a non-empty ``angleLists`` and
    ``timeLists`` entry of equal length, finite numbers, times > 0 s and strictly increasing, the first at
    ``lead_in_s``; the keys within NAO's position and velocity limits as the robot plays them (from the start posture,
    :func:`~naodyn.io.playback.check_key_limits`); ``time_scale``, ``lead_in_s``, ``tolerance_rad`` finite and > 0,
    ``time_scale_mode`` "auto" or "fixed", ``key_counts`` (if present) the length of each list.
    """
    path = Path(path)
    text = read_text(path, InvalidExportFile)
    try:
        doc = json.loads(text)
    except (ValueError, RecursionError) as exc:
        raise InvalidExportFile(f"{path}: not a readable JSON file ({exc})") from exc
    if not isinstance(doc, dict) or doc.get("format") != NAOQI_FORMAT:
        raise InvalidExportFile(f"{path}: not a naodyn NAOqi export (format {NAOQI_FORMAT!r})")

    def fail(field: str, problem: str) -> InvalidExportFile:
        return InvalidExportFile(f"{path}: field {field!r} {problem}")

    names, angles, times = doc.get("names"), doc.get("angleLists"), doc.get("timeLists")
    if not (isinstance(names, list) and isinstance(angles, list) and isinstance(times, list)):
        raise InvalidExportFile(f"{path}: 'names', 'angleLists' and 'timeLists' must be lists")
    if not len(names) == len(angles) == len(times):
        raise InvalidExportFile(f"{path}: {len(names)} names, {len(angles)} angle lists, {len(times)} time lists")
    if not names:
        raise fail("names", "is empty; a NAOqi export sends at least one joint")
    t_arrays, a_arrays = [], []
    for k, (name, a, t) in enumerate(zip(names, angles, times)):
        if not isinstance(name, str) or name not in nao_h25.MOTORS:
            raise InvalidExportFile(f"{path}: unknown joint {name!r}; valid: {', '.join(nao_h25.MOTORS)}")
        if names.index(name) != k:
            raise fail("names", f"lists {name} twice; each joint is sent once")
        if not (isinstance(a, list) and isinstance(t, list) and len(a) == len(t) >= 1):
            raise InvalidExportFile(f"{path}: {name}: angle and time lists must be non-empty and of equal length")
        t_arr, a_arr = _numbers(t), _numbers(a)
        if t_arr is None or a_arr is None:
            raise InvalidExportFile(f"{path}: {name}: angles and times must be numbers")
        if not (np.isfinite(t_arr).all() and np.isfinite(a_arr).all()):
            raise InvalidExportFile(f"{path}: {name}: angles and times must be finite")
        if t_arr[0] <= 0 or np.any(np.diff(t_arr) <= 0):
            raise InvalidExportFile(f"{path}: {name}: times must be > 0 s and strictly increasing")
        t_arrays.append(t_arr)
        a_arrays.append(a_arr)
    if doc.get("isAbsolute") is not True:
        raise InvalidExportFile(f"{path}: isAbsolute must be true")
    if not _is_integer(doc.get("version")) or doc["version"] != 1:
        raise fail("version", f"= {doc.get('version')!r}; this naodyn reads NAOqi exports of version 1")
    if doc.get("start_posture") != START_POSTURE:
        raise fail("start_posture", f"= {doc.get('start_posture')!r}; the keys start from {START_POSTURE!r}")
    for field in ("time_scale", "lead_in_s", "tolerance_rad"):
        value = doc.get(field)
        number = _numbers([value])
        if number is None or not (math.isfinite(number[0]) and number[0] > 0):
            raise fail(field, f"= {value!r}; valid: a finite number > 0")
    if doc.get("time_scale_mode") not in ("auto", "fixed"):
        raise fail("time_scale_mode", f"= {doc.get('time_scale_mode')!r}; valid: 'auto', 'fixed'")
    for name, t_arr, a_arr in zip(names, t_arrays, a_arrays):
        if abs(t_arr[0] - doc["lead_in_s"]) > 1e-9:
            first = float(t_arr[0])
            raise fail("timeLists", f"({name}) starts at {first!r} s, not at lead_in_s = {doc['lead_in_s']!r} s")
        try:
            check_key_limits(name, t_arr, a_arr, float(doc["time_scale"]))
        except NaodynError as exc:
            raise fail("angleLists", f"({name}) breaks NAO's limits: {exc}") from exc
    counts = doc.get("key_counts")
    if counts is not None and counts != {name: len(t) for name, t in zip(names, times)}:
        raise fail("key_counts", "does not match the length of the key lists")
    return NaoqiKeys(tuple(names), tuple(t_arrays), tuple(a_arrays), True, doc)


def _is_number(value: object) -> bool:
    """A JSON number (not a boolean)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _is_integer(value: object) -> bool:
    """A JSON integer (not a boolean)."""
    return isinstance(value, int) and not isinstance(value, bool)


def _numbers(values: list[object]) -> NDArray[np.float64] | None:
    """A list of JSON numbers as floats (an integer too large for a float is inf); None if any is not a number."""
    if not all(_is_number(v) for v in values):
        return None
    numbers = cast("list[float | int]", values)  # every entry passed _is_number
    return np.array([v if isinstance(v, float) else float(v) if abs(v) < 2**1000 else math.inf for v in numbers])


__all__ = ["NAOQI_FORMAT", "NaoqiKeys", "export_naoqi", "naoqi_document", "read_naoqi"]
