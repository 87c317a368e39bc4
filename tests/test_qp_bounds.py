"""Each constraint family of the whole-body QP at its bound (issue 18 §2), checked independently of the QP's rows.

The state: the first posture of the Table 6.1 preview walk on both soles, at rest. A task that asks more than the
contacts or the motors give (a large CoM acceleration, a lowered motor limit) makes one family bind. For each:

* the bound is active: the same QP with that family relaxed (:meth:`WholeBodyQP.problem` re-solved by ProxQP with
  its rows dropped) violates it by a clear margin;
* the controller's solution sits on it, read with this file's own physics: the joint torques from the solved
  (a, f) by Pinocchio's RNEA minus the sole Jacobians' Jᵀ f (not the QP's eliminated torques), the hip yaw-pitch
  motor the sum of its two joints' torques; the CoP from the solved wrench moved to the world frame; the friction
  against the cone's own geometry (the force's angle from the floor normal against arctan μ).

Tolerances follow from the QP's settings (read from naodyn.control.whole_body): ProxQP stops when every equality
and inequality residual of the unscaled problem (after undoing its Ruiz equilibration) is within eps_abs
(``WholeBodyQP.eps``, 1e-9) + eps_rel (``EPS_REL``, 0) times the data's norms, so a row is violated by at most
eps_abs in its own unit (N·m for a motor row, N for f_z and friction, N·m for a CoP row, which moves the CoP by
eps_abs / f_z); recomputing the torques with RNEA adds only rounding (the terms are O(10) N·m, 1e-13 relative:
1e-12 N·m).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin
import pytest
from proxsuite import proxqp

from naodyn import gait
from naodyn.control import whole_body, whole_body_contacts
from naodyn.dynamics.floating_base import WholeBody
from naodyn.gait import patterns
from naodyn.models import nao_h25, params
from naodyn.sim import wholebody

SIDES = ("right", "left")  # the QP's sole order
#: A row's largest residual (module docstring): ProxQP's eps_abs; the eps_rel term vanishes (EPS_REL = 0).
assert whole_body.EPS_REL == 0.0, "the tolerances below assume ProxQP's eps_rel = 0"
OUTWARD = whole_body.WholeBodyQP().eps
#: RNEA's rounding on O(10) N·m terms (module docstring).
ROUNDING = 1e-12


@dataclass(frozen=True)
class State:
    body: WholeBody
    q: np.ndarray
    v: np.ndarray
    placements: dict[str, pin.SE3]
    com: np.ndarray


@pytest.fixture(scope="module")
def standing() -> State:
    """The first posture of the Table 6.1 preview walk, both soles flat on the floor, at rest."""
    refs = patterns.pattern_references(replace(gait.parameters("table6.1"), steps=1), "preview", "nao-h25", 1e-3)
    body = WholeBody()
    legs = wholebody.naoqi_references(refs)[0][0]
    sole = pin.SE3(np.eye(3), np.asarray(refs.support_ankle[0]) - np.array([0.0, 0.0, nao_h25.FOOT_HEIGHT]))
    q = body.configuration(legs, str(refs.support[0]), sole)
    body.set_contacts(q, SIDES)
    com = pin.centerOfMass(body.model, body.data, q).copy()
    return State(body, q, np.zeros(body.model.nv), body.contact_placements(), com)


def _task(state: State, acceleration: tuple[float, float, float]) -> whole_body.TaskReferences:
    """One sample: the CoM at its place, at rest, asked to accelerate by ``acceleration`` (m/s², world); the legs
    held at their posture."""
    z = np.zeros(3)
    legs = np.array([state.q[state.body.leg_q], z.repeat(4), z.repeat(4)])
    return whole_body.TaskReferences(
        com=np.array([[state.com, z, np.asarray(acceleration, dtype=float)]]),
        foot=np.zeros((1, 3, 3)),
        free=np.array(["left"]),
        legs=np.array([legs]),
    )


def _solve(state: State, task: whole_body.TaskReferences) -> tuple[np.ndarray, np.ndarray]:
    """The controller's solution (a, wrench (2, 6)) of the sample."""
    sol = whole_body.WholeBodyQP().solve(0.0, state.q, state.v, state.placements, task, 0, 1e-3)
    return sol.a, sol.sole_wrench


