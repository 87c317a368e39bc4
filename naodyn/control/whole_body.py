"""Torque-limited whole-body inverse dynamics: one quadratic program per control step over the accelerations, the
sole wrenches and the motor torques of the floating-base NAO H25 (:class:`naodyn.sim.floating_base.WholeBody`),
solved with ProxQP (proxsuite, dense).

**Variables** x = (a, f_R, f_L, τ_m, λ_c), n = 18 + 12 + 11 + 1 = 42: the accelerations a (18, Pinocchio order of
the uncoupled ``nao-h25``: free-flyer twist rate in the torso frame, then the joints), the ground wrenches f (6 per
sole, force then moment about the sole origin, LOCAL sole frame as :meth:`WholeBody.dynamics` reports them; right
then left, both always present), the 11 motor torques τ_m (the leg joints of :data:`MOTORS`, NAOqi order, the hip
yaw-pitch motor in LHipYawPitch's place) and the coupling force λ_c of the hip yaw-pitch joint constraint.

**One motor, two joints.** NAO drives LHipYawPitch and RHipYawPitch with one motor (docs/sources.md#S-3f); the
plant models it as two joints with the constraint e·q = q_LHYP − q_RHYP = 0 and its force λ_c (+λ_c on LHYP, −λ_c
on RHYP). The motor torque τ_hyp is split half/half onto the two joints, τ_joints = T τ_m (T: 12 × 11, T = 1 for
the other joints). The split is exact, not a modelling choice: any split τ_L + τ_R = τ_hyp is the same physical
motor with λ_c shifted by the difference, and only the sum τ_L + τ_R is the motor's torque
(:func:`naodyn.studies.balance.motor_torques` sums them too).

**Equalities** (18 + 12 + 1 = 31 rows):

* floating-base dynamics, M(q) a + h(q, v) = Sᵀ T τ_m + λ_c eᵀ + Σ J_sᵀ f_s (``pin.computeAllTerms``: M, h; J_s the
  LOCAL sole Jacobians), the rows of the sole wrenches not in contact included (their f is zero);
* rigid contact of each sole s in contact, J_s a + J̇_s v = −K_p log₆(M_s,ref⁻¹ M_s) − K_d v_s: the Baumgarte
  target of the plant (:data:`naodyn.sim.floating_base.BAUMGARTE`), with J̇_s v the LOCAL *spatial* frame
  acceleration at a = 0 (``getFrameAcceleration``; it matches ``pin.constraintDynamics`` to 1e-11, the classical
  acceleration misses by 3e-2 m/s²); for a sole not in contact the six rows read f_s = 0;
* the coupling, e·a = −e·v/dt − e·q/dt²: the plant's deadbeat correction, so the plant's λ_c and a are the QP's.

**Inequalities.** Box: |τ_m,i| ≤ the motor's effort limit (docs/sources.md#S-1), f_z ≥ 0 (unilateral). Rows, per
sole in contact: friction pyramid |f_x|, |f_y| ≤ μ' f_z with μ' = (1 − ε) μ/√2, μ = 0.7 (S-11) — the pyramid
*inscribed* in the friction cone ‖f_t‖ ≤ μ f_z; CoP inside the sole rectangle (x_lo, x_hi, y_lo, y_hi) of
:func:`naodyn.sim.contact.sole_rectangle` shrunk by :data:`COP_MARGIN`, x_lo f_z ≤ −n_y ≤ x_hi f_z,
y_lo f_z ≤ n_x ≤ y_hi f_z (the rectangle is not centred on the sole origin: 110 mm ahead, 47 mm behind). ε and the
margin keep the solver's tolerance on the admissible side of :func:`naodyn.sim.contact.admissibility`.

**Cost** ½ Σ_i w_i ‖J_i a + J̇_i v − a*_i‖² + ½ w_τ ‖τ_m‖² (+ double support: ½ w_f ‖W f‖²), task-space PD targets
a* = a_ref + K_p e + K_d ė (:class:`Gains`, :class:`Weights`):

* CoM, world: J_com, J̇_com v = ``data.acom`` at a = 0, e = c_ref − c;
* swing-foot sole pose (single support only), LOCAL_WORLD_ALIGNED: linear part from the classical acceleration,
  e = (p_ref − p, log₃(R_ref Rᵀ)), the reference flat (R_ref = I) and translating (the pattern's free ankle minus
  FootHeight, chapter 4);
* torso orientation: the free-flyer's angular rows a[3:6] (torso frame), e = log₃(Rᵀ R_ref), R_ref = I (the
  references keep the pelvis upright);
* posture: the 12 leg joints to their references (NAOqi order), low weight;
* internal force (double support): with W_s the wrench of sole s about the centre of its rectangle, moments divided
  by :data:`WRENCH_LENGTH` (W_s w = (f, (n − c_s × f)/ℓ)), Q = blockdiag(W_Rᵀ W_R, W_Lᵀ W_L) and G (6 × 12) the map
  of the two wrenches to their total (world, :meth:`pin.SE3.toDualActionMatrix`), the term
  ½ w_f fᵀ Q_int f, Q_int = Q − Gᵀ(G Q⁻¹ Gᵀ)⁻¹ G = fᵀ Q f − min {f'ᵀ Q f' : G f' = G f} ≥ 0: zero exactly at the
  Q-least-norm split of whatever total the motion needs, so it chooses the split (no internal squeeze between the
  feet, each CoP as central as the total allows) without pulling on the total wrench, hence on the motion;
* τ_m regularisation (tiny).

The CoM reference is the CoM of the *reference configuration* (the joint references with the support sole at the
pattern's support ankle, :func:`task_references`), not the preview plan's LIPM CoM: it uses the whole robot's
masses and is exactly the CoM of the posture the other tasks ask for, so the tasks agree when the walk is tracked.

ProxQP's dense solver (one object for the whole run, :meth:`update` every step, warm-started from the previous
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

from naodyn import models, validation
from naodyn.errors import InfeasibleControl
from naodyn.gait import References
from naodyn.models import nao_h25
from naodyn.sim import contact
from naodyn.sim.floating_base import BAUMGARTE, WholeBody

#: The whole-body controller names (:func:`naodyn.sim.wholebody.simulate`).
CONTROLLERS = ("qp",)

#: The 11 motors, NAOqi order: the leg joints with the two hip yaw-pitch joints as one motor (LHipYawPitch's name).
MOTORS = tuple(name for name in nao_h25.LEG_JOINTS if name != "RHipYawPitch")

#: Their effort limits (N·m, docs/sources.md#S-1).
MOTOR_LIMITS = np.array([nao_h25.JOINT_BY_NAME[name].effort for name in MOTORS])

#: Distance (m) by which the CoP constraint keeps inside the sole rectangle, and the relative margin ε of the
#: friction pyramid: the solver's tolerance stays on the admissible side.
COP_MARGIN = 5e-4
FRICTION_MARGIN = 1e-3

#: Length (m) that scales a wrench's moment to a force in the internal-force term.
WRENCH_LENGTH = 0.05

#: Constraint families, as :class:`naodyn.errors.InfeasibleControl` names them.
FAMILIES = ("torque-limit", "unilateral-contact", "friction", "centre-of-pressure")

_NA, _NF, _NM = 18, 12, len(MOTORS)  # a, f (two soles), τ_m; λ_c last
_N = _NA + _NF + _NM + 1
_NEQ, _NIN = _NA + _NF + 1, 16
_SF, _ST, _SL = slice(_NA, _NA + _NF), slice(_NA + _NF, _NA + _NF + _NM), _N - 1


@dataclass(frozen=True)
class Gains:
    """Task-space PD gains (K_p 1/s², K_d 1/s) of the CoM, swing foot, torso and posture tasks: each critically
    damped (K_d = 2√K_p), ω = 20 rad/s for the tasks, 10 rad/s for the posture."""

    com: tuple[float, float] = (400.0, 40.0)
    foot: tuple[float, float] = (400.0, 40.0)
    torso: tuple[float, float] = (400.0, 40.0)
    posture: tuple[float, float] = (100.0, 20.0)


@dataclass(frozen=True)
class Weights:
    """Cost weights (dimensionless multipliers of the squared errors in m/s², rad/s², N, N·m)."""

    com: float = 100.0
    foot: float = 100.0
    torso: float = 10.0
    posture: float = 1.0
    torque: float = 1e-6
    wrench: float = 1e-4


@dataclass(frozen=True)
class TaskReferences:
    """What the QP tracks, one row per sample: ``com`` (N, 3, 3) CoM position, velocity, acceleration (m, m/s, m/s²,
    world); ``foot`` (N, 3, 3) the free sole's position, velocity and acceleration (world, flat foot); ``free``
    (N,) the free foot's side; ``legs`` (N, 3, 12) the leg joint references (rad, rad/s, rad/s², NAOqi order)."""

    com: NDArray[np.float64]
    foot: NDArray[np.float64]
    free: NDArray[np.str_]
    legs: NDArray[np.float64]


