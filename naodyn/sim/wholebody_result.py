"""The result of a whole-body walk (:mod:`naodyn.sim.wholebody`): :class:`WholeBodyResult`, the contact analysis that
completes it (:func:`from_run`: CoP, friction ratio, ZMP and their margins, admissibility by
:func:`naodyn.dynamics.contact.admissibility`) and its task-space tracking errors (:func:`task_errors`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from naodyn import validation
from naodyn.control import whole_body_tasks
from naodyn.dynamics import contact
from naodyn.dynamics.contact import Failure
from naodyn.dynamics.floating_base import WholeBody
from naodyn.gait import References
from naodyn.models import nao_h25


@dataclass(frozen=True, eq=False)
class WholeBodyResult:
    """A whole-body walk, one row per sample (world frame of the references; soles order right, left).

    ``q`` (N, 19), ``v``, ``a`` (N, 18): the Pinocchio configuration, velocity and acceleration of the model named by
    ``model``, ``nao-h25`` as the plant loads it (``naodyn.load("nao-h25", coupled=False)``: the coupled robot's
    single hip yaw-pitch motor is a constraint of its dynamics, not a mimic joint), free-flyer first (torso position,
    quaternion x, y, z, w; its twist in the torso frame), then the 12 leg joints in NAOqi order ``joint_names``;
    ``legs``, ``legs_ref``, ``tau_naoqi`` (N, 12): leg angles, their references (rad) and torques (N·m), NAOqi order
    ``joint_names`` (not the θ order of :attr:`naodyn.sim.result.Result.tau`); ``coupling_torque`` (N,): λ_c (N·m);
    ``contact`` (N, 2) bool: sole in contact; ``sole_wrench`` (N, 2, 6): ground wrench on each sole, right then
    left, force then moment about the sole origin in the sole frame, zero when not in contact (not the total about
    the support ankle in world axes of :attr:`naodyn.sim.result.Result.wrench`); ``sole`` (N, 2, 4, 4): sole
    placements; ``cop`` (N, 2, 2): CoP in each sole frame (m); ``cop_margin`` (N, 2): its margin to the sole
    rectangle (m, > 0 inside); ``friction_ratio`` (N, 2): ‖f_t‖/f_z; ``zmp`` (N, 3): ZMP of the total ground
    reaction on the ground plane; ``zmp_margin`` (N,): its margin to the support polygon (the support sole, or the
    convex hull of both soles in double support); ``admissible`` (N,): every contact admissible; ``failure``: the
    first inadmissible contact, or None.
    """

    t: NDArray[np.float64]
    step: NDArray[np.int_]
    support: NDArray[np.str_]
    q: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]
    legs: NDArray[np.float64]
    legs_ref: NDArray[np.float64]
    tau_naoqi: NDArray[np.float64]
    coupling_torque: NDArray[np.float64]
    contact: NDArray[np.bool_]
    sole_wrench: NDArray[np.float64]
    sole: NDArray[np.float64]
    cop: NDArray[np.float64]
    cop_margin: NDArray[np.float64]
    friction_ratio: NDArray[np.float64]
    zmp: NDArray[np.float64]
    zmp_margin: NDArray[np.float64]
    admissible: NDArray[np.bool_]
    failure: Failure | None  # contact.Failure: the field ``contact`` hides the module in the class body
    mass: float
    joint_names: tuple[str, ...] = nao_h25.LEG_JOINTS
    model: str = "nao-h25"

    @property
    def error_naoqi(self) -> NDArray[np.float64]:
        """Leg tracking error legs_ref − legs (rad), NAOqi order ``joint_names`` (not the θ order of
        :attr:`naodyn.sim.result.Result.error`)."""
        return self.legs_ref - self.legs

    @property
    def hip_yaw_pitch_defect(self) -> NDArray[np.float64]:
        """q_LHipYawPitch − q_RHipYawPitch (rad): zero for the coupled robot."""
        n = self.joint_names
        return self.legs[:, n.index("LHipYawPitch")] - self.legs[:, n.index("RHipYawPitch")]


def from_run(
    refs: References,
    body: WholeBody,
    q: NDArray[np.float64],
    v: NDArray[np.float64],
    a: NDArray[np.float64],
    legs_ref: NDArray[np.float64],
    tau: NDArray[np.float64],
    lam: NDArray[np.float64],
    in_contact: NDArray[np.bool_],
    wrench: NDArray[np.float64],
    sole: NDArray[np.float64],
) -> WholeBodyResult:
    """The :class:`WholeBodyResult` of a recorded run on ``body`` (the rows of the loops of :mod:`naodyn.sim.wholebody`)
    with its contact analysis (:mod:`naodyn.dynamics.contact`): CoP and its margin per sole, friction ratio, ZMP of
    the total reaction and its margin to the support polygon, admissibility."""
    support = np.asarray(refs.support).astype(str)
    cop = contact.centre_of_pressure(wrench)
    margin = np.full(in_contact.shape, np.nan)
    for i, side in enumerate(validation.SUPPORTS):
        margin[:, i] = np.where(in_contact[:, i], contact.sole_margin(side, cop[:, i, 0], cop[:, i, 1]), np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = contact.tangential_force(wrench) / wrench[..., 2]
    total = contact.world_wrench(wrench, sole).sum(axis=1)
    ground = sole[:, 0, 2, 3] * in_contact[:, 0] + sole[:, 1, 2, 3] * in_contact[:, 1]
    ground = ground / in_contact.sum(axis=1)
    zmp = contact.zmp_on_plane(total, ground)
    zmp_margin = np.empty(len(support))
    for k in range(len(support)):
        soles = [(side, sole[k, i]) for i, side in enumerate(validation.SUPPORTS) if in_contact[k, i]]
        zmp_margin[k] = contact.polygon_margin(zmp[k : k + 1, :2], contact.support_polygon(soles))[0]
    admissible, failure = contact.admissibility(refs.t, refs.step, in_contact, wrench, margin, total, zmp_margin)
    return WholeBodyResult(
        t=np.asarray(refs.t, dtype=float).copy(),
        step=np.asarray(refs.step).copy(),
        support=support,
        q=q,
        v=v,
        a=a,
        legs=q[:, body.leg_q],
        legs_ref=legs_ref,
        tau_naoqi=tau,
        coupling_torque=lam,
        contact=in_contact,
        sole_wrench=wrench,
        sole=sole,
        cop=cop,
        cop_margin=margin,
        friction_ratio=np.where(in_contact, ratio, np.nan),
        zmp=zmp,
        zmp_margin=zmp_margin,
        admissible=admissible,
        failure=failure,
        mass=body.mass,
    )


def task_errors(result: WholeBodyResult, references: References) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The task-space tracking errors of a whole-body run of ``references``, one per sample (m): the distance of the
    CoM (``pin.centerOfMass``) from the CoM of the reference configuration
    (:func:`naodyn.control.whole_body_tasks.task_references`, the CoM task of the QP), and the distance of the free sole
    from the pattern's free foot (FootHeight below the reference free ankle) while that sole is off the ground
    (NaN where it is in contact)."""
    body = WholeBody()
    m, d = body.model, body.data
    com = np.array([pin.centerOfMass(m, d, q) for q in result.q])
    com_error = np.linalg.norm(com - whole_body_tasks.task_references(references).com[:, 0], axis=1)
    rows = np.arange(len(result.t))
    free = np.where(np.asarray(result.support) == "right", 1, 0)  # soles order right, left
    foot = result.sole[rows, free, :3, 3]
    planned = np.asarray(references.foot, dtype=float) - [0.0, 0.0, nao_h25.FOOT_HEIGHT]
    foot_error = np.where(result.contact[rows, free], np.nan, np.linalg.norm(foot - planned, axis=1))
    return com_error, foot_error