def _relaxed(state: State, task: whole_body.TaskReferences, families: tuple[str, ...]) -> tuple[np.ndarray, ...]:
    """The same QP with the rows of ``families`` dropped, solved by ProxQP at the controller's accuracy: (a, wrench)."""
    qp = whole_body.WholeBodyQP()
    h, g, a_eq, b_eq, c_in, lo, hi = qp.problem(state.q, state.v, state.placements, task, 0, 1e-3)
    drop = np.isin(whole_body.ROW_FAMILIES, [whole_body.FAMILIES.index(f) for f in families])
    lo[drop], hi[drop] = -np.inf, np.inf
    solver = proxqp.dense.QP(len(g), len(b_eq), len(lo))
    solver.settings.eps_abs, solver.settings.eps_rel = qp.eps, whole_body.EPS_REL
    solver.init(h, g, a_eq, b_eq, c_in, lo, hi)
    solver.solve()
    assert solver.results.info.status == proxqp.QPSolverOutput.PROXQP_SOLVED
    x = solver.results.x
    return x[:18], x[18:].reshape(2, 6)


def _generalised_forces(state: State, a: np.ndarray, wrench: np.ndarray) -> np.ndarray:
    """τ = RNEA(q, v, a) − Σ_s J_sᵀ f_s (LOCAL sole Jacobians): the forces the actuators must add (18; the
    free-flyer rows are zero for a physical solution)."""
    m, d = state.body.model, state.body.data
    tau = pin.rnea(m, d, state.q, state.v, a).copy()
    for side, f in zip(SIDES, wrench):
        tau -= pin.computeFrameJacobian(m, d, state.q, state.body.sole_id[side], pin.LOCAL).T @ f
    return tau


def _motor_torques(state: State, a: np.ndarray, wrench: np.ndarray) -> np.ndarray:
    """The 11 motor torques (nao_h25.MOTORS order) of a solution: the joint torques of RNEA, the hip yaw-pitch
    motor the sum of LHipYawPitch's and RHipYawPitch's (the coupling force λ_c acts ±λ_c on them and cancels)."""
    tau = _generalised_forces(state, a, wrench)
    assert np.abs(tau[:6]).max() <= OUTWARD + ROUNDING  # the free-flyer equalities: within eps_abs
    joints = dict(zip(nao_h25.LEG_JOINTS, tau[state.body.leg_v]))
    joints["LHipYawPitch"] += joints.pop("RHipYawPitch")
    return np.array([joints[name] for name in nao_h25.MOTORS])


def _cop(state: State, side: str, f: np.ndarray) -> np.ndarray:
    """The CoP (x, y) in the sole frame of a sole wrench f = (force, moment about the sole origin, LOCAL): the
    wrench moved to the world frame (about the world origin), the point p of the floor plane z = z_s where its
    horizontal moment vanishes, n − p × F = (0, 0, ·): p_x = (z_s F_x − n_y)/F_z, p_y = (n_x + z_s F_y)/F_z; then
    back in the sole frame."""
    placement = state.placements[side]
    world = placement.act(pin.Force(f[:3], f[3:]))
    force, moment, z = world.linear, world.angular, placement.translation[2]
    p = np.array([(z * force[0] - moment[1]) / force[2], (moment[0] + z * force[1]) / force[2], z])
    return (placement.actInv(p))[:2]


def _on_bound(value: float, bound: float, outward: float) -> bool:
    """``value`` sits on ``bound`` (an upper bound): at most ``outward`` beyond it (ProxQP's primal tolerance) and at
    most as far inside. ProxQP's augmented Lagrangian reaches an active row from its infeasible side, so the inside
    holds only rounding; the same ``outward`` on both sides is the bound a solution within eps_abs of the optimum
    can meet (measured on every bound of this file: from 2e-15 inside to 8.2e-10 outside)."""
    return -outward <= value - bound <= outward


