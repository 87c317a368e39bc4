"""Input checks shared by the modules: each raises a :mod:`naodyn.errors` type naming the bad value."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from naodyn.errors import InvalidChoice, InvalidShape, NonFiniteValue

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
