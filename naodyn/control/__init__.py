"""Joint-space tracking controllers behind one :class:`Controller` protocol (``base``): the thesis PID (eq. 5.1),
PD + gravity and computed torque, and a factory by name (``joint_space``)."""

from naodyn.control.base import Controller, ControllerFactory, Reference
from naodyn.control.joint_space import CONTROLLERS, PID, ComputedTorque, PDGravity, controller_factory

__all__ = [
    "CONTROLLERS",
    "PID",
    "ComputedTorque",
    "Controller",
    "ControllerFactory",
    "PDGravity",
    "Reference",
    "controller_factory",
]
