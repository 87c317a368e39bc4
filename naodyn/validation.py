"""Input checks shared by the modules: each raises a :mod:`naodyn.errors` type naming the bad value."""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from naodyn.errors import InvalidChoice, InvalidShape, NonFiniteValue, OutOfRange, TooLarge
from naodyn.formatting import bound, number

#: The two support sides of the thesis chain: the foot that stands on the ground and carries frame 0.
SUPPORTS = ("right", "left")


_T = TypeVar("_T")


def choice(what: str, value: _T, choices: Iterable[object]) -> _T:
    """Return ``value`` if it is one of ``choices``, else raise :class:`~naodyn.errors.InvalidChoice`."""
    choices = tuple(choices)
    if value not in choices:
        raise InvalidChoice(what, value, choices)
    return value


def support(side: str) -> str:
    """Validate a support side ("right" or "left")."""
    return choice("support side", side, SUPPORTS)


def other_side(side: str) -> str:
    """The other foot: "left" for "right" and "right" for "left"."""
    return SUPPORTS[1 - SUPPORTS.index(support(side))]


def vector(what: str, x: object, n: int) -> NDArray[np.float64]:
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
    """The valid range in words, as the errors print it: ``[0, 1] s``, ``> 0 m``, ``<= 10`` (the bounds by
    :func:`_bound`)."""
    suffix = f" {unit}" if unit else ""
    if low is not None and high is not None:
        return f"{'(' if low_open else '['}{bound(low)}, {bound(high)}{')' if high_open else ']'}{suffix}"
    if low is not None:
        return f"{'>' if low_open else '>='} {bound(low)}{suffix}"
    if high is not None:
        return f"{'<' if high_open else '<='} {bound(high)}{suffix}"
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
    bounds = [f"{op} {number(b)}" for op, b in ((">=", low), ("<=", high)) if b is not None]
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


#: The default cap on the samples one allocating step may hold (reference samples, simulation steps, playback grid
#: samples, check states, viewer frames): each is estimated from its parameters and refused beyond the cap before
#: anything is allocated (:func:`sample_budget`). One million is ten times the longest default run (Table 7.1 at
#: 1 kHz: 100,001 samples) and about 2 GB of joint references; raise it with :func:`sample_cap`, the environment
#: variable :data:`MAX_SAMPLES_ENV` or the commands' ``--max-samples N``.
MAX_SAMPLES = 1_000_000
#: The environment variable that replaces :data:`MAX_SAMPLES` (an integer >= 1; ``--max-samples`` takes precedence).
MAX_SAMPLES_ENV = "NAODYN_MAX_SAMPLES"
#: The largest cap that may be asked for (a billion samples: terabytes for most steps).
MAX_SAMPLES_LIMIT = 10**9

_cap: ContextVar[int | None] = ContextVar("naodyn_max_samples", default=None)


def max_samples() -> int:
    """The cap in force: the innermost :func:`sample_cap`, else ``$NAODYN_MAX_SAMPLES``, else :data:`MAX_SAMPLES`."""
    cap = _cap.get()
    if cap is not None:
        return cap
    text = os.environ.get(MAX_SAMPLES_ENV, "").strip()
    if not text:
        return MAX_SAMPLES
    return integer(MAX_SAMPLES_ENV, parse_number(text), low=1, high=MAX_SAMPLES_LIMIT)


@contextmanager
def sample_cap(cap: object) -> Iterator[int]:
    """Within the block, :func:`sample_budget` refuses beyond ``cap`` samples (an integer in [1, 10⁹]; None keeps
    the cap in force). Yields the cap."""
    if cap is None:
        yield max_samples()
        return
    token = _cap.set(integer("max samples", cap, low=1, high=MAX_SAMPLES_LIMIT))
    try:
        yield _cap.get()  # type: ignore[misc]
    finally:
        _cap.reset(token)


def sample_budget(what: str, count: float, bytes_per_sample: float, cap: int | None = None) -> int:
    """The one size guard of naodyn: return ``count`` as an int if it is at most the cap (``cap``, default
    :func:`max_samples`), else raise :class:`~naodyn.errors.TooLarge` with the estimate, its memory (``count`` ×
    ``bytes_per_sample``) and the cap.

    Call it with an estimate from the parameters (arithmetic only) before allocating: a NaN or infinite ``count``
    (from an overflowing estimate) is refused as well.
    """
    cap = max_samples() if cap is None else integer("max samples", cap, low=1)
    try:
        estimate = float(count)
    except OverflowError:  # an int beyond the floats
        estimate = math.inf
    if not estimate <= cap:  # NaN fails too
        raise TooLarge(
            what,
            estimate,
            cap,
            estimate * bytes_per_sample,
            f"--max-samples N or {MAX_SAMPLES_ENV}=N; the default is {MAX_SAMPLES:,}",
        )
    return int(estimate)


def product(*factors: float) -> float:
    """The product of a few numbers as a float, inf where it overflows (an int of hundreds of digits included):
    for the estimates of :func:`sample_budget`."""
    out = 1.0
    for x in factors:
        try:
            out *= float(x)
        except OverflowError:
            return math.inf
    return out


def sample_count(duration: float, dt: float) -> float:
    """Samples of a grid every ``dt`` from 0 to ``duration`` included: ⌊duration/dt⌋ + 1, as a float (inf when it
    overflows), computed without allocating; the grids of :mod:`naodyn.gait` have this many rows."""
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        ratio = float(np.float64(duration) / np.float64(dt))
    if not math.isfinite(ratio):
        return math.inf
    return float(math.floor(ratio + 1e-9) + 1)


def parse_number(text: object) -> object:
    """The number a text spells (an ``int`` when it is a whole number written without a point or exponent, else a
    ``float``), or the text itself, which :func:`real` and :func:`integer` then refuse by name. Non-strings are
    returned as they are."""
    if not isinstance(text, str):
        return text
    stripped = text.strip()
    try:
        return int(stripped)
    except ValueError:
        pass
    try:
        return float(stripped)
    except ValueError:
        return text
