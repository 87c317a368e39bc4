"""Leg kinematics of the thesis chain: inverse kinematics, velocity model (eqs. 3.11–3.14), limits, support switch.

Modules: :mod:`~naodyn.kinematics.analytic` (the closed form of section 3.3.2 and its branches),
:mod:`~naodyn.kinematics.chain` (a Pinocchio leg chain with its own data, FK of the targets),
:mod:`~naodyn.kinematics.solver` (targets, branch choice, Newton refinement), :mod:`~naodyn.kinematics.velocity`
(eqs. 3.11–3.14), :mod:`~naodyn.kinematics.limits` (limit excursions, the hip yaw-pitch defect) and
:mod:`~naodyn.kinematics.support_switch` (:func:`change_support`). Their public names are re-exported here::

    from naodyn import kinematics
    pa, pl = kinematics.targets("right", pelvis, foot)
    theta = kinematics.solve(pa, pl, "right")
"""

from naodyn.kinematics.analytic import MIN_KNEE, closed_form, upright_pelvis
from naodyn.kinematics.chain import (
    FREE_JOINTS,
    SUPPORT_JOINTS,
    LegChain,
    OperationalFrames,
    forward,
    operational_frames,
)
from naodyn.kinematics.limits import LimitExcursion, hip_yaw_pitch_defect, limit_excursions
from naodyn.kinematics.solver import TOLERANCE, refine, residual, solve, targets
from naodyn.kinematics.support_switch import SupportChange, change_support
from naodyn.kinematics.velocity import (
    drifts,
    jacobians,
    joint_accelerations,
    joint_velocities,
    leg_jacobians,
    operational_velocities,
)

__all__ = [
    "FREE_JOINTS",
    "MIN_KNEE",
    "SUPPORT_JOINTS",
    "TOLERANCE",
    "LegChain",
    "LimitExcursion",
    "OperationalFrames",
    "SupportChange",
    "change_support",
    "closed_form",
    "drifts",
    "forward",
    "hip_yaw_pitch_defect",
    "jacobians",
    "joint_accelerations",
    "joint_velocities",
    "leg_jacobians",
    "limit_excursions",
    "operational_frames",
    "operational_velocities",
    "refine",
    "residual",
    "solve",
    "targets",
    "upright_pelvis",
]
