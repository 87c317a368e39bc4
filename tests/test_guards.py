"""Size guards: every allocating path estimates its samples first and refuses beyond the cap
(:func:`naodyn.validation.sample_budget`, :class:`naodyn.errors.TooLarge`) with the estimate and the cap, quickly and
without allocating; ``--max-samples`` / ``NAODYN_MAX_SAMPLES`` / :func:`naodyn.validation.sample_cap` raise the cap.
"""

from __future__ import annotations

import math
import time
import tracemalloc
from dataclasses import replace

import numpy as np
import pytest

from naodyn import cli, gait, validation, viz
from naodyn.errors import OutOfRange, TooLarge
from naodyn.formatting import count_text
from naodyn.sim.result import Result

#: The default cap as the errors print it.
CAP = f"valid: at most {validation.MAX_SAMPLES:,} samples (raise the cap with --max-samples N or NAODYN_MAX_SAMPLES=N"
#: What a guard may take: seconds (the first command of a run imports its modules) and bytes traced by tracemalloc.
SECONDS, PEAK_BYTES = 30.0, 100e6


def make_result(t: np.ndarray, dt: float = 1e-3) -> Result:
    """A result the viewer accepts: the robot standing, right support, at times t."""
    n = len(t)

    def z(*shape: int) -> np.ndarray:
        return np.zeros((n, *shape))

    return Result(
        model="thesis-legs",
        controller="test",
        dt=dt,
        t=np.asarray(t, dtype=float),
        step=np.zeros(n, dtype=int),
        support=np.array(["right"] * n),
        support_ankle=z(3),
        q=z(12),
        v=z(12),
        a=z(12),
        tau=z(12),
        q_ref=z(12),
        v_ref=z(12),
        pelvis_ref=z(3),
        foot_ref=z(3),
        wrench=z(6),
        zmp=z(3),
        zmp_margin=z(),
    )


