"""The ``implicit-pd`` step shared by the chain loop (:mod:`naodyn.sim.chain`) and the whole-body loop
(:mod:`naodyn.sim.wholebody`): semi-implicit Euler with the controller's PD terms taken at the new state.

With v⁺ = v + dt·a and q⁺ = q ⊕ dt·v⁺ = q + dt·v + dt²·a, a PD torque at the new state is

    τ(q⁺, v⁺) = τ(q + dt·v, v) − D·a,    D = dt·K_v + dt²·K_p   (diagonal, :meth:`Controller.implicit_gain`),

so the step solves (M(q) + D)·a = τ(q + dt·v, v) − n(q, v) (+ Jᵀλ for contacts). D enters as Pinocchio's joint
*armature* of the simulation model, so ``pin.aba`` (or ``pin.constraintDynamics``) does the solve in O(n) and the
thesis gains (K_v = 3000 N·m·s/rad against joint inertias of ~1e-3 kg·m², dt·K_v/M ≈ 2000 ≫ 2) stay stable at
1 ms, where explicit and plain semi-implicit Euler diverge. The torque the joints receive is τ(q + dt·v, v) − D·a.
It is first-order accurate (the tests show its convergence in dt and its agreement with RK4 where RK4 is stable).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from naodyn import validation
from naodyn.control.base import Controller


class ImplicitPD:
    """The ``implicit-pd`` step (module docstring) on ``model``, for the controlled joints ``joints`` (velocity
    indices, in the order the loop gives torques; default: all of them).

    A loop calls :meth:`engage` at the start of each support phase, then every step: the controller's torque at
    :meth:`predict` (q + dt·v), the dynamics with the armature set here, :meth:`torque` (τ − D·a, the applied
    torque) and :meth:`advance` (v⁺, q⁺). :meth:`clip` saturates τ and drops the implicit damping of the clipped
    joints; :meth:`release` sets the armature back to zero.
    """

    def __init__(self, model: pin.Model, dt: float, joints: ArrayLike | None = None):
        self.model = model
        self.dt = validation.real("dt", dt, low=0.0, low_open=True, unit="s")
        self.joints = np.arange(model.nv) if joints is None else np.asarray(joints, dtype=int)
        self._euclidean = model.nq == model.nv  # revolute and prismatic joints only: q ⊕ dq = q + dq
        self.engaged = np.zeros(len(self.joints))  # D of the controlled joints, in their order
        self.damping = self.engaged  # D as folded now (clipped joints dropped)

    def engage(self, controller: Controller, columns: ArrayLike | None = None) -> None:
        """Fold the controller's D = ``implicit_gain(dt)`` into the armature: ``columns`` are the positions among
        :attr:`joints` of the controller's joints (default: the same order)."""
        gain = controller.implicit_gain(self.dt)
        if columns is None:
            engaged = np.array(gain, dtype=float)
        else:
            engaged = np.zeros(len(self.joints))
            engaged[np.asarray(columns)] = gain
        self.engaged = engaged
        self._fold(engaged)

    def release(self) -> None:
        """No implicit damping (armature zero): the loop integrates explicitly."""
        self.engaged = np.zeros(len(self.joints))
        self._fold(self.engaged)

    def _fold(self, damping: NDArray[np.float64]) -> None:
        self.damping = damping
        if len(self.joints) == self.model.nv and np.array_equal(self.joints, np.arange(self.model.nv)):
            self.model.armature = damping
        else:
            armature = np.zeros(self.model.nv)
            armature[self.joints] = damping
            self.model.armature = armature

    def predict(self, q: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
        """q + dt·v: the joint positions at which the controller's PD terms are evaluated (with velocity v)."""
        return q + self.dt * v

    def clip(self, tau: NDArray[np.float64], limit: NDArray[np.float64]) -> NDArray[np.float64]:
        """τ clipped at ±``limit``. A clipped joint's torque no longer depends on its acceleration, so its implicit
        damping is dropped (the armature changes only when the set of clipped joints does)."""
        self.drop(np.abs(tau) > limit)
        return np.clip(tau, -limit, limit)

    def drop(self, clipped: NDArray[np.bool_]) -> None:
        """No implicit damping on the ``clipped`` joints (a saturated torque does not depend on the acceleration),
        the engaged one on the others; the armature changes only when the set of clipped joints does."""
        wanted = np.where(clipped, 0.0, self.engaged)
        if not np.array_equal(wanted, self.damping):
            self._fold(wanted)

    def torque(self, tau: NDArray[np.float64], a: NDArray[np.float64]) -> NDArray[np.float64]:
        """The torque the joints receive, τ − D·a (``a`` the controlled joints' accelerations)."""
        return tau - self.damping * a

    def advance(
        self, q: NDArray[np.float64], v: NDArray[np.float64], a: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Semi-implicit Euler: v⁺ = v + dt·a, q⁺ = q ⊕ dt·v⁺ (``pin.integrate`` for a floating base)."""
        v = v + self.dt * a
        q = q + self.dt * v if self._euclidean else pin.integrate(self.model, q, self.dt * v)
        return q, v
