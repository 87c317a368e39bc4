"""naodyn sweep (issue 13, §3–4): the spec, its sampling, the rows against naodyn walk, resume, Dask.

Every test that simulates runs on the batch engine (:func:`naodyn.sim.simulate_batch`); the ``engine``
fixture records its calls in this process (the Dask tests check that none was made here: the workers ran them).
"""

from __future__ import annotations

import csv
import json
import logging
import time
from contextlib import contextmanager
from dataclasses import replace
from itertools import product
from pathlib import Path

import numpy as np
import pytest

import naodyn
from naodyn import cli
from naodyn.errors import NaodynError, SchedulerUnreachable, SweepMismatch
from naodyn.sim import Walk, metrics, run
from naodyn.sim.settings import WalkSettings
from naodyn.studies import walk
from naodyn.sweeps import cluster, evaluate, spec, table
from naodyn.sweeps import run as sweep
from naodyn.validation import max_samples

WORKTREE = Path(naodyn.__file__).resolve().parent.parent

#: A cheap walk: one step at 5 ms.
SHORT = 'walk = { gait = "table6.1", model = "thesis-legs", controller = "pid", steps = 1, dt = 0.005 }\n'


class Engine:
    """The batch engine as the sweep calls it in this process, with a record of the calls (model, walks)."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch):
        self.calls: list[tuple[str, list[Walk]]] = []
        real = run.simulate_batch

        def recorded(walks, *args, **kwargs):
            self.calls.append((kwargs["model"], list(walks)))
            return real(walks, *args, **kwargs)

        monkeypatch.setattr(run, "simulate_batch", recorded)


@pytest.fixture
def engine(monkeypatch: pytest.MonkeyPatch) -> Engine:
    return Engine(monkeypatch)


def _spec(tmp_path: Path, text: str, name: str = "spec.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _table(path: Path) -> list[dict[str, str]]:
    with path.open(newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


# ----------------------------------------------------------------------------------------------------------------
# The spec
# ----------------------------------------------------------------------------------------------------------------

PERTURB_10 = 'samples = { method = "random", count = 10, seed = 3 }\n[vary]\n"start.perturb" = [0.0, 0.01]\n'


@pytest.mark.parametrize(
    "text, expected",
    [
        ("walk = {", "not valid TOML"),
        ("[walks]\n", "unknown table 'walks'"),
        ("walk = 3\n", "walk = 3 is not a table"),
        ("walk = { speed = 1 }\n", "unknown walk key 'speed'; valid choices: 'gait'"),
        ('walk = { gait = "table9" }\n', "unknown walk.gait 'table9'; valid choices: 'table6.1'"),
        ('walk = { gait = "missing.toml" }\n', "unknown walk.gait 'missing.toml'"),
        ('walk = { model = "nao-h25" }\n', "unknown walk.model 'nao-h25'; valid choices: 'thesis-legs'"),
        ("walk = { dt = 0.5 }\n" + PERTURB_10, "walk.dt = 0.5 is out of range; valid: [1e-05, 0.01] s"),
        ("walk = { steps = 0 }\n" + PERTURB_10, "walk.steps = 0 is out of range; valid: an integer >= 1"),
        ("walk = { saturate = 1 }\n" + PERTURB_10, "walk.saturate = 1 is out of range; valid: true or false"),
        ('samples = { method = "sobol", count = 4 }\n', "unknown samples.method 'sobol'; valid choices: 'random'"),
        ('samples = { method = "latin" }\n', "missing key 'samples.count'"),
        ('samples = { method = "grid", count = 4 }\n', "samples.count = 4 is out of range; valid: omitted"),
        ("samples = { count = 0 }\n", "samples.count = 0 is out of range; valid: an integer >= 1 and <= 1000000"),
        ("samples = { count = 4, seed = -1 }\n", "samples.seed = -1 is out of range"),
        ('samples = { count = 4 }\n[vary]\n"gait.speed" = [0, 1]\n', "unknown vary key 'gait.speed'; valid"),
        ('samples = { count = 4 }\n[vary]\n"gait.f_c" = 0.03\n', "vary.gait.f_c = 0.03 is out of range; valid: a list"),
        ('samples = { count = 4 }\n[vary]\n"gait.f_c" = [0.03]\n', "vary.gait.f_c = [0.03] is out of range"),
        ('samples = { count = 4 }\n[vary]\n"gait.f_c" = [0.05, 0.03]\n', "valid: [low, high] with low <= high"),
        (
            'samples = { count = 4 }\n[vary]\n"gains.kp" = [-1, 2]\n',
            "vary.gains.kp[0] = -1.0 is out of range; valid: (0, 100] factor",
        ),
        (
            'samples = { count = 4 }\n[vary]\n"gains.kp" = [0, 2]\n',
            "vary.gains.kp[0] = 0.0 is out of range; valid: (0, 100] factor",
        ),
        ('walk = { controller = "computed-torque" }\n', "unknown walk.controller (a sweep batches these)"),
        ('walk = { integrator = "rk4" }\n', "unknown walk.integrator (a sweep batches these) 'rk4'"),
        (
            'walk = { controller = "pd-gravity" }\nsamples = { count = 4 }\n[vary]\n"gains.ki" = [0.5, 2]\n',
            "vary.gains.ki = 'pd-gravity' is out of range; valid: walk.controller = 'pid'",
        ),
        (
            'samples = { count = 4 }\n[vary]\n"model.mass" = [0, 2]\n',
            "vary.model.mass[0] = 0.0 is out of range; valid: (0, 10] factor",
        ),
        ('samples = { count = 4 }\n[vary]\n"start.perturb" = [0, 0.2]\n', "vary.start.perturb[1] = 0.2 is out"),
        ('samples = { count = 4 }\n[vary]\n"gait.T1" = [0, 1]\n', "vary.gait.T1[0] = 0.0 is out of range; valid: (0,"),
        ('samples = { count = 4 }\n[vary]\n"gait.steps" = [1, 2.5]\n', "vary.gait.steps[1] = 2.5 is out of range"),
        (
            'samples = { count = 4 }\n[vary]\n"gait.first_support" = ["right", "left"]\n',
            "with method grid",
        ),
        (
            'samples = { method = "grid" }\n[vary]\n"gait.first_support" = ["up"]\n',
            "unknown vary.gait.first_support[0] 'up'",
        ),
        (
            'samples = { method = "grid" }\n[vary]\n"gait.f_c" = []\n',
            "vary.gait.f_c = [] is out of range; valid: a list of 1 to 1,000,000 values for method grid",
        ),
        (
            'samples = { method = "grid" }\n[vary]\n"gait.f_c" = ['
            + ", ".join(f"{0.012 + 1e-5 * i:.5f}" for i in range(1001))
            + ']\n"gains.kp" = ['
            + ", ".join(f"{1 + 0.01 * i:.2f}" for i in range(1000))
            + "]\n",
            "the [vary] grid = '1.001e+06 walks' is out of range; valid: at most 1,000,000 walks",
        ),
        (
            'walk = { steps = 2 }\nsamples = { method = "grid" }\n[vary]\n"gait.steps" = [1, 2]\n',
            "walk.steps = 2 is out of range; valid: omitted when [vary] has gait.steps",
        ),
        (
            "walk = { perturb = 0.01 }\n" + PERTURB_10,
            "walk.perturb = 0.01 is out of range; valid: omitted when [vary] has start.perturb",
        ),
    ],
)
def test_spec_errors_are_one_clear_line(tmp_path, text, expected):
    path = _spec(tmp_path, text)
    with pytest.raises(NaodynError) as info:
        spec.load(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ") and "\n" not in message, message
    assert expected in message, message


def test_spec_file_that_is_not_utf8_or_missing(tmp_path, capsys):
    path = tmp_path / "latin1.toml"
    path.write_bytes(b'walk = { gait = "caf\xe9" }\n')
    with pytest.raises(NaodynError, match=r"latin1.toml: not a UTF-8 text file \(byte b'\\xe9' at offset 20\)"):
        spec.load(path)
    assert cli.main(["sweep", str(tmp_path / "nothing.toml"), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("naodyn: error: ") and "nothing.toml: not a readable text file" in err
    assert len(err.strip().splitlines()) == 1


def test_spec_reads_the_walk_and_a_gait_file_next_to_it(tmp_path):
    (tmp_path / "g.toml").write_text('base = "table-6.1"\nf_c = 0.045\n', encoding="utf-8")
    s = spec.load(
        _spec(tmp_path, 'walk = { gait = "g.toml", dt = 0.002, pattern = "preview" }\nsamples = {count = 2}\n')
    )
    assert s.params.f_c == 0.045 and s.walk.dt == 0.002 and s.walk.pattern == "preview" and s.count == 2
    assert [c.values for c in s.cases()] == [(), ()]


# ----------------------------------------------------------------------------------------------------------------
# Sampling
# ----------------------------------------------------------------------------------------------------------------


def _sampled(method: str, count: int | None, vary: dict, seed: int = 11) -> spec.Spec:
    return spec.Spec(
        WalkSettings(),
        naodyn.gait.TABLE_6_1,
        spec.Samples(method, count, seed),
        tuple(spec.Vary(k, tuple(v)) for k, v in vary.items()),
    )


def test_random_sampling_is_reproducible_and_in_range():
    vary = {"gait.f_c": (0.02, 0.05), "gains.kp": (0.5, 2.0), "start.perturb": (0.0, 0.01)}
    a, b = _sampled("random", 50, vary).cases(), _sampled("random", 50, vary).cases()
    assert a == b
    assert a != _sampled("random", 50, vary, seed=12).cases()
    x = np.array([c.values for c in a])
    lows, highs = np.array([v[0] for v in vary.values()]), np.array([v[1] for v in vary.values()])
    assert (x >= lows).all() and (x <= highs).all()
    assert len({c.seed for c in a}) == 50  # one perturbation seed per sample
    assert a[7].seed == spec.perturb_seed(11, 7)  # a function of the seed and the index alone


def test_latin_hypercube_has_one_sample_per_stratum_in_every_dimension():
    count = 17
    vary = {"gait.f_c": (0.02, 0.05), "gait.T1": (0.5, 2.0), "model.mass": (0.9, 1.1)}
    x = np.array([c.values for c in _sampled("latin", count, vary).cases()])
    for j, (low, high) in enumerate(vary.values()):
        strata = np.floor((x[:, j] - low) / (high - low) * count).astype(int)
        assert sorted(strata) == list(range(count))


def test_grid_is_the_product_first_key_slowest():
    vary = {"gait.f_c": (0.03, 0.04, 0.05), "gait.first_support": ("right", "left"), "gait.steps": (1, 2)}
    s = _sampled("grid", None, vary)
    assert s.count == 12
    assert [c.values for c in s.cases()] == list(product(*vary.values()))
    assert [c.index for c in s.cases()] == list(range(12))


def test_integer_parameter_takes_every_integer_of_its_range():
    steps = {c.values[0] for c in _sampled("random", 40, {"gait.steps": (1, 3)}).cases()}
    assert steps == {1, 2, 3}


# ----------------------------------------------------------------------------------------------------------------
# The rows
# ----------------------------------------------------------------------------------------------------------------


def _walk_metrics(settings: WalkSettings, out: Path) -> dict[str, float | bool]:
    """The six numbers of a sweep row, read from ``naodyn walk``'s own summary (its joints and balance row)."""
    report, _ = walk.run(settings, out, html=False)
    joints, row = report["joints"], report["balance"]
    return {
        "max_abs_error_rad": max(j["max_abs_error_rad"] for j in joints),
        "rms_error_rad": max(j["rms_error_rad"] for j in joints),
        "peak_tau_to_limit": max(j["peak_tau_to_limit"] for j in joints),
        "zmp_min_margin_mm": row["zmp_min_margin_mm"],
        "admissible": row["admissible"],
        "diverged": False,
    }


