"""The Webots export: a ``.motion`` file for Webots' ``Motion`` controller class and its NAO model
(:func:`export_webots`), and its reader (:func:`read_webots`, with the checks of Webots' own parser)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from naodyn.errors import InvalidExportFile
from naodyn.io.files import read_lines
from naodyn.io.motion import HYP_TOLERANCE, NAMES, Motion
from naodyn.io.outputs import write_text
from naodyn.io.playback import START_POSTURE, play
from naodyn.io.report import ExportReport
from naodyn.io.thinning import DEFAULT_TOLERANCE, interpolation_error, thin

#: The first fields of a ``.motion`` file's header line (the joint names follow).
WEBOTS_HEADER = "#WEBOTS_MOTION,V1.0"


def _stamp(ms: int) -> str:
    """Webots time stamp MM:SS:mmm of a time in ms (minutes may exceed 99)."""
    return f"{ms // 60000:02d}:{ms // 1000 % 60:02d}:{ms % 1000:03d}"


def _parse_stamp(token: str) -> int:
    """ms of a Webots time stamp [[MM:]SS:]mmm, as Webots' motion.c reads it; -1 if malformed."""
    parts = token.split(":")
    if len(parts) > 3 or not all(p.isdigit() for p in parts):
        return -1
    v = [0] * (3 - len(parts)) + [int(p) for p in parts]
    return v[0] * 60000 + v[1] * 1000 + v[2]


def export_webots(
    motion: Motion,
    path: str | Path,
    *,
    time_scale: float | str = 1.0,
    tolerance: float = DEFAULT_TOLERANCE,
    lead_in: float | None = None,
    hyp_tolerance: float = HYP_TOLERANCE,
) -> ExportReport:
    """Write the motion as a Webots ``.motion`` file for the NAO model, after :func:`~naodyn.io.playback.play`'s
    checks.

    Format (https://cyberbotics.com/doc/reference/motion; parser ``src/controller/c/motion.c`` of Webots): a
    header ``#WEBOTS_MOTION,V1.0,<joint names>``, then one row per pose ``MM:SS:mmm,<pose name>,<values>``, times
    strictly increasing, values in rad, linearly interpolated by Webots between poses. The joint names are the
    12 leg motors of Webots' NAO (NAOqi names, https://cyberbotics.com/doc/guide/nao); RHipYawPitch gets the
    LHipYawPitch value. The first pose (t = 0) is the standing zero, named ``StandZero;time_scale=…;lead_in_s=…;
    tolerance_rad=…`` (pose names are free labels, so the export's parameters live there); the next named
    ``WalkStart`` (the walk's initial posture, at the lead-in), the others ``Pose<k>``. The keys are thinned
    jointly: one set of rows for all joints, within ``tolerance`` (rad) for every joint.
    """
    pb = play(motion, time_scale, lead_in, hyp_tolerance)
    cmd, ref = pb.commanded(), pb.commanded_reference()
    idx = thin(pb.tau, cmd, pb.key_tolerance(tolerance), breaks=(pb.lead_index,))
    worst = max(
        interpolation_error(pb.tau[idx], cmd[idx, j], tau, y[:, j])
        for j in range(len(NAMES))
        for tau, y in ((pb.tau, cmd), (pb.reference_tau, ref))
    )
    first = f"{START_POSTURE};time_scale={pb.time_scale!r};lead_in_s={pb.lead_in!r};tolerance_rad={tolerance!r}"
    lines = [",".join([WEBOTS_HEADER, *NAMES])]
    for k, i in enumerate(idx):
        label = first if k == 0 else "WalkStart" if i == pb.lead_index else f"Pose{k + 1}"
        lines.append(",".join([_stamp(int(i)), label, *(f"{x:.9f}" for x in cmd[i])]))
    path = write_text(path, "\n".join(lines) + "\n")
    return ExportReport.of_playback(path, "webots", pb, {"all": len(idx)}, worst, tolerance)


@dataclass(frozen=True, eq=False)
class WebotsMotion:
    """A parsed ``.motion`` file: joint ``names``, pose ``times`` (K,) s, ``pose_names``, ``values`` (K, n) rad."""

    names: tuple[str, ...]
    times: NDArray[np.float64]
    pose_names: tuple[str, ...]
    values: NDArray[np.float64]

    @property
    def meta(self) -> dict[str, float]:
        """The export parameters stored in the first pose name by :func:`export_webots` (empty if none)."""
        fields_ = self.pose_names[0].split(";")[1:]
        return {k: float(v) for k, v in (f.split("=", 1) for f in fields_ if "=" in f)}

    def sample(self, tau: ArrayLike) -> NDArray[np.float64]:
        """Angles (len(tau), n) at times τ (s) by Webots' linear interpolation between poses."""
        tau = np.asarray(tau)
        return np.stack([np.interp(tau, self.times, self.values[:, j]) for j in range(len(self.names))], axis=1)


def read_webots(path: str | Path) -> WebotsMotion:
    """Parse a Webots ``.motion`` file with the checks of Webots' own parser (header, version, increasing times,
    one value per joint); ``*`` (undefined) values are not accepted. Errors raise :class:`InvalidExportFile`."""
    path = Path(path)
    lines = [ln for ln in read_lines(path, InvalidExportFile) if ln.strip()]
    header = lines[0].split(",") if lines else []
    if header[:2] != WEBOTS_HEADER.split(",") or len(header) < 3:
        raise InvalidExportFile(f"{path}: first line must be '{WEBOTS_HEADER},<joint names>'")
    names = tuple(header[2:])
    times: list[int] = []
    labels: list[str] = []
    values: list[list[float]] = []
    for number, line in enumerate(lines[1:], start=2):
        cells = line.split(",")
        ms = _parse_stamp(cells[0])
        if ms < 0 or (times and ms <= times[-1]):
            raise InvalidExportFile(f"{path}, line {number}: time stamp {cells[0]!r} is malformed or not increasing")
        if len(cells) != len(names) + 2:
            raise InvalidExportFile(f"{path}, line {number}: {len(cells) - 2} values for {len(names)} joints")
        try:
            row = [float(c) for c in cells[2:]]
        except ValueError as exc:
            raise InvalidExportFile(f"{path}, line {number}: {exc}") from exc
        if not all(np.isfinite(row)):
            raise InvalidExportFile(f"{path}, line {number}: every joint value must be a finite angle (rad)")
        values.append(row)
        times.append(ms)
        labels.append(cells[1])
    if not times:
        raise InvalidExportFile(f"{path}: no pose")
    return WebotsMotion(names, np.asarray(times) / 1000, tuple(labels), np.asarray(values))


__all__ = ["WEBOTS_HEADER", "WebotsMotion", "export_webots", "read_webots"]