@pytest.mark.parametrize(("acceleration", "lifted"), [((0.0, 12.0, 0.0), "left"), ((0.0, -12.0, 0.0), "right")])
def test_unilateral_contact_at_its_bound(standing, acceleration, lifted):
    """A lateral CoM acceleration of 12 m/s² tips the robot toward one foot: with the contact families relaxed the
    other sole would pull on the floor (f_z = −12.6 N left, −15.8 N right); the QP leaves it unloaded, f_z = 0
    within eps_abs. The friction and CoP rows imply f_z ≥ 0 too (|f_x| ≤ μ' f_z, x_lo f_z ≤ x_hi f_z), so the
    controller's solution cannot tell the unilateral row is there: with them relaxed, it holds the bound alone."""
    i = SIDES.index(lifted)
    task = _task(standing, acceleration)
    _, free = _relaxed(standing, task, ("unilateral-contact", "friction", "centre-of-pressure"))
    assert free[i, 2] < -10.0  # pulls on the floor by a clear margin
    a, wrench = _solve(standing, task)
    assert _on_bound(-wrench[i, 2], 0.0, OUTWARD)
    assert wrench[1 - i, 2] > 0.9 * standing.body.mass * params.GRAVITY  # the other sole carries the weight
    _, alone = _relaxed(standing, task, ("friction", "centre-of-pressure"))
    assert _on_bound(-alone[i, 2], 0.0, OUTWARD)
    assert np.abs(_motor_torques(standing, a, wrench) / whole_body.MOTOR_LIMITS).max() < 1.0  # not the motors


def _force_angle(state: State, side: str, f: np.ndarray) -> float:
    """The angle (rad) between a sole's contact force, in the world frame, and the floor's normal (world z)."""
    force = state.placements[side].rotation @ f[:3]
    return float(np.arctan2(np.hypot(force[0], force[1]), force[2]))


@pytest.mark.parametrize(
    ("mu", "acceleration", "cornered"),
    [
        (nao_h25.SOLE_FRICTION, (12.0, 8.0, -8.0), ("left",)),
        (0.2, (4.0, 4.0, 0.0), SIDES),
        (0.2, (4.0, -4.0, 0.0), SIDES),
        (0.2, (-4.0, 4.0, 0.0), SIDES),
        (0.2, (-4.0, -4.0, 0.0), SIDES),
    ],
)
def test_friction_pyramid_at_its_bound_inside_the_cone(standing, monkeypatch, mu, acceleration, cornered):
    """A diagonal CoM acceleration asks a sole for more tangential force than the friction cone gives (NAO's
    μ = 0.7: (12, 8, −8) m/s², the lightly loaded left sole 0.84 f_z with the friction relaxed; on a copy of the
    sole friction lowered to μ = 0.2, ±4 m/s² in x and y, each quadrant); the QP puts the force on a corner of the
    pyramid (|f_x| = |f_y| = μ' f_z, μ' = (1 − ε) μ/√2, signs those of the acceleration), inscribed in the cone:
    the force's angle from the floor normal is arctan((1 − ε) μ), inside arctan μ."""
    monkeypatch.setattr(nao_h25, "SOLE_FRICTION", mu)  # read by WholeBodyQP() when it builds its friction rows
    eps_mu = whole_body_contacts.FRICTION_MARGIN
    task = _task(standing, acceleration)
    _, free = _relaxed(standing, task, ("friction",))
    assert max(np.tan(_force_angle(standing, s, free[SIDES.index(s)])) for s in cornered) > 1.1 * mu  # outside
    a, wrench = _solve(standing, task)
    for side in cornered:
        f = wrench[SIDES.index(side)]
        tol = (OUTWARD + ROUNDING) / f[2]  # a friction row's eps_abs (N) over f_z
        assert np.array_equal(np.sign(f[:2]), np.sign(acceleration[:2]))
        for component in f[:2]:
            assert _on_bound(abs(component) / f[2], (1 - eps_mu) * mu / np.sqrt(2), tol)
        angle = _force_angle(standing, side, f)
        assert angle <= np.arctan(mu)
        assert _on_bound(np.tan(angle), (1 - eps_mu) * mu, 2 * tol)  # two components, each within tol
    assert np.abs(_motor_torques(standing, a, wrench) / whole_body.MOTOR_LIMITS).max() < 1.0  # not the motors


