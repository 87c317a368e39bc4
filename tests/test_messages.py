"""The numbers and warnings of naodyn's messages (issue 19 §5 "Messages"): a value and its bound print apart whenever
they differ, no number prints with hundreds of digits or as ``np.float64(...)``, and the command prints a warning as
one ``naodyn: warning:`` line."""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np
import pytest

from naodyn import cli, formatting, gait, validation
from naodyn.cli import info
from naodyn.errors import InvalidChoice, NonFiniteValue, OutOfRange, UnusableCacheWarning


def test_a_value_just_outside_its_bound_prints_unlike_the_bound():
    """Once ``f_c = 0.012 … valid: [0.012, 0.1]``: the bound printed with 6 digits looked like the value."""
    low = 0.012000000000000002  # the next float above 0.012
    with pytest.raises(OutOfRange) as err:
        validation.real("f_c", 0.012, low=low, high=0.1, unit="m")
    assert str(err.value) == "f_c = 0.012 is out of range; valid: [0.012000000000000002, 0.1] m"
    with pytest.raises(OutOfRange) as err:
        validation.real("x", 1.0000001, high=np.nextafter(1.0000001, 0))
    assert "valid: <= 1.0000000999999998" in str(err.value)


@pytest.mark.parametrize(
    "check, shown",
    [
        (lambda: validation.integer("steps", 10**308 * 10, high=100), "steps = 1e+309 is"),
        (lambda: validation.real("dt", 2**1024, high=1.0), "dt = 1.7976931348623159e+308 is"),
        (lambda: validation.integer("steps", -(10**5000), low=1), "steps = -1e+5000 is"),
    ],
)
def test_a_huge_integer_prints_in_exponent_form(check, shown):
    """Once printed with all its 309 digits (and 10**5000 is beyond what str() of an int may print)."""
    with pytest.raises(OutOfRange) as err:
        check()
    assert str(err.value).startswith(shown) and len(str(err.value)) < 120, str(err.value)


def test_numpy_scalars_print_as_the_numbers_they_hold():
    """Once ``steps = np.float64(2.5)``: a NumPy scalar reached the message as its repr."""
    with pytest.raises(OutOfRange) as err:
        validation.integer("steps", np.float64(2.5), low=1)
    assert str(err.value).startswith("steps = 2.5 is out of range")
    assert "np." not in str(OutOfRange("x", np.float32(0.5), "[0, 1]"))
    assert "np." not in str(NonFiniteValue("q", 3, np.float64("nan")))
    assert str(InvalidChoice("side", np.str_("up"), ("right", "left"))) == (
        "unknown side 'up'; valid choices: 'right', 'left'"
    )


@pytest.mark.parametrize(
    "value, text",
    [
        (0.012, "0.012"),
        (150.0, "150.0"),
        (1e-5, "1e-05"),
        (1e16, "1e+16"),
        (float("inf"), "inf"),
        (float("nan"), "nan"),
        (np.int64(7), "7"),
        (np.array(2.5), "2.5"),
        (10**17 - 1, "99999999999999999"),
        (10**17, "1e+17"),
        ("x" * 1000 + "y", "'" + "x" * 97 + "..." + "x" * 96 + "y'"),
    ],
)
def test_the_formatter(value, text):
    assert formatting.number(value) == text


def test_the_command_prints_a_cache_warning_on_one_line(monkeypatch, capsys):
    """Once Python's two lines: ``FILE:LINE: UnusableCacheWarning: …`` and the source line of the call."""
    shown = info.model_info

    def warn_then_show(*args, **kwargs):
        warnings.warn(
            UnusableCacheWarning("naodyn cache entry /x not used: damaged; the model was derived in memory"),
            stacklevel=1,
        )
        return shown(*args, **kwargs)

    monkeypatch.setattr(info, "model_info", warn_then_show)
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        assert cli.main(["info"]) == 0
    err = capsys.readouterr().err
    assert set(err.splitlines()) == {
        "naodyn: warning: naodyn cache entry /x not used: damaged; the model was derived in memory"
    }, err


def test_a_gait_check_prints_numpy_parameters_as_numbers():
    """A sweep samples its parameters as NumPy floats; the checks that name another parameter printed them by repr:
    ``T = 0.1 is out of range; valid: >= T1 = np.float64(0.2) s``."""
    with pytest.raises(OutOfRange) as err:
        replace(gait.TABLE_6_1, T1=np.float64(0.2), T=np.float64(0.1))
    assert "np." not in str(err.value) and ">= T1 = 0.2 s" in str(err.value), str(err.value)
