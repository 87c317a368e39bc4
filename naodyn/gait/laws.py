"""The cycloidal laws of one step, chapter 4 (docs/thesis.md#ch-4, after Pámanes & Núñez, refs. [47], [48]).

t is the time since the step began and T1 the single-support time:

* bump B(t) = 2t/T1 − sin(4πt/T1)/2π on (0, T1/2], 1 − [(2t − T1)/T1 − sin(4πt/T1)/2π] on (T1/2, T1], 0 after:
  rises 0 → 1 → 0 with zero velocity and acceleration at 0, T1/2 and T1 (:func:`bump`) — the pelvis' lateral
  shift and height, the free ankle's height;
* ramp C(t) = t/T1 − sin(2πt/T1)/2π on [0, T1], 1 after: 0 → 1 with zero velocity and acceleration at both ends
  (:func:`ramp`) — the free ankle's advance;
* pelvis advance (:func:`advance`): the thesis' constant velocity x = x_ci + v_c·t (``cruise``) and naodyn's
  cycloidal start from rest and stop to rest of the half steps (``start``, ``stop``;
  :mod:`naodyn.gait.walking_pattern`).

Each law returns its value and its analytic first and second derivatives.
"""

from __future__ import annotations

from collections.abc import Callable
from math import pi

import numpy as np
from numpy.typing import ArrayLike, NDArray

from naodyn import validation

#: A law's value, velocity and acceleration at the sample times.
Law = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


def bump(t: ArrayLike, T1: float) -> Law:
    """B(t), B'(t), B''(t) of the cycloidal bump (chapter 4): 0 → 1 → 0 over [0, T1], 0 outside.

    B = 2t/T1 − sin(4πt/T1)/2π (first half), 1 − [(2t − T1)/T1 − sin(4πt/T1)/2π] (second half);
    B' = ±(2/T1)(1 − cos(4πt/T1)), B'' = ±(8π/T1²) sin(4πt/T1) (+ first half, − second half). Units 1, 1/s, 1/s².
    """
    t = np.asarray(t, dtype=float)
    inside = (t > 0) & (t <= T1)
    first = t <= T1 / 2
    w = 4 * pi * t / T1
    rise = 2 * t / T1 - np.sin(w) / (2 * pi)
    b = np.where(first, rise, 2.0 - rise)
    sign = np.where(first, 1.0, -1.0)
    db = sign * (2 / T1) * (1 - np.cos(w))
    ddb = sign * (8 * pi / T1**2) * np.sin(w)
    return np.where(inside, b, 0.0), np.where(inside, db, 0.0), np.where(inside, ddb, 0.0)


def ramp(t: ArrayLike, T1: float) -> Law:
    """C(t), C'(t), C''(t) of the cycloidal ramp (chapter 4): 0 → 1 over [0, T1], 0 before, 1 after.

    C = t/T1 − sin(2πt/T1)/2π, C' = (1 − cos(2πt/T1))/T1, C'' = (2π/T1²) sin(2πt/T1). Units 1, 1/s, 1/s².
    """
    t = np.asarray(t, dtype=float)
    u = np.clip(t / T1, 0.0, 1.0)
    inside = (t > 0) & (t < T1)
    c = u - np.sin(2 * pi * u) / (2 * pi)
    dc = (1 - np.cos(2 * pi * u)) / T1
    ddc = (2 * pi / T1**2) * np.sin(2 * pi * u)
    return c, np.where(inside, dc, 0.0), np.where(inside, ddc, 0.0)


#: Pelvis advance laws s(u), s'(u), s''(u) of u = t/T1 ∈ [0, 1], normalised to s(1) = 1: the thesis' constant
#: velocity ("cruise"), and naodyn's cycloidal start from rest and stop to rest (the half steps of
#: :mod:`naodyn.gait.walking_pattern`).
_ADVANCE: dict[str, Callable[[np.ndarray], Law]] = {
    "cruise": lambda u: (u, np.ones_like(u), np.zeros_like(u)),
    "start": lambda u: (u - np.sin(pi * u) / pi, 1 - np.cos(pi * u), pi * np.sin(pi * u)),
    "stop": lambda u: (u + np.sin(pi * u) / pi, 1 + np.cos(pi * u), -pi * np.sin(pi * u)),
}


def advance(t: ArrayLike, T1: float, distance: float, law: str) -> Law:
    """Pelvis forward advance over a step, its velocity and acceleration (m, m/s, m/s²).

    ``cruise``: distance·t/T1 (the thesis' v_c·t, v_c = distance/T1); ``start``: distance·(u − sin(πu)/π), from rest
    to 2·distance/T1; ``stop``: distance·(u + sin(πu)/π), from 2·distance/T1 to rest (u = t/T1). Held at
    ``distance`` with zero velocity after T1 (double support), 0 before 0.
    """
    validation.choice("pelvis advance law", law, _ADVANCE)
    t = np.asarray(t, dtype=float)
    inside = (t >= 0) & (t <= T1)
    u = np.clip(t / T1, 0.0, 1.0)
    x, dx, ddx = _ADVANCE[law](u)
    return distance * x, np.where(inside, distance * dx / T1, 0.0), np.where(inside, distance * ddx / T1**2, 0.0)


#: The names of the pelvis advance laws of :func:`advance`.
ADVANCE_LAWS = tuple(_ADVANCE)
