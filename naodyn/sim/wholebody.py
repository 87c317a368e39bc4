"""The whole NAO H25 on its feet: floating base, rigid sole contacts, and whether the contacts are admissible.

**Model.** ``naodyn.load("nao-h25", coupled=False)``: the free-flyer torso with all bodies (head and arms fixed at
:data:`naodyn.models.nao_h25.ARM_HEAD_POSTURE`), nq = 19, nv = 18. Pinocchio 4.1's ``constraintDynamics`` refuses mimic
joints (checked: "This algorithm does not support Joint Mimic type"), so the single hip yaw-pitch motor (nao-facts
§3.4) is honoured as one more holonomic joint constraint, e·q = q_LHipYawPitch − q_RHipYawPitch = 0, solved with
the contacts:

* the contact dynamics is Pinocchio's: ``pin.constraintDynamics`` with one ``CONTACT_6D`` ``RigidConstraintModel``
  per sole on the ground (LOCAL frame of ``l_sole``/``r_sole``, 45.19 mm below the ankle, nao-facts §1), exact KKT
  (``ProximalSettings`` with μ = 0), Baumgarte stabilisation of the sole placement;
* for fixed (q, v) the KKT solution (a, λ) is affine in τ, so the coupling force λ_c (a torque +λ_c on
  LHipYawPitch, −λ_c on RHipYawPitch) follows from two calls: a(τ + λ_c e) = a(τ) + λ_c (a(τ + e) − a(τ)), with λ_c
  chosen so that e·a = −e·v/dt − e·q/dt². With semi-implicit Euler this makes e·v⁺ = −e·q/dt and e·q⁺ = 0 up to
  round-off at every step (a deadbeat correction, no tuning).

**Contacts.** Single support: the support sole is in a 6D contact. Double support (the reference free foot on the
ground and at rest: the pattern's double-support phases and the instant of each support switch): both soles.
A contact's reference placement is the sole's placement when the contact is made (the foot lands where it lands).

**Admissibility** (each sample, each sole in contact; the contact itself is bilateral, so the robot never tips in
the simulation — the check says where a real NAO would): normal force f_z > 0; centre of pressure
(x, y) = (−n_y/f_z, n_x/f_z) in the sole frame inside the sole rectangle (:func:`naodyn.sim.chain.sole_margin`,
nao-facts §5.2); tangential force ‖(f_x, f_y)‖ ≤ μ·f_z with μ = 0.7 (S11, :data:`naodyn.models.nao_h25.SOLE_FRICTION`).
The yaw moment (torsional friction) is not checked. In double support the load split between the rigid
contacts is the controller's internal force, so the checks apply to the total reaction there (ZMP in the convex
hull of both soles). The first failure names time, foot, condition and amount.

**Closed loop.** The joint torques come from naodyn's controllers (:func:`naodyn.sim.chain.controller_factory`) exactly
as on the chain: each sample's state is mapped to the thesis vector θ of that sample's support chain
(:func:`naodyn.joint_map`, θ = sign·q_NAOqi), the controller built on the ``nao-h25-legs`` chain of that side
gives τ_θ, mapped back, τ_NAOqi = sign·τ_θ. The integrator is the ``implicit-pd`` step of :mod:`naodyn.sim.chain`
(semi-implicit Euler with the controller's D = ∂τ/∂a as joint armature, which ``constraintDynamics`` honours), so
the thesis' stiff gains are stable at 1 ms. The controller's error integral restarts at every support switch.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from naodyn import models, validation
from naodyn.errors import OutOfRange, SimulationDiverged
from naodyn.gait.cycloid import References
from naodyn.models import nao_h25
from naodyn.sim import chain as sim

#: The sole frames of ``nao-h25`` by side.
SOLES = {"right": "r_sole", "left": "l_sole"}

#: Baumgarte gains of the sole contacts (1/s², 1/s): a critically damped placement error, ω = 100 rad/s.
BAUMGARTE = (1e4, 2e2)

#: Admissibility conditions, in the order they are checked.
CONDITIONS = ("normal force", "centre of pressure", "friction")

_PROXIMAL = pin.ProximalSettings(1e-12, 1e-12, 0.0, 1)


@dataclass(frozen=True)
class Failure:
    """The first inadmissible contact of a run: time (s), sample, step, foot, condition (one of
    :data:`CONDITIONS`) and by how much — ``excess`` in N for the normal force (−f_z), in m for the centre of
    pressure (distance outside the sole), in N for friction (‖f_t‖ − μ f_z); ``value`` is f_z (N), the CoP margin
    (m) or ‖f_t‖/f_z."""

    time: float
    sample: int
    step: int
    foot: str
    condition: str
    value: float
    excess: float

    def __str__(self) -> str:
        unit = {"normal force": "N", "centre of pressure": "m", "friction": "N"}[self.condition]
        return (
            f"t = {self.time:.3f} s (step {self.step}), {self.foot} foot: {self.condition} inadmissible "
            f"by {self.excess:.4g} {unit} (value {self.value:.4g})"
        )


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
        self.leg_q = np.array([m.joints[m.getJointId(n)].idx_q for n in nao_h25.LEG_JOINTS])
        self.leg_v = np.array([m.joints[m.getJointId(n)].idx_v for n in nao_h25.LEG_JOINTS])
        hyp = [m.joints[m.getJointId(name)] for name in ("LHipYawPitch", "RHipYawPitch")]
        self.coupling_row = np.zeros(m.nv)  # e: e·v = v_LHipYawPitch − v_RHipYawPitch
        self.coupling_row[hyp[0].idx_v], self.coupling_row[hyp[1].idx_v] = 1.0, -1.0
        self._hyp_q = (hyp[0].idx_q, hyp[1].idx_q)
        self.sole_id = {side: m.getFrameId(name) for side, name in SOLES.items()}
        self._bp = pin.BaumgarteCorrectorParameters(*baumgarte)
        self.sides: tuple[str, ...] = ()
        self._cmodels: list[pin.RigidConstraintModel] = []
        self._cdatas: list = []

    # -- configuration -------------------------------------------------------------------------------------

    def configuration(self, legs: np.ndarray, side: str, sole: pin.SE3) -> np.ndarray:
        """q (19) with the 12 leg angles ``legs`` (NAOqi order :data:`naodyn.models.nao_h25.LEG_JOINTS`, rad) and the
        free-flyer placed so that the ``side`` sole frame is at the world placement ``sole``."""
        m, d = self.model, self.data
        q = pin.neutral(m)
        q[self.leg_q] = validation.vector("leg angles", legs, 12)
        pin.framesForwardKinematics(m, d, q)
        base = sole * d.oMf[self.sole_id[side]].inverse()  # oMf = oMtorso · torsoMsole with oMtorso = identity
        q[:7] = pin.SE3ToXYZQUAT(base)
        return q

    def velocity(self, q: np.ndarray, legs: np.ndarray, side: str) -> np.ndarray:
        """v (18) with leg velocities ``legs`` (NAOqi order, rad/s) and the base twist that keeps the ``side``
        sole at rest: J_base·v_base = −J_legs·v_legs (LOCAL sole Jacobian, 6 × 6 solve)."""
        m, d = self.model, self.data
        v = np.zeros(m.nv)
        v[self.leg_v] = validation.vector("leg velocities", legs, 12)
        j = pin.computeFrameJacobian(m, d, q, self.sole_id[side], pin.LOCAL)
        v[:6] = np.linalg.solve(j[:, :6], -j[:, 6:] @ v[6:])
        return v

    def sole_placement(self, q: np.ndarray, side: str) -> pin.SE3:
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.sole_id[side]].copy()

    # -- contacts and dynamics -----------------------------------------------------------------------------

    def set_contacts(self, q: np.ndarray, sides: tuple[str, ...]) -> None:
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

    def _solve(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a = pin.constraintDynamics(self.model, self.data, q, v, tau, self._cmodels, self._cdatas, _PROXIMAL)
        forces = np.array([cd.contact_force.vector for cd in self._cdatas]).reshape(-1)
        return a.copy(), forces

    def dynamics(
        self, q: np.ndarray, v: np.ndarray, tau_legs: np.ndarray, dt: float = 1e-3
    ) -> tuple[np.ndarray, np.ndarray, float]:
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

    def standing_torques(self, q: np.ndarray, sides: tuple[str, ...]) -> np.ndarray:
        """Leg torques (NAOqi order, N·m) that hold the robot still at q on the soles ``sides``: the base rows of
        g(q) = Jᵀf + Sᵀτ fix the contact wrenches f (least norm in double support), the joint rows give
        τ = g_legs − J_legsᵀ f (g from ``pin.computeGeneralizedGravity``, LOCAL sole Jacobians)."""
        m, d = self.model, self.data
        g = pin.computeGeneralizedGravity(m, d, q)
        j = np.vstack([pin.computeFrameJacobian(m, d, q, self.sole_id[s], pin.LOCAL) for s in sides])
        f = np.linalg.lstsq(j[:, :6].T, g[:6], rcond=None)[0]
        return g[self.leg_v] - j[:, self.leg_v].T @ f


# ----------------------------------------------------------------------------------------------------------------
# Wrench analysis
# ----------------------------------------------------------------------------------------------------------------


def centre_of_pressure(wrench: np.ndarray) -> np.ndarray:
    """CoP (x, y) in the sole frame (m) of sole wrenches (..., 6) about the sole origin: (−n_y/f_z, n_x/f_z);
    NaN where f_z ≤ 0."""
    fz = wrench[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.where(fz > 0, -wrench[..., 4] / fz, np.nan)
        y = np.where(fz > 0, wrench[..., 3] / fz, np.nan)
    return np.stack([x, y], axis=-1)


def world_wrench(wrench: np.ndarray, placement: np.ndarray) -> np.ndarray:
    """Sole wrenches (..., 6) in the sole frame → world axes, moment about the world origin (placement (..., 4, 4))."""
    r, p = placement[..., :3, :3], placement[..., :3, 3]
    f = np.einsum("...ij,...j->...i", r, wrench[..., :3])
    n = np.einsum("...ij,...j->...i", r, wrench[..., 3:]) + np.cross(p, f)
    return np.concatenate([f, n], axis=-1)


def zmp_on_plane(wrench: np.ndarray, height: float | np.ndarray) -> np.ndarray:
    """ZMP (x, y, z) on the horizontal plane z = height of world wrenches (..., 6) about the origin: the point p
    with zero horizontal moment, p_x = (h f_x − n_y)/f_z, p_y = (n_x + h f_y)/f_z (NaN where f_z ≤ 0)."""
    f, n = wrench[..., :3], wrench[..., 3:]
    h = np.broadcast_to(height, f.shape[:-1])
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.where(f[..., 2] > 0, (h * f[..., 0] - n[..., 1]) / f[..., 2], np.nan)
        y = np.where(f[..., 2] > 0, (n[..., 0] + h * f[..., 1]) / f[..., 2], np.nan)
    return np.stack([x, y, h + 0 * x], axis=-1)


def sole_corners(side: str, placement: np.ndarray) -> np.ndarray:
    """The four corners (4, 2) of the sole rectangle (nao-facts §5.2) of a sole frame placed at ``placement``
    (4 × 4), projected on the ground (m)."""
    inner, outer = nao_h25.SOLE_INNER, nao_h25.SOLE_OUTER
    y_lo, y_hi = (-outer, inner) if side == "right" else (-inner, outer)
    local = np.array(
        [[nao_h25.SOLE_FRONT, y_lo], [nao_h25.SOLE_FRONT, y_hi], [-nao_h25.SOLE_BACK, y_hi], [-nao_h25.SOLE_BACK, y_lo]]
    )
    pts = np.c_[local, np.zeros(4), np.ones(4)] @ placement.T
    return pts[:, :2]


def polygon_margin(points: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Signed distance (m) of points (N, 2) to the convex hull of ``vertices`` (M, 2): > 0 inside (distance to the
    nearest edge), < 0 outside (minus the distance to the hull); NaN for NaN points."""
    from scipy.spatial import ConvexHull

    hull = vertices[ConvexHull(vertices).vertices]  # counter-clockwise
    a, b = hull, np.roll(hull, -1, axis=0)
    edge = b - a
    length = np.linalg.norm(edge, axis=1)
    normal = np.c_[-edge[:, 1], edge[:, 0]] / length[:, None]  # inward for a counter-clockwise hull
    rel = points[:, None, :] - a[None]
    signed = np.einsum("nmk,mk->nm", rel, normal)
    u = np.clip(np.einsum("nmk,mk->nm", rel, edge) / length**2, 0.0, 1.0)
    dist = np.linalg.norm(rel - u[..., None] * edge[None], axis=2).min(axis=1)
    inside = np.all(signed >= 0, axis=1)
    return np.where(np.isnan(points[:, 0]), np.nan, np.where(inside, signed.min(axis=1), -dist))


