"""The dense motion as a table, for analysis (no limit check): CSV (:func:`export_csv`: ``t [s]``, ``support``,
one ``NAME [rad]`` column per leg joint) and NumPy ``.npz`` (:func:`export_npz`: ``t`` s, ``angles`` rad,
``names``, ``support``), and their readers into a :class:`~naodyn.io.motion.Motion`."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from naodyn.errors import InvalidExportFile, NaodynError
from naodyn.fileio.files import NpzFields, read_arrays, read_lines
from naodyn.fileio.outputs import atomic_file
from naodyn.io.motion import Motion
from naodyn.io.report import ExportReport
from naodyn.models.nao_h25 import LEG_JOINTS
from naodyn.validation import SUPPORTS

#: The ``format`` of an ``.npz`` table and the tag of a CSV table's first comment line.
TABLE_FORMAT = "naodyn-joint-table"

_CSV_COLUMNS = ["t [s]", "support", *(f"{n} [rad]" for n in LEG_JOINTS)]
_UNITS = ("t: s", "angles: rad")


def export_csv(motion: Motion, path: str | Path) -> ExportReport:
    """Write the dense motion as CSV: comment lines (``#``: source, units), then the header ``t [s],support,
    <NAME> [rad] …`` (``LEG_JOINTS`` order) and one row per sample (t to 1 µs, angles to 1 nrad).
    No limit check: the table is for analysis."""
    path = Path(path)
    with atomic_file(path) as tmp, tmp.open("w", newline="", encoding="utf-8") as f:
        f.write(f"# {TABLE_FORMAT} v1: {motion.source}\n")
        f.write("# time in s; leg joint angles in rad, NAOqi names and signs; support = support foot\n")
        writer = csv.writer(f)
        writer.writerow(_CSV_COLUMNS)
        for t, side, row in zip(motion.t, motion.support, motion.angles):
            writer.writerow([f"{t:.6f}", side, *(f"{x:.9f}" for x in row)])
    return ExportReport.of_motion(path, "csv", motion)


def read_csv(path: str | Path) -> Motion:
    """Parse a CSV written by :func:`export_csv` into a :class:`~naodyn.io.motion.Motion`. Checked: UTF-8 text, the
    header, then rows of exactly one time, one support side ("right"/"left") and 12 angles, every number finite,
    at least 2 rows, times strictly increasing; an error names the file, the line and the column."""
    path = Path(path)
    lines = read_lines(path, InvalidExportFile)
    tagged = lines and lines[0].startswith(f"# {TABLE_FORMAT}") and ": " in lines[0]
    source = lines[0].split(": ", 1)[1] if tagged else ""
    rows = []
    for number, line in enumerate(lines, start=1):
        if line.startswith("#"):
            continue
        try:
            cells = next(csv.reader([line], strict=True), [])
        except csv.Error as exc:
            raise InvalidExportFile(f"{path}, line {number}: not a CSV row ({exc})") from exc
        rows.append((number, cells))
    if not rows or rows[0][1] != _CSV_COLUMNS:
        raise InvalidExportFile(f"{path}: header must be {','.join(_CSV_COLUMNS)}")
    t: list[float] = []
    support: list[str] = []
    angles: list[list[float]] = []
    for number, cells in rows[1:]:
        if len(cells) != len(_CSV_COLUMNS):
            expected = len(_CSV_COLUMNS)
            raise InvalidExportFile(f"{path}, line {number}: {len(cells)} cells; expected {expected} (the header's)")
        values: list[float] = []
        for column, cell in zip(_CSV_COLUMNS, cells):
            if column == "support":
                if cell not in SUPPORTS:
                    raise InvalidExportFile(
                        f"{path}, line {number}, column 'support': {cell!r}; valid: {', '.join(map(repr, SUPPORTS))}"
                    )
                continue
            value = _finite(cell)
            if value is None:
                raise InvalidExportFile(f"{path}, line {number}, column {column!r}: {cell!r} is not a finite number")
            values.append(value)
        t.append(values[0])
        support.append(cells[1])
        angles.append(values[1:])
    if len(t) < 2:
        raise InvalidExportFile(f"{path}: {len(t)} rows; a joint table has at least 2")
    for k in range(1, len(t)):
        if t[k] <= t[k - 1]:
            raise InvalidExportFile(
                f"{path}, line {rows[k + 1][0]}, column 't [s]': {t[k]!r} s <= {t[k - 1]!r} s of the row before; "
                "times must be strictly increasing"
            )
    return _motion(path, np.array(t), np.array(support), np.array(angles), source)


def _finite(cell: str) -> float | None:
    """The finite number a CSV cell spells, or None."""
    try:
        x = float(cell)
    except ValueError:
        return None
    return x if math.isfinite(x) else None


def _motion(path: Path, t: np.ndarray, support: np.ndarray, angles: np.ndarray, source: str) -> Motion:
    """The motion of checked arrays (a failing check of Motion's own is reported with the file)."""
    try:
        return Motion(t, support, angles, source)
    except NaodynError as exc:
        raise InvalidExportFile(f"{path}: {exc}") from exc


def export_npz(motion: Motion, path: str | Path) -> ExportReport:
    """Write the dense motion as ``.npz`` (exactly at ``path``): ``t`` (N,) s, ``angles`` (N, 12) rad, ``names``
    (``LEG_JOINTS``), ``support`` (N,), ``units``, ``source``, ``format``, ``version``. No limit
    check."""
    path = Path(path)
    with atomic_file(path) as tmp, tmp.open("wb") as f:
        np.savez_compressed(
            f,
            format=TABLE_FORMAT,
            version=1,
            t=motion.t,
            angles=motion.angles,
            names=np.array(LEG_JOINTS),
            support=motion.support.astype(str),
            units=np.array(_UNITS),
            source=motion.source,
        )
    return ExportReport.of_motion(path, "npz", motion)


def read_npz(path: str | Path) -> Motion:
    """Parse an ``.npz`` written by :func:`export_npz` into a :class:`~naodyn.io.motion.Motion`. Every field is
    checked: ``format`` and ``version`` (1), ``names`` (``LEG_JOINTS``), ``units``, ``source``
    (text), ``t`` (N,) finite and strictly increasing with N >= 2, ``angles`` (N, 12) finite, ``support`` (N,)
    "right"/"left"; an error names the file and the field."""
    path = Path(path)
    arrays = read_arrays(path, InvalidExportFile)
    f = NpzFields(path, arrays, InvalidExportFile)
    fmt = arrays.get("format")
    if fmt is None or fmt.shape != () or fmt.dtype.kind != "U" or str(fmt) != TABLE_FORMAT:
        raise InvalidExportFile(f"{path}: not a naodyn joint table (field 'format' must be {TABLE_FORMAT!r})")
    version = f.integer("version", " (the table version, 1)")
    if version != 1:
        raise f.fail("version", f"= {version}: this naodyn reads joint tables of version 1")
    names = f.texts("names", (len(LEG_JOINTS),), LEG_JOINTS, "the 12 leg joints")
    if tuple(names) != LEG_JOINTS:
        raise f.fail("names", f"must be {', '.join(LEG_JOINTS)} in this order")
    units = f.texts("units", (len(_UNITS),), _UNITS, "the units of t and angles")
    if tuple(units) != _UNITS:
        raise f.fail("units", f"must be {', '.join(map(repr, _UNITS))}")
    source = f.text("source")
    t = f.times()
    n = t.shape[0]
    angles = f.reals("angles", (n, len(LEG_JOINTS)), f"N = {n} samples of t, 12 leg joint angles, rad")
    support = f.texts("support", (n,), SUPPORTS, "support foot, one per sample of t")
    return _motion(path, t, support, angles, source)


__all__ = ["TABLE_FORMAT", "export_csv", "export_npz", "read_csv", "read_npz"]
