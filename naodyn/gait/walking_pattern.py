"""The cycloidal walking pattern of chapter 4: the steps of a walk and the Cartesian references of the pelvis point P
and the free ankle (docs/thesis.md#ch-4).

Inside step k (local time t, T1 the single-support time, T ≥ T1 the step period: T − T1 double support, T = T1 by
default, the thesis' "instantaneous" double support), with the laws B, C and the advance of :mod:`naodyn.gait.laws`:

* pelvis point P: x = x_ci + v_c·t (v_c = s/2T1; held at x_ci + s/2 after T1), y = y_ci + σ·f_c·B(t),
  z = z_ci + h_c·B(t), with σ = −1 for right and +1 for left support (f_c is the shift *toward* the support foot;
  y points left, erratum E-1);
* free ankle: x = −s/2 + s·C(t), y = its own lane (±d7), z = h_p·B(t).

Positions x are relative to the support ankle, as the listing's IK uses them; :class:`Pattern` gives world
positions (the support ankle advances by s/2 per step, the listing's ``Xfijo = j*S/2``). The velocities and
accelerations are the analytic derivatives of these laws — of the cycloid itself for the foot height, not the
listing's sine-arch ``Zpiep`` (erratum E-13); the listing's half-dependent signs in the pelvis laws are read as "+"
in both halves (E-18).

**The walk** (:func:`walk`): ``steps`` steps with alternating support from ``first_support``, then one closing step
that brings the feet together. The start is read from x_ci (the pelvis x relative to the support ankle at t = 0):

* x_ci = −s/4 — the free foot starts behind (chapter 6, Table 6.1): every step is the full step above; the closing
  step moves the free foot from −s/2 to 0 and decelerates the pelvis from v_c to rest over s/4
  (x = x0 + (s/4)(u + sin(πu)/π), u = t/T1);
* x_ci = 0 — the feet start together (chapter 7, Table 7.1): the first step moves the free foot from 0 to s/2 and
  accelerates the pelvis from rest to v_c over s/4 (x = (s/4)(u − sin(πu)/π)); then full steps, then the closing
  step.

Half steps keep T1, and their pelvis laws join the full steps with the same velocity (v_c) and zero acceleration,
so the Cartesian references are C¹ across every step switch (C² in fact). The walk from x_ci = −s/4 starts with the
pelvis already at v_c, exactly as the thesis' x = x_ci + v_c·t does. With T > T1 the thesis' pelvis law stops the
pelvis during double support (x held at x_ci + s/2), so its velocity jumps by v_c at t = T1 and at the next step's
start; the positions stay continuous.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from naodyn import validation
from naodyn.errors import OutOfRange
from naodyn.formatting import count_text, number
from naodyn.gait.laws import ADVANCE_LAWS, advance, bump, ramp
from naodyn.models import params

if TYPE_CHECKING:
    from naodyn.gait.gait_parameters import GaitParameters, RawParameters

#: Memory of the Cartesian pattern per sample (bytes, with the temporaries of :func:`evaluate`), for the estimate of
#: :func:`naodyn.validation.sample_budget`.
BYTES_PER_SAMPLE = 600


def start_kind(p: RawParameters) -> str:
    """``"together"`` (x_ci = 0, feet together) or ``"behind"`` (x_ci = −s/4, free foot behind)."""
    return "together" if abs(p.x_ci) <= 1e-12 else "behind"


@dataclass(frozen=True)
class Step:
    """One support phase: index k, support side, start time t0 (s), world x of the support ankle (m), the pelvis
    advance (start x relative to the support ankle, distance, law of :func:`advance`) and the free-ankle swing
    (start x relative to the support ankle, distance)."""

    index: int
    support: str
    t0: float
    support_x: float
    pelvis_x0: float
    pelvis_dx: float
    pelvis_law: str
    foot_x0: float
    foot_dx: float


def _steps(p: RawParameters) -> tuple[Step, ...]:
    period = p.T1 if p.T is None else p.T
    side, out = p.first_support, []
    s = p.s
    for k in range(p.steps + 1):
        if k == p.steps:  # closing step: free foot from behind to alongside, pelvis decelerates to rest
            laws = (-s / 4, s / 4, "stop", -s / 2, s / 2)
        elif k == 0 and start_kind(p) == "together":  # opening half step from the feet together
            laws = (0.0, s / 4, "start", 0.0, s / 2)
        else:
            laws = (-s / 4, s / 2, "cruise", -s / 2, s)
        out.append(Step(k, side, k * period, k * s / 2, *laws))
        side = validation.other_side(side)
    return tuple(out)


def walk(p: GaitParameters) -> tuple[Step, ...]:
    """The steps of the walk: ``p.steps`` steps, then the closing step (see the module docstring)."""
    return _steps(p)


@dataclass(frozen=True, eq=False)
class Pattern:
    """Cartesian references, world frame M (m, m/s, m/s²), one row per sample.

    ``step`` is the step index and ``support`` the support side of each sample; ``support_ankle`` the support
    ankle's world position; ``pelvis*`` the pelvis point P; ``foot*`` the free ankle. The pelvis is upright and the
    free foot flat throughout (pure translation, chapter 4).
    """

    t: np.ndarray
    step: np.ndarray
    support: np.ndarray
    support_ankle: np.ndarray
    pelvis: np.ndarray
    pelvis_velocity: np.ndarray
    pelvis_acceleration: np.ndarray
    foot: np.ndarray
    foot_velocity: np.ndarray
    foot_acceleration: np.ndarray


def double_support(pat: Pattern) -> NDArray[np.bool_]:
    """Rows where the free foot is on the ground and at rest (both soles in contact)."""
    return (np.asarray(pat.foot)[:, 2] <= 1e-12) & (np.abs(np.asarray(pat.foot_velocity)).max(axis=1) <= 1e-12)


def sample_grid(p: RawParameters, per_step: int) -> tuple[NDArray[np.float64], NDArray[np.int_], NDArray[np.float64]]:
    """``per_step`` equally spaced samples of every step, ends included: (t, step index k, local time tau).

    The (steps + 1) · per_step samples may not exceed the cap of :func:`naodyn.validation.sample_budget`."""
    validation.sample_budget(
        f"the pattern of a {count_text(p.steps)}-step walk at {per_step} samples per step",
        (p.steps + 1) * per_step,
        BYTES_PER_SAMPLE,
    )
    period = p.T1 if p.T is None else p.T
    local = np.linspace(0.0, period, per_step)
    k = np.repeat(np.arange(p.steps + 1), per_step)
    tau = np.tile(local, p.steps + 1)
    return k * period + tau, k, tau


def evaluate(p: RawParameters, t: NDArray[np.float64], k: NDArray[np.int_], tau: NDArray[np.float64]) -> Pattern:
    """The pattern at times t, sample i in step k[i] at local time tau[i] (vectorised over samples)."""
    steps = _steps(p)
    d7 = params.GEOMETRY.d7
    n = len(t)
    support = np.array([steps[i].support for i in range(len(steps))])[k]
    sigma = np.where(support == "right", -1.0, 1.0)
    sx = np.array([st.support_x for st in steps])[k]
    b, db, ddb = bump(tau, p.T1)
    c, dc, ddc = ramp(tau, p.T1)
    px = np.empty((3, n))
    for law in ADVANCE_LAWS:
        rows = np.array([st.pelvis_law == law for st in steps])[k]
        if rows.any():
            dist = np.array([st.pelvis_dx for st in steps])[k][rows]
            x, dx, ddx = advance(tau[rows], p.T1, 1.0, law)
            px[:, rows] = dist * np.stack([x, dx, ddx])
    px[0] += sx + np.array([st.pelvis_x0 for st in steps])[k]
    fx0 = sx + np.array([st.foot_x0 for st in steps])[k]
    fdx = np.array([st.foot_dx for st in steps])[k]

    def stack(*cols: np.ndarray) -> np.ndarray:
        return np.stack([np.broadcast_to(col, (n,)) for col in cols], axis=1).astype(float)

    zeros = np.zeros(n)
    return Pattern(
        t=np.asarray(t, dtype=float),
        step=np.asarray(k),
        support=support,
        support_ankle=stack(sx, sigma * d7, zeros),
        pelvis=stack(px[0], p.y_ci + sigma * p.f_c * b, p.z_ci + p.h_c * b),
        pelvis_velocity=stack(px[1], sigma * p.f_c * db, p.h_c * db),
        pelvis_acceleration=stack(px[2], sigma * p.f_c * ddb, p.h_c * ddb),
        foot=stack(fx0 + fdx * c, -sigma * d7, p.h_p * b),
        foot_velocity=stack(fdx * dc, zeros, p.h_p * db),
        foot_acceleration=stack(fdx * ddc, zeros, p.h_p * ddb),
    )


def pattern(p: GaitParameters, t: ArrayLike) -> Pattern:
    """The Cartesian pattern of the walk at times t (s, within [0, duration]); a sample at an exact step switch
    belongs to the step that begins there (the last instant of the walk to the closing step)."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    bad = np.flatnonzero(~np.isfinite(t) | (t < 0) | (t > p.duration * (1 + 1e-12)))
    if bad.size:
        raise OutOfRange("t", float(t[bad[0]]), f"[0, {number(p.duration)}] s (the walk's duration)")
    period = p.period
    k = np.minimum(np.floor(t / period + 1e-9).astype(int), p.steps)
    return evaluate(p, t, k, np.clip(t - k * period, 0.0, period))


def step_pattern(p: GaitParameters, step: int, tau: ArrayLike) -> Pattern:
    """The pattern of one step at local times tau ∈ [0, T] (s) — e.g. both sides of a step switch."""
    validation.choice("step", step, range(p.steps + 1))
    tau = np.atleast_1d(np.asarray(tau, dtype=float))
    bad = np.flatnonzero(~np.isfinite(tau) | (tau < 0) | (tau > p.period))
    if bad.size:
        raise OutOfRange("tau", float(tau[bad[0]]), f"[0, {number(p.period)}] s (one step)")
    k = np.full(len(tau), step)
    return evaluate(p, step * p.period + tau, k, tau)
