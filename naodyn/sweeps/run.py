"""``naodyn.sweep`` and ``naodyn sweep``: a spec's walks in chunks, in memory or resumable into one folder.

:func:`rows` (``naodyn.sweep``) runs every walk of a spec and returns their rows, in memory: one dict per walk in
sample order, the columns of ``sweep.csv`` (:func:`naodyn.sweeps.table.header`) with their values (None where
``sweep.csv`` has an empty cell). By default in this process (``scheduler="inline"``).

:func:`run` (``naodyn sweep``) splits the walks that are not done yet into chunks of consecutive samples, runs them
where the scheduler says (:mod:`naodyn.sweeps.cluster`: in this process, on this machine's cores, or on a Dask cluster),
and writes each chunk's rows as soon as it completes — atomically, ``DIR/chunks/chunk-FIRST-LAST.csv``
(:mod:`naodyn.sweeps.table`) — so an interrupted sweep, rerun with the same spec and folder, runs only the samples no
complete chunk holds. Then it writes

* ``DIR/sweep.csv``: one row per walk in sample order (the same bytes however the walks were chunked, on whichever
  machine);
* ``DIR/sweep.png``: the metrics over the most influential parameters (:mod:`naodyn.sweeps.figure`);
* ``DIR/sweep.json``: the spec, its hash, the counts (walks, run now, reused, diverged, rejected, admissible), the
  best and worst walk by ``max_abs_error_rad``, the parameters' influence, the wall time and the files.

``sweep.json`` is written first (``"status": "incomplete"``, with the spec's hash) and marks the folder as a sweep's:
a folder that holds another spec's sweep is refused (:class:`~naodyn.errors.SweepMismatch`), and so is a non-empty
folder that is not a sweep's (:func:`naodyn.fileio.outputs.check_folder`). Every walk's references are estimated against
the sample cap before anything runs (:func:`naodyn.gait.patterns.reference_budget`).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from naodyn import validation
from naodyn.errors import SweepMismatch
from naodyn.fileio.outputs import check_folder, write_text
from naodyn.gait import patterns
from naodyn.sweeps import cluster, evaluate, figure, received, table
from naodyn.sweeps.evaluate import Row
from naodyn.sweeps.spec import FORMAT, MAX_WALKS, Case, Spec, load, parse

#: The file that marks a folder as a sweep's (and holds its hash).
MARKER = "sweep.json"
#: The most walks of one chunk (one Dask task, one batch) unless told otherwise (:func:`default_chunk`).
DEFAULT_CHUNK = 64


def default_chunk(walks: int, workers: int) -> int:
    """The chunk size when none is given: ``walks`` shared evenly by the ``workers`` processes, at most
    :data:`DEFAULT_CHUNK` — a batch large enough that the per-step NumPy work of the lockstep loop is spread over
    many walks, and one chunk per worker at least while there are walks for it."""
    return max(1, min(DEFAULT_CHUNK, -(-walks // workers)))


def check_budget(spec: Spec, cases: Sequence[Case]) -> None:
    """Refuse the sweep if any walk's references would exceed the sample cap, by arithmetic, before anything runs."""
    seen = set()
    for case in cases:
        key = tuple(sorted(evaluate.gait_overrides(spec, case).items()))
        if key not in seen:
            seen.add(key)
            raw = evaluate.raw_parameters(spec, case)
            patterns.reference_budget(raw, spec.walk.pattern, spec.walk.dt, spec.walk.steps)


def plan(cases: Sequence[Case], done: set[int], chunk: int) -> list[list[Case]]:
    """The cases not in ``done`` as chunks of at most ``chunk`` consecutive samples."""
    chunks: list[list[Case]] = []
    for case in cases:
        if case.index in done:
            continue
        last = chunks[-1] if chunks else None
        if last is not None and len(last) < chunk and last[-1].index == case.index - 1:
            last.append(case)
        else:
            chunks.append([case])
    return chunks


