"""The floating-base NAO H25 on rigid sole contacts: its configuration, Pinocchio's contact dynamics with the single
hip yaw-pitch motor as a joint constraint, and the torques that hold it still.

**Model.** ``naodyn.load("nao-h25", coupled=False)``: the free-flyer torso with all bodies (head and arms fixed at
:data:`naodyn.models.nao_h25.ARM_HEAD_POSTURE`), nq = 19, nv = 18. Pinocchio 4.1's ``constraintDynamics`` refuses
mimic joints (checked: "This algorithm does not support Joint Mimic type"), so the single hip yaw-pitch motor
(docs/sources.md#S-3f) is honoured as one more holonomic joint constraint, e·q = q_LHipYawPitch − q_RHipYawPitch = 0,
solved with the contacts:

* the contact dynamics is Pinocchio's: ``pin.constraintDynamics`` with one ``CONTACT_6D`` ``RigidConstraintModel``
  per sole on the ground (LOCAL frame of ``l_sole``/``r_sole``, 45.19 mm below the ankle, docs/sources.md#S-3a), exact
  KKT (``ProximalSettings`` with μ = 0, :data:`PROXIMAL`), Baumgarte stabilisation of the sole placement
  (:data:`BAUMGARTE`);
* for fixed (q, v) the KKT solution (a, λ) is affine in τ, so the coupling force λ_c (a torque +λ_c on
  LHipYawPitch, −λ_c on RHipYawPitch) follows from two calls: a(τ + λ_c e) = a(τ) + λ_c (a(τ + e) − a(τ)), with λ_c
  chosen so that e·a = −e·v/dt − e·q/dt². With semi-implicit Euler this makes e·v⁺ = −e·q/dt and e·q⁺ = 0 up to
  round-off at every step (a deadbeat correction, no tuning).

A contact's reference placement is the sole's placement when the contact is made (the foot lands where it lands).
Each :class:`WholeBody` owns its model and data; the joint armature of its model is the implicit-PD damping of the
closed loop (:mod:`naodyn.sim.wholebody`), zero otherwise.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from naodyn import models, validation
from naodyn.errors import OutOfRange

#: Baumgarte gains of the sole contacts (1/s², 1/s): a critically damped placement error, ω = 100 rad/s.
BAUMGARTE = (1e4, 2e2)

#: ``pin.ProximalSettings`` of the contact solve (absolute and relative accuracy, μ, iterations): exact KKT, μ = 0.
PROXIMAL = (1e-12, 1e-12, 0.0, 1)


class WholeBody:
    """The floating-base NAO H25 with the hip yaw-pitch coupling and sole contacts (see the module docstring).

    ``coupled=False`` drops the coupling constraint (12 independent leg joints, as the thesis chain has).
    """

    def __init__(self, coupled: bool = True, baumgarte: tuple[float, float] = BAUMGARTE):
        validation.choice("coupled", coupled, (True, False))
        self.robot = models.load("nao-h25", coupled=False)
        self.model: pin.Model = self.robot.model
        self.data: pin.Data = self.model.createData()
        m = self.model
        self.coupled = coupled
        self.mass = float(pin.computeTotalMass(m))
        self.leg_q, self.leg_v = models.leg_indices(m)
        hyp = [m.joints[m.getJointId(name)] for name in ("LHipYawPitch", "RHipYawPitch")]
        self.coupling_row = np.zeros(m.nv)  # e: e·v = v_LHipYawPitch − v_RHipYawPitch
        self.coupling_row[hyp[0].idx_v], self.coupling_row[hyp[1].idx_v] = 1.0, -1.0
        self._hyp_q = (hyp[0].idx_q, hyp[1].idx_q)
        self.sole_id = {side: m.getFrameId(name) for side, name in models.nao_h25.SOLE_FRAMES.items()}
        self._bp = pin.BaumgarteCorrectorParameters(*baumgarte)
        self._proximal = pin.ProximalSettings(*PROXIMAL)  # per instance: constraintDynamics writes its residuals here
        self.sides: tuple[str, ...] = ()
        self._cmodels: list[pin.RigidConstraintModel] = []
        self._cdatas: list = []

    # -- configuration -------------------------------------------------------------------------------------

    def configuration(self, legs: ArrayLike, side: str, sole: pin.SE3) -> NDArray[np.float64]:
        """q (19) with the 12 leg angles ``legs`` (NAOqi order :data:`naodyn.models.nao_h25.LEG_JOINTS`, rad) and the
        free-flyer placed so that the ``side`` sole frame is at the world placement ``sole``."""
        m, d = self.model, self.data
        q = pin.neutral(m)
        q[self.leg_q] = validation.vector("leg angles", legs, 12)
        pin.framesForwardKinematics(m, d, q)
        base = sole * d.oMf[self.sole_id[side]].inverse()  # oMf = oMtorso · torsoMsole with oMtorso = identity
        q[:7] = pin.SE3ToXYZQUAT(base)
        return q

    def velocity(self, q: NDArray[np.float64], legs: ArrayLike, side: str) -> NDArray[np.float64]:
        """v (18) with leg velocities ``legs`` (NAOqi order, rad/s) and the base twist that keeps the ``side``
        sole at rest: J_base·v_base = −J_legs·v_legs (LOCAL sole Jacobian, 6 × 6 solve)."""
        m, d = self.model, self.data
        v = np.zeros(m.nv)
        v[self.leg_v] = validation.vector("leg velocities", legs, 12)
        j = pin.computeFrameJacobian(m, d, q, self.sole_id[side], pin.LOCAL)
        v[:6] = np.linalg.solve(j[:, :6], -j[:, 6:] @ v[6:])
        return v

    def sole_placement(self, q: NDArray[np.float64], side: str) -> pin.SE3:
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.sole_id[side]].copy()

    # -- contacts and dynamics -----------------------------------------------------------------------------

    def set_contacts(self, q: NDArray[np.float64], sides: tuple[str, ...]) -> None:
        """Put the soles ``sides`` in 6D contact; a sole already in contact keeps its reference placement, a new
        one is fixed where it is at q."""
        for side in sides:
            validation.support(side)
        if tuple(sides) == self.sides:
            return
        keep = dict(zip(self.sides, self._cmodels))
        m = self.model
        pin.framesForwardKinematics(m, self.data, q)
        cmodels = []
        for side in sides:
            if side in keep:
                cmodels.append(keep[side])
                continue
            fid = self.sole_id[side]
            frame = m.frames[fid]
            cm = pin.RigidConstraintModel(
                pin.ContactType.CONTACT_6D,
                m,
                frame.parentJoint,
                frame.placement,
                0,
                self.data.oMf[fid].copy(),
                pin.LOCAL,
            )
            cm.setBaumgarteCorrectorParameters(self._bp)
            cmodels.append(cm)
        self.sides = tuple(sides)
        self._cmodels = cmodels
        self._cdatas = [c.createData() for c in cmodels]
        pin.initConstraintDynamics(m, self.data, self._cmodels, self._cdatas)

    def contact_placements(self) -> dict[str, pin.SE3]:
        """The reference placement of each sole in contact, by side (the placement its contact was made at)."""
        return {side: cm.joint2_placement for side, cm in zip(self.sides, self._cmodels)}

    def _solve(
        self, q: NDArray[np.float64], v: NDArray[np.float64], tau: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        a = pin.constraintDynamics(self.model, self.data, q, v, tau, self._cmodels, self._cdatas, self._proximal)
        forces = np.array([cd.contact_force.vector for cd in self._cdatas]).reshape(-1)
        return a.copy(), forces

    def dynamics(
        self, q: NDArray[np.float64], v: NDArray[np.float64], tau_legs: ArrayLike, dt: float = 1e-3
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
        """Accelerations a (18), contact wrenches (k, 6) — force (N) then moment (N·m) of the ground on each sole in
        contact, sole frame, about its origin, order :attr:`sides` — and the coupling torque λ_c (N·m) under the
        leg torques ``tau_legs`` (NAOqi order). ``dt`` sets the deadbeat coupling correction (module docstring)."""
        if not self._cmodels:
            raise OutOfRange("number of soles in contact", 0, "1 or 2 (call set_contacts first)")
        tau = np.zeros(self.model.nv)
        tau[self.leg_v] = tau_legs
        a0, f0 = self._solve(q, v, tau)
        if not self.coupled:
            return a0, f0.reshape(-1, 6), 0.0
        e = self.coupling_row
        a1, f1 = self._solve(q, v, tau + e)
        target = -(e @ v) / dt - (q[self._hyp_q[0]] - q[self._hyp_q[1]]) / dt**2
        lam = (target - e @ a0) / (e @ (a1 - a0))
        return a0 + lam * (a1 - a0), (f0 + lam * (f1 - f0)).reshape(-1, 6), float(lam)

    def standing_torques(self, q: NDArray[np.float64], sides: tuple[str, ...]) -> NDArray[np.float64]:
        """Leg torques (NAOqi order, N·m) that hold the robot still at q on the soles ``sides``: the base rows of
        g(q) = Jᵀf + Sᵀτ fix the contact wrenches f (least norm in double support), the joint rows give
        τ = g_legs − J_legsᵀ f (g from ``pin.computeGeneralizedGravity``, LOCAL sole Jacobians)."""
        m, d = self.model, self.data
        g = pin.computeGeneralizedGravity(m, d, q)
        j = np.vstack([pin.computeFrameJacobian(m, d, q, self.sole_id[s], pin.LOCAL) for s in sides])
        f = np.linalg.lstsq(j[:, :6].T, g[:6], rcond=None)[0]
        return g[self.leg_v] - j[:, self.leg_v].T @ f
