"""Torque-limited whole-body inverse dynamics: one quadratic program per control step over the accelerations, the
sole wrenches and the motor torques of the floating-base NAO H25 (:class:`naodyn.dynamics.floating_base.WholeBody`),
solved with ProxQP (proxsuite, dense).

**Unknowns** (a, f_R, f_L, τ_m, λ_c): the accelerations a (18, Pinocchio order of the uncoupled ``nao-h25``:
free-flyer twist rate in the torso frame, then the joints), the ground wrenches f (6 per sole, force then moment
about the sole origin, LOCAL sole frame as :meth:`WholeBody.dynamics` reports them; right then left, both always
present), the 11 motor torques τ_m (:data:`naodyn.models.nao_h25.MOTORS`: the leg joints, NAOqi order, the hip
yaw-pitch motor in LHipYawPitch's place) and the coupling force λ_c of the hip yaw-pitch joint constraint.

**One motor, two joints.** NAO drives LHipYawPitch and RHipYawPitch with one motor (docs/sources.md#S-3f); the
plant models it as two joints with the constraint e·q = q_LHYP − q_RHYP = 0 and its force λ_c (+λ_c on LHYP, −λ_c
on RHYP). The motor torque τ_hyp is split half/half onto the two joints, τ_joints = T τ_m (T: 12 × 11, T = 1 for
the other joints). The split is exact, not a modelling choice: any split τ_L + τ_R = τ_hyp is the same physical
motor with λ_c shifted by the difference, and only the sum τ_L + τ_R is the motor's torque
(:func:`naodyn.models.nao_h25.motor_torques` sums them too).

**Dynamics, and the QP's variables.** M(q) a + h(q, v) = Sᵀ(T τ_m + λ_c e_legs) + Σ_s J_sᵀ f_s (``pin.computeAllTerms``:
M, h; J_s the LOCAL sole Jacobians of the soles in contact). Its 12 leg rows give the actuation exactly,
B (τ_m, λ_c) = M_l a + h_l − J_lᵀ f with B = [T, e_legs] (12 × 12, invertible), so τ_m and λ_c are eliminated,
(τ_m, λ_c) = B⁻¹(M_l a + h_l − J_lᵀ f), and the QP runs over x = (a, f), n = 30 — the same problem with 12
variables and 12 equalities fewer (the free-flyer rows remain as equalities, the motor limits become rows).

**Equalities** (6 + 12 + 1 = 19 rows):

* the free-flyer rows of the dynamics, M_b a + h_b = J_bᵀ f;
* rigid contact of each sole s in contact, J_s a + J̇_s v = −K_p log₆(M_s,ref⁻¹ M_s) − K_d v_s: the Baumgarte
  target of the plant (:data:`naodyn.dynamics.floating_base.BAUMGARTE`), with J̇_s v the LOCAL *spatial* frame
  acceleration at a = 0 (``getFrameAcceleration``; it matches ``pin.constraintDynamics`` to 1e-11, the classical
  acceleration misses by 3e-2 m/s²); for a sole not in contact the six rows read f_s = 0;
* the coupling, e·a = −e·v/dt − e·q/dt²: the plant's deadbeat correction, so the plant's λ_c and a are the QP's.
  (The QP is for the real, coupled robot: its 11 motors; ``WholeBody(coupled=False)`` has 12.)

**Inequalities** (11 + 2 + 16 rows): |τ_m,i| ≤ the motor's effort limit (docs/sources.md#S-1) through the affine
map above; per sole in contact f_z ≥ 0 (unilateral), the friction pyramid |f_x|, |f_y| ≤ μ' f_z with
μ' = (1 − ε) μ/√2, μ = 0.7 (S-11) — the pyramid *inscribed* in the friction cone ‖f_t‖ ≤ μ f_z —, and the CoP
inside the sole rectangle (x_lo, x_hi, y_lo, y_hi) of :func:`naodyn.models.nao_h25.sole_rectangle` shrunk by
:data:`~naodyn.control.whole_body_contacts.COP_MARGIN`, x_lo f_z ≤ −n_y ≤ x_hi f_z, y_lo f_z ≤ n_x ≤ y_hi f_z (the
rectangle is not centred on the sole origin: 110 mm ahead, 47 mm behind). ε and the margin keep the solver's
tolerance on the admissible side of :func:`naodyn.dynamics.contact.admissibility` (the sole rows:
:mod:`naodyn.control.whole_body_contacts`).

**Cost** ½ Σ_i w_i ‖J_i a + J̇_i v − a*_i‖² + ½ w_τ ‖τ_m‖² (+ double support: ½ w_f fᵀ Q_int f), task-space PD targets
a* = a_ref + K_p e + K_d ė (:mod:`naodyn.control.whole_body_tasks`):

* CoM, world: J_com, J̇_com v = ``data.acom`` at a = 0, e = c_ref − c;
* swing-foot sole pose (single support only), LOCAL_WORLD_ALIGNED: linear part from the classical acceleration,
  e = (p_ref − p, log₃(R_ref Rᵀ)), the reference flat (R_ref = I) and translating (the pattern's free ankle minus
  FootHeight, chapter 4);
* torso orientation: the free-flyer's angular rows a[3:6] (torso frame), e = log₃(Rᵀ R_ref), R_ref = I (the
  references keep the pelvis upright);
* posture: the 12 leg joints to their references (NAOqi order), low weight;
* internal force (double support): with W_s the wrench of sole s about the centre of its rectangle, moments divided
  by :data:`~naodyn.control.whole_body_contacts.WRENCH_LENGTH` (W_s w = (f, (n − c_s × f)/ℓ)),
  Q = blockdiag(W_Rᵀ W_R, W_Lᵀ W_L) and G (6 × 12) the map of the two wrenches to their total (world,
  :meth:`pin.SE3.toDualActionMatrix`), the term
  ½ w_f fᵀ Q_int f, Q_int = Q − Gᵀ(G Q⁻¹ Gᵀ)⁻¹ G = fᵀ Q f − min {f'ᵀ Q f' : G f' = G f} ≥ 0: zero exactly at the
  Q-least-norm split of whatever total the motion needs, so it chooses the split (no internal squeeze between the
  feet, each CoP as central as the total allows) without pulling on the total wrench, hence on the motion;
* τ_m regularisation (tiny).

The CoM reference is the CoM of the *reference configuration* (the joint references with the support sole at the
pattern's support ankle, :func:`naodyn.control.whole_body_tasks.task_references`), not the preview plan's LIPM
CoM: it uses the whole robot's masses and is exactly the CoM of the posture the other tasks ask for, so the tasks
agree when the walk is tracked.

ProxQP's dense solver (one object for the whole run, ``update`` every step, warm-started from the previous
solution) solves it; a QP that is not solved raises :class:`naodyn.errors.InfeasibleControl` naming the time and the
constraint family whose relaxation (re-solving with it dropped) restores feasibility.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from proxsuite import proxqp

from naodyn import validation
from naodyn.control import whole_body_contacts
from naodyn.control.whole_body_tasks import Gains, TaskReferences, Weights
from naodyn.dynamics.floating_base import BAUMGARTE, WholeBody
from naodyn.errors import InfeasibleControl, NonFiniteValue
from naodyn.models import nao_h25

#: The whole-body controller names (:func:`naodyn.sim.simulate` with ``model="nao-h25"``).
CONTROLLERS = ("qp",)

#: Memory the QP adds to a whole-body run per sample (bytes, by arithmetic: the task references, 452, and the
#: per-step statistics, four Python lists, about 130; rounded up), for :func:`naodyn.validation.sample_budget`.
BYTES_PER_SAMPLE = 700

MOTOR_LIMITS = nao_h25.efforts(nao_h25.MOTORS)  # N·m, docs/sources.md#S-1

#: Constraint families, as :class:`naodyn.errors.InfeasibleControl` names them.
FAMILIES = ("torque-limit", "unilateral-contact", "friction", "centre-of-pressure")

#: The family (index into :data:`FAMILIES`) of each inequality row of the QP: the 11 motors, f_z ≥ 0 of the right
#: and the left sole, then per sole (right, left) its 4 friction and 4 CoP rows.
ROW_FAMILIES = np.r_[np.zeros(len(nao_h25.MOTORS)), np.ones(2), np.tile([2, 2, 2, 2, 3, 3, 3, 3], 2)].astype(int)

#: ProxQP's relative accuracy: none, every residual is held to the absolute accuracy ``eps`` of :class:`WholeBodyQP`.
EPS_REL = 0.0

_NA, _NF = 18, 12  # x = (a, f_R, f_L)
_N = _NA + _NF
_NEQ = 6 + _NF + 1  # free-flyer dynamics, contacts (or f_s = 0), coupling
_NIN = len(nao_h25.MOTORS) + 2 + 16  # motor limits, f_z ≥ 0 (two soles), friction and CoP (8 per sole)
_SF = slice(_NA, _N)
_TAU, _FZ = slice(0, len(nao_h25.MOTORS)), slice(len(nao_h25.MOTORS), len(nao_h25.MOTORS) + 2)


@dataclass
class Solution:
    """One control step: ``a`` (18), ``sole_wrench`` (2, 6) the right and left sole wrenches (force then moment
    about the sole origin, sole frame; zero off the ground), ``motor`` (11) motor torques (N·m,
    :data:`naodyn.models.nao_h25.MOTORS`), ``tau_naoqi`` (12) the joint torques T τ_m (NAOqi order), ``coupling``
    λ_c (N·m), ``iterations`` and ``solve_time`` (s, ProxQP's own timing)."""

    a: NDArray[np.float64]
    sole_wrench: NDArray[np.float64]
    motor: NDArray[np.float64]
    tau_naoqi: NDArray[np.float64]
    coupling: float
    iterations: int
    solve_time: float


@dataclass
class Statistics:
    """Per-step timings of a run (s): ``step`` (the whole :meth:`WholeBodyQP.solve`), ``build`` (Pinocchio terms and
    the QP matrices) and ``solve`` (ProxQP's own timing), ProxQP's ``iterations``, and ``plant_mismatch``: the
    largest |a_plant − a_QP| of the closed loops (:func:`naodyn.sim.simulate` with ``model="nao-h25"``)."""

    step: list[float] = field(default_factory=list)
    build: list[float] = field(default_factory=list)
    solve: list[float] = field(default_factory=list)
    iterations: list[int] = field(default_factory=list)
    plant_mismatch: float = 0.0


class WholeBodyQP:
    """The QP controller of the module docstring on the ``nao-h25`` model (its own model and data).

    Each step: :meth:`solve` with the state, the soles in contact and their reference placements (those of the
    plant, :meth:`WholeBody.contact_placements`) and the task references of the sample. ``eps`` is ProxQP's
    absolute accuracy."""

    def __init__(
        self,
        gains: Gains = Gains(),  # noqa: B008 (frozen dataclass)
        weights: Weights = Weights(),  # noqa: B008 (frozen dataclass)
        eps: float = 1e-9,
        baumgarte: tuple[float, float] = BAUMGARTE,
    ):
        for name, value in vars(weights).items():
            validation.real(f"weight {name}", value, low=0.0)
        for name, pair in vars(gains).items():
            for which, value in zip(("K_p", "K_d"), pair):
                validation.real(f"{name} gain {which}", value, low=0.0)
        self.gains, self.weights = gains, weights
        self.body = WholeBody()
        self.model, self.data = self.body.model, self.body.data
        self.baumgarte = baumgarte
        self.eps = validation.real("eps", eps, low=0.0, low_open=True)
        body = self.body
        self.leg_q, self.leg_v, self.e = body.leg_q, body.leg_v, body.coupling_row
        self._hyp_q = body._hyp_q
        self.sole_id = [body.sole_id[s] for s in validation.SUPPORTS]
        self.torso_joint = 1  # the free-flyer: the torso
        # T: motor torques → joint torques (12 × 11), the hip yaw-pitch motor half/half; B = [T, e_legs]
        self.motor_map = np.zeros((12, len(nao_h25.MOTORS)))
        for j, name in enumerate(nao_h25.LEG_JOINTS):
            motor = "LHipYawPitch" if name == "RHipYawPitch" else name
            self.motor_map[j, nao_h25.MOTORS.index(motor)] = 0.5 if "HipYawPitch" in name else 1.0
        self._unmix = np.linalg.inv(np.c_[self.motor_map, self.e[self.leg_v]])  # B⁻¹: joint torques → (τ_m, λ_c)
        centre = [whole_body_contacts.wrench_about_centre(s) for s in validation.SUPPORTS]
        self._wrench_metric = np.zeros((_NF, _NF))  # Q = blockdiag(W_Rᵀ W_R, W_Lᵀ W_L)
        self._wrench_metric[:6, :6], self._wrench_metric[6:, 6:] = (c.T @ c for c in centre)
        self._wrench_inverse = np.linalg.inv(self._wrench_metric)
        self._inequalities = [whole_body_contacts.contact_rows(s) for s in validation.SUPPORTS]
        self._buffers()
        self._qp = self._new_qp()
        self._initialised = False
        self.stats = Statistics()

    def _new_qp(self) -> proxqp.dense.QP:
        qp = proxqp.dense.QP(_N, _NEQ, _NIN)
        qp.settings.eps_abs = self.eps
        qp.settings.eps_rel = EPS_REL
        qp.settings.max_iter = 1000
        qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        qp.settings.compute_timings = True
        return qp

    def solve(
        self,
        t: float,
        q: NDArray[np.float64],
        v: NDArray[np.float64],
        placements: dict[str, pin.SE3],
        refs: TaskReferences,
        k: int,
        dt: float,
    ) -> Solution:
        """The QP at time ``t`` (s) and state (q, v), soles in contact ``placements`` (side → reference placement of
        its contact, empty for none), tracking sample ``k`` of ``refs``. ``dt`` (s) sets the coupling's deadbeat
        target. A problem with a NaN or infinite entry (a non-finite state or reference) raises
        :class:`~naodyn.errors.NonFiniteValue` naming the array (H, g, A, b, C) and its flat index: ProxQP would not
        return on it."""
        start = time.perf_counter()
        problem, torque_map, torque_offset = self._build(q, v, placements, refs, k, dt)
        for name, x in zip(("H", "g", "A", "b", "C"), problem[:5]):  # ProxQP does not return on NaN or inf data
            bad = np.flatnonzero(~np.isfinite(x))
            if bad.size:
                raise NonFiniteValue(f"whole-body QP at t = {t:.4f} s: {name}", int(bad[0]), float(x.flat[bad[0]]))
        self.stats.build.append(time.perf_counter() - start)
        qp = self._qp
        if self._initialised:
            qp.update(*problem)
        else:
            qp.init(*problem)
            self._initialised = True
        qp.solve()
        info = qp.results.info
        self.stats.solve.append(info.solve_time * 1e-6)
        self.stats.iterations.append(int(info.iter))
        if info.status != proxqp.QPSolverOutput.PROXQP_SOLVED:
            self._initialised = False  # the next solve starts afresh
            raise InfeasibleControl(t, str(info.status).split(".")[-1], self._culprit(problem))
        x = qp.results.x.copy()
        motor_lam = torque_map @ x + torque_offset
        self.stats.step.append(time.perf_counter() - start)
        return Solution(
            a=x[:_NA],
            sole_wrench=x[_SF].reshape(2, 6),
            motor=motor_lam[:-1],
            tau_naoqi=self.motor_map @ motor_lam[:-1],
            coupling=float(motor_lam[-1]),
            iterations=int(info.iter),
            solve_time=info.solve_time * 1e-6,
        )

    def problem(
        self,
        q: NDArray[np.float64],
        v: NDArray[np.float64],
        placements: dict[str, pin.SE3],
        refs: TaskReferences,
        k: int,
        dt: float,
    ) -> tuple[NDArray[np.float64], ...]:
        """The QP (H, g, A, b, C, l, u) that :meth:`solve` solves at this state, as copies, in ProxQP's form:
        min ½ xᵀH x + gᵀx subject to A x = b, l ≤ C x ≤ u, over x = (a, f_R, f_L) (module docstring); the family of
        each row of C is :data:`ROW_FAMILIES`. For tests and diagnostics: re-solve it with a family relaxed."""
        problem, _, _ = self._build(q, v, placements, refs, k, dt)
        return tuple(x.copy() for x in problem)

    def _culprit(self, problem: tuple[NDArray[np.float64], ...]) -> str | None:
        """The first constraint family of :data:`FAMILIES` whose removal makes the QP solvable (None if none
        does alone)."""
        h, g, a_eq, b_eq, c_in, l_in, u_in = problem
        for i, family in enumerate(FAMILIES):
            lo, hi = l_in.copy(), u_in.copy()
            lo[ROW_FAMILIES == i], hi[ROW_FAMILIES == i] = -np.inf, np.inf
            qp = self._new_qp()
            qp.settings.initial_guess = proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS
            qp.init(h, g, a_eq, b_eq, c_in, lo, hi)
            qp.solve()
            if qp.results.info.status == proxqp.QPSolverOutput.PROXQP_SOLVED:
                return family
        return None

    def _build(
        self,
        q: NDArray[np.float64],
        v: NDArray[np.float64],
        placements: dict[str, pin.SE3],
        refs: TaskReferences,
        k: int,
        dt: float,
    ) -> tuple[tuple[NDArray[np.float64], ...], NDArray[np.float64], NDArray[np.float64]]:
        """The QP (H, g, A, b, C, l, u) of the step (module docstring) and the affine map x ↦ (τ_m, λ_c) (11 + 1
        rows). The constant parts (the torso and posture Hessians, the contact rows' shape) are set once in
        :meth:`_buffers`; only the state-dependent blocks are written here."""
        m, d, gains, w = self.model, self.data, self.gains, self.weights
        pin.computeAllTerms(m, d, q, v)  # M, h = nle, joint Jacobians, CoM and its Jacobian
        mass_matrix, nle, jcom = d.M.copy(), d.nle.copy(), d.Jcom.copy()
        pin.forwardKinematics(m, d, q, v, self._zero)  # frame accelerations at a = 0: the drifts J̇v
        pin.centerOfMass(m, d, q, v, self._zero)
        pin.updateFramePlacements(m, d)
        a_eq, b_eq, c_in, l_in, u_in = self._a_eq, self._b_eq, self._c_in, self._l_in, self._u_in
        leg_rows = self._leg_rows  # [M_l, −J_lᵀ]: the leg rows of the dynamics
        leg_rows[:, :_NA] = mass_matrix[self.leg_v]
        kp_c, kd_c = self.baumgarte
        h = self._hessian.copy()
        g = np.zeros(_N)
        for i, side in enumerate(validation.SUPPORTS):
            fid, cols, eq = self.sole_id[i], slice(_NA + 6 * i, _NA + 6 * i + 6), slice(6 + 6 * i, 12 + 6 * i)
            ineq = slice(13 + 8 * i, 21 + 8 * i)
            if side in placements:
                jac = pin.getFrameJacobian(m, d, fid, pin.LOCAL)
                a_eq[eq, :_NA], a_eq[eq, cols] = jac, 0.0
                a_eq[:6, cols] = -jac[:, :6].T
                leg_rows[:, cols] = -jac[:, self.leg_v].T
                drift = pin.getFrameAcceleration(m, d, fid, pin.LOCAL).vector
                vel = pin.getFrameVelocity(m, d, fid, pin.LOCAL).vector
                err = pin.log6(placements[side].actInv(d.oMf[fid])).vector
                b_eq[eq] = -kp_c * err - kd_c * vel - drift
                l_in[_FZ.start + i] = 0.0
                u_in[ineq] = 0.0
            else:
                a_eq[eq, :_NA], a_eq[eq, cols] = 0.0, self._eye6  # f_s = 0
                a_eq[:6, cols] = 0.0
                leg_rows[:, cols] = 0.0
                b_eq[eq] = 0.0
                l_in[_FZ.start + i] = -np.inf
                u_in[ineq] = np.inf
                if refs.free[k] == side:
                    kp, kd = gains.foot
                    p_ref, dp_ref, ddp_ref = refs.foot[k]
                    placement = d.oMf[fid]
                    vel = pin.getFrameVelocity(m, d, fid, pin.LOCAL_WORLD_ALIGNED).vector
                    drift = pin.getFrameClassicalAcceleration(m, d, fid, pin.LOCAL_WORLD_ALIGNED).vector
                    jac = pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED)
                    target = np.empty(6)
                    target[:3] = ddp_ref + kp * (p_ref - placement.translation) + kd * (dp_ref - vel[:3])
                    target[3:] = kp * pin.log3(placement.rotation.T) - kd * vel[3:]
                    target -= drift
                    h[:_NA, :_NA] += w.foot * (jac.T @ jac)
                    g[:_NA] -= w.foot * (jac.T @ target)
        # free-flyer rows of the dynamics: M_b a + h_b = J_bᵀ f
        a_eq[:6, :_NA], b_eq[:6] = mass_matrix[:6], -nle[:6]
        # (τ_m, λ_c) = B⁻¹ (M_l a + h_l − J_lᵀ f): the leg rows of the dynamics
        torque_map = self._unmix @ leg_rows
        torque_offset = self._unmix @ nle[self.leg_v]
        b_eq[_NEQ - 1] = -(self.e @ v) / dt - (q[self._hyp_q[0]] - q[self._hyp_q[1]]) / dt**2
        motor_rows = torque_map[:-1]
        c_in[_TAU] = motor_rows
        l_in[_TAU], u_in[_TAU] = -MOTOR_LIMITS - torque_offset[:-1], MOTOR_LIMITS - torque_offset[:-1]

        h += w.torque * (motor_rows.T @ motor_rows)
        g += w.torque * (motor_rows.T @ torque_offset[:-1])
        kp, kd = gains.torso  # R_ref = I, ω_ref = 0; the torso is the free-flyer: its angular rows of a
        g[3:6] -= w.torso * (kp * pin.log3(d.oMi[self.torso_joint].rotation.T) - kd * v[3:6])
        kp, kd = gains.com
        c_ref, dc_ref, ddc_ref = refs.com[k]
        target = ddc_ref + kp * (c_ref - d.com[0]) + kd * (dc_ref - d.vcom[0]) - d.acom[0]
        h[:_NA, :_NA] += w.com * (jcom.T @ jcom)
        g[:_NA] -= w.com * (jcom.T @ target)
        kp, kd = gains.posture
        q_ref, v_ref, a_ref = refs.legs[k]
        g[self.leg_v] -= w.posture * (a_ref + kp * (q_ref - q[self.leg_q]) + kd * (v_ref - v[self.leg_v]))
        if len(placements) == 2:
            # G: (f_R, f_L) → total wrench (world, about the origin); Q_int = Q − Gᵀ(G Q⁻¹ Gᵀ)⁻¹G
            total = self._total
            total[:, :6] = d.oMf[self.sole_id[0]].toDualActionMatrix()
            total[:, 6:] = d.oMf[self.sole_id[1]].toDualActionMatrix()
            schur = total @ self._wrench_inverse @ total.T
            h[_SF, _SF] += w.wrench * (self._wrench_metric - total.T @ np.linalg.solve(schur, total))
        return (h, g, a_eq, b_eq, c_in, l_in, u_in), torque_map, torque_offset

    def _buffers(self) -> None:
        """The QP's arrays, with their constant entries: the torso and posture Hessians (the identity rows of a),
        the coupling row, the f_z ≥ 0 rows and the friction and CoP rows of each sole (bounds set per step)."""
        w = self.weights
        self._zero = np.zeros(_NA)
        self._eye6 = np.eye(6)
        self._hessian = np.zeros((_N, _N))
        self._hessian[3:6, 3:6] = w.torso * np.eye(3)
        self._hessian[self.leg_v, self.leg_v] = w.posture
        self._a_eq, self._b_eq = np.zeros((_NEQ, _N)), np.zeros(_NEQ)
        self._a_eq[_NEQ - 1, :_NA] = self.e
        self._c_in = np.zeros((_NIN, _N))
        self._l_in, self._u_in = np.full(_NIN, -np.inf), np.full(_NIN, np.inf)
        for i in range(2):
            self._c_in[_FZ.start + i, _NA + 6 * i + 2] = 1.0
            self._c_in[13 + 8 * i : 21 + 8 * i, _NA + 6 * i : _NA + 6 * i + 6] = self._inequalities[i]
        self._leg_rows = np.zeros((12, _N))
        self._total = np.zeros((6, _NF))