def _check_marker(out: Path, spec: Spec) -> None:
    """Refuse ``out`` if its ``sweep.json`` is another spec's (or not a sweep's)."""
    path = out / MARKER
    if not path.is_file():
        return
    try:
        found = json.loads(path.read_text(encoding="utf-8"))
        other = found["hash"] if found.get("format") == FORMAT else None
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise SweepMismatch(f"{path}: not the {MARKER} of a naodyn sweep ({exc}); give a new --out") from exc
    if other != spec.hash:
        raise SweepMismatch(
            f"{out} holds the sweep of another spec (hash {str(other)[:12]}…, this spec's is {spec.hash[:12]}…); "
            "valid: the same spec to resume it, or a new --out"
        )


def _chunk_size(chunk: int | None, todo: int, scheduler: str, workers: int | None) -> int:
    """The walks per chunk: ``chunk``, checked, or :func:`default_chunk` of the ``todo`` walks and the local workers
    (one worker for ``inline`` or an address)."""
    if chunk is None:
        chunk = default_chunk(todo, cluster.workers_for(workers, todo) if scheduler == "local" else 1)
    return validation.integer("chunk", chunk, low=1, high=MAX_WALKS)


def _evaluated(spec: Spec, chunks: list[list[Case]], chunk: int, client: Any) -> Iterator[list[Row]]:
    """The rows of each of ``chunks`` as it completes, on ``client`` (None: in this process, its batches on the
    cores as OpenMP threads) — the one evaluation of :func:`rows` and :func:`run`, each chunk's rows checked
    before they are used (:func:`naodyn.sweeps.received.check`)."""
    cap = validation.max_samples()  # the workers' cap: a context variable does not travel
    threads = cluster.workers_for(None, chunk) if client is None else 1  # inline: the cores, as OpenMP threads
    for i, outcome in cluster.map_chunks(received.task, (spec, cap, threads), chunks, client):
        yield received.check(spec, chunks[i], outcome)


def _spec(spec: Spec | dict[str, Any] | str | Path) -> Spec:
    """A :class:`~naodyn.sweeps.spec.Spec`, the table of one (:func:`naodyn.sweeps.spec.parse`) or the path of its
    TOML file (:func:`naodyn.sweeps.spec.load`)."""
    if isinstance(spec, Spec):
        return spec
    if isinstance(spec, (str, Path)):
        return load(spec)
    return parse(spec)  # a table, or InvalidSweepSpec naming what it is instead


def rows(
    spec: Spec | dict[str, Any] | str | Path,
    scheduler: str = "inline",
    workers: int | None = None,
    chunk: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    security: Any = None,
    dashboard: str | None = None,
) -> list[dict[str, Any]]:
    """``naodyn.sweep``: every walk of ``spec`` (a Spec, its table as a dict, or the path of a SPEC.toml), in
    memory, no files; one dict per walk in sample order (module docstring). ``scheduler``, ``workers``, ``chunk``,
    ``security`` and ``dashboard`` as for :func:`run`, but in this process by default; ``progress(done, total)``
    after each chunk."""
    spec = _spec(spec)
    cases = spec.cases()
    check_budget(spec, cases)
    chunk = _chunk_size(chunk, len(cases), scheduler, workers)
    chunks = plan(cases, set(), chunk)
    found: list[Row] = []
    with cluster.connect(scheduler, workers, len(chunks), security, dashboard) as client:
        for chunk_rows in _evaluated(spec, chunks, chunk, client):
            found.extend(chunk_rows)
            if progress is not None:
                progress(len(found), len(cases))
    head = table.header(spec)
    return [dict(zip(head, table.values(spec, row))) for row in sorted(found, key=lambda row: row.index)]