def _same(row: dict[str, str], expected: dict[str, float | bool]) -> None:
    for key, value in expected.items():
        if isinstance(value, bool):
            assert row[key] == str(value), key
        else:
            assert abs(float(row[key]) - value) <= 1e-12 * max(1.0, abs(value)), (key, row[key], value)


@pytest.mark.slow
def test_one_sample_sweep_of_the_default_walk_matches_naodyn_walk(tmp_path, engine, capsys):
    path = _spec(tmp_path, 'walk = { steps = 1 }\nsamples = { method = "random", count = 1 }\n')
    assert cli.main(["sweep", str(path), "--out", str(tmp_path / "sweep"), "--scheduler", "inline"]) == 0
    printed = capsys.readouterr().out
    assert "1 walks: 1 run now, 0 from earlier chunks; 0 diverged, 0 rejected" in printed
    assert f"wrote {tmp_path / 'sweep' / 'sweep.csv'}" in printed
    (row,) = _table(tmp_path / "sweep" / "sweep.csv")
    _same(row, _walk_metrics(WalkSettings(steps=1), tmp_path / "walk"))
    assert row["sample"] == "0" and row["rejected"] == ""
    report = json.loads((tmp_path / "sweep" / "sweep.json").read_text())
    assert report["status"] == "complete" and report["walks"] == 1 and report["walks_run"] == 1
    assert (tmp_path / "sweep" / "sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(engine.calls) == 1 and engine.calls[0][0] == "thesis-legs"


@pytest.mark.slow
def test_a_perturbed_sample_is_naodyn_walk_with_its_perturb_and_seed(tmp_path, engine):
    text = SHORT + 'samples = { count = 2, seed = 5 }\n[vary]\n"start.perturb" = [0.002, 0.01]\n'
    sweep.run(spec.load(_spec(tmp_path, text)), tmp_path / "sweep", "inline")
    rows = _table(tmp_path / "sweep" / "sweep.csv")
    assert rows[0]["start.seed"] != rows[1]["start.seed"]
    row = rows[1]
    settings = WalkSettings(steps=1, dt=0.005, perturb=float(row["start.perturb [rad]"]), seed=int(row["start.seed"]))
    _same(row, _walk_metrics(settings, tmp_path / "walk"))


def test_rejected_and_diverged_walks_have_no_metrics(tmp_path, engine):
    # f_c below 12.1 mm: the gait refuses it. Explicit Euler at 10 ms with the thesis gains runs away.
    text = (
        'walk = { steps = 1, dt = 0.01, integrator = "explicit-euler" }\nsamples = { method = "grid" }\n'
        '[vary]\n"gait.f_c" = [0.005, 0.04]\n'
    )
    report, _ = sweep.run(spec.load(_spec(tmp_path, text)), tmp_path / "sweep", "inline")
    rejected, diverged = _table(tmp_path / "sweep" / "sweep.csv")
    assert rejected["rejected"].startswith("f_c = 0.005 is out of range; valid: [0.012000000000000004, 0.1] m")
    assert rejected["diverged"] == rejected["max_abs_error_rad"] == rejected["admissible"] == ""
    assert diverged["diverged"] == "True" and diverged["rejected"] == ""
    assert all(diverged[m] == "" for m in metrics.METRICS)
    assert (report["rejected"], report["diverged"], report["best"]) == (1, 1, None)
    assert len(engine.calls) == 1 and len(engine.calls[0][1]) == 1  # the rejected walk is not simulated


def test_gains_mass_and_com_offset_reach_the_engine(engine):
    """Each sample's gain factors, mass factor and CoM offset are the engine's walk of that sample, and they change
    its metrics (a nominal walk next to them differs)."""
    vary = {"gains.kp": (0.5, 2.0), "gains.ki": (0.8, 0.9), "model.mass": (0.9, 1.1), "model.com_y": (-0.01, 0.01)}
    s = replace(_sampled("random", 2, vary), walk=WalkSettings(steps=1, dt=0.005))
    cases = s.cases()
    rows = evaluate.evaluate_chunk(cases, s)
    (model, walks), *_ = engine.calls
    assert model == "thesis-legs"
    for case, w, row in zip(cases, walks, rows):
        kp, ki, mass, com_y = case.values
        assert (w.gains, w.mass_factor, w.com_offset) == ((kp, 1.0, ki), mass, (0.0, com_y, 0.0))
        assert row.metrics is not None and row.diverged is False
    nominal = evaluate.evaluate_chunk([replace(cases[0], values=(1.0, 1.0, 1.0, 0.0))], s)[0]
    assert nominal.metrics is not None and rows[0].metrics is not None
    assert all(nominal.metrics[k] != rows[0].metrics[k] for k in ("max_abs_error_rad", "peak_tau_to_limit"))


@pytest.mark.slow
def test_walks_of_one_gait_share_its_references_and_get_the_rows_of_their_own(engine):
    """A chunk of sixteen walks of two gaits computes each gait's references once and shares them (the initial
    perturbation copies them first); its rows equal those of each walk evaluated alone with references of its own."""
    vary = {"gait.f_c": (0.03, 0.04), "start.perturb": (0.0, 0.01), "gains.kp": (0.9, 1.1), "model.mass": (1.0, 1.1)}
    s = replace(_sampled("grid", None, vary), walk=WalkSettings(steps=1, dt=0.005))
    cases = s.cases()
    evaluate._references.cache_clear()
    shared = evaluate.evaluate_chunk(cases, s)
    assert evaluate._references.cache_info().misses == 2  # one per gait
    (_, walks), *_ = engine.calls
    unperturbed = [w.references for w, c in zip(walks, cases) if c.values[1] == 0.0]
    assert len({id(r) for r in unperturbed}) == 2 and not unperturbed[0].q_ref.flags.writeable
    for w, c in zip(walks, cases):
        params = replace(s.params, **evaluate.gait_overrides(s, c))
        base = evaluate._references(replace(evaluate.settings(s, c), perturb=0.0, seed=0), params, max_samples())
        assert (w.references.q_ref[1:] == base.q_ref[1:]).all()
        assert (w.references.q_ref[0] != base.q_ref[0]).all() == (c.values[1] > 0.0)
    alone = []
    for case in cases:
        evaluate._references.cache_clear()
        alone.extend(evaluate.evaluate_chunk([case], s))
    assert shared == alone


# ----------------------------------------------------------------------------------------------------------------
# Resume and the output folder
# ----------------------------------------------------------------------------------------------------------------


#: The chunk evaluator itself (the tests below wrap it).
EVALUATE_CHUNK = evaluate.evaluate_chunk


def _recording(monkeypatch: pytest.MonkeyPatch, fail_on: int | None = None) -> list[int]:
    """Wrap the chunk evaluator: record each chunk's first sample; raise on call number ``fail_on`` (0-based)."""
    started: list[int] = []

    def chunk(cases, *args):
        if len(started) == fail_on:
            raise RuntimeError("interrupted")
        started.append(cases[0].index)
        return EVALUATE_CHUNK(cases, *args)

    monkeypatch.setattr(evaluate, "evaluate_chunk", chunk)
    return started


@pytest.mark.slow
def test_resume_runs_only_the_missing_chunks_and_gives_the_same_bytes(tmp_path, monkeypatch, engine):
    s = spec.load(_spec(tmp_path, SHORT + PERTURB_10))
    out = tmp_path / "interrupted"
    started = _recording(monkeypatch, fail_on=3)
    with pytest.raises(RuntimeError, match="interrupted"):
        sweep.run(s, out, "inline", chunk=2)
    assert started == [0, 2, 4]
    assert sorted(p.name for p in (out / "chunks").iterdir()) == [
        "chunk-000000-000001.csv",
        "chunk-000002-000003.csv",
        "chunk-000004-000005.csv",
    ]
    assert json.loads((out / "sweep.json").read_text())["status"] == "incomplete"
    assert not (out / "sweep.csv").exists()
    started = _recording(monkeypatch)
    report, _ = sweep.run(s, out, "inline", chunk=2)
    assert started == [6, 8]  # only the missing chunks
    assert (report["walks_run"], report["walks_reused"], report["chunks_run"]) == (4, 6, 2)
    started = _recording(monkeypatch)
    whole, _ = sweep.run(s, tmp_path / "whole", "inline", chunk=10)  # one chunk: another chunking, same bytes
    assert started == [0]
    assert (out / "sweep.csv").read_bytes() == (tmp_path / "whole" / "sweep.csv").read_bytes()
    started = _recording(monkeypatch)
    again, _ = sweep.run(s, out, "inline", chunk=3)  # complete: nothing runs, whatever the chunk size
    assert started == [] and again["walks_reused"] == 10
    assert (out / "sweep.csv").read_bytes() == (tmp_path / "whole" / "sweep.csv").read_bytes()
    rows = _table(out / "sweep.csv")
    assert [r["sample"] for r in rows] == [str(i) for i in range(10)]
    assert list(rows[0]) == [
        "sample",
        "start.perturb [rad]",
        "start.seed",
        *metrics.METRICS,
        "diverged",
        "rejected",
    ]


@pytest.mark.slow
def test_another_spec_in_the_same_folder_is_refused(tmp_path, engine, capsys):
    first = _spec(
        tmp_path, SHORT + 'samples = { count = 2, seed = 1 }\n[vary]\n"start.perturb" = [0, 0.01]\n', "a.toml"
    )
    other = _spec(
        tmp_path, SHORT + 'samples = { count = 2, seed = 2 }\n[vary]\n"start.perturb" = [0, 0.01]\n', "b.toml"
    )
    out = tmp_path / "out"
    sweep.run(spec.load(first), out, "inline")
    before = (out / "sweep.csv").read_bytes()
    with pytest.raises(SweepMismatch, match="holds the sweep of another spec"):
        sweep.run(spec.load(other), out, "inline")
    assert cli.main(["sweep", str(other), "--out", str(out), "--scheduler", "inline"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"naodyn: error: {out} holds the sweep of another spec") and err.count("\n") == 1
    assert (out / "sweep.csv").read_bytes() == before
    (tmp_path / "theirs").mkdir()
    (tmp_path / "theirs" / "notes.txt").write_text("not a sweep")
    assert cli.main(["sweep", str(first), "--out", str(tmp_path / "theirs"), "--scheduler", "inline"]) == 2
    assert "non-empty folder without a sweep.json" in capsys.readouterr().err


def test_every_walk_is_checked_against_the_sample_cap_before_anything_runs(tmp_path, engine, capsys):
    path = _spec(tmp_path, 'walk = { dt = 0.001 }\nsamples = { method = "grid" }\n[vary]\n"gait.steps" = [1, 400]\n')
    assert cli.main(["sweep", str(path), "--out", str(tmp_path / "out"), "--max-samples", "100000"]) == 2
    assert "would need 401,001 samples" in capsys.readouterr().err
    assert engine.calls == [] and not (tmp_path / "out").exists()


# ----------------------------------------------------------------------------------------------------------------
# Dask
# ----------------------------------------------------------------------------------------------------------------


@pytest.mark.slow
def test_a_local_cluster_of_two_workers_gives_the_inline_rows(tmp_path, engine):
    from distributed import Client, LocalCluster

    text = SHORT + 'samples = { method = "latin", count = 8, seed = 4 }\n[vary]\n"start.perturb" = [0, 0.01]\n'
    text += '"gait.T1" = [0.8, 1.2]\n'
    s = spec.load(_spec(tmp_path, text))
    sweep.run(s, tmp_path / "inline", "inline", chunk=8)
    engine.calls.clear()
    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, silence_logs=logging.ERROR, dashboard_address=":0"
        ) as cluster,
        Client(cluster) as client,
    ):
        files = set(client.run(lambda: naodyn.__file__).values())
        assert files == {naodyn.__file__} and Path(naodyn.__file__).is_relative_to(WORKTREE)
        report, _ = sweep.run(s, tmp_path / "cluster", cluster.scheduler_address, chunk=3)
        assert len(client.scheduler_info()["workers"]) == 2
    assert engine.calls == []  # the workers ran the 3 chunks, not this process
    assert report["scheduler"] == cluster.scheduler_address
    assert (tmp_path / "cluster" / "sweep.csv").read_bytes() == (tmp_path / "inline" / "sweep.csv").read_bytes()


