"""How naodyn's messages print numbers: the one formatter of a value (:func:`number`), of a bound (:func:`bound`), of
a sample count (:func:`count_text`) and of a memory estimate (:func:`bytes_text`). Every error of :mod:`naodyn.errors`
and every range of :mod:`naodyn.validation` prints through them, so that two numbers print alike only if they are
equal."""

from __future__ import annotations

import math
from numbers import Integral, Real

#: Longest text :func:`number` prints for a value that is not a number (its repr, cut in the middle with "...", so
#: that a path keeps its file name): one line stays readable whatever a file or a caller passes (a 10 MB string).
MAX_VALUE_TEXT = 200
#: Integers of up to this many digits print exactly; longer ones in exponent form with the 17 significant digits
#: that tell any two floats apart (a 2**1024 never prints its 309 digits).
MAX_EXACT_DIGITS = 17


def number(value: object) -> str:
    """The one formatter of the numbers in naodyn's messages: a value and its bounds print through it, so that two
    numbers print alike only if they are equal.

    A real prints as Python's repr of the float, the shortest text that reads back as the same float (``0.012``,
    ``150.0``, ``0.012000000000000002``, ``1e-05``, ``1e+16``: 17 significant digits at most, exponent form below
    1e-4 and from 1e16 on, ``nan``, ``inf``); an integer exactly up to :data:`MAX_EXACT_DIGITS` digits, beyond in
    exponent form (``1e+309``); NumPy scalars and 0-d arrays as the Python number they hold (never
    ``np.float64(...)``); anything else as its repr, at most :data:`MAX_VALUE_TEXT` characters.
    """
    if getattr(value, "ndim", None) == 0 and callable(getattr(value, "item", None)):
        value = value.item()  # type: ignore[attr-defined]  # a NumPy scalar or 0-d array: the Python value it holds
    if isinstance(value, bool) or not isinstance(value, Real):
        text = repr(value)
        if len(text) <= MAX_VALUE_TEXT:
            return text
        half = (MAX_VALUE_TEXT - 3) // 2
        return text[:half] + "..." + text[-half:]
    if isinstance(value, Integral):
        n = abs(int(value))
        if n < 10**MAX_EXACT_DIGITS:
            return str(int(value))
        # the leading digits by arithmetic: str() of an int of more than 4300 digits raises (CPython's limit)
        exponent = int(math.log10(n))
        while n // 10**exponent >= 10:  # log10 rounded down a power of ten
            exponent += 1
        while n < 10**exponent:  # or up
            exponent -= 1
        digits = str(n // 10 ** (exponent - MAX_EXACT_DIGITS + 1))
        fraction = digits[1:].rstrip("0")
        sign = "-" if int(value) < 0 else ""
        return f"{sign}{digits[0]}{'.' if fraction else ''}{fraction}e+{exponent}"
    return repr(float(value))  # Python's shortest text that reads back as the same float; inf, nan as such


def count_text(count: float) -> str:
    """A count as the errors print it: ``1,000,001``, ``5.00e+13``, ``inf`` (an int of any size, or a float)."""
    if isinstance(count, int):
        if abs(count) < 10**15:
            return f"{count:,}"
        try:
            count = float(count)
        except OverflowError:
            return "more than 1e308"
    if count != count or count in (float("inf"), float("-inf")):
        return str(count)
    return f"{int(count):,}" if abs(count) < 1e15 else f"{count:.2e}"


def bytes_text(nbytes: float) -> str:
    """An estimated memory size in words: ``about 12 kB``, ``about 3.4 GB``, ``about 2.1e+04 PB``."""
    if not nbytes < float("inf"):  # inf or NaN: an estimate that overflowed
        return "unbounded memory"
    for unit, size in (("PB", 1e15), ("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if nbytes >= size:
            return f"about {nbytes / size:.3g} {unit}"
    return f"about {nbytes:.0f} bytes"


def bound(b: float) -> str:
    """A bound as the ranges print it: a whole number below 10^16 as an integer (``100``, not ``100.0``: exact), any
    other through :func:`number` as the value is (the shortest text that reads back as the same
    float), so a value outside its range never prints like its bound."""
    if isinstance(b, float) and b.is_integer() and abs(b) < 1e16:
        return str(int(b))
    return number(b)