def task_references(references: References) -> TaskReferences:
    """The tasks' references of a walk (module docstring). CoM: the CoM of the reference configuration
    (:meth:`WholeBody.configuration` of the NAOqi leg references with the support sole at the pattern's support
    ankle minus FootHeight), its velocity and acceleration by central differences (``np.gradient``, O(dt²))."""
    body = WholeBody()
    m, d = body.model, body.data
    qr, vr, ar = (
        models.to_naoqi_array(x, references.support) for x in (references.q_ref, references.v_ref, references.a_ref)
    )
    t = np.asarray(references.t, dtype=float)
    support = np.asarray(references.support).astype(str)
    ankle = np.asarray(references.support_ankle, dtype=float)
    below = np.array([0.0, 0.0, nao_h25.FOOT_HEIGHT])
    com = np.empty((len(t), 3))
    for k in range(len(t)):
        q = body.configuration(qr[k], support[k], pin.SE3(np.eye(3), ankle[k] - below))
        com[k] = pin.centerOfMass(m, d, q)
    dcom = np.gradient(com, t, axis=0)
    foot = np.asarray(references.foot, dtype=float) - below
    return TaskReferences(
        com=np.stack([com, dcom, np.gradient(dcom, t, axis=0)], axis=1),
        foot=np.stack([foot, np.asarray(references.foot_velocity), np.asarray(references.foot_acceleration)], axis=1),
        free=np.array([validation.other_side(s) for s in support]),
        legs=np.stack([qr, vr, ar], axis=1),
    )