# ----------------------------------------------------------------------------------------------------------------
# The closed-loop walk
# ----------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class WholeBodyResult:
    """A whole-body walk, one row per sample (world frame of the references; soles order right, left).

    ``q`` (N, 19), ``v``/``a`` (N, 18): Pinocchio state of ``nao-h25`` (uncoupled); ``legs``, ``legs_ref``,
    ``tau`` (N, 12): leg angles, their references (rad) and torques (N·m), NAOqi order ``joint_names``;
    ``coupling_torque`` (N,): λ_c (N·m); ``contact`` (N, 2) bool: sole in contact; ``wrench`` (N, 2, 6): ground
    wrench on each sole, sole frame, about its origin (zero when not in contact); ``sole`` (N, 2, 4, 4): sole
    placements; ``cop`` (N, 2, 2): CoP in each sole frame (m); ``cop_margin`` (N, 2): its margin to the sole
    rectangle (m, > 0 inside); ``friction_ratio`` (N, 2): ‖f_t‖/f_z; ``zmp`` (N, 3): ZMP of the total ground
    reaction on the ground plane; ``zmp_margin`` (N,): its margin to the support polygon (the support sole, or the
    convex hull of both soles in double support); ``admissible`` (N,): every contact admissible; ``failure``: the
    first inadmissible contact, or None.
    """

    t: np.ndarray
    step: np.ndarray
    support: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    legs: np.ndarray
    legs_ref: np.ndarray
    tau: np.ndarray
    coupling_torque: np.ndarray
    contact: np.ndarray
    wrench: np.ndarray
    sole: np.ndarray
    cop: np.ndarray
    cop_margin: np.ndarray
    friction_ratio: np.ndarray
    zmp: np.ndarray
    zmp_margin: np.ndarray
    admissible: np.ndarray
    failure: Failure | None
    mass: float
    joint_names: tuple[str, ...] = nao_h25.LEG_JOINTS
    model: str = "nao-h25"

    @property
    def error(self) -> np.ndarray:
        """Leg tracking error q_ref − q (rad), NAOqi order."""
        return self.legs_ref - self.legs

    @property
    def hip_yaw_pitch_defect(self) -> np.ndarray:
        """q_LHipYawPitch − q_RHipYawPitch (rad): zero for the coupled robot."""
        n = self.joint_names
        return self.legs[:, n.index("LHipYawPitch")] - self.legs[:, n.index("RHipYawPitch")]