@pytest.mark.slow
def test_the_default_local_cluster_through_the_command(tmp_path, engine, capsys):
    text = SHORT + 'samples = { count = 4, seed = 9 }\n[vary]\n"start.perturb" = [0, 0.01]\n'
    path = _spec(tmp_path, text)
    sweep.run(spec.load(path), tmp_path / "inline", "inline")
    engine.calls.clear()
    assert cli.main(["sweep", str(path), "--out", str(tmp_path / "local"), "--workers", "2", "--chunk", "2"]) == 0
    assert "scheduler local" in capsys.readouterr().out and engine.calls == []
    assert (tmp_path / "local" / "sweep.csv").read_bytes() == (tmp_path / "inline" / "sweep.csv").read_bytes()


def test_an_unreachable_scheduler_is_a_quick_clear_error(tmp_path, capsys):
    path = _spec(tmp_path, SHORT + "samples = { count = 1 }\n")
    start = time.perf_counter()
    with pytest.raises(SchedulerUnreachable, match=r"cannot reach the Dask scheduler 'tcp://127.0.0.1:9' within 5 s"):
        sweep.run(spec.load(path), tmp_path / "out", "tcp://127.0.0.1:9")
    assert time.perf_counter() - start < 8.0
    argv = ["sweep", str(path), "--out", str(tmp_path / "out"), "--scheduler", "tcp://127.0.0.1:9", "--workers", "2"]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert "--workers 2 is for the local cluster" in err and err.count("\n") == 1