@dataclass
class Solution:
    """One control step: ``a`` (18), ``wrench`` (2, 6) right and left sole wrenches (zero off the ground),
    ``motor`` (11) motor torques (N·m, :data:`MOTORS`), ``tau`` (12) the joint torques T τ_m (NAOqi order),
    ``coupling`` λ_c (N·m), ``iterations`` and ``solve_time`` (s, ProxQP's own timing)."""

    a: NDArray[np.float64]
    wrench: NDArray[np.float64]
    motor: NDArray[np.float64]
    tau: NDArray[np.float64]
    coupling: float
    iterations: int
    solve_time: float


@dataclass
class Statistics:
    """Per-step timings of a run (s): ``build`` (Pinocchio terms and the QP matrices) and ``solve`` (ProxQP's
    own timing), ProxQP's ``iterations``, and ``plant_mismatch``: the largest |a_plant − a_QP| of the closed loops
    (:func:`naodyn.sim.wholebody.simulate`)."""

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
        gains: Gains = Gains(),
        weights: Weights = Weights(),
        coupled: bool = True,
        eps: float = 1e-9,
        baumgarte: tuple[float, float] = BAUMGARTE,
    ):
        self.gains, self.weights = gains, weights
        self.body = WholeBody(coupled)
        self.coupled = coupled
        self.model, self.data = self.body.model, self.body.data
        self.baumgarte = baumgarte
        self.eps = validation.real("eps", eps, low=0.0, low_open=True)
        body = self.body
        self.leg_v, self.e = body.leg_v, body.coupling_row
        self._hyp_q = body._hyp_q
        self.sole_id = [body.sole_id[s] for s in validation.SUPPORTS]
        # T: motor torques → joint torques (12 × 11), the hip yaw-pitch motor half/half
        self.motor_map = np.zeros((12, _NM))
        for j, name in enumerate(nao_h25.LEG_JOINTS):
            motor = "LHipYawPitch" if name == "RHipYawPitch" else name
            self.motor_map[j, MOTORS.index(motor)] = 0.5 if "HipYawPitch" in name else 1.0
        self._st = np.zeros((_NA, _NM))  # Sᵀ T
        self._st[self.leg_v] = self.motor_map
        self._posture = np.zeros((12, _NA))  # the leg joints' rows of a
        self._posture[np.arange(12), self.leg_v] = 1.0
        centre = [self._wrench_about_centre(s) for s in validation.SUPPORTS]
        self._wrench_metric = np.zeros((_NF, _NF))  # Q = blockdiag(W_Rᵀ W_R, W_Lᵀ W_L)
        self._wrench_metric[:6, :6], self._wrench_metric[6:, 6:] = (c.T @ c for c in centre)
        self._wrench_inverse = np.linalg.inv(self._wrench_metric)
        self._inequalities = [self._contact_rows(s) for s in validation.SUPPORTS]
        self._l_box = np.full(_N, -np.inf)
        self._u_box = np.full(_N, np.inf)
        self._l_box[_ST], self._u_box[_ST] = -MOTOR_LIMITS, MOTOR_LIMITS
        self._qp = self._new_qp()
        self._initialised = False
        self.stats = Statistics()

    def _new_qp(self) -> proxqp.dense.QP:
        qp = proxqp.dense.QP(_N, _NEQ, _NIN, box_constraints=True)
        qp.settings.eps_abs = self.eps
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = 1000
        qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        qp.settings.compute_timings = True
        return qp

    @staticmethod
    def _wrench_about_centre(side: str) -> NDArray[np.float64]:
        """W (6 × 6): the wrench (f, n) → (f, (n − c × f)/ℓ), c the centre of the sole rectangle, ℓ =
        :data:`WRENCH_LENGTH`."""
        x_lo, x_hi, y_lo, y_hi = contact.sole_rectangle(side)
        c = np.array([(x_lo + x_hi) / 2, (y_lo + y_hi) / 2, 0.0])
        w = np.eye(6)
        w[3:, :3] = -pin.skew(c)
        w[3:] /= WRENCH_LENGTH
        return w

    @staticmethod
    def _contact_rows(side: str) -> NDArray[np.float64]:
        """The 8 rows C_s w ≤ 0 of one sole's wrench w = (f, n): friction pyramid (4), CoP in the shrunk
        rectangle (4)."""
        mu = (1.0 - FRICTION_MARGIN) * nao_h25.SOLE_FRICTION / np.sqrt(2.0)
        x_lo, x_hi, y_lo, y_hi = contact.sole_rectangle(side)
        x_lo, x_hi, y_lo, y_hi = x_lo + COP_MARGIN, x_hi - COP_MARGIN, y_lo + COP_MARGIN, y_hi - COP_MARGIN
        rows = np.zeros((8, 6))
        rows[0, [0, 2]] = 1.0, -mu  # f_x ≤ μ' f_z
        rows[1, [0, 2]] = -1.0, -mu  # −f_x ≤ μ' f_z
        rows[2, [1, 2]] = 1.0, -mu
        rows[3, [1, 2]] = -1.0, -mu
        rows[4, [4, 2]] = -1.0, -x_hi  # −n_y ≤ x_hi f_z
        rows[5, [4, 2]] = 1.0, x_lo  # x_lo f_z ≤ −n_y
        rows[6, [3, 2]] = 1.0, -y_hi  # n_x ≤ y_hi f_z
        rows[7, [3, 2]] = -1.0, y_lo  # y_lo f_z ≤ n_x
        return rows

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
        target."""
        start = time.perf_counter()
        h, g, a_eq, b_eq, c_in, u_in, l_box, u_box = self._build(q, v, placements, refs, k, dt)
        self.stats.build.append(time.perf_counter() - start)
        qp = self._qp
        if self._initialised:
            qp.update(H=h, g=g, A=a_eq, b=b_eq, C=c_in, u=u_in, l_box=l_box, u_box=u_box)
        else:
            l_in = np.full(_NIN, -np.inf)
            qp.init(h, g, a_eq, b_eq, c_in, l_in, u_in, l_box, u_box)
            self._initialised = True
        qp.solve()
        info = qp.results.info
        self.stats.solve.append(info.solve_time * 1e-6)
        self.stats.iterations.append(int(info.iter))
        if info.status != proxqp.QPSolverOutput.PROXQP_SOLVED:
            self._initialised = False  # the next solve starts afresh
            raise InfeasibleControl(t, str(info.status).split(".")[-1], self._culprit(h, g, a_eq, b_eq, c_in, u_in))
        x = qp.results.x
        motor = x[_ST].copy()
        return Solution(
            a=x[:_NA].copy(),
            wrench=x[_SF].reshape(2, 6).copy(),
            motor=motor,
            tau=self.motor_map @ motor,
            coupling=float(x[_SL]),
            iterations=int(info.iter),
            solve_time=info.solve_time * 1e-6,
        )

    def _culprit(
        self,
        h: NDArray[np.float64],
        g: NDArray[np.float64],
        a_eq: NDArray[np.float64],
        b_eq: NDArray[np.float64],
        c_in: NDArray[np.float64],
        u_in: NDArray[np.float64],
    ) -> str | None:
        """The first constraint family of :data:`FAMILIES` whose removal makes the QP solvable (None if none
        does alone)."""
        rows = np.arange(_NIN) % 8
        for family in FAMILIES:
            l_box, u_box, u = self._l_box.copy(), self._u_box.copy(), u_in.copy()
            if family == "torque-limit":
                l_box[_ST], u_box[_ST] = -np.inf, np.inf
            elif family == "unilateral-contact":
                l_box[[_NA + 2, _NA + 8]] = -np.inf
            elif family == "friction":
                u[rows < 4] = np.inf
            else:
                u[rows >= 4] = np.inf
            qp = self._new_qp()
            qp.settings.initial_guess = proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS
            qp.init(h, g, a_eq, b_eq, c_in, np.full(_NIN, -np.inf), u, l_box, u_box)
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
    ) -> tuple[NDArray[np.float64], ...]:
        """H, g, A, b, C, u, l_box, u_box of the step (module docstring)."""
        m, d, gains, w = self.model, self.data, self.gains, self.weights
        pin.computeAllTerms(m, d, q, v)  # M, h = nle, joint Jacobians, CoM and its Jacobian
        mass_matrix, nle, jcom = d.M, d.nle, d.Jcom
        pin.forwardKinematics(m, d, q, v, np.zeros(_NA))  # frame accelerations at a = 0: the drifts J̇v
        pin.updateFramePlacements(m, d)
        pin.centerOfMass(m, d, q, v, np.zeros(_NA))
        acom_drift, com, vcom = d.acom[0].copy(), d.com[0].copy(), d.vcom[0].copy()

        a_eq = np.zeros((_NEQ, _N))
        b_eq = np.zeros(_NEQ)
        a_eq[:_NA, :_NA] = mass_matrix
        a_eq[:_NA, _ST] = -self._st
        a_eq[:_NA, _SL] = -self.e
        b_eq[:_NA] = -nle
        c_in = np.zeros((_NIN, _N))
        u_in = np.full(_NIN, np.inf)
        l_box, u_box = self._l_box.copy(), self._u_box.copy()
        kp_c, kd_c = self.baumgarte
        task_rows: list[NDArray[np.float64]] = []
        task_targets: list[NDArray[np.float64]] = []
        task_weights: list[float] = []
        for i, side in enumerate(validation.SUPPORTS):
            fid = self.sole_id[i]
            cols = slice(_NA + 6 * i, _NA + 6 * i + 6)
            rows = slice(_NA + 6 * i, _NA + 6 * i + 6)
            if side in placements:
                jac = pin.getFrameJacobian(m, d, fid, pin.LOCAL)
                a_eq[:_NA, cols] = -jac.T
                a_eq[rows, :_NA] = jac
                drift = pin.getFrameAcceleration(m, d, fid, pin.LOCAL).vector
                vel = pin.getFrameVelocity(m, d, fid, pin.LOCAL).vector
                err = pin.log6(placements[side].actInv(d.oMf[fid])).vector
                b_eq[rows] = -kp_c * err - kd_c * vel - drift
                c_in[8 * i : 8 * i + 8, cols] = self._inequalities[i]
                u_in[8 * i : 8 * i + 8] = 0.0
                l_box[_NA + 6 * i + 2] = 0.0
            else:
                a_eq[rows, cols] = np.eye(6)  # f_s = 0
                if refs.free[k] == side:
                    task_rows.append(pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED))
                    kp, kd = gains.foot
                    p_ref, dp_ref, ddp_ref = refs.foot[k]
                    placement = d.oMf[fid]
                    vel = pin.getFrameVelocity(m, d, fid, pin.LOCAL_WORLD_ALIGNED).vector
                    drift = pin.getFrameClassicalAcceleration(m, d, fid, pin.LOCAL_WORLD_ALIGNED).vector
                    lin = ddp_ref + kp * (p_ref - placement.translation) + kd * (dp_ref - vel[:3])
                    ang = kp * pin.log3(placement.rotation.T).reshape(3) - kd * vel[3:]
                    task_targets.append(np.r_[lin, ang] - drift)
                    task_weights.append(w.foot)
        row = _NA + _NF
        if self.coupled:
            a_eq[row, :_NA] = self.e
            b_eq[row] = -(self.e @ v) / dt - (q[self._hyp_q[0]] - q[self._hyp_q[1]]) / dt**2
        else:
            a_eq[row, _SL] = 1.0  # λ_c = 0

        # torso orientation: the free-flyer's angular rows, R_ref = I, ω_ref = 0
        kp, kd = gains.torso
        rot = pin.Quaternion(q[3:7]).normalized().matrix()
        basis = np.zeros((3, _NA))
        basis[:, 3:6] = np.eye(3)
        task_rows.append(basis)
        task_targets.append(kp * pin.log3(rot.T).reshape(3) - kd * v[3:6])
        task_weights.append(w.torso)
        kp, kd = gains.com
        c_ref, dc_ref, ddc_ref = refs.com[k]
        task_rows.append(jcom)
        task_targets.append(ddc_ref + kp * (c_ref - com) + kd * (dc_ref - vcom) - acom_drift)
        task_weights.append(w.com)
        kp, kd = gains.posture
        q_ref, v_ref, a_ref = refs.legs[k]
        task_rows.append(self._posture)
        task_targets.append(a_ref + kp * (q_ref - q[self.body.leg_q]) + kd * (v_ref - v[self.leg_v]))
        task_weights.append(w.posture)

        scale = np.concatenate([np.full(len(r), np.sqrt(wt)) for r, wt in zip(task_rows, task_weights)])
        jac_all = np.vstack(task_rows) * scale[:, None]
        target = np.concatenate(task_targets) * scale
        h = np.zeros((_N, _N))
        g = np.zeros(_N)
        h[:_NA, :_NA] = jac_all.T @ jac_all
        g[:_NA] = -jac_all.T @ target
        h[_ST, _ST] = w.torque * np.eye(_NM)
        if len(placements) == 2:
            # G: (f_R, f_L) → total wrench (world, about the origin); Q_int = Q − Gᵀ(G Q⁻¹ Gᵀ)⁻¹G
            total = np.hstack([d.oMf[fid].toDualActionMatrix() for fid in self.sole_id])
            schur = total @ self._wrench_inverse @ total.T
            h[_SF, _SF] = w.wrench * (self._wrench_metric - total.T @ np.linalg.solve(schur, total))
        return h, g, a_eq, b_eq, c_in, u_in, l_box, u_box
