"""One solve of the whole-body QP (:mod:`naodyn.control.whole_body`) per task, at a state with a known task error:
with only that task weighted (every other weight 0) the task is exactly achievable, so the QP's acceleration must
give the task its PD target a* = a_ref + K_p e + K_d ė (module docstring) — checked here from the solution's ``a``
by Pinocchio's forward kinematics at (q, v, a) (frame and CoM accelerations) and from the configuration itself (the
torso's quaternion), never from the QP's own matrices. Likewise the rigid-contact rows (the Baumgarte target of a
sole whose reference placement is off by a known motion) and the naming of an infeasible QP's culprit.

Tolerance: the QP is solved to ProxQP's absolute accuracy ``eps`` = 1e-9 on its residuals; the tasks' targets are
O(10–100) m/s², and the forward-kinematics recomputation adds float64 round-off of that size (1e-14 relative).
:data:`ACC_TOL` = 1e-7 m/s² (rad/s²) bounds the solver's residual mapped through the well-conditioned task
Jacobians (measured ≤ 1e-11); a wrong gain or error (K_p/e for K_p·e, another frame's rotation) is off by ≥ 1 m/s².
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from proxsuite import proxqp

from naodyn import gait
from naodyn.control import whole_body, whole_body_tasks
from naodyn.dynamics.floating_base import BAUMGARTE, WholeBody
from naodyn.errors import InfeasibleControl, NonFiniteValue
from naodyn.gait import patterns
from naodyn.models import nao_h25
from naodyn.sim import wholebody

ACC_TOL = 1e-7
#: Leg angles (NAOqi order) of a bent, asymmetric posture: no joint frame is aligned with the torso.
LEGS = np.array([-0.2, 0.1, -0.4, 0.9, -0.5, -0.1, -0.2, -0.1, -0.4, 0.9, -0.5, 0.1])


def _only(task: str) -> whole_body.WholeBodyQP:
    """The QP with only ``task`` weighted (100): that task alone is the cost."""
    weights = dict.fromkeys(("com", "foot", "torso", "posture", "torque", "wrench"), 0.0)
    weights[task] = 100.0
    return whole_body.WholeBodyQP(weights=whole_body_tasks.Weights(**weights))


def _sample(body: WholeBody, q, v, com=None, foot=None, free="left") -> whole_body_tasks.TaskReferences:
    """Task references of one sample: CoM and free-foot (position, velocity, acceleration) rows, legs at (q, v)."""
    zero = np.zeros((3, 3))
    return whole_body_tasks.TaskReferences(
        com=np.array([zero if com is None else com]),
        foot=np.array([zero if foot is None else foot]),
        free=np.array([free]),
        legs=np.array([[q[body.leg_q], v[body.leg_v], np.zeros(12)]]),
    )


@pytest.fixture(scope="module")
def flying():
    """A free-floating state (no sole in contact): a tilted torso, a bent posture, random velocities (the hip
    yaw-pitch pair equal, as the coupling holds it)."""
    body = WholeBody()
    tilt = pin.exp3(np.array([0.04, -0.05, 0.03]))
    q = body.configuration(LEGS, "right", pin.SE3(tilt, np.array([0.0, 0.0, 0.3])))
    v = 0.3 * np.random.default_rng(5).standard_normal(body.model.nv)
    v[body.leg_v[6]] = v[body.leg_v[0]]
    return body, q, v


@pytest.fixture(scope="module")
def standing():
    """The first sample of Table 6.1's preview walk (one step, 10 ms): both soles flat on the ground, at rest."""
    refs = patterns.pattern_references(replace(gait.parameters("table6.1"), steps=1), "preview", "nao-h25", 1e-2)
    body = WholeBody()
    legs = wholebody.naoqi_references(refs)[0][0]
    sole = pin.SE3(np.eye(3), np.asarray(refs.support_ankle[0]) - [0.0, 0.0, nao_h25.FOOT_HEIGHT])
    q = body.configuration(legs, str(refs.support[0]), sole)
    body.set_contacts(q, ("right", "left"))
    return body, q, np.zeros(body.model.nv), body.contact_placements()


