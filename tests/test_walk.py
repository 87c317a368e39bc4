"""``naodyn walk`` end to end: every file written with sane content; bad options exit 2 with one line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from naodyn import cli
from naodyn.io.result import Result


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
