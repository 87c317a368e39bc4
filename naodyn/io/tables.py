"""The dense motion as a table, for analysis (no limit check): CSV (:func:`export_csv`: ``t [s]``, ``support``,
one ``NAME [rad]`` column per leg joint) and NumPy ``.npz`` (:func:`export_npz`: ``t`` s, ``angles`` rad,
``names``, ``support``), and their readers into a :class:`~naodyn.io.motion.Motion`."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from naodyn.errors import InvalidExportFile
from naodyn.io.files import read_arrays, read_lines
from naodyn.io.motion import NAMES, Motion
from naodyn.io.outputs import atomic_file
from naodyn.io.report import ExportReport

#: The ``format`` of an ``.npz`` table and the tag of a CSV table's first comment line.
TABLE_FORMAT = "naodyn-joint-table"

_CSV_COLUMNS = ["t [s]", "support", *(f"{n} [rad]" for n in NAMES)]


def export_csv(motion: Motion, path: str | Path) -> ExportReport:
    """Write the dense motion as CSV: comment lines (``#``: source, units), then the header ``t [s],support,
    <NAME> [rad] …`` (:data:`~naodyn.io.motion.NAMES` order) and one row per sample (t to 1 µs, angles to 1 nrad).
    No limit check: the table is for analysis."""
    path = Path(path)
    with atomic_file(path) as tmp, tmp.open("w", newline="") as f:
        f.write(f"# {TABLE_FORMAT} v1: {motion.source}\n")
        f.write("# time in s; leg joint angles in rad, NAOqi names and signs; support = support foot\n")
        writer = csv.writer(f)
        writer.writerow(_CSV_COLUMNS)
        for t, side, row in zip(motion.t, motion.support, motion.angles):
            writer.writerow([f"{t:.6f}", side, *(f"{x:.9f}" for x in row)])
    return ExportReport.of_motion(path, "csv", motion)


def read_csv(path: str | Path) -> Motion:
    """Parse a CSV written by :func:`export_csv` into a :class:`~naodyn.io.motion.Motion`."""
    path = Path(path)
    text = read_lines(path, InvalidExportFile)
    source = text[0].split(": ", 1)[1] if text and text[0].startswith(f"# {TABLE_FORMAT}") else ""
    rows = list(csv.reader(ln for ln in text if not ln.startswith("#")))
    if not rows or rows[0] != _CSV_COLUMNS:
        raise InvalidExportFile(f"{path}: header must be {','.join(_CSV_COLUMNS)}")
    try:
        t = np.array([float(r[0]) for r in rows[1:]])
        angles = np.array([[float(x) for x in r[2:]] for r in rows[1:]])
    except (ValueError, IndexError) as exc:
        raise InvalidExportFile(f"{path}: {exc}") from exc
    return Motion(t, np.array([r[1] for r in rows[1:]]), angles, source)


def export_npz(motion: Motion, path: str | Path) -> ExportReport:
    """Write the dense motion as ``.npz`` (exactly at ``path``): ``t`` (N,) s, ``angles`` (N, 12) rad, ``names``
    (:data:`~naodyn.io.motion.NAMES`), ``support`` (N,), ``units``, ``source``, ``format``, ``version``. No limit
    check."""
    path = Path(path)
    with atomic_file(path) as tmp, tmp.open("wb") as f:
        np.savez_compressed(
            f,
            format=TABLE_FORMAT,
            version=1,
            t=motion.t,
            angles=motion.angles,
            names=np.array(NAMES),
            support=motion.support.astype(str),
            units=np.array(["t: s", "angles: rad"]),
            source=motion.source,
        )
    return ExportReport.of_motion(path, "npz", motion)


def read_npz(path: str | Path) -> Motion:
    """Parse an ``.npz`` written by :func:`export_npz` into a :class:`~naodyn.io.motion.Motion`."""
    path = Path(path)
    arrays = read_arrays(path, InvalidExportFile)
    if str(arrays.get("format", "")) != TABLE_FORMAT:
        raise InvalidExportFile(f"{path}: not a naodyn joint table (format {TABLE_FORMAT!r})")
    if tuple(arrays.get("names", ())) != NAMES:
        raise InvalidExportFile(f"{path}: joint names must be {', '.join(NAMES)}")
    missing = [k for k in ("t", "support", "angles", "source") if k not in arrays]
    if missing:
        raise InvalidExportFile(f"{path}: missing array {missing[0]!r}")
    return Motion(arrays["t"], arrays["support"], arrays["angles"], str(arrays["source"]))


__all__ = ["TABLE_FORMAT", "export_csv", "export_npz", "read_csv", "read_npz"]