def refused(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    """Run ``naodyn argv``; it must exit 2 with one ``naodyn: error:`` line, quickly and without allocating the
    estimate. Returns the line."""
    tracemalloc.start()
    start = time.perf_counter()
    try:
        code = cli.main(argv)
        seconds = time.perf_counter() - start
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.startswith("naodyn: error: ") and err.count("\n") == 1 and "Traceback" not in err, err
    assert seconds < SECONDS and peak < PEAK_BYTES, (seconds, peak)
    return err


# ----------------------------------------------------------------------------------------------------------------
# One per allocating path, through naodyn.cli.main
# ----------------------------------------------------------------------------------------------------------------


def test_walk_steps(tmp_path, capsys):
    err = refused(["walk", "--steps", "10000000", "--no-html", "--out", str(tmp_path / "w")], capsys)
    assert "the cycloidal references of a 10,000,000-step walk (1e+07 s every 0.001 s)" in err
    assert "would need 10,000,001,001 samples (about 22 TB)" in err and CAP in err
    assert not (tmp_path / "w").exists()


def test_walk_steps_of_the_comparison(tmp_path, capsys):
    """Table 6.1 alone fits, the comparison's Table 7.1 (20 s steps) does not: refused before the walk runs."""
    err = refused(["walk", "--steps", "3000", "--compare", "--no-html", "--out", str(tmp_path / "w")], capsys)
    assert "3,000-step walk (3001 s every 0.001 s) would need 3,001,001 samples" in err and CAP in err
    assert not (tmp_path / "w").exists()


def test_gait_file_with_a_long_period(tmp_path, capsys):
    toml = tmp_path / "slow.toml"
    toml.write_text('base = "table-6.1"\nT = 1e4\n')
    err = refused(["walk", "--gait", str(toml), "--no-html", "--out", str(tmp_path / "w")], capsys)
    assert "4-step walk (50000 s every 0.001 s) would need 50,000,001 samples" in err and CAP in err
    err = refused(["export", "csv", "--gait", str(toml), "--out", str(tmp_path / "x.csv")], capsys)
    assert "4-step walk (50000 s every 0.001 s) would need 50,000,001 samples" in err and CAP in err


def test_gait_file_with_many_steps(tmp_path, capsys):
    """The reach check of the gait parameters samples every step: it is estimated before it runs."""
    toml = tmp_path / "long.toml"
    toml.write_text('base = "table-6.1"\nsteps = 100000000\n')
    err = refused(["export", "csv", "--gait", str(toml), "--out", str(tmp_path / "x.csv")], capsys)
    assert "the pattern of a 100,000,000-step walk at 81 samples per step would need 8,100,000,081 samples" in err
    assert CAP in err


def test_walk_preview_pattern(tmp_path, capsys):
    err = refused(
        ["walk", "--pattern", "preview", "--steps", "100000", "--no-html", "--out", str(tmp_path / "w")], capsys
    )
    assert "the preview references of a 100,000-step walk (120004 s every 0.001 s)" in err
    assert "would need 120,004,201 samples" in err and CAP in err


def test_export_dt(tmp_path, capsys):
    err = refused(["export", "csv", "--dt", "1e-9", "--out", str(tmp_path / "x.csv")], capsys)
    assert "4-step walk (100 s every 1e-09 s) would need 100,000,000,001 samples (about 220 TB)" in err
    assert CAP in err
    err = refused(["export", "npz", "--dt", "5e-324", "--out", str(tmp_path / "x.npz")], capsys)
    assert "would need inf samples (unbounded memory)" in err and CAP in err


def test_export_time_scale(tmp_path, capsys):
    """Estimated from the gait's duration, before its references are computed."""
    err = refused(["export", "naoqi", "--time-scale", "1e6", "--out", str(tmp_path / "x.json")], capsys)
    assert "the playback on the 1 ms grid (100 s walk x time scale 1e+06)" in err
    assert "would need 100,000,000,001 samples" in err and CAP in err


def test_export_lead_in(tmp_path, capsys):
    err = refused(
        ["export", "webots", "--gait", "table6.1", "--lead-in", "1e9", "--out", str(tmp_path / "x.motion")], capsys
    )
    assert "(1e+09 s lead-in + 5 s walk x time scale 1) would need 1,000,000,005,001 samples" in err and CAP in err


def test_export_of_a_result_whose_last_time_is_huge(tmp_path, capsys):
    path = make_result([0.0, 5e11, 1e12], dt=5e11).save(tmp_path / "big.npz")  # a valid file: evenly sampled
    err = refused(["export", "naoqi", "--result", str(path), "--out", str(tmp_path / "x.json")], capsys)
    assert "1e+12 s walk x time scale 1) would need 1.00e+15 samples" in err and CAP in err


def test_check_states(capsys):
    err = refused(["check", "--states", "1e9"], capsys)
    assert "the random states of the check would need 1,000,000,000 samples (about 288 GB)" in err and CAP in err
    assert "would need 1,000,000,000 samples" in refused(["check", "--states", "1000000000"], capsys)


@pytest.mark.parametrize("html", [True, False])
def test_view_of_a_result_whose_last_time_is_huge(tmp_path, capsys, html):
    """Refused before any meshcat server starts (the live viewer too). A saved result is sampled every dt, so its
    frames never outnumber its samples: the file whose last time jumps to 1e12 s is refused by its reader (naming
    dt), and the frame cap guards results built in Python."""
    result = make_result([0.0, 1e-3, 1e12])
    path = result.save(tmp_path / "big.npz")
    argv = ["view", str(path)] + (["--html", str(tmp_path / "x.html")] if html else [])
    err = refused(argv, capsys)
    assert "big.npz: field 'dt' = 0.001 s is not the sampling step of t" in err
    assert not (tmp_path / "x.html").exists()
    with pytest.raises(TooLarge) as refusal:
        viz.recording_html(result)
    assert "the animation of 1e+12 s at 30 fps would need 30,000,000,000,001 samples (about 900 PB)" in str(
        refusal.value
    )
    assert CAP in str(refusal.value)


# ----------------------------------------------------------------------------------------------------------------
# Raising (and lowering) the cap
# ----------------------------------------------------------------------------------------------------------------


def test_max_samples_raises_the_cap_by_exactly_what_is_needed(tmp_path, capsys):
    """A 1-step Table 6.1 walk at 1 kHz has 2001 samples: a cap of 2000 refuses it, 2001 accepts it."""
    out = tmp_path / "x.csv"
    toml = tmp_path / "one.toml"
    toml.write_text('base = "table-6.1"\nsteps = 1\n')
    err = refused(["export", "csv", "--gait", str(toml), "--out", str(out), "--max-samples", "2000"], capsys)
    assert "would need 2,001 samples (about 4.4 MB); valid: at most 2,000 samples" in err
    assert cli.main(["export", "csv", "--gait", str(toml), "--out", str(out), "--max-samples", "2001"]) == 0
    assert "2001 samples" in capsys.readouterr().out


def test_max_samples_above_the_default(tmp_path, capsys):
    """Table 7.1 every 0.1 ms: 1,000,001 samples, one more than the default cap."""
    argv = ["export", "csv", "--gait", "table7.1", "--dt", "1e-4", "--out", str(tmp_path / "x.csv")]
    assert "would need 1,000,001 samples" in refused(argv, capsys)
    with validation.sample_cap(1_000_001):  # what --max-samples 1000001 sets (not run here: minutes of IK)
        assert validation.max_samples() == 1_000_001
        assert validation.sample_budget("x", validation.sample_count(gait.TABLE_7_1.duration, 1e-4), 1) == 1_000_001


def test_the_environment_variable_sets_the_cap_and_the_option_wins(tmp_path, capsys, monkeypatch):
    toml = tmp_path / "one.toml"
    toml.write_text('base = "table-6.1"\nsteps = 1\n')
    argv = ["export", "csv", "--gait", str(toml), "--out", str(tmp_path / "x.csv")]
    monkeypatch.setenv("NAODYN_MAX_SAMPLES", "2000")
    assert "valid: at most 2,000 samples" in refused(argv, capsys)
    assert cli.main([*argv, "--max-samples", "2001"]) == 0
    monkeypatch.setenv("NAODYN_MAX_SAMPLES", "2001")
    assert cli.main(argv) == 0
    capsys.readouterr()
    monkeypatch.setenv("NAODYN_MAX_SAMPLES", "lots")
    assert "NAODYN_MAX_SAMPLES = 'lots' is out of range; valid: an integer >= 1 and <= 1000000000" in refused(
        argv, capsys
    )


def test_check_and_walk_take_max_samples(tmp_path, capsys):
    err = refused(["check", "--states", "3", "--max-samples", "2"], capsys)
    assert "would need 3 samples (about 864 bytes); valid: at most 2 samples" in err
    argv = ["check", "--support", "right", "--states", "3", "--no-errata", "--no-walk", "--max-samples", "3"]
    assert cli.main(argv) == 0
    capsys.readouterr()
    err = refused(["walk", "--steps", "1", "--no-html", "--out", str(tmp_path), "--max-samples", "2000"], capsys)
    assert "1-step walk (2 s every 0.001 s) would need 2,001 samples" in err


@pytest.mark.parametrize(
    "text,shown",
    [("0", "0"), ("-5", "-5"), ("1.5", "1.5"), ("nan", "nan"), ("inf", "inf"), ("1e10", "10000000000.0"), ("x", "'x'")],
)
def test_max_samples_is_ranged(text, shown, capsys):
    err = refused(["check", f"--max-samples={text}"], capsys)
    assert f"--max-samples = {shown} is out of range; valid: an integer >= 1 and <= 1000000000" in err


# ----------------------------------------------------------------------------------------------------------------
# The library paths
# ----------------------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def one_step() -> gait.References:
    return gait.references(replace(gait.TABLE_6_1, steps=1), 1e-3)  # 2001 samples


def test_simulators_refuse_beyond_the_cap(one_step):
    from naodyn.sim import simulate

    with validation.sample_cap(2000):
        with pytest.raises(TooLarge, match="the thesis-legs simulation would need 2,001 samples"):
            simulate(one_step)
        with pytest.raises(TooLarge, match="the whole-body simulation would need 2,001 samples"):
            simulate(replace(one_step, model="nao-h25-legs"), model="nao-h25")


def test_library_paths_refuse_beyond_the_cap():
    from naodyn.dynamics.symbolic import crosscheck
    from naodyn.gait import preview
    from naodyn.io import Motion, playback
    from naodyn.studies import balance
    from naodyn.viz import scene

    with validation.sample_cap(100):
        with pytest.raises(TooLarge, match=r"the gait references \(5 s every 0.001 s\) would need 5,001 samples"):
            gait.references(gait.TABLE_6_1, 1e-3)
        with pytest.raises(TooLarge, match="the preview references"):
            preview.pattern(gait.TABLE_6_1, 1e-3)
        with pytest.raises(TooLarge, match="the cart-table margin"):
            balance.cart_table_margin(gait.TABLE_6_1, np.zeros(3))
        with pytest.raises(TooLarge, match="the pattern of a 4-step walk at 81 samples per step"):
            gait.GaitParameters(**{**gait.TABLE_6_1.__dict__})
        with pytest.raises(TooLarge, match="the random states of the check would need 101 samples"):
            crosscheck.random_states(101, 12)
        with pytest.raises(TooLarge, match="the animation of 10 s at 30 fps would need 301 samples"):
            scene.frame_rows(np.linspace(0, 10, 11), 30)
        motion = Motion.from_result(make_result(np.linspace(0, 0.05, 51)), "q", "test")
        with pytest.raises(TooLarge, match=r"the playback on the 1 ms grid \(0.25 s lead-in \+ 0.05 s walk"):
            playback.play(motion)
    assert len(playback.play(motion).tau) == 301  # within the default cap


def test_sample_budget():
    assert validation.sample_budget("x", 5, 8, cap=5) == 5
    for count in (6, math.inf, math.nan, 10**400):
        with pytest.raises(TooLarge) as err:
            validation.sample_budget("the thing", count, 8, cap=5)
        assert str(err.value).startswith("the thing would need ") and "valid: at most 5 samples" in str(err.value)
    assert "would need inf samples (unbounded memory)" in str(err.value)
    assert count_text(10**400) == "more than 1e308" and count_text(10**15) == "1.00e+15"
    assert err.value.cap == 5 and err.value.count == math.inf
    assert validation.sample_count(5.0, 1e-3) == 5001 and validation.sample_count(1e300, 1e-300) == math.inf
    assert validation.product(10**400, 1.0) == math.inf and validation.product(2, 3.0) == 6.0


def test_sample_cap_nests_and_restores(monkeypatch):
    monkeypatch.delenv("NAODYN_MAX_SAMPLES", raising=False)
    assert validation.max_samples() == validation.MAX_SAMPLES == 1_000_000
    with validation.sample_cap(10) as cap:
        assert cap == validation.max_samples() == 10
        with validation.sample_cap(None):
            assert validation.max_samples() == 10
        with validation.sample_cap(20):
            assert validation.max_samples() == 20
        assert validation.max_samples() == 10
    assert validation.max_samples() == validation.MAX_SAMPLES
    with pytest.raises(OutOfRange, match="max samples = 0 is out of range"), validation.sample_cap(0):
        pass
    monkeypatch.setenv("NAODYN_MAX_SAMPLES", " 1e3 ")
    assert validation.max_samples() == 1000


@pytest.mark.parametrize(
    "text,value",
    [("12", 12), (" 1e3", 1000.0), ("0.5", 0.5), ("nan", None), ("-inf", -math.inf), ("x", "x"), ("", "")],
)
def test_parse_number(text, value):
    parsed = validation.parse_number(text)
    if value is None:
        assert math.isnan(parsed)
    else:
        assert parsed == value and type(parsed) is type(value)


def test_numbers_beyond_the_floats_are_out_of_range():
    with pytest.raises(OutOfRange, match="is out of range; valid: > 0 s"):
        validation.real("dt", 10**400, low=0, low_open=True, unit="s")
    with pytest.raises(OutOfRange, match="valid: an integer >= 0 and <= 4294967295"):
        validation.integer("--seed", validation.parse_number("9" * 400), low=0, high=2**32 - 1)
