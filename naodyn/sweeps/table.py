"""The rows of a sweep as CSV: the chunk files a sweep resumes from and ``sweep.csv``, one row per walk.

Columns: ``sample`` (the index), one per varied parameter with its unit (``gait.f_c [m]``; :attr:`Vary.column`),
``start.seed`` when ``start.perturb`` is varied (``naodyn walk --perturb X --seed S`` reruns the sample), the metrics
(:data:`naodyn.sim.metrics.METRICS`: ``max_abs_error_rad``, ``rms_error_rad``, ``peak_tau_to_limit``,
``zmp_min_margin_mm``, ``admissible``), ``diverged`` and ``rejected`` (the gait's reason for refusing the sample's
values, else empty). Reals are written with :func:`repr` (they read back exactly), booleans as ``True`` / ``False``;
a metric a walk does not have (rejected, diverged) is empty.

A chunk file, ``chunk-FIRST-LAST.csv``, holds the rows of a run of consecutive samples: a stamp line (the spec's
hash, the sample range and the SHA-256 of the rest of the file, :func:`stamp`), then the header and the rows.
``sweep.csv`` is the header and every row, in sample order: the same bytes however the rows were chunked.

**The one row check.** :func:`check_row` decides whether a :class:`~naodyn.sweeps.evaluate.Row` is one the sweep
could have produced for its case: the exact types (a ``Row``; an ``int`` sample index and seed; a tuple of varied
values of the case's types; ``float`` metrics and a ``bool`` ``admissible`` and ``diverged``; a refusal of 1 to
:data:`MAX_REJECTED` characters), the case's own sample index, varied values and seed, an outcome that is one of the
three a walk has (rejected: the gait's message, no divergence, no metrics; diverged: no metrics; run: exactly the
metrics of :data:`naodyn.sim.metrics.METRICS`), each metric finite and the errors and the torque ratio not
negative. It checks the rows evaluated, here or by a worker (:func:`naodyn.sweeps.received.check`, which checks the
envelope around them: the spec's hash, one row per case, in order), and the rows read back from a chunk file
(:func:`read_chunk`: each row's cells as a ``Row``, :func:`row_of_cells`, whose cells must then be exactly the ones
:func:`cells` writes for it).

**A chunk is trusted by its contents, not its name.** :func:`read_chunk` reads it only if it is a regular file (no
link, FIFO or device: :func:`naodyn.fileio.files.read_text`) of a bounded size, and uses it only if its stamp names
this spec and the samples of its name, its digest matches, its header is the spec's, it holds exactly one row per
sample of its range, in order, and every row passes :func:`check_row` and is written as naodyn writes it (each
real as :func:`repr` writes it). Anything else is damaged (:class:`~naodyn.errors.SweepMismatch`, the reason), and
the sweep runs its walks again (:mod:`naodyn.sweeps.run`).
"""

from __future__ import annotations

import csv
import hashlib
import io
import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from naodyn.errors import SweepMismatch
from naodyn.fileio.files import read_text
from naodyn.fileio.outputs import write_text
from naodyn.sim.metrics import METRICS
from naodyn.sweeps.evaluate import Row
from naodyn.sweeps.spec import Case, Spec

#: The name of a chunk file: its first and last sample index.
CHUNK_NAME = re.compile(r"chunk-(\d{6,})-(\d{6,})\.csv")
#: The stamp line of a chunk file (:func:`stamp`): the spec's hash, the samples, the SHA-256 of the rest.
STAMP = re.compile(r"# naodyn sweep chunk: spec ([0-9a-f]{64}), samples (\d+)-(\d+), sha256 ([0-9a-f]{64})\n")
#: The most bytes a chunk file may take per row (a row is a few hundred bytes; a gait's refusal is one line).
MAX_ROW_BYTES = 16_384
#: The metrics that cannot be negative; ``zmp_min_margin_mm`` is any finite real (negative outside the support
#: polygon), ``admissible`` a boolean.
NOT_NEGATIVE = ("max_abs_error_rad", "rms_error_rad", "peak_tau_to_limit")
#: The longest refusal text of the gait a row may carry.
MAX_REJECTED = 2000
#: The most characters of a wrong value a message shows.
_SHOWN = 40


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


def stamp(spec: Spec, first: int, last: int, body: str) -> str:
    """The first line of the chunk file of samples ``first`` … ``last`` whose rest is ``body``."""
    digest = hashlib.sha256(body.encode("utf-8")).hexdigest()
    return f"# naodyn sweep chunk: spec {spec.hash}, samples {first}-{last}, sha256 {digest}\n"


