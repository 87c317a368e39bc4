"""The whole NAO H25 walking on its soles: the closed loop, its contacts, and whether they are admissible.

**Robot.** :class:`naodyn.dynamics.floating_base.WholeBody`: the floating-base ``nao-h25`` (nq = 19, nv = 18) on rigid
6D sole contacts (Pinocchio's ``constraintDynamics``) with the single hip yaw-pitch motor as a joint constraint.

**Contacts.** Single support: the support sole is in a 6D contact. Double support (the reference free foot on the
ground and at rest: the pattern's double-support phases and the instant of each support switch,
:func:`naodyn.gait.double_support`): both soles. A contact's reference placement is the sole's placement
when the contact is made (the foot lands where it lands).

**Admissibility** (each sample, each sole in contact; the contact itself is bilateral, so the robot never tips in
the simulation — the check says where a real NAO would): the contact model's conditions
(:func:`naodyn.dynamics.contact.admissibility`): normal force f_z > 0; centre of pressure (x, y) = (−n_y/f_z, n_x/f_z)
in the sole frame inside the sole rectangle (docs/sources.md#S-1c); tangential force ‖(f_x, f_y)‖ ≤ μ·f_z with μ = 0.7
(S-11, :data:`naodyn.models.nao_h25.SOLE_FRICTION`). The yaw moment (torsional friction) is not checked. In double
support the load split between the rigid contacts is the controller's internal force, so the checks apply to the
total reaction there (ZMP in the convex hull of both soles). The first failure names time, foot, condition and
amount (:class:`naodyn.dynamics.contact.Failure`). The analysis runs on the recorded run
(:func:`naodyn.sim.wholebody_result.from_run`, into a :class:`~naodyn.sim.wholebody_result.WholeBodyResult`).

**Closed loop.** The joint torques come from naodyn's controllers (:func:`naodyn.control.controller_factory`)
exactly as on the chain: each sample's state is mapped to the thesis vector θ of that sample's support chain
(:func:`naodyn.joint_map`, θ = sign·q_NAOqi), the controller built on the ``nao-h25-legs`` chain of
that side gives τ_θ, mapped back, τ_NAOqi = sign·τ_θ. The integrator is the chain's ``implicit-pd`` step
(:class:`naodyn.sim.integrators.ImplicitPD`: semi-implicit Euler with the controller's D = ∂τ/∂a as joint armature,
which ``constraintDynamics`` honours), so the thesis' stiff gains are stable at 1 ms. The controller's error
integral restarts at every support switch. ``saturate=True`` keeps each motor's applied torque within its effort
limit, the hip yaw-pitch motor's two joints together (:func:`_saturated_dynamics`).

**Whole-body QP** (``controller="qp"``, :mod:`naodyn.control.whole_body`): instead of the joint-space controllers,
one torque-limited inverse-dynamics QP per step on the whole robot, its joint torques applied to the same plant
(armature zero, semi-implicit Euler): :func:`_simulate_qp`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from naodyn import gait, models, validation
from naodyn.control import joint_space as control
from naodyn.control import whole_body, whole_body_tasks
from naodyn.control.base import Controller, ControllerFactory
from naodyn.dynamics.floating_base import WholeBody
from naodyn.errors import OutOfRange, diverged
from naodyn.gait import References
from naodyn.models import nao_h25
from naodyn.sim.integrators import ImplicitPD
from naodyn.sim.wholebody_result import WholeBodyResult, from_run


def naoqi_references(refs: References) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The references' (q, v, a) in NAOqi order (rad, rad/s, rad/s²): each row's θ through its support's map."""
    q, v, a = (models.to_naoqi_array(x, refs.support) for x in (refs.q_ref, refs.v_ref, refs.a_ref))
    return q, v, a


#: Memory of the whole-body simulation per step (bytes: the state, torques, wrenches, sole placements and the
#: result's derived arrays; the peak measured at 1 kHz, rounded up), for :func:`naodyn.validation.sample_budget`.
BYTES_PER_SAMPLE = 2_800


#: The controllers :func:`naodyn.sim.simulate` takes by name on ``nao-h25``: the joint-space ones and the whole-body QP.
CONTROLLERS = control.CONTROLLERS + whole_body.CONTROLLERS


