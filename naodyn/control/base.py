"""The one interface between a joint-space controller and the simulation loops (:mod:`naodyn.sim.chain`,
:mod:`naodyn.sim.wholebody`): :class:`Controller`, the reference it tracks and the factory that builds it.

A loop uses a controller in this order, once per support phase and per step:

1. at the start of every support phase (the first sample and each support switch): :meth:`Controller.reset`, then
   :meth:`Controller.implicit_gain` folded into the model by the ``implicit-pd`` step
   (:class:`naodyn.sim.integrators.ImplicitPD`);
2. every step: :meth:`Controller.torque` — at the current state (explicit integrators), at the predicted state
   (q + dt·v, v) and the next reference (``implicit-pd``), or at RK4's stages —, then the dynamics, then
   :meth:`Controller.advance` with the new positions.

States and torques are those of one support chain in thesis order θ1 … θ12 (the whole-body loop maps NAOqi angles
to the chain's θ and the torques back). Three attributes are optional: ``name`` (the controller's name in a result;
default: its class name), ``model`` (a ``pinocchio.Model`` the controller evaluates; the loops set its gravity to
the current support world's) and ``torque_into(out, t, q, v, reference)`` (:meth:`Controller.torque` written into
the array ``out``, the allocation-free form the chain loop calls when a controller has it; :func:`torque_writer`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, cast, runtime_checkable

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

#: A reference sample (θ_d, θ̇_d, θ̈_d) of a chain (rad, rad/s, rad/s²).
Reference = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


@runtime_checkable
class Controller(Protocol):
    """What the simulation loops call on a joint-space controller (module docstring for the order)."""

    def torque(
        self, t: float, q: NDArray[np.float64], v: NDArray[np.float64], reference: Reference
    ) -> NDArray[np.float64]:
        """Joint torques τ (N·m) at time ``t`` (s) and state (q, v), tracking ``reference`` at that time."""
        ...

    def implicit_gain(self, dt: float) -> NDArray[np.float64]:
        """The diagonal D = ∂τ/∂a along one semi-implicit Euler step of ``dt``: dt·K_v + dt²·K_p for PD terms, 0
        for a controller the loop must integrate explicitly. The ``implicit-pd`` step adds it to the joint armature."""
        ...

    def advance(self, dt: float, q: NDArray[np.float64], reference: Reference) -> None:
        """Update the internal state after a step of ``dt`` to positions ``q`` (reference at the new time)."""
        ...

    def reset(self) -> None:
        """Clear the internal state: the loops call it at each support switch (joint i of the new chain is another
        physical joint)."""
        ...


#: Builds a controller for a chain model (``nao-h25-legs`` or ``thesis-legs``, one support side).
ControllerFactory = Callable[[pin.Model], Controller]


#: ``torque_into(out, t, q, v, reference)``: a controller's τ written into ``out`` (module docstring).
TorqueWriter = Callable[[NDArray[np.float64], float, NDArray[np.float64], NDArray[np.float64], Reference], None]


def torque_writer(controller: Controller) -> TorqueWriter:
    """The controller's ``torque_into`` if it has one, else :meth:`Controller.torque` copied into ``out``."""
    method = getattr(controller, "torque_into", None)
    if method is not None:
        return cast(TorqueWriter, method)

    def write(
        out: NDArray[np.float64], t: float, q: NDArray[np.float64], v: NDArray[np.float64], ref: Reference
    ) -> None:
        out[:] = controller.torque(t, q, v, ref)

    return write
