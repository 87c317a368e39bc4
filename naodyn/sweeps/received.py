"""The rows of a chunk as they come back from where it ran, checked before anything uses them.

:func:`task` is what a worker runs: the rows of :func:`naodyn.sweeps.evaluate.evaluate_chunk` with the hash of the
spec the worker computed them for. :func:`check` takes what came back and returns its rows only if they are the
rows of the chunk that was sent — else :class:`~naodyn.errors.InvalidWorkerRows`, one line, and nothing of them is
used:

* the spec's hash is this spec's (the worker got the same spec, and its naodyn hashes it the same way);
* one :class:`~naodyn.sweeps.evaluate.Row` per case, in order, with the case's sample index, varied values and
  seed (the values this process drew: a worker cannot move a walk to other parameters);
* its outcome is one of the three a walk has: rejected (the gait's message, no metrics), diverged (no metrics), or
  run, with every metric of :data:`naodyn.sim.metrics.METRICS` of its type (a real, ``admissible`` a bool) and in
  range (finite; the errors and the torque ratio not negative).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from naodyn.errors import InvalidWorkerRows
from naodyn.sim.metrics import METRICS
from naodyn.sweeps import evaluate
from naodyn.sweeps.evaluate import Row
from naodyn.sweeps.spec import Case, Spec

#: The metrics that cannot be negative (the ZMP margin is negative outside the support polygon).
NOT_NEGATIVE = ("max_abs_error_rad", "rms_error_rad", "peak_tau_to_limit")
#: The longest refusal text of the gait a row may carry.
MAX_REJECTED = 2000


def task(cases: Sequence[Case], spec: Spec, max_samples: int | None = None, threads: int = 1) -> tuple[str, list[Row]]:
    """On a worker: (the spec's hash, :func:`~naodyn.sweeps.evaluate.evaluate_chunk` of the cases)."""
    return spec.hash, evaluate.evaluate_chunk(cases, spec, max_samples, threads)


def _exact(value: object, kind: type) -> bool:
    return type(value) is kind


def _metrics_problem(found: object) -> str | None:
    """What is wrong with a run walk's metrics, or None."""
    if not isinstance(found, dict) or sorted(found) != sorted(METRICS):
        return f"metrics {type(found).__name__} without exactly the keys {', '.join(METRICS)}"
    for name in METRICS:
        value = found[name]
        if name == "admissible":
            if not _exact(value, bool):
                return f"admissible = {value!r} is not True or False"
            continue
        if not _exact(value, float) or not math.isfinite(value):
            return f"{name} = {value!r} is not a finite real"
        if name in NOT_NEGATIVE and value < 0:
            return f"{name} = {value!r} is negative"
    return None


def _row_problem(case: Case, row: object) -> str | None:
    """What is wrong with ``row`` as the row of ``case``, or None."""
    if not _exact(row, Row):
        return f"a {type(row).__name__}, not a row"
    assert isinstance(row, Row)
    if not _exact(row.index, int) or row.index != case.index:
        return f"sample {row.index!r} where sample {case.index} was sent"
    if not (_exact(row.values, tuple) and [type(v) for v in row.values] == [type(v) for v in case.values]):
        return "varied values of other types than those sent"
    if row.values != case.values or not _exact(row.seed, int) or row.seed != case.seed:
        return "other varied values or seed than those sent"
    if row.rejected is not None:
        if not _exact(row.rejected, str) or not 0 < len(row.rejected) <= MAX_REJECTED:
            return f"a refusal that is not a text of 1 to {MAX_REJECTED} characters"
        if row.metrics is not None or row.diverged is not None:
            return "metrics or a divergence for a walk the gait refused"
        return None
    if not _exact(row.diverged, bool):
        return f"diverged = {row.diverged!r} is not True or False"
    if row.diverged:
        return None if row.metrics is None else "metrics for a walk that diverged"
    return _metrics_problem(row.metrics)


def check(spec: Spec, cases: Sequence[Case], outcome: Any) -> list[Row]:
    """The rows of ``outcome`` (what :func:`task` of ``cases`` sent back) if they are those of ``cases`` under
    ``spec`` (module docstring), else :class:`~naodyn.errors.InvalidWorkerRows` naming the first thing wrong."""
    where = f"the rows of samples {cases[0].index} to {cases[-1].index} that came back"
    if not (_exact(outcome, tuple) and len(outcome) == 2):
        raise InvalidWorkerRows(f"{where} are a {type(outcome).__name__}, not (spec hash, rows); nothing was used")
    digest, rows = outcome
    if digest != spec.hash:
        shown = digest[:12] + "…" if _exact(digest, str) else type(digest).__name__
        raise InvalidWorkerRows(
            f"{where} are for another spec (hash {shown}, this spec's is {spec.hash[:12]}…: does the worker run "
            "another naodyn?); nothing was used"
        )
    if not _exact(rows, list) or len(rows) != len(cases):
        count = len(rows) if isinstance(rows, list) else type(rows).__name__
        raise InvalidWorkerRows(f"{where} are {count} rows for {len(cases)} walks; nothing was used")
    for case, row in zip(cases, rows):
        problem = _row_problem(case, row)
        if problem is not None:
            raise InvalidWorkerRows(f"{where}: the row of sample {case.index} has {problem}; nothing was used")
    return rows