def test_at_rest_on_the_references_the_problem_is_finite_and_static(standing):
    """Every error zero — at rest, the right sole at its reference placement, the left one free at its reference
    with zero velocity, torso upright, CoM and legs on their references —: the QP's arrays (without solving) are
    finite (a 0 error or velocity must not be divided by: ProxQP does not return on inf/NaN data), the contact rows
    ask for zero acceleration, and the free-flyer rows are M_b a − J_bᵀ f = −g_b with g the generalized gravity of
    ``pin.computeGeneralizedGravity`` (at v = 0, h = g)."""
    body, q, v, placements = standing
    m, d = body.model, body.data
    pin.framesForwardKinematics(m, d, q)
    foot = np.zeros((3, 3))
    foot[0] = d.oMf[body.sole_id["left"]].translation
    c = pin.centerOfMass(m, d, q).copy()
    refs = _sample(body, q, v, com=[c, 0 * c, 0 * c], foot=foot, free="left")
    qp = whole_body.WholeBodyQP()
    h, g, a_eq, b_eq, c_in, lo, hi = qp.problem(q, v, {"right": placements["right"]}, refs, 0, 1e-3)
    for x in (h, g, a_eq, b_eq, c_in):
        assert np.isfinite(x).all()
    assert not np.isnan(lo).any() and not np.isnan(hi).any()
    gravity = pin.computeGeneralizedGravity(m, d, q)
    # round-off: a few ulp of the 53 N weight in the recursion
    assert np.abs(b_eq[:6] + gravity[:6]).max() <= 1e-12 * body.mass * 9.81
    assert np.abs(b_eq[6:]).max() <= 1e-12  # contacts (right: zero target; left: f = 0) and the coupling


def test_torso_task_commands_its_pd_acceleration_about_the_torso_frame(flying):
    """Torso only: a[3:6] (the free-flyer's angular rate of change, torso frame) = K_p log₃(Rᵀ) − K_d ω, R the
    torso's orientation read from the quaternion of q, R_ref = I."""
    body, q, v = flying
    qp = _only("torso")
    sol = qp.solve(0.0, q, v, {}, _sample(body, q, v), 0, 1e-3)
    rotation = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()  # q[3:7] = (x, y, z, w)
    kp, kd = qp.gains.torso
    want = kp * pin.log3(rotation.T) - kd * v[3:6]
    assert np.abs(want).max() > 10.0  # a real task error: the tilt is 0.07 rad
    assert np.abs(sol.a[3:6] - want).max() <= ACC_TOL


def test_swing_foot_task_commands_its_pd_acceleration(flying):
    """Swing foot only (left free): the sole's classical acceleration (LOCAL_WORLD_ALIGNED, from forward kinematics
    at the QP's a) = ddp_ref + K_p (p_ref − p) + K_d (dp_ref − ṗ) linear, K_p log₃(Rᵀ) − K_d ω angular (R_ref = I)."""
    body, q, v = flying
    m, d, sole = body.model, body.data, body.sole_id["left"]
    pin.framesForwardKinematics(m, d, q)
    p = d.oMf[sole].translation.copy()
    foot = np.array([p + [0.003, 0.002, -0.004], [0.02, -0.01, 0.03], [0.2, 0.1, -0.1]])
    qp = _only("foot")
    sol = qp.solve(0.0, q, v, {}, _sample(body, q, v, foot=foot, free="left"), 0, 1e-3)
    pin.forwardKinematics(m, d, q, v, sol.a)
    pin.updateFramePlacements(m, d)
    acc = pin.getFrameClassicalAcceleration(m, d, sole, pin.LOCAL_WORLD_ALIGNED).vector
    vel = pin.getFrameVelocity(m, d, sole, pin.LOCAL_WORLD_ALIGNED).vector
    kp, kd = qp.gains.foot
    linear = foot[2] + kp * (foot[0] - p) + kd * (foot[1] - vel[:3])
    angular = kp * pin.log3(d.oMf[sole].rotation.T) - kd * vel[3:]
    assert np.abs(acc[:3] - linear).max() <= ACC_TOL
    assert np.abs(acc[3:] - angular).max() <= ACC_TOL


@pytest.mark.parametrize("sides", [("right", "left"), ("right",)], ids=["double support", "right support"])
def test_com_task_commands_its_pd_acceleration(standing, sides):
    """CoM only, on the ground (off it the CoM falls at g whatever the joints do): the CoM acceleration at the QP's
    a (``pin.centerOfMass`` at (q, v, a)) = ddc_ref + K_p (c_ref − c) + K_d (dc_ref − ċ), the contacts held."""
    body, q, v, placements = standing
    m, d = body.model, body.data
    c = pin.centerOfMass(m, d, q).copy()
    com = np.array([c + [0.002, -0.001, 0.001], [0.01, 0.005, -0.004], [0.1, -0.05, 0.05]])
    qp = _only("com")
    sol = qp.solve(0.0, q, v, {s: placements[s] for s in sides}, _sample(body, q, v, com=com), 0, 1e-3)
    pin.centerOfMass(m, d, q, v, sol.a)
    kp, kd = qp.gains.com
    want = com[2] + kp * (com[0] - c) + kd * (com[1] - 0.0)
    assert np.abs(d.acom[0] - want).max() <= ACC_TOL
    for side in sides:  # the soles in contact keep still (their reference placements are where they are)
        pin.forwardKinematics(m, d, q, v, sol.a)
        assert np.abs(pin.getFrameAcceleration(m, d, body.sole_id[side], pin.LOCAL).vector).max() <= ACC_TOL