def run(
    spec: Spec,
    out: str | Path,
    scheduler: str = "local",
    workers: int | None = None,
    chunk: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    security: Any = None,
    dashboard: str | None = None,
) -> tuple[dict[str, Any], dict[str, Path]]:
    """Run the sweep into ``out`` (module docstring); return (``sweep.json``'s contents, name → path written).

    ``scheduler``: ``"inline"`` (this process; its batches on as many OpenMP threads as the machine has cores),
    ``"local"`` (``workers`` processes, default the cores, one thread each) or a Dask scheduler address;
    ``chunk``: walks per task (None: :func:`default_chunk` of the walks to run and the local workers, one worker for
    ``inline`` or an address); ``progress(done, total)`` is called with the walks done (reused included)
    after each chunk; ``security`` the :class:`distributed.Security` of a ``tls://`` address
    (:func:`naodyn.sweeps.security.load`; None: Dask's configuration); ``dashboard`` the ``HOST:PORT`` of the local
    cluster's dashboard (None: none) — :mod:`naodyn.sweeps.cluster`."""
    out = check_folder(out, "--out", marker=MARKER)
    cluster.check_scheduler(scheduler)
    cluster.check_workers(scheduler, workers)  # also when nothing is left to run (then no cluster starts)
    cases = spec.cases()
    check_budget(spec, cases)
    _check_marker(out, spec)
    start = time.perf_counter()
    folder = out / "chunks"
    done = {i for r in table.chunk_files(folder).values() for i in r if i < len(cases)}
    chunk = _chunk_size(chunk, len(cases) - len(done), scheduler, workers)
    chunks = plan(cases, done, chunk)
    total = len(cases)
    finished = len(done)
    # the scheduler first (an unreachable one leaves the folder as it was), then the marker, then the chunks
    opened = (scheduler, workers, len(chunks), security, dashboard) if chunks else ("inline",)
    with cluster.connect(*opened) as client:
        write_text(
            out / MARKER, _json({"format": FORMAT, "status": "incomplete", "hash": spec.hash, "spec": spec.as_dict()})
        )
        if progress is not None:
            progress(finished, total)
        for chunk_rows in _evaluated(spec, chunks, chunk, client):
            table.write_chunk(folder, spec, chunk_rows)
            finished += len(chunk_rows)
            if progress is not None:
                progress(finished, total)
    files = [p for p, r in table.chunk_files(folder).items() if r.start < total]
    rows = table.write_sweep(out / "sweep.csv", spec, files)
    header = table.header(spec)
    parameters = [v.column for v in spec.vary]
    figure.sweep_figure(header, rows, parameters, out / "sweep.png")
    report = _report(spec, header, rows, parameters)
    report.update(
        walks_run=sum(len(c) for c in chunks),
        walks_reused=len(done),
        chunk=chunk,
        chunks_run=len(chunks),
        scheduler=scheduler,
        wall_time_s=time.perf_counter() - start,
    )
    names = ["sweep.csv", "sweep.png", MARKER]
    report["files"] = {name: str(out / name) for name in names}
    write_text(out / MARKER, _json(report))
    return report, {name: out / name for name in names}


def _json(data: dict[str, Any]) -> str:
    return json.dumps(data, indent=2, allow_nan=False) + "\n"


def _value(cell: str) -> int | float | str:
    """A parameter's CSV cell as the number it spells (or the name: ``gait.first_support``)."""
    for kind in (int, float):
        try:
            return kind(cell)
        except ValueError:
            pass
    return cell


def _report(spec: Spec, header: list[str], rows: list[list[str]], parameters: list[str]) -> dict[str, Any]:
    """The counts, best and worst walk (by ``max_abs_error_rad``) and the parameters' influence of a sweep."""
    col = {name: i for i, name in enumerate(header)}
    ran = [r for r in rows if r[col[figure.RANKED_BY]]]
    errors = [float(r[col[figure.RANKED_BY]]) for r in ran]

    def walk(k: int) -> dict[str, Any]:
        r = ran[k]
        return {"sample": int(r[0]), **{p: _value(r[col[p]]) for p in parameters}, figure.RANKED_BY: errors[k]}

    columns = {name: figure.numbers([r[i] for r in rows]) for name, i in col.items() if name in parameters}
    columns[figure.RANKED_BY] = figure.numbers([r[col[figure.RANKED_BY]] for r in rows])
    influence = [[p, None if math.isnan(rho) else rho] for p, rho in figure.influence(columns, parameters)]
    finite = [k for k, e in enumerate(errors) if math.isfinite(e)]
    return {
        "format": FORMAT,
        "status": "complete",
        "hash": spec.hash,
        "spec": spec.as_dict(),
        "walks": len(rows),
        "diverged": sum(r[col["diverged"]] == "True" for r in rows),
        "rejected": sum(bool(r[col["rejected"]]) for r in rows),
        "admissible": sum(r[col["admissible"]] == "True" for r in rows),
        "best": walk(min(finite, key=lambda k: errors[k])) if finite else None,
        "worst": walk(max(finite, key=lambda k: errors[k])) if finite else None,
        "influence_on": figure.RANKED_BY,
        "influence": influence,
    }