def run_whole_body(
    references: References,
    controller: str | ControllerFactory | whole_body.WholeBodyQP = "pid",
    *,
    coupled: bool = True,
    max_velocity: float = 1000.0,
    progress: Callable[[int, int], None] | None = None,
    saturate: bool = False,
) -> WholeBodyResult:
    """The engine behind :func:`naodyn.sim.simulate` with ``model="nao-h25"`` — call that, which also checks the
    references' model and sampling step: track ``references`` (:func:`naodyn.gait.references` or
    :func:`naodyn.gait.preview.references`, made for ``nao-h25-legs``) with the whole NAO on its soles,
    ``controller`` a name of :data:`CONTROLLERS`, a factory chain model → :class:`naodyn.control.base.Controller`
    (module docstring) or a :class:`naodyn.control.whole_body.WholeBodyQP` (``"qp"``: one with the default gains and
    weights; :func:`_simulate_qp`). ``saturate`` (joint-space controllers
    only: the QP keeps the limits itself) clips each motor at its effort limit (:func:`_saturated_dynamics`).
    ``progress(done, total)`` is called every 500 steps. References of more samples than the cap of
    :func:`naodyn.validation.sample_budget` are refused (:class:`~naodyn.errors.TooLarge`) before anything is
    allocated."""
    if isinstance(controller, str):
        validation.choice("controller", controller, CONTROLLERS)
    use_qp = isinstance(controller, whole_body.WholeBodyQP) or controller == "qp"
    t = np.asarray(references.t, dtype=float)
    n = validation.integer("number of reference samples", t.shape[0], low=2)
    extra = whole_body.BYTES_PER_SAMPLE if use_qp else 0
    validation.sample_budget("the whole-body simulation", n, BYTES_PER_SAMPLE + extra)
    dt = float(t[1] - t[0])
    validation.real("max_velocity", max_velocity, low=0.0, low_open=True, unit="rad/s")
    validation.choice("saturate", saturate, (True, False))
    if isinstance(controller, whole_body.WholeBodyQP) or controller == "qp":  # as use_qp, narrowing the type
        if saturate:
            raise OutOfRange("saturate", saturate, "False with the QP controller (it keeps the torque limits itself)")
        if not coupled:
            raise OutOfRange("coupled", coupled, "True with the QP controller (it drives NAO's 11 leg motors)")
        qp = whole_body.WholeBodyQP() if isinstance(controller, str) else controller
        return _simulate_qp(references, qp, max_velocity, progress)
    factory = control.controller_factory(controller) if isinstance(controller, str) else controller
    ctrls = {side: factory(models.load("nao-h25-legs", side).model) for side in validation.SUPPORTS}
    maps = {side: models.naoqi_columns(side) for side in validation.SUPPORTS}
    body = WholeBody(coupled)
    implicit = ImplicitPD(body.model, dt, body.leg_v)  # controlled joints: the 12 legs, NAOqi order
    qr, vr, _ = naoqi_references(references)
    run = _Record(body, references)
    support = run.support
    q, v = run.start(qr[0], vr[0])
    # set at k = 0, where references.step[0] != None
    ctrl: Controller
    cols: NDArray[np.intp]
    signs: NDArray[np.float64]
    step = None
    for k in range(n):
        if references.step[k] != step:
            step = references.step[k]
            ctrl = ctrls[support[k]]
            ctrl.reset()
            cols, signs = maps[support[k]]
            implicit.engage(ctrl, cols)
        sides = run.contacts(k, q)
        j = min(k + 1, n - 1)
        legs_q, legs_v = q[body.leg_q], v[body.leg_v]
        nxt = (qr[j][cols] * signs, vr[j][cols] * signs, np.zeros(12))
        tau_theta = ctrl.torque(t[k] + dt, implicit.predict(legs_q, legs_v)[cols] * signs, legs_v[cols] * signs, nxt)
        tau = np.empty(12)
        tau[cols] = tau_theta * signs
        if saturate:
            a, forces, lam, tau = _saturated_dynamics(body, implicit, q, v, tau, dt)
        else:
            a, forces, lam = body.dynamics(q, v, tau, dt)
            tau = implicit.torque(tau, a[body.leg_v])
        run.store(k, q, v, a, tau, lam, sides, forces)
        q, v = implicit.advance(q, v, a)
        ctrl.advance(dt, q[body.leg_q][cols] * signs, nxt)
        run.check(k, v, max_velocity, progress)
    implicit.release()
    return run.result(qr)


