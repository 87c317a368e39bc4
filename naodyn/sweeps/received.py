"""The rows of a chunk as they come back from where it ran, checked before anything uses them.

:func:`task` is what a worker runs (and what runs in this process for ``inline``): the rows of
:func:`naodyn.sweeps.evaluate.evaluate_chunk` with the hash of the spec it computed them for. :func:`check` takes
what came back and returns its rows only if they are the rows of the chunk that was sent — else
:class:`~naodyn.errors.InvalidWorkerRows`, one line, and nothing of them is used. It checks the envelope:

* a pair (spec hash, list of rows);
* the spec's hash is this spec's (the worker got the same spec, and its naodyn hashes it the same way);
* one row per case, in order;

and each row by the sweep's one row check, :func:`naodyn.sweeps.table.check_row` (the same as a chunk file's rows:
exact types, the case's sample index, varied values and seed — the values this process drew, so that a worker
cannot move a walk to other parameters — a consistent outcome, every metric finite and in range).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from naodyn.errors import InvalidWorkerRows, SweepMismatch
from naodyn.sweeps import evaluate, table
from naodyn.sweeps.evaluate import Row
from naodyn.sweeps.spec import Case, Spec


def task(cases: Sequence[Case], spec: Spec, max_samples: int | None = None, threads: int = 1) -> tuple[str, list[Row]]:
    """On a worker: (the spec's hash, :func:`~naodyn.sweeps.evaluate.evaluate_chunk` of the cases)."""
    return spec.hash, evaluate.evaluate_chunk(cases, spec, max_samples, threads)


def check(spec: Spec, cases: Sequence[Case], outcome: Any) -> list[Row]:
    """The rows of ``outcome`` (what :func:`task` of ``cases`` sent back) if they are those of ``cases`` under
    ``spec`` (module docstring), else :class:`~naodyn.errors.InvalidWorkerRows` naming the first thing wrong."""
    where = f"the rows of samples {cases[0].index} to {cases[-1].index} that came back"
    if not (type(outcome) is tuple and len(outcome) == 2):
        raise InvalidWorkerRows(f"{where} are a {type(outcome).__name__}, not (spec hash, rows); nothing was used")
    digest, rows = outcome
    if type(digest) is not str or digest != spec.hash:
        shown = digest[:12] + "…" if type(digest) is str else type(digest).__name__
        raise InvalidWorkerRows(
            f"{where} are for another spec (hash {shown}, this spec's is {spec.hash[:12]}…: does the worker run "
            "another naodyn?); nothing was used"
        )
    if type(rows) is not list or len(rows) != len(cases):
        count = len(rows) if type(rows) is list else type(rows).__name__
        raise InvalidWorkerRows(f"{where} are {count} rows for {len(cases)} walks; nothing was used")
    for case, row in zip(cases, rows):
        try:
            table.check_row(case, row)
        except SweepMismatch as exc:
            raise InvalidWorkerRows(f"{where}: the row of sample {case.index}: {exc}; nothing was used") from None
    return rows
