"""The rows of a sweep as CSV: the chunk files a sweep resumes from and ``sweep.csv``, one row per walk.

Columns: ``sample`` (the index), one per varied parameter with its unit (``gait.f_c [m]``; :attr:`Vary.column`),
``start.seed`` when ``start.perturb`` is varied (``naodyn walk --perturb X --seed S`` reruns the sample), the metrics
(:data:`naodyn.sim.metrics.METRICS`: ``max_abs_error_rad``, ``rms_error_rad``, ``peak_tau_to_limit``,
``zmp_min_margin_mm``, ``admissible``), ``diverged`` and ``rejected`` (the gait's reason for refusing the sample's
values, else empty). Reals are written with :func:`repr` (they read back exactly), booleans as ``True`` / ``False``;
a metric a walk does not have (rejected, diverged) is empty.

A chunk file holds the header and the rows of a run of consecutive samples, ``chunk-FIRST-LAST.csv``; ``sweep.csv``
is the header and every row, in sample order: the same bytes however the rows were chunked.
"""

from __future__ import annotations

import csv
import io
import re
from collections.abc import Sequence
from pathlib import Path

from naodyn.fileio.outputs import write_text
from naodyn.sim.metrics import METRICS
from naodyn.sweeps.evaluate import Row
from naodyn.sweeps.spec import Spec

#: The name of a chunk file: its first and last sample index.
CHUNK_NAME = re.compile(r"chunk-(\d{6,})-(\d{6,})\.csv")


def chunk_name(first: int, last: int) -> str:
    """The file name of the chunk of samples ``first`` … ``last``."""
    return f"chunk-{first:06d}-{last:06d}.csv"


def header(spec: Spec) -> list[str]:
    """The CSV header of the spec's rows (module docstring)."""
    seed = ["start.seed"] if any(v.key == "start.perturb" for v in spec.vary) else []
    return ["sample", *(v.column for v in spec.vary), *seed, *METRICS, "diverged", "rejected"]


def _cell(x: object) -> str:
    if x is None:
        return ""
    if isinstance(x, float):
        return repr(x)
    return str(x)


def values(spec: Spec, row: Row) -> list[object]:
    """The values of ``row``, in :func:`header` order (None: a metric the walk does not have, no refusal)."""
    seed = [row.seed] if any(v.key == "start.perturb" for v in spec.vary) else []
    metrics = [None] * len(METRICS) if row.metrics is None else [row.metrics[m] for m in METRICS]
    return [row.index, *row.values, *seed, *metrics, row.diverged, row.rejected]


def cells(spec: Spec, row: Row) -> list[str]:
    """The CSV cells of ``row``, in :func:`header` order."""
    return [_cell(x) for x in values(spec, row)]


def _lines(rows: Sequence[Sequence[str]]) -> str:
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerows(rows)
    return out.getvalue()


def write_chunk(folder: Path, spec: Spec, rows: Sequence[Row]) -> Path:
    """Write the rows of one chunk (consecutive samples) atomically into ``folder``; return the file's path."""
    path = folder / chunk_name(rows[0].index, rows[-1].index)
    return write_text(path, _lines([header(spec), *(cells(spec, r) for r in rows)]))


def chunk_files(folder: Path) -> dict[Path, range]:
    """The complete chunk files in ``folder`` (written whole by :func:`write_chunk`) and their sample ranges."""
    found = {}
    if folder.is_dir():
        for path in sorted(folder.iterdir()):
            m = CHUNK_NAME.fullmatch(path.name)
            if m:
                found[path] = range(int(m[1]), int(m[2]) + 1)
    return found


def read_rows(path: Path) -> tuple[list[str], list[list[str]]]:
    """The header and rows of a chunk file or ``sweep.csv``."""
    with path.open(newline="", encoding="utf-8") as f:
        table = list(csv.reader(f))
    return table[0], table[1:]


def write_sweep(path: Path, spec: Spec, files: Sequence[Path]) -> list[list[str]]:
    """Write ``sweep.csv``: the header and the rows of every chunk file, in sample order; return the rows."""
    rows = [r for p in files for r in read_rows(p)[1]]
    rows.sort(key=lambda r: int(r[0]))
    write_text(path, _lines([header(spec), *rows]))
    return rows
