"""``naodyn walk`` end to end: every file written with sane content; bad options exit 2 with one line; a reused
folder holds exactly the new run; Ctrl-C leaves the earlier run as it was."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO

from naodyn import cli
from naodyn.sim.result import Result


@pytest.fixture(scope="module")
def walk_dir(tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("walk")
    assert cli.main(["walk", "--steps", "1", "--out", str(out)]) == 0
    return out


def test_walk_writes_every_file(walk_dir):
    names = {
        "summary.json",
        "result.npz",
        "result.csv",
        "tracking.png",
        "error.png",
        "torque.png",
        "zmp.png",
        "walk.html",
    }
    assert names <= {p.name for p in walk_dir.iterdir()}
    for png in ("tracking.png", "error.png", "torque.png", "zmp.png"):
        assert (walk_dir / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and (walk_dir / png).stat().st_size > 20_000
    html = (walk_dir / "walk.html").read_text()
    assert "set_animation" in html or "animation" in html
    assert (walk_dir / "walk.html").stat().st_size < 20e6


def test_summary_and_result_agree(walk_dir):
    report = json.loads((walk_dir / "summary.json").read_text())
    result = Result.load(walk_dir / "result.npz")
    assert report["samples"] == len(result) == 2001  # one step and the closing step, 1 kHz
    assert report["settings"]["controller_used"] == "pid (implicit-pd)"
    for j, joint in enumerate(report["joints"]):
        assert joint["max_abs_error_rad"] == pytest.approx(np.abs(result.error[:, j]).max())
        assert 0 < joint["peak_tau_to_limit"] < 1
    assert 0 < report["joints"][0]["max_abs_error_rad"] < 4e-3
    assert report["hip_yaw_pitch_max_defect_rad"] < 1e-3
    assert -50 < report["zmp"]["min_margin_mm"] < 0 < report["zmp"]["fraction_inside_sole"] < 1
    assert report["real_time_factor"] > 0
    rows = (walk_dir / "result.csv").read_text().splitlines()
    assert rows[0].startswith("t [s],step,support,") and "tau12 [N m]" in rows[0] and len(rows) == 2002


def test_walk_prints_the_table_and_the_paths(tmp_path, capsys):
    assert (
        cli.main(["walk", "--steps", "1", "--controller", "computed-torque", "--no-html", "--out", str(tmp_path)]) == 0
    )
    out = capsys.readouterr().out
    assert "theta12" in out and "ZMP margin" in out and f"wrote {tmp_path / 'summary.json'}" in out
    assert not (tmp_path / "walk.html").exists()


@pytest.mark.parametrize(
    "argv,message",
    [
        (
            ["walk", "--controller", "lqr"],
            "unknown controller 'lqr'; valid choices: 'pid', 'pd-gravity', 'computed-torque'",
        ),
        (["walk", "--model", "nao6"], "unknown model 'nao6'; valid choices: 'thesis-legs', 'nao-h25-legs', 'nao-h25'"),
        (["walk", "--pattern", "zigzag"], "unknown pattern 'zigzag'; valid choices: 'cycloidal', 'preview'"),
        (["walk", "--model", "nao-h25", "--integrator", "rk4"], "for the whole-body model nao-h25"),
        (["walk", "--gait", "table9"], "unknown gait 'table9'"),
        (["walk", "--dt", "0.5"], "dt = 0.5 is out of range; valid: [1e-05, 0.01] s"),
        (["walk", "--steps", "0"], "steps = 0 is out of range"),
        (["walk", "--integrator", "euler"], "unknown integrator 'euler'"),
    ],
)
def test_bad_options_exit_2_with_one_line(argv, message, tmp_path, capsys):
    assert cli.main(argv + ["--out", str(tmp_path), "--no-html"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("naodyn: error: ") and message in err and err.count("\n") == 1


def test_compare_adds_the_balance_table_to_the_summary(tmp_path, capsys, monkeypatch):
    """The comparison itself runs end to end in test_balance; here only its way into summary.json and the output
    (balance.compare replaced by two real rows of a one-step run, to keep this test fast)."""
    from naodyn.studies import balance

    rows = [
        balance.evaluate("table6.1", "cycloidal", "thesis-legs", steps=1),
        balance.evaluate("table6.1", "preview", "thesis-legs", steps=1),
    ]
    calls = []
    monkeypatch.setattr(balance, "compare", lambda **kwargs: calls.append(kwargs) or rows)
    assert cli.main(["walk", "--steps", "1", "--no-html", "--compare", "--out", str(tmp_path)]) == 0
    assert calls == [{"dt": 1e-3, "steps": 1}]
    report = json.loads((tmp_path / "summary.json").read_text())
    assert [r["pattern"] for r in report["comparison"]] == ["cycloidal", "preview"]
    assert report["comparison"][1]["admissible"] and not report["comparison"][0]["admissible"]
    out = capsys.readouterr().out
    assert "balance comparison" in out and "preview   thesis-legs" in out


def test_the_summary_lists_exactly_the_files_of_the_folder(walk_dir):
    files = json.loads((walk_dir / "summary.json").read_text())["files"]
    assert files == {p.name: str(walk_dir / p.name) for p in walk_dir.iterdir()}
    assert "summary.json" in files and "walk.html" in files


def test_a_reused_folder_holds_only_the_new_run(walk_dir, tmp_path, capsys):
    """A run with --no-html, then one of the whole robot, into the folder of a full run: nothing of the earlier run
    is left beside the new files, and each summary lists exactly the folder's files."""
    out = tmp_path / "run"
    shutil.copytree(walk_dir, out)
    chain = {"summary.json", "result.npz", "result.csv", "tracking.png", "error.png", "torque.png", "zmp.png"}
    cases = [
        (["--no-html"], chain),
        (["--model", "nao-h25", "--no-html"], chain),
    ]
    for options, names in cases:
        assert cli.main(["walk", "--steps", "1", *options, "--out", str(out)]) == 0
        assert {p.name for p in out.iterdir()} == names
        files = json.loads((out / "summary.json").read_text())["files"]
        assert files == {name: str(out / name) for name in names}
        printed = capsys.readouterr().out
        assert all(f"wrote {out / name}" in printed for name in names)
    assert os.listdir(tmp_path) == ["run"]  # no temporary or backup sibling left


def test_ctrl_c_mid_walk_leaves_the_earlier_run_as_it_was(walk_dir, tmp_path):
    """SIGINT while a long walk simulates into the folder of an earlier complete run: one line on stderr, exit 130,
    the folder byte for byte the earlier run's, no temporary sibling left."""
    out = tmp_path / "run"
    shutil.copytree(walk_dir, out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    exe = Path(sys.executable).with_name("naodyn")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")]))}
    proc = subprocess.Popen(
        [exe, "walk", "--gait", "table7.1", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        deadline = time.monotonic() + 120
        while not list(tmp_path.glob(".run.tmp-*")):  # the temporary sibling: the simulation is starting
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the walk did not start"
            time.sleep(0.02)
        time.sleep(0.5)  # into the simulation (a table7.1 walk simulates for tens of seconds)
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130 and stderr == "naodyn: interrupted\n", (proc.returncode, stderr)
    assert stdout.startswith("naodyn walk: table7.1 gait") and "wrote" not in stdout
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert os.listdir(tmp_path) == ["run"]