def write_chunk(folder: Path, spec: Spec, rows: Sequence[Row]) -> Path:
    """Write the rows of one chunk (consecutive samples) atomically into ``folder``; return the file's path."""
    first, last = rows[0].index, rows[-1].index
    body = _lines([header(spec), *(cells(spec, r) for r in rows)])
    return write_text(folder / chunk_name(first, last), stamp(spec, first, last, body) + body)


def chunk_files(folder: Path) -> dict[Path, range]:
    """The entries of ``folder`` named as chunk files, whatever they are (:func:`read_chunk` checks them), and the
    sample ranges their names claim (empty when the name's last sample is before its first)."""
    found = {}
    if folder.is_dir():
        for path in sorted(folder.iterdir()):
            m = CHUNK_NAME.fullmatch(path.name)
            if m:
                found[path] = range(int(m[1]), int(m[2]) + 1)
    return found


def _shown(value: object) -> str:
    """A wrong value in a message: its repr, at most :data:`_SHOWN` characters."""
    try:
        text = repr(value)
    except Exception:  # a value that cannot even say what it is
        text = f"a {type(value).__name__}"
    return text if len(text) <= _SHOWN else text[: _SHOWN - 1] + "…"


def _exact(value: object, kind: type) -> bool:
    return type(value) is kind


def _metrics_problem(found: object) -> str | None:
    """What is wrong with a run walk's metrics, or None."""
    if not isinstance(found, dict) or not _exact(found, dict) or set(found) != set(METRICS):
        return f"metrics {_shown(found)} without exactly the keys {', '.join(METRICS)}"
    for name in METRICS:
        value = found[name]
        if name == "admissible":
            if not _exact(value, bool):
                return f"admissible = {_shown(value)} is not True or False"
        elif not _exact(value, float) or not math.isfinite(value):
            return f"{name} = {_shown(value)} is not a finite real"
        elif name in NOT_NEGATIVE and value < 0:
            return f"{name} = {_shown(value)} is negative"
    return None


def _row_problem(case: Case, row: object) -> str | None:
    """What is wrong with ``row`` as the row of ``case`` (module docstring), or None."""
    if not _exact(row, Row):
        return f"a {type(row).__name__}, not a sweep row"
    assert isinstance(row, Row)
    if not _exact(row.index, int) or row.index != case.index:
        return f"sample {_shown(row.index)}, not sample {case.index}"
    if not (_exact(row.values, tuple) and [type(v) for v in row.values] == [type(v) for v in case.values]):
        return f"varied values {_shown(row.values)} of other types than the spec's {_shown(case.values)}"
    if row.values != case.values:
        return f"varied values {_shown(row.values)}; sample {case.index} of this spec has {_shown(case.values)}"
    if not _exact(row.seed, int) or row.seed != case.seed:
        return f"seed {_shown(row.seed)}; sample {case.index} of this spec has {case.seed}"
    if row.rejected is not None:
        if not _exact(row.rejected, str) or not 0 < len(row.rejected) <= MAX_REJECTED:
            return f"a refusal {_shown(row.rejected)} that is not a text of 1 to {MAX_REJECTED} characters"
        if row.metrics is not None or row.diverged is not None:
            return "metrics or a divergence for a walk the gait refused"
        return None
    if not _exact(row.diverged, bool):
        return f"diverged = {_shown(row.diverged)} is not True or False (nor a refusal of the gait)"
    if row.diverged:
        return None if row.metrics is None else "metrics for a walk that diverged"
    return _metrics_problem(row.metrics)


def check_row(case: Case, row: object) -> Row:
    """``row`` if it is one the sweep could have produced for ``case`` (module docstring: the one row check, of
    evaluated rows and of chunk files' rows alike), else :class:`~naodyn.errors.SweepMismatch` naming the first
    thing wrong."""
    problem = _row_problem(case, row)
    if problem is not None:
        raise SweepMismatch(problem)
    assert isinstance(row, Row)
    return row


def _parsed(name: str, cell: str) -> Any:
    """A chunk file's cell of a walk's outcome as the value it spells (:func:`check_row` judges it): None if empty,
    a bool for ``True`` / ``False`` in the boolean columns, a float for a real, else the text itself."""
    if not cell:
        return None
    if name in ("admissible", "diverged"):
        return {"True": True, "False": False}.get(cell, cell)
    try:
        return float(cell)
    except ValueError:
        return cell


