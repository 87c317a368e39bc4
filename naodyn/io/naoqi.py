"""The NAOqi export: the arguments of ``ALMotion.angleInterpolation(names, angleLists, timeLists, isAbsolute)``
as JSON — thinned keys, one strictly increasing time list per joint (s after the call), ``isAbsolute = true`` —
and how they were made (:func:`export_naoqi`; read back by :func:`read_naoqi`, played by
``examples/play_on_nao.py``). RHipYawPitch is not sent (:mod:`naodyn.io.motion`, step 1).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from naodyn import __version__
from naodyn.errors import InvalidExportFile
from naodyn.io.motion import HYP_TOLERANCE, NAMES, NAOQI_JOINTS, Motion
from naodyn.io.outputs import write_text
from naodyn.io.playback import GRID_PER_S, START_POSTURE, Playback, play
from naodyn.io.report import ExportReport
from naodyn.io.thinning import DEFAULT_TOLERANCE, interpolation_error, thin

#: The ``format`` field of a NAOqi export.
NAOQI_FORMAT = "naodyn-naoqi-angleInterpolation"


def naoqi_document(pb: Playback, tolerance: float = DEFAULT_TOLERANCE) -> dict[str, Any]:
    """The NAOqi JSON document of a playback (see :func:`export_naoqi` for its fields)."""
    angle_lists, time_lists, counts, worst = [], [], {}, 0.0
    budget = pb.key_tolerance(tolerance)
    for name in NAOQI_JOINTS:
        j = NAMES.index(name)
        col = pb.angles[:, j]
        idx = thin(pb.tau, col, budget, breaks=(pb.lead_index,))[1:]  # τ = 0 is the start posture, not a key
        times = [int(i) / GRID_PER_S for i in idx]
        angles = [float(col[i]) for i in idx]
        for tau, ref in ((pb.tau, col), (pb.reference_tau, pb.motion.angles[:, j])):
            worst = max(worst, interpolation_error([0.0, *times], [0.0, *angles], tau, ref))
        angle_lists.append(angles)
        time_lists.append(times)
        counts[name] = len(idx)
    return {
        "format": NAOQI_FORMAT,
        "version": 1,
        "call": "ALMotion.angleInterpolation(names, angleLists, timeLists, isAbsolute)",
        "names": list(NAOQI_JOINTS),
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

    Fields: ``names`` (:data:`~naodyn.io.motion.NAOQI_JOINTS`), ``angleLists`` (rad) and ``timeLists`` (s after the
    call, strictly increasing, the first at ``lead_in_s``: the walk's initial posture) per joint, ``isAbsolute`` =
    true; and ``start_posture`` (the posture to be in before the call), ``lead_in_s``, ``time_scale`` (+
    ``_mode``), ``interpolation_model``, ``tolerance_rad``, ``max_interpolation_error_rad``, ``key_counts``,
    ``source``. NAOqi API: http://doc.aldebaran.com/1-14/naoqi/motion/control-joint-api.html (angleInterpolation).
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
    """Parse a file written by :func:`export_naoqi`; a malformed one raises :class:`InvalidExportFile`."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise InvalidExportFile(f"{path}: not a readable JSON file ({exc})") from exc
    if not isinstance(doc, dict) or doc.get("format") != NAOQI_FORMAT:
        raise InvalidExportFile(f"{path}: not a naodyn NAOqi export (format {NAOQI_FORMAT!r})")
    names, angles, times = doc.get("names"), doc.get("angleLists"), doc.get("timeLists")
    if not (isinstance(names, list) and isinstance(angles, list) and isinstance(times, list)):
        raise InvalidExportFile(f"{path}: 'names', 'angleLists' and 'timeLists' must be lists")
    if not len(names) == len(angles) == len(times):
        raise InvalidExportFile(f"{path}: {len(names)} names, {len(angles)} angle lists, {len(times)} time lists")
    for name, a, t in zip(names, angles, times):
        if name not in NAOQI_JOINTS:
            raise InvalidExportFile(f"{path}: unknown joint {name!r}; valid: {', '.join(NAOQI_JOINTS)}")
        if not (isinstance(a, list) and isinstance(t, list) and len(a) == len(t) >= 1):
            raise InvalidExportFile(f"{path}: {name}: angle and time lists must be non-empty and of equal length")
        try:
            t_arr, a_arr = np.asarray(t, dtype=float), np.asarray(a, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidExportFile(f"{path}: {name}: angles and times must be numbers ({exc})") from exc
        if not (np.isfinite(t_arr).all() and np.isfinite(a_arr).all()):
            raise InvalidExportFile(f"{path}: {name}: angles and times must be finite")
        if t_arr[0] <= 0 or np.any(np.diff(t_arr) <= 0):
            raise InvalidExportFile(f"{path}: {name}: times must be > 0 s and strictly increasing")
    if doc.get("isAbsolute") is not True:
        raise InvalidExportFile(f"{path}: isAbsolute must be true")
    return NaoqiKeys(
        tuple(names),
        tuple(np.asarray(t, dtype=float) for t in times),
        tuple(np.asarray(a, dtype=float) for a in angles),
        True,
        doc,
    )


__all__ = ["NAOQI_FORMAT", "NaoqiKeys", "export_naoqi", "naoqi_document", "read_naoqi"]
