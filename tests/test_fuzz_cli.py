"""Property-based fuzzing (Hypothesis) of every numeric option of the commands: whatever the text — a float
(NaN, ±inf, huge, tiny, negative), an integer of any size or arbitrary text — ``naodyn.cli.main`` either exits 2
with one ``naodyn: error:`` line on stderr, or runs (exit 0 or 1); never another exception, never a traceback.

Valid draws are kept cheap: a one-step gait, a small ``--max-samples`` (so that any run within range is small: the
sample guards refuse the others at once), ``--no-html``, one support side without errata or walk states. The walk's
figures are replaced by empty files (they are drawn in test_walk) and the viewer's meshcat server by a stub that
records that it was reached (the recording is tested in test_viz).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from test_guards import make_result

from naodyn import cli, validation

#: Texts of numbers that are edge cases of the parsers and the ranges.
SPECIAL = [
    "nan",
    "-nan",
    "NaN",
    "inf",
    "-inf",
    "Infinity",
    "1e308",
    "1e309",
    "-1e308",
    "5e-324",
    "1e-320",
    "0",
    "-0",
    "-0.0",
    "1e9",
    "1e18",
    "9" * 400,
    "-" + "9" * 400,
    "4294967296",
    "",
    " ",
    "1_000",
    "0x10",
    "1/2",
    "\u0661\u0662",  # Arabic-Indic digits: int() reads them
    "auto",
    "true",
    "--",
]

#: Any text an option may be given.
ANY = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-(10**25), max_value=10**25).map(str),
    st.sampled_from(SPECIAL),
    st.text(max_size=16),
)

FUZZ = settings(max_examples=75, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def floats(low: float, high: float) -> st.SearchStrategy[str]:
    """Texts of floats in [low, high]: the valid range and just around it."""
    return st.floats(min_value=low, max_value=high).map(repr)


def integers(low: int, high: int) -> st.SearchStrategy[str]:
    return st.integers(min_value=low, max_value=high).map(str)


def options(**strategies: st.SearchStrategy[str]) -> st.SearchStrategy[list[str]]:
    """Some of the options (``--name=value``; the ``=`` keeps argparse from reading ``-1`` as an option), each
    value from :data:`ANY` or (twice as often) from its strategy, which covers its range and just around it."""
    drawn = st.fixed_dictionaries({}, optional={name: st.one_of(ANY, s, s) for name, s in strategies.items()})
    return drawn.map(lambda d: [f"--{name.replace('_', '-')}={value}" for name, value in d.items()])


def holds(argv: list[str], capsys: pytest.CaptureFixture[str]) -> int:
    """The property: exit 2 with one ``naodyn: error:`` line, or exit 0/1 without a traceback. Returns the code."""
    code = cli.main(argv)
    err = capsys.readouterr().err
    assert "Traceback" not in err, (argv, err)
    if code == 2:
        line = err.split("\r")[-1]  # after the progress bar, which erases itself with carriage returns
        assert line.startswith("naodyn: error: ") and err.count("\n") == 1, (argv, err)
    else:
        assert code in (0, 1), (argv, code, err)
    event(f"exit {code}" + (f": {err.split(': ')[2].split(' = ')[0].split(' would')[0]}" if code == 2 else ""))
    return code


@pytest.fixture
def one_step(tmp_path: Path) -> Path:
    """Table 6.1 with one step: 2 s, 2001 reference samples at 1 kHz."""
    path = tmp_path / "one.toml"
    path.write_text('base = "table-6.1"\nsteps = 1\n')
    return path


@pytest.fixture
def no_figures(monkeypatch: pytest.MonkeyPatch) -> None:
    from naodyn.viz import plots

    def empty(*args: object) -> None:
        Path(args[-1]).write_bytes(b"")

    monkeypatch.setattr(plots, "result_figure", empty)
    monkeypatch.setattr(plots, "zmp_figure", empty)


@FUZZ
@given(
    extra=options(
        dt=floats(5e-6, 2e-2), steps=integers(-2, 3), perturb=floats(-0.01, 0.2), seed=integers(-3, 2**32 + 3)
    )
)
def test_walk(extra, tmp_path, capsys, no_figures):
    holds(["walk", "--steps", "1", "--no-html", "--max-samples", "2100", "--out", str(tmp_path / "w"), *extra], capsys)


@FUZZ
@given(
    extra=options(
        dt=floats(-1e-3, 1.5), time_scale=floats(-1.0, 12.0), tolerance=floats(-1e-3, 0.2), lead_in=floats(-1, 3)
    ),
    fmt=st.sampled_from(["naoqi", "webots", "csv"]),
)
def test_export(extra, fmt, one_step, tmp_path, capsys):
    argv = ["export", fmt, "--gait", str(one_step), "--max-samples", "5000", "--out", str(tmp_path / "x"), *extra]
    holds(argv, capsys)


@FUZZ
@given(extra=options(states=integers(-2, 30), seed=integers(-3, 2**32 + 3), tolerance=floats(-1e-9, 2.0)))
def test_check(extra, capsys):
    argv = ["check", "--support", "right", "--no-errata", "--no-walk", "--states", "1", "--max-samples", "20", *extra]
    holds(argv, capsys)


class Reached(BaseException):
    """The viewer got past every check: it would start its meshcat server now (a BaseException, so that the
    CLI's last-resort handler of unexpected exceptions does not turn it into an internal error)."""


@FUZZ
@given(extra=options(fps=floats(-1.0, 1200.0), max_samples=integers(-1, 4)))
def test_view(extra, tmp_path, capsys, monkeypatch):
    """With the oracle: the viewer is reached exactly when --fps is in (0, 1000] (the result's 1 kHz) and its
    frames fit the cap."""

    def stub(*args: object, **kwargs: object) -> None:
        raise Reached

    monkeypatch.setattr("naodyn.viz.recording.MeshcatSession", stub)
    path = make_result(np.array([0.0, 1e-3, 2e-3])).save(tmp_path / "walk.npz")
    argv = ["view", str(path), "--html", str(tmp_path / "x.html"), *extra]
    try:
        code = holds(argv, capsys)
    except Reached:
        event("reached the viewer")
        code = None
    given_ = dict(a[2:].split("=", 1) for a in extra)
    fps = validation.parse_number(given_.get("fps", "30"))
    cap = validation.parse_number(given_.get("max-samples", str(validation.MAX_SAMPLES)))
    valid_fps = isinstance(fps, (int, float)) and not isinstance(fps, bool) and 0 < fps <= 1000
    whole = isinstance(cap, int) or (isinstance(cap, float) and math.isfinite(cap) and cap.is_integer())
    valid_cap = whole and 1 <= cap <= 10**9
    fits = valid_fps and valid_cap and math.floor(2e-3 * fps + 1e-9) + 1 <= cap
    assert (code is None) == fits, (extra, code)


@FUZZ
@given(cap=st.one_of(ANY, integers(1990, 2010)), how=st.sampled_from(["option", "environment"]))
def test_max_samples(cap, how, one_step, tmp_path, capsys, monkeypatch):
    """Through ``--max-samples`` or ``NAODYN_MAX_SAMPLES``: a one-step gait (2001 samples) runs from a cap of 2001."""
    argv = ["export", "csv", "--gait", str(one_step), "--out", str(tmp_path / "x.csv")]
    if how == "option":
        argv.append(f"--max-samples={cap}")
    else:
        if "\x00" in cap:  # not a possible environment value
            return
        monkeypatch.setenv("NAODYN_MAX_SAMPLES", cap)
    code = holds(argv, capsys)
    value = validation.parse_number(cap)
    if isinstance(value, int) and 2001 <= value <= 10**9:
        assert code == 0