_HYP = (nao_h25.LEG_JOINTS.index("LHipYawPitch"), nao_h25.LEG_JOINTS.index("RHipYawPitch"))
_LEG_LIMITS = nao_h25.efforts(nao_h25.LEG_JOINTS)


def _motor_clip(tau: NDArray[np.float64], coupled: bool) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Leg torques (NAOqi order) with each motor at most its effort limit (docs/sources.md#S-1): a joint clipped
    at ±limit, and on the coupled robot the hip yaw-pitch motor's sum τ_L + τ_R scaled (both joints by the same
    factor) to ±limit (uncoupled: two joints, two motors); and which joints were clipped."""
    clipped = np.abs(tau) > _LEG_LIMITS
    out = np.clip(tau, -_LEG_LIMITS, _LEG_LIMITS)
    if not coupled:
        return out, clipped
    i, j = _HYP
    total, limit = tau[i] + tau[j], _LEG_LIMITS[i]
    clipped[i] = clipped[j] = abs(total) > limit
    if clipped[i]:
        out[i], out[j] = tau[i] * limit / abs(total), tau[j] * limit / abs(total)
    else:
        out[i], out[j] = tau[i], tau[j]
    return out, clipped


def _saturated_dynamics(
    body: WholeBody,
    implicit: ImplicitPD,
    q: NDArray[np.float64],
    v: NDArray[np.float64],
    tau: NDArray[np.float64],
    dt: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], float, NDArray[np.float64]]:
    """One ``implicit-pd`` step with every motor within its limit: (a, wrenches, λ_c, applied torques).

    The analogue of the chain's saturation (:meth:`ImplicitPD.clip`: a clipped joint's torque is a constant, so its
    implicit damping D is dropped), applied to the torque the joints receive, τ − D·a, rather than to the predicted
    τ (with the thesis' D ≈ 3 N·m·s²/rad the two differ by far more than the limits): solve with D on every joint;
    the motors whose applied torque exceeds the limit (:func:`_motor_clip`) get their clipped torque as a constant
    and no D; solve again, until no further motor exceeds (at most one pass per motor, mostly none or one)."""
    fixed = np.zeros(len(tau), dtype=bool)
    implicit.drop(fixed)  # the engaged D on every joint
    while True:
        a, forces, lam = body.dynamics(q, v, tau, dt)
        applied = implicit.torque(tau, a[body.leg_v])
        clipped_tau, clipped = _motor_clip(applied, body.coupled)
        new = clipped & ~fixed
        if not new.any():
            return a, forces, lam, applied
        fixed |= new
        tau = np.where(new, clipped_tau, tau)
        implicit.drop(fixed)


def _simulate_qp(
    references: References,
    qp: whole_body.WholeBodyQP,
    max_velocity: float,
    progress: Callable[[int, int], None] | None,
) -> WholeBodyResult:
    """The whole-body QP in closed loop on the same plant: each step the QP (:mod:`naodyn.control.whole_body`) at the
    state, its joint torques T τ_m into :meth:`WholeBody.dynamics` (armature zero), semi-implicit Euler. The plant's
    a equals the QP's to the solver's accuracy; the largest difference of the run is kept in
    ``qp.stats.plant_mismatch`` (rad/s² or m/s²)."""
    t = np.asarray(references.t, dtype=float)
    n, dt = len(t), float(t[1] - t[0])
    body = WholeBody(baumgarte=qp.baumgarte)
    step = ImplicitPD(body.model, dt, body.leg_v)  # armature zero: the plain semi-implicit Euler step
    refs = whole_body_tasks.task_references(references)
    run = _Record(body, references)
    q, v = run.start(refs.legs[0, 0], refs.legs[0, 1])
    mismatch = 0.0
    for k in range(n):
        sides = run.contacts(k, q)
        sol = qp.solve(float(t[k]), q, v, body.contact_placements(), refs, k, dt)
        a, forces, lam = body.dynamics(q, v, sol.tau_naoqi, dt)
        mismatch = max(mismatch, float(np.abs(a - sol.a).max()))
        run.store(k, q, v, a, sol.tau_naoqi, lam, sides, forces)
        q, v = step.advance(q, v, a)
        run.check(k, v, max_velocity, progress)
    qp.stats.plant_mismatch = max(qp.stats.plant_mismatch, mismatch)
    return run.result(refs.legs[:, 0])


class _Record:
    """What both whole-body loops share: the contact schedule of the references (module docstring), the start on
    the first support sole, one row per step of the state, torques and contacts, the divergence check and the
    progress calls, and the result (:func:`naodyn.sim.wholebody_result.from_run`)."""

    def __init__(self, body: WholeBody, references: References):
        self.body, self.references = body, references
        self.t = np.asarray(references.t, dtype=float)
        self.dt = float(self.t[1] - self.t[0])
        n, m = len(self.t), body.model
        self.support = np.asarray(references.support).astype(str)
        self.double = gait.double_support(references)
        self.q, self.v, self.a = np.empty((n, m.nq)), np.empty((n, m.nv)), np.empty((n, m.nv))
        self.tau, self.lam = np.empty((n, 12)), np.empty(n)
        self.wrench, self.sole = np.zeros((n, 2, 6)), np.empty((n, 2, 4, 4))
        self.in_contact = np.zeros((n, 2), dtype=bool)
        self._soles = [m.frames[body.sole_id[side]] for side in validation.SUPPORTS]  # order right, left

    def start(self, legs: NDArray[np.float64], legs_v: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        """(q, v) at the first sample: leg angles and velocities ``legs``, ``legs_v`` (NAOqi order), the support
        sole flat at the first support ankle's projection, at rest."""
        side = self.support[0]
        sole = pin.SE3(np.eye(3), np.asarray(self.references.support_ankle[0]) - [0.0, 0.0, nao_h25.FOOT_HEIGHT])
        q = self.body.configuration(legs, side, sole)
        return q, self.body.velocity(q, legs_v, side)

    def contacts(self, k: int, q: NDArray[np.float64]) -> tuple[str, ...]:
        """The soles in contact at sample k (support sole; both in double support), set on the body at q."""
        side = self.support[k]
        sides = (side, validation.other_side(side)) if self.double[k] else (side,)
        self.body.set_contacts(q, sides)
        return sides

    def store(
        self,
        k: int,
        q: NDArray[np.float64],
        v: NDArray[np.float64],
        a: NDArray[np.float64],
        tau: NDArray[np.float64],
        lam: float,
        sides: tuple[str, ...],
        forces: NDArray[np.float64],
    ) -> None:
        """Row k: the state, accelerations, leg torques, coupling torque, both sole placements (from the dynamics'
        joint placements) and the wrenches of the soles ``sides`` in contact."""
        self.q[k], self.v[k], self.a[k], self.tau[k], self.lam[k] = q, v, a, tau, lam
        o_mi = self.body.data.oMi
        for i, (side, frame) in enumerate(zip(validation.SUPPORTS, self._soles)):
            self.sole[k, i] = (o_mi[frame.parentJoint] * frame.placement).homogeneous
            if side in sides:
                self.in_contact[k, i] = True
                self.wrench[k, i] = forces[sides.index(side)]

    def check(
        self, k: int, v: NDArray[np.float64], max_velocity: float, progress: Callable[[int, int], None] | None
    ) -> None:
        """After step k: stop on a runaway velocity (:func:`naodyn.errors.diverged`), report progress every 500
        steps."""
        n = len(self.t)
        if not v.dot(v) < max_velocity**2:
            raise diverged(float(self.t[k] + self.dt), "velocity (rad/s or m/s)", v, max_velocity)
        if progress is not None and (k % 500 == 0 or k == n - 1):
            progress(k + 1, n)

    def result(self, legs_ref: NDArray[np.float64]) -> WholeBodyResult:
        """The run as a :class:`WholeBodyResult` with the leg references ``legs_ref`` (NAOqi order)."""
        return from_run(
            self.references,
            self.body,
            self.q,
            self.v,
            self.a,
            legs_ref,
            self.tau,
            self.lam,
            self.in_contact,
            self.wrench,
            self.sole,
        )
