"""naodyn.sweeps.run on a finished sweep: rerunning it (a resume with nothing left) with ``--workers`` for the local
cluster runs no walk, starts no cluster and reuses every row, whatever the workers asked for."""

from __future__ import annotations

import distributed
import pytest

from naodyn.errors import OutOfRange
from naodyn.sweeps import evaluate, spec
from naodyn.sweeps import run as sweep

#: One walk of one step at 5 ms.
ONE_WALK = (
    'walk = { gait = "table6.1", model = "thesis-legs", controller = "pid", steps = 1, dt = 0.005 }\n'
    'samples = { method = "random", count = 1 }\n'
)


def test_a_finished_sweep_rerun_with_local_workers_starts_no_cluster(tmp_path, monkeypatch):
    path = tmp_path / "spec.toml"
    path.write_text(ONE_WALK, encoding="utf-8")
    s = spec.load(path)
    out = tmp_path / "sweep"
    first, _ = sweep.run(s, out, "inline")
    assert (first["walks_run"], first["walks_reused"]) == (1, 0)
    before = (out / "sweep.csv").read_bytes()

    def refused(*args, **kwargs):
        raise AssertionError("a walk or a cluster was started for a finished sweep")

    monkeypatch.setattr(distributed, "LocalCluster", refused)
    monkeypatch.setattr(evaluate, "evaluate_chunk", refused)
    again, _ = sweep.run(s, out, "local", workers=2)
    assert (again["walks_run"], again["walks_reused"], again["chunks_run"]) == (0, 1, 0)
    assert (out / "sweep.csv").read_bytes() == before


@pytest.mark.parametrize("scheduler", ["inline", "tcp://127.0.0.1:1"])
def test_workers_stay_refused_where_they_mean_nothing_even_with_nothing_to_run(tmp_path, scheduler):
    """The other direction: --workers with the inline scheduler or an address is an error of the command, finished
    sweep or not (the finished rerun must not hide it)."""
    path = tmp_path / "spec.toml"
    path.write_text(ONE_WALK, encoding="utf-8")
    s = spec.load(path)
    out = tmp_path / "sweep"
    sweep.run(s, out, "inline")
    refused = r"^workers = 2 is out of range; valid: omitted (for the inline scheduler|with a scheduler address)"
    with pytest.raises(OutOfRange, match=refused):
        sweep.run(s, out, scheduler, workers=2)