def test_a_chunk_keeps_a_quoted_line_break_in_a_cell(tmp_path):
    """A CSV cell holding a line break (a gait's refusal, quoted as the csv module writes it): read back from the
    chunk file as written, \r\n included (its CSV is read with newline=""), and it passes the row check."""
    s = spec.load(_spec(tmp_path, SHORT + "samples = { count = 1 }\n"))
    (case,) = s.cases()
    refusal = "line one\r\nline two"
    path = table.write_chunk(tmp_path, s, [evaluate.Row(case.index, case.values, case.seed, None, None, refusal)])
    (row,) = table.read_chunk(path, s, s.cases())
    assert row[-2:] == ["", refusal]


def test_a_folder_of_another_spec_names_both_hashes(tmp_path):
    """The folder's sweep.json has another hash: refused before anything runs, naming the first 12 hex digits of
    the folder's hash and of this spec's."""
    s = spec.load(_spec(tmp_path, SHORT + 'samples = { count = 1, seed = 1 }\n[vary]\n"start.perturb" = [0, 0.01]\n'))
    out = tmp_path / "out"
    out.mkdir()
    other = "0123456789abcdef" * 4
    (out / sweep.MARKER).write_text(json.dumps({"format": spec.FORMAT, "status": "incomplete", "hash": other}))
    with pytest.raises(SweepMismatch) as info:
        sweep.run(s, out, "inline")
    assert f"(hash {other[:12]}…, this spec's is {s.hash[:12]}…)" in str(info.value)
    assert sorted(p.name for p in out.iterdir()) == [sweep.MARKER]


def test_run_evaluates_its_chunks_on_the_client_it_connected(tmp_path, monkeypatch):
    """With a scheduler, the chunks go to the client that ``cluster.connect`` returned (a stand-in here: the chunks
    are then evaluated in this process, as the inline scheduler does)."""
    client = object()
    seen = []
    real_map = cluster.map_chunks

    @contextmanager
    def connect(scheduler, workers=None, chunks=1, security=None, dashboard=None):
        yield client

    def map_chunks(function, args, chunks, on=None):
        seen.append(on)
        return real_map(function, args, chunks, None)

    monkeypatch.setattr(cluster, "connect", connect)
    monkeypatch.setattr(cluster, "map_chunks", map_chunks)
    s = spec.load(_spec(tmp_path, SHORT + 'samples = { count = 1, seed = 1 }\n[vary]\n"start.perturb" = [0, 0.01]\n'))
    report, _ = sweep.run(s, tmp_path / "out", "local", workers=1)
    assert seen == [client] and report["walks_run"] == 1
