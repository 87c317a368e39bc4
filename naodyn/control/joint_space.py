"""Joint-space tracking controllers of chapter 5, each a :class:`naodyn.control.base.Controller`:
(time, state, reference) → τ.

Every controller has ``torque(t, q, v, ref)`` with ``ref`` = (θ_d, θ̇_d, θ̈_d) at time t and the hooks of the
protocol: ``implicit_gain(dt)`` (D = dt·K_v + dt²·K_p for the PD terms, folded into the mass matrix by the
``implicit-pd`` step, :class:`naodyn.sim.integrators.ImplicitPD`, so stiff gains stay stable; 0 for controllers the
loop must integrate explicitly — the PID's integral term stays explicit: its time constant K_v/K_i ≈ 1 s is a
thousand steps long), ``advance(dt, q, ref)`` (the PID's integral of the error) and ``reset()`` (at each support
switch). :func:`controller_factory` builds them by name (:data:`CONTROLLERS`).

**Vectorised over walks.** :class:`PID` and :class:`PDGravity` take gains of shape (n,) (one chain) or (K, n) (K
walks, row w = walk w) and then states, references and torques of the same shape: :func:`stack` makes one such law
of K walks' controllers, and the simulation loop (:mod:`naodyn.sim.lockstep`) runs every walk through it — the single
walk as K = 1 —, so each law is written once, evaluated element-wise in the order its docstring gives.

Gains are diagonal, one entry per joint of the chain (thesis order θ1 … θ12); tracking errors are
θ̃ = θ_d − θ and θ̃̇ = θ̇_d − θ̇ (eq. 5.1).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import cast

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from naodyn import validation
from naodyn.control.base import Controller, ControllerFactory, Reference
from naodyn.errors import OutOfRange

_gravity = pin.computeGeneralizedGravity
_rnea = pin.rnea

#: The thesis' PID gains (chapter 5, eq. 5.1; docs/thesis.md#eq-51), θ1 … θ12; units N·m/rad, N·m·s/rad, N·m/(rad·s)
#: (reading R-6, docs/errata.md#R-6).
THESIS_KP = (3000, 1700, 750, 300, 600, 500, 200, 40, 200, 30, 100, 50)
THESIS_KV = (3000, 1700, 750, 300, 600, 500, 200, 40, 200, 30, 50, 20)
THESIS_KI = (3000, 1700, 750, 300, 600, 500, 200, 40, 200, 30, 30, 10)


def _gains(what: str, values: ArrayLike, n: int) -> NDArray[np.float64]:
    """``values`` as n finite gains ≥ 0 — or K rows of n, one per walk — (the first negative one is named:
    ``Kp[3] = -1.0 is out of range``)."""
    arr = np.asarray(values, dtype=float)
    if arr.ndim == 2 and arr.shape != (n, 1):
        return np.array([_gains(f"{what} of walk {w}", row, n) for w, row in enumerate(arr)])
    g = validation.vector(what, values, n)
    bad = np.flatnonzero(g < 0)
    if bad.size:
        validation.real(f"{what}[{bad[0]}]", float(g[bad[0]]), low=0.0)
    return g


def _columns(gains: NDArray[np.float64]) -> int:
    """The number of joints of gains of shape (n,) or (K, n)."""
    return int(gains.shape[-1])


@dataclass(eq=False)
class PID:
    """The thesis' PID, eq. (5.1): τ = K_p θ̃ + K_v θ̃̇ + K_i ∫₀ᵗ θ̃ ds (no gravity compensation, no feedforward).

    The thesis prints −K_i ∫θ̃ (erratum E-16); ``integral_sign=+1`` (default) is the standard PID of Kelly &
    Santibáñez (ref. [45]) that E-16 restores, −1 the printed sign.
    """

    kp: NDArray[np.float64] = field(default_factory=lambda: np.array(THESIS_KP, dtype=float))
    kv: NDArray[np.float64] = field(default_factory=lambda: np.array(THESIS_KV, dtype=float))
    ki: NDArray[np.float64] = field(default_factory=lambda: np.array(THESIS_KI, dtype=float))
    integral_sign: float = 1.0
    name: str = "pid"

    def __post_init__(self) -> None:
        n = _columns(np.atleast_1d(np.asarray(self.kp, dtype=float)))
        self.kp, self.kv, self.ki = _gains("Kp", self.kp, n), _gains("Kv", self.kv, n), _gains("Ki", self.ki, n)
        validation.choice("integral sign", self.integral_sign, (1.0, -1.0))
        self._ki_signed = self.integral_sign * self.ki
        self.integral = np.zeros(self.kp.shape)
        self._work = np.empty(self.kp.shape)

    def torque(self, t: float, q: NDArray[np.float64], v: NDArray[np.float64], ref: Reference) -> NDArray[np.float64]:
        """τ of eq. 5.1 at state (q, v), with the error integral accumulated so far (see :meth:`advance`)."""
        tau = np.empty(self.kp.shape)
        self.torque_into(tau, t, q, v, ref)
        return tau

    def torque_into(
        self, out: NDArray[np.float64], t: float, q: NDArray[np.float64], v: NDArray[np.float64], ref: Reference
    ) -> None:
        """:meth:`torque` written into ``out`` (no allocation: the loops' hot path), in the order
        τ = K_p θ̃, τ += K_v θ̃̇, τ += K_i ∫θ̃."""
        work = self._work
        np.subtract(ref[0], q, out)
        out *= self.kp
        np.subtract(ref[1], v, work)
        work *= self.kv
        out += work
        np.multiply(self._ki_signed, self.integral, work)
        out += work

    def implicit_gain(self, dt: float) -> NDArray[np.float64]:
        return dt * self.kv + dt**2 * self.kp

    def advance(self, dt: float, q: NDArray[np.float64], ref: Reference) -> None:
        """∫θ̃ ← ∫θ̃ + dt·θ̃(t⁺) (backward-Euler quadrature of the error integral)."""
        work = self._work
        np.subtract(ref[0], q, work)
        work *= dt
        self.integral += work

    def reset(self) -> None:
        self.integral[...] = 0.0

    def assign(self, row: int, other: PID) -> None:
        """Row ``row`` of this law over walks becomes ``other``'s gains (a walk's controller of its new support
        chain), with its error integral reset (reading R-4: it restarts at every switch)."""
        if other.integral_sign != self.integral_sign:
            raise OutOfRange("integral sign", other.integral_sign, f"{self.integral_sign:g}, as the other walks")
        self.kp[row], self.kv[row], self.ki[row] = other.kp, other.kv, other.ki
        self._ki_signed[row] = other._ki_signed
        self.integral[row] = 0.0


@dataclass(eq=False)
class PDGravity:
    """PD with gravity compensation: τ = G(q) + K_p θ̃ + K_v θ̃̇ (eq. 3.54's G), G from Pinocchio on ``model`` — for K
    walks (gains (K, n)) on each walk's model (:attr:`walks`, set by :func:`stack` and :meth:`assign`)."""

    model: pin.Model
    kp: NDArray[np.float64] = field(default_factory=lambda: np.array(THESIS_KP, dtype=float))
    kv: NDArray[np.float64] = field(default_factory=lambda: np.array(THESIS_KV, dtype=float))
    name: str = "pd-gravity"

    def __post_init__(self) -> None:
        n = self.model.nv
        self.kp, self.kv = _gains("Kp", self.kp, n), _gains("Kv", self.kv, n)
        if self.kp.shape != self.kv.shape:
            raise OutOfRange("Kv shape", self.kv.shape, f"{self.kp.shape}, the shape of Kp")
        self.data = self.model.createData()
        self._work = np.empty(self.kp.shape)
        #: The walks' (model, data) whose G the rows take (K walks); ``model`` for all until assigned.
        self.walks = [(self.model, self.data)] * (len(self.kp) if self.kp.ndim == 2 else 0)

    def torque(self, t: float, q: NDArray[np.float64], v: NDArray[np.float64], ref: Reference) -> NDArray[np.float64]:
        tau = np.empty(self.kp.shape)
        self.torque_into(tau, t, q, v, ref)
        return tau

    def torque_into(
        self, out: NDArray[np.float64], t: float, q: NDArray[np.float64], v: NDArray[np.float64], ref: Reference
    ) -> None:
        """:meth:`torque` written into ``out``, in the order (G + K_p θ̃) + K_v θ̃̇."""
        work = self._work
        np.subtract(ref[0], q, out)
        out *= self.kp
        if q.ndim == 1:
            out += _gravity(self.model, self.data, q)
        else:  # K walks: each row's G (eq. 3.54) on its walk's model
            for w, (model, data) in enumerate(self.walks):
                out[w] += _gravity(model, data, q[w])
        np.subtract(ref[1], v, work)
        work *= self.kv
        out += work

    def implicit_gain(self, dt: float) -> NDArray[np.float64]:
        return dt * self.kv + dt**2 * self.kp

    def advance(self, dt: float, q: NDArray[np.float64], ref: Reference) -> None:
        return None

    def reset(self) -> None:
        return None

    def assign(self, row: int, other: PDGravity) -> None:
        """Row ``row`` of this law over walks becomes ``other``'s gains and G of ``other``'s model (a walk's
        controller of its new support chain, with that world's gravity)."""
        self.kp[row], self.kv[row] = other.kp, other.kv
        self.walks[row] = (other.model, other.data)


#: Computed-torque default gains: a critically damped error dynamics with a 10 rad/s bandwidth.
CT_KP, CT_KV = 100.0, 20.0


@dataclass(eq=False)
class ComputedTorque:
    """Computed torque: τ = M(q)(θ̈_d + K_v θ̃̇ + K_p θ̃) + C(q, q̇)q̇ + G(q) (``pin.rnea`` on ``model``).

    With the exact model the closed loop is θ̃̈ + K_v θ̃̇ + K_p θ̃ = 0. Explicit (``implicit_gain`` = 0): the gains act
    on accelerations, so ordinary values (defaults K_p = 100 s⁻², K_v = 20 s⁻¹) are not stiff.
    """

    model: pin.Model
    kp: ArrayLike = CT_KP
    kv: ArrayLike = CT_KV
    name: str = "computed-torque"

    def __post_init__(self) -> None:
        n = self.model.nv
        self.kp = _gains("Kp", np.broadcast_to(np.asarray(self.kp, dtype=float), (n,)), n)
        self.kv = _gains("Kv", np.broadcast_to(np.asarray(self.kv, dtype=float), (n,)), n)
        self.data = self.model.createData()

    def torque(self, t: float, q: NDArray[np.float64], v: NDArray[np.float64], ref: Reference) -> NDArray[np.float64]:
        # the gains as __post_init__ left them: (nv,) float arrays (the fields' type is what the constructor takes)
        kp, kv = cast("NDArray[np.float64]", self.kp), cast("NDArray[np.float64]", self.kv)
        a = kv * (ref[1] - v)
        a += ref[2]
        a += kp * (ref[0] - q)
        return _rnea(self.model, self.data, q, v, a)

    def torque_into(
        self, out: NDArray[np.float64], t: float, q: NDArray[np.float64], v: NDArray[np.float64], ref: Reference
    ) -> None:
        """:meth:`torque` written into ``out``."""
        out[:] = self.torque(t, q, v, ref)

    def implicit_gain(self, dt: float) -> NDArray[np.float64]:
        return np.zeros(self.model.nv)

    def advance(self, dt: float, q: NDArray[np.float64], ref: Reference) -> None:
        return None

    def reset(self) -> None:
        return None


CONTROLLERS = ("pid", "pd-gravity", "computed-torque")


def stack(controllers: Sequence[Controller]) -> PID | PDGravity | None:
    """K walks' controllers as one law over walks (row w = walk w, gains (K, n)) when they are all :class:`PID` (of
    one integral sign) or all :class:`PDGravity` (each row's G on its walk's model); None otherwise (the loop then
    calls each walk's controller on its row)."""
    if all(type(c) is PID for c in controllers):
        pids = cast("list[PID]", list(controllers))
        if len({c.integral_sign for c in pids}) == 1:
            kp, kv, ki = (np.array([getattr(c, x) for c in pids]) for x in GAIN_FIELDS)
            return PID(kp, kv, ki, integral_sign=pids[0].integral_sign, name=pids[0].name)
    if all(type(c) is PDGravity for c in controllers):
        pds = cast("list[PDGravity]", list(controllers))
        law = PDGravity(pds[0].model, np.array([c.kp for c in pds]), np.array([c.kv for c in pds]), name=pds[0].name)
        law.walks = [(c.model, c.data) for c in pds]
        return law
    return None


def controller_factory(name: str) -> ControllerFactory:
    """A factory model → controller for ``pid`` (thesis gains), ``pd-gravity`` (thesis K_p, K_v) or
    ``computed-torque`` (K_p = 100, K_v = 20)."""
    validation.choice("controller", name, CONTROLLERS)
    if name == "pid":
        return lambda model: PID()
    if name == "pd-gravity":
        return PDGravity
    return ComputedTorque


#: The gain fields a factor of :func:`scale_gains` applies to, in the order of the factors.
GAIN_FIELDS = ("kp", "kv", "ki")


def scale_gains(controller: Controller, factors: tuple[float, float, float]) -> Controller:
    """``controller`` with K_p, K_v, K_i multiplied by ``factors`` (a new controller, built again by
    ``dataclasses.replace`` so its derived terms follow; the same one for factors (1, 1, 1)). A factor ≠ 1 on a gain
    the controller does not have (K_i of PD + gravity) or on a controller that is not a dataclass is refused."""
    changes: dict[str, NDArray[np.float64]] = {}
    for name, factor in zip(GAIN_FIELDS, factors):
        if factor == 1.0:
            continue
        if not (dataclasses.is_dataclass(controller) and hasattr(controller, name)):
            kind = getattr(controller, "name", type(controller).__name__)
            raise OutOfRange(f"gain factor on {name}", factor, f"1 (the controller {kind} has no gain {name})")
        changes[name] = np.asarray(getattr(controller, name), dtype=float) * factor
    return cast(Controller, dataclasses.replace(controller, **changes)) if changes else controller  # type: ignore[type-var]
