"""One call per job from Python (``naodyn.walk``, ``naodyn.sweep``, ``naodyn.verify``): the ``naodyn`` command's
files are those calls' results written down, and bad input is one clear error."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import naodyn
from naodyn import cli
from naodyn.errors import InvalidChoice, InvalidSweepSpec
from naodyn.sim.result import Result
from naodyn.sweeps import table

#: One step of Table 6.1's walk, K_p varied: three short walks (the sweep of examples/sweep_in_python.py).
SPEC = {"walk": {"steps": 1}, "samples": {"method": "grid"}, "vary": {"gains.kp": [0.5, 2.0]}}


def test_walk_is_the_walk_of_naodyn_walk(tmp_path):
    """The in-memory result and the CLI's result.npz hold the same arrays (the CLI writes naodyn.walk's walk)."""
    result = naodyn.walk(steps=1)
    assert isinstance(result, Result) and result.model == "thesis-legs" and result.dt == 1e-3
    assert cli.main(["walk", "--steps", "1", "--no-html", "--out", str(tmp_path / "w")]) == 0
    saved = Result.load(tmp_path / "w" / "result.npz")
    for name in ("t", "q", "v", "a", "tau", "q_ref", "wrench", "zmp"):
        np.testing.assert_array_equal(getattr(saved, name), getattr(result, name), err_msg=name)


def test_walk_refuses_an_unknown_setting():
    with pytest.raises(InvalidChoice, match="walk setting.*'stpes'") as info:
        naodyn.walk(stpes=1)
    assert "\n" not in str(info.value) and "steps" in str(info.value)


def test_sweep_rows_are_sweep_csv(tmp_path):
    """naodyn.sweep's rows, written as naodyn sweep writes cells, are the bytes of sweep.csv; the dict, the TOML file
    and the Spec give the same rows."""
    rows = naodyn.sweep(SPEC)
    path = tmp_path / "spec.toml"
    path.write_text('walk = { steps = 1 }\nsamples = { method = "grid" }\n[vary]\n"gains.kp" = [0.5, 2.0]\n')
    assert naodyn.sweep(path) == rows
    out = tmp_path / "sweep"
    assert cli.main(["sweep", str(path), "--out", str(out), "--scheduler", "inline"]) == 0
    with open(out / "sweep.csv", newline="") as f:
        header, *cells = list(csv.reader(f))
    assert [list(r) for r in rows] == [header] * len(rows)
    assert [[table._cell(x) for x in r.values()] for r in rows] == cells
    assert [r["gains.kp [factor]"] for r in rows] == [0.5, 2.0]
    assert rows[0]["max_abs_error_rad"] > rows[1]["max_abs_error_rad"]  # the stiffer PID tracks closer


def test_sweep_refuses_a_bad_spec():
    with pytest.raises(InvalidSweepSpec, match="not list"):
        naodyn.sweep([1, 2])  # type: ignore[arg-type]
    with pytest.raises(InvalidChoice, match="table"):
        naodyn.sweep({**SPEC, "wlak": {}})


def test_verify_report_is_verify_json(tmp_path):
    """naodyn verify's verify.json is naodyn.verify's report of the same file, key for key."""
    walk = naodyn.walk(steps=1)
    path = walk.save(tmp_path / "walk.npz")
    report = naodyn.verify(path, stiffnesses=[50])
    assert cli.main(["verify", str(path), "--out", str(tmp_path / "v"), "--stiffness", "50"]) == 0
    written = json.loads((tmp_path / "v" / "verify.json").read_text(encoding="utf-8"))
    assert written == json.loads(json.dumps(report.as_dict()))
    in_memory = naodyn.verify(walk, stiffnesses=[50])  # the Result itself: the same targets, the same MuJoCo run
    assert in_memory.runs == report.runs and in_memory.source != report.source
