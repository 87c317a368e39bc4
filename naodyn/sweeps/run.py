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

**One run per folder, nothing lost, nothing mixed.** The sweep takes the folder's exclusive lock
(:mod:`naodyn.sweeps.lock`) before it reads or writes anything in it: a second sweep into the same folder meanwhile
is refused. ``sweep.json`` marks the folder as a sweep's, with the spec's hash: a folder that holds another spec's
sweep is refused (:class:`~naodyn.errors.SweepMismatch`), and so is a non-empty folder that is not a sweep's
(:func:`naodyn.fileio.outputs.check_folder`); a new folder gets ``"status": "incomplete"`` before its first chunk,
and an earlier ``sweep.json`` is left as it is until the new result replaces it. Every chunk file is checked before
it is used (:func:`naodyn.sweeps.table.read_chunk`: its stamp, digest, header, rows); a damaged one is removed and its
walks run again (``sweep.json`` lists it, with the reason); every row evaluated, here or by a worker, comes back
with the spec's hash and is checked by the same row check before it is written (:func:`naodyn.sweeps.received.check`,
:func:`naodyn.sweeps.table.check_row`: a bad one is refused, :class:`~naodyn.errors.InvalidWorkerRows`). ``sweep.csv``,
``sweep.png`` and ``sweep.json`` are written only from a complete set of checked rows, each file whole
(:mod:`naodyn.fileio.outputs`): a rerun that fails or is interrupted (Ctrl-C) leaves them as they were.

**Bounded before it starts.** Every walk's references are estimated against the sample cap before anything runs
(:func:`naodyn.gait.patterns.reference_budget`), and so is each chunk's batch, whose walks are in memory together
(:func:`check_batches`); the default chunk size keeps within the cap.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from naodyn import validation
from naodyn.errors import OutputNotWritable, SweepMismatch
from naodyn.fileio.files import read_text
from naodyn.fileio.outputs import check_folder, write_text
from naodyn.gait import patterns
from naodyn.sim import chain as sim_chain
from naodyn.sweeps import cluster, evaluate, figure, lock, received, table
from naodyn.sweeps.evaluate import Row
from naodyn.sweeps.spec import FORMAT, MAX_WALKS, Case, Spec, load, parse

#: The file that marks a folder as a sweep's (and holds its hash).
MARKER = "sweep.json"
#: The most walks of one chunk (one Dask task, one batch) unless told otherwise (:func:`default_chunk`).
DEFAULT_CHUNK = 64
#: The largest ``sweep.json`` read back (a sweep's is a few kB).
MAX_MARKER_BYTES = 2**24


