"""The numeric options of the commands: read as text and checked by :mod:`naodyn.validation`, so that a bad value
(not a number, NaN, ±inf, out of range) is refused with its valid range as one ``naodyn: error:`` line before any
work; and ``--max-samples``, the sample cap of the commands that allocate (:func:`naodyn.validation.sample_budget`).
"""

from __future__ import annotations

import argparse
import functools
from collections.abc import Callable
from typing import Any

from naodyn import validation

#: The largest seed the commands accept (NumPy's legacy 32-bit seeds; ``default_rng`` takes them all).
MAX_SEED = 2**32 - 1

#: What ``--max-samples`` says in each command's help.
MAX_SAMPLES_HELP = (
    "refuse a run whose estimate exceeds N samples (reference samples, simulation steps, playback grid, check "
    f"states or animation frames), before anything is allocated; an integer in [1, {validation.MAX_SAMPLES_LIMIT:.0e}]"
    f" (default {validation.MAX_SAMPLES:,}, or ${validation.MAX_SAMPLES_ENV})"
)


def number(text: str) -> object:
    """The float an option's text spells (its range checked later, where it is known), or the text itself, which
    :func:`naodyn.validation.real` then refuses by name."""
    value = validation.parse_number(text)
    if isinstance(value, int):
        try:
            return float(value)
        except OverflowError:  # an integer beyond the floats: refused as out of range
            return value
    return value


def real(what: str, text: object, default: float | None = None, **bounds: Any) -> float:
    """The finite real an option's text spells, in range (``low``, ``high``, ``low_open``, ``high_open``, ``unit``
    of :func:`naodyn.validation.real`); ``default`` when the option is omitted (``text`` None)."""
    if text is None and default is not None:
        return default
    return validation.real(what, validation.parse_number(text), **bounds)


def integer(what: str, text: object, default: int | None = None, **bounds: Any) -> int:
    """The integer an option's text spells (``64`` or ``1e6``), in range (``low``, ``high`` of
    :func:`naodyn.validation.integer`); ``default`` when the option is omitted (``text`` None)."""
    if text is None and default is not None:
        return default
    return validation.integer(what, validation.parse_number(text), **bounds)


def seed(text: object, what: str = "--seed") -> int:
    """A ``--seed``: an integer in [0, :data:`MAX_SEED`] (default 0)."""
    return integer(what, text, default=0, low=0, high=MAX_SEED)


def add_max_samples(parser: argparse.ArgumentParser) -> None:
    """Add ``--max-samples N`` (:data:`MAX_SAMPLES_HELP`) to a command's parser."""
    parser.add_argument("--max-samples", metavar="N", help=MAX_SAMPLES_HELP)


def capped(run: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    """``run`` with the cap of ``--max-samples`` (checked first) in force (:func:`naodyn.validation.sample_cap`)."""

    @functools.wraps(run)
    def wrapper(args: argparse.Namespace) -> int:
        text = getattr(args, "max_samples", None)
        cap = None if text is None else integer("--max-samples", text, low=1, high=validation.MAX_SAMPLES_LIMIT)
        with validation.sample_cap(cap):
            return run(args)

    return wrapper
