"""naodyn sweep's folder (issue 19 §2, §3): chunks checked on load, one run per folder, outputs only from a complete
checked result, each batch within the sample cap.

A small sweep (4 walks in 2 chunks) is run once for the module (:func:`base`); each test damages a copy of its
folder and reruns it. The reruns' walks are the base run's rows (:func:`_remembered`: the real evaluator's rows of
the same cases, remembered), and ``sweep.png`` is skipped where it is not under test, to keep the tests quick.
"""

from __future__ import annotations

import csv
import dataclasses
import fcntl
import io
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import naodyn
from naodyn import cli
from naodyn.errors import InvalidWorkerRows, NaodynError, SweepMismatch
from naodyn.sweeps import evaluate, figure, lock, received, spec, table
from naodyn.sweeps import run as sweep

WORKTREE = Path(naodyn.__file__).resolve().parent.parent
#: A cheap walk (one step at 5 ms), four samples.
SPEC = (
    'walk = { gait = "table6.1", model = "thesis-legs", controller = "pid", steps = 1, dt = 0.005 }\n'
    'samples = { method = "random", count = 4, seed = 3 }\n[vary]\n"start.perturb" = [0.0, 0.01]\n'
)
#: The real chunk evaluator, and the rows it gave, by sample.
EVALUATE_CHUNK = evaluate.evaluate_chunk
_ROWS: dict[tuple[str, int], evaluate.Row] = {}


def _remembered(cases, s, *args):
    """The real evaluator's rows of ``cases`` of spec ``s`` (computed once per sample)."""
    if any((s.hash, c.index) not in _ROWS for c in cases):
        _ROWS.update({(s.hash, r.index): r for r in EVALUATE_CHUNK(cases, s, *args)})
    return [_ROWS[s.hash, c.index] for c in cases]


@pytest.fixture(scope="module")
def base(tmp_path_factory: pytest.TempPathFactory) -> tuple[spec.Spec, Path]:
    """The spec and the folder of its complete sweep (chunks of 2 walks)."""
    folder = tmp_path_factory.mktemp("base")
    (folder / "spec.toml").write_text(SPEC, encoding="utf-8")
    s = spec.load(folder / "spec.toml")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(evaluate, "evaluate_chunk", _remembered)
        sweep.run(s, folder / "out", "inline", chunk=2)
    return s, folder / "out"


