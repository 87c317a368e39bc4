"""The ``implicit-pd`` step of every loop — the chain walks (:mod:`naodyn.sim.lockstep`, one walk or K in lockstep)
and the whole body (:mod:`naodyn.sim.wholebody`): semi-implicit Euler with the controller's PD terms taken at the
new state, and the torque saturation that goes with it.

With v⁺ = v + dt·a and q⁺ = q ⊕ dt·v⁺ = q + dt·v + dt²·a, a PD torque at the new state is

    τ(q⁺, v⁺) = τ(q + dt·v, v) − D·a,    D = dt·K_v + dt²·K_p   (diagonal, :meth:`Controller.implicit_gain`),

so the step solves (M(q) + D)·a = τ(q + dt·v, v) − n(q, v) (eq. 3.54 with D added to M; + Jᵀλ for contacts). D
enters as Pinocchio's joint *armature* of the simulation model, so ``pin.aba`` (or ``pin.constraintDynamics``) does
the solve in O(n) and the thesis gains (K_v = 3000 N·m·s/rad against joint inertias of ~1e-3 kg·m²,
dt·K_v/M ≈ 2000 ≫ 2) stay stable at 1 ms, where explicit and plain semi-implicit Euler diverge. The torque the
joints receive is τ(q + dt·v, v) − D·a. It is first-order accurate (the tests show its convergence in dt and its
agreement with RK4 where RK4 is stable).

**Saturation.** A torque clipped at its limit no longer depends on the acceleration, so a clipped joint's D is
dropped (:meth:`ImplicitPD.clip`, before the dynamics). The limit holds for the torque the joints receive,
τ − D·a, which only the dynamics give: :meth:`ImplicitPD.settle` fixes each joint whose applied torque exceeds it
at the limit (no D) and solves again, until none does — so the recorded torque is always the one that moved the
plant (τ_applied = M(q)a + n(q, v)) and within the limits.

**Walks.** One :class:`ImplicitPD` serves one model (arrays of shape (n,)) or K walks (a list of K models, arrays
(K, n), row w folded into model w's armature).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from naodyn import validation
from naodyn.control.base import Controller, Reference


class ImplicitPD:
    """The ``implicit-pd`` step (module docstring) on ``model`` — or on K walks' models —, for the controlled joints
    ``joints`` (velocity indices, in the order the loop gives torques; default: all of them).

    A loop calls :meth:`engage` at the start of each support phase (of each walk), then every step: the
    controller's torque at :meth:`predict` (q + dt·v), :meth:`clip` when it saturates, the dynamics with the
    armature set here, :meth:`torque` (τ − D·a, the applied torque) and :meth:`advance` (v⁺, q⁺). :meth:`release`
    sets the armature back to zero (an explicit step). The ``*_into`` forms write in place (the loops' hot path).
    """

    def __init__(self, model: pin.Model | Sequence[pin.Model], dt: float, joints: ArrayLike | None = None):
        self.single = isinstance(model, pin.Model)
        self.models: list[pin.Model] = [model] if isinstance(model, pin.Model) else list(model)
        self.model = self.models[0]
        nv = self.model.nv
        self.dt = validation.real("dt", dt, low=0.0, low_open=True, unit="s")
        self.joints = np.arange(nv) if joints is None else np.asarray(joints, dtype=int)
        self._all_joints = len(self.joints) == nv and np.array_equal(self.joints, np.arange(nv))
        self._euclidean = self.model.nq == nv  # revolute and prismatic joints only: q ⊕ dq = q + dq
        shape = (len(self.models), len(self.joints))
        self._engaged, self._damping = np.zeros(shape), np.zeros(shape)
        #: D of the controlled joints as engaged, and as folded now (clipped joints dropped): (n,) for one model,
        #: (K, n) for K walks (views, updated in place).
        self.engaged = self._engaged[0] if self.single else self._engaged
        self.damping = self._damping[0] if self.single else self._damping

    def bind(self, row: int, model: pin.Model) -> None:
        """Walk ``row``'s armature lives in ``model`` from now on (its support chain of a new phase)."""
        self.models[row] = model

    def engage(self, controller: Controller, columns: ArrayLike | None = None, row: int = 0) -> None:
        """Fold the controller's D = ``implicit_gain(dt)`` into walk ``row``'s armature: ``columns`` are the
        positions among :attr:`joints` of the controller's joints (default: the same order)."""
        gain = controller.implicit_gain(self.dt)
        if columns is None:
            self._engaged[row] = gain
        else:
            self._engaged[row] = 0.0
            self._engaged[row, np.asarray(columns)] = gain
        self._fold(row, self._engaged[row])

    def release(self, row: int = 0) -> None:
        """No implicit damping on walk ``row`` (armature zero): the loop integrates explicitly."""
        self._engaged[row] = 0.0
        self._fold(row, self._engaged[row])

    def _fold(self, row: int, damping: NDArray[np.float64]) -> None:
        self._damping[row] = damping
        if self._all_joints:
            self.models[row].armature = self._damping[row]
        else:
            armature = np.zeros(self.model.nv)
            armature[self.joints] = damping
            self.models[row].armature = armature

    def predict(self, q: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
        """q + dt·v: the joint positions at which the controller's PD terms are evaluated (with velocity v)."""
        out = np.empty(np.shape(q))
        self.predict_into(out, q, v)
        return out

    def predict_into(self, out: NDArray[np.float64], q: NDArray[np.float64], v: NDArray[np.float64]) -> None:
        """:meth:`predict` written into ``out``."""
        np.multiply(v, self.dt, out)
        out += q

    def clip(self, tau: NDArray[np.float64], limit: NDArray[np.float64]) -> None:
        """Clip τ at ±``limit`` in place and drop the implicit damping of the clipped joints (:meth:`drop`)."""
        self.drop(np.abs(tau) > limit)
        np.clip(tau, -limit, limit, tau)

    def drop(self, clipped: NDArray[np.bool_]) -> None:
        """No implicit damping on the ``clipped`` joints (a saturated torque does not depend on the acceleration),
        the engaged one on the others; a walk's armature changes only when its set of clipped joints does."""
        wanted = np.where(np.reshape(clipped, self._engaged.shape), 0.0, self._engaged)
        for row in np.flatnonzero(np.any(wanted != self._damping, axis=1)):
            self._fold(int(row), wanted[row])

    def settle(
        self,
        tau: NDArray[np.float64],
        a: NDArray[np.float64],
        limit: NDArray[np.float64],
        solve: Callable[[], None],
        work: NDArray[np.float64],
    ) -> None:
        """The applied torque τ − D·a within ±``limit``, in place: τ (the controller's, already :meth:`clip`-ped)
        becomes the applied torque; each joint whose applied torque exceeds the limit gets the clipped value as a
        constant torque without D, and ``solve()`` recomputes ``a`` from ``tau`` with the new armature — until no
        joint with D exceeds (each pass fixes at least one joint: at most n passes, mostly none)."""
        predicted = tau.copy()
        while True:
            self.torque_into(tau, a, work)
            over = (np.abs(tau) > limit) & (self.damping != 0)
            if not over.any():
                return
            np.copyto(predicted, np.clip(tau, -limit, limit), where=over)
            self.drop((self.damping == 0) | over)
            np.copyto(tau, predicted)
            solve()

    def torque(self, tau: NDArray[np.float64], a: NDArray[np.float64]) -> NDArray[np.float64]:
        """The torque the joints receive, τ − D·a (``a`` the controlled joints' accelerations)."""
        out = np.array(tau, dtype=float)
        self.torque_into(out, a, np.empty(out.shape))
        return out

    def torque_into(self, tau: NDArray[np.float64], a: NDArray[np.float64], work: NDArray[np.float64]) -> None:
        """:meth:`torque` in place: τ ← τ − D·a (``work`` a scratch array of τ's shape)."""
        np.multiply(self.damping, a, work)
        tau -= work

    def advance(
        self, q: NDArray[np.float64], v: NDArray[np.float64], a: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Semi-implicit Euler: v⁺ = v + dt·a, q⁺ = q ⊕ dt·v⁺ (``pin.integrate`` for a floating base)."""
        v = v + self.dt * a
        q = q + self.dt * v if self._euclidean else pin.integrate(self.model, q, self.dt * v)
        return q, v

    def advance_into(
        self, q: NDArray[np.float64], v: NDArray[np.float64], a: NDArray[np.float64], work: NDArray[np.float64]
    ) -> None:
        """:meth:`advance` in place, for joints with q ⊕ dq = q + dq: v ← v + dt·a, then q ← q + dt·v."""
        np.multiply(a, self.dt, work)
        v += work
        np.multiply(v, self.dt, work)
        q += work


def hermite_midpoint(here: Reference, nxt: Reference, dt: float) -> Reference:
    """The reference at the half step by quintic Hermite interpolation of (θ_d, θ̇_d, θ̈_d) between the two samples:
    errors O(dt⁶), O(dt⁵), O(dt⁴) in θ_d, θ̇_d, θ̈_d, so RK4 keeps its fourth order on sampled references."""
    (q0, v0, a0), (q1, v1, a1) = here, nxt
    q = 0.5 * (q0 + q1) + 5 * dt / 32 * (v0 - v1) + dt**2 / 64 * (a0 + a1)
    v = 15 / 8 * (q1 - q0) / dt - 7 / 16 * (v0 + v1) + dt / 32 * (a1 - a0)
    a = 1.5 * (v1 - v0) / dt - 0.25 * (a0 + a1)
    return q, v, a
