"""Input checks shared by the modules: each raises a :mod:`naodyn.errors` type naming the bad value."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from naodyn.errors import InvalidChoice, InvalidShape, NonFiniteValue, OutOfRange

#: The two support sides of the thesis chain: the foot that stands on the ground and carries frame 0.
SUPPORTS = ("right", "left")


def choice(what: str, value: object, choices: Iterable[object]) -> object:
    """Return ``value`` if it is one of ``choices``, else raise :class:`~naodyn.errors.InvalidChoice`."""
    choices = tuple(choices)
    if value not in choices:
        raise InvalidChoice(what, value, choices)
    return value


def support(side: str) -> str:
    """Validate a support side ("right" or "left")."""
    return choice("support side", side, SUPPORTS)  # type: ignore[return-value]


def other_side(side: str) -> str:
    """The other foot: "left" for "right" and "right" for "left"."""
    return SUPPORTS[1 - SUPPORTS.index(support(side))]


def vector(what: str, x: object, n: int) -> np.ndarray:
    """Return ``x`` as a finite float vector of length ``n`` (a list, a 1-D array or an n × 1 column).

    Raise a naodyn error naming ``what`` and the bad shape or entry otherwise.
    """
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidShape(what, np.shape(np.asarray(x, dtype=object)), (n,)) from exc
    if arr.shape == (n, 1):  # a column vector, as Pinocchio (Eigen) also accepts
        arr = arr[:, 0]
    if arr.shape != (n,):
        raise InvalidShape(what, arr.shape, (n,))
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise NonFiniteValue(what, int(bad[0]), float(arr[bad[0]]))
    return arr


def _interval(low: float | None, high: float | None, low_open: bool, high_open: bool, unit: str) -> str:
    """The valid range in words, as the errors print it: ``[0, 1] s``, ``> 0 m``, ``<= 10``."""
    suffix = f" {unit}" if unit else ""
    if low is not None and high is not None:
        return f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}{suffix}"
    if low is not None:
        return f"{'>' if low_open else '>='} {low:g}{suffix}"
    if high is not None:
        return f"{'<' if high_open else '<='} {high:g}{suffix}"
    return f"a finite real number{suffix}"


def real(
    what: str,
    value: object,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
) -> float:
    """Return ``value`` as a finite float in the given range, else raise :class:`~naodyn.errors.OutOfRange`.

    Python and NumPy reals and integers (and 0-d arrays of them) are accepted; a bool, a string, NaN, ±inf or a
    value outside ``[low, high]`` (``low_open`` / ``high_open`` exclude the bound) is refused with the range in words.
    """
    valid = _interval(low, high, low_open, high_open, unit)
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise OutOfRange(what, value, valid)
    try:
        x = float(value)
    except OverflowError:  # an integer beyond the float range (TOML and JSON integers are unbounded)
        raise OutOfRange(what, value, valid) from None
    if not np.isfinite(x):
        raise OutOfRange(what, x, valid)
    below = low is not None and (x <= low if low_open else x < low)
    above = high is not None and (x >= high if high_open else x > high)
    if below or above:
        raise OutOfRange(what, x, valid)
    return x


def integer(what: str, value: object, *, low: int | None = None, high: int | None = None) -> int:
    """Return ``value`` as an int in ``[low, high]``, else raise :class:`~naodyn.errors.OutOfRange`.

    Python and NumPy integers are accepted, and so is a float with an integral value (``64.0``, as TOML and JSON
    give it); a bool, a fractional or non-finite number or a value out of range is refused with the range in words.
    """
    bounds = [f"{op} {b}" for op, b in ((">=", low), ("<=", high)) if b is not None]
    valid = " ".join(["an integer", " and ".join(bounds)]).strip()
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise OutOfRange(what, value, valid)
    if isinstance(value, (float, np.floating)) and not (np.isfinite(value) and float(value).is_integer()):
        raise OutOfRange(what, value, valid)
    n = int(value)
    if (low is not None and n < low) or (high is not None and n > high):
        raise OutOfRange(what, float(value) if isinstance(value, (float, np.floating)) else n, valid)
    return n