def test_contact_rows_drive_a_displaced_sole_back_with_the_baumgarte_gains(standing):
    """The right sole's reference placement 1–2 mm and 2–3 mrad away: its spatial acceleration (LOCAL, from
    forward kinematics at the QP's a) = −K_p log₆(M_ref⁻¹ M) − K_d v_s (v_s = 0: at rest), whatever the tasks want;
    the left sole, at its reference, stays at rest."""
    body, q, v, placements = standing
    m, d = body.model, body.data
    ref = placements["right"] * pin.SE3(pin.exp3(np.array([0.002, -0.003, 0.001])), np.array([0.001, -0.002, 5e-4]))
    qp = whole_body.WholeBodyQP()
    c = pin.centerOfMass(m, d, q).copy()
    rest = _sample(body, q, v, com=[c, 0 * c, 0 * c])
    sol = qp.solve(0.0, q, v, {"right": ref, "left": placements["left"]}, rest, 0, 1e-3)
    pin.forwardKinematics(m, d, q, v, sol.a)
    pin.updateFramePlacements(m, d)
    right, left = body.sole_id["right"], body.sole_id["left"]
    err = pin.log6(ref.actInv(d.oMf[right])).vector
    kp_c, _ = BAUMGARTE
    assert np.abs(kp_c * err).max() > 10.0
    assert np.abs(pin.getFrameAcceleration(m, d, right, pin.LOCAL).vector + kp_c * err).max() <= ACC_TOL
    assert np.abs(pin.getFrameAcceleration(m, d, left, pin.LOCAL).vector).max() <= ACC_TOL


def test_an_infeasible_qp_names_the_family_whose_relaxation_solves_it(standing):
    """The right sole alone, its reference 3 cm ahead: the Baumgarte target (3 cm × K_p = 1e4 1/s²: 300 m/s²) needs
    more than NAO's motors give. The QP raises InfeasibleControl naming a family; re-solved here with ProxQP
    (own solver object, cold start), the problem with that family's rows opened solves and the full one does not."""
    body, q, v, placements = standing
    ref = placements["right"] * pin.SE3(np.eye(3), np.array([0.03, 0.0, 0.0]))
    qp = whole_body.WholeBodyQP()
    c = pin.centerOfMass(body.model, body.data, q).copy()
    refs = _sample(body, q, v, com=[c, 0 * c, 0 * c])
    with pytest.raises(InfeasibleControl) as info:
        qp.solve(0.25, q, v, {"right": ref}, refs, 0, 1e-3)
    assert info.value.time == 0.25 and info.value.constraint in whole_body.FAMILIES
    h, g, a, b, c_in, lo, hi = qp.problem(q, v, {"right": ref}, refs, 0, 1e-3)

    def solved(lo, hi) -> bool:
        solver = proxqp.dense.QP(h.shape[0], a.shape[0], c_in.shape[0])
        solver.settings.eps_abs, solver.settings.eps_rel = qp.eps, 0.0
        solver.init(h, g, a, b, c_in, lo, hi)
        solver.solve()
        return solver.results.info.status == proxqp.QPSolverOutput.PROXQP_SOLVED

    rows = whole_body.ROW_FAMILIES == whole_body.FAMILIES.index(info.value.constraint)
    assert not solved(lo, hi)
    assert solved(np.where(rows, -np.inf, lo), np.where(rows, np.inf, hi))


def test_a_nan_reference_is_refused_before_the_solver(standing):
    """A NaN CoM reference (ProxQP, given the NaN cost it makes, did not return within 200 s): the QP names the
    array and entry at once, and the next step solves normally."""
    body, q, v, placements = standing
    qp = whole_body.WholeBodyQP()
    bad = whole_body_tasks.TaskReferences(
        com=np.full((1, 3, 3), np.nan), foot=np.zeros((1, 3, 3)), free=np.array(["left"]), legs=_sample(body, q, v).legs
    )
    with pytest.raises(NonFiniteValue, match=r"^whole-body QP at t = 0\.5000 s: g\[\d+\] = nan is not finite"):
        qp.solve(0.5, q, v, placements, bad, 0, 1e-3)
    c = pin.centerOfMass(body.model, body.data, q).copy()
    sol = qp.solve(0.5, q, v, placements, _sample(body, q, v, com=[c, 0 * c, 0 * c]), 0, 1e-3)
    assert np.isfinite(sol.a).all()