@pytest.fixture
def quick(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Reruns with the remembered rows and no figure; the first sample of each chunk evaluated."""
    started: list[int] = []

    def chunk(cases, *args):
        started.append(cases[0].index)
        return _remembered(cases, *args)

    monkeypatch.setattr(evaluate, "evaluate_chunk", chunk)
    monkeypatch.setattr(figure, "sweep_figure", lambda *args: None)
    return started


def _copy(base: tuple[spec.Spec, Path], to: Path) -> tuple[spec.Spec, Path, dict[str, bytes]]:
    """A copy of the base sweep's folder, and its outputs' bytes."""
    s, out = base
    shutil.copytree(out, to)
    return s, to, {name: (to / name).read_bytes() for name in ("sweep.csv", "sweep.json")}


def _rewrite(path: Path, edit: Callable[[list[list[str]]], list[list[str]]]) -> None:
    """Rewrite the CSV part of a chunk file (after its stamp line, if it has one) through ``edit``, keeping the
    stamp."""
    stamp, body = "", path.read_text(encoding="utf-8")
    if body.startswith("#"):
        stamp, body = body.split("\n", 1)
        stamp += "\n"
    rows = edit(list(csv.reader(io.StringIO(body))))
    text = io.StringIO()
    csv.writer(text, lineterminator="\n").writerows(rows)
    path.write_text(stamp + text.getvalue(), encoding="utf-8")


def _edited_number(rows: list[list[str]]) -> list[list[str]]:
    rows[2][rows[0].index("max_abs_error_rad")] = "1e-09"  # would be the best walk
    return rows


def _damage_renamed(chunks: Path) -> None:
    """Chunk 0-1 renamed to claim samples 0-3, chunk 2-3 gone."""
    (chunks / "chunk-000002-000003.csv").unlink()
    (chunks / "chunk-000000-000001.csv").rename(chunks / "chunk-000000-000003.csv")


DAMAGE: dict[str, Callable[[Path], None]] = {
    "an edited number": lambda chunks: _rewrite(chunks / "chunk-000000-000001.csv", _edited_number),
    "a header-only chunk": lambda chunks: _rewrite(chunks / "chunk-000000-000001.csv", lambda rows: rows[:1]),
    "a renamed chunk claiming more walks": _damage_renamed,
    "duplicated rows": lambda chunks: _rewrite(chunks / "chunk-000002-000003.csv", lambda rows: [*rows, rows[2]]),
    "an out-of-range row": lambda chunks: _rewrite(
        chunks / "chunk-000002-000003.csv", lambda rows: [*rows[:2], ["7", *rows[2][1:]]]
    ),
}


@pytest.mark.parametrize("damage", list(DAMAGE))
def test_a_damaged_chunk_is_run_again_and_never_reaches_sweep_csv(base, tmp_path, quick, damage, capsys):
    """Each damage of issue 19 §2 exited 0 and said complete, its rows (or missing rows) in sweep.csv."""
    s, out, before = _copy(base, tmp_path / "out")
    DAMAGE[damage](out / "chunks")
    (tmp_path / "spec.toml").write_text(SPEC, encoding="utf-8")
    argv = ["sweep", str(tmp_path / "spec.toml"), "--out", str(out), "--scheduler", "inline", "--chunk", "2"]
    assert cli.main(argv) == 0
    assert (out / "sweep.csv").read_bytes() == before["sweep.csv"]
    assert "damaged chunk files removed and their walks run again" in capsys.readouterr().out
    report = json.loads((out / "sweep.json").read_text(encoding="utf-8"))
    assert report["status"] == "complete" and report["walks"] == 4 and report["walks_run"] == len(quick) * 2
    assert report["chunks_damaged"] and quick  # found, removed and run again
    assert report["best"] == json.loads(before["sweep.json"])["best"]
    assert all(table.read_chunk(p, s, s.cases()) for p in table.chunk_files(out / "chunks"))


def test_a_fifo_and_a_link_to_dev_zero_as_chunks_are_never_read(base, tmp_path):
    """A FIFO hung the sweep and a symbolic link to /dev/zero read until memory ran out; both are refused unread."""
    s, out, _ = _copy(base, tmp_path / "out")
    chunks = out / "chunks"
    (chunks / "chunk-000000-000001.csv").unlink()
    (chunks / "chunk-000000-000001.csv").symlink_to("/dev/zero")
    (chunks / "chunk-000002-000003.csv").unlink()
    os.mkfifo(chunks / "chunk-000002-000003.csv")
    start = time.perf_counter()
    with pytest.raises(NaodynError, match="a symbolic link, not a regular file"):
        table.read_chunk(chunks / "chunk-000000-000001.csv", s, s.cases())
    with pytest.raises(NaodynError, match="a FIFO, not a regular file"):
        table.read_chunk(chunks / "chunk-000002-000003.csv", s, s.cases())
    assert time.perf_counter() - start < 1.0


def _cli(*args: str, **kwargs) -> subprocess.Popen:
    """``naodyn ARGS`` in a new process of this worktree's naodyn, its stdout unbuffered, at most 3 GB."""
    env = {**os.environ, "PYTHONPATH": str(WORKTREE), "PYTHONUNBUFFERED": "1"}
    code = "import sys; from naodyn import cli; sys.exit(cli.main(sys.argv[1:]))"

    def limits() -> None:
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (3 * 2**30, 3 * 2**30))  # /dev/zero read by a broken reader

    return subprocess.Popen(
        [sys.executable, "-c", code, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        preexec_fn=limits,
        **kwargs,
    )


@pytest.mark.slow
def test_the_command_runs_again_the_walks_of_a_fifo_and_a_dev_zero_link(base, tmp_path):
    """The real command over a FIFO and a /dev/zero link named as chunks: exit 0, the same sweep.csv."""
    s, out, before = _copy(base, tmp_path / "out")
    (tmp_path / "spec.toml").write_text(SPEC, encoding="utf-8")
    chunks = out / "chunks"
    (chunks / "chunk-000000-000001.csv").unlink()
    (chunks / "chunk-000000-000001.csv").symlink_to("/dev/zero")
    (chunks / "chunk-000002-000003.csv").unlink()
    os.mkfifo(chunks / "chunk-000002-000003.csv")
    proc = _cli("sweep", str(tmp_path / "spec.toml"), "--out", str(out), "--scheduler", "inline", "--chunk", "2")
    try:
        stdout, stderr = proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, stderr
    assert "2 damaged chunk files removed and their walks run again" in stdout
    assert (out / "sweep.csv").read_bytes() == before["sweep.csv"]


def _planted_file() -> st.SearchStrategy[tuple[str, bytes]]:
    """A path in the sweep's folder — in ``chunks/``: a chunk's name (of any range) or any other; beside it: the
    outputs', the lock's or any other — and any bytes."""
    real = [table.chunk_name(0, 1), table.chunk_name(2, 3)]
    any_name = st.text(
        st.characters(blacklist_categories=["Cs"], blacklist_characters="/\x00"), min_size=1, max_size=30
    ).filter(lambda name: name not in (".", ".."))
    chunk_names = st.one_of(
        st.sampled_from([*real, table.chunk_name(0, 3), table.chunk_name(1, 2), table.chunk_name(3, 9)]),
        st.builds(table.chunk_name, st.integers(0, 5), st.integers(0, 5)),
        any_name,
    )
    names = st.one_of(
        chunk_names.map(lambda name: f"chunks/{name}"),
        st.sampled_from(["sweep.csv", sweep.MARKER, "sweep.png", lock.LOCK]),
        any_name,
    )
    return st.tuples(names, st.one_of(st.binary(max_size=600), st.just(b"")))


@pytest.mark.parametrize("mutate", [False, True])
def test_any_file_in_the_folder_is_run_again_or_refused_in_one_line(base, tmp_path, mutate):
    """Hypothesis: whatever file is planted in the folder of a complete sweep — any name, in ``chunks/`` or beside
    it, any bytes (or a real chunk's, mutated) — the rerun gives the base sweep's sweep.csv byte for byte, or is
    refused with one line leaving sweep.csv as it was; never an unchecked row in sweep.csv, never an exception that
    is not naodyn's."""
    s, out = base
    original = {p.name: p.read_bytes() for p in (out / "chunks").iterdir()}
    expected = (out / "sweep.csv").read_bytes()
    content = (
        st.tuples(
            st.sampled_from(sorted(original)), st.lists(st.tuples(st.integers(0, 400), st.binary(max_size=3)))
        ).map(lambda c: (f"chunks/{c[0]}", _mutated(original[c[0]], c[1])))
        if mutate
        else _planted_file()
    )
    runs = iter(range(10**6))

    @settings(max_examples=25, deadline=None)
    @given(content)
    def planted(chunk: tuple[str, bytes]) -> None:
        name, data = chunk
        folder = tmp_path / f"run{next(runs)}"
        shutil.copytree(out, folder)
        path = folder / name
        if path.is_dir():
            return
        path.write_bytes(data)
        planted_csv = (folder / "sweep.csv").read_bytes()
        try:
            sweep.run(s, folder, "inline", chunk=2)
        except NaodynError as exc:
            assert "\n" not in str(exc)
            assert (folder / "sweep.csv").read_bytes() == planted_csv  # refused: left as it was
        else:
            assert (folder / "sweep.csv").read_bytes() == expected
        shutil.rmtree(folder)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(evaluate, "evaluate_chunk", _remembered)
        mp.setattr(figure, "sweep_figure", lambda *args: None)
        planted()


def _mutated(data: bytes, edits: list[tuple[int, bytes]]) -> bytes:
    """``data`` with each (offset, bytes) edit: the bytes replace as many at the offset (cut when empty)."""
    for at, new in edits:
        at = min(at, len(data))
        data = data[:at] + new + data[at + max(1, len(new)) :]
    return data


BAD_ROWS: dict[str, Callable[[list[evaluate.Row]], list[evaluate.Row]]] = {
    "a NaN metric": lambda rows: [
        dataclasses.replace(rows[0], metrics={**rows[0].metrics, "max_abs_error_rad": math.nan}),
        *rows[1:],
    ],
    "another sample's row": lambda rows: [dataclasses.replace(rows[0], index=3), *rows[1:]],
    "a row missing": lambda rows: rows[:1],
    "not rows": lambda rows: [("0", "1")] * len(rows),
}


@pytest.mark.parametrize("bad", list(BAD_ROWS))
def test_rows_evaluated_are_checked_before_they_are_written(base, tmp_path, monkeypatch, bad):
    """The rows that come back from the evaluator (here or a worker) are checked as a chunk file's: a bad one is
    refused in one line, before it reaches a chunk or sweep.csv."""
    s, out, before = _copy(base, tmp_path / "out")
    (out / "chunks" / "chunk-000002-000003.csv").unlink()
    monkeypatch.setattr(evaluate, "evaluate_chunk", lambda cases, *args: BAD_ROWS[bad](_remembered(cases, *args)))
    with pytest.raises(NaodynError, match=r"^the rows? of sample") as refused:
        sweep.run(s, out, "inline", chunk=2)
    assert "\n" not in str(refused.value)
    assert {name: (out / name).read_bytes() for name in before} == before
    assert sorted(p.name for p in (out / "chunks").iterdir()) == [table.chunk_name(0, 1)]


#: A row of a run walk falsified, and what the one row check says of it, whether the row comes back from where its
#: chunk ran or is read from a chunk file (stamped anew, so only the row check stands in its way).
FALSE_ROWS: dict[str, tuple[Callable[[evaluate.Row], evaluate.Row], str]] = {
    "a NaN error": (lambda r: dataclasses.replace(r, metrics={**r.metrics, "rms_error_rad": math.nan}), "finite"),
    "a negative ratio": (
        lambda r: dataclasses.replace(r, metrics={**r.metrics, "peak_tau_to_limit": -0.5}),
        "peak_tau_to_limit = -0.5 is negative",
    ),
    "admissible as 1": (
        lambda r: dataclasses.replace(r, metrics={**r.metrics, "admissible": 1}),
        "is not True or False",
    ),
    "a NumPy real": (
        lambda r: dataclasses.replace(r, metrics={**r.metrics, "max_abs_error_rad": __import__("numpy").float64(0.1)}),
        "max_abs_error_rad = ",
    ),
    "metrics of a divergence": (lambda r: dataclasses.replace(r, diverged=True), "metrics for a walk that diverged"),
    "a refusal too long": (
        lambda r: dataclasses.replace(r, metrics=None, diverged=None, rejected="x" * (table.MAX_REJECTED + 1)),
        f"not a text of 1 to {table.MAX_REJECTED} characters",
    ),
    "another seed": (lambda r: dataclasses.replace(r, seed=r.seed + 1), "of this spec has"),
}


@pytest.mark.parametrize("how", list(FALSE_ROWS))
def test_one_row_check_for_rows_that_come_back_and_rows_of_chunk_files(base, tmp_path, how):
    """The same falsified row is refused by the same check (:func:`naodyn.sweeps.table.check_row`), with the same
    reason, when it comes back from a worker (:func:`naodyn.sweeps.received.check`) and when a chunk file holds it
    under a valid stamp (:func:`naodyn.sweeps.table.read_chunk`)."""
    s, _ = base
    cases = s.cases()[:2]
    rows = _remembered(cases, s)
    k = next(i for i, r in enumerate(rows) if r.metrics is not None)
    falsify, reason = FALSE_ROWS[how]
    bad = [falsify(r) if i == k else r for i, r in enumerate(rows)]
    assert received.check(s, cases, (s.hash, rows)) == rows
    with pytest.raises(InvalidWorkerRows, match=f"the row of sample {k}: ") as caught:
        received.check(s, cases, (s.hash, bad))
    assert reason in str(caught.value) and "\n" not in str(caught.value)
    text = io.StringIO()
    csv.writer(text, lineterminator="\n").writerows([table.header(s), *(table.cells(s, r) for r in bad)])
    path = tmp_path / table.chunk_name(0, 1)
    path.write_text(table.stamp(s, 0, 1, text.getvalue()) + text.getvalue(), encoding="utf-8")
    with pytest.raises(SweepMismatch, match=f"row {k + 1} \\(sample {k}\\): ") as damaged:
        table.read_chunk(path, s, s.cases())
    assert reason in str(damaged.value)
    table.write_chunk(tmp_path, s, rows)  # the true rows, stamped: read back as written
    assert table.read_chunk(path, s, s.cases()) == [table.cells(s, r) for r in rows]


# ----------------------------------------------------------------------------------------------------------------
# Outputs: replaced only by a complete, checked result
# ----------------------------------------------------------------------------------------------------------------


def test_a_failed_rerun_leaves_a_complete_sweep_as_it_was(base, tmp_path, monkeypatch):
    """A rerun that fails while a chunk runs turned a complete sweep.json back into incomplete."""
    s, out, before = _copy(base, tmp_path / "out")
    (out / "chunks" / "chunk-000002-000003.csv").unlink()

    def failing(cases, *args):
        raise RuntimeError("a worker died")

    monkeypatch.setattr(evaluate, "evaluate_chunk", failing)
    with pytest.raises(RuntimeError, match="a worker died"):
        sweep.run(s, out, "inline", chunk=2)
    assert {name: (out / name).read_bytes() for name in before} == before


def _started(proc: subprocess.Popen, out: Path, marker: bytes | None = None) -> None:
    """Wait until the sweep ``proc`` works in ``out``: it holds the lock, or it has changed (or written) its
    sweep.json (an older naodyn, which had no lock)."""
    deadline = time.monotonic() + 60
    while not (out / lock.LOCK).exists():
        if (out / sweep.MARKER).exists() and (out / sweep.MARKER).read_bytes() != marker:
            return
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the sweep did not start"
        time.sleep(0.01)


@pytest.mark.slow
def test_ctrl_c_on_a_rerun_leaves_the_complete_sweep_as_it_was(tmp_path):
    """A real SIGINT into a rerun of a complete sweep (one walk, its chunk removed) as soon as it works in the
    folder: exit 130, one line, sweep.csv and sweep.json byte for byte as they were (sweep.json was turned back into
    incomplete)."""
    path = tmp_path / "spec.toml"
    path.write_text(
        'walk = { gait = "table6.1", model = "thesis-legs", controller = "pid", steps = 4, dt = 0.001 }\n'
        "samples = { count = 1 }\n",
        encoding="utf-8",
    )
    out = tmp_path / "out"
    sweep.run(spec.load(path), out, "inline")
    before = {name: (out / name).read_bytes() for name in ("sweep.csv", sweep.MARKER)}
    for chunk in (out / "chunks").iterdir():
        chunk.unlink()
    proc = _cli("sweep", str(path), "--out", str(out), "--scheduler", "inline")
    try:
        _started(proc, out, before[sweep.MARKER])
        proc.send_signal(signal.SIGINT)
        _, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130 and stderr == "naodyn: interrupted\n", (proc.returncode, stderr)
    assert {name: (out / name).read_bytes() for name in before} == before
    assert sorted(p.name for p in out.iterdir()) == ["chunks", "sweep.csv", "sweep.json", "sweep.png"]


# ----------------------------------------------------------------------------------------------------------------
# One run per folder
# ----------------------------------------------------------------------------------------------------------------


def test_a_sweep_into_a_folder_another_holds_is_refused_in_one_line(base, tmp_path, quick, capsys):
    """The folder of a complete sweep, one chunk missing, its lock held by another: the rerun is refused in one
    line naming the holder, and the folder stays as it was."""
    _, out, before = _copy(base, tmp_path / "out")
    (out / "chunks" / "chunk-000002-000003.csv").unlink()
    (tmp_path / "spec.toml").write_text(SPEC, encoding="utf-8")
    fd = os.open(out / lock.LOCK, os.O_RDWR | os.O_CREAT)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        os.write(fd, b"4242\n")
        argv = ["sweep", str(tmp_path / "spec.toml"), "--out", str(out), "--scheduler", "inline"]
        assert cli.main(argv) == 2
    finally:
        os.close(fd)
    assert quick == [] and {name: (out / name).read_bytes() for name in before} == before
    err = capsys.readouterr().err
    assert err == (
        f"naodyn: error: cannot write --out {out}: another naodyn sweep (process 4242) is running into it; "
        "wait for it to end, or give another --out\n"
    )


@pytest.mark.slow
def test_two_sweeps_into_one_folder_at_once_the_second_is_refused(tmp_path, capsys):
    """Two real processes: the second sweep into the folder (another --chunk, which gave duplicated rows) is
    refused while the first runs; the first completes with one row per walk."""
    path = tmp_path / "spec.toml"
    path.write_text(
        'walk = { gait = "table6.1", model = "thesis-legs", controller = "pid", steps = 2, dt = 0.001 }\n'
        'samples = { count = 2, seed = 5 }\n[vary]\n"start.perturb" = [0.0, 0.01]\n',
        encoding="utf-8",
    )
    out = tmp_path / "out"
    first = _cli("sweep", str(path), "--out", str(out), "--scheduler", "inline", "--chunk", "2")
    try:
        _started(first, out)
        argv = ["sweep", str(path), "--out", str(out), "--scheduler", "inline", "--chunk", "1"]
        assert first.poll() is None and cli.main(argv) == 2
        err = capsys.readouterr().err
        assert f"another naodyn sweep (process {first.pid}) is running into it" in err and err.count("\n") == 1
        first.communicate(timeout=120)
    finally:
        if first.poll() is None:
            first.kill()
            first.wait()
    assert first.returncode == 0
    rows = list(csv.reader((out / "sweep.csv").open(encoding="utf-8")))
    assert [r[0] for r in rows[1:]] == ["0", "1"] and sorted(os.listdir(out / "chunks")) == [table.chunk_name(0, 1)]


# ----------------------------------------------------------------------------------------------------------------
# The batch within the sample cap
# ----------------------------------------------------------------------------------------------------------------


def test_a_chunk_whose_batch_exceeds_the_cap_is_refused_before_anything_runs(base, tmp_path, quick, capsys):
    """Each walk (401 samples) was checked alone, not the chunk's K × n: ``--chunk 6000`` was a MemoryError. Here
    4 walks of 401 samples under a cap of 1000: refused in one line, nothing run or written; without --chunk, the
    default chunk keeps within the cap (2 walks)."""
    (tmp_path / "spec.toml").write_text(SPEC, encoding="utf-8")
    out = tmp_path / "out"
    argv = ["sweep", str(tmp_path / "spec.toml"), "--out", str(out), "--scheduler", "inline", "--max-samples", "1000"]
    assert cli.main([*argv, "--chunk", "4"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("naodyn: error: a batch of 4 walks of a sweep (--chunk 4;") and err.count("\n") == 1
    assert "would need 1,604 samples" in err and "valid: at most 1,000 samples" in err
    assert quick == [] and not out.exists()
    assert cli.main(argv) == 0
    assert quick == [0, 2] and (out / "sweep.csv").read_bytes() == (base[1] / "sweep.csv").read_bytes()
