"""naodyn.validation: the one vocabulary of input checks; each refusal names the value and the valid range."""

from __future__ import annotations

import numpy as np
import pytest

from naodyn import validation
from naodyn.errors import InvalidChoice, OutOfRange


@pytest.mark.parametrize(
    "value,kwargs,message",
    [
        (0.0, {"low": 0, "low_open": True, "unit": "s"}, "dt = 0.0 is out of range; valid: > 0 s"),
        (True, {}, "dt = True is out of range; valid: a finite real number"),
        ("1", {}, "dt = '1' is out of range; valid: a finite real number"),
        (float("nan"), {"low": 0, "high": 1}, "dt = nan is out of range; valid: [0, 1]"),
        (float("inf"), {"low": 0}, "dt = inf is out of range; valid: >= 0"),
        (2.0, {"high": 2, "high_open": True}, "dt = 2.0 is out of range; valid: < 2"),
        (1e-9, {"low": 1e-5, "high": 1e-2, "unit": "s"}, "dt = 1e-09 is out of range; valid: [1e-05, 0.01] s"),
    ],
)
def test_real_refuses_with_the_range(value, kwargs, message):
    with pytest.raises(OutOfRange) as err:
        validation.real("dt", value, **kwargs)
    assert str(err.value) == message


def test_real_accepts_numpy_scalars_and_bounds():
    assert validation.real("x", np.float32(0.5), low=0, high=1) == 0.5
    assert validation.real("x", np.array(3), low=3) == 3.0
    assert validation.real("x", 1, low=0, high=1) == 1.0
    assert type(validation.real("x", np.int64(2))) is float


@pytest.mark.parametrize(
    "value,kwargs,message",
    [
        (0, {"low": 1}, "steps = 0 is out of range; valid: an integer >= 1"),
        (2.5, {"low": 1, "high": 9}, "steps = 2.5 is out of range; valid: an integer >= 1 and <= 9"),
        (10, {"high": 9}, "steps = 10 is out of range; valid: an integer <= 9"),
        (False, {}, "steps = False is out of range; valid: an integer"),
        (float("nan"), {"low": 1}, "steps = nan is out of range; valid: an integer >= 1"),
    ],
)
def test_integer_refuses_with_the_range(value, kwargs, message):
    with pytest.raises(OutOfRange) as err:
        validation.integer("steps", value, **kwargs)
    assert str(err.value) == message


def test_integer_accepts_numpy_and_integral_floats():
    assert validation.integer("n", np.int64(3), low=1) == 3
    assert validation.integer("n", 64.0) == 64
    assert type(validation.integer("n", np.int32(7))) is int


def test_other_side():
    assert validation.other_side("right") == "left" and validation.other_side("left") == "right"
    with pytest.raises(InvalidChoice):
        validation.other_side("both")