def row_of_cells(spec: Spec, case: Case, row: Sequence[str]) -> Row:
    """The :class:`~naodyn.sweeps.evaluate.Row` a chunk file's ``row`` (CSV cells) spells for ``case``: the case's
    sample, varied values and seed (:func:`read_chunk` then requires the row's own cells to be those), the outcome
    parsed from its cells, unchecked (:func:`check_row`)."""
    head = header(spec)
    if len(row) != len(head):
        raise SweepMismatch(f"{len(row)} cells; the header has {len(head)}")
    found = dict(zip(head, row))
    metrics = {name: _parsed(name, found[name]) for name in METRICS if found[name]}
    return Row(
        case.index,
        case.values,
        case.seed,
        metrics or None,
        _parsed("diverged", found["diverged"]),
        found["rejected"] or None,
    )


def _checked_cells(spec: Spec, case: Case, row: Sequence[str]) -> list[str]:
    """A chunk file's ``row`` if it passes :func:`check_row` and is written as :func:`cells` writes it."""
    written = cells(spec, check_row(case, row_of_cells(spec, case, row)))
    given = len(header(spec)) - len(METRICS) - 2  # the sample, its varied values and seed
    for k, (name, cell, expected) in enumerate(zip(header(spec), row, written)):
        if cell != expected:
            raise SweepMismatch(
                f"{name} = {_shown(cell)}; sample {case.index} of this spec has {expected!r}"
                if k < given
                else f"{name} = {_shown(cell)} is not written as naodyn writes it ({_shown(expected)})"
            )
    return written


def read_chunk(path: Path, spec: Spec, cases: Sequence[Case]) -> list[list[str]]:
    """The rows of the chunk file ``path`` for ``spec`` (whose walks are ``cases``), checked (module docstring);
    a damaged chunk raises :class:`~naodyn.errors.SweepMismatch` naming the file and what is wrong."""
    m = CHUNK_NAME.fullmatch(path.name)
    if m is None:
        raise SweepMismatch(f"{path}: not a chunk file's name")
    first, last = int(m[1]), int(m[2])
    if not first <= last < len(cases):
        raise SweepMismatch(f"{path}: samples {first}-{last}; this spec has samples 0-{len(cases) - 1}")
    count = last - first + 1
    text = read_text(path, SweepMismatch, limit=(count + 2) * MAX_ROW_BYTES, kind="naodyn sweep chunk", follow=False)
    found = STAMP.match(text)
    if found is None:
        raise SweepMismatch(f"{path}: no naodyn sweep chunk stamp on its first line")
    body = text[found.end() :]
    if found[1] != spec.hash or (int(found[2]), int(found[3])) != (first, last):
        raise SweepMismatch(
            f"{path}: stamped for spec {found[1][:12]}…, samples {found[2]}-{found[3]}; not this "
            f"spec's ({spec.hash[:12]}…) samples {first}-{last}"
        )
    if stamp(spec, first, last, body) != found[0]:
        raise SweepMismatch(f"{path}: its rows do not match their SHA-256 (edited or damaged)")
    try:
        table = list(csv.reader(io.StringIO(body, newline="")))
    except csv.Error as exc:
        raise SweepMismatch(f"{path}: not CSV ({exc})") from exc
    if not table or table[0] != header(spec):
        raise SweepMismatch(f"{path}: its header is not this spec's")
    rows = table[1:]
    if len(rows) != count:
        raise SweepMismatch(f"{path}: {len(rows)} rows for the {count} samples {first}-{last}")
    checked = []
    for k, row in enumerate(rows):
        try:
            checked.append(_checked_cells(spec, cases[first + k], row))
        except SweepMismatch as exc:
            raise SweepMismatch(f"{path}: row {k + 1} (sample {first + k}): {exc}") from exc
    return checked


def write_sweep(path: Path, spec: Spec, rows: dict[int, list[str]]) -> list[list[str]]:
    """Write ``sweep.csv``: the header and ``rows`` (cells by sample: checked rows, one per walk of the spec), in
    sample order; return the rows."""
    if sorted(rows) != list(range(spec.count)):
        raise SweepMismatch(f"{len(rows)} checked rows for the {spec.count} walks of the spec; sweep.csv not written")
    ordered = [rows[i] for i in range(spec.count)]
    write_text(path, _lines([header(spec), *ordered]))
    return ordered
