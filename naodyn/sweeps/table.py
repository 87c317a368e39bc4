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

**A chunk is trusted by its contents, not its name.** :func:`read_chunk` reads it only if it is a regular file (no
link, FIFO or device: :func:`naodyn.fileio.files.read_text`) of a bounded size, and uses it only if its stamp names
this spec and the samples of its name, its digest matches, its header is the spec's, it holds exactly one row per
sample of its range, in order, and every row is one the sweep could have written (:func:`check_row`: the sample's
own varied values and seed, each metric a real in its range written as :func:`repr` writes it, the outcome
consistent). Anything else is damaged (:class:`~naodyn.errors.SweepMismatch`, the reason), and the sweep runs its
walks again (:mod:`naodyn.sweeps.run`).
"""

from __future__ import annotations

import csv
import hashlib
import io
import re
from collections.abc import Sequence
from pathlib import Path

from naodyn import validation
from naodyn.errors import NaodynError, SweepMismatch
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
#: The metrics that are non-negative reals; ``zmp_min_margin_mm`` is any finite real, ``admissible`` a boolean.
_NON_NEGATIVE = ("max_abs_error_rad", "rms_error_rad", "peak_tau_to_limit")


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


def _real(cell: str, name: str, low: float | None) -> None:
    """Refuse a metric's cell that is not a finite real (at least ``low``) as :func:`repr` writes it."""
    try:
        x = float(cell)
    except ValueError:
        raise SweepMismatch(f"{name} = {cell[:40]!r} is not a real number") from None
    validation.real(name, x, low=low)  # finite, in range
    if repr(x) != cell:
        raise SweepMismatch(f"{name} = {cell[:40]!r} is not written as naodyn writes reals ({x!r})")


def check_row(spec: Spec, case: Case, row: Sequence[str]) -> None:
    """Refuse ``row`` (CSV cells) unless it is one the sweep could have written for ``case`` (module docstring)."""
    head = header(spec)
    if len(row) != len(head):
        raise SweepMismatch(f"{len(row)} cells; the header has {len(head)}")
    own = cells(spec, Row(case.index, case.values, case.seed, None, None, None))
    given = len(head) - len(METRICS) - 2  # the sample, its varied values and seed
    for name, cell, expected in zip(head[:given], row[:given], own[:given]):
        if cell != expected:
            raise SweepMismatch(f"{name} = {cell[:40]!r}; sample {case.index} of this spec has {expected!r}")
    found = dict(zip(head[given:], row[given:]))
    diverged, rejected = found["diverged"], found["rejected"]
    ran = diverged == "False" and not rejected
    if diverged not in ("True", "False", "") or (diverged == "") != bool(rejected):
        raise SweepMismatch(
            f"diverged = {diverged!r} with rejected = {rejected[:40]!r}; valid: True or False, or "
            "empty for a rejected walk"
        )
    for name in METRICS:
        if not ran:
            if found[name]:
                raise SweepMismatch(f"{name} = {found[name][:40]!r} for a walk that did not run to its end")
        elif name == "admissible":
            validation.choice(name, found[name], ("True", "False"))
        else:
            _real(found[name], name, 0.0 if name in _NON_NEGATIVE else None)


def checked_cells(spec: Spec, chunk: Sequence[Case], rows: object) -> dict[int, list[str]]:
    """The cells of the rows evaluated for the cases ``chunk`` (in this process or by a worker), by sample: one
    :class:`~naodyn.sweeps.evaluate.Row` per case, in order, each checked as a chunk file's row
    (:func:`check_row`); else :class:`~naodyn.errors.SweepMismatch` naming the samples and what is wrong."""
    where = f"the rows of samples {chunk[0].index}-{chunk[-1].index}"
    if not isinstance(rows, list) or not all(type(r) is Row for r in rows):
        raise SweepMismatch(f"{where} came back as {type(rows).__name__}; valid: a list of naodyn sweep rows")
    if [r.index for r in rows] != [c.index for c in chunk]:
        raise SweepMismatch(f"{where}: {len(rows)} rows came back, not one per sample in order; valid: {len(chunk)}")
    found = {}
    for case, row in zip(chunk, rows):
        try:
            found[case.index] = cells(spec, row)
            check_row(spec, case, found[case.index])
        except NaodynError as exc:
            raise SweepMismatch(f"the row of sample {case.index}: {exc}") from exc
        except (TypeError, KeyError, AttributeError, ValueError) as exc:  # a row of the wrong shape or types
            raise SweepMismatch(f"the row of sample {case.index} is not a sweep row ({type(exc).__name__})") from exc
    return found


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
    for k, row in enumerate(rows):
        try:
            check_row(spec, cases[first + k], row)
        except NaodynError as exc:
            raise SweepMismatch(f"{path}: row {k + 1} (sample {first + k}): {exc}") from exc
    return rows


def write_sweep(path: Path, spec: Spec, rows: dict[int, list[str]]) -> list[list[str]]:
    """Write ``sweep.csv``: the header and ``rows`` (cells by sample: checked rows, one per walk of the spec), in
    sample order; return the rows."""
    if sorted(rows) != list(range(spec.count)):
        raise SweepMismatch(f"{len(rows)} checked rows for the {spec.count} walks of the spec; sweep.csv not written")
    ordered = [rows[i] for i in range(spec.count)]
    write_text(path, _lines([header(spec), *ordered]))
    return ordered