def naoqi_references(refs: References) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The references' (q, v, a) in NAOqi order (rad, rad/s, rad/s²): each row's θ through its support's map."""
    q, v, a = (models.to_naoqi_array(x, refs.support) for x in (refs.q_ref, refs.v_ref, refs.a_ref))
    return q, v, a


def double_support(refs: References) -> np.ndarray:
    """Rows where the reference free foot is on the ground and at rest (both soles in contact)."""
    return (np.asarray(refs.foot)[:, 2] <= 1e-12) & (np.abs(np.asarray(refs.foot_velocity)).max(axis=1) <= 1e-12)


def simulate(
    references: References,
    controller: str | sim.ControllerFactory = "pid",
    coupled: bool = True,
    max_velocity: float = 1000.0,
    progress: Callable[[int, int], None] | None = None,
) -> WholeBodyResult:
    """Track ``references`` (:func:`naodyn.gait.cycloid.references` or :func:`naodyn.gait.preview.references`) with the whole
    NAO on its soles, ``controller`` a name of :data:`naodyn.control.joint_space.CONTROLLERS` or a factory chain model →
    controller (module docstring). ``progress(done, total)`` is called every 500 steps."""
    t = np.asarray(references.t, dtype=float)
    n = t.shape[0]
    if n < 2:
        raise OutOfRange("number of reference samples", n, ">= 2")
    dt = float(t[1] - t[0])
    factory = sim.controller_factory(controller) if isinstance(controller, str) else controller
    ctrls = {side: factory(models.load("nao-h25-legs", side).model) for side in validation.SUPPORTS}
    maps = {side: models.naoqi_columns(side) for side in validation.SUPPORTS}
    body = WholeBody(coupled)
    m = body.model
    qr, vr, _ = naoqi_references(references)
    support = np.asarray(references.support).astype(str)
    double = double_support(references)
    other = {"right": "left", "left": "right"}

    side0 = support[0]
    sole0 = pin.SE3(np.eye(3), np.asarray(references.support_ankle[0]) - [0.0, 0.0, nao_h25.FOOT_HEIGHT])
    q = body.configuration(qr[0], side0, sole0)
    v = body.velocity(q, vr[0], side0)
    out_q, out_v, out_a = np.empty((n, m.nq)), np.empty((n, m.nv)), np.empty((n, m.nv))
    out_tau, out_lam = np.empty((n, 12)), np.empty(n)
    wrench, sole, contact = np.zeros((n, 2, 6)), np.empty((n, 2, 4, 4)), np.zeros((n, 2), dtype=bool)
    order = ("right", "left")
    ids = [body.sole_id[s] for s in order]
    ctrl, cols, signs, step = None, None, None, None
    for k in range(n):
        if references.step[k] != step:
            step = references.step[k]
            ctrl = ctrls[support[k]]
            ctrl.reset()
            cols, signs = maps[support[k]]
            armature = np.zeros(m.nv)
            armature[body.leg_v[cols]] = ctrl.implicit_gain(dt)
            m.armature = armature
        sides = (support[k], other[support[k]]) if double[k] else (support[k],)
        body.set_contacts(q, sides)
        j = min(k + 1, n - 1)
        legs_q, legs_v = q[body.leg_q], v[body.leg_v]
        nxt = (qr[j][cols] * signs, vr[j][cols] * signs, np.zeros(12))
        tau_theta = ctrl.torque(t[k] + dt, (legs_q + dt * legs_v)[cols] * signs, legs_v[cols] * signs, nxt)
        tau = np.empty(12)
        tau[cols] = tau_theta * signs
        a, forces, lam = body.dynamics(q, v, tau, dt)
        tau = tau - m.armature[body.leg_v] * a[body.leg_v]
        out_q[k], out_v[k], out_a[k], out_tau[k], out_lam[k] = q, v, a, tau, lam
        for i, s in enumerate(order):
            sole[k, i] = (body.data.oMi[m.frames[ids[i]].parentJoint] * m.frames[ids[i]].placement).homogeneous
            if s in sides:
                contact[k, i] = True
                wrench[k, i] = forces[sides.index(s)]
        v = v + dt * a
        q = pin.integrate(m, q, dt * v)
        ctrl.advance(dt, q[body.leg_q][cols] * signs, nxt)
        if not v.dot(v) < max_velocity**2:
            i = int(np.argmax(np.abs(v)))
            raise SimulationDiverged(float(t[k] + dt), i + 1, "velocity (rad/s or m/s)", float(v[i]), max_velocity)
        if progress is not None and (k % 500 == 0 or k == n - 1):
            progress(k + 1, n)
    m.armature = np.zeros(m.nv)
    return _result(references, body, out_q, out_v, out_a, qr, out_tau, out_lam, contact, wrench, sole)