@pytest.mark.parametrize(
    ("acceleration", "side", "edge"),
    [
        ((4.0, 0.0, 0.0), "right", "heel"),
        ((-8.0, 0.0, 0.0), "left", "toe"),
        ((0.0, 4.0, 0.0), "left", "inner"),
        ((0.0, -5.0, 0.0), "right", "inner"),
    ],
)
def test_centre_of_pressure_at_its_bound(standing, acceleration, side, edge):
    """A CoM acceleration forward (backward, sideways) moves the CoP to the heel (the toe, the inner edge): with the
    CoP rows relaxed it would leave the sole rectangle by more than 5 mm; the QP holds it on the rectangle shrunk by
    COP_MARGIN."""
    x_lo, x_hi, y_lo, y_hi = nao_h25.sole_rectangle(side)
    margin = whole_body_contacts.COP_MARGIN
    axis, limit, sign = {
        "heel": (0, x_lo + margin, -1.0),
        "toe": (0, x_hi - margin, 1.0),
        "inner": (1, y_hi - margin, 1.0) if side == "right" else (1, y_lo + margin, -1.0),
    }[edge]
    i = SIDES.index(side)
    task = _task(standing, acceleration)
    _, free = _relaxed(standing, task, ("centre-of-pressure",))
    assert sign * (_cop(standing, side, free[i])[axis] - limit) > 5e-3 + margin
    a, wrench = _solve(standing, task)
    cop = _cop(standing, side, wrench[i])
    tol = (OUTWARD + ROUNDING) / wrench[i, 2]  # a CoP row's eps_abs (N·m) over f_z
    assert _on_bound(sign * cop[axis], sign * limit, tol)
    for s, w in zip(SIDES, wrench):
        c = _cop(standing, s, w)
        rect = nao_h25.sole_rectangle(s)
        assert rect[0] + margin - tol <= c[0] <= rect[1] - margin + tol
        assert rect[2] + margin - tol <= c[1] <= rect[3] - margin + tol
    assert np.abs(_motor_torques(standing, a, wrench) / whole_body.MOTOR_LIMITS).max() < 1.0  # not the motors


def test_motor_limits_at_their_bound(standing):
    """A backward CoM acceleration of 12 m/s² asks the motors for 1.48× a limit with the limits relaxed; the QP's
    torques, recomputed by RNEA, stay within NAO's limits and reach one (RAnklePitch)."""
    task = _task(standing, (-12.0, 0.0, 0.0))
    a, wrench = _relaxed(standing, task, ("torque-limit",))
    assert np.abs(_motor_torques(standing, a, wrench) / whole_body.MOTOR_LIMITS).max() > 1.2
    a, wrench = _solve(standing, task)
    load = np.abs(_motor_torques(standing, a, wrench)) - whole_body.MOTOR_LIMITS
    assert load.max() <= OUTWARD + ROUNDING
    assert _on_bound(load.max(), 0.0, OUTWARD + ROUNDING)


@pytest.mark.parametrize("motor", nao_h25.MOTORS)
def test_each_motor_at_a_lowered_limit(standing, motor, monkeypatch):
    """Standing on both soles, one motor's limit lowered (on a copy of MOTOR_LIMITS) to half the torque the QP gives
    it with NAO's limits: the QP finds another solution (the weight shared otherwise between the soles, the
    internal force) with that motor on its lowered bound, the hip yaw-pitch motor read as the sum of its two
    joints' torques, and every other motor within its limit."""
    task = _task(standing, (0.0, 0.0, 0.0))
    i = nao_h25.MOTORS.index(motor)
    a, wrench = _solve(standing, task)
    held = _motor_torques(standing, a, wrench)[i]
    assert abs(held) > 1e-3  # the motor carries a torque at all (measured: 0.019 N·m for the least, LHipYawPitch)
    limits = whole_body.MOTOR_LIMITS.copy()
    limits[i] = 0.5 * abs(held)
    monkeypatch.setattr(whole_body, "MOTOR_LIMITS", limits)
    a, wrench = _solve(standing, task)
    torques = _motor_torques(standing, a, wrench)
    assert _on_bound(abs(torques[i]), limits[i], OUTWARD + ROUNDING)
    assert (np.abs(torques) - limits).max() <= OUTWARD + ROUNDING