def default_chunk(walks: int, workers: int) -> int:
    """The chunk size when none is given: ``walks`` shared evenly by the ``workers`` processes, at most
    :data:`DEFAULT_CHUNK` — a batch large enough that the per-step NumPy work of the lockstep loop is spread over
    many walks, and one chunk per worker at least while there are walks for it."""
    return max(1, min(DEFAULT_CHUNK, -(-walks // workers)))


def check_budget(spec: Spec, cases: Sequence[Case]) -> dict[int, int]:
    """Refuse the sweep if any walk's references would exceed the sample cap, by arithmetic, before anything runs;
    return the samples of each case's walk, by sample index."""
    per_gait: dict[tuple[tuple[str, Any], ...], int] = {}
    samples = {}
    for case in cases:
        key = tuple(sorted(evaluate.gait_overrides(spec, case).items()))
        if key not in per_gait:
            raw = evaluate.raw_parameters(spec, case)
            per_gait[key] = patterns.reference_budget(raw, spec.walk.pattern, spec.walk.dt, spec.walk.steps)
        samples[case.index] = per_gait[key]
    return samples


def check_batches(chunks: Sequence[Sequence[Case]], samples: dict[int, int], chunk: int) -> None:
    """Refuse the sweep if the batch of any of ``chunks`` — its walks simulated together, K walks × their samples —
    would exceed the sample cap (``samples``: of each walk, :func:`check_budget`), before anything runs."""
    for c in chunks:
        validation.sample_budget(
            f"a batch of {len(c):,} walks of a sweep (--chunk {chunk}; its walks are in memory together, a smaller "
            "--chunk needs less)",
            sum(samples[case.index] for case in c),
            sim_chain.BYTES_PER_SAMPLE,
        )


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


def _check_marker(out: Path, spec: Spec) -> bool:
    """Refuse ``out`` if its ``sweep.json`` is another spec's (or not a sweep's); whether it has one."""
    path = out / MARKER
    if not os.path.lexists(path):
        return False
    text = read_text(path, SweepMismatch, limit=MAX_MARKER_BYTES, kind=f"{MARKER} of a naodyn sweep", follow=False)
    try:
        found = json.loads(text)
        other = found["hash"] if found.get("format") == FORMAT else None
    except (ValueError, KeyError, TypeError, AttributeError, RecursionError) as exc:
        raise SweepMismatch(f"{path}: not the {MARKER} of a naodyn sweep ({exc}); give a new --out") from exc
    if other != spec.hash:
        raise SweepMismatch(
            f"{out} holds the sweep of another spec (hash {str(other)[:12]}…, this spec's is {spec.hash[:12]}…); "
            "valid: the same spec to resume it, or a new --out"
        )
    return True


def _load_chunks(folder: Path, spec: Spec, cases: Sequence[Case]) -> tuple[dict[int, list[str]], dict[Path, str]]:
    """The checked rows of the chunk files in ``folder`` (:func:`naodyn.sweeps.table.read_chunk`), by sample, and
    the damaged entries with why; an entry with a chunk's name that cannot be removed (a folder) is refused."""
    rows: dict[int, list[str]] = {}
    damaged = {}
    if folder.is_symlink() or (folder.exists() and not folder.is_dir()):
        raise OutputNotWritable(f"cannot write --out {folder.parent}: {folder} is not a folder of chunk files")
    for path in table.chunk_files(folder):
        try:
            for row in table.read_chunk(path, spec, cases):
                rows.setdefault(int(row[0]), row)
        except SweepMismatch as exc:
            if path.is_dir() and not path.is_symlink():
                raise OutputNotWritable(
                    f"cannot write --out {folder.parent}: {path} is a folder, not a chunk file; remove it"
                ) from exc
            damaged[path] = str(exc)
    return rows, damaged


def _chunk_size(chunk: int | None, todo: int, scheduler: str, workers: int | None, longest: int) -> int:
    """The walks per chunk: ``chunk``, checked, or :func:`default_chunk` of the ``todo`` walks and the local workers
    (one worker for ``inline`` or an address), at most as many walks of ``longest`` samples as the cap holds."""
    if chunk is None:
        chunk = default_chunk(todo, cluster.workers_for(workers, todo) if scheduler == "local" else 1)
        chunk = max(1, min(chunk, validation.max_samples() // max(1, longest)))
    return validation.integer("chunk", chunk, low=1, high=MAX_WALKS)


def _evaluated(
    spec: Spec, chunks: list[list[Case]], chunk: int, client: Any
) -> Iterator[tuple[list[Row], dict[int, list[str]]]]:
    """The rows of each of ``chunks`` as it completes, on ``client`` (None: in this process, its batches on the
    cores as OpenMP threads), with their cells by sample — the one evaluation of :func:`rows` and :func:`run`.
    Each chunk's rows are checked before they are used (:func:`naodyn.sweeps.received.check`: the spec's hash,
    one row per case, each by :func:`naodyn.sweeps.table.check_row`, the row check of chunk files too)."""
    cap = validation.max_samples()  # the workers' cap: a context variable does not travel
    threads = cluster.workers_for(None, chunk) if client is None else 1  # inline: the cores, as OpenMP threads
    for i, outcome in cluster.map_chunks(received.task, (spec, cap, threads), chunks, client):
        chunk_rows = received.check(spec, chunks[i], outcome)
        yield chunk_rows, {row.index: table.cells(spec, row) for row in chunk_rows}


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
    samples = check_budget(spec, cases)
    chunk = _chunk_size(chunk, len(cases), scheduler, workers, max(samples.values()))
    chunks = plan(cases, set(), chunk)
    check_batches(chunks, samples, chunk)
    found: list[Row] = []
    with cluster.connect(scheduler, workers, len(chunks), security, dashboard) as client:
        for chunk_rows, _ in _evaluated(spec, chunks, chunk, client):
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
    out = check_folder(out, "--out", marker=MARKER, ignore=(lock.LOCK,))
    cluster.check_scheduler(scheduler)
    cluster.check_workers(scheduler, workers)  # also when nothing is left to run (then no cluster starts)
    cases = spec.cases()
    samples = check_budget(spec, cases)
    with lock.held(out):  # one sweep per folder: before anything in it is read
        check_folder(out, "--out", marker=MARKER, ignore=(lock.LOCK,))  # what it holds, now that it is ours
        marked = _check_marker(out, spec)
        start = time.perf_counter()
        folder = out / "chunks"
        found, damaged = _load_chunks(folder, spec, cases)
        reused = len(found)
        chunk = _chunk_size(chunk, len(cases) - reused, scheduler, workers, max(samples.values()))
        chunks = plan(cases, set(found), chunk)
        check_batches(chunks, samples, chunk)
        total = len(cases)
        # the scheduler first (an unreachable one leaves the folder as it was), then the marker, then the chunks
        opened = (scheduler, workers, len(chunks), security, dashboard) if chunks else ("inline",)
        with cluster.connect(*opened) as client:
            for path in damaged:
                try:
                    path.unlink()  # a link, a FIFO, a damaged file: never followed, never read again
                except OSError as exc:
                    raise OutputNotWritable(f"cannot remove the damaged chunk {path} ({exc.strerror or exc})") from exc
            if not marked:
                state = {"format": FORMAT, "status": "incomplete", "hash": spec.hash, "spec": spec.as_dict()}
                write_text(out / MARKER, _json(state))
            if progress is not None:
                progress(reused, total)
            for chunk_rows, cells in _evaluated(spec, chunks, chunk, client):
                table.write_chunk(folder, spec, chunk_rows)
                found.update(cells)
                if progress is not None:
                    progress(len(found), total)
        header = table.header(spec)
        rows = [found[i] for i in range(total)]  # every walk's checked row: nothing is written before this
        parameters = [v.column for v in spec.vary]
        report = _report(spec, header, rows, parameters)
        names = ["sweep.csv", "sweep.png", MARKER]
        report.update(
            walks_run=total - reused,
            walks_reused=reused,
            chunk=chunk,
            chunks_run=len(chunks),
            chunks_damaged={path.name: why for path, why in damaged.items()},
            scheduler=scheduler,
            wall_time_s=time.perf_counter() - start,
            files={name: str(out / name) for name in names},
        )
        table.write_sweep(out / "sweep.csv", spec, found)
        figure.sweep_figure(header, rows, parameters, out / "sweep.png")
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