def _result(
    refs: References,
    body: WholeBody,
    q: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    legs_ref: np.ndarray,
    tau: np.ndarray,
    lam: np.ndarray,
    contact: np.ndarray,
    wrench: np.ndarray,
    sole: np.ndarray,
) -> WholeBodyResult:
    support = np.asarray(refs.support).astype(str)
    cop = centre_of_pressure(wrench)
    margin = np.full(contact.shape, np.nan)
    for i, side in enumerate(("right", "left")):
        margin[:, i] = np.where(contact[:, i], sim.sole_margin(side, cop[:, i, 0], cop[:, i, 1]), np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.hypot(wrench[..., 0], wrench[..., 1]) / wrench[..., 2]
    total = world_wrench(wrench, sole).sum(axis=1)
    ground = sole[:, 0, 2, 3] * contact[:, 0] + sole[:, 1, 2, 3] * contact[:, 1]
    ground = ground / contact.sum(axis=1)
    zmp = zmp_on_plane(total, ground)
    zmp_margin = np.empty(len(support))
    for k in range(len(support)):
        feet = [i for i in range(2) if contact[k, i]]
        corners = np.vstack([sole_corners(("right", "left")[i], sole[k, i]) for i in feet])
        zmp_margin[k] = polygon_margin(zmp[k : k + 1, :2], corners)[0]
    admissible, failure = _admissibility(refs, contact, wrench, margin, ratio, total, zmp_margin)
    return WholeBodyResult(
        t=np.asarray(refs.t, dtype=float).copy(),
        step=np.asarray(refs.step).copy(),
        support=support,
        q=q,
        v=v,
        a=a,
        legs=q[:, body.leg_q],
        legs_ref=legs_ref,
        tau=tau,
        coupling_torque=lam,
        contact=contact,
        wrench=wrench,
        sole=sole,
        cop=cop,
        cop_margin=margin,
        friction_ratio=np.where(contact, ratio, np.nan),
        zmp=zmp,
        zmp_margin=zmp_margin,
        admissible=admissible,
        failure=failure,
        mass=body.mass,
    )


def _admissibility(
    refs: References,
    contact: np.ndarray,
    wrench: np.ndarray,
    margin: np.ndarray,
    ratio: np.ndarray,
    total: np.ndarray,
    zmp_margin: np.ndarray,
) -> tuple[np.ndarray, Failure | None]:
    """Per-sample admissibility and the first failure (conditions checked in :data:`CONDITIONS` order).

    Single support: the support sole's wrench. Double support: with two rigid contacts the split of the load
    between the feet is set by the joint torques' internal force, not by the ground, so the conditions apply to the
    total reaction (world): Σf_z > 0, ZMP inside the convex hull of both soles, ‖Σf_t‖ ≤ μ Σf_z; the "foot" of a
    double-support failure is "both"."""
    mu = nao_h25.SOLE_FRICTION
    double = contact.all(axis=1)
    fz = np.where(double[:, None], total[:, None, 2], wrench[..., 2])
    tangential = np.where(
        double[:, None], np.hypot(total[:, 0], total[:, 1])[:, None], np.hypot(wrench[..., 0], wrench[..., 1])
    )
    margin = np.where(double[:, None], zmp_margin[:, None], margin)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = tangential / fz
    bad = {
        "normal force": contact & ~(fz > 0),
        "centre of pressure": contact & (fz > 0) & ~(margin >= 0),
        "friction": contact & (fz > 0) & ~(tangential <= mu * fz),
    }
    any_bad = np.zeros(contact.shape, dtype=bool)
    for b in bad.values():
        any_bad |= b
    admissible = ~any_bad.any(axis=1)
    if admissible.all():
        return admissible, None
    k = int(np.argmin(admissible))
    condition, i = next((c, int(np.flatnonzero(b[k])[0])) for c, b in bad.items() if b[k].any())
    value, excess = {
        "normal force": (fz[k, i], -fz[k, i]),
        "centre of pressure": (margin[k, i], -margin[k, i]),
        "friction": (ratio[k, i], tangential[k, i] - mu * fz[k, i]),
    }[condition]
    foot = "both" if double[k] else ("right", "left")[i]
    failure = Failure(float(refs.t[k]), k, int(refs.step[k]), foot, condition, float(value), float(excess))
    return admissible, failure
