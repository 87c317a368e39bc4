"""Key thinning under the piecewise-linear interpolation model (used by the NAOqi and Webots exports).

NAOqi documents that ``angleInterpolation`` "interpolates one or multiple joints to a target angle or along timed
trajectories" and that its joint API adds "interpolation to have more smooth behavior" (Aldebaran,
http://doc.aldebaran.com/1-14/naoqi/motion/control-joint-api.html,
http://doc.aldebaran.com/2-1/naoqi/motion/control-joint.html), without stating the interpolant. naodyn therefore
assumes the conservative **piecewise-linear** model between keys — the one Webots documents and implements for
``.motion`` files ("Webots computes intermediate joint positions by linear interpolation",
https://cyberbotics.com/doc/reference/motion) — and keeps few keys (:func:`thin`, greedy longest chords) such
that the linear interpolation of the keys reproduces the motion within ``tolerance`` (default
:data:`DEFAULT_TOLERANCE` = 0.5 mrad) at every sample of the 1 ms playback *and* at every sample of the motion
itself (the grid budget is the tolerance less the resampling error,
:meth:`naodyn.io.playback.Playback.key_tolerance`). The achieved error (:func:`interpolation_error`) is measured
and stored in the file. A smooth interpolant through the same keys is not verified here; it passes through the
same points, and its speeds follow the dense curve that the velocity check of :mod:`naodyn.io.playback` bounds.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import ArrayLike, NDArray

from naodyn import validation

#: Default thinning tolerance (rad): largest deviation of the interpolated keys from the dense motion.
DEFAULT_TOLERANCE = 5e-4


def check_tolerance(tolerance: float | str, what: str = "tolerance") -> float:
    """A thinning tolerance: a finite angle > 0 rad, as a float; else :class:`~naodyn.errors.OutOfRange` naming
    ``what``."""
    return validation.real(what, tolerance, low=0, low_open=True, unit="rad")


def _chord_error(t: NDArray[np.float64], y: NDArray[np.float64], i: int, j: int) -> float:
    """Largest |y − chord| over samples i … j of the straight line from sample i to sample j (all columns)."""
    w = (t[i : j + 1] - t[i]) / (t[j] - t[i])
    return float(np.max(np.abs(y[i] + w[:, None] * (y[j] - y[i]) - y[i : j + 1])))


def _thin_span(t: NDArray[np.float64], y: NDArray[np.float64], a: int, b: int, tolerance: float) -> list[int]:
    """Greedy keys a … b: from each key, the furthest next key whose chord stays within tolerance, found by
    doubling then bisection (every accepted chord is checked, so the result always meets the tolerance)."""
    keys, i = [a], a
    while i < b:
        good, bad, step = i + 1, None, 2
        while good < b:
            j = min(i + step, b)
            if _chord_error(t, y, i, j) > tolerance:
                bad = j
                break
            good, step = j, 2 * step
        while bad is not None and bad - good > 1:
            mid = (good + bad) // 2
            good, bad = (mid, bad) if _chord_error(t, y, i, mid) <= tolerance else (good, mid)
        keys.append(good)
        i = good
    return keys


def thin(
    t: ArrayLike, y: ArrayLike, tolerance: float = DEFAULT_TOLERANCE, breaks: tuple[int, ...] = ()
) -> NDArray[np.int_]:
    """Indices of the keys of a sampled signal under the piecewise-linear model.

    ``t`` (N,) s, ``y`` (N,) or (N, m) (rad): the linear interpolation of y at the returned indices (first and
    last sample, every index in ``breaks``, and as few others as the greedy search finds) is within
    ``tolerance`` of y at every sample, in every column.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float).reshape(len(t), -1)
    tolerance = check_tolerance(tolerance)
    bounds = sorted({0, len(t) - 1, *(int(b) for b in breaks)})
    keys = [0]
    for a, b in itertools.pairwise(bounds):
        keys.extend(_thin_span(t, y, a, b, tolerance)[1:])
    return np.asarray(keys)


def interpolation_error(t_keys: ArrayLike, y_keys: ArrayLike, t: ArrayLike, y: ArrayLike) -> float:
    """Largest |linear interpolation of the keys − y| over the samples (t, y) (rad)."""
    return float(np.max(np.abs(np.interp(np.asarray(t), np.asarray(t_keys), np.asarray(y_keys)) - np.asarray(y))))


__all__ = ["DEFAULT_TOLERANCE", "check_tolerance", "interpolation_error", "thin"]
